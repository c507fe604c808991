//! Trains HAFO's two agents (lower body 15 actions, upper body 14) on the G1 environment with hafo-ppo:
//! `cargo run --release --example train_g1 [-- --envs N --iterations K --seed S --out DIR --resume CKPT]`.
//!
//! The built-in defaults (64 environments, 30 iterations of 24 steps) run in a few minutes on a 2-core CPU and
//! demonstrate the pipeline; they do not reproduce the paper's behaviour, which needs thousands of environments
//! and thousands of iterations (docs/reproducing.md).

use std::path::PathBuf;

use hafo::env::{HafoEnvConfig, HafoG1Env};
use hafo::ppo::{NetworkConfig, PpoConfig, Runner, RunnerConfig, TrainConfig};

/// Command-line options.
struct Args {
    envs: usize,
    iterations: usize,
    seed: u64,
    out: PathBuf,
    resume: Option<PathBuf>,
    threads: usize,
}

/// Parses `--flag value` pairs; unknown flags and bad values are errors.
fn parse_args() -> Result<Args, String> {
    let mut a = Args {
        envs: 64,
        iterations: 30,
        seed: 1,
        out: PathBuf::from("runs/train_g1"),
        resume: None,
        threads: std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    let argv: Vec<String> = std::env::args().skip(1).collect();
    let mut it = argv.iter();
    while let Some(flag) = it.next() {
        let value = it
            .next()
            .ok_or_else(|| format!("{flag} needs a value"))?
            .clone();
        let num = |v: &str| v.parse::<u64>().map_err(|e| format!("{flag} {v}: {e}"));
        match flag.as_str() {
            "--envs" => a.envs = num(&value)? as usize,
            "--iterations" => a.iterations = num(&value)? as usize,
            "--seed" => a.seed = num(&value)?,
            "--threads" => a.threads = num(&value)?.max(1) as usize,
            "--out" => a.out = PathBuf::from(value),
            "--resume" => a.resume = Some(PathBuf::from(value)),
            other => {
                return Err(format!(
                    "unknown flag {other} (use --envs --iterations --seed --threads --out --resume)"
                ))
            }
        }
    }
    Ok(a)
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args = parse_args()?;
    std::fs::create_dir_all(&args.out)?;
    let env_cfg = HafoEnvConfig {
        num_envs: args.envs,
        seed: args.seed,
        threads: args.threads,
        random_initial_episode_length: true,
        ..HafoEnvConfig::default()
    };
    std::fs::write(
        args.out.join("env_config.json"),
        serde_json::to_string_pretty(&env_cfg)?,
    )?;
    let env = HafoG1Env::new(env_cfg)?;
    // Table C.3: MLP [512, 256, 128], 24 steps per env, lr 1e-3, etc. (PpoConfig's defaults).
    let net = NetworkConfig {
        actor_hidden: vec![512, 256, 128],
        critic_hidden: vec![512, 256, 128],
        ..NetworkConfig::default()
    };
    // FALCON's initial action std per agent: 0.8 for the lower body, 0.6 for the upper body.
    let lower = NetworkConfig {
        init_std: 0.8,
        ..net.clone()
    };
    let upper = NetworkConfig {
        init_std: 0.6,
        ..net
    };
    let train = TrainConfig {
        ppo: PpoConfig::default(),
        agents: vec![lower, upper],
        threads: args.threads,
        ..TrainConfig::default()
    };
    let runner_cfg = RunnerConfig {
        seed: args.seed,
        log_dir: Some(args.out.clone()),
        save_interval: 10,
        print_interval: 1,
        ..RunnerConfig::default()
    };
    let mut runner = Runner::new(env, train, runner_cfg)?;
    if let Some(ckpt) = &args.resume {
        let env_restored = runner.load_checkpoint(ckpt)?;
        println!(
            "resumed from {} at iteration {} (environment state restored: {env_restored})",
            ckpt.display(),
            runner.iteration()
        );
    }
    let rows = runner.learn(args.iterations)?;
    let last = rows.last();
    let len = last.map_or(f64::NAN, |m| m.mean_episode_length);
    let ret = |k: usize| {
        last.and_then(|m| m.agents.get(k))
            .map_or(f64::NAN, |a| a.mean_step_reward)
    };
    println!(
        "final: iterations {} envs {} mean_episode_length {len:.1} mean_step_reward lower {:.4} upper {:.4} \
         sim_errors {} mean_force_level {:.3} (outputs in {})",
        runner.iteration(),
        args.envs,
        ret(0),
        ret(1),
        runner.env.sim_error_count(),
        runner.env.curriculum().mean_level(),
        args.out.display()
    );
    Ok(())
}
