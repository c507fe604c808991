//! The state and every buffer of one environment ([`SimData`]), and the per-contact and external-wrench
//! records it holds.

use nalgebra::{DVector, Matrix3, Vector3};

use crate::ids::BodyId;
use crate::sim::actuator::PdControl;
use crate::sim::clarabel_solver::ClarabelContactSolver;
use crate::sim::collision::Contact;
use crate::sim::contact::{ActiveSetWork, ConicProgram, PgsInfo};
use crate::sim::core;
use crate::sim::error::SimBuildError;
use crate::sim::rows::RowSources;
use crate::spatial::Motion;
use crate::Data;

use super::model::SimModel;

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
    /// (velocities stage), or at the current state after [`readout::refresh`](crate::sim::readout::refresh).
    pub world_velocity: Vec<Motion>,
    // ---- scratch (written and read by the stages in this module's files) ----
    /// The constraint rows on their sources (bodies and limited dofs) and the reduced quantities.
    pub(super) rows: RowSources,
    /// Scratch of the bias-force recursion.
    pub(super) bias: core::BiasScratch,
    /// Scratch of the fast solver's active-set step.
    pub(super) active_set: ActiveSetWork,
    /// Per row: the body it acts on.
    pub(super) rows_body: Vec<usize>,
    /// Per row: its position error (minus the depth for contacts, the limit distance for limits).
    pub(super) rows_pos: Vec<f64>,
    /// Per row: what it stands for.
    pub(super) rows_kind: Vec<RowKind>,
    /// Warm start carried between steps: contact keys...
    pub(super) warm_keys: Vec<u64>,
    /// ...and their impulse components.
    pub(super) warm_vals: Vec<[f64; 4]>,
    /// The warm start being written by this step (swapped with `warm_keys`).
    pub(super) new_keys: Vec<u64>,
    /// The warm start being written by this step (swapped with `warm_vals`).
    pub(super) new_vals: Vec<[f64; 4]>,
    /// Per actuator: whether its PD torque was clipped at the effort limit this step.
    pub(super) clipped: Vec<bool>,
    /// `[nv]` scratch vector (M̃⁻¹ Jᵀ f in the Euler step; a stage velocity in RK4).
    pub(super) tmp_nv: DVector<f64>,
    /// Integration scratch (RK4 stages; the Euler step's `dq` and new `q`).
    pub(super) rk: RkScratch,
    /// The Clarabel reference solver, created on first use.
    pub(super) clarabel: Option<Box<ClarabelContactSolver>>,
}

/// What a constraint row stands for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum RowKind {
    /// Row of contact `c` (component 0..3 elliptic: n, t1, t2; 0..4 pyramidal edges).
    Contact { contact: usize },
    /// Joint limit on velocity coordinate `dof` with sign +1 (lower) or −1 (upper).
    Limit,
}

/// Integration buffers: the RK4 stages, and the Euler step's increment and new configuration.
#[derive(Clone, Debug)]
pub(super) struct RkScratch {
    /// `[nq]` configuration at the start of an RK4 step.
    pub(super) q0: DVector<f64>,
    /// `[nv]` velocity at the start of an RK4 step.
    pub(super) v0: DVector<f64>,
    /// `[nq]` a stage configuration (RK4), the new configuration (Euler).
    pub(super) qs: DVector<f64>,
    /// A scaled velocity `h·v` handed to the crate's `integrate`.
    pub(super) dq: DVector<f64>,
    /// `[nv]` stage velocities (tangent at `q0`).
    pub(super) kv: [DVector<f64>; 4],
    /// `[nv]` stage accelerations.
    pub(super) ka: [DVector<f64>; 4],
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
    /// [`readout::refresh`](crate::sim::readout::refresh) (it reads the step's motion subspaces).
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
