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
use std::time::Instant;

use hafo_dynamics::sim::shapes::g1_extra_shapes;
use hafo_dynamics::sim::{step, Environment, SimConfig, SimData, SimModel};
use nalgebra::Vector3;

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

fn run(o: &Options) -> Result<(), String> {
    // The built-in G1, its foot spheres and our primitive shapes for the other links.
    let spec = hafo_robots::g1_29dof();
    let mut model = spec.model.clone();
    for j in &spec.joints {
        model
            .set_armature(j.id, o.armature.unwrap_or(0.0))
            .map_err(|e| e.to_string())?;
    }
    let config = SimConfig {
        dt: o.dt,
        ..SimConfig::default()
    };
    let mut sm = SimModel::new(model, Environment::flat_ground(1.0), config, 1.0)
        .map_err(|e| e.to_string())?;
    for s in g1_extra_shapes(&sm.model, 1.0) {
        sm = sm.with_shape(s).map_err(|e| e.to_string())?;
    }
    for j in &spec.joints {
        let g = j.comparison_gains;
        sm.set_gains(&j.name, g.kp * o.gains_scale, g.kd * o.gains_scale.sqrt())
            .map_err(|e| e.to_string())?;
        sm.set_default_target(&j.name, j.default_position)
            .map_err(|e| e.to_string())?;
    }
    let sm = Arc::new(sm);
    let mut sd = SimData::new(&sm);
    sd.q[2] = 0.8;
    for j in &spec.joints {
        sd.q[j.idx_q] = j.default_position;
    }
    let pelvis = sm
        .model
        .body_id("pelvis")
        .ok_or("the G1 has no pelvis body")?;
    let dir = o.push_direction_deg.to_radians();
    let push = Vector3::new(dir.cos(), dir.sin(), 0.0) * o.push_newtons;
    let (push_start, push_end) = (1.0, 1.0 + o.push_seconds);

    let steps = (o.seconds / o.dt).round() as usize;
    let per_second = (1.0 / o.dt).round().max(1.0) as usize;
    let mut fell_at = None;
    let mut stepping = std::time::Duration::ZERO;
    for i in 1..=steps {
        // External push on the pelvis origin (the step reads it; set per step).
        let t = (i - 1) as f64 * o.dt;
        let force = if o.push_newtons != 0.0 && t >= push_start && t < push_end {
            push
        } else {
            Vector3::zeros()
        };
        let point = Vector3::new(sd.q[0], sd.q[1], sd.q[2]);
        sd.set_external_wrench(pelvis, force, Vector3::zeros(), point)
            .map_err(|e| e.to_string())?;
        let start = Instant::now();
        step(&sm, &mut sd).map_err(|e| format!("step {i}: {e}"))?;
        stepping += start.elapsed();
        if fell_at.is_none() && sd.q[2] < 0.5 {
            fell_at = Some(i as f64 * o.dt);
        }
        if i % per_second == 0 {
            println!("t {:.0} pelvis_z {:.4}", i as f64 * o.dt, sd.q[2]);
        }
    }
    match fell_at {
        Some(t) => println!("fell_at_s {t:.3}"),
        None => println!("fell_at_s never"),
    }
    println!("final_pelvis_z {:.4}", sd.q[2]);
    println!(
        "us_per_step {:.2}",
        stepping.as_secs_f64() * 1e6 / steps.max(1) as f64
    );
    Ok(())
}

fn main() -> ExitCode {
    match parse().and_then(|o| run(&o)) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("g1_stand: {e}");
            ExitCode::from(2)
        }
    }
}
