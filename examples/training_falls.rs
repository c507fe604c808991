//! Where a policy falls under its own training conditions. The evaluation protocols switch the training
//! disturbances off; this runs the policy in the environment configuration it was trained with (its
//! `env_config.json`: spring-damper schedule and gate, hand loads, velocity pushes, thrust pulses, domain
//! randomisation, training commands and reset), at a fixed force level and α, once as trained and once with
//! each part taken away, and prints the fraction of episodes that fell and when:
//!
//! `cargo run --release --example training_falls -- [--policy runs/train_g1/policy.json] [--level L]
//! [--alpha A] [--envs N] [--seconds T] [--seed S] [--threads K] [--noise S_lower[,S_upper]] [--cases a,b]`
//!
//! `--noise` adds Gaussian noise of that σ to each agent's actions (the policy's means), as the training rollouts
//! sample them: the falls of the stochastic training episodes beside those of the deployed means. `--cases`
//! runs only the named cases.
//!
//! Without `--policy` the shipped policy is run. Defaults: level 1, α 1, 64 episodes of 10 s per case. Each case
//! uses the same seeds, so the cases differ only in what was taken away. Output: one line per case,
//! `training_falls case fell=F fall_time_s=mean±std episodes=N`.

use std::path::PathBuf;

use hafo::env::{HafoEnvConfig, NUM_JOINTS, NUM_LOWER};
use hafo::error::HafoError;
use hafo::eval::{run_episodes, CaseResult, Controller, EvalConfig, ExportedPolicy};
use hafo::forces::{CurriculumConfig, CurriculumRule};
use hafo::ppo::Rng;

/// The policy shipped with the repository.
const SHIPPED: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/policies/g1_hafo/policy.json");

struct Args {
    policy: PathBuf,
    level: f64,
    alpha: f64,
    envs: usize,
    seconds: f64,
    seed: u64,
    threads: usize,
    /// Action noise σ of the lower and the upper body.
    noise: [f64; 2],
    cases: Option<Vec<String>>,
}

/// A policy's means plus Gaussian noise per agent, as a training rollout samples its actions.
struct Noisy {
    policy: ExportedPolicy,
    sigma: [f32; 2],
    rng: Rng,
    eps: Vec<f32>,
}

impl Controller for Noisy {
    fn act(&mut self, actor: &[f32], critic: &[f32], actions: &mut [f32]) -> Result<(), HafoError> {
        self.policy.act(actor, critic, actions)?;
        self.eps.resize(actions.len(), 0.0);
        self.rng.fill_normal(&mut self.eps);
        for (k, (a, e)) in actions.iter_mut().zip(&self.eps).enumerate() {
            let agent = usize::from(k % NUM_JOINTS >= NUM_LOWER);
            *a += self.sigma[agent] * e;
        }
        Ok(())
    }
}

fn parse_args(argv: &[String]) -> Result<Args, String> {
    let mut a = Args {
        policy: PathBuf::from(SHIPPED),
        level: 1.0,
        alpha: 1.0,
        envs: 64,
        seconds: 10.0,
        seed: 1,
        threads: std::thread::available_parallelism().map_or(1, |n| n.get()),
        noise: [0.0; 2],
        cases: None,
    };
    let mut it = argv.iter();
    while let Some(flag) = it.next() {
        let value = it
            .next()
            .ok_or_else(|| format!("{flag} needs a value"))?
            .clone();
        let int = |v: &str| v.parse::<u64>().map_err(|e| format!("{flag} {v}: {e}"));
        let float = |v: &str| v.parse::<f64>().map_err(|e| format!("{flag} {v}: {e}"));
        match flag.as_str() {
            "--policy" => a.policy = PathBuf::from(value),
            "--level" => a.level = float(&value)?,
            "--alpha" => a.alpha = float(&value)?,
            "--envs" => a.envs = int(&value)? as usize,
            "--seconds" => a.seconds = float(&value)?,
            "--seed" => a.seed = int(&value)?,
            "--threads" => a.threads = int(&value)? as usize,
            "--noise" => {
                let v = value.split(',').map(float).collect::<Result<Vec<_>, _>>()?;
                if v.is_empty() || v.len() > 2 || v.iter().any(|x| !(x.is_finite() && *x >= 0.0)) {
                    return Err(format!("--noise {value}: need one or two numbers >= 0"));
                }
                a.noise = [v[0], *v.last().unwrap_or(&v[0])];
            }
            "--cases" => a.cases = Some(value.split(',').map(str::to_owned).collect()),
            other => {
                return Err(format!(
                    "unknown flag {other} (use --policy --level --alpha --envs --seconds --seed --threads --noise --cases)"
                ))
            }
        }
    }
    if !(0.0..=1.0).contains(&a.level) {
        return Err(format!("--level {}: need a number in [0, 1]", a.level));
    }
    if !(0.0..=1.0).contains(&a.alpha) {
        return Err(format!("--alpha {}: need a number in [0, 1]", a.alpha));
    }
    if a.envs == 0 || a.threads == 0 {
        return Err("--envs and --threads must be at least 1".into());
    }
    if !(a.seconds.is_finite() && a.seconds > 0.0) {
        return Err(format!("--seconds {}: need a finite number > 0", a.seconds));
    }
    Ok(a)
}

/// What a case takes away from the training configuration.
type TakeAway = fn(&mut HafoEnvConfig);

/// The cases: a name and what each takes away from the training configuration.
fn cases() -> Vec<(&'static str, TakeAway)> {
    vec![
        ("as_trained", |_| {}),
        ("no_spring", |e| e.forces.spring_enabled = false),
        ("spring_every_episode", |e| {
            e.forces.spring_episode_probability = 1.0;
        }),
        ("no_hand_loads", |e| e.forces.hand_loads_enabled = false),
        ("no_velocity_pushes", |e| e.forces.push_enabled = false),
        ("no_thrust_pulses", |e| e.forces.thrust_enabled = false),
        ("no_randomisation", |e| e.randomization.enabled = false),
        ("standing_commands", |e| e.commands.stand_probability = 1.0),
        ("still_reset", |e| {
            e.reset.lower_dof_scale = (1.0, 1.0);
            e.reset.root_velocity = 0.0;
        }),
        ("no_forces", |e| {
            e.forces.spring_enabled = false;
            e.forces.hand_loads_enabled = false;
            e.forces.push_enabled = false;
            e.forces.thrust_enabled = false;
        }),
    ]
}

fn main() -> std::process::ExitCode {
    match run() {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("training_falls: {e}");
            std::process::ExitCode::from(2)
        }
    }
}

fn run() -> Result<(), Box<dyn std::error::Error>> {
    let argv: Vec<String> = std::env::args().skip(1).collect();
    let args = parse_args(&argv)?;
    let env_file = args.policy.with_file_name("env_config.json");
    let bad = |e: String| {
        format!(
            "--policy {}: its environment configuration {}: {e}",
            args.policy.display(),
            env_file.display()
        )
    };
    let text = std::fs::read_to_string(&env_file).map_err(|e| bad(e.to_string()))?;
    let trained: HafoEnvConfig = serde_json::from_str(&text).map_err(|e| bad(e.to_string()))?;
    let policy = ExportedPolicy::load(&args.policy)
        .map_err(|e| format!("--policy {}: {e}", args.policy.display()))?;
    let mut policy = Noisy {
        policy,
        sigma: args.noise.map(|x| x as f32),
        rng: Rng::with_stream(args.seed, 0x6e6f697365),
        eps: Vec::new(),
    };
    let known: Vec<&str> = cases().iter().map(|c| c.0).collect();
    if let Some(c) = args
        .cases
        .iter()
        .flatten()
        .find(|c| !known.contains(&c.as_str()))
    {
        return Err(format!("--cases: unknown case {c} (cases: {})", known.join(", ")).into());
    }
    println!("# policy: {}", args.policy.display());
    println!(
        "# training conditions of {} at force level {} and α {}, {} episodes of {} s per case, action noise σ {:?}",
        env_file.display(),
        args.level,
        args.alpha,
        args.envs,
        args.seconds,
        args.noise
    );
    let cfg = EvalConfig {
        num_envs: args.envs,
        seconds: args.seconds,
        seed: args.seed,
        threads: args.threads,
        alpha: args.alpha,
        // Falls count from the first step; the tracking metrics this skips are not printed.
        settle_s: 0.0,
        env: trained.clone(),
        ..EvalConfig::default()
    };
    let scenarios = vec![hafo::env::Scenario::default(); args.envs];
    for (name, take_away) in cases() {
        if args
            .cases
            .as_ref()
            .is_some_and(|c| !c.iter().any(|x| x == name))
        {
            continue;
        }
        let level = args.level;
        let setup = |e: &mut HafoEnvConfig| {
            // The evaluation set-up switched these off: back to the training's, at a fixed level.
            e.forces = trained.forces.clone();
            e.forces.curriculum = CurriculumConfig {
                initial_level: level,
                rule: CurriculumRule::Fixed,
            };
            e.randomization = trained.randomization;
            e.reference.static_probability = trained.reference.static_probability;
            take_away(e);
        };
        let r = CaseResult::of(run_episodes(&mut policy, &cfg, &scenarios, setup)?);
        println!(
            "training_falls {name} fell={:.2} fall_time_s={:.2}±{:.2} episodes={}",
            r.fall_fraction,
            r.fall_time.mean,
            r.fall_time.std,
            r.episodes.len()
        );
    }
    Ok(())
}
