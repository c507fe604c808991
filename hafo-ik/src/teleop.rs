//! Teleoperation retargeting: operator wrist poses → hand targets → arm joint targets, every tick.
//!
//! Per tick: (1) reject non-finite input (hold the last target); (2) calibrate the operator pose into
//! a hand target relative to the robot's torso ([`Calibration`]); (3) rate-limit the target's linear
//! and angular speed, then smooth it ([`PoseRateLimiter`], [`PoseSmoother`]; both start from the
//! robot's hand poses at the start configuration, so the first sample is filtered too); (4) run one
//! IK tick with the velocity limits scaled to the tick length. The joint targets move at most
//! `v_max · dt` per tick and stay inside the position limits, so they are continuous in time whatever
//! the input does.
//!
//! Each hand gets a [`HandStatus`]: `Tracking` when within tolerance, `Converging` while the arm
//! still moves toward the target and its error falls, `Unreachable` when the arm is stationary or its
//! error has stopped falling (a plateau) away from the target (the configuration is then the closest
//! feasible one the descent reached), `InputRejected` when the sample was unusable.
//!
//! With waist joints in the joint set, the hand tasks are expressed relative to the base frame
//! (pelvis) through the torso's nominal placement, so the waist can help reach.

use crate::calibration::{check_pose, Calibration, Hand};
use crate::error::IkError;
use crate::filter::{PoseRateLimiter, PoseSmoother};
use crate::ik::{FrameTask, IkSettings, IkSolver, JointSet, TaskError, TaskKind, TickReport};
use crate::stream::HandPoseSample;
use hafo_dynamics::{Model, SE3};
use nalgebra::Isometry3;

/// Configuration of the retargeting (robot frame and joint names, filters, weights).
#[derive(Debug, Clone, PartialEq)]
pub struct TeleopConfig {
    /// Hand frames (left, right).
    pub hand_frames: [String; 2],
    /// Frame the hand targets are expressed in (the torso).
    pub torso_frame: String,
    /// Base frame used as IK reference when waist joints are included (the pelvis).
    pub base_frame: String,
    /// Arm joints (IK variables), e.g. the G1's 14.
    pub arm_joints: Vec<String>,
    /// Waist joints added to the IK variables (empty: torso held).
    pub waist_joints: Vec<String>,
    /// Time constant of the target smoothing (s, 0 = off).
    pub smoothing_time_constant: f64,
    /// Largest hand-target speed (m/s).
    pub max_hand_speed: f64,
    /// Largest hand-target angular speed (rad/s).
    pub max_hand_angular_speed: f64,
    /// Optional cap on joint speeds below the model's velocity limits (rad/s).
    pub max_joint_speed: Option<f64>,
    /// Position weight of the hand tasks.
    pub position_weight: f64,
    /// Orientation weight of the hand tasks.
    pub orientation_weight: f64,
    /// A hand whose joints all moved less than this in a tick (rad) counts as stationary.
    pub stationary_step: f64,
    /// A hand away from its target whose error (m + 0.1 m/rad) fell by less than this fraction in a
    /// tick is on a plateau: reported `Unreachable`.
    pub plateau_fraction: f64,
    /// IK settings (its `dt` is overwritten by each tick's `dt`).
    pub ik: IkSettings,
}

impl TeleopConfig {
    /// A configuration for the given frames and arm joints, with defaults: 30 ms smoothing,
    /// 2 m/s and 8 rad/s target speeds, no extra joint-speed cap, weights 1 / 0.5, stationary below
    /// 1e-4 rad per tick, plateau below 0.1 % error decrease per tick, default IK settings.
    pub fn new(
        hand_frames: [&str; 2],
        torso_frame: &str,
        base_frame: &str,
        arm_joints: &[&str],
    ) -> Self {
        Self {
            hand_frames: hand_frames.map(str::to_string),
            torso_frame: torso_frame.to_string(),
            base_frame: base_frame.to_string(),
            arm_joints: arm_joints.iter().map(|s| s.to_string()).collect(),
            waist_joints: Vec::new(),
            smoothing_time_constant: 0.03,
            max_hand_speed: 2.0,
            max_hand_angular_speed: 8.0,
            max_joint_speed: None,
            position_weight: 1.0,
            orientation_weight: 0.5,
            stationary_step: 1e-4,
            plateau_fraction: 1e-3,
            ik: IkSettings::default(),
        }
    }

    /// Adds waist joints to the IK variables.
    #[must_use]
    pub fn with_waist(mut self, waist_joints: &[&str]) -> Self {
        self.waist_joints = waist_joints.iter().map(|s| s.to_string()).collect();
        self
    }
}

/// Tracking state of one hand after a tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum HandStatus {
    /// Within the IK tolerances of its (filtered) target.
    Tracking,
    /// Away from the target but still moving toward it.
    Converging,
    /// Away from the target and stationary: out of reach; the pose is the closest feasible one found.
    Unreachable,
    /// The sample was unusable (non-finite); the last target was held.
    InputRejected,
}

/// Output of one [`Teleop::step`].
#[derive(Debug, Clone, PartialEq)]
pub struct TeleopOutput {
    /// Joint targets of the IK joints, in [`Teleop::joint_names`] order (arms, then waist).
    pub joint_targets: Vec<f64>,
    /// Per hand (left, right) status.
    pub status: [HandStatus; 2],
    /// Per hand error to the filtered target after the tick.
    pub errors: [TaskError; 2],
    /// Per hand filtered target pose (torso frame).
    pub targets: [Isometry3<f64>; 2],
    /// Per hand raw (calibrated, unfiltered) target pose (torso frame).
    pub raw_targets: [Isometry3<f64>; 2],
    /// The IK tick report.
    pub ik: TickReport,
}

/// The retargeting pipeline: calibration, filters and the IK, with the robot configuration it drives.
#[derive(Debug, Clone)]
pub struct Teleop {
    ik: IkSolver,
    config: TeleopConfig,
    calibration: Calibration,
    smoothers: [PoseSmoother; 2],
    limiters: [PoseRateLimiter; 2],
    q: Vec<f64>,
    base_from_torso: SE3,
    hand_joints: [Vec<usize>; 2],
    last_raw: [Isometry3<f64>; 2],
    previous_error: [f64; 2],
}

/// One number per hand error for progress checks: metres plus 0.1 m per radian.
fn combined(e: &TaskError) -> f64 {
    e.position + 0.1 * e.orientation
}

impl Teleop {
    /// A pipeline driving `model` from configuration `q_start` (also the posture nominal). Without a
    /// calibration, the identity calibration onto the robot's hand poses at `q_start` is used (an
    /// operator stream is then read as robot hand poses in the torso frame).
    pub fn new(
        model: &Model,
        config: TeleopConfig,
        q_start: &[f64],
        calibration: Option<Calibration>,
    ) -> Result<Self, IkError> {
        let mut names: Vec<&str> = config.arm_joints.iter().map(String::as_str).collect();
        names.extend(config.waist_joints.iter().map(String::as_str));
        let joints = JointSet::new(model, &names)?;
        let use_base = !config.waist_joints.is_empty();
        let reference = if use_base {
            config.base_frame.as_str()
        } else {
            config.torso_frame.as_str()
        };
        let mut tasks = Vec::new();
        for frame in &config.hand_frames {
            tasks.push(
                FrameTask::new(model, frame, Some(reference), TaskKind::Pose)?
                    .with_weights(config.position_weight, config.orientation_weight)?,
            );
        }
        // Torso placement in the base frame at the start configuration (identity without waist).
        let base_from_torso = if use_base {
            let torso = FrameTask::new(
                model,
                &config.torso_frame,
                Some(&config.base_frame),
                TaskKind::Pose,
            )?;
            let mut probe = IkSolver::new(
                model,
                joints.clone(),
                vec![torso],
                q_start,
                config.ik.clone(),
            )?;
            probe.task_pose(0, q_start)?
        } else {
            SE3::identity()
        };
        let mut ik = IkSolver::new(model, joints, tasks, q_start, config.ik.clone())?;
        if let Some(cap) = config.max_joint_speed {
            ik.cap_joint_speed(cap)?;
        }
        let q = q_start.to_vec();
        // The robot's hand poses in the torso frame at the start configuration.
        let mut reference_poses = [Isometry3::identity(); 2];
        for (k, pose) in reference_poses.iter_mut().enumerate() {
            let base_from_hand = ik.task_pose(k, &q)?;
            *pose = base_from_torso
                .inverse_compose(&base_from_hand)
                .to_isometry();
        }
        let calibration = match calibration {
            Some(c) => c,
            None => Calibration::identity(reference_poses)?,
        };
        // Which IK joints move each hand.
        let mut hand_joints = [Vec::new(), Vec::new()];
        for (k, frame) in config.hand_frames.iter().enumerate() {
            let fid = model
                .frame_id(frame)
                .ok_or_else(|| IkError::UnknownFrame(frame.clone()))?;
            let body = model.frames()[fid.0].body;
            let support = model.support(hafo_dynamics::JointId(body.0));
            for (a, j) in ik.joints().joints.iter().enumerate() {
                if support.contains(j) {
                    hand_joints[k].push(ik.joints().idx_q[a]);
                }
            }
        }
        // The filters start from the hands' poses, so the first sample is rate-limited and smoothed
        // like every later one (it is not a step the IK has to close in one tick).
        let mut smoothers = [
            PoseSmoother::new(config.smoothing_time_constant)?,
            PoseSmoother::new(config.smoothing_time_constant)?,
        ];
        let mut limiters = [
            PoseRateLimiter::new(config.max_hand_speed, config.max_hand_angular_speed)?,
            PoseRateLimiter::new(config.max_hand_speed, config.max_hand_angular_speed)?,
        ];
        for k in 0..2 {
            smoothers[k].set_state(reference_poses[k]);
            limiters[k].set_state(reference_poses[k]);
        }
        Ok(Self {
            smoothers,
            limiters,
            ik,
            config,
            calibration,
            q,
            base_from_torso,
            hand_joints,
            last_raw: reference_poses,
            previous_error: [f64::INFINITY; 2],
        })
    }

    /// The IK joint names, in output order.
    pub fn joint_names(&self) -> &[String] {
        &self.ik.joints().names
    }

    /// The full robot configuration the pipeline holds.
    pub fn configuration(&self) -> &[f64] {
        &self.q
    }

    /// The calibration in use.
    pub fn calibration(&self) -> &Calibration {
        &self.calibration
    }

    /// Replaces the calibration (e.g. after a re-capture); the filters keep their state, so the
    /// targets move there within the rate limits.
    pub fn set_calibration(&mut self, calibration: Calibration) {
        self.calibration = calibration;
    }

    /// The robot's hand poses in the torso frame that the identity calibration maps onto.
    pub fn robot_reference_poses(&self) -> [Isometry3<f64>; 2] {
        [
            self.calibration.left.robot_reference,
            self.calibration.right.robot_reference,
        ]
    }

    /// The configuration of the pipeline's settings.
    pub fn config(&self) -> &TeleopConfig {
        &self.config
    }

    /// Processes one operator sample taken `dt` seconds after the previous one (`dt > 0`).
    pub fn step(&mut self, sample: &HandPoseSample, dt: f64) -> Result<TeleopOutput, IkError> {
        crate::error::check_positive("teleop dt", dt)?;
        let mut rejected = [false; 2];
        let mut targets = [Isometry3::identity(); 2];
        for hand in Hand::BOTH {
            let k = hand.index();
            let input = sample.hand(k);
            // Input check and calibration; an unusable sample holds the previous raw target.
            let raw = if check_pose("operator pose", input).is_ok() {
                self.calibration.map(hand, input)
            } else {
                rejected[k] = true;
                self.last_raw[k]
            };
            self.last_raw[k] = raw;
            // Rate limit, then smooth.
            let (limited, _) = self.limiters[k].update(&raw, dt);
            let smoothed = self.smoothers[k].update(&limited, dt);
            targets[k] = smoothed;
            let task_target = self.base_from_torso.compose(&SE3::from_isometry(&smoothed));
            self.ik.set_target(k, task_target)?;
        }

        // One IK tick over this tick's length.
        self.ik.set_dt(dt)?;
        let before = self.q.clone();
        let report = self.ik.tick(&mut self.q)?;
        let tolerance = (
            self.ik.settings().position_tolerance,
            self.ik.settings().orientation_tolerance,
        );
        let mut status = [HandStatus::Tracking; 2];
        for k in 0..2 {
            let e = report.errors[k];
            let moved = self.hand_joints[k]
                .iter()
                .map(|&i| (self.q[i] - before[i]).abs())
                .fold(0.0, f64::max);
            status[k] = if rejected[k] {
                HandStatus::InputRejected
            } else if e.position <= tolerance.0 && e.orientation <= tolerance.1 {
                HandStatus::Tracking
            } else if moved > self.config.stationary_step
                && self.previous_error[k] - combined(&e)
                    > self.config.plateau_fraction * combined(&e)
            {
                HandStatus::Converging
            } else {
                HandStatus::Unreachable
            };
        }
        for k in 0..2 {
            self.previous_error[k] = combined(&report.errors[k]);
        }
        let mut joint_targets = vec![0.0; self.ik.joints().len()];
        self.ik.joints().gather(&self.q, &mut joint_targets);
        Ok(TeleopOutput {
            joint_targets,
            status,
            errors: [report.errors[0], report.errors[1]],
            targets,
            raw_targets: self.last_raw,
            ik: report,
        })
    }
}
