//! Helpers shared by the glue's integration tests.

use std::path::Path;

use hafo::env::{ForceSetup, HafoEnvConfig, HafoG1Env, ImitationConfig, RandomizationConfig};
use hafo::ppo::{Runner, RunnerConfig, StepBuffers, VecEnv};
use hafo::presets::Preset;
use hafo::variant::{Variant, VARIANT_LABEL};

/// A quiet configuration: no randomisation, no forces, no reset noise, α = 1 from the start.
#[allow(dead_code)]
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
#[allow(dead_code)]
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
    tiny_trained_variant(dir, Variant::Hafo)
}

/// As [`tiny_trained_policy`], for training variant `variant` (applied as `train_g1 --variant` does, and recorded
/// in the export and the checkpoint `dir/checkpoint_1.safetensors`).
#[allow(dead_code)]
pub fn tiny_trained_variant(dir: &Path, variant: Variant) -> HafoEnvConfig {
    let (mut runner, env_cfg) = tiny_runner(Some(dir), variant);
    runner.learn(1).unwrap();
    env_cfg
}

/// The runner [`tiny_trained_variant`] trains (2 environments, [32, 16] networks, 8 steps per iteration), logging
/// into `dir` if given, and its environment configuration.
#[allow(dead_code)]
pub fn tiny_runner(dir: Option<&Path>, variant: Variant) -> (Runner<HafoG1Env>, HafoEnvConfig) {
    let mut cfg = Preset::Cpu.configs(2, 1);
    cfg.train.ppo.num_steps_per_env = 8;
    cfg.train.ppo.num_mini_batches = 2;
    for a in &mut cfg.train.agents {
        a.actor_hidden = vec![32, 16];
        a.critic_hidden = vec![32, 16];
    }
    variant.apply(&mut cfg);
    let env_cfg = cfg.env.clone();
    let env = HafoG1Env::new(cfg.env).unwrap();
    let runner_cfg = RunnerConfig {
        log_dir: dir.map(Path::to_path_buf),
        print_interval: 0,
        labels: [(VARIANT_LABEL.to_string(), variant.name().to_string())].into(),
        ..RunnerConfig::default()
    };
    (Runner::new(env, cfg.train, runner_cfg).unwrap(), env_cfg)
}

/// The binary of example `name` (of this package or another workspace member): `cargo build --example name`
/// is run once per process with the profile and into the target folder the test binary was built with (a
/// no-op when `cargo test` already built it, as it builds every example), so the binary is never stale; then
/// it is read from `target/<profile>/examples/`. (The same way as `tests/report_smoke.rs` on main.)
#[allow(dead_code)]
pub fn example_binary(name: &str) -> std::path::PathBuf {
    use std::path::PathBuf;
    use std::sync::Mutex;
    static BUILT: Mutex<Vec<String>> = Mutex::new(Vec::new());
    // CARGO_TARGET_TMPDIR is <target>/tmp, whatever --target-dir or CARGO_TARGET_DIR said.
    let target = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .parent()
        .expect("CARGO_TARGET_TMPDIR is target/tmp")
        .to_path_buf();
    // target/<profile dir>/deps/<test binary>
    let exe = std::env::current_exe().expect("the test binary's path");
    let profile_dir = exe
        .parent()
        .and_then(|deps| deps.parent())
        .expect("target/<profile>/deps")
        .to_path_buf();
    let bin = profile_dir
        .join("examples")
        .join(format!("{name}{}", std::env::consts::EXE_SUFFIX));
    let mut built = BUILT.lock().unwrap_or_else(|e| e.into_inner());
    if !built.iter().any(|b| b == name) {
        // `cargo test` builds with the `test` profile into target/debug, `--release` into target/release.
        let profile = match profile_dir.file_name().and_then(|f| f.to_str()) {
            Some("debug") | None => "test".to_owned(),
            Some(other) => other.to_owned(),
        };
        let cargo = std::env::var_os("CARGO").unwrap_or_else(|| env!("CARGO").into());
        let status = std::process::Command::new(cargo)
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .args([
                "build",
                "--quiet",
                "--workspace",
                "--example",
                name,
                "--profile",
                &profile,
            ])
            .arg("--target-dir")
            .arg(&target)
            .status()
            .expect("cargo runs");
        assert!(status.success(), "cargo build --example {name} failed");
        built.push(name.to_owned());
    }
    assert!(bin.is_file(), "{} not found", bin.display());
    bin
}

/// How many times more cases the mutation, kill and soak tests run: 10 when the environment variable
/// `HAFO_LONG_TESTS` is set (to anything but `0` or nothing), 1 otherwise (CI).
#[allow(dead_code)]
pub fn long_factor() -> u32 {
    match std::env::var("HAFO_LONG_TESTS") {
        Ok(v) if !v.is_empty() && v != "0" => 10,
        _ => 1,
    }
}
