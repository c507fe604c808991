//! The time step: positions → velocities → actuation → external wrenches → constraint solve → integration.
//!
//! Every stage writes documented fields of [`SimData`]; no stage allocates once the buffers exist (the
//! Clarabel reference solver excepted). See `docs/pipeline.md`.

use std::sync::Arc;

use nalgebra::{DVector, Matrix3, Vector3};

use crate::ids::{BodyId, JointId};
use crate::model::{JointType, Model};
use crate::spatial::SE3;
use crate::Data;

use super::actuator::{pd_torque, PdControl};
use super::clarabel_solver::ClarabelContactSolver;
use super::collision::{collide, max_contacts, BodyShape, Contact, Environment, Shape};
use super::contact::{
    solve_pgs, Block, ConeKind, ConicProgram, ContactParams, PgsInfo, PgsSettings,
};
use super::core;
use super::error::{SimBuildError, StepError};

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
    // ---- scratch ----
    rows_jac: Vec<f64>,
    rows_y: Vec<f64>,
    rows_body: Vec<usize>,
    rows_pos: Vec<f64>,
    rows_kind: Vec<RowKind>,
    warm_keys: Vec<u64>,
    warm_vals: Vec<[f64; 4]>,
    new_keys: Vec<u64>,
    new_vals: Vec<[f64; 4]>,
    point_jac: Vec<f64>,
    clipped: Vec<bool>,
    tmp_nv: DVector<f64>,
    rk: RkScratch,
    clarabel: Option<Box<ClarabelContactSolver>>,
    composite: Vec<core::WorldInertia>,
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
            rows_jac: Vec::with_capacity(rows * nv),
            rows_y: Vec::with_capacity(rows * nv),
            rows_body: Vec::with_capacity(rows),
            rows_pos: Vec::with_capacity(rows),
            rows_kind: Vec::with_capacity(rows),
            warm_keys: Vec::with_capacity(sm.max_contacts),
            warm_vals: Vec::with_capacity(sm.max_contacts),
            new_keys: Vec::with_capacity(sm.max_contacts),
            new_vals: Vec::with_capacity(sm.max_contacts),
            point_jac: vec![0.0; 3 * nv],
            clipped: vec![false; sm.actuators.len()],
            tmp_nv: DVector::zeros(nv),
            rk: RkScratch {
                q0: DVector::zeros(m.nq),
                v0: DVector::zeros(nv),
                qs: DVector::zeros(m.nq),
                kv: std::array::from_fn(|_| DVector::zeros(nv)),
                ka: std::array::from_fn(|_| DVector::zeros(nv)),
            },
            clarabel: None,
            composite: Vec::with_capacity(nj),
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

/// Writes the 3 × nv Jacobian (row-major in `out`) of the world velocity of world point `p` on body `b`.
/// Only the columns on the body's chain are written; the others must already be zero.
fn point_jacobian(chain: &[usize], data: &Data, p: &Vector3<f64>, nv: usize, out: &mut [f64]) {
    for &k in chain {
        let col = data.joint_jacobians.column(k);
        let lin = Vector3::new(col[0], col[1], col[2]);
        let ang = Vector3::new(col[3], col[4], col[5]);
        let vp = lin + ang.cross(p);
        out[k] = vp.x;
        out[nv + k] = vp.y;
        out[2 * nv + k] = vp.z;
    }
}

/// Clears the columns of `chain` in a 3 × nv row-major buffer.
fn clear_chain(chain: &[usize], nv: usize, out: &mut [f64]) {
    for &k in chain {
        out[k] = 0.0;
        out[nv + k] = 0.0;
        out[2 * nv + k] = 0.0;
    }
}

/// Advances the simulation by one step of `sm.config.dt`.
///
/// # Errors
/// [`StepError`] on a non-finite state/torque/force or a solver failure; the state is then left at the
/// start of the step.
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

/// Rejects non-finite state, targets and wrenches before anything is computed.
fn check_inputs(sm: &SimModel, sd: &SimData) -> Result<(), StepError> {
    let env = sd.env_index;
    if let Some((i, &x)) = sd.q.iter().enumerate().find(|(_, x)| !x.is_finite()) {
        return Err(StepError::NonFinite {
            env,
            body: sm.body_name_of_q(i).to_string(),
            quantity: "q",
            index: i,
            value: x,
        });
    }
    if let Some((i, &x)) = sd.v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
        return Err(StepError::NonFinite {
            env,
            body: sm.body_name_of_dof(i).to_string(),
            quantity: "v",
            index: i,
            value: x,
        });
    }
    for (a, act) in sm.actuators.iter().enumerate() {
        let vals = [
            sd.pd.kp[a],
            sd.pd.kd[a],
            sd.pd.q_target[a],
            sd.pd.v_target[a],
            sd.pd.tau_ff[a],
        ];
        if let Some(&x) = vals.iter().find(|x| !x.is_finite()) {
            return Err(StepError::NonFinite {
                env,
                body: sm.model.bodies()[act.joint.0].name.clone(),
                quantity: "pd command",
                index: a,
                value: x,
            });
        }
    }
    for (b, w) in sd.external.iter().enumerate() {
        let all = w.force.iter().chain(w.torque.iter()).chain(w.point.iter());
        if let Some(&x) = all.clone().find(|x| !x.is_finite()) {
            return Err(StepError::NonFinite {
                env,
                body: sm.model.bodies()[b].name.clone(),
                quantity: "external wrench",
                index: b,
                value: x,
            });
        }
    }
    Ok(())
}

/// Semi-implicit Euler step with contacts, limits, implicit PD and damping.
fn step_euler(sm: &SimModel, sd: &mut SimData) -> Result<(), StepError> {
    let m = &sm.model;
    let dt = sm.config.dt;
    let nv = m.nv;
    // ---- positions: kinematics, joint Jacobians, collision, mass matrix ----
    core::kinematics(m, &mut sd.data, &sd.q);
    core::mass_matrix(m, &mut sd.data, &mut sd.composite);
    collide(
        &sm.shapes,
        &sm.env,
        |b| sd.data.world_from_body[b.0],
        &mut sd.contacts,
    );
    if sd.contacts.len() > sm.max_contacts {
        return Err(StepError::TooManyContacts {
            env: sd.env_index,
            contacts: sd.contacts.len(),
            capacity: sm.max_contacts,
        });
    }
    // ---- velocities: bias forces and passive damping ----
    core::bias_forces(m, &mut sd.data, &sd.q, &sd.v);
    let damping = m.damping();
    for k in 0..nv {
        sd.tau_passive[k] = -damping[k] * sd.v[k];
        sd.implicit_diag[k] = damping[k];
    }
    // ---- actuation: PD with clipping; unclipped kd goes to the implicit diagonal ----
    actuation(sm, sd);
    // ---- external wrenches ----
    external_forces(sm, sd);
    // ---- factor M̃ = M + dt·K and the free acceleration ----
    for k in 0..nv {
        sd.data.mass_matrix[(k, k)] += dt * sd.implicit_diag[k];
    }
    core::factor(m, &mut sd.data);
    for k in 0..nv {
        sd.acc_free[k] =
            sd.tau_actuator[k] + sd.tau_passive[k] + sd.tau_external[k] - sd.data.nle[k];
    }
    core::solve_in_place(m, &sd.data, &mut sd.acc_free);
    // ---- constraint solve ----
    constraints(sm, sd)?;
    // ---- integration on the manifold ----
    for k in 0..nv {
        sd.v[k] += dt * sd.acc[k];
    }
    core::integrate_in_place(m, &mut sd.q, &sd.v, dt, &mut sd.rk.qs);
    check_state(sm, sd)
}

/// Actuator torques into `sd.tau_actuator`, implicit kd into `sd.implicit_diag`.
fn actuation(sm: &SimModel, sd: &mut SimData) {
    sd.tau_actuator.fill(0.0);
    let effort = sm.model.effort_limit();
    for (a, act) in sm.actuators.iter().enumerate() {
        let k = act.idx_v;
        let (tau, clipped) = pd_torque(
            sd.pd.kp[a],
            sd.pd.kd[a],
            sd.pd.q_target[a],
            sd.pd.v_target[a],
            sd.pd.tau_ff[a],
            sd.q[act.idx_q],
            sd.v[k],
            effort[k],
        );
        sd.tau_actuator[k] = tau;
        sd.clipped[a] = clipped;
        if !clipped {
            sd.implicit_diag[k] += sd.pd.kd[a];
        }
    }
}

/// Generalised forces of the external wrenches: τ = J_pᵀ f + J_ωᵀ τ_w.
fn external_forces(sm: &SimModel, sd: &mut SimData) {
    sd.tau_external.fill(0.0);
    for (b, w) in sd.external.iter().enumerate().skip(1) {
        if w.force == Vector3::zeros() && w.torque == Vector3::zeros() {
            continue;
        }
        for &k in &sm.chains[b] {
            let col = sd.data.joint_jacobians.column(k);
            let lin = Vector3::new(col[0], col[1], col[2]);
            let ang = Vector3::new(col[3], col[4], col[5]);
            let vp = lin + ang.cross(&w.point);
            sd.tau_external[k] += vp.dot(&w.force) + ang.dot(&w.torque);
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
    // Contact frames.
    sd.contact_frames.clear();
    for c in &sd.contacts {
        sd.contact_frames.push(contact_frame(&c.normal));
    }
    // ---- rows: contact Jacobians (and pyramid edges), then joint limits ----
    sd.rows_jac.clear();
    sd.rows_body.clear();
    sd.rows_pos.clear();
    sd.rows_kind.clear();
    for (ci, c) in sd.contacts.iter().enumerate() {
        let chain = &sm.chains[c.body.0];
        point_jacobian(chain, &sd.data, &c.point, nv, &mut sd.point_jac);
        let fr = &sd.contact_frames[ci];
        let dir_rows: [[f64; 3]; 4];
        let ndir = match params.cone {
            ConeKind::Elliptic => {
                dir_rows = [
                    [fr[(0, 0)], fr[(0, 1)], fr[(0, 2)]],
                    [fr[(1, 0)], fr[(1, 1)], fr[(1, 2)]],
                    [fr[(2, 0)], fr[(2, 1)], fr[(2, 2)]],
                    [0.0; 3],
                ];
                3
            }
            ConeKind::Pyramidal => {
                let mu = c.friction;
                let e = |s: f64, t: usize| -> [f64; 3] {
                    [
                        fr[(0, 0)] + s * mu * fr[(t, 0)],
                        fr[(0, 1)] + s * mu * fr[(t, 1)],
                        fr[(0, 2)] + s * mu * fr[(t, 2)],
                    ]
                };
                dir_rows = [e(1.0, 1), e(-1.0, 1), e(1.0, 2), e(-1.0, 2)];
                4
            }
        };
        for (r, d) in dir_rows.iter().enumerate().take(ndir) {
            let base = sd.rows_jac.len();
            sd.rows_jac.resize(base + nv, 0.0);
            for &k in chain {
                sd.rows_jac[base + k] = d[0] * sd.point_jac[k]
                    + d[1] * sd.point_jac[nv + k]
                    + d[2] * sd.point_jac[2 * nv + k];
            }
            sd.rows_body.push(c.body.0);
            let is_friction = params.cone == ConeKind::Elliptic && r > 0;
            sd.rows_pos.push(if is_friction { 0.0 } else { -c.depth });
            sd.rows_kind.push(RowKind::Contact { contact: ci });
        }
        clear_chain(chain, nv, &mut sd.point_jac);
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
            let base = sd.rows_jac.len();
            sd.rows_jac.resize(base + nv, 0.0);
            sd.rows_jac[base + act.idx_v] = sign;
            sd.rows_body.push(act.joint.0);
            sd.rows_pos.push(dist);
            sd.rows_kind.push(RowKind::Limit);
            sd.active_limits += 1;
        }
    }
    let n = sd.rows_body.len();
    // ---- Delassus A = Yᵀ D⁻¹ Y with Y = L⁻ᵀ Jᵀ (tree-sparse) ----
    sd.rows_y.clear();
    sd.rows_y.extend_from_slice(&sd.rows_jac);
    for r in 0..n {
        let chain = &sm.chains[sd.rows_body[r]];
        core::solve_lt_on_chain(&sd.data, chain, &mut sd.rows_y[r * nv..(r + 1) * nv], m);
    }
    let dinv = &sd.data.mass_matrix_factor_dinv;
    sd.program.reset(n);
    for a in 0..n {
        let ya = &sd.rows_y[a * nv..(a + 1) * nv];
        let chain_a = &sm.chains[sd.rows_body[a]];
        for b in a..n {
            let yb = &sd.rows_y[b * nv..(b + 1) * nv];
            let mut s = 0.0;
            for &k in chain_a {
                s += ya[k] * yb[k] * dinv[k];
            }
            sd.program.h[a * n + b] = s;
            sd.program.h[b * n + a] = s;
        }
    }
    // ---- regulariser, reference acceleration and the linear term ----
    let mut r = 0;
    while r < n {
        let (len, depth, mu) = match sd.rows_kind[r] {
            RowKind::Contact { contact } => {
                let c = &sd.contacts[contact];
                (
                    if params.cone == ConeKind::Elliptic {
                        3
                    } else {
                        4
                    },
                    c.depth,
                    c.friction,
                )
            }
            RowKind::Limit => (1, -sd.rows_pos[r], 0.0),
        };
        let d = params.solimp.impedance(depth);
        let ratio = (1.0 - d) / d;
        for i in r..r + len {
            let jrow = &sd.rows_jac[i * nv..(i + 1) * nv];
            let chain = &sm.chains[sd.rows_body[i]];
            let (mut vel, mut afree) = (0.0, 0.0);
            for &k in chain {
                vel += jrow[k] * sd.v[k];
                afree += jrow[k] * sd.acc_free[k];
            }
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
    let per = if params.cone == ConeKind::Elliptic {
        3
    } else {
        4
    };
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
                sd.pgs_info = solve_pgs(&sd.program, &mut sd.lambda, &sm.config.pgs);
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
    if let Some((i, &x)) = sd.lambda.iter().enumerate().find(|(_, x)| !x.is_finite()) {
        return Err(StepError::NonFinite {
            env: sd.env_index,
            body: m.bodies()[sd.rows_body[i]].name.clone(),
            quantity: "constraint force",
            index: i,
            value: x,
        });
    }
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
    // ---- generalised constraint force Jᵀ f and the constrained acceleration ----
    sd.tau_constraint.fill(0.0);
    for i in 0..n {
        let f = sd.lambda[i];
        if f == 0.0 {
            continue;
        }
        let jrow = &sd.rows_jac[i * nv..(i + 1) * nv];
        for &k in &sm.chains[sd.rows_body[i]] {
            sd.tau_constraint[k] += jrow[k] * f;
        }
    }
    sd.tmp_nv.copy_from(&sd.tau_constraint);
    core::solve_in_place(m, &sd.data, &mut sd.tmp_nv);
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

/// Checks the new state for non-finite values.
fn check_state(sm: &SimModel, sd: &SimData) -> Result<(), StepError> {
    let env = sd.env_index;
    if let Some((i, &x)) = sd.acc.iter().enumerate().find(|(_, x)| !x.is_finite()) {
        return Err(StepError::NonFinite {
            env,
            body: sm.body_name_of_dof(i).to_string(),
            quantity: "acceleration",
            index: i,
            value: x,
        });
    }
    if let Some((i, &x)) = sd.v.iter().enumerate().find(|(_, x)| !x.is_finite()) {
        return Err(StepError::NonFinite {
            env,
            body: sm.body_name_of_dof(i).to_string(),
            quantity: "v",
            index: i,
            value: x,
        });
    }
    if let Some((i, &x)) = sd.q.iter().enumerate().find(|(_, x)| !x.is_finite()) {
        return Err(StepError::NonFinite {
            env,
            body: sm.body_name_of_q(i).to_string(),
            quantity: "q",
            index: i,
            value: x,
        });
    }
    Ok(())
}

/// Contact-free acceleration at (q, v) with explicit PD, damping and external wrenches, into `out`.
fn free_acceleration(
    sm: &SimModel,
    sd: &mut SimData,
    q: &DVector<f64>,
    v: &DVector<f64>,
    which: usize,
) {
    let m = &sm.model;
    core::kinematics(m, &mut sd.data, q);
    core::mass_matrix(m, &mut sd.data, &mut sd.composite);
    core::bias_forces(m, &mut sd.data, q, v);
    core::factor(m, &mut sd.data);
    let damping = m.damping();
    let effort = m.effort_limit();
    let out = &mut sd.rk.ka[which];
    for k in 0..m.nv {
        out[k] = -damping[k] * v[k] - sd.data.nle[k];
    }
    for (a, act) in sm.actuators.iter().enumerate() {
        let (tau, _) = pd_torque(
            sd.pd.kp[a],
            sd.pd.kd[a],
            sd.pd.q_target[a],
            sd.pd.v_target[a],
            sd.pd.tau_ff[a],
            q[act.idx_q],
            v[act.idx_v],
            effort[act.idx_v],
        );
        out[act.idx_v] += tau;
    }
    sd.tau_external.fill(0.0);
    for (b, w) in sd.external.iter().enumerate().skip(1) {
        for &k in &sm.chains[b] {
            let col = sd.data.joint_jacobians.column(k);
            let lin = Vector3::new(col[0], col[1], col[2]);
            let ang = Vector3::new(col[3], col[4], col[5]);
            sd.tau_external[k] += (lin + ang.cross(&w.point)).dot(&w.force) + ang.dot(&w.torque);
        }
    }
    for k in 0..m.nv {
        out[k] += sd.tau_external[k];
    }
    core::solve_in_place(m, &sd.data, out);
}

/// Classic RK4 on (q, v), in its Runge-Kutta-Munthe-Kaas form on the free flyer's SE(3) (stage
/// velocities mapped to the tangent space at q0 by dexp⁻¹); no contacts or limits.
fn step_rk4(sm: &SimModel, sd: &mut SimData) -> Result<(), StepError> {
    let m = &sm.model;
    let dt = sm.config.dt;
    sd.rk.q0.copy_from(&sd.q);
    sd.rk.v0.copy_from(&sd.v);
    let weights = [0.5 * dt, 0.5 * dt, dt];
    // Stage 1 at (q0, v0).
    sd.rk.kv[0].copy_from(&sd.rk.v0);
    let mut qs = std::mem::take(&mut sd.rk.qs);
    let mut vs = std::mem::take(&mut sd.tmp_nv);
    qs.copy_from(&sd.rk.q0);
    vs.copy_from(&sd.rk.v0);
    free_acceleration(sm, sd, &qs, &vs, 0);
    for s in 1..4 {
        // State of stage s: q = q0 ⊕ h·kv[s−1], v = v0 + h·ka[s−1].
        let h = weights[s - 1];
        qs.copy_from(&sd.rk.q0);
        core::integrate_in_place(m, &mut qs, &sd.rk.kv[s - 1], h, &mut sd.rk.qs);
        for k in 0..m.nv {
            vs[k] = sd.rk.v0[k] + h * sd.rk.ka[s - 1][k];
        }
        // Tangent velocity at q0 (RKMK): kv = dexp⁻¹(ξ) v with ξ = h·kv[s−1] for the free flyer.
        let (done, rest) = sd.rk.kv.split_at_mut(s);
        rest[0].copy_from(&vs);
        core::dexp_inv_correct(m, &done[s - 1], h, &mut rest[0]);
        free_acceleration(sm, sd, &qs, &vs, s);
    }
    // Combine: v = v0 + dt/6 (a1 + 2a2 + 2a3 + a4), q = q0 ⊕ dt/6 (v1 + 2v2 + 2v3 + v4).
    for k in 0..m.nv {
        let kv =
            (sd.rk.kv[0][k] + 2.0 * sd.rk.kv[1][k] + 2.0 * sd.rk.kv[2][k] + sd.rk.kv[3][k]) / 6.0;
        let ka =
            (sd.rk.ka[0][k] + 2.0 * sd.rk.ka[1][k] + 2.0 * sd.rk.ka[2][k] + sd.rk.ka[3][k]) / 6.0;
        vs[k] = kv;
        sd.acc[k] = ka;
        sd.v[k] = sd.rk.v0[k] + dt * ka;
    }
    sd.q.copy_from(&sd.rk.q0);
    core::integrate_in_place(m, &mut sd.q, &vs, dt, &mut qs);
    sd.rk.qs = qs;
    sd.tmp_nv = vs;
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
    pub fn body_pose(&mut self, b: BodyId) -> SE3 {
        core::kinematics(&self.model.model, &mut self.data.data, &self.data.q);
        self.data.data.world_from_body[b.0]
    }
}
