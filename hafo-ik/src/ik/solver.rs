//! The solver object ([`IkSolver`]): its model, joints, tasks, settings and buffers; building it, adding
//! tasks, targets and settings; task poses and errors. One tick is in `tick`, the solve loop in `solve`.

use crate::error::{check_positive, IkError};
use crate::qp::{BoxQp, QpSolver};
use hafo_dynamics::spatial::log3;
use hafo_dynamics::{forward_kinematics, Data, FrameId, Model, SE3};

use super::joints::JointSet;
use super::report::TaskError;
use super::settings::IkSettings;
use super::task::{relative_pose, FrameTask, TaskScratch};

/// The differential IK solver: a model, a joint set, frame tasks, a posture and reusable buffers.
#[derive(Debug, Clone)]
pub struct IkSolver {
    /// The model (a copy).
    pub(super) model: Model,
    /// Kinematics buffers of the model.
    pub(super) data: Data,
    /// The IK variables.
    pub(super) joints: JointSet,
    /// The frame tasks, in index order.
    pub(super) tasks: Vec<FrameTask>,
    /// Posture nominal (full configuration, length nq).
    pub(super) nominal: Vec<f64>,
    /// Tuning.
    pub(super) settings: IkSettings,
    /// The QP of the current tick.
    pub(super) qp: BoxQp,
    /// The QP solver (its backend's workspace).
    pub(super) solver: QpSolver,
    /// Per task: its error, weights and Jacobian rows at the current tick.
    pub(super) scratch: Vec<TaskScratch>,
    /// The QP solution `Δq` (IK variables).
    pub(super) step: Vec<f64>,
    /// The IK variables at the start of the tick.
    pub(super) q_subset: Vec<f64>,
    /// A trial configuration of the step acceptance (full, length nq).
    pub(super) q_trial: Vec<f64>,
    /// Relative LOCAL Jacobian of one task, row-major 6 × n (also the buffer of `Y = L⁻¹ J` in the null-space projector).
    pub(super) relative: Vec<f64>,
    /// Per task: the IK variables that move it.
    pub(super) task_joints: Vec<Vec<usize>>,
    /// The posture's null-space projector `N`, row-major n × n.
    pub(super) projector: Vec<f64>,
    /// `q_nom − q` on the IK variables.
    pub(super) posture_rhs: Vec<f64>,
    /// The Gram matrix `J Jᵀ + εI` of the projector, then its Cholesky factor.
    pub(super) gram: Vec<f64>,
    /// The weighted task rows `J` stacked, row-major.
    pub(super) stacked: Vec<f64>,
    /// Per stacked row: its nonzero column span `[lo, hi)`.
    pub(super) spans: Vec<(usize, usize)>,
    /// Per Gram row: its first nonzero column (the Cholesky profile).
    pub(super) profile: Vec<usize>,
}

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
    pub(super) fn check_start(&self, q: &mut [f64]) -> Result<(), IkError> {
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

    /// Errors of every frame task at configuration `q`.
    pub fn errors_at(&mut self, q: &[f64]) -> Result<Vec<TaskError>, IkError> {
        forward_kinematics(&self.model, &mut self.data, q)?;
        Ok(self.errors())
    }

    /// Errors of every task from the placements in `data` (forward kinematics already run).
    pub(super) fn errors(&self) -> Vec<TaskError> {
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
}
