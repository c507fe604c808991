//! Runs the HAFO paper's simulation protocols (Table 1 hand loads, Table 2 suspension, Figure 4 thrusts) on
//! policies exported by `train_g1`, on the policy shipped in `policies/g1_hafo/`, or on the zero-action baseline,
//! and optionally writes a report of them the way the paper shows them:
//!
//! `cargo run --release --example evaluate_g1 -- [--policy runs/train_g1/policy.json]... [--zero-actions]
//! [--protocol hand-loads|suspension|thrust|none|all] [--envs N] [--seconds T] [--seed S] [--threads K]
//! [--alpha A] [--hand-ramp S] [--random-directions] [--motions PATH] [--report DIR] [--font TTF]`
//!
//! Without `--policy` or `--zero-actions` the shipped policy is evaluated. `--policy` may be repeated, and
//! `--zero-actions` (every action zero: legs at the default pose, arms open-loop on the reference) added, to
//! evaluate several side by side. Each policy's environment configuration is read from `env_config.json` beside
//! it; `--motions PATH` plays arm motions from a file or folder (docs/reproducing.md, "Arm motions") instead of
//! the motions or sinusoids recorded there. Every training variant (`train_g1 --variant`, recorded in `policy.json`)
//! is evaluated the same way: a lower-body-only policy's arms follow the reference open-loop. `--hand-ramp S` (default 2, the settling time) is the time over
//! which the Table 1 hand loads rise from zero; 0 applies them as a step at the reset. Output: one line per case, `protocol case metric=mean±std ...`
//! (docs/reproducing.md explains the metrics). `--report DIR` also writes `DIR/report.md` (the paper's Tables 1
//! and 2 and Figure 4 as markdown tables, a column per policy beside the paper's numbers) and its PNG figures,
//! whose text uses the TrueType font `--font` (default DejaVu Sans, `fonts-dejavu-core`); see
//! docs/reproducing.md, "Report".

use std::path::PathBuf;

use hafo::env::HafoEnvConfig;
use hafo::eval::{Controller, EvalConfig, ExportedPolicy, HandForceDirection, ZeroActions};
use hafo::motion::MotionConfig;
use hafo::report::{
    evaluate, git_commit, make_unique, policy_name, policy_variant, shell_command, Protocols,
    ReportSettings, ReportWriter,
};

/// The policy shipped with the repository.
const SHIPPED: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/policies/g1_hafo/policy.json");

struct Args {
    policies: Vec<PathBuf>,
    zero: bool,
    protocol: String,
    envs: usize,
    seconds: f64,
    seed: u64,
    threads: usize,
    random_directions: bool,
    alpha: f64,
    hand_ramp_s: f64,
    motions: Option<PathBuf>,
    report: Option<PathBuf>,
    font: PathBuf,
}

fn parse_args(argv: &[String]) -> Result<Args, String> {
    let mut a = Args {
        policies: Vec::new(),
        zero: false,
        protocol: "all".into(),
        envs: 16,
        seconds: 10.0,
        seed: 1,
        threads: std::thread::available_parallelism().map_or(1, |n| n.get()),
        random_directions: false,
        alpha: 1.0,
        hand_ramp_s: EvalConfig::default().hand_ramp_s,
        motions: None,
        report: None,
        font: PathBuf::from(hafo::plot::DEFAULT_FONT),
    };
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
            "--policy" => a.policies.push(PathBuf::from(value)),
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
            "--hand-ramp" => {
                a.hand_ramp_s = value
                    .parse()
                    .map_err(|e| format!("--hand-ramp {value}: {e}"))?
            }
            "--threads" => a.threads = int(&value)? as usize,
            "--motions" => a.motions = Some(PathBuf::from(value)),
            "--report" => a.report = Some(PathBuf::from(value)),
            "--font" => a.font = PathBuf::from(value),
            other => {
                return Err(format!(
                    "unknown flag {other} (use --policy --zero-actions --protocol --envs --seconds --seed --threads \
                     --alpha --hand-ramp --random-directions --motions --report --font)"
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
    if !(a.hand_ramp_s.is_finite() && a.hand_ramp_s >= 0.0) {
        return Err(format!(
            "--hand-ramp {}: need a finite number >= 0",
            a.hand_ramp_s
        ));
    }
    if !["hand-loads", "suspension", "thrust", "none", "all"].contains(&a.protocol.as_str()) {
        return Err(format!(
            "--protocol {}: use hand-loads, suspension, thrust, none or all",
            a.protocol
        ));
    }
    Ok(a)
}

/// What to evaluate: a policy export, or the zero-action baseline.
enum Subject {
    Policy(PathBuf),
    Zero,
}

fn main() -> std::process::ExitCode {
    match run() {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("evaluate_g1: {e}");
            std::process::ExitCode::FAILURE
        }
    }
}

fn run() -> Result<(), Box<dyn std::error::Error>> {
    let argv: Vec<String> = std::env::args().skip(1).collect();
    let args = parse_args(&argv)?;
    let mut protocols = Protocols::named(&args.protocol)?;
    if args.random_directions {
        protocols.hand_force_direction = HandForceDirection::Random;
    }
    let mut subjects: Vec<Subject> = args.policies.iter().cloned().map(Subject::Policy).collect();
    if args.zero {
        subjects.push(Subject::Zero);
    }
    if subjects.is_empty() {
        let shipped = PathBuf::from(SHIPPED);
        if !shipped.exists() {
            return Err(format!(
                "no shipped policy at {SHIPPED} yet: pass --policy PATH (a train_g1 export) or --zero-actions"
            )
            .into());
        }
        subjects.push(Subject::Policy(shipped));
    }
    // The report folder and the font are checked before the (long) evaluation.
    let writer = args
        .report
        .as_ref()
        .map(|dir| ReportWriter::prepare(dir, &args.font))
        .transpose()?;
    let mut names: Vec<String> = subjects
        .iter()
        .map(|s| match s {
            Subject::Policy(p) => policy_name(p),
            Subject::Zero => "zero-actions".into(),
        })
        .collect();
    make_unique(&mut names);
    let mut cfg = EvalConfig {
        num_envs: args.envs,
        seconds: args.seconds,
        seed: args.seed,
        threads: args.threads,
        alpha: args.alpha,
        hand_ramp_s: args.hand_ramp_s,
        ..EvalConfig::default()
    };
    cfg.validate()?;
    let mut results = Vec::new();
    for (subject, name) in subjects.iter().zip(&names) {
        let mut env = HafoEnvConfig::default();
        let mut notes = Vec::new();
        let (mut controller, source): (Box<dyn Controller>, String) = match subject {
            Subject::Policy(p) => {
                let env_file = p.with_file_name("env_config.json");
                if env_file.exists() {
                    env = serde_json::from_str(&std::fs::read_to_string(&env_file)?)
                        .map_err(|e| format!("{}: {e}", env_file.display()))?;
                    println!("# environment configuration: {}", env_file.display());
                    notes.push(format!("environment configuration: {}", env_file.display()));
                }
                let policy = ExportedPolicy::load(p)?;
                let v = policy.variant();
                println!(
                    "# policy: {} (training variant {v}: the paper's {})",
                    p.display(),
                    v.paper_row()
                );
                notes.push(format!(
                    "training variant: {v} (the paper's {})",
                    v.paper_row()
                ));
                (Box::new(policy), p.display().to_string())
            }
            Subject::Zero => {
                println!("# policy: none (zero actions: default legs, open-loop arms)");
                (
                    Box::new(ZeroActions),
                    "zero actions (default legs, open-loop arms)".into(),
                )
            }
        };
        // Arm motions: the flag's path (with the recorded filter settings, if any), else what env_config.json
        // says.
        if let Some(path) = &args.motions {
            let recorded = env.motions.take().unwrap_or_default();
            env.motions = Some(MotionConfig {
                path: path.clone(),
                ..recorded
            });
        }
        let motions = match &env.motions {
            Some(m) => format!("arm motions: {}", m.path.display()),
            None => "arm motions: random sinusoids (no --motions)".into(),
        };
        println!("# {motions}");
        notes.push(motions);
        cfg.env = env;
        let mut r = evaluate(
            controller.as_mut(),
            &cfg,
            &protocols,
            name,
            &source,
            |line| println!("{line}"),
        )?;
        r.notes = notes;
        if let Subject::Policy(p) = subject {
            r.variant = policy_variant(p);
        }
        results.push(r);
    }
    if let Some(writer) = writer {
        let mut command = vec!["cargo run --release --example evaluate_g1 --".to_string()];
        command.push(shell_command(&argv));
        let settings = ReportSettings {
            command: command.join(" "),
            commit: git_commit(env!("CARGO_MANIFEST_DIR").as_ref()),
            eval: cfg,
            protocols,
        };
        let files = writer.write(&settings, &results)?;
        println!("# report: {}", files.markdown.display());
        for f in &files.figures {
            println!("# figure: {}", f.display());
        }
    }
    Ok(())
}
