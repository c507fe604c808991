//! Runs the HAFO paper's simulation protocols (Table 1 hand loads, Table 2 suspension, Figure 4 thrusts) on a
//! policy exported by `train_g1`, on the policy shipped in `policies/g1_hafo/`, or on the zero-action baseline:
//!
//! `cargo run --release --example evaluate_g1 -- [--policy runs/train_g1/policy.json | --zero-actions]
//! [--protocol hand-loads|suspension|thrust|none|all] [--envs N] [--seconds T] [--seed S] [--threads K]
//! [--alpha A] [--random-directions] [--motions PATH]`
//!
//! Without `--policy` the shipped policy is evaluated; `--zero-actions` sets every action to zero (legs at the
//! default pose, arms open-loop on the reference). The environment configuration is read from `env_config.json`
//! beside the policy; `--motions PATH` plays arm motions from a file or folder (docs/reproducing.md, "Arm
//! motions") instead of the motions or sinusoids recorded there. Output: one line per case, `protocol case metric=mean±std ...` (docs/reproducing.md
//! explains the metrics).

use std::path::PathBuf;

use hafo::env::HafoEnvConfig;
use hafo::eval::{
    hand_loads, suspension, thrust_tolerance, CaseResult, Controller, EvalConfig, ExportedPolicy,
    HandForceDirection, MeanStd, ThrustMode, ZeroActions,
};
use hafo::motion::MotionConfig;

/// The policy shipped with the repository.
const SHIPPED: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/policies/g1_hafo/policy.json");

struct Args {
    policy: Option<PathBuf>,
    zero: bool,
    protocol: String,
    envs: usize,
    seconds: f64,
    seed: u64,
    threads: usize,
    random_directions: bool,
    alpha: f64,
    motions: Option<PathBuf>,
}

fn parse_args() -> Result<Args, String> {
    let mut a = Args {
        policy: None,
        zero: false,
        protocol: "all".into(),
        envs: 16,
        seconds: 10.0,
        seed: 1,
        threads: std::thread::available_parallelism().map_or(1, |n| n.get()),
        random_directions: false,
        alpha: 1.0,
        motions: None,
    };
    let argv: Vec<String> = std::env::args().skip(1).collect();
    let mut it = argv.iter();
    while let Some(flag) = it.next() {
        if flag == "--random-directions" {
            a.random_directions = true;
            continue;
        }
        if flag == "--zero-actions" {
            a.zero = true;
            continue;
        }
        let value = it
            .next()
            .ok_or_else(|| format!("{flag} needs a value"))?
            .clone();
        let int = |v: &str| v.parse::<u64>().map_err(|e| format!("{flag} {v}: {e}"));
        match flag.as_str() {
            "--policy" => a.policy = Some(PathBuf::from(value)),
            "--protocol" => a.protocol = value,
            "--envs" => a.envs = int(&value)? as usize,
            "--seconds" => {
                a.seconds = value
                    .parse()
                    .map_err(|e| format!("--seconds {value}: {e}"))?
            }
            "--seed" => a.seed = int(&value)?,
            "--alpha" => {
                a.alpha = value
                    .parse()
                    .map_err(|e| format!("--alpha {value}: {e}"))?
            }
            "--threads" => a.threads = int(&value)? as usize,
            "--motions" => a.motions = Some(PathBuf::from(value)),
            other => {
                return Err(format!(
                    "unknown flag {other} (use --policy --zero-actions --protocol --envs --seconds --seed --threads --alpha --random-directions --motions)"
                ))
            }
        }
    }
    if a.envs == 0 || a.threads == 0 {
        return Err("--envs and --threads must be at least 1".into());
    }
    if !(a.seconds.is_finite() && a.seconds > 0.0) {
        return Err(format!("--seconds {}: need a finite number > 0", a.seconds));
    }
    let settle = EvalConfig::default().settle_s;
    if a.seconds <= settle {
        return Err(format!(
            "--seconds {}: need more than the {settle} s the metrics skip while the robot settles",
            a.seconds
        ));
    }
    if !(0.0..=1.0).contains(&a.alpha) {
        return Err(format!("--alpha {}: need a number in [0, 1]", a.alpha));
    }
    if !["hand-loads", "suspension", "thrust", "none", "all"].contains(&a.protocol.as_str()) {
        return Err(format!(
            "--protocol {}: use hand-loads, suspension, thrust, none or all",
            a.protocol
        ));
    }
    Ok(a)
}

/// `mean±std`, or `n/a` when no episode reached the measured window.
fn stat(s: &MeanStd) -> String {
    if s.count == 0 {
        "n/a".into()
    } else {
        format!("{:.3}±{:.3}", s.mean, s.std)
    }
}

fn line(protocol: &str, case: &str, r: &CaseResult) {
    println!(
        "{protocol} {case} e_upper_rad={} e_vel={} delta_a={} fell={:.2} fall_time_s={} episodes={}",
        stat(&r.e_upper),
        stat(&r.e_vel),
        stat(&r.action_rate),
        r.fall_fraction,
        stat(&r.fall_time),
        r.episodes.len()
    );
}

fn main() -> std::process::ExitCode {
    match run() {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("evaluate_g1: {e}");
            std::process::ExitCode::from(2)
        }
    }
}

fn run() -> Result<(), Box<dyn std::error::Error>> {
    let args = parse_args()?;
    if args.zero && args.policy.is_some() {
        return Err("--zero-actions and --policy exclude each other".into());
    }
    let policy = match (&args.policy, args.zero) {
        (Some(p), _) => Some(p.clone()),
        (None, false) => {
            let shipped = PathBuf::from(SHIPPED);
            if !shipped.exists() {
                return Err(format!(
                    "no shipped policy at {SHIPPED} yet: pass --policy PATH (a train_g1 export) or --zero-actions"
                )
                .into());
            }
            Some(shipped)
        }
        (None, true) => None,
    };
    let mut env = HafoEnvConfig::default();
    let mut controller: Box<dyn Controller> = match &policy {
        Some(p) => {
            let env_file = p.with_file_name("env_config.json");
            if env_file.exists() {
                env = serde_json::from_str(&std::fs::read_to_string(&env_file)?)?;
                println!("# environment configuration: {}", env_file.display());
            }
            println!("# policy: {}", p.display());
            Box::new(ExportedPolicy::load(p)?)
        }
        None => {
            println!("# policy: none (zero actions: default legs, open-loop arms)");
            Box::new(ZeroActions)
        }
    };
    // Arm motions: the flag's path (with the recorded filter settings, if any), else what env_config.json says.
    if let Some(path) = &args.motions {
        let recorded = env.motions.take().unwrap_or_default();
        env.motions = Some(MotionConfig {
            path: path.clone(),
            ..recorded
        });
    }
    match &env.motions {
        Some(m) => println!("# arm motions: {}", m.path.display()),
        None => println!("# arm motions: random sinusoids (no --motions)"),
    }
    let cfg = EvalConfig {
        num_envs: args.envs,
        seconds: args.seconds,
        seed: args.seed,
        threads: args.threads,
        alpha: args.alpha,
        env,
        ..EvalConfig::default()
    };
    cfg.validate()?;
    let all = args.protocol == "all";
    if all || args.protocol == "hand-loads" {
        let dir = if args.random_directions {
            HandForceDirection::Random
        } else {
            HandForceDirection::Down
        };
        for (f, r) in hand_loads(controller.as_mut(), &cfg, &[10.0, 30.0, 50.0], dir)? {
            line("table1", &format!("hand_force_{f}N"), &r);
        }
    }
    if args.protocol == "none" {
        // No external force at all: the Table 1 set-up at 0 N (what the policy does on its own).
        for (_, r) in hand_loads(controller.as_mut(), &cfg, &[0.0], HandForceDirection::Down)? {
            line("none", "no_force", &r);
        }
    }
    if all || args.protocol == "suspension" {
        let r = suspension(controller.as_mut(), &cfg)?;
        line("table2", "suspension", &r);
    }
    if all || args.protocol == "thrust" {
        let magnitudes: Vec<f64> = (1..=12).map(|k| 25.0 * k as f64).collect();
        for (name, mode) in [
            ("sustained", ThrustMode::Sustained),
            ("transient_1s", ThrustMode::Transient(1.0)),
        ] {
            let res = thrust_tolerance(controller.as_mut(), &cfg, 8, &magnitudes, mode)?;
            let cells: Vec<String> = res
                .iter()
                .map(|d| format!("{:.0}deg={:.0}N", d.direction_deg, d.max_survived_n))
                .collect();
            let early: usize = res.iter().map(|d| d.fell_before_thrust).sum();
            println!(
                "figure4 {name} max_survived {} fell_before_thrust={early}/{}",
                cells.join(" "),
                8 * magnitudes.len()
            );
        }
    }
    Ok(())
}
