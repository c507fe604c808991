//! Shared training/evaluation code of the point-mass examples.

use hafo_ppo::envs::{PointMassConfig, PointMassEnv};
use hafo_ppo::{NetworkConfig, PpoConfig, Runner, RunnerConfig, TrainConfig};

/// Solved threshold: mean return over 256 fresh episodes of the deterministic policy.
/// Doing nothing scores about −5.4, the PD law about −1.2.
pub const THRESHOLD: f64 = -1.6;

/// Parses `--iterations N`, `--threads N`, `--log-dir DIR` (all optional); anything else is an error.
pub fn args(
    default_iterations: usize,
) -> Result<(usize, usize, Option<std::path::PathBuf>), String> {
    let argv: Vec<String> = std::env::args().skip(1).collect();
    let (mut iterations, mut threads, mut log_dir) = (default_iterations, 1, None);
    let mut it = argv.iter();
    while let Some(flag) = it.next() {
        let v = it.next().ok_or_else(|| format!("{flag} needs a value"))?;
        let count = || {
            v.parse::<usize>()
                .ok()
                .filter(|&n| n > 0)
                .ok_or_else(|| format!("{flag} {v}: need a whole number >= 1"))
        };
        match flag.as_str() {
            "--iterations" => iterations = count()?,
            "--threads" => threads = count()?,
            "--log-dir" => log_dir = Some(v.into()),
            other => {
                return Err(format!(
                    "unknown flag {other} (use --iterations N --threads N --log-dir DIR)"
                ))
            }
        }
    }
    Ok((iterations, threads, log_dir))
}

/// Trains on the point-mass task and prints the final line; exit code 1 if unsolved.
pub fn run(two_agents: bool) -> Result<(), Box<dyn std::error::Error>> {
    let (iterations, threads, log_dir) = args(150)?;
    let env_cfg = PointMassConfig {
        num_envs: 256,
        two_agents,
        seed: 5,
        ..Default::default()
    };
    let net = NetworkConfig {
        actor_hidden: vec![64, 64],
        critic_hidden: vec![64, 64],
        ..Default::default()
    };
    let agents = if two_agents { 2 } else { 1 };
    let train = TrainConfig {
        ppo: PpoConfig::default(),
        agents: vec![net; agents],
        threads,
        ..Default::default()
    };
    let runner_cfg = RunnerConfig {
        seed: 1,
        log_dir,
        save_interval: 50,
        print_interval: 10,
        ..Default::default()
    };
    let mut runner = Runner::new(PointMassEnv::new(env_cfg.clone()), train, runner_cfg)?;
    let pd = PointMassEnv::evaluate(
        &PointMassConfig {
            num_envs: 256,
            ..env_cfg.clone()
        },
        999,
        |obs, a| {
            for (o, a) in obs.chunks_exact(4).zip(a.chunks_exact_mut(2)) {
                a.copy_from_slice(&PointMassEnv::pd_action(o));
            }
        },
    );
    println!(
        "reference: PD controller return {pd:.3}, zero action return {:.3}",
        PointMassEnv::evaluate(
            &PointMassConfig {
                num_envs: 256,
                ..env_cfg.clone()
            },
            999,
            |_, a| a.fill(0.0)
        )
    );
    runner.learn(iterations)?;
    let ppo = &mut runner.ppo;
    let mut failure = None;
    let ret = PointMassEnv::evaluate(
        &PointMassConfig {
            num_envs: 256,
            ..env_cfg
        },
        999,
        |obs, actions| {
            let critic = vec![0.0; obs.len() * 2];
            if let Err(e) = ppo.act_inference(&[obs.to_vec(), critic], actions) {
                failure = Some(e);
            }
        },
    );
    if let Some(e) = failure {
        return Err(e.into());
    }
    let solved = ret > THRESHOLD;
    println!(
        "final_mean_return {ret:.3} threshold {THRESHOLD} {}",
        if solved { "solved" } else { "unsolved" }
    );
    if !solved {
        std::process::exit(1);
    }
    Ok(())
}
