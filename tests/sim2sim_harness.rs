//! The MuJoCo sim2sim harness (`python/sim2sim_mujoco.py`) against our evaluation: with zero actions and no
//! external force, the G1's fall times over 16 episodes agree in the two simulators (the harness's reset,
//! PD law, decimation and fall test against `hafo::eval`'s), and a freshly trained policy runs through the
//! harness's ONNX path on every protocol and prints `evaluate_g1`'s lines.
//!
//! Needs mujoco and onnxruntime (`python/requirements.txt`); `.ci/run` installs them and sets `HAFO_PYTHON`.
//! Without it the test writes the files, says loudly that MuJoCo was not run, and fails when `CI` is set.

use std::path::{Path, PathBuf};
use std::process::Command;

#[allow(dead_code)] // this file uses only the shared tiny policy
mod common;

use hafo::deploy::{export_onnx, DeploySpec};
use hafo::eval::{hand_loads, EvalConfig, HandForceDirection, ZeroActions};
use hafo::robots::mjcf::{to_mjcf, MjcfOptions};
use hafo::stand::{sim_model, StandSetup};

/// Largest allowed |Δ mean fall time| (s) between the simulators over 16 zero-action episodes each; the
/// episodes are different draws of the same reset distribution (fall times spread ≈ ±0.4 s, so the means
/// carry ≈ 0.1 s of sampling noise each).
const FALL_TIME_TOLERANCE_S: f64 = 0.3;

fn harness(python: &str, args: &[&str]) -> String {
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("python/sim2sim_mujoco.py");
    let out = Command::new(python)
        .arg(&script)
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("could not run {python}: {e}"));
    let stdout = String::from_utf8_lossy(&out.stdout).to_string();
    assert!(
        out.status.success(),
        "sim2sim_mujoco.py {args:?} failed ({}):\n{stdout}\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    stdout
}

/// The value of `key=` in a result line (the mean of `mean±std`).
fn field(line: &str, key: &str) -> f64 {
    let v = line
        .split_whitespace()
        .find_map(|w| w.strip_prefix(&format!("{key}=")))
        .unwrap_or_else(|| panic!("no {key}= in {line}"));
    v.split('±')
        .next()
        .unwrap()
        .parse()
        .unwrap_or_else(|_| panic!("{key}={v} in {line}"))
}

/// A policy trained for one short iteration, with its deploy files, and our G1 as MJCF.
fn setup(dir: &Path) -> (PathBuf, PathBuf) {
    let env_cfg = common::tiny_trained_policy(dir);
    std::fs::write(
        dir.join("env_config.json"),
        serde_json::to_string_pretty(&env_cfg).unwrap(),
    )
    .unwrap();
    DeploySpec::new(&env_cfg)
        .unwrap()
        .write(&dir.join("deploy.json"))
        .unwrap();
    export_onnx(&dir.join("policy.json"), dir, Vec::new()).unwrap();
    let spec = hafo::robots::g1_29dof();
    let sim = sim_model(&spec, &StandSetup::default()).unwrap();
    let xml = to_mjcf(
        &sim,
        &MjcfOptions::default().with_base_height(spec.default_base_height),
    )
    .unwrap();
    let mjcf = dir.join("g1.xml");
    std::fs::write(&mjcf, xml).unwrap();
    (dir.join("policy.onnx"), mjcf)
}

#[test]
fn harness_matches_our_zero_action_falls_and_runs_every_protocol() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("sim2sim_harness");
    std::fs::create_dir_all(&dir).unwrap();
    let (onnx, mjcf) = setup(&dir);
    // Ours: zero actions, no force, 16 episodes of 3 s (the Table 1 protocol at 0 N).
    let cfg = EvalConfig {
        num_envs: 16,
        seconds: 3.0,
        settle_s: 0.5,
        ..EvalConfig::default()
    };
    let ours = hand_loads(&mut ZeroActions, &cfg, &[0.0], HandForceDirection::Down).unwrap();
    let ours = &ours[0].1;
    println!(
        "ours: fell {:.2}, fall time {:.3}±{:.3} s",
        ours.fall_fraction, ours.fall_time.mean, ours.fall_time.std
    );
    assert!(ours.fall_fraction > 0.9, "zero actions must fall");
    let Ok(python) = std::env::var("HAFO_PYTHON") else {
        eprintln!(
            "!!! HAFO_PYTHON is not set: MuJoCo was NOT run. Set HAFO_PYTHON to a Python with \
             `pip install -r python/requirements.txt`."
        );
        assert!(
            std::env::var("CI").is_err(),
            "CI must run the sim2sim harness: .ci/run sets HAFO_PYTHON"
        );
        return;
    };
    let deploy = dir.join("deploy.json");
    let (deploy, mjcf, onnx) = (
        deploy.to_str().unwrap(),
        mjcf.to_str().unwrap(),
        onnx.to_str().unwrap(),
    );
    let out = harness(
        &python,
        &[
            "--zero-actions",
            "--deploy",
            deploy,
            "--mjcf",
            mjcf,
            "--protocol",
            "none",
            "--envs",
            "16",
            "--seconds",
            "3",
            "--settle",
            "0.5",
        ],
    );
    let line = out
        .lines()
        .find(|l| l.starts_with("none no_force "))
        .unwrap_or_else(|| panic!("no result line:\n{out}"));
    let (fell, time) = (field(line, "fell"), field(line, "fall_time_s"));
    println!("MuJoCo: {line}");
    assert!(fell > 0.9, "{line}");
    assert!(
        (time - ours.fall_time.mean).abs() <= FALL_TIME_TOLERANCE_S,
        "mean fall time: MuJoCo {time} s, ours {} s",
        ours.fall_time.mean
    );
    // The ONNX path on every protocol, briefly.
    for (protocol, prefix, lines) in [
        ("hand-loads", "table1 hand_force_", 3),
        ("suspension", "table2 suspension ", 1),
    ] {
        let out = harness(
            &python,
            &[
                "--policy",
                onnx,
                "--mjcf",
                mjcf,
                "--protocol",
                protocol,
                "--envs",
                "2",
                "--seconds",
                "1",
                "--settle",
                "0.2",
            ],
        );
        let found: Vec<&str> = out.lines().filter(|l| l.starts_with(prefix)).collect();
        assert_eq!(found.len(), lines, "{protocol}:\n{out}");
        for l in found {
            let f = field(l, "fell");
            assert!((0.0..=1.0).contains(&f), "{l}");
        }
    }
}
