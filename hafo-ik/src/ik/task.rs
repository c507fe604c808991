//! Frame tasks: what a task controls ([`TaskKind`]), the task itself ([`FrameTask`]), its error rows and
//! weights at a pose, and its pose relative to its reference frame.

use crate::error::{check_non_negative, IkError};
use hafo_dynamics::spatial::log3;
use hafo_dynamics::{frame_placement, Data, FrameId, Model, SE3};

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
    /// The controlled frame.
    pub(super) frame: FrameId,
    /// The reference frame (`None`: the world).
    pub(super) reference: Option<FrameId>,
    /// Whether the reference frame moves with any IK joint (then its Jacobian enters).
    pub(super) reference_moves: bool,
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

/// Scratch of one frame task.
#[derive(Debug, Clone)]
pub(super) struct TaskScratch {
    /// Task rows × n Jacobian, row-major.
    pub(super) jacobian: Vec<f64>,
    /// Task rows of the error.
    pub(super) error: [f64; 6],
    /// Weight of each row.
    pub(super) weight: [f64; 6],
}
/// The span `[lo, hi)` of a row's nonzero entries (`(0, 0)` for a zero row).
pub(super) fn nonzero_span(row: &[f64]) -> (usize, usize) {
    match row.iter().position(|v| *v != 0.0) {
        None => (0, 0),
        Some(lo) => (
            lo,
            row.iter().rposition(|v| *v != 0.0).map_or(lo, |h| h) + 1,
        ),
    }
}

/// `reference_from_frame` of a task from the placements in `data`.
pub(super) fn relative_pose(model: &Model, data: &Data, task: &FrameTask) -> Result<SE3, IkError> {
    let world_from_frame = frame_placement(model, data, task.frame)?;
    Ok(match task.reference {
        None => world_from_frame,
        Some(r) => frame_placement(model, data, r)?.inverse_compose(&world_from_frame),
    })
}

/// The error rows and row weights of a task at the current `reference_from_frame`.
pub(super) fn task_error(task: &FrameTask, current: &SE3) -> ([f64; 6], [f64; 6]) {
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
