//! Teleoperation IK on the G1: operator hand poses → 14 arm joint targets, one IK tick per sample.
//!
//! Usage: `cargo run --release --example teleop_ik [-- FILE] [--dt SECONDS] [--quiet]`
//!
//! FILE is a CSV or JSON-lines stream of operator wrist poses (format: `hafo_ik::stream` docs;
//! CSV columns `time, lx, ly, lz, lqx, lqy, lqz, lqw, rx, ry, rz, rqx, rqy, rqz, rqw`, positions in
//! metres, scalar-last quaternions). The poses are read in the torso frame relative to the robot's
//! default hand poses (identity calibration). Without FILE, a built-in figure-eight (20 s at 50 Hz)
//! around the default hand poses is used. The tick length is the time-stamp difference (or --dt).
//!
//! Prints per tick the joint targets, the position (mm) and orientation (rad) errors of each hand
//! and its status, then `median_tick_us`, `worst_tick_us`, `max_position_error_mm` and
//! `max_orientation_error_rad` (over ticks where both hands are reachable: not `Unreachable`
//! nor `InputRejected`).

use hafo::ik::stream::parse_stream;
use hafo::ik::teleop::{HandStatus, Teleop, TeleopConfig};
use hafo::ik::trajectory::FigureEight;
use std::time::Instant;

fn main() {
    if let Err(e) = run() {
        eprintln!("teleop_ik: {e}");
        std::process::exit(1);
    }
}

fn run() -> Result<(), Box<dyn std::error::Error>> {
    let mut file = None;
    let mut dt_override = None;
    let mut quiet = false;
    let mut args = std::env::args().skip(1);
    while let Some(arg) = args.next() {
        match arg.as_str() {
            "--dt" => {
                let v = args.next().ok_or("--dt needs a value")?;
                let dt = v
                    .parse::<f64>()
                    .ok()
                    .filter(|dt| dt.is_finite() && *dt > 0.0)
                    .ok_or_else(|| format!("--dt {v}: need a finite number of seconds > 0"))?;
                dt_override = Some(dt);
            }
            "--quiet" => quiet = true,
            flag if flag.starts_with('-') => {
                return Err(
                    format!("unknown flag {flag} (use [FILE] [--dt SECONDS] [--quiet])").into(),
                )
            }
            other if file.is_some() => {
                return Err(format!("{other}: only one pose stream FILE can be given").into())
            }
            other => file = Some(other.to_string()),
        }
    }

    // Robot and retargeting pipeline on the 14 arm joints, hand targets relative to the torso.
    let g1 = hafo::robots::g1_29dof();
    let arms: Vec<&str> = g1
        .group("upper")?
        .joints
        .iter()
        .map(String::as_str)
        .collect();
    let config = TeleopConfig::new(
        ["left_rubber_hand", "right_rubber_hand"],
        "torso_link",
        "pelvis",
        &arms,
    );
    let q0 = g1.default_configuration().as_slice().to_vec();
    let mut teleop = Teleop::new(&g1.model, config, &q0, None)?;

    // Operator stream: file or built-in figure-eight around the robot's default hand poses.
    let samples = match &file {
        Some(path) => {
            let text = std::fs::read_to_string(path).map_err(|e| format!("{path}: {e}"))?;
            parse_stream(&text).map_err(|e| format!("{path}: {e}"))?
        }
        None => FigureEight::new(teleop.robot_reference_poses()).samples(1000, 0.02),
    };
    if samples.is_empty() {
        return Err(format!(
            "{}: the stream has no samples",
            file.as_deref().unwrap_or("figure-eight")
        )
        .into());
    }

    let names = teleop.joint_names().join(" ");
    if !quiet {
        println!("# t {names} left_pos_mm left_ori_rad left_status right_pos_mm right_ori_rad right_status");
    }
    let (mut ticks_us, mut max_pos, mut max_ori) = (Vec::new(), 0.0_f64, 0.0_f64);
    let mut previous_time = None;
    for sample in &samples {
        let dt = dt_override.unwrap_or(match previous_time {
            Some(t) if sample.time > t => sample.time - t,
            _ => 0.02,
        });
        previous_time = Some(sample.time);
        let start = Instant::now();
        let out = teleop.step(sample, dt)?;
        ticks_us.push(start.elapsed().as_secs_f64() * 1e6);
        let reachable = out
            .status
            .iter()
            .all(|s| matches!(s, HandStatus::Tracking | HandStatus::Converging));
        if reachable {
            for e in &out.errors {
                max_pos = max_pos.max(e.position * 1e3);
                max_ori = max_ori.max(e.orientation);
            }
        }
        if !quiet {
            let q: Vec<String> = out
                .joint_targets
                .iter()
                .map(|v| format!("{v:.5}"))
                .collect();
            println!(
                "{:.3} {} {:.3} {:.5} {:?} {:.3} {:.5} {:?}",
                sample.time,
                q.join(" "),
                out.errors[0].position * 1e3,
                out.errors[0].orientation,
                out.status[0],
                out.errors[1].position * 1e3,
                out.errors[1].orientation,
                out.status[1]
            );
        }
    }
    let mut sorted = ticks_us.clone();
    sorted.sort_by(f64::total_cmp);
    println!("median_tick_us {:.1}", sorted[sorted.len() / 2]);
    println!("worst_tick_us {:.1}", sorted[sorted.len() - 1]);
    println!("max_position_error_mm {max_pos:.4}");
    println!("max_orientation_error_rad {max_ori:.6}");
    Ok(())
}
