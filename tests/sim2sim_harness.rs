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
    DeploySpec::new(&env_cfg, hafo::variant::Variant::Hafo)
        .unwrap()
        .write(&dir.join("deploy.json"))
        .unwrap();
    export_onnx(&dir.join("policy.json"), dir, Vec::new()).unwrap();
    (dir.join("policy.onnx"), write_g1_mjcf(dir))
}

/// Our G1 as MJCF (`export_mjcf --robot g1`), written to `dir/g1.xml`.
fn write_g1_mjcf(dir: &Path) -> PathBuf {
    let spec = hafo::robots::g1_29dof();
    let sim = sim_model(&spec, &StandSetup::default()).unwrap();
    let xml = to_mjcf(
        &sim,
        &MjcfOptions::default().with_base_height(spec.default_base_height),
    )
    .unwrap();
    let mjcf = dir.join("g1.xml");
    std::fs::write(&mjcf, xml).unwrap();
    mjcf
}

/// `HAFO_PYTHON`, or `None` after saying loudly that MuJoCo is not run (an error under `CI`).
fn python() -> Option<String> {
    let python = std::env::var("HAFO_PYTHON").ok();
    if python.is_none() {
        eprintln!(
            "!!! HAFO_PYTHON is not set: MuJoCo was NOT run. Set HAFO_PYTHON to a Python with \
             `pip install -r python/requirements.txt`."
        );
        assert!(
            std::env::var("CI").is_err(),
            "CI must run the sim2sim harness: .ci/run sets HAFO_PYTHON"
        );
    }
    python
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
    let Some(python) = python() else {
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

/// The shipped policy (`policies/g1_hafo/`) in MuJoCo on our exported G1, Table 1 as the README runs it
/// (16 episodes, loads ramped in over 2 s): it falls in at most 10 % of the episodes at 10 N and at 30 N, as
/// in our simulator (`tests/shipped_policy.rs`).
#[test]
fn shipped_policy_holds_the_table1_hand_loads_in_mujoco() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("sim2sim_shipped");
    std::fs::create_dir_all(&dir).unwrap();
    let mjcf = write_g1_mjcf(&dir);
    let Some(python) = python() else {
        return;
    };
    let onnx = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("policies/g1_hafo/policy.onnx");
    let out = harness(
        &python,
        &[
            "--policy",
            onnx.to_str().unwrap(),
            "--mjcf",
            mjcf.to_str().unwrap(),
            "--protocol",
            "hand-loads",
            "--envs",
            "16",
        ],
    );
    for load in ["10N", "30N"] {
        let line = out
            .lines()
            .find(|l| l.starts_with(&format!("table1 hand_force_{load} ")))
            .unwrap_or_else(|| panic!("no {load} line:\n{out}"));
        println!("MuJoCo: {line}");
        assert!(field(line, "fell") <= 0.1, "{line}");
    }
}
