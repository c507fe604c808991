//! Errors of the simulation layer: building a simulation and stepping it.

use thiserror::Error;

use crate::error::InputError;

/// Bad input when building a simulation (shapes, environment, gains, settings).
#[derive(Debug, Error, Clone, PartialEq)]
pub enum SimBuildError {
    /// A shape size is not finite or not positive.
    #[error("collision shape `{name}`: {what} = {value} must be finite and > 0")]
    BadShape {
        /// Shape name.
        name: String,
        /// Which size.
        what: &'static str,
        /// Offending value.
        value: f64,
    },
    /// A convex hull was asked of points that span no volume.
    #[error(
        "convex hull of {points} points is degenerate (need >= 4 finite points spanning a volume)"
    )]
    DegenerateHull {
        /// Number of points given.
        points: usize,
    },
    /// An environment item is malformed.
    #[error("environment item {item}: {what} = {value} is invalid")]
    BadEnvironment {
        /// Index of the item (planes first, then boxes).
        item: usize,
        /// What is wrong.
        what: &'static str,
        /// Offending value.
        value: f64,
    },
    /// A setting is out of range.
    #[error("simulation setting {what} = {value} is invalid")]
    BadSetting {
        /// Setting name.
        what: &'static str,
        /// Offending value.
        value: f64,
    },
    /// A vector argument has the wrong length.
    #[error("{what} has length {got}, expected {expected}")]
    BadLength {
        /// Which argument.
        what: &'static str,
        /// Length given.
        got: usize,
        /// Length expected.
        expected: usize,
    },
    /// A name (joint, body, shape) does not exist in the model.
    #[error("unknown {what} `{name}`")]
    UnknownName {
        /// Kind of name.
        what: &'static str,
        /// The name.
        name: String,
    },
    /// A body id is out of range.
    #[error("body id {0} out of range")]
    BadBody(usize),
}

/// What went wrong in a step, and where.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum StepError {
    /// A state or intermediate quantity became NaN or infinite.
    #[error("env {env}: non-finite {quantity} at body `{body}` (index {index}, value {value})")]
    NonFinite {
        /// Environment index in a batch (0 for a single simulation).
        env: usize,
        /// Name of the body the quantity belongs to (the body carrying the joint, for joint quantities).
        body: String,
        /// Which quantity (q, v, acceleration, torque, contact force, external wrench, ...).
        quantity: &'static str,
        /// Index of the offending entry in that quantity's vector.
        index: usize,
        /// The offending value.
        value: f64,
    },
    /// A degenerate state: a free-flyer quaternion of (near) zero norm, or a mass matrix that is not
    /// positive definite.
    #[error("env {env}: degenerate {quantity} at body `{body}` (value {value})")]
    Degenerate {
        /// Environment index.
        env: usize,
        /// Name of the body (the body carrying the joint or dof).
        body: String,
        /// Which quantity.
        quantity: &'static str,
        /// The offending value.
        value: f64,
    },
    /// Any other input a rigid-body algorithm rejected (e.g. a state vector of the wrong length).
    #[error("env {env}: {error}")]
    Input {
        /// Environment index.
        env: usize,
        /// The algorithm's error.
        #[source]
        error: InputError,
    },
    /// The constraint solver failed.
    #[error("env {env}: {solver} solver failed ({reason}) with {contacts} contacts")]
    Solver {
        /// Environment index.
        env: usize,
        /// Which solver.
        solver: &'static str,
        /// Solver status text.
        reason: String,
        /// Number of active contacts.
        contacts: usize,
    },
    /// More contacts than buffers were sized for (should not happen: buffers are sized from the shapes).
    #[error("env {env}: {contacts} contacts exceed the capacity {capacity}")]
    TooManyContacts {
        /// Environment index.
        env: usize,
        /// Contacts found.
        contacts: usize,
        /// Capacity.
        capacity: usize,
    },
}

impl StepError {
    /// The same error attributed to environment `env` (used by batches).
    #[must_use]
    pub fn with_env(mut self, env_index: usize) -> Self {
        match &mut self {
            StepError::NonFinite { env, .. }
            | StepError::Degenerate { env, .. }
            | StepError::Input { env, .. }
            | StepError::Solver { env, .. }
            | StepError::TooManyContacts { env, .. } => {
                *env = env_index;
            }
        }
        self
    }
}
