//! The time step: positions → velocities → actuation → external wrenches → constraint solve → integration.
//!
//! Every stage writes documented fields of [`SimData`]; no stage allocates once the buffers exist (the
//! Clarabel reference solver excepted). See `docs/pipeline.md`.

use std::sync::Arc;

use nalgebra::{DVector, Matrix3, Vector3};

use crate::error::InputError;
use crate::ids::{BodyId, JointId};
use crate::model::{JointType, Model};
use crate::spatial::{Motion, SE3};
use crate::Data;

use super::actuator::{pd_torque, PdControl};
use super::clarabel_solver::ClarabelContactSolver;
use super::collision::{collide, max_contacts, BodyShape, Contact, Environment, Shape};
use super::contact::{
    solve_fast, ActiveSetWork, Block, ConeKind, ConicProgram, ContactParams, PgsInfo, PgsSettings,
};
use super::core;
use super::error::{SimBuildError, StepError};
use super::rows::RowSources;

/// Time integrator.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Integrator {
    /// Semi-implicit Euler on the manifold, with implicit PD damping and joint damping (the default).
    #[default]
    SemiImplicitEuler,
    /// Classic fourth-order Runge-Kutta for contact-free validation (contacts and limits are ignored).
    Rk4,
}

/// Which solver computes the constraint forces.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum SolverKind {
    /// Warm-started block projected Gauss-Seidel (the default).
    #[default]
    Pgs,
    /// Clarabel interior point (the reference; allocates).
    Clarabel,
}

/// Settings of a simulation.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimConfig {
    /// Time step (s).
    pub dt: f64,
    /// Integrator.
    pub integrator: Integrator,
    /// Constraint solver.
    pub solver: SolverKind,
    /// Soft-constraint parameters of contacts and joint limits.
    pub contact: ContactParams,
    /// PGS settings.
    pub pgs: PgsSettings,
    /// Joint position limits as constraints.
    pub joint_limits: bool,
}

impl Default for SimConfig {
    fn default() -> Self {
        Self {
            dt: 0.005,
            integrator: Integrator::SemiImplicitEuler,
            solver: SolverKind::Pgs,
            contact: ContactParams::default(),
            pgs: PgsSettings::default(),
            joint_limits: true,
        }
    }
}

impl SimConfig {
    /// Checks the settings.
    ///
    /// # Errors
    /// [`SimBuildError::BadSetting`] naming the value.
    pub fn validate(&self) -> Result<(), SimBuildError> {
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return Err(SimBuildError::BadSetting {
                what: "dt",
                value: self.dt,
            });
        }
        if self.pgs.max_sweeps == 0 {
            return Err(SimBuildError::BadSetting {
                what: "pgs.max_sweeps",
                value: 0.0,
            });
        }
        if !(self.pgs.tol.is_finite() && self.pgs.tol > 0.0) {
            return Err(SimBuildError::BadSetting {
                what: "pgs.tol",
                value: self.pgs.tol,
            });
        }
        self.contact.validate()
    }
}

/// One actuated velocity coordinate (every revolute or prismatic joint has one).
#[derive(Clone, Debug, PartialEq)]
pub struct Actuator {
    /// Joint name.
    pub name: String,
    /// The joint.
    pub joint: JointId,
    /// Index in q.
    pub idx_q: usize,
    /// Index in v.
    pub idx_v: usize,
}

/// Everything that is shared and immutable during stepping: model, shapes, environment, settings.
#[derive(Clone, Debug)]
pub struct SimModel {
    /// The rigid-body model.
    pub model: Model,
    /// Collision shapes on the robot's bodies.
    pub shapes: Vec<BodyShape>,
    /// The static environment.
    pub env: Environment,
    /// Settings.
    pub config: SimConfig,
    /// Actuators in model joint order.
    pub actuators: Vec<Actuator>,
    /// Default PD gains and targets copied into each new [`SimData`].
    pub default_pd: PdControl,
    /// Per body: its velocity coordinates and those of all its ancestors, leaf first.
    pub(crate) chains: Vec<Vec<usize>>,
    /// True when joint 1 is a free flyer.
    pub floating: bool,
    /// Most contacts the shapes can make with the environment.
    pub max_contacts: usize,
    /// Most constraint rows (contacts and joint limits).
    pub max_rows: usize,
    /// Most row sources (bodies with shapes, plus one per actuator for its limit).
    pub(crate) max_sources: usize,
    /// Most chain dofs summed over the sources.
    pub(crate) max_source_dofs: usize,
}

impl SimModel {
    /// A simulation of `model` in `env`; the model's primitive collision geometries become shapes with
    /// friction `mu` (meshes are skipped: add them with [`SimModel::with_shape`] as convex hulls).
    ///
    /// # Errors
    /// Invalid settings, environment or shapes.
    pub fn new(
        model: Model,
        env: Environment,
        config: SimConfig,
        mu: f64,
    ) -> Result<Self, SimBuildError> {
        config.validate()?;
        env.validate()?;
        let mut shapes = Vec::new();
        for g in &model.collisions {
            if g.body.0 == 0 {
                continue;
            }
            let shape = match &g.geometry {
                crate::geometry::Geometry::Sphere { radius } => Shape::Sphere { radius: *radius },
                crate::geometry::Geometry::Box { half_extents } => Shape::Box {
                    half_extents: *half_extents,
                },
                crate::geometry::Geometry::Capsule {
                    radius,
                    half_length,
                } => Shape::Capsule {
                    radius: *radius,
                    half_length: *half_length,
                },
                crate::geometry::Geometry::Cylinder {
                    radius,
                    half_length,
                } => Shape::Cylinder {
                    radius: *radius,
                    half_length: *half_length,
                },
                crate::geometry::Geometry::Mesh { .. } => continue,
            };
            shape.validate(&g.name)?;
            shapes.push(BodyShape {
                name: g.name.clone(),
                body: g.body,
                body_from_geom: g.body_from_geom,
                shape,
                friction: mu,
            });
        }
        // Actuators and dof chains.
        let mut actuators = Vec::new();
        for (j, joint) in model.joints().iter().enumerate().skip(1) {
            if matches!(
                joint.jtype,
                JointType::Revolute(_) | JointType::Prismatic(_)
            ) {
                actuators.push(Actuator {
                    name: joint.name.clone(),
                    joint: JointId(j),
                    idx_q: joint.idx_q,
                    idx_v: joint.idx_v,
                });
            }
        }
        let mut chains = vec![Vec::new(); model.njoints()];
        for (b, chain) in chains.iter_mut().enumerate().skip(1) {
            let joint = &model.joints()[b];
            let mut k = Some(joint.idx_v + joint.nv - 1);
            while let Some(i) = k {
                chain.push(i);
                k = model.dof_parent(i);
            }
        }
        let floating =
            model.njoints() > 1 && matches!(model.joints()[1].jtype, JointType::FreeFlyer);
        let n = actuators.len();
        let mut sm = Self {
            model,
            shapes: Vec::new(),
            env,
            config,
            actuators,
            default_pd: PdControl::zeros(n),
            chains,
            floating,
            max_contacts: 0,
            max_rows: 0,
            max_sources: 0,
            max_source_dofs: 0,
        };
        sm.shapes = shapes;
        sm.resize_capacity();
        Ok(sm)
    }

    fn resize_capacity(&mut self) {
        self.max_contacts = max_contacts(&self.shapes, &self.env);
        let per_contact = match self.config.contact.cone {
            ConeKind::Elliptic => 3,
            ConeKind::Pyramidal => 4,
        };
        self.max_rows = self.max_contacts * per_contact + self.actuators.len();
        // Row sources: each body with a shape, and each actuator's limit.
        let mut bodies: Vec<usize> = self.shapes.iter().map(|s| s.body.0).collect();
        bodies.sort_unstable();
        bodies.dedup();
        self.max_sources = bodies.len() + self.actuators.len();
        self.max_source_dofs = bodies.iter().map(|&b| self.chains[b].len()).sum::<usize>()
            + self
                .actuators
                .iter()
                .map(|a| self.chains[a.joint.0].len())
                .sum::<usize>();
    }

    /// Adds a collision shape on a body.
    ///
    /// # Errors
    /// An unknown body or a bad shape.
    pub fn with_shape(mut self, shape: BodyShape) -> Result<Self, SimBuildError> {
        if shape.body.0 == 0 || shape.body.0 >= self.model.njoints() {
            return Err(SimBuildError::BadBody(shape.body.0));
        }
        shape.shape.validate(&shape.name)?;
        self.shapes.push(shape);
        self.resize_capacity();
        Ok(self)
    }

    /// Keeps only the shapes for which `keep` is true.
    #[must_use]
    pub fn retain_shapes(mut self, keep: impl Fn(&BodyShape) -> bool) -> Self {
        self.shapes.retain(|s| keep(s));
        self.resize_capacity();
        self
    }

    /// Index of the actuator of a joint.
    #[must_use]
    pub fn actuator_index(&self, joint_name: &str) -> Option<usize> {
        self.actuators.iter().position(|a| a.name == joint_name)
    }

    /// Sets default PD gains of a joint's actuator.
    ///
    /// # Errors
    /// Unknown joint or non-finite/negative gains.
    pub fn set_gains(&mut self, joint_name: &str, kp: f64, kd: f64) -> Result<(), SimBuildError> {
        let i = self
            .actuator_index(joint_name)
            .ok_or_else(|| SimBuildError::UnknownName {
                what: "actuated joint",
                name: joint_name.to_string(),
            })?;
        if !(kp.is_finite() && kp >= 0.0) {
            return Err(SimBuildError::BadSetting {
                what: "kp",
                value: kp,
            });
        }
        if !(kd.is_finite() && kd >= 0.0) {
            return Err(SimBuildError::BadSetting {
                what: "kd",
                value: kd,
            });
        }
        self.default_pd.kp[i] = kp;
        self.default_pd.kd[i] = kd;
        Ok(())
    }

    /// Sets the default position target of a joint's actuator.
    ///
    /// # Errors
    /// Unknown joint or non-finite target.
    pub fn set_default_target(&mut self, joint_name: &str, q: f64) -> Result<(), SimBuildError> {
        let i = self
            .actuator_index(joint_name)
            .ok_or_else(|| SimBuildError::UnknownName {
                what: "actuated joint",
                name: joint_name.to_string(),
            })?;
        if !q.is_finite() {
            return Err(SimBuildError::BadSetting {
                what: "q_target",
                value: q,
            });
        }
        self.default_pd.q_target[i] = q;
        Ok(())
    }

    /// Name of the body that owns velocity coordinate `k` (for error messages).
    #[must_use]
    pub fn body_name_of_dof(&self, k: usize) -> &str {
        let j = self
            .model
            .joints()
            .iter()
            .position(|j| j.nv > 0 && k >= j.idx_v && k < j.idx_v + j.nv)
            .unwrap_or(0);
        &self.model.bodies()[j].name
    }

    /// Name of the body that owns configuration coordinate `k`.
    #[must_use]
    pub fn body_name_of_q(&self, k: usize) -> &str {
        let j = self
            .model
            .joints()
            .iter()
            .position(|j| j.nq > 0 && k >= j.idx_q && k < j.idx_q + j.nq)
            .unwrap_or(0);
        &self.model.bodies()[j].name
    }
}

/// An external wrench on a body: a world-frame force applied at a world point, plus a world torque.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct ExternalWrench {
    /// Force (N), world frame.
    pub force: Vector3<f64>,
    /// Torque (N·m), world frame.
    pub torque: Vector3<f64>,
    /// Application point of the force (m), world frame.
    pub point: Vector3<f64>,
}

/// Per-contact solution readout.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct ContactForce {
    /// Normal force magnitude (N).
    pub normal: f64,
    /// Tangential forces along the contact frame's two tangents (N).
    pub tangent: [f64; 2],
    /// Total force on the robot body in the world frame (N).
    pub world: Vector3<f64>,
}

/// The state and every buffer of one environment. Create with [`SimData::new`].
#[derive(Clone, Debug)]
pub struct SimData {
    /// Rigid-body buffers (kinematics, mass matrix and its factor, ...).
    pub data: Data,
    /// `[nq]` configuration. Written by integration.
    pub q: DVector<f64>,
    /// `[nv]` generalised velocity. Written by integration.
    pub v: DVector<f64>,
    /// Simulated time (s).
    pub time: f64,
    /// Steps taken.
    pub steps: u64,
    /// Environment index reported in errors (set by batches).
    pub env_index: usize,
    /// PD gains, targets, feed-forward torques (read by actuation; set by the caller).
    pub pd: PdControl,
    /// `[njoints]` external wrench per body (index = body id; set by the caller, kept until changed).
    pub external: Vec<ExternalWrench>,
    /// `[nv]` actuator torques of the last step (actuation).
    pub tau_actuator: DVector<f64>,
    /// `[nv]` passive damping torques −D v of the last step (velocities).
    pub tau_passive: DVector<f64>,
    /// `[nv]` generalised external forces of the last step (external wrenches).
    pub tau_external: DVector<f64>,
    /// `[nv]` generalised constraint forces Jᵀ f of the last step (constraint solve).
    pub tau_constraint: DVector<f64>,
    /// `[nv]` implicit diagonal K (kd of unclipped actuators + joint damping) of the last step.
    pub implicit_diag: DVector<f64>,
    /// `[nv]` unconstrained acceleration M̃⁻¹(τ − c) (constraint solve).
    pub acc_free: DVector<f64>,
    /// `[nv]` acceleration used by integration (constraint solve).
    pub acc: DVector<f64>,
    /// Contacts of the last positions stage (collision).
    pub contacts: Vec<Contact>,
    /// Contact frames (normal, tangent 1, tangent 2), one per contact (collision).
    pub contact_frames: Vec<Matrix3<f64>>,
    /// Forces per contact (constraint solve).
    pub contact_forces: Vec<ContactForce>,
    /// `[njoints]` total contact force on each body, world frame (constraint solve).
    pub body_contact_force: Vec<Vector3<f64>>,
    /// Number of joint-limit rows of the last step.
    pub active_limits: usize,
    /// The conic program of the last step.
    pub program: ConicProgram,
    /// Solution of the program (one entry per row).
    pub lambda: Vec<f64>,
    /// PGS report of the last solve.
    pub pgs_info: PgsInfo,
    /// `[njoints]` world twist of each body (world origin, world axes) at the step's starting state
    /// (velocities stage), or at the current state after [`readout::refresh`](super::readout::refresh).
    pub world_velocity: Vec<Motion>,
    // ---- scratch ----
    rows: RowSources,
    bias: core::BiasScratch,
    active_set: ActiveSetWork,
    rows_body: Vec<usize>,
    rows_pos: Vec<f64>,
    rows_kind: Vec<RowKind>,
    warm_keys: Vec<u64>,
    warm_vals: Vec<[f64; 4]>,
    new_keys: Vec<u64>,
    new_vals: Vec<[f64; 4]>,
    clipped: Vec<bool>,
    tmp_nv: DVector<f64>,
    rk: RkScratch,
    clarabel: Option<Box<ClarabelContactSolver>>,
}

/// What a constraint row stands for.
#[derive(Clone, Copy, Debug, PartialEq)]
enum RowKind {
    /// Row of contact `c` (component 0..3 elliptic: n, t1, t2; 0..4 pyramidal edges).
    Contact { contact: usize },
    /// Joint limit on velocity coordinate `dof` with sign +1 (lower) or −1 (upper).
    Limit,
}

#[derive(Clone, Debug)]
struct RkScratch {
    q0: DVector<f64>,
    v0: DVector<f64>,
    qs: DVector<f64>,
    /// A scaled velocity `h·v` handed to the crate's `integrate`.
    dq: DVector<f64>,
    kv: [DVector<f64>; 4],
    ka: [DVector<f64>; 4],
}

impl SimData {
    /// Buffers for `sm`, state at the model's neutral configuration, PD from `sm.default_pd`.
    #[must_use]
    pub fn new(sm: &SimModel) -> Self {
        let m = &sm.model;
        let nv = m.nv;
        let nj = m.njoints();
        let rows = sm.max_rows;
        let q = crate::configuration::neutral(m);
        Self {
            data: Data::new(m),
            q,
            v: DVector::zeros(nv),
            time: 0.0,
            steps: 0,
            env_index: 0,
            pd: sm.default_pd.clone(),
            external: vec![ExternalWrench::default(); nj],
            tau_actuator: DVector::zeros(nv),
            tau_passive: DVector::zeros(nv),
            tau_external: DVector::zeros(nv),
            tau_constraint: DVector::zeros(nv),
            implicit_diag: DVector::zeros(nv),
            acc_free: DVector::zeros(nv),
            acc: DVector::zeros(nv),
            contacts: Vec::with_capacity(sm.max_contacts),
            contact_frames: Vec::with_capacity(sm.max_contacts),
            contact_forces: Vec::with_capacity(sm.max_contacts),
            body_contact_force: vec![Vector3::zeros(); nj],
            active_limits: 0,
            program: ConicProgram::with_capacity(rows),
            lambda: Vec::with_capacity(rows),
            pgs_info: PgsInfo::default(),
            world_velocity: vec![Motion::zero(); nj],
            rows: RowSources::with_capacity(nj, rows, sm.max_sources, sm.max_source_dofs),
            bias: core::BiasScratch::new(nj),
            active_set: ActiveSetWork::with_capacity(rows),
            rows_body: Vec::with_capacity(rows),
            rows_pos: Vec::with_capacity(rows),
            rows_kind: Vec::with_capacity(rows),
            warm_keys: Vec::with_capacity(sm.max_contacts),
            warm_vals: Vec::with_capacity(sm.max_contacts),
            new_keys: Vec::with_capacity(sm.max_contacts),
            new_vals: Vec::with_capacity(sm.max_contacts),
            clipped: vec![false; sm.actuators.len()],
            tmp_nv: DVector::zeros(nv),
            rk: RkScratch {
                q0: DVector::zeros(m.nq),
                v0: DVector::zeros(nv),
                qs: DVector::zeros(m.nq),
                dq: DVector::zeros(nv),
                kv: std::array::from_fn(|_| DVector::zeros(nv)),
                ka: std::array::from_fn(|_| DVector::zeros(nv)),
            },
            clarabel: None,
        }
    }

    /// Sets the external wrench on body `b` (world force at world `point`, plus world torque).
    ///
    /// # Errors
    /// [`SimBuildError::BadBody`] for the world or an unknown body.
    pub fn set_external_wrench(
        &mut self,
        b: BodyId,
        force: Vector3<f64>,
        torque: Vector3<f64>,
        point: Vector3<f64>,
    ) -> Result<(), SimBuildError> {
        if b.0 == 0 || b.0 >= self.external.len() {
            return Err(SimBuildError::BadBody(b.0));
        }
        self.external[b.0] = ExternalWrench {
            force,
            torque,
            point,
        };
        Ok(())
    }

    /// Removes every external wrench.
    pub fn clear_external_wrenches(&mut self) {
        self.external.fill(ExternalWrench::default());
    }

    /// Row `i` of the last step's constraint Jacobian (contact rows in contact order, then joint
    /// limits; `program` row i), written densely into `out` (`[nv]`). Valid until the next step or
    /// [`readout::refresh`](super::readout::refresh) (it reads the step's motion subspaces).
    ///
    /// # Errors
    /// [`SimBuildError::BadLength`] when `i` is not a row or `out` is not `[nv]` long.
    pub fn constraint_row(
        &self,
        sm: &SimModel,
        i: usize,
        out: &mut [f64],
    ) -> Result<(), SimBuildError> {
        if i >= self.rows.len() {
            return Err(SimBuildError::BadLength {
                what: "constraint row index",
                got: i,
                expected: self.rows.len(),
            });
        }
        if out.len() != sm.model.nv {
            return Err(SimBuildError::BadLength {
                what: "constraint row buffer",
                got: out.len(),
                expected: sm.model.nv,
            });
        }
        self.rows
            .dense_row(&sm.chains, &self.data.joint_jacobians, i, out);
        Ok(())
    }

    /// Total contact force on a set of bodies (e.g. a foot), world frame, from the last step.
    #[must_use]
    pub fn contact_force_on(&self, bodies: &[BodyId]) -> Vector3<f64> {
        bodies
            .iter()
            .filter_map(|b| self.body_contact_force.get(b.0))
            .sum()
    }
}

/// The contact solver's warm start: the previous step's contact impulses, keyed by contact identity. It is the
/// only solver memory carried between steps, so a checkpoint of `q`, `v`, `time`, the PD settings and this
/// resumes a simulation bit for bit ([`SimData::warm_start`], [`SimData::set_warm_start`]).
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct WarmStart {
    /// Contact keys.
    pub keys: Vec<u64>,
    /// Impulse components per contact (unused trailing entries are zero).
    pub values: Vec<[f64; 4]>,
}

impl SimData {
    /// A copy of the contact solver's warm start.
    #[must_use]
    pub fn warm_start(&self) -> WarmStart {
        WarmStart {
            keys: self.warm_keys.clone(),
            values: self.warm_vals.clone(),
        }
    }

    /// Replaces the contact solver's warm start (e.g. from a checkpoint); entries beyond the shorter of the
    /// two vectors are dropped.
    pub fn set_warm_start(&mut self, w: &WarmStart) {
        let n = w.keys.len().min(w.values.len());
        self.warm_keys.clear();
        self.warm_keys.extend_from_slice(&w.keys[..n]);
        self.warm_vals.clear();
        self.warm_vals.extend_from_slice(&w.values[..n]);
    }
}

/// Deterministic contact frame: rows are the normal and two tangents.
fn contact_frame(n: &Vector3<f64>) -> Matrix3<f64> {
    let e = if n.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let t1 = n.cross(&e).normalize();
    let t2 = n.cross(&t1);
    Matrix3::from_rows(&[n.transpose(), t1.transpose(), t2.transpose()])
}

/// Advances the simulation by one step of `sm.config.dt`.
///
/// # Errors
/// [`StepError`] on a non-finite state/torque/force, a degenerate state or a solver failure; inputs are
/// checked before anything changes.
pub fn step(sm: &SimModel, sd: &mut SimData) -> Result<(), StepError> {
    check_inputs(sm, sd)?;
    match sm.config.integrator {
        Integrator::SemiImplicitEuler => step_euler(sm, sd)?,
        Integrator::Rk4 => step_rk4(sm, sd)?,
    }
    sd.time += sm.config.dt;
    sd.steps += 1;
    Ok(())
}

/// `Err(NonFinite)` for the first non-finite `(index, value)` of `values`; `body_of` names the body of
/// an index.
fn ensure_finite<'a>(
    env: usize,
    quantity: &'static str,
    mut values: impl Iterator<Item = (usize, f64)>,
    body_of: impl FnOnce(usize) -> &'a str,
) -> Result<(), StepError> {
    match values.find(|(_, x)| !x.is_finite()) {
        None => Ok(()),
        Some((index, value)) => Err(StepError::NonFinite {
            env,
            body: body_of(index).to_string(),
            quantity,
            index,
            value,
        }),
    }
}

/// `(index, value)` pairs of a vector.
fn indexed(x: &DVector<f64>) -> impl Iterator<Item = (usize, f64)> + '_ {
    x.iter().copied().enumerate()
}

/// A rigid-body algorithm's input error as a step error naming the environment and the body.
pub(crate) fn input_error(sm: &SimModel, env: usize, e: InputError) -> StepError {
    match e {
        InputError::DegenerateQuaternion { joint, norm } => StepError::Degenerate {
            env,
            body: sm
                .model
                .joint_id(&joint)
                .map_or(joint, |j| sm.model.bodies()[j.0].name.clone()),
            quantity: "free-flyer quaternion norm",
            value: norm,
        },
        InputError::NotPositiveDefinite { dof, value } => StepError::Degenerate {
            env,
            body: sm.body_name_of_dof(dof).to_string(),
            quantity: "mass matrix pivot",
            value,
        },
        InputError::NonFinite { what, index, value } => StepError::NonFinite {
            env,
            body: if what == "q" {
                sm.body_name_of_q(index)
            } else {
                sm.body_name_of_dof(index)
            }
            .to_string(),
            quantity: what,
            index,
            value,
        },
        error => StepError::Input { env, error },
    }
}

/// True when every entry is finite.
#[inline]
fn all_finite(x: &[f64]) -> bool {
    x.iter().all(|v| v.is_finite())
}

/// Rejects non-finite state, PD commands and wrenches before anything is computed.
fn check_inputs(sm: &SimModel, sd: &SimData) -> Result<(), StepError> {
    // Fast path: everything finite.
    let pd = &sd.pd;
    if all_finite(sd.q.as_slice())
        && all_finite(sd.v.as_slice())
        && [&pd.kp, &pd.kd, &pd.q_target, &pd.v_target, &pd.tau_ff]
            .iter()
            .all(|x| all_finite(x))
        && sd.external.iter().all(|w| {
            all_finite(w.force.as_slice())
                && all_finite(w.torque.as_slice())
                && all_finite(w.point.as_slice())
        })
    {
        return Ok(());
    }
    // Find and name the first offending value.
    let env = sd.env_index;
    let bodies = sm.model.bodies();
    ensure_finite(env, "q", indexed(&sd.q), |i| sm.body_name_of_q(i))?;
    ensure_finite(env, "v", indexed(&sd.v), |i| sm.body_name_of_dof(i))?;
    let commands = (0..sm.actuators.len()).flat_map(|a| {
        [
            pd.kp[a],
            pd.kd[a],
            pd.q_target[a],
            pd.v_target[a],
            pd.tau_ff[a],
        ]
        .map(|x| (a, x))
    });
    ensure_finite(env, "pd command", commands, |a| {
        &bodies[sm.actuators[a].joint.0].name
    })?;
    let wrenches = sd.external.iter().enumerate().flat_map(|(b, w)| {
        w.force
            .iter()
            .chain(w.torque.iter())
            .chain(w.point.iter())
            .map(move |&x| (b, x))
    });
    ensure_finite(env, "external wrench", wrenches, |b| &bodies[b].name)
}

/// Checks the new state for non-finite values.
fn check_state(sm: &SimModel, sd: &SimData) -> Result<(), StepError> {
    let env = sd.env_index;
    ensure_finite(env, "acceleration", indexed(&sd.acc), |i| {
        sm.body_name_of_dof(i)
    })?;
    ensure_finite(env, "v", indexed(&sd.v), |i| sm.body_name_of_dof(i))?;
    ensure_finite(env, "q", indexed(&sd.q), |i| sm.body_name_of_q(i))
}

/// Semi-implicit Euler step with contacts, limits, implicit PD and damping.
fn step_euler(sm: &SimModel, sd: &mut SimData) -> Result<(), StepError> {
    let m = &sm.model;
    let dt = sm.config.dt;
    let nv = m.nv;
    let env = sd.env_index;
    // ---- positions: placements, world motion subspaces and M (the crate's CRBA); narrow phase ----
    crate::crba(m, &mut sd.data, sd.q.as_slice()).map_err(|e| input_error(sm, env, e))?;
    collide(
        &sm.shapes,
        &sm.env,
        |b| sd.data.world_from_body[b.0],
        &mut sd.contacts,
    );
    if sd.contacts.len() > sm.max_contacts {
        return Err(StepError::TooManyContacts {
            env,
            contacts: sd.contacts.len(),
            capacity: sm.max_contacts,
        });
    }
    // ---- velocities: bias forces (and body twists) from the CRBA's kinematics; passive damping ----
    core::bias_forces(
        m,
        &sd.data.world_from_body,
        &sd.data.joint_jacobians,
        sd.v.as_slice(),
        &mut sd.world_velocity,
        &mut sd.bias,
        &mut sd.data.nle,
    );
    let damping = m.damping();
    for k in 0..nv {
        sd.tau_passive[k] = -damping[k] * sd.v[k];
        sd.implicit_diag[k] = damping[k];
    }
    // ---- actuation: PD with clipping; unclipped kd goes to the implicit diagonal ----
    pd_torques(
        sm,
        &sd.pd,
        sd.q.as_slice(),
        sd.v.as_slice(),
        &mut sd.tau_actuator,
        &mut sd.clipped,
    );
    for (a, act) in sm.actuators.iter().enumerate() {
        if !sd.clipped[a] {
            sd.implicit_diag[act.idx_v] += sd.pd.kd[a];
        }
    }
    // ---- external wrenches ----
    external_forces(sm, sd);
    // ---- factor M̃ = M + dt·K (the crate's LTDL) and the free acceleration ----
    let mm = sd.data.mass_matrix.as_mut_slice();
    for (k, kd) in sd.implicit_diag.iter().enumerate() {
        mm[k * nv + k] += dt * kd;
    }
    crate::ltdl_factor(m, &mut sd.data).map_err(|e| input_error(sm, env, e))?;
    for k in 0..nv {
        sd.acc_free[k] =
            sd.tau_actuator[k] + sd.tau_passive[k] + sd.tau_external[k] - sd.data.nle[k];
    }
    crate::ltdl_solve_in_place(m, &sd.data, sd.acc_free.as_mut_slice())
        .map_err(|e| input_error(sm, env, e))?;
    // ---- constraint solve ----
    constraints(sm, sd)?;
    // ---- integration on the manifold: v ← v + dt·a, q ← q ⊕ dt·v (the crate's integrate) ----
    for k in 0..nv {
        sd.v[k] += dt * sd.acc[k];
        sd.rk.dq[k] = dt * sd.v[k];
    }
    crate::integrate(
        m,
        sd.q.as_slice(),
        sd.rk.dq.as_slice(),
        sd.rk.qs.as_mut_slice(),
    )
    .map_err(|e| input_error(sm, env, e))?;
    std::mem::swap(&mut sd.q, &mut sd.rk.qs);
    check_state(sm, sd)
}

/// PD torques of every actuator at (q, v) into `tau` (other entries zero) and their clipping flags.
fn pd_torques(
    sm: &SimModel,
    pd: &PdControl,
    q: &[f64],
    v: &[f64],
    tau: &mut DVector<f64>,
    clipped: &mut [bool],
) {
    tau.fill(0.0);
    let effort = sm.model.effort_limit();
    for (a, act) in sm.actuators.iter().enumerate() {
        let k = act.idx_v;
        let (t, c) = pd_torque(
            pd.kp[a],
            pd.kd[a],
            pd.q_target[a],
            pd.v_target[a],
            pd.tau_ff[a],
            q[act.idx_q],
            v[k],
            effort[k],
        );
        tau[k] = t;
        clipped[a] = c;
    }
}

/// Generalised forces of the external wrenches: τ = J_pᵀ f + J_ωᵀ τ_w, into `sd.tau_external`.
fn external_forces(sm: &SimModel, sd: &mut SimData) {
    sd.tau_external.fill(0.0);
    for (b, w) in sd.external.iter().enumerate().skip(1) {
        if w.force == Vector3::zeros() && w.torque == Vector3::zeros() {
            continue;
        }
        for &k in &sm.chains[b] {
            let s = core::jac_column(&sd.data.joint_jacobians, k);
            let vp = s.linear + s.angular.cross(&w.point);
            sd.tau_external[k] += vp.dot(&w.force) + s.angular.dot(&w.torque);
        }
    }
}

/// Builds the rows, the Delassus matrix and the program, solves it and sets `sd.acc`.
fn constraints(sm: &SimModel, sd: &mut SimData) -> Result<(), StepError> {
    let m = &sm.model;
    let nv = m.nv;
    let dt = sm.config.dt;
    let params = &sm.config.contact;
    let (kstiff, bdamp) = params.stiffness_damping(dt);
    let per = match params.cone {
        ConeKind::Elliptic => 3,
        ConeKind::Pyramidal => 4,
    };
    // ---- rows: contact directions on their bodies (n, t1, t2 or the pyramid edges), then limits ----
    sd.contact_frames.clear();
    sd.rows.clear();
    sd.rows_body.clear();
    sd.rows_pos.clear();
    sd.rows_kind.clear();
    for (ci, c) in sd.contacts.iter().enumerate() {
        let fr = contact_frame(&c.normal);
        sd.contact_frames.push(fr);
        let row = |r: usize| Vector3::new(fr[(r, 0)], fr[(r, 1)], fr[(r, 2)]);
        let (n, t1, t2) = (row(0), row(1), row(2));
        let mu = c.friction;
        let dirs = match params.cone {
            ConeKind::Elliptic => [n, t1, t2, Vector3::zeros()],
            ConeKind::Pyramidal => [n + t1 * mu, n - t1 * mu, n + t2 * mu, n - t2 * mu],
        };
        let b = c.body.0;
        let chain_len = sm.chains[b].len();
        for (r, d) in dirs.iter().take(per).enumerate() {
            // Row velocity d · (V_lin + V_ang × p) = (d, p × d) · V_b.
            let pd = c.point.cross(d);
            sd.rows
                .push_body_row(b, chain_len, [d.x, d.y, d.z, pd.x, pd.y, pd.z]);
            sd.rows_body.push(b);
            let is_friction = params.cone == ConeKind::Elliptic && r > 0;
            sd.rows_pos.push(if is_friction { 0.0 } else { -c.depth });
            sd.rows_kind.push(RowKind::Contact { contact: ci });
        }
    }
    sd.active_limits = 0;
    if sm.config.joint_limits {
        let lo = m.lower_position_limit();
        let hi = m.upper_position_limit();
        for act in &sm.actuators {
            let qk = sd.q[act.idx_q];
            let (dist, sign) = if qk - lo[act.idx_q] < 0.0 {
                (qk - lo[act.idx_q], 1.0)
            } else if hi[act.idx_q] - qk < 0.0 {
                (hi[act.idx_q] - qk, -1.0)
            } else {
                continue;
            };
            let b = act.joint.0;
            sd.rows.push_dof_row(act.idx_v, b, sm.chains[b].len(), sign);
            sd.rows_body.push(b);
            sd.rows_pos.push(dist);
            sd.rows_kind.push(RowKind::Limit);
            sd.active_limits += 1;
        }
    }
    let n = sd.rows_body.len();
    // ---- Delassus A = J M̃⁻¹ Jᵀ through the factor; v and a₀ reduced to the row sources ----
    sd.program.reset(n);
    let jac = &sd.data.joint_jacobians;
    sd.rows.delassus(
        &sm.chains,
        jac,
        sd.data.mass_matrix_factor.as_slice(),
        &sd.data.mass_matrix_factor_dinv,
        nv,
        &mut sd.program.h,
    );
    sd.rows.reduce(
        &sm.chains,
        jac,
        &sd.world_velocity,
        sd.v.as_slice(),
        sd.acc_free.as_slice(),
    );
    // ---- regulariser, reference acceleration and the linear term ----
    let mut r = 0;
    while r < n {
        let (len, depth, mu) = match sd.rows_kind[r] {
            RowKind::Contact { contact } => {
                let c = &sd.contacts[contact];
                (per, c.depth, c.friction)
            }
            RowKind::Limit => (1, -sd.rows_pos[r], 0.0),
        };
        let d = params.solimp.impedance(depth);
        let ratio = (1.0 - d) / d;
        for i in r..r + len {
            let (vel, afree) = sd.rows.row_velocity_and_free_acc(i);
            let aii = sd.program.h[i * n + i];
            let reg = match (sd.rows_kind[i], params.cone) {
                (RowKind::Contact { .. }, ConeKind::Elliptic) if i > r => {
                    ratio * sd.program.h[r * n + r] / params.impratio
                }
                (RowKind::Contact { .. }, ConeKind::Elliptic) | (RowKind::Limit, _) => ratio * aii,
                (RowKind::Contact { .. }, ConeKind::Pyramidal) => {
                    2.0 * mu * mu * ratio * aii / params.impratio
                }
            };
            let reg = reg.max(1e-15);
            let aref = -bdamp * vel - kstiff * d * sd.rows_pos[i];
            sd.program.r[i] = reg;
            sd.program.h[i * n + i] += reg;
            sd.program.g[i] = afree - aref;
        }
        match sd.rows_kind[r] {
            RowKind::Contact { .. } if params.cone == ConeKind::Elliptic => {
                sd.program.blocks.push(Block::Cone { start: r, mu });
            }
            _ => {
                for i in r..r + len {
                    sd.program.blocks.push(Block::NonNeg { start: i });
                }
            }
        }
        r += len;
    }
    // ---- warm start from the previous step's contact forces ----
    sd.lambda.clear();
    sd.lambda.resize(n, 0.0);
    for (ci, c) in sd.contacts.iter().enumerate() {
        let key = c.key();
        if let Some(p) = sd.warm_keys.iter().position(|&k| k == key) {
            let base = ci * per;
            sd.lambda[base..base + per].copy_from_slice(&sd.warm_vals[p][..per]);
        }
    }
    // ---- solve ----
    if n > 0 {
        match sm.config.solver {
            SolverKind::Pgs => {
                sd.pgs_info = solve_fast(
                    &sd.program,
                    &mut sd.lambda,
                    &sm.config.pgs,
                    &mut sd.active_set,
                );
            }
            SolverKind::Clarabel => {
                let solver = sd
                    .clarabel
                    .get_or_insert_with(|| Box::new(ClarabelContactSolver::new(1e-10)));
                solver
                    .solve(&sd.program, &mut sd.lambda)
                    .map_err(|reason| StepError::Solver {
                        env: sd.env_index,
                        solver: "clarabel",
                        reason,
                        contacts: sd.contacts.len(),
                    })?;
            }
        }
    }
    let bodies = m.bodies();
    ensure_finite(
        sd.env_index,
        "constraint force",
        sd.lambda.iter().copied().enumerate(),
        |i| &bodies[sd.rows_body[i]].name,
    )?;
    // ---- keep the solution for the next warm start ----
    sd.new_keys.clear();
    sd.new_vals.clear();
    for (ci, c) in sd.contacts.iter().enumerate() {
        let mut vals = [0.0; 4];
        vals[..per].copy_from_slice(&sd.lambda[ci * per..ci * per + per]);
        sd.new_keys.push(c.key());
        sd.new_vals.push(vals);
    }
    std::mem::swap(&mut sd.warm_keys, &mut sd.new_keys);
    std::mem::swap(&mut sd.warm_vals, &mut sd.new_vals);
    // ---- generalised constraint force Jᵀ f and the constrained acceleration a₀ + M̃⁻¹ Jᵀ f ----
    sd.tau_constraint.fill(0.0);
    sd.rows.add_transpose_times(
        &sm.chains,
        &sd.data.joint_jacobians,
        &sd.lambda,
        sd.tau_constraint.as_mut_slice(),
    );
    sd.tmp_nv.copy_from(&sd.tau_constraint);
    crate::ltdl_solve_in_place(m, &sd.data, sd.tmp_nv.as_mut_slice())
        .map_err(|e| input_error(sm, sd.env_index, e))?;
    for k in 0..nv {
        sd.acc[k] = sd.acc_free[k] + sd.tmp_nv[k];
    }
    // ---- contact force readouts ----
    sd.contact_forces.clear();
    sd.body_contact_force.fill(Vector3::zeros());
    for (ci, c) in sd.contacts.iter().enumerate() {
        let l = &sd.lambda[ci * per..ci * per + per];
        let (fnorm, t1, t2) = match params.cone {
            ConeKind::Elliptic => (l[0], l[1], l[2]),
            ConeKind::Pyramidal => (
                l.iter().sum(),
                c.friction * (l[0] - l[1]),
                c.friction * (l[2] - l[3]),
            ),
        };
        let fr = &sd.contact_frames[ci];
        let world =
            fr.row(0).transpose() * fnorm + fr.row(1).transpose() * t1 + fr.row(2).transpose() * t2;
        sd.contact_forces.push(ContactForce {
            normal: fnorm,
            tangent: [t1, t2],
            world,
        });
        sd.body_contact_force[c.body.0] += world;
    }
    Ok(())
}

/// Contact-free acceleration at (q, v) with explicit PD, damping and external wrenches, into
/// `sd.rk.ka[which]`.
fn free_acceleration(
    sm: &SimModel,
    sd: &mut SimData,
    q: &DVector<f64>,
    v: &DVector<f64>,
    which: usize,
) -> Result<(), StepError> {
    let m = &sm.model;
    let env = sd.env_index;
    crate::crba(m, &mut sd.data, q.as_slice()).map_err(|e| input_error(sm, env, e))?;
    core::bias_forces(
        m,
        &sd.data.world_from_body,
        &sd.data.joint_jacobians,
        v.as_slice(),
        &mut sd.world_velocity,
        &mut sd.bias,
        &mut sd.data.nle,
    );
    crate::ltdl_factor(m, &mut sd.data).map_err(|e| input_error(sm, env, e))?;
    pd_torques(
        sm,
        &sd.pd,
        q.as_slice(),
        v.as_slice(),
        &mut sd.tau_actuator,
        &mut sd.clipped,
    );
    external_forces(sm, sd);
    let damping = m.damping();
    let out = &mut sd.rk.ka[which];
    for k in 0..m.nv {
        out[k] = sd.tau_actuator[k] + sd.tau_external[k] - damping[k] * v[k] - sd.data.nle[k];
    }
    crate::ltdl_solve_in_place(m, &sd.data, out.as_mut_slice()).map_err(|e| input_error(sm, env, e))
}

/// Classic RK4 on (q, v), in its Runge-Kutta-Munthe-Kaas form on the free flyer's SE(3) (stage
/// velocities mapped to the tangent space at q0 by dexp⁻¹); no contacts or limits.
fn step_rk4(sm: &SimModel, sd: &mut SimData) -> Result<(), StepError> {
    let m = &sm.model;
    let dt = sm.config.dt;
    let env = sd.env_index;
    sd.rk.q0.copy_from(&sd.q);
    sd.rk.v0.copy_from(&sd.v);
    let weights = [0.5 * dt, 0.5 * dt, dt];
    // Stage 1 at (q0, v0).
    sd.rk.kv[0].copy_from(&sd.rk.v0);
    let mut qs = std::mem::take(&mut sd.rk.qs);
    let mut vs = std::mem::take(&mut sd.tmp_nv);
    qs.copy_from(&sd.rk.q0);
    vs.copy_from(&sd.rk.v0);
    let mut result = free_acceleration(sm, sd, &qs, &vs, 0);
    for s in 1..4 {
        if result.is_err() {
            break;
        }
        // State of stage s: q = q0 ⊕ h·kv[s−1], v = v0 + h·ka[s−1].
        let h = weights[s - 1];
        for k in 0..m.nv {
            sd.rk.dq[k] = h * sd.rk.kv[s - 1][k];
            vs[k] = sd.rk.v0[k] + h * sd.rk.ka[s - 1][k];
        }
        result = crate::integrate(
            m,
            sd.rk.q0.as_slice(),
            sd.rk.dq.as_slice(),
            qs.as_mut_slice(),
        )
        .map_err(|e| input_error(sm, env, e));
        if result.is_err() {
            break;
        }
        // Tangent velocity at q0 (RKMK): kv = dexp⁻¹(ξ) v with ξ = h·kv[s−1] for the free flyer.
        let (done, rest) = sd.rk.kv.split_at_mut(s);
        rest[0].copy_from(&vs);
        core::dexp_inv_correct(m, &done[s - 1], h, &mut rest[0]);
        result = free_acceleration(sm, sd, &qs, &vs, s);
    }
    if result.is_ok() {
        // Combine: v = v0 + dt/6 (a1 + 2a2 + 2a3 + a4), q = q0 ⊕ dt/6 (v1 + 2v2 + 2v3 + v4).
        let (kv, ka) = (&sd.rk.kv, &sd.rk.ka);
        for k in 0..m.nv {
            let vk = (kv[0][k] + 2.0 * kv[1][k] + 2.0 * kv[2][k] + kv[3][k]) / 6.0;
            let ak = (ka[0][k] + 2.0 * ka[1][k] + 2.0 * ka[2][k] + ka[3][k]) / 6.0;
            sd.rk.dq[k] = dt * vk;
            sd.acc[k] = ak;
            sd.v[k] = sd.rk.v0[k] + dt * ak;
        }
        result = crate::integrate(
            m,
            sd.rk.q0.as_slice(),
            sd.rk.dq.as_slice(),
            sd.q.as_mut_slice(),
        )
        .map_err(|e| input_error(sm, env, e));
    }
    sd.rk.qs = qs;
    sd.tmp_nv = vs;
    result?;
    sd.contacts.clear();
    sd.contact_forces.clear();
    check_state(sm, sd)
}

/// A simulation: a shared [`SimModel`] and one environment's [`SimData`].
#[derive(Clone, Debug)]
pub struct Sim {
    /// Shared model, shapes, environment and settings.
    pub model: Arc<SimModel>,
    /// State and buffers.
    pub data: SimData,
}

impl Sim {
    /// A simulation at the neutral configuration.
    #[must_use]
    pub fn new(model: Arc<SimModel>) -> Self {
        let data = SimData::new(&model);
        Self { model, data }
    }

    /// One step.
    ///
    /// # Errors
    /// See [`step`].
    pub fn step(&mut self) -> Result<(), StepError> {
        step(&self.model, &mut self.data)
    }

    /// World placement of a body at the current state (recomputes kinematics).
    ///
    /// # Errors
    /// A degenerate or non-finite configuration, see [`super::readout::try_refresh`].
    pub fn body_pose(&mut self, b: BodyId) -> Result<SE3, StepError> {
        super::readout::try_refresh(&self.model, &mut self.data)?;
        Ok(super::readout::body_pose(&self.data, b))
    }
}
