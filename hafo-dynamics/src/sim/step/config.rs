//! Settings of a simulation: the integrator, the constraint solver and their parameters.

use crate::sim::contact::{ContactParams, PgsSettings};
use crate::sim::error::SimBuildError;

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
