//! Helpers shared by the glue's integration tests.

use hafo::env::{ForceSetup, HafoEnvConfig, HafoG1Env, ImitationConfig, RandomizationConfig};
use hafo::ppo::{StepBuffers, VecEnv};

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
