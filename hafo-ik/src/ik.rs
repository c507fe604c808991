//! Differential inverse kinematics: one box-constrained QP per tick.
//!
//! Each tick linearises every task at the current configuration `q` and solves, over the step `Δq`
//! of the IK joints (a subset of the model's 1-DoF joints; every other coordinate is held),
//!
//! ```text
//! minimise   Σ_tasks ½ ‖W_t (J_t Δq − k_t e_t)‖²  +  ½ w_p ‖Δq − (q_nom − q)‖²  +  ½ λ ‖Δq‖²
//! subject to max(q_lo − q, −v_max dt, −s) ≤ Δq ≤ min(q_hi − q, v_max dt, s)
//! ```
//!
//! - frame tasks ([`FrameTask`]): the pose of a frame relative to a reference frame (the world, or
//!   another frame such as the torso). Errors: position `p_target − p` (reference axes), orientation
//!   `log₃(Rᵀ R_target)` (frame axes), or the full pose `log₆(T⁻¹ T_target)` (frame axes, the SE(3)
//!   log map); `J_t` is the matching rows of the relative Jacobian
//!   `J_rel = J_frame − Ad(T_rel⁻¹) J_ref` (LOCAL), position rows rotated into reference axes;
//! - posture task: pulls toward a nominal configuration with a small weight `w_p`;
//! - Levenberg-Marquardt damping `λ = λ₀ + μ E`, where `E` is the weighted task cost, so large
//!   errors take cautious steps and small errors take Gauss-Newton steps;
//! - position limits on `q + Δq` and velocity limits `|Δq| ≤ v_max dt` (and an optional step cap
//!   `s`) as the box.
//!
//! The step is then accepted with a backtracking test on the weighted task cost `E` (halve `Δq`
//! until `E` does not increase; a cost below 1e-12 counts as zero so the posture can act once the
//! tasks are reached), so `E` decreases monotonically tick after tick. The box is convex and
//! contains 0, so every scaled step stays within the limits.
//!
//! The posture task acts in the null space of the stacked, weighted task Jacobian
//! (`N = I − Jᵀ(JJᵀ + εI)⁻¹J`), so it never biases the task solution.

use crate::error::{check_non_negative, check_positive, IkError};
use crate::qp::{BoxQp, QpBackend, QpInfo, QpSolver};
use hafo_dynamics::spatial::log3;
use hafo_dynamics::{
    compute_joint_jacobians, forward_kinematics, frame_placement, get_frame_jacobian, Data,
    FrameId, Model, Motion, ReferenceFrame, SE3,
};
use std::f64::consts::PI;

/// The joints the IK moves: 1-DoF joints of a model, with their limits.
#[derive(Debug, Clone, PartialEq)]
pub struct JointSet {
    /// Joint names, in IK variable order.
    pub names: Vec<String>,
    /// Index of each joint's coordinate in the model's `q`.
    pub idx_q: Vec<usize>,
    /// Index of each joint's coordinate in the model's `v`.
    pub idx_v: Vec<usize>,
    /// Model joint index of each joint.
    pub joints: Vec<usize>,
    /// Lower position limits (may be `-inf`).
    pub lower: Vec<f64>,
    /// Upper position limits (may be `+inf`).
    pub upper: Vec<f64>,
    /// Velocity limits (`> 0`, may be `+inf`).
    pub velocity: Vec<f64>,
}

impl JointSet {
    /// The joints named `names` of `model` (each 1-DoF: revolute, continuous or prismatic).
    pub fn new<S: AsRef<str>>(model: &Model, names: &[S]) -> Result<Self, IkError> {
        if names.is_empty() {
            return Err(IkError::EmptyJointSet);
        }
        let mut set = JointSet {
            names: Vec::new(),
            idx_q: Vec::new(),
            idx_v: Vec::new(),
            joints: Vec::new(),
            lower: Vec::new(),
            upper: Vec::new(),
            velocity: Vec::new(),
        };
        for name in names {
            let name = name.as_ref();
            let id = model
                .joint_id(name)
                .ok_or_else(|| IkError::UnknownJoint(name.to_string()))?;
            let joint = model
                .joint(id)
                .ok_or_else(|| IkError::UnknownJoint(name.to_string()))?;
            if joint.nq != 1 || joint.nv != 1 {
                return Err(IkError::UnsupportedJoint {
                    name: name.to_string(),
                    nq: joint.nq,
                    nv: joint.nv,
                });
            }
            if set.joints.contains(&id.0) {
                return Err(IkError::DuplicateJoint(name.to_string()));
            }
            let l = &joint.limits;
            if l.lower.is_nan()
                || l.upper.is_nan()
                || l.lower > l.upper
                || l.velocity.is_nan()
                || l.velocity <= 0.0
            {
                return Err(IkError::BadLimits {
                    name: name.to_string(),
                    lower: l.lower,
                    upper: l.upper,
                    velocity: l.velocity,
                });
            }
            set.names.push(name.to_string());
            set.idx_q.push(joint.idx_q);
            set.idx_v.push(joint.idx_v);
            set.joints.push(id.0);
            set.lower.push(l.lower);
            set.upper.push(l.upper);
            set.velocity.push(l.velocity);
        }
        Ok(set)
    }

    /// Number of IK variables.
    pub fn len(&self) -> usize {
        self.names.len()
    }

    /// Always false (a joint set is never empty).
    pub fn is_empty(&self) -> bool {
        self.names.is_empty()
    }

    /// Copies the IK joints' values out of a full model configuration.
    pub fn gather(&self, q: &[f64], out: &mut [f64]) {
        for (o, &i) in out.iter_mut().zip(&self.idx_q) {
            *o = q[i];
        }
    }

    /// Writes the IK joints' values into a full model configuration.
    pub fn scatter(&self, values: &[f64], q: &mut [f64]) {
        for (v, &i) in values.iter().zip(&self.idx_q) {
            q[i] = *v;
        }
    }
}

/// What part of a frame's pose a task controls.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum TaskKind {
    /// Position of the frame origin (3 rows).
    Position,
    /// Orientation of the frame (3 rows).
    Orientation,
    /// Full pose through the SE(3) log map (6 rows).
    Pose,
}

impl TaskKind {
    /// Number of rows the task contributes.
    pub fn rows(self) -> usize {
        match self {
            TaskKind::Position | TaskKind::Orientation => 3,
            TaskKind::Pose => 6,
        }
    }
}

/// A weighted frame task: drive `reference_from_frame` to `target`.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameTask {
    /// Name of the controlled frame.
    pub frame_name: String,
    /// Name of the reference frame (`None`: the world).
    pub reference_name: Option<String>,
    /// Which part of the pose is controlled.
    pub kind: TaskKind,
    /// Weight of the position rows (1/m², applied to errors in metres).
    pub position_weight: f64,
    /// Weight of the orientation rows (1/rad²).
    pub orientation_weight: f64,
    /// Fraction of the error corrected per tick, in (0, 1].
    pub gain: f64,
    /// Target pose `reference_from_target`.
    pub target: SE3,
    frame: FrameId,
    reference: Option<FrameId>,
    /// Whether the reference frame moves with any IK joint (then its Jacobian enters).
    reference_moves: bool,
}

impl FrameTask {
    /// A task on `frame` of `model`, relative to `reference` (`None` = world), of the given kind,
    /// with unit weights, gain 1 and the identity target.
    pub fn new(
        model: &Model,
        frame: &str,
        reference: Option<&str>,
        kind: TaskKind,
    ) -> Result<Self, IkError> {
        let frame_id = model
            .frame_id(frame)
            .ok_or_else(|| IkError::UnknownFrame(frame.to_string()))?;
        let reference_id = match reference {
            None => None,
            Some(r) => Some(
                model
                    .frame_id(r)
                    .ok_or_else(|| IkError::UnknownFrame(r.to_string()))?,
            ),
        };
        Ok(Self {
            frame_name: frame.to_string(),
            reference_name: reference.map(str::to_string),
            kind,
            position_weight: 1.0,
            orientation_weight: 1.0,
            gain: 1.0,
            target: SE3::identity(),
            frame: frame_id,
            reference: reference_id,
            reference_moves: false,
        })
    }

    /// Sets the position and orientation weights (finite, `≥ 0`).
    pub fn with_weights(mut self, position: f64, orientation: f64) -> Result<Self, IkError> {
        self.position_weight = check_non_negative("position weight", position)?;
        self.orientation_weight = check_non_negative("orientation weight", orientation)?;
        Ok(self)
    }

    /// Sets the gain (fraction of the error corrected per tick, in (0, 1]).
    pub fn with_gain(mut self, gain: f64) -> Result<Self, IkError> {
        if gain.is_nan() || gain <= 0.0 || gain > 1.0 {
            return Err(IkError::BadNumber {
                what: "task gain",
                extra: " and in (0, 1]",
                value: gain,
            });
        }
        self.gain = gain;
        Ok(self)
    }

    /// The controlled frame's id.
    pub fn frame(&self) -> FrameId {
        self.frame
    }

    /// The reference frame's id (`None`: world).
    pub fn reference(&self) -> Option<FrameId> {
        self.reference
    }
}

/// Most random candidates one restart may score ([`IkSettings::restart_candidates`]; each is a forward
/// kinematics pass, so a larger number would stall [`IkSolver::solve`] rather than fail).
pub const MAX_RESTART_CANDIDATES: usize = 10_000;

/// Tuning of the IK (all have defaults; see [`IkSettings::default`]).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct IkSettings {
    /// Tick length (s) for the velocity limits: `|Δq| ≤ v_max · dt`.
    pub dt: f64,
    /// Constant damping `λ₀` (keeps the QP strictly convex).
    pub damping: f64,
    /// Error-dependent damping factor `μ` in `λ = λ₀ + μ E`.
    pub error_damping: f64,
    /// Weight `w_p` of the posture task.
    pub posture_weight: f64,
    /// Cap on any joint's step per tick (rad or m), applied on top of the limits.
    pub max_step: f64,
    /// Maximum step halvings of the backtracking test (0 disables the test).
    pub max_backtracks: usize,
    /// Position error (m) under which a task counts as reached.
    pub position_tolerance: f64,
    /// Orientation error (rad) under which a task counts as reached.
    pub orientation_tolerance: f64,
    /// A tick whose largest joint step is below this (rad or m) counts as stationary.
    pub stationary_step: f64,
    /// QP solver.
    pub backend: QpBackend,
    /// [`IkSolver::solve`] only: restarts from seeded random joint values (within limits) of the
    /// stalled tasks' joints when the descent stalls in a local minimum (0 disables).
    pub restarts: usize,
    /// [`IkSolver::solve`] only: the descent counts as stalled when the normalised error (squared
    /// task errors in units of the tolerances, summed) fell by less than this fraction over the
    /// last `stall_window` ticks.
    pub stall_progress: f64,
    /// [`IkSolver::solve`] only: ticks over which progress is measured.
    pub stall_window: usize,
    /// [`IkSolver::solve`] only: random candidates scored (by forward kinematics) per restart.
    pub restart_candidates: usize,
    /// [`IkSolver::solve`] only: restart candidates are scored by `Σ (p / L)² + θ²` over the tasks
    /// (`p` position error, `θ` orientation error): this length `L` (m) trades one for the other.
    pub restart_length: f64,
    /// [`IkSolver::solve`] only: seed of the restart draws.
    pub seed: u64,
}

impl Default for IkSettings {
    /// 50 Hz ticks, λ₀ = 1e-5, μ = 0 (error-dependent damping off: on the G1 benchmark it slowed
    /// convergence), posture weight 1e-6 (a tenth of λ₀: the posture closes ~9 % of the null-space
    /// gap to the nominal per tick), step cap 0.5, 8 halvings, tolerances 0.5 mm / 5 mrad (half the
    /// acceptance thresholds), stationary below 1e-7, active-set QP; `solve` restarts: up to 30, on
    /// less than 50 % progress of the normalised error over 6 ticks, best of 32 draws scored with
    /// `L` = 0.1 m.
    fn default() -> Self {
        Self {
            dt: 0.02,
            damping: 1e-5,
            error_damping: 0.0,
            posture_weight: 1e-6,
            max_step: 0.5,
            max_backtracks: 8,
            position_tolerance: 5e-4,
            orientation_tolerance: 5e-3,
            stationary_step: 1e-7,
            backend: QpBackend::ActiveSet,
            restarts: 30,
            stall_progress: 0.5,
            stall_window: 6,
            restart_length: 0.1,
            restart_candidates: 32,
            seed: 0,
        }
    }
}

impl IkSettings {
    /// Checks every field.
    pub fn validate(&self) -> Result<(), IkError> {
        check_positive("dt", self.dt)?;
        check_positive("damping", self.damping)?;
        check_non_negative("error damping", self.error_damping)?;
        check_non_negative("posture weight", self.posture_weight)?;
        if self.max_step.is_nan() || self.max_step <= 0.0 {
            return Err(IkError::BadNumber {
                what: "max step",
                extra: " and > 0",
                value: self.max_step,
            });
        }
        check_positive("position tolerance", self.position_tolerance)?;
        check_positive("orientation tolerance", self.orientation_tolerance)?;
        check_non_negative("stationary step", self.stationary_step)?;
        check_positive("restart length", self.restart_length)?;
        if self.restart_candidates > MAX_RESTART_CANDIDATES {
            return Err(IkError::BadNumber {
                what: "restart candidates",
                extra: " and at most MAX_RESTART_CANDIDATES (10000)",
                value: self.restart_candidates as f64,
            });
        }
        if self.stall_progress.is_nan() || self.stall_progress < 0.0 || self.stall_progress >= 1.0 {
            return Err(IkError::BadNumber {
                what: "stall progress",
                extra: " and in [0, 1)",
                value: self.stall_progress,
            });
        }
        Ok(())
    }
}

/// Error of one frame task after a tick.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TaskError {
    /// Distance between the frame origin and the target origin (m).
    pub position: f64,
    /// Rotation angle between the frame and the target (rad).
    pub orientation: f64,
}

/// What one tick did.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TickReport {
    /// Per frame task, the error at the new configuration.
    pub errors: Vec<TaskError>,
    /// Merit (the weighted task cost `E`) before the tick.
    pub merit_before: f64,
    /// Merit after the tick (never above `merit_before`).
    pub merit_after: f64,
    /// Weighted task cost `E` after the tick (equal to `merit_after`).
    pub task_cost: f64,
    /// Largest joint step taken (rad or m).
    pub max_step: f64,
    /// Whether some joint moved at its velocity (or step-cap) bound.
    pub velocity_limited: bool,
    /// Step halvings used by the backtracking test.
    pub backtracks: usize,
    /// Whether every frame task is within tolerance after the tick.
    pub reached: bool,
    /// QP solver info.
    pub qp: QpInfo,
}

/// Outcome of [`IkSolver::solve`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SolveStatus {
    /// Every task within tolerance.
    Converged,
    /// Stationary with errors above tolerance: the target is out of reach (joint limits or
    /// workspace); the configuration is the closest feasible one the descent found.
    Unreachable,
    /// Still moving when the iteration budget ran out.
    MaxIterations,
}

/// Report of [`IkSolver::solve`].
#[derive(Debug, Clone, PartialEq)]
pub struct SolveReport {
    /// How it ended.
    pub status: SolveStatus,
    /// Ticks run (restarts included).
    pub iterations: usize,
    /// Restarts used.
    pub restarts: usize,
    /// Errors at the final configuration.
    pub errors: Vec<TaskError>,
    /// Merit after each tick (non-increasing).
    pub merit_history: Vec<f64>,
    /// Task cost after each tick.
    pub task_cost_history: Vec<f64>,
}

/// Scratch of one frame task.
#[derive(Debug, Clone)]
struct TaskScratch {
    /// Task rows × n Jacobian, row-major.
    jacobian: Vec<f64>,
    /// Task rows of the error.
    error: [f64; 6],
    /// Weight of each row.
    weight: [f64; 6],
}

/// The differential IK solver: a model, a joint set, frame tasks, a posture and reusable buffers.
#[derive(Debug, Clone)]
pub struct IkSolver {
    model: Model,
    data: Data,
    joints: JointSet,
    tasks: Vec<FrameTask>,
    nominal: Vec<f64>,
    settings: IkSettings,
    qp: BoxQp,
    solver: QpSolver,
    scratch: Vec<TaskScratch>,
    step: Vec<f64>,
    q_subset: Vec<f64>,
    q_trial: Vec<f64>,
    relative: Vec<f64>,
    task_joints: Vec<Vec<usize>>,
    projector: Vec<f64>,
    posture_rhs: Vec<f64>,
    gram: Vec<f64>,
    stacked: Vec<f64>,
    spans: Vec<(usize, usize)>,
    profile: Vec<usize>,
}

/// A task cost below this (≈ 1 µm / 1 µrad errors) is treated as zero by the step acceptance, so
/// the posture may move the arms in the tasks' null space once they are reached.
const NEGLIGIBLE_COST: f64 = 1e-12;

impl IkSolver {
    /// A solver for `model` moving `joints`, with the given frame tasks and settings. The posture
    /// nominal is `nominal` (full model configuration, length nq).
    pub fn new(
        model: &Model,
        joints: JointSet,
        tasks: Vec<FrameTask>,
        nominal: &[f64],
        settings: IkSettings,
    ) -> Result<Self, IkError> {
        settings.validate()?;
        if nominal.len() != model.nq {
            return Err(IkError::DimensionMismatch {
                what: "posture nominal configuration",
                expected: model.nq,
                got: nominal.len(),
            });
        }
        let n = joints.len();
        let mut solver = Self {
            model: model.clone(),
            data: Data::new(model),
            nominal: nominal.to_vec(),
            qp: BoxQp::zeros(n),
            solver: QpSolver::new(settings.backend),
            scratch: Vec::new(),
            step: vec![0.0; n],
            q_subset: vec![0.0; n],
            q_trial: vec![0.0; model.nq],
            relative: vec![0.0; 6 * n],
            task_joints: Vec::new(),
            projector: vec![0.0; n * n],
            posture_rhs: vec![0.0; n],
            gram: Vec::new(),
            stacked: Vec::new(),
            spans: Vec::new(),
            profile: Vec::new(),
            joints,
            tasks: Vec::new(),
            settings,
        };
        for task in tasks {
            solver.add_task(task)?;
        }
        Ok(solver)
    }

    /// Adds a frame task; returns its index.
    pub fn add_task(&mut self, mut task: FrameTask) -> Result<usize, IkError> {
        if task.frame.0 >= self.model.nframes()
            || task.reference.is_some_and(|r| r.0 >= self.model.nframes())
        {
            return Err(IkError::UnknownFrame(task.frame_name.clone()));
        }
        task.reference_moves = match task.reference {
            None => false,
            Some(r) => {
                let body = self.model.frames()[r.0].body.0;
                let support = self.model.support(hafo_dynamics::JointId(body));
                self.joints.joints.iter().any(|j| support.contains(j))
            }
        };
        // IK variables that move the task (support of the frame or of a moving reference).
        let support_of = |f: FrameId| {
            let body = self.model.frames()[f.0].body.0;
            self.model.support(hafo_dynamics::JointId(body)).to_vec()
        };
        let mut support = support_of(task.frame);
        if let (Some(r), true) = (task.reference, task.reference_moves) {
            support.extend(support_of(r));
        }
        let moving: Vec<usize> = (0..self.joints.len())
            .filter(|&a| support.contains(&self.joints.joints[a]))
            .collect();
        self.task_joints.push(moving);
        self.scratch.push(TaskScratch {
            jacobian: vec![0.0; task.kind.rows() * self.joints.len()],
            error: [0.0; 6],
            weight: [0.0; 6],
        });
        self.tasks.push(task);
        Ok(self.tasks.len() - 1)
    }

    /// The model.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The IK joints.
    pub fn joints(&self) -> &JointSet {
        &self.joints
    }

    /// The frame tasks.
    pub fn tasks(&self) -> &[FrameTask] {
        &self.tasks
    }

    /// The settings.
    pub fn settings(&self) -> &IkSettings {
        &self.settings
    }

    /// Replaces the settings (the QP backend switches too).
    pub fn set_settings(&mut self, settings: IkSettings) -> Result<(), IkError> {
        settings.validate()?;
        if settings.backend != self.solver.backend() {
            self.solver = QpSolver::new(settings.backend);
        }
        self.settings = settings;
        Ok(())
    }

    /// Sets the tick length `dt` (s, `> 0`) used by the velocity limits.
    pub fn set_dt(&mut self, dt: f64) -> Result<(), IkError> {
        self.settings.dt = check_positive("dt", dt)?;
        Ok(())
    }

    /// Caps every IK joint's velocity limit at `max_speed` (rad/s or m/s, `> 0`).
    pub fn cap_joint_speed(&mut self, max_speed: f64) -> Result<(), IkError> {
        check_positive("joint speed cap", max_speed)?;
        for v in &mut self.joints.velocity {
            *v = v.min(max_speed);
        }
        Ok(())
    }

    /// Replaces the posture nominal configuration (length nq).
    pub fn set_nominal(&mut self, nominal: &[f64]) -> Result<(), IkError> {
        if nominal.len() != self.model.nq {
            return Err(IkError::DimensionMismatch {
                what: "posture nominal configuration",
                expected: self.model.nq,
                got: nominal.len(),
            });
        }
        self.nominal.copy_from_slice(nominal);
        Ok(())
    }

    /// Sets the target (`reference_from_target`) of task `index`.
    pub fn set_target(&mut self, index: usize, target: SE3) -> Result<(), IkError> {
        if !target.is_finite() {
            return Err(IkError::BadNumber {
                what: "task target",
                extra: "",
                value: target
                    .rotation
                    .iter()
                    .chain(target.translation.iter())
                    .copied()
                    .find(|v| !v.is_finite())
                    .unwrap_or(f64::NAN),
            });
        }
        let n = self.tasks.len();
        let task = self
            .tasks
            .get_mut(index)
            .ok_or(IkError::DimensionMismatch {
                what: "task index (expected < number of tasks)",
                expected: n,
                got: index,
            })?;
        task.target = target;
        Ok(())
    }

    /// The current pose `reference_from_frame` of task `index`'s frame at configuration `q`.
    pub fn task_pose(&mut self, index: usize, q: &[f64]) -> Result<SE3, IkError> {
        forward_kinematics(&self.model, &mut self.data, q)?;
        let task = self.tasks.get(index).ok_or(IkError::DimensionMismatch {
            what: "task index (expected < number of tasks)",
            expected: self.tasks.len(),
            got: index,
        })?;
        relative_pose(&self.model, &self.data, task)
    }

    /// Checks that `q` (full configuration) is finite, of length nq, and that the IK joints are within
    /// their limits (a violation below 1e-9 is clamped).
    fn check_start(&self, q: &mut [f64]) -> Result<(), IkError> {
        if q.len() != self.model.nq {
            return Err(IkError::DimensionMismatch {
                what: "configuration",
                expected: self.model.nq,
                got: q.len(),
            });
        }
        if let Some(&v) = q.iter().find(|v| !v.is_finite()) {
            return Err(IkError::BadNumber {
                what: "configuration entry",
                extra: "",
                value: v,
            });
        }
        let j = &self.joints;
        for k in 0..j.len() {
            let v = q[j.idx_q[k]];
            if v < j.lower[k] - 1e-9 || v > j.upper[k] + 1e-9 {
                return Err(IkError::StartOutsideLimits {
                    name: j.names[k].clone(),
                    value: v,
                    lower: j.lower[k],
                    upper: j.upper[k],
                });
            }
            q[j.idx_q[k]] = v.clamp(j.lower[k], j.upper[k]);
        }
        Ok(())
    }

    /// One IK tick: linearise at `q`, solve the QP, back-track on the merit, and write the new
    /// configuration into `q` (only the IK joints change).
    pub fn tick(&mut self, q: &mut [f64]) -> Result<TickReport, IkError> {
        self.check_start(q)?;
        let n = self.joints.len();

        // Kinematics and Jacobians at q; task errors and Jacobian rows.
        compute_joint_jacobians(&self.model, &mut self.data, q)?;
        let mut task_cost = 0.0;
        for t in 0..self.tasks.len() {
            task_cost += self.linearise(t)?;
        }
        self.joints.gather(q, &mut self.q_subset);
        let merit_before = task_cost;

        // Assemble H and g.
        let lambda = self.settings.damping + self.settings.error_damping * task_cost;
        let wp = self.settings.posture_weight;
        let qp = &mut self.qp;
        qp.h.iter_mut().for_each(|v| *v = 0.0);
        qp.g.iter_mut().for_each(|v| *v = 0.0);
        for (task, s) in self.tasks.iter().zip(&self.scratch) {
            let rows = task.kind.rows();
            for r in 0..rows {
                let w = s.weight[r];
                if w == 0.0 {
                    continue;
                }
                let row = &s.jacobian[r * n..(r + 1) * n];
                let e = task.gain * s.error[r];
                // Only the row's nonzero span (joints that move the task).
                let (lo, hi) = nonzero_span(row);
                for a in lo..hi {
                    let wa = w * row[a];
                    if wa == 0.0 {
                        continue;
                    }
                    qp.g[a] -= wa * e;
                    let h_row = &mut qp.h[a * n + lo..a * n + hi];
                    for (h, rb) in h_row.iter_mut().zip(&row[lo..hi]) {
                        *h += wa * rb;
                    }
                }
            }
        }
        for a in 0..n {
            qp.h[a * n + a] += lambda;
        }
        // Posture in the tasks' null space: H += w_p N, g −= w_p N (q_nom − q).
        if wp > 0.0 {
            self.null_space_projector();
            let (nproj, r) = (&self.projector, &mut self.posture_rhs);
            for a in 0..n {
                let k = self.joints.idx_q[a];
                r[a] = self.nominal[k] - q[k];
            }
            let qp = &mut self.qp;
            for a in 0..n {
                let row = &nproj[a * n..(a + 1) * n];
                qp.g[a] -= wp * row.iter().zip(r.iter()).map(|(x, y)| x * y).sum::<f64>();
                for (h, p) in qp.h[a * n..(a + 1) * n].iter_mut().zip(row) {
                    *h += wp * p;
                }
            }
        }

        // Box: position limits on q + Δq, velocity limits and the step cap on Δq.
        let qp = &mut self.qp;
        let dt = self.settings.dt;
        for a in 0..n {
            let j = &self.joints;
            let reach = (j.velocity[a] * dt).min(self.settings.max_step);
            let v = self.q_subset[a];
            qp.lower[a] = (j.lower[a] - v).clamp(-reach, reach);
            qp.upper[a] = (j.upper[a] - v).clamp(-reach, reach);
        }
        let info = self.solver.solve(&self.qp, &mut self.step)?;

        // Back-tracking on the merit: halve the step until the merit does not increase.
        let mut scale = 1.0;
        let mut backtracks = 0;
        let (mut merit_after, mut cost_after);
        loop {
            self.q_trial.copy_from_slice(q);
            for a in 0..n {
                let k = self.joints.idx_q[a];
                let j = &self.joints;
                self.q_trial[k] = (q[k] + scale * self.step[a]).clamp(j.lower[a], j.upper[a]);
            }
            let trial = std::mem::take(&mut self.q_trial);
            let evaluated = self.evaluate(&trial);
            self.q_trial = trial;
            (cost_after, merit_after) = evaluated?;
            let accept = merit_after <= merit_before || merit_after <= NEGLIGIBLE_COST;
            if accept || backtracks >= self.settings.max_backtracks {
                break;
            }
            backtracks += 1;
            scale *= 0.5;
        }
        if merit_after > merit_before && merit_after > NEGLIGIBLE_COST {
            // No acceptable step: stay.
            self.q_trial.copy_from_slice(q);
            let trial = std::mem::take(&mut self.q_trial);
            let evaluated = self.evaluate(&trial);
            self.q_trial = trial;
            (cost_after, merit_after) = evaluated?;
            scale = 0.0;
        }

        // Commit and report.
        let mut max_step: f64 = 0.0;
        let mut velocity_limited = false;
        for a in 0..n {
            let k = self.joints.idx_q[a];
            let moved = self.q_trial[k] - q[k];
            max_step = max_step.max(moved.abs());
            let reach = (self.joints.velocity[a] * dt).min(self.settings.max_step);
            if scale == 1.0 && moved.abs() >= reach * (1.0 - 1e-9) {
                velocity_limited = true;
            }
            q[k] = self.q_trial[k];
        }
        let errors = self.errors();
        let reached = errors.iter().all(|e| {
            e.position <= self.settings.position_tolerance
                && e.orientation <= self.settings.orientation_tolerance
        });
        Ok(TickReport {
            errors,
            merit_before,
            merit_after,
            task_cost: cost_after,
            max_step,
            velocity_limited,
            backtracks,
            reached,
            qp: info,
        })
    }

    /// Runs ticks from `q` until every task is within tolerance, the descent is stationary, or
    /// `max_iterations` ticks ran. `q` holds the final configuration.
    pub fn solve(&mut self, q: &mut [f64], max_iterations: usize) -> Result<SolveReport, IkError> {
        self.check_start(q)?;
        let mut merit_history = Vec::with_capacity(max_iterations);
        let mut task_cost_history = Vec::with_capacity(max_iterations);
        let errors = self.errors_at(q)?;
        if self.within_tolerance(&errors) {
            return Ok(SolveReport {
                status: SolveStatus::Converged,
                iterations: 0,
                restarts: 0,
                errors,
                merit_history,
                task_cost_history,
            });
        }
        let window = self.settings.stall_window.max(1);
        let mut best_score = self.normalized_error(&errors);
        let mut best_q = q.to_vec();
        let (mut restarts, mut since_restart) = (0, 0);
        let mut scores: Vec<f64> = Vec::with_capacity(max_iterations);
        let mut status = SolveStatus::MaxIterations;
        let mut iterations = max_iterations;
        for iteration in 1..=max_iterations {
            let report = self.tick(q)?;
            merit_history.push(report.merit_after);
            task_cost_history.push(report.task_cost);
            since_restart += 1;
            let score = self.normalized_error(&report.errors);
            scores.push(score);
            if score < best_score {
                best_score = score;
                best_q.copy_from_slice(q);
            }
            if report.reached {
                best_q.copy_from_slice(q);
                status = SolveStatus::Converged;
                iterations = iteration;
                break;
            }
            // Stalled: stationary, or less than the required progress of the normalised error over
            // the window (at any error level: a slow final approach is a stall too).
            let h = &scores;
            let slow = since_restart > window
                && h[h.len() - 1] > (1.0 - self.settings.stall_progress) * h[h.len() - 1 - window];
            let stationary = report.max_step <= self.settings.stationary_step;
            if (stationary || slow) && restarts < self.settings.restarts {
                restarts += 1;
                since_restart = 0;
                self.restart(q, &report.errors, restarts)?;
                continue;
            }
            // Plateau: the task cost changed by less than 1e-5 (relative) over the window.
            let c = &task_cost_history;
            let plateau =
                since_restart > window && c[c.len() - 1] > (1.0 - 1e-5) * c[c.len() - 1 - window];
            if stationary || plateau {
                status = SolveStatus::Unreachable;
                iterations = iteration;
                break;
            }
        }
        // Return the best configuration seen (the last one unless restarts found a worse basin).
        q.copy_from_slice(&best_q);
        let errors = self.errors_at(q)?;
        if self.within_tolerance(&errors) {
            status = SolveStatus::Converged;
        } else if status == SolveStatus::Converged {
            status = SolveStatus::MaxIterations;
        }
        Ok(SolveReport {
            status,
            iterations,
            restarts,
            errors,
            merit_history,
            task_cost_history,
        })
    }

    /// Sum over the tasks of the squared errors in units of the tolerances (≤ 2 per task when it is
    /// within tolerance): the scale-free measure by which `solve` judges progress and keeps the best
    /// configuration.
    fn normalized_error(&self, errors: &[TaskError]) -> f64 {
        let (tp, to) = (
            self.settings.position_tolerance,
            self.settings.orientation_tolerance,
        );
        errors
            .iter()
            .map(|e| (e.position / tp).powi(2) + (e.orientation / to).powi(2))
            .sum()
    }

    /// Whether every task error is within the tolerances.
    fn within_tolerance(&self, errors: &[TaskError]) -> bool {
        errors.iter().all(|e| {
            e.position <= self.settings.position_tolerance
                && e.orientation <= self.settings.orientation_tolerance
        })
    }

    /// Re-draws the IK joints that move the tasks not yet within tolerance: `restart_candidates`
    /// draws, uniform within the limits (clipped to ±π; seeded, deterministic), and keeps the one
    /// with the lowest task cost. Other joints keep their values.
    fn restart(
        &mut self,
        q: &mut [f64],
        errors: &[TaskError],
        count: usize,
    ) -> Result<(), IkError> {
        let mut state = self
            .settings
            .seed
            .wrapping_add(0x9E37_79B9_7F4A_7C15u64.wrapping_mul(count as u64 + 1));
        let mut uniform = move || {
            // splitmix64
            state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^= z >> 31;
            (z >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut moving: Vec<usize> = Vec::new();
        for (t, e) in errors.iter().enumerate() {
            if e.position > self.settings.position_tolerance
                || e.orientation > self.settings.orientation_tolerance
            {
                moving.extend(&self.task_joints[t]);
            }
        }
        let mut candidate = q.to_vec();
        let (mut best_cost, mut best) = (f64::INFINITY, q.to_vec());
        for _ in 0..self.settings.restart_candidates.max(1) {
            for &a in &moving {
                let j = &self.joints;
                let (lo, hi) = (j.lower[a].max(-PI), j.upper[a].min(PI));
                candidate[j.idx_q[a]] = lo + (hi - lo) * uniform();
            }
            // Score: position error in units of L, plus orientation error (the position decides the basin).
            let errors = self.errors_at(&candidate)?;
            let scale = self.settings.restart_length;
            let cost: f64 = errors
                .iter()
                .map(|e| (e.position / scale).powi(2) + e.orientation.powi(2))
                .sum();
            if cost < best_cost {
                best_cost = cost;
                best.copy_from_slice(&candidate);
            }
        }
        q.copy_from_slice(&best);
        Ok(())
    }

    /// Errors of every frame task at configuration `q`.
    pub fn errors_at(&mut self, q: &[f64]) -> Result<Vec<TaskError>, IkError> {
        forward_kinematics(&self.model, &mut self.data, q)?;
        Ok(self.errors())
    }

    /// Errors of every task from the placements in `data` (forward kinematics already run).
    fn errors(&self) -> Vec<TaskError> {
        self.tasks
            .iter()
            .map(|task| {
                let current = relative_pose(&self.model, &self.data, task)
                    .unwrap_or_else(|_| SE3::identity());
                let rotation_error = current.rotation.transpose() * task.target.rotation;
                TaskError {
                    position: (task.target.translation - current.translation).norm(),
                    orientation: log3(&rotation_error).norm(),
                }
            })
            .collect()
    }

    /// Task cost and merit at a full configuration `q` (runs forward kinematics).
    fn evaluate(&mut self, q: &[f64]) -> Result<(f64, f64), IkError> {
        forward_kinematics(&self.model, &mut self.data, q)?;
        let mut cost = 0.0;
        for task in &self.tasks {
            let current = relative_pose(&self.model, &self.data, task)?;
            let (error, weight) = task_error(task, &current);
            cost += 0.5
                * (0..task.kind.rows())
                    .map(|r| weight[r] * error[r] * error[r])
                    .sum::<f64>();
        }
        Ok((cost, cost))
    }

    /// The projector `N = I − Jᵀ (J Jᵀ + εI)⁻¹ J` onto the null space of the stacked, weighted task
    /// Jacobian (ε = 1e-6 regularises singular configurations), into `projector` (row-major n × n).
    ///
    /// Every row of `J` is zero outside a span of columns (the joints that move its task), so the
    /// Gram matrix, its Cholesky factor and `Y = L⁻¹ J` are computed on the spans only: for two
    /// hands on disjoint arms the Gram matrix is block diagonal and the work drops about fourfold.
    fn null_space_projector(&mut self) {
        let n = self.joints.len();
        // Stack the weighted task rows, with each row's nonzero column span.
        self.stacked.clear();
        self.spans.clear();
        for (task, s) in self.tasks.iter().zip(&self.scratch) {
            for r in 0..task.kind.rows() {
                let w = s.weight[r].sqrt();
                if w > 0.0 {
                    let row = &s.jacobian[r * n..(r + 1) * n];
                    self.stacked.extend(row.iter().map(|v| w * v));
                    self.spans.push(nonzero_span(row));
                }
            }
        }
        let m = self.stacked.len() / n;
        let (jw, spans) = (&self.stacked, &mut self.spans);
        // Gram matrix G = J Jᵀ + εI (lower triangle; zero where two rows' spans do not overlap).
        self.gram.clear();
        self.gram.resize(m * m, 0.0);
        let g = &mut self.gram;
        for a in 0..m {
            for b in 0..=a {
                let (lo, hi) = (spans[a].0.max(spans[b].0), spans[a].1.min(spans[b].1));
                let dot: f64 = if lo < hi {
                    jw[a * n + lo..a * n + hi]
                        .iter()
                        .zip(&jw[b * n + lo..b * n + hi])
                        .map(|(x, y)| x * y)
                        .sum()
                } else {
                    0.0
                };
                g[a * m + b] = dot + if a == b { 1e-6 } else { 0.0 };
            }
        }
        // Profile of each Gram row (first nonzero entry): the Cholesky factor keeps it.
        self.profile.clear();
        self.profile
            .extend((0..m).map(|i| (0..i).find(|&k| g[i * m + k] != 0.0).unwrap_or(i)));
        let first = &self.profile;
        // Cholesky factor L (lower, in place), inner products over the common profile only.
        for j in 0..m {
            let mut d = g[j * m + j];
            for k in first[j]..j {
                d -= g[j * m + k] * g[j * m + k];
            }
            let d = d.max(1e-12).sqrt();
            g[j * m + j] = d;
            for i in j + 1..m {
                if first[i] > j {
                    continue;
                }
                let mut v = g[i * m + j];
                for k in first[i].max(first[j])..j {
                    v -= g[i * m + k] * g[j * m + k];
                }
                g[i * m + j] = v / d;
            }
        }
        // Y = L⁻¹ J (m × n), so that Jᵀ G⁻¹ J = Yᵀ Y; each row's span widens by the rows it uses.
        let mut y = std::mem::take(&mut self.relative);
        y.clear();
        y.extend_from_slice(jw);
        for i in 0..m {
            let (mut lo, mut hi) = spans[i];
            for k in first[i]..i {
                let l = g[i * m + k];
                if l == 0.0 {
                    continue;
                }
                let (klo, khi) = spans[k];
                if klo >= khi {
                    continue;
                }
                let (row_k, row_i) = (k * n, i * n);
                for c in klo..khi {
                    y[row_i + c] -= l * y[row_k + c];
                }
                (lo, hi) = if lo < hi {
                    (lo.min(klo), hi.max(khi))
                } else {
                    (klo, khi)
                };
            }
            spans[i] = (lo, hi);
            let d = g[i * m + i];
            for v in &mut y[i * n + lo..i * n + hi] {
                *v /= d;
            }
        }
        // N = I − Σ_i y_iᵀ y_i over each row's span, upper triangle then mirrored.
        let p = &mut self.projector;
        p.iter_mut().for_each(|v| *v = 0.0);
        for a in 0..n {
            p[a * n + a] = 1.0;
        }
        for (i, row) in y[..m * n].chunks_exact(n).enumerate() {
            let (lo, hi) = spans[i];
            for a in lo..hi {
                let ya = row[a];
                if ya == 0.0 {
                    continue;
                }
                for (pb, &yb) in p[a * n + a..a * n + hi].iter_mut().zip(&row[a..hi]) {
                    *pb -= ya * yb;
                }
            }
        }
        for a in 0..n {
            for b in 0..a {
                p[a * n + b] = p[b * n + a];
            }
        }
        y.truncate(6 * n);
        y.resize(6 * n, 0.0);
        self.relative = y;
    }

    /// Fills task `t`'s error, weights and Jacobian rows (joint Jacobians computed); returns its cost.
    fn linearise(&mut self, t: usize) -> Result<f64, IkError> {
        let n = self.joints.len();
        let task = &self.tasks[t];
        let world_from_frame = frame_placement(&self.model, &self.data, task.frame)?;
        let world_from_reference = match task.reference {
            None => SE3::identity(),
            Some(r) => frame_placement(&self.model, &self.data, r)?,
        };
        let reference_from_frame = world_from_reference.inverse_compose(&world_from_frame);
        let (error, weight) = task_error(task, &reference_from_frame);

        // Relative LOCAL Jacobian columns of the IK joints: J_frame − Ad(T_rel⁻¹) J_reference.
        let relative = &mut self.relative;
        get_frame_jacobian(
            &self.model,
            &mut self.data,
            task.frame,
            ReferenceFrame::Local,
        )?;
        for (k, &iv) in self.joints.idx_v.iter().enumerate() {
            for r in 0..6 {
                relative[r * n + k] = self.data.frame_jacobian[(r, iv)];
            }
        }
        if let (Some(r), true) = (task.reference, task.reference_moves) {
            get_frame_jacobian(&self.model, &mut self.data, r, ReferenceFrame::Local)?;
            for (k, &iv) in self.joints.idx_v.iter().enumerate() {
                let col = Motion::from_slice(&[
                    self.data.frame_jacobian[(0, iv)],
                    self.data.frame_jacobian[(1, iv)],
                    self.data.frame_jacobian[(2, iv)],
                    self.data.frame_jacobian[(3, iv)],
                    self.data.frame_jacobian[(4, iv)],
                    self.data.frame_jacobian[(5, iv)],
                ]);
                let moved = reference_from_frame.act_inv(&col);
                for r in 0..3 {
                    relative[r * n + k] -= moved.linear[r];
                    relative[(r + 3) * n + k] -= moved.angular[r];
                }
            }
        }

        // Task rows: position rows rotated into reference axes; orientation rows as they are.
        let s = &mut self.scratch[t];
        s.error = error;
        s.weight = weight;
        match task.kind {
            TaskKind::Pose => s.jacobian.copy_from_slice(relative),
            TaskKind::Orientation => s.jacobian.copy_from_slice(&relative[3 * n..6 * n]),
            TaskKind::Position => {
                let rot = &reference_from_frame.rotation;
                for r in 0..3 {
                    for k in 0..n {
                        s.jacobian[r * n + k] =
                            (0..3).map(|c| rot[(r, c)] * relative[c * n + k]).sum();
                    }
                }
            }
        }
        let rows = task.kind.rows();
        Ok(0.5
            * (0..rows)
                .map(|r| weight[r] * error[r] * error[r])
                .sum::<f64>())
    }
}

/// The span `[lo, hi)` of a row's nonzero entries (`(0, 0)` for a zero row).
fn nonzero_span(row: &[f64]) -> (usize, usize) {
    match row.iter().position(|v| *v != 0.0) {
        None => (0, 0),
        Some(lo) => (
            lo,
            row.iter().rposition(|v| *v != 0.0).map_or(lo, |h| h) + 1,
        ),
    }
}

/// `reference_from_frame` of a task from the placements in `data`.
fn relative_pose(model: &Model, data: &Data, task: &FrameTask) -> Result<SE3, IkError> {
    let world_from_frame = frame_placement(model, data, task.frame)?;
    Ok(match task.reference {
        None => world_from_frame,
        Some(r) => frame_placement(model, data, r)?.inverse_compose(&world_from_frame),
    })
}

/// The error rows and row weights of a task at the current `reference_from_frame`.
fn task_error(task: &FrameTask, current: &SE3) -> ([f64; 6], [f64; 6]) {
    let mut error = [0.0; 6];
    let mut weight = [0.0; 6];
    let (wp, wr) = (task.position_weight, task.orientation_weight);
    match task.kind {
        TaskKind::Position => {
            let e = task.target.translation - current.translation;
            error[..3].copy_from_slice(e.as_slice());
            weight[..3].fill(wp);
        }
        TaskKind::Orientation => {
            let e = log3(&(current.rotation.transpose() * task.target.rotation));
            error[..3].copy_from_slice(e.as_slice());
            weight[..3].fill(wr);
        }
        TaskKind::Pose => {
            let e = current.inverse_compose(&task.target).log6();
            error[..3].copy_from_slice(e.linear.as_slice());
            error[3..].copy_from_slice(e.angular.as_slice());
            weight[..3].fill(wp);
            weight[3..].fill(wr);
        }
    }
    (error, weight)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn settings_refuse_too_many_restart_candidates() {
        let most = IkSettings {
            restart_candidates: MAX_RESTART_CANDIDATES,
            ..IkSettings::default()
        };
        assert!(most.validate().is_ok());
        let more = IkSettings {
            restart_candidates: MAX_RESTART_CANDIDATES + 1,
            ..IkSettings::default()
        };
        assert!(matches!(
            more.validate(),
            Err(IkError::BadNumber {
                what: "restart candidates",
                ..
            })
        ));
    }
}
