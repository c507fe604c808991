//! # hafo-rewards
//!
//! The reward terms of the HAFO paper (Table B.2, "Reward Design") and the standard legged_gym terms it inherits, as
//! pure functions of a per-environment [`RewardInputs`] snapshot, with a dual-agent split (lower-body and upper-body
//! agents). No simulator and no other hafo crate inside: any environment that can fill the snapshot can use it.
//!
//! * **Terms** ([`RewardTerm`], [`terms`]): orientation, torso orientation, lower-body action rate, feet orientation,
//!   termination, feet parallel (variance of the left/right foot-point distances), both "Lower-Body Stand Still" rows
//!   (the penalty and the task reward, kept apart), base height, the four spring-gated "additional" regularisers,
//!   horizontal angular velocity, x/y/yaw velocity tracking, upper-body joint tracking; then alive, joint position
//!   limits, torque limits, feet air time, feet slip and contact forces.
//! * **Spring gate** ([`SpringGate`]): Table B.2's `× I(‖F_spring‖) > 0` / `= 0`. The spring is active when
//!   ‖F_spring‖ > ε, with ε = [`RewardConfig::spring_zero_epsilon`] (default 0, i.e. "= 0" means exactly zero). A gated
//!   term whose gate is closed is exactly `0.0`.
//! * **Weights and groups** ([`RewardConfig`]): serde, defaults = the paper's weights; every term contributes
//!   `weight · dt · value` to its group's total (legged_gym's convention); termination goes to the lower agent, as in
//!   FALCON. Optional legged_gym `only_positive_rewards` clipping (termination added after the clip).
//! * **Evaluation** ([`RewardModel`]): one snapshot → [`RewardOutput`] (per-agent totals plus a per-term breakdown);
//!   batches into caller-provided buffers without allocating. Non-finite inputs give a [`RewardError`] naming the
//!   field, never a silent NaN.
//!
//! See `docs/rewards.md` for the table of terms, formulas, weights, groups and sources, and the reasoning behind the
//! interpretations (the `q^upper` in the stand-still penalty, what D is in Feet Parallel).
//!
//! ## Example
//!
//! ```
//! use hafo_rewards::{RewardConfig, RewardModel, RewardSnapshot, RewardTerm};
//!
//! let model = RewardModel::new(RewardConfig::default())?;
//!
//! // A G1-sized snapshot (15 lower, 14 upper joints) standing still, asked to walk at 0.5 m/s.
//! let mut s = RewardSnapshot::standing(15, 14);
//! s.lin_vel_command = [0.5, 0.0];
//! let out = model.evaluate(&s.as_inputs())?;
//! // x tracking: exp(−0.5²/0.25) = e^−1, weight 2, dt 0.02.
//! let x = out.scaled[RewardTerm::TrackLinVelX];
//! assert!((x - 2.0 * 0.02 * (-1.0f64).exp()).abs() < 1e-12);
//!
//! // Hang the robot from the spring: velocity tracking switches off, stand-still switches on.
//! s.spring_force_norm = 250.0;
//! let out = model.evaluate(&s.as_inputs())?;
//! assert_eq!(out.scaled[RewardTerm::TrackLinVelX], 0.0);
//! assert!((out.scaled[RewardTerm::LowerStandStill] - 3.0 * 0.02).abs() < 1e-12);
//! assert!((out.upper - 4.0 * 0.02).abs() < 1e-12); // the arms still track their targets
//!
//! // A NaN anywhere is an error that names the field.
//! s.base_ang_vel[2] = f64::NAN;
//! let err = model.evaluate(&s.as_inputs()).unwrap_err();
//! assert!(err.to_string().contains("base_ang_vel"));
//! # Ok::<(), hafo_rewards::RewardError>(())
//! ```
#![warn(missing_docs)]

mod air_time;
mod config;
mod curriculum;
mod error;
mod inputs;
mod model;
mod term;
pub mod terms;

pub use air_time::AirTimeTracker;
pub use config::{RewardConfig, StandStillJoints, TermConfig, TermParams};
pub use curriculum::{PenaltyCurriculum, PenaltyCurriculumConfig};
pub use error::RewardError;
pub use inputs::{RewardInputs, RewardSnapshot};
pub use model::{EpisodeSums, RewardModel, RewardOutput};
pub use term::{RewardGroup, RewardTerm, SpringGate, TermValues, NUM_TERMS};
