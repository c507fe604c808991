//! The time step: positions → velocities → actuation → external wrenches → constraint solve → integration.
//!
//! Every stage writes documented fields of [`SimData`]; no stage allocates once the buffers exist (the
//! Clarabel reference solver excepted). See `docs/pipeline.md`.
//!
//! One job per file:
//! - `config`: [`SimConfig`], [`Integrator`], [`SolverKind`];
//! - `model`: [`SimModel`] (shared and immutable while stepping) and its [`Actuator`]s;
//! - `data`: [`SimData`] (one environment's state and buffers), [`ExternalWrench`], [`ContactForce`];
//! - `warm_start`: [`WarmStart`], the contact impulses carried from one step to the next;
//! - `checks`: finiteness of the inputs and of the new state;
//! - `euler`: the semi-implicit Euler step; its constraint solve is in `constraints` (rows → Delassus →
//!   regularisation → warm start → solve → readouts), its actuation and external wrenches in `forces`;
//! - `rk4`: the contact-free RK4 step.

use std::sync::Arc;

use crate::ids::BodyId;
use crate::spatial::SE3;

use super::error::StepError;

mod checks;
mod config;
mod constraints;
mod data;
mod euler;
mod forces;
mod model;
mod rk4;
mod warm_start;

pub(crate) use checks::input_error;
pub use config::{Integrator, SimConfig, SolverKind};
pub use data::{ContactForce, ExternalWrench, SimData};
pub use model::{Actuator, SimModel};
pub use warm_start::WarmStart;

use checks::check_inputs;
use euler::step_euler;
use rk4::step_rk4;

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
    /// A degenerate or non-finite configuration, see [`crate::sim::readout::try_refresh`].
    pub fn body_pose(&mut self, b: BodyId) -> Result<SE3, StepError> {
        crate::sim::readout::try_refresh(&self.model, &mut self.data)?;
        Ok(crate::sim::readout::body_pose(&self.data, b))
    }
}
