//! ONNX export checked with onnxruntime: its actions equal our Rust inference to 1e-5 on 1000 random observations
//! (`python/check_onnx.py`), for a policy trained here for one short iteration (normaliser statistics included)
//! and for the shipped policy when the repository has one.
//!
//! The Python side needs onnxruntime and numpy (`python/requirements.txt`); `.ci/run` installs them into a
//! virtual environment and points `HAFO_PYTHON` at its interpreter. Without `HAFO_PYTHON` the test still writes
//! and checks the ONNX files' structure, says loudly that onnxruntime was not run, and fails when `CI` is set.

use std::path::{Path, PathBuf};
use std::process::Command;

#[allow(dead_code)] // this file uses only the shared tiny policies
mod common;

fn check(policy: &Path, out: &Path) {
    let written = hafo::deploy::write_onnx_case(policy, out, 1000, 1).unwrap();
    let layout: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(policy).unwrap()).unwrap();
    let agents = layout["agents"].as_array().unwrap().len();
    assert_eq!(written.len(), 1 + agents, "joint model and one per agent");
    for p in &written {
        let bytes = std::fs::read(p).unwrap();
        // ModelProto starts with field 1 (ir_version, varint 8) and names its producer.
        assert_eq!(&bytes[..2], &[0x08, 0x08], "{}", p.display());
        assert!(bytes.windows(8).any(|w| w == b"hafo-ppo"));
    }
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    match std::env::var("HAFO_PYTHON") {
        Ok(python) => {
            let status = Command::new(&python)
                .arg(root.join("python/check_onnx.py"))
                .arg(out)
                .status()
                .unwrap_or_else(|e| panic!("could not run {python}: {e}"));
            assert!(
                status.success(),
                "onnxruntime disagrees with the Rust inference for {}",
                policy.display()
            );
        }
        Err(_) => {
            eprintln!(
                "!!! HAFO_PYTHON is not set: onnxruntime was NOT run (only the ONNX files were written and \
                 checked). Set HAFO_PYTHON to a Python with `pip install -r python/requirements.txt`."
            );
            assert!(
                std::env::var("CI").is_err(),
                "CI must run the onnxruntime check: .ci/run sets HAFO_PYTHON"
            );
        }
    }
}

#[test]
fn exported_policy_onnx_matches_rust_inference_in_onnxruntime() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("onnx_trained");
    common::tiny_trained_policy(&dir);
    check(&dir.join("policy.json"), &dir.join("onnx"));
}

/// A lower-body-only variant: `policy.onnx` still outputs the 29 joint actions (the arms' zeros padded in), as
/// `ExportedPolicy` computes them.
#[test]
fn lower_only_variant_onnx_pads_the_arms_in_onnxruntime() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("onnx_trained_wo_da");
    common::tiny_trained_variant(&dir, hafo::variant::Variant::WoDa);
    check(&dir.join("policy.json"), &dir.join("onnx"));
    let case: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("onnx/onnx_case.json")).unwrap())
            .unwrap();
    let actions = case["actions"].as_array().unwrap();
    assert_eq!(case["num_actions"], 29);
    assert!(actions
        .chunks(29)
        .all(|row| row[15..].iter().all(|a| a.as_f64() == Some(0.0))));
    let onnx = std::fs::read(dir.join("onnx/policy.onnx")).unwrap();
    assert!(onnx.windows(6).any(|w| w == b"MatMul"));
}

#[test]
fn shipped_policy_onnx_matches_rust_inference_in_onnxruntime() {
    let policy = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("policies/g1_hafo/policy.json");
    if !policy.exists() {
        eprintln!(
            "no shipped policy in policies/g1_hafo yet: only the freshly exported one is checked"
        );
        return;
    }
    check(
        &policy,
        &PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("onnx_shipped"),
    );
}
