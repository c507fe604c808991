//! The built-in G1 standing (or falling) under PD control on flat ground, as in the MuJoCo comparison.
//!
//! ```text
//! cargo run --release --example g1_stand -- --gains-scale S --dt DT --seconds T [--armature A]
//!     [--push-newtons F --push-seconds D --push-direction DEG]
//! ```
//!
//! Starts from pelvis z = 0.8 m at rest in the default pose, with the MuJoCo-comparison gains (hip
//! 100/2, knee 150/4, ankle 40/2, waist 100/2, shoulder and elbow 40/2, wrist 20/1) scaled kp × S,
//! kd × √S. `--armature` overrides every joint's armature (0, the default, reproduces the MJCF).
//! A push is a horizontal world force of F newtons at the pelvis origin, towards DEG degrees
//! (0 = +x, 90 = +y), applied for D seconds starting at t = 1 s. Prints the pelvis height every
//! second and then `fell_at_s X` (first time pelvis z < 0.5 m, or `never`), `final_pelvis_z Z` and
//! `us_per_step U` (wall time of the stepping loop alone).

use std::process::ExitCode;
use std::sync::Arc;

use hafo::stand::{initial_state, run, sim_model, Push, StandSetup};

/// Command-line options.
struct Options {
    gains_scale: f64,
    dt: f64,
    seconds: f64,
    armature: Option<f64>,
    push_newtons: f64,
    push_seconds: f64,
    push_direction_deg: f64,
}

fn parse() -> Result<Options, String> {
    let mut o = Options {
        gains_scale: 1.0,
        dt: 0.005,
        seconds: 5.0,
        armature: None,
        push_newtons: 0.0,
        push_seconds: 0.0,
        push_direction_deg: 0.0,
    };
    let mut args = std::env::args().skip(1);
    while let Some(flag) = args.next() {
        let mut value = |name: &str| -> Result<f64, String> {
            let text = args.next().ok_or_else(|| format!("{name} needs a value"))?;
            let v: f64 = text
                .parse()
                .map_err(|_| format!("{name}: `{text}` is not a number"))?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(format!("{name}: `{text}` is not finite"))
            }
        };
        match flag.as_str() {
            "--gains-scale" => o.gains_scale = value("--gains-scale")?,
            "--dt" => o.dt = value("--dt")?,
            "--seconds" => o.seconds = value("--seconds")?,
            "--armature" => o.armature = Some(value("--armature")?),
            "--push-newtons" => o.push_newtons = value("--push-newtons")?,
            "--push-seconds" => o.push_seconds = value("--push-seconds")?,
            "--push-direction" => o.push_direction_deg = value("--push-direction")?,
            "-h" | "--help" => {
                return Err(
                    "usage: g1_stand --gains-scale S --dt DT --seconds T [--armature A] \
                            [--push-newtons F --push-seconds D --push-direction DEG]"
                        .into(),
                )
            }
            other => return Err(format!("unknown argument `{other}` (try --help)")),
        }
    }
    if o.gains_scale < 0.0 {
        return Err(format!("--gains-scale must be >= 0, got {}", o.gains_scale));
    }
    if o.dt <= 0.0 || o.seconds < 0.0 || o.push_seconds < 0.0 {
        return Err("--dt must be > 0, --seconds and --push-seconds >= 0".into());
    }
    if o.armature.is_some_and(|a| a < 0.0) {
        return Err("--armature must be >= 0".into());
    }
    Ok(o)
}

fn run_stand(o: &Options) -> Result<(), String> {
    // The built-in G1, its foot spheres and our primitive shapes for the other links (`hafo::stand`).
    let spec = hafo_robots::g1_29dof();
    let setup = StandSetup {
        dt: o.dt,
        gains_scale: o.gains_scale,
        armature: o.armature.unwrap_or(0.0),
        ..StandSetup::default()
    };
    let sm = Arc::new(sim_model(&spec, &setup).map_err(|e| e.to_string())?);
    let mut sd = initial_state(&spec, &sm);
    let push = Push {
        newtons: o.push_newtons,
        direction_deg: o.push_direction_deg,
        start_s: 1.0,
        seconds: o.push_seconds,
    };
    let report = run(&sm, &mut sd, o.seconds, Some(push)).map_err(|e| e.to_string())?;
    for (t, z) in &report.pelvis_z_each_second {
        println!("t {t:.0} pelvis_z {z:.4}");
    }
    match report.fell_at_s {
        Some(t) => println!("fell_at_s {t:.3}"),
        None => println!("fell_at_s never"),
    }
    println!("final_pelvis_z {:.4}", report.final_pelvis_z);
    println!("us_per_step {:.2}", report.us_per_step);
    Ok(())
}

fn main() -> ExitCode {
    match parse().and_then(|o| run_stand(&o)) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("g1_stand: {e}");
            ExitCode::from(2)
        }
    }
}
