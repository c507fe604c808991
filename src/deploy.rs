//! Deployment: the exported policy as ONNX, and the data of the check that onnxruntime computes the same actions as
//! our Rust inference (`python/check_onnx.py`).

use std::path::{Path, PathBuf};

use hafo_ppo::onnx::{export_files, OnnxOptions};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::env::{joint_action_names, ACTOR_OBS_DIM, CRITIC_OBS_DIM, NUM_JOINTS, OBSERVATION_CLIP};
use crate::eval::{Controller, ExportedPolicy};
use crate::variant::{recorded_variant, Variant, VARIANT_LABEL};
use crate::HafoError;

fn policy_err(path: &Path, e: impl std::fmt::Display) -> HafoError {
    HafoError::Policy {
        path: path.display().to_string(),
        reason: e.to_string(),
    }
}

/// Writes `policy.onnx` (every agent, the ±100 observation clip and the normaliser folded in) and
/// `policy_<agent>.onnx` for the export `policy_json` (`policy.json` beside its `policy.safetensors`) into
/// `out_dir`, with `metadata` entries and the recorded training `variant` added. `policy.onnx` always outputs
/// the 29 joint actions: a lower-body-only variant's 15 are padded with zeros for the arms' residual (as
/// [`ExportedPolicy`] does). Returns the paths written.
///
/// # Errors
/// [`HafoError::Policy`] for an unreadable export (or one recording an unknown variant) or an unwritable
/// folder.
pub fn export_onnx(
    policy_json: &Path,
    out_dir: &Path,
    mut metadata: Vec<(String, String)>,
) -> Result<Vec<PathBuf>, HafoError> {
    let text = std::fs::read_to_string(policy_json).map_err(|e| policy_err(policy_json, e))?;
    let layout: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| policy_err(policy_json, e))?;
    let variant = recorded_variant(&layout).map_err(|e| policy_err(policy_json, e))?;
    metadata.push((VARIANT_LABEL.into(), variant.name().into()));
    std::fs::create_dir_all(out_dir).map_err(|e| policy_err(out_dir, e))?;
    export_files(
        &policy_json.with_file_name("policy.safetensors"),
        policy_json,
        &out_dir.join("policy.onnx"),
        true,
        &OnnxOptions {
            observation_clip: Some(OBSERVATION_CLIP),
            metadata,
            pad_actions: Some(joint_action_names()?),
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
    hafo_ppo::tensors::write_atomic(&path, text.as_bytes()).map_err(|e| policy_err(&path, e))?;
    Ok(written)
}

/// Everything a deployment harness needs besides the ONNX model and the robot description, in the policy's joint
/// order: how actions become PD targets, how observations are built, which bodies carry the pelvis spring and the
/// hand loads, when an episode counts as a fall. Written as `deploy.json` beside `policy.onnx` (and into the
/// model's metadata under `deploy`); read by `python/sim2sim_mujoco.py`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DeploySpec {
    /// Format tag: `hafo deploy spec v1`.
    pub format: String,
    /// The training variant of the policy (`hafo`, `wo-da`, ...; absent in specs written before variants:
    /// `hafo`). Whatever it is, `policy.onnx` outputs all 29 joint actions (a lower-body-only policy's arm
    /// residual is 0), so a harness runs every variant the same way.
    #[serde(default)]
    pub variant: Variant,
    /// The 29 joints in action (and observation) order: the 15 lower-body joints then the 14 arm joints.
    pub joint_names: Vec<String>,
    /// Actions of the lower-body agent (the first entries of the joint action).
    pub num_lower: usize,
    /// Default joint positions (rad).
    pub default_dof_pos: Vec<f64>,
    /// PD stiffness (N·m/rad).
    pub kp: Vec<f64>,
    /// PD damping (N·m·s/rad).
    pub kd: Vec<f64>,
    /// Torque clip (N·m): effort limit × `effort_scale`.
    pub torque_limit: Vec<f64>,
    /// Joint position limits (rad).
    pub dof_lower: Vec<f64>,
    /// Joint position limits (rad).
    pub dof_upper: Vec<f64>,
    /// Target = default + scale · action (lower body); = ref_α + clamp(scale · action, ±limit) (arms).
    pub action_scale: f64,
    /// Bound Δ of the arms' scaled residual (rad).
    pub upper_residual_limit: f64,
    /// Actions are clipped to ±this first.
    pub action_clip: f64,
    /// Physics step (s).
    pub sim_dt: f64,
    /// Physics steps per policy step; the PD law is evaluated at every physics step.
    pub decimation: usize,
    /// Pelvis height of the reset pose (m).
    pub base_height: f64,
    /// Actor observation width.
    pub observation_dim: usize,
    /// Start of each actor observation block: `ang_vel` (3, base frame, × `ang_vel_scale`), `gravity` (3,
    /// projected into the base frame), `commands` (vx, vy, yaw rate, stand flag), `upper_ref` (14, ref_α),
    /// `dof_pos` (29, minus default), `dof_vel` (29, × `dof_vel_scale`), `actions` (29, the previous
    /// clipped actions).
    pub observation_offsets: std::collections::BTreeMap<String, usize>,
    /// Scale of the base angular velocity.
    pub ang_vel_scale: f64,
    /// Scale of the joint velocities.
    pub dof_vel_scale: f64,
    /// Every observation entry is clipped to ±this.
    pub observation_clip: f64,
    /// Body names: `pelvis`, `torso`, `left_foot`, `right_foot`, `left_hand`, `right_hand` (the bodies that carry
    /// the rubber-hand frames).
    pub bodies: std::collections::BTreeMap<String, String>,
    /// The rubber-hand points where hand loads act, in their bodies' frames (m): left, right.
    pub hand_points: [[f64; 3]; 2],
    /// A fall: |g_x| or |g_y| of the projected gravity above this ...
    pub max_gravity_xy: f64,
    /// ... or the pelvis below this height (m).
    pub min_base_height: f64,
}

impl DeploySpec {
    /// The spec of the HAFO G1 environment configured by `cfg` for a policy of training `variant`.
    ///
    /// # Errors
    /// An invalid configuration (or one whose agents are not the variant's), or a robot build failure.
    pub fn new(cfg: &crate::HafoEnvConfig, variant: Variant) -> Result<Self, HafoError> {
        use crate::env::layout as ix;
        if cfg.agents != variant.agents() {
            return Err(HafoError::InvalidConfig {
                field: "agents",
                value: format!("{:?} (variant {variant})", cfg.agents),
                reason: "not the agents of the policy's training variant",
            });
        }
        let spec = hafo_robots::g1_29dof_with(&hafo_robots::LoadOptions::default())?;
        let mut one = cfg.clone();
        one.num_envs = 1;
        one.threads = 1;
        one.randomization.enabled = false;
        let env = crate::HafoG1Env::new(one)?;
        let lay = env.layout();
        let bodies = spec.model.bodies();
        let name = |b: hafo_dynamics::BodyId| bodies[b.0].name.clone();
        let offsets = [
            ("ang_vel", ix::ANG_VEL),
            ("gravity", ix::GRAVITY),
            ("commands", ix::COMMANDS),
            ("upper_ref", ix::UPPER_REF),
            ("dof_pos", ix::DOF_POS),
            ("dof_vel", ix::DOF_VEL),
            ("actions", ix::ACTIONS),
        ];
        let p = |i: usize| {
            let t = lay.hand_placement[i].translation;
            [t.x, t.y, t.z]
        };
        Ok(Self {
            format: "hafo deploy spec v1".into(),
            variant,
            joint_names: lay.names.clone(),
            num_lower: crate::env::NUM_LOWER,
            default_dof_pos: lay.default.clone(),
            kp: lay.kp.clone(),
            kd: lay.kd.clone(),
            torque_limit: lay.torque_limit.clone(),
            dof_lower: lay.lower.clone(),
            dof_upper: lay.upper.clone(),
            action_scale: cfg.action_scale,
            upper_residual_limit: cfg.upper_residual_limit,
            action_clip: cfg.action_clip,
            sim_dt: cfg.sim_dt,
            decimation: cfg.decimation,
            base_height: lay.base_height,
            observation_dim: ACTOR_OBS_DIM,
            observation_offsets: offsets
                .iter()
                .map(|(k, v)| ((*k).to_string(), *v))
                .collect(),
            ang_vel_scale: cfg.obs_scales.ang_vel,
            dof_vel_scale: cfg.obs_scales.dof_vel,
            observation_clip: f64::from(OBSERVATION_CLIP),
            bodies: [
                ("pelvis", lay.pelvis),
                ("torso", lay.torso),
                ("left_foot", lay.feet[0]),
                ("right_foot", lay.feet[1]),
                ("left_hand", lay.hand_body[0]),
                ("right_hand", lay.hand_body[1]),
            ]
            .iter()
            .map(|(k, b)| ((*k).to_string(), name(*b)))
            .collect(),
            hand_points: [p(0), p(1)],
            max_gravity_xy: cfg.termination.max_gravity_xy,
            min_base_height: cfg.termination.min_base_height,
        })
    }

    /// Writes the spec as pretty JSON to `path`, atomically (a reader sees the old file or the whole new one).
    ///
    /// # Errors
    /// [`HafoError::Policy`] when the file cannot be written.
    pub fn write(&self, path: &Path) -> Result<(), HafoError> {
        let text = serde_json::to_string_pretty(self).map_err(|e| policy_err(path, e))?;
        hafo_ppo::tensors::write_atomic(path, text.as_bytes()).map_err(|e| policy_err(path, e))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn deploy_spec_describes_the_environment() {
        let cfg = crate::HafoEnvConfig::default();
        let s = DeploySpec::new(&cfg, Variant::Hafo).unwrap();
        assert_eq!(s.joint_names.len(), NUM_JOINTS);
        assert_eq!(s.num_lower, crate::env::NUM_LOWER);
        for v in [
            &s.default_dof_pos,
            &s.kp,
            &s.kd,
            &s.torque_limit,
            &s.dof_lower,
            &s.dof_upper,
        ] {
            assert_eq!(v.len(), NUM_JOINTS);
            assert!(v.iter().all(|x| x.is_finite()));
        }
        assert!(s
            .kp
            .iter()
            .zip(&s.torque_limit)
            .all(|(k, t)| *k > 0.0 && *t > 0.0));
        assert!((0..NUM_JOINTS)
            .all(|i| s.dof_lower[i] <= s.default_dof_pos[i]
                && s.default_dof_pos[i] <= s.dof_upper[i]));
        // The blocks tile the actor observation in order.
        let o = &s.observation_offsets;
        let blocks = [
            ("ang_vel", 3),
            ("gravity", 3),
            ("commands", 4),
            ("upper_ref", crate::env::NUM_UPPER),
            ("dof_pos", NUM_JOINTS),
            ("dof_vel", NUM_JOINTS),
            ("actions", NUM_JOINTS),
        ];
        let mut at = 0;
        for (name, len) in blocks {
            assert_eq!(o[name], at, "{name}");
            at += len;
        }
        assert_eq!(at, s.observation_dim);
        // Named bodies of the built-in G1; the hand points sit a few cm from their wrist bodies.
        assert_eq!(s.bodies["pelvis"], "pelvis");
        assert!(
            s.bodies["left_hand"].starts_with("left_")
                && s.bodies["right_hand"].starts_with("right_")
        );
        for p in s.hand_points {
            let r = (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
            assert!(r > 0.01 && r < 0.3, "{p:?}");
        }
        let back: DeploySpec = serde_json::from_str(&serde_json::to_string(&s).unwrap()).unwrap();
        assert_eq!(back, s);
    }
}
