//! The G1 as the environment sees it: joint order, limits, gains, bodies, and the per-environment
//! (domain-randomised) simulation models.

use std::sync::Arc;

use hafo_dynamics::sim::{shapes::g1_extra_shapes, Environment, SimConfig, SimModel};
use hafo_dynamics::{BodyId, Inertia, SE3};
use hafo_robots::{GainSet, RobotSpec};
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::config::{HafoEnvConfig, RandomizationConfig};
use crate::error::HafoError;

/// Lower-body actions: 12 leg joints then waist yaw, roll, pitch.
pub const NUM_LOWER: usize = 15;
/// Upper-body actions: 7 left then 7 right arm joints.
pub const NUM_UPPER: usize = 14;
/// Whole-body actions (and joints).
pub const NUM_JOINTS: usize = NUM_LOWER + NUM_UPPER;

/// Immutable facts shared by every environment, in the environment's joint order (the `lower` group then the
/// `upper` group of `hafo_robots::g1_29dof`).
#[derive(Clone, Debug)]
pub struct RobotLayout {
    /// Joint names.
    pub names: Vec<String>,
    /// Index in q of each joint.
    pub idx_q: Vec<usize>,
    /// Index in v of each joint.
    pub idx_v: Vec<usize>,
    /// Actuator index in the simulation of each joint.
    pub actuator: Vec<usize>,
    /// Default standing positions (rad).
    pub default: Vec<f64>,
    /// Lower position limits (rad).
    pub lower: Vec<f64>,
    /// Upper position limits (rad).
    pub upper: Vec<f64>,
    /// Torque clip = URDF effort × `effort_scale` (N·m).
    pub torque_limit: Vec<f64>,
    /// RL proportional gains.
    pub kp: Vec<f64>,
    /// RL derivative gains.
    pub kd: Vec<f64>,
    /// Pelvis body.
    pub pelvis: BodyId,
    /// Torso body.
    pub torso: BodyId,
    /// Foot bodies (left, right).
    pub feet: [BodyId; 2],
    /// Bodies carrying the rubber-hand frames (left, right).
    pub hand_body: [BodyId; 2],
    /// Placement of each rubber-hand frame in its body.
    pub hand_placement: [SE3; 2],
    /// v indices of each arm's 7 joints (left, right).
    pub arm_dofs: [[usize; 7]; 2],
    /// URDF effort limits of each arm's joints (the hand-load bound applies its own 0.9).
    pub arm_effort: [[f64; 7]; 2],
    /// Default pelvis height (m).
    pub base_height: f64,
    /// Configuration size.
    pub nq: usize,
    /// Velocity size.
    pub nv: usize,
}

impl RobotLayout {
    /// Reads the layout from a G1 spec and a simulation model built from it.
    ///
    /// # Errors
    /// A missing group, joint, frame or actuator, or group sizes other than 15 / 14.
    pub fn new(spec: &RobotSpec, sm: &SimModel, effort_scale: f64) -> Result<Self, HafoError> {
        let lower = spec.group("lower")?;
        let upper = spec.group("upper")?;
        if lower.joints.len() != NUM_LOWER || upper.joints.len() != NUM_UPPER {
            return Err(HafoError::BadLength {
                what: "lower/upper joint groups",
                got: lower.joints.len() + upper.joints.len(),
                expected: NUM_JOINTS,
            });
        }
        let names: Vec<String> = lower.joints.iter().chain(&upper.joints).cloned().collect();
        let mut l = Self {
            names: names.clone(),
            idx_q: Vec::new(),
            idx_v: Vec::new(),
            actuator: Vec::new(),
            default: Vec::new(),
            lower: Vec::new(),
            upper: Vec::new(),
            torque_limit: Vec::new(),
            kp: Vec::new(),
            kd: Vec::new(),
            pelvis: BodyId(0),
            torso: BodyId(0),
            feet: [BodyId(0); 2],
            hand_body: [BodyId(0); 2],
            hand_placement: [SE3::identity(); 2],
            arm_dofs: [[0; 7]; 2],
            arm_effort: [[0.0; 7]; 2],
            base_height: spec.default_base_height,
            nq: spec.model.nq,
            nv: spec.model.nv,
        };
        for name in &names {
            let j = spec.joint(name)?;
            l.idx_q.push(j.idx_q);
            l.idx_v.push(j.idx_v);
            l.actuator.push(
                sm.actuator_index(name)
                    .ok_or_else(|| HafoError::InvalidConfig {
                        field: "robot",
                        value: name.clone(),
                        reason: "joint has no actuator in the simulation",
                    })?,
            );
            l.default.push(j.default_position);
            l.lower.push(j.lower);
            l.upper.push(j.upper);
            l.torque_limit.push(j.effort_limit * effort_scale);
            let g = j.gains(GainSet::Rl);
            l.kp.push(g.kp);
            l.kd.push(g.kd);
        }
        let model = &spec.model;
        let body_of = |id: hafo_dynamics::FrameId| -> Result<(BodyId, SE3), HafoError> {
            let f = model.frame(id).ok_or_else(|| HafoError::InvalidConfig {
                field: "robot frame",
                value: format!("{id:?}"),
                reason: "unknown frame id",
            })?;
            Ok((f.body, f.placement))
        };
        l.pelvis = body_of(spec.frames.pelvis.id)?.0;
        l.torso = body_of(spec.frames.torso.id)?.0;
        l.feet = [
            body_of(spec.frames.left_foot.id)?.0,
            body_of(spec.frames.right_foot.id)?.0,
        ];
        let (lb, lp) = body_of(spec.frames.left_hand.id)?;
        let (rb, rp) = body_of(spec.frames.right_hand.id)?;
        l.hand_body = [lb, rb];
        l.hand_placement = [lp, rp];
        // Arm joints: the upper group is 7 left then 7 right.
        for side in 0..2 {
            for k in 0..7 {
                let i = NUM_LOWER + 7 * side + k;
                l.arm_dofs[side][k] = l.idx_v[i];
                l.arm_effort[side][k] = l.torque_limit[i] / effort_scale;
            }
        }
        Ok(l)
    }
}

/// Uniform draw from a `(min, max)` pair.
pub(crate) fn uniform(rng: &mut ChaCha8Rng, r: (f64, f64)) -> f64 {
    r.0 + (r.1 - r.0) * rng.random::<f64>()
}

/// One simulation model for `spec` with ground friction `mu` and body edits applied by `edit`.
fn build_sim(
    spec: &RobotSpec,
    cfg: &HafoEnvConfig,
    mu: f64,
    edit: impl FnOnce(&mut hafo_dynamics::Model) -> Result<(), HafoError>,
) -> Result<SimModel, HafoError> {
    let mut model = spec.model.clone();
    for j in &spec.joints {
        model.set_effort_limit(j.id, j.effort_limit * cfg.effort_scale)?;
    }
    edit(&mut model)?;
    let defaults = SimConfig::default();
    let sim_cfg = SimConfig {
        dt: cfg.sim_dt,
        pgs: hafo_dynamics::sim::PgsSettings {
            max_sweeps: cfg.solver.max_sweeps,
            tol: cfg.solver.tol,
            ..defaults.pgs
        },
        ..defaults
    };
    let mut sm = SimModel::new(model, Environment::flat_ground(mu), sim_cfg, mu)?;
    for s in g1_extra_shapes(&sm.model, mu) {
        sm = sm.with_shape(s)?;
    }
    for j in &spec.joints {
        let g = j.gains(GainSet::Rl);
        sm.set_gains(&j.name, g.kp, g.kd)?;
        sm.set_default_target(&j.name, j.default_position)?;
    }
    Ok(sm)
}

/// Scales a body's mass and rotational inertia by `s` (CoM unchanged).
fn scaled(inr: &Inertia, s: f64) -> Inertia {
    Inertia::new(inr.mass * s, inr.com, inr.rotational_inertia_at_com * s)
}

/// The simulation models: one shared model without randomisation, else one per environment with friction,
/// pelvis mass and CoM, and link masses drawn from Table D.4's ranges (seeded per environment).
///
/// # Errors
/// Model or simulation build failures.
pub fn build_models(
    spec: &RobotSpec,
    cfg: &HafoEnvConfig,
    seeds: &[u64],
) -> Result<Vec<Arc<SimModel>>, HafoError> {
    let dr: &RandomizationConfig = &cfg.randomization;
    if !dr.enabled {
        let sm = Arc::new(build_sim(spec, cfg, 1.0, |_| Ok(()))?);
        return Ok(vec![sm; seeds.len()]);
    }
    let pelvis = spec
        .model
        .frame(spec.frames.pelvis.id)
        .map(|f| f.body)
        .unwrap_or(BodyId(1));
    seeds
        .iter()
        .map(|&seed| {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let mu = uniform(&mut rng, dr.friction);
            let sm = build_sim(spec, cfg, mu, |m| {
                for b in 1..m.njoints() {
                    let id = BodyId(b);
                    let Some(inr) = m.body_inertia(id).cloned() else {
                        continue;
                    };
                    let new = if id == pelvis {
                        // Added mass keeps the pelvis's radius of gyration; the CoM moves per axis.
                        let mass = (inr.mass + uniform(&mut rng, dr.base_mass_added)).max(0.1);
                        let c = dr.base_com_offset;
                        let shift = Vector3::from_fn(|_, _| uniform(&mut rng, (-c, c)));
                        let s = scaled(&inr, mass / inr.mass);
                        Inertia::new(s.mass, s.com + shift, s.rotational_inertia_at_com)
                    } else {
                        scaled(&inr, uniform(&mut rng, dr.link_mass_scale))
                    };
                    m.set_body_inertia(id, new)?;
                }
                Ok(())
            })?;
            Ok(Arc::new(sm))
        })
        .collect()
}
