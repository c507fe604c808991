//! A built-in robot, as our simulator steps it, written as MuJoCo MJCF.
//!
//! ```text
//! cargo run --release --example export_mjcf -- --robot g1|h1_2 --out FILE.xml [--dt 0.005]
//!     [--integrator euler|implicitfast] [--cone elliptic|pyramidal] [--gains comparison|rl]
//!     [--gains-scale S] [--armature A]
//! ```
//!
//! The simulation set-up is `hafo::stand::sim_model` (the one of `g1_stand`): the built-in model, its
//! primitive collision shapes (for the G1 the foot spheres, shoulder cylinders and our primitives of the
//! other links), flat ground with μ = 1, the simulator's contact parameters, and PD gains (written as
//! `hafo_kp` / `hafo_kd` / `hafo_q_target` custom data; the file's motors take torques). What the file holds
//! and leaves out: `docs/sim2sim.md`. Prints `wrote FILE (N bodies, M geoms, K motors)`.

use std::path::PathBuf;
use std::process::ExitCode;

use hafo::dynamics::sim::ConeKind;
use hafo::robots::mjcf::{to_mjcf, MjcfIntegrator, MjcfOptions};
use hafo::robots::GainSet;
use hafo::stand::{sim_model, StandSetup};

/// Command-line options.
struct Options {
    robot: String,
    out: PathBuf,
    setup: StandSetup,
    integrator: MjcfIntegrator,
}

const USAGE: &str = "usage: export_mjcf --robot g1|h1_2 --out FILE.xml [--dt DT] \
                     [--integrator euler|implicitfast] [--cone elliptic|pyramidal] \
                     [--gains comparison|rl] [--gains-scale S] [--armature A]";

fn parse() -> Result<Options, String> {
    let mut robot = None;
    let mut out = None;
    let mut setup = StandSetup::default();
    let mut integrator = MjcfIntegrator::default();
    let mut args = std::env::args().skip(1);
    while let Some(flag) = args.next() {
        let mut text = |name: &str| -> Result<String, String> {
            args.next().ok_or_else(|| format!("{name} needs a value"))
        };
        let number = |name: &str, text: String| -> Result<f64, String> {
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
            "--robot" => robot = Some(text("--robot")?),
            "--out" => out = Some(PathBuf::from(text("--out")?)),
            "--dt" => setup.dt = number("--dt", text("--dt")?)?,
            "--gains-scale" => setup.gains_scale = number("--gains-scale", text("--gains-scale")?)?,
            "--armature" => setup.armature = number("--armature", text("--armature")?)?,
            "--integrator" => {
                integrator = match text("--integrator")?.as_str() {
                    "euler" => MjcfIntegrator::Euler,
                    "implicitfast" => MjcfIntegrator::ImplicitFast,
                    other => {
                        return Err(format!(
                            "--integrator: `{other}` is not one of euler, implicitfast"
                        ))
                    }
                }
            }
            "--cone" => {
                setup.cone = match text("--cone")?.as_str() {
                    "elliptic" => ConeKind::Elliptic,
                    "pyramidal" => ConeKind::Pyramidal,
                    other => {
                        return Err(format!(
                            "--cone: `{other}` is not one of elliptic, pyramidal"
                        ))
                    }
                }
            }
            "--gains" => {
                setup.gains = match text("--gains")?.as_str() {
                    "comparison" => GainSet::MujocoComparison,
                    "rl" => GainSet::Rl,
                    other => {
                        return Err(format!("--gains: `{other}` is not one of comparison, rl"))
                    }
                }
            }
            "-h" | "--help" => return Err(USAGE.into()),
            other => return Err(format!("unknown argument `{other}` (try --help)")),
        }
    }
    let robot = robot.ok_or("--robot is required (g1 or h1_2)")?;
    if robot != "g1" && robot != "h1_2" {
        return Err(format!("--robot: `{robot}` is not one of g1, h1_2"));
    }
    let out = out.ok_or("--out is required (the MJCF file to write)")?;
    if setup.dt <= 0.0 {
        return Err(format!("--dt must be > 0, got {}", setup.dt));
    }
    if setup.gains_scale < 0.0 {
        return Err(format!(
            "--gains-scale must be >= 0, got {}",
            setup.gains_scale
        ));
    }
    if setup.armature < 0.0 {
        return Err(format!("--armature must be >= 0, got {}", setup.armature));
    }
    Ok(Options {
        robot,
        out,
        setup,
        integrator,
    })
}

fn run(o: &Options) -> Result<(), String> {
    let spec = match o.robot.as_str() {
        "g1" => hafo::robots::g1_29dof(),
        _ => hafo::robots::h1_2(),
    };
    let sim = sim_model(&spec, &o.setup).map_err(|e| e.to_string())?;
    let options = MjcfOptions::default()
        .with_integrator(o.integrator)
        .with_base_height(spec.default_base_height);
    let xml = to_mjcf(&sim, &options).map_err(|e| e.to_string())?;
    std::fs::write(&o.out, &xml).map_err(|e| format!("cannot write {}: {e}", o.out.display()))?;
    println!(
        "wrote {} ({} bodies, {} geoms, {} motors)",
        o.out.display(),
        sim.model.njoints() - 1,
        sim.shapes.len() + sim.env.len(),
        sim.actuators.len()
    );
    Ok(())
}

fn main() -> ExitCode {
    match parse().and_then(|o| run(&o)) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("export_mjcf: {e}");
            ExitCode::from(2)
        }
    }
}
