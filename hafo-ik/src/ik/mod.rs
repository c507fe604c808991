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
//!
//! One job per file: `joints` ([`JointSet`]), `task` ([`FrameTask`], [`TaskKind`], task errors),
//! `settings` ([`IkSettings`]), `report` ([`TickReport`], [`SolveReport`], ...), `solver` ([`IkSolver`]
//! and its set-up), `tick` (one tick), `solve` (the loop with restarts), `null_space` (the posture's
//! null-space projector).

mod joints;
mod null_space;
mod report;
mod settings;
mod solve;
mod solver;
mod task;
mod tick;

pub use joints::JointSet;
pub use report::{SolveReport, SolveStatus, TaskError, TickReport};
pub use settings::{IkSettings, MAX_RESTART_CANDIDATES};
pub use solver::IkSolver;
pub use task::{FrameTask, TaskKind};
