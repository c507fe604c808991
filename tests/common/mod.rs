//! Helpers shared by the glue's integration tests.

use std::path::Path;

use hafo::env::{ForceSetup, HafoEnvConfig, HafoG1Env, ImitationConfig, RandomizationConfig};
use hafo::ppo::{Runner, RunnerConfig, StepBuffers, VecEnv};
use hafo::presets::Preset;

/// A quiet configuration: no randomisation, no forces, no reset noise, α = 1 from the start.
pub fn quiet(n: usize) -> HafoEnvConfig {
    let mut c = HafoEnvConfig {
        num_envs: n,
        randomization: RandomizationConfig {
            enabled: false,
            ..RandomizationConfig::default()
        },
        forces: ForceSetup::disabled(),
        ..HafoEnvConfig::default()
    };
    c.reset.lower_dof_scale = (1.0, 1.0);
    c.reset.root_velocity = 0.0;
    c.imitation = ImitationConfig::full();
    c
}

/// An environment built from `cfg` and reset, with its step buffers.
pub fn started(cfg: HafoEnvConfig) -> (HafoG1Env, StepBuffers) {
    let mut env = HafoG1Env::new(cfg).unwrap();
    let mut out = StepBuffers::new(env.spec());
    env.reset(&mut out).unwrap();
    (env, out)
}

/// Trains the `cpu` preset on 2 environments with [32, 16] networks for one 8-step iteration, exporting
/// `policy.json` + `policy.safetensors` into `dir`; returns the environment configuration it trained with.
/// (Not every test file that includes this module uses it.)
#[allow(dead_code)]
pub fn tiny_trained_policy(dir: &Path) -> HafoEnvConfig {
    let mut cfg = Preset::Cpu.configs(2, 1);
    cfg.train.ppo.num_steps_per_env = 8;
    cfg.train.ppo.num_mini_batches = 2;
    for a in &mut cfg.train.agents {
        a.actor_hidden = vec![32, 16];
        a.critic_hidden = vec![32, 16];
    }
    let env_cfg = cfg.env.clone();
    let env = HafoG1Env::new(cfg.env).unwrap();
    let runner_cfg = RunnerConfig {
        log_dir: Some(dir.to_path_buf()),
        print_interval: 0,
        ..RunnerConfig::default()
    };
    let mut runner = Runner::new(env, cfg.train, runner_cfg).unwrap();
    runner.learn(1).unwrap();
    env_cfg
}
