//! Run labels (`RunnerConfig::labels`): written into `policy.json` and the checkpoints, a checkpoint of a run with
//! other labels refused before anything is loaded, reserved export keys refused; and the ONNX joint model
//! padded to a wider action (`OnnxOptions::pad_actions`).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use hafo_ppo::envs::{PointMassConfig, PointMassEnv};
use hafo_ppo::onnx::{encode_model, OnnxOptions};
use hafo_ppo::tensors::read_safetensors;
use hafo_ppo::{NetworkConfig, PpoError, Runner, RunnerConfig, TrainConfig};

fn dir(name: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(format!("labels_{name}"));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn labels(variant: &str) -> BTreeMap<String, String> {
    [("variant".to_string(), variant.to_string())].into()
}

fn runner(
    log_dir: Option<&Path>,
    labels: BTreeMap<String, String>,
) -> Result<Runner<PointMassEnv>, PpoError> {
    let env = PointMassEnv::new(PointMassConfig {
        num_envs: 4,
        ..Default::default()
    });
    let net = NetworkConfig {
        actor_hidden: vec![8],
        critic_hidden: vec![8],
        ..Default::default()
    };
    let mut train = TrainConfig {
        agents: vec![net],
        ..Default::default()
    };
    train.ppo.num_steps_per_env = 4;
    train.ppo.num_mini_batches = 1;
    Runner::new(
        env,
        train,
        RunnerConfig {
            log_dir: log_dir.map(Path::to_path_buf),
            print_interval: 0,
            labels,
            ..RunnerConfig::default()
        },
    )
}

#[test]
fn labels_are_exported_and_checked_on_resume() {
    let d = dir("resume");
    let mut r = runner(Some(&d), labels("wo-da")).unwrap();
    r.learn(1).unwrap();
    let ckpt = d.join("checkpoint_1.safetensors");
    // The export carries the label at its top level, beside the format's keys.
    let layout: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("policy.json")).unwrap()).unwrap();
    assert_eq!(layout["variant"], "wo-da");
    assert_eq!(layout["format"], "hafo-ppo policy v1");
    // The same labels resume.
    let mut same = runner(None, labels("wo-da")).unwrap();
    same.load_checkpoint(&ckpt).unwrap();
    assert_eq!(same.iteration(), 1);
    // Other labels, or none, are refused with both values named; nothing is loaded.
    for (other, configured) in [(labels("hafo"), "hafo"), (BTreeMap::new(), "none")] {
        let mut r = runner(None, other).unwrap();
        match r.load_checkpoint(&ckpt) {
            Err(e @ PpoError::CheckpointMismatch { .. }) => {
                let msg = e.to_string();
                assert!(msg.contains("variant = wo-da"), "{msg}");
                assert!(msg.contains(&format!("variant = {configured}")), "{msg}");
                assert!(msg.contains("checkpoint_1.safetensors"), "{msg}");
            }
            other => panic!("expected a label mismatch, got {other:?}"),
        }
        assert_eq!(r.iteration(), 0);
    }
    // A checkpoint without labels (written before they existed) loads into a labelled runner.
    let mut map = read_safetensors(&ckpt).unwrap();
    map.metadata.remove("labels");
    let tensors: Vec<_> = map.tensors.values().cloned().collect();
    let old = d.join("old.safetensors");
    hafo_ppo::tensors::write_safetensors(&old, &tensors, &map.metadata).unwrap();
    let mut r = runner(None, labels("hafo")).unwrap();
    r.load_checkpoint(&old).unwrap();
    assert_eq!(r.iteration(), 1);
}

#[test]
fn reserved_export_keys_are_refused() {
    for key in hafo_ppo::runner::RESERVED_EXPORT_KEYS {
        let bad: BTreeMap<String, String> = [(key.to_string(), "x".to_string())].into();
        match runner(None, bad) {
            Err(PpoError::InvalidConfig { value, .. }) => assert_eq!(value, key),
            Err(e) => panic!("{key}: unexpected error {e}"),
            Ok(_) => panic!("{key}: accepted"),
        }
    }
}

#[test]
fn onnx_joint_model_pads_to_the_wider_action() {
    let d = dir("onnx");
    let mut r = runner(Some(&d), BTreeMap::new()).unwrap();
    r.learn(1).unwrap();
    let weights = read_safetensors(&d.join("policy.safetensors")).unwrap();
    let layout: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("policy.json")).unwrap()).unwrap();
    let own: Vec<String> = layout["action_names"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| n.as_str().unwrap().to_string())
        .collect();
    assert!(!own.is_empty());
    let plain = encode_model(&weights, &layout, None, &OnnxOptions::default()).unwrap();
    // Padding to the export's own action leaves the model as it is.
    let same = OnnxOptions {
        pad_actions: Some(own.clone()),
        ..OnnxOptions::default()
    };
    assert_eq!(encode_model(&weights, &layout, None, &same).unwrap(), plain);
    // A wider action with the export's names in it: a selection MatMul and the wider names in the metadata.
    let mut full = vec!["extra_a".to_string()];
    full.extend(own.iter().cloned());
    full.push("extra_b".into());
    let wide = OnnxOptions {
        pad_actions: Some(full.clone()),
        ..OnnxOptions::default()
    };
    let padded = encode_model(&weights, &layout, None, &wide).unwrap();
    let contains = |bytes: &[u8], s: &str| bytes.windows(s.len()).any(|w| w == s.as_bytes());
    assert!(contains(&padded, "MatMul") && contains(&padded, "pad_selection"));
    assert!(!contains(&plain, "MatMul"));
    assert!(contains(&padded, &serde_json::json!(full).to_string()));
    // The per-agent model is never widened.
    let agent = layout["agents"][0]["name"].as_str().unwrap().to_string();
    assert_eq!(
        encode_model(&weights, &layout, Some(&agent), &wide).unwrap(),
        encode_model(&weights, &layout, Some(&agent), &OnnxOptions::default()).unwrap()
    );
    // An action missing from the wider names is an error naming it.
    let missing = OnnxOptions {
        pad_actions: Some(vec!["extra_a".into()]),
        ..OnnxOptions::default()
    };
    let e = encode_model(&weights, &layout, None, &missing)
        .unwrap_err()
        .to_string();
    assert!(e.contains(&own[0]), "{e}");
}
