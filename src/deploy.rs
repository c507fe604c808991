//! Deployment: the exported policy as ONNX, and the data of the check that onnxruntime computes the same actions as
//! our Rust inference (`python/check_onnx.py`).

use std::path::{Path, PathBuf};

use hafo_ppo::onnx::{export_files, OnnxOptions};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::env::{ACTOR_OBS_DIM, CRITIC_OBS_DIM, NUM_JOINTS, OBSERVATION_CLIP};
use crate::eval::{Controller, ExportedPolicy};
use crate::HafoError;

fn policy_err(path: &Path, e: impl std::fmt::Display) -> HafoError {
    HafoError::Policy {
        path: path.display().to_string(),
        reason: e.to_string(),
    }
}

/// Writes `policy.onnx` (both agents, the ±100 observation clip and the normaliser folded in) and
/// `policy_<agent>.onnx` for the export `policy_json` (`policy.json` beside its `policy.safetensors`) into
/// `out_dir`, with `metadata` entries added. Returns the paths written.
///
/// # Errors
/// [`HafoError::Policy`] for an unreadable export or an unwritable folder.
pub fn export_onnx(
    policy_json: &Path,
    out_dir: &Path,
    metadata: Vec<(String, String)>,
) -> Result<Vec<PathBuf>, HafoError> {
    std::fs::create_dir_all(out_dir).map_err(|e| policy_err(out_dir, e))?;
    export_files(
        &policy_json.with_file_name("policy.safetensors"),
        policy_json,
        &out_dir.join("policy.onnx"),
        true,
        &OnnxOptions {
            observation_clip: Some(OBSERVATION_CLIP),
            metadata,
            ..OnnxOptions::default()
        },
    )
    .map_err(|e| policy_err(policy_json, e))
}

/// Rows at and beyond the observation clip appended to the random observations of [`write_onnx_case`].
pub const CLIP_ROWS: usize = 10;

/// Writes the ONNX models of `policy_json` and `onnx_case.json` into `out_dir`: `samples` observations drawn per
/// feature from N(0, 1), then [`CLIP_ROWS`] rows at ±150 and ±100 (beyond and at the clip bound, to exercise the
/// folded clip), and the joint actions [`ExportedPolicy`] computes for all of them after the environment's clip.
/// Same seed, same file.
///
/// # Errors
/// As [`export_onnx`], and a zero sample count.
pub fn write_onnx_case(
    policy_json: &Path,
    out_dir: &Path,
    samples: usize,
    seed: u64,
) -> Result<Vec<PathBuf>, HafoError> {
    if samples == 0 {
        return Err(HafoError::InvalidConfig {
            field: "samples",
            value: "0".into(),
            reason: "need at least one observation",
        });
    }
    let written = export_onnx(policy_json, out_dir, Vec::new())?;
    let mut controller = ExportedPolicy::load(policy_json)?;
    let dim = ACTOR_OBS_DIM;
    let rows = samples + CLIP_ROWS;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut obs = vec![0.0f32; rows * dim];
    for (i, x) in obs.iter_mut().enumerate() {
        let sign = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
        *x = match i / dim {
            r if r < samples => {
                let (u1, u2): (f64, f64) = (rng.random::<f64>().max(1e-12), rng.random());
                ((-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()) as f32
            }
            r if r % 2 == 0 => 150.0 * sign,
            _ => OBSERVATION_CLIP * sign,
        };
    }
    let c = OBSERVATION_CLIP;
    let clipped: Vec<f32> = obs.iter().map(|x| x.clamp(-c, c)).collect();
    let critic = vec![0.0f32; rows * CRITIC_OBS_DIM];
    let mut actions = vec![0.0f32; rows * NUM_JOINTS];
    controller.act(&clipped, &critic, &mut actions)?;
    let case = serde_json::json!({
        "observation_dim": dim,
        "num_actions": NUM_JOINTS,
        "samples": samples,
        "clip_rows": CLIP_ROWS,
        "observations": obs,
        "actions": actions,
    });
    let path = out_dir.join("onnx_case.json");
    let text = serde_json::to_string(&case).map_err(|e| policy_err(&path, e))?;
    std::fs::write(&path, text).map_err(|e| policy_err(&path, e))?;
    Ok(written)
}
