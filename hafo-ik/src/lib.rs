//! # hafo-ik
//!
//! QP differential inverse kinematics on [`hafo_dynamics`] models, and teleoperation retargeting of
//! operator hand poses onto a humanoid's arms.
//!
//! - [`ik`]: one box-constrained QP per tick over any subset of 1-DoF joints: weighted frame tasks
//!   (position, orientation, or full pose through the SE(3) log map, relative to the world or to
//!   another frame), a posture task in the tasks' null space, Levenberg-Marquardt damping, joint
//!   position limits on `q + Δq` and velocity limits on `Δq / dt`; a streaming [`ik::IkSolver::tick`]
//!   and a solve-to-convergence loop [`ik::IkSolver::solve`] (with seeded restarts out of local minima).
//! - [`qp`]: the QP and its two exact solvers: a hand-written primal active-set method (default, a few
//!   µs) and Clarabel (reused across ticks through its data-update API); tests hold them to the same
//!   solution.
//! - [`calibration`], [`filter`], [`teleop`]: operator frame → robot torso frame (scale, axis alignment,
//!   reference offsets), rate limits and smoothing, and the per-tick pipeline with a status per hand.
//! - [`stream`], [`trajectory`]: CSV / JSON-lines pose streams and a built-in figure-eight.
//!
//! ```
//! use hafo_ik::ik::{FrameTask, IkSettings, IkSolver, JointSet, SolveStatus, TaskKind};
//!
//! let g1 = hafo_robots::g1_29dof();
//! let arms = &g1.group("upper").unwrap().joints; // the 14 arm joints
//! let joints = JointSet::new(&g1.model, arms).unwrap();
//! let tasks = ["left_rubber_hand", "right_rubber_hand"]
//!     .iter()
//!     .map(|f| FrameTask::new(&g1.model, f, Some("torso_link"), TaskKind::Pose).unwrap())
//!     .collect();
//! let q0 = g1.default_configuration().as_slice().to_vec();
//! let mut ik = IkSolver::new(&g1.model, joints, tasks, &q0, IkSettings::default()).unwrap();
//!
//! // Targets: the hand poses of a bent-elbow configuration.
//! let mut q_target = q0.clone();
//! for name in ["left_elbow_joint", "right_elbow_joint"] {
//!     q_target[g1.joint(name).unwrap().idx_q] = 0.8;
//! }
//! for k in 0..2 {
//!     let pose = ik.task_pose(k, &q_target).unwrap();
//!     ik.set_target(k, pose).unwrap();
//! }
//! let mut q = q0.clone();
//! let report = ik.solve(&mut q, 100).unwrap();
//! assert_eq!(report.status, SolveStatus::Converged);
//! assert!(report.errors.iter().all(|e| e.position < 1e-3 && e.orientation < 1e-2));
//! ```
#![warn(missing_docs)]
// Dense numeric kernels index several arrays with one loop counter.
#![allow(clippy::needless_range_loop)]

pub mod calibration;
pub mod error;
pub mod filter;
pub mod ik;
pub mod qp;
pub mod stream;
pub mod teleop;
pub mod trajectory;

pub use error::IkError;
pub use ik::{FrameTask, IkSettings, IkSolver, JointSet, SolveStatus, TaskKind};
pub use qp::QpBackend;
