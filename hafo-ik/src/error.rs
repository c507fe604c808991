//! The crate's error type.

use thiserror::Error;

/// Everything that can go wrong in hafo-ik. Each variant carries the offending value.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum IkError {
    /// A joint name was not found in the model.
    #[error("unknown joint `{0}`")]
    UnknownJoint(String),
    /// A frame name was not found in the model.
    #[error("unknown frame `{0}`")]
    UnknownFrame(String),
    /// The joint is not a one-degree-of-freedom joint (free-flyers cannot be IK variables).
    #[error("joint `{name}` has nq {nq} / nv {nv}; only 1-DoF joints can be IK variables")]
    UnsupportedJoint {
        /// Joint name.
        name: String,
        /// Its configuration size.
        nq: usize,
        /// Its velocity size.
        nv: usize,
    },
    /// The same joint was listed twice.
    #[error("joint `{0}` is listed twice in the IK joint set")]
    DuplicateJoint(String),
    /// The joint set is empty.
    #[error("the IK joint set is empty")]
    EmptyJointSet,
    /// A joint limit is unusable (lower > upper, NaN, non-positive velocity limit).
    #[error(
        "joint `{name}` has unusable limits: lower {lower}, upper {upper}, velocity {velocity}"
    )]
    BadLimits {
        /// Joint name.
        name: String,
        /// Lower position limit.
        lower: f64,
        /// Upper position limit.
        upper: f64,
        /// Velocity limit.
        velocity: f64,
    },
    /// A vector had the wrong length.
    #[error("{what}: expected length {expected}, got {got}")]
    DimensionMismatch {
        /// What the vector is.
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Actual length.
        got: usize,
    },
    /// A number that must be finite (and sometimes positive) was not.
    #[error("{what} must be finite{extra}, got {value}")]
    BadNumber {
        /// Which parameter.
        what: &'static str,
        /// Extra condition, e.g. " and > 0".
        extra: &'static str,
        /// The offending value.
        value: f64,
    },
    /// The start configuration violates a joint limit (beyond the tolerance).
    #[error("start configuration: joint `{name}` at {value} is outside [{lower}, {upper}]")]
    StartOutsideLimits {
        /// Joint name.
        name: String,
        /// Its value.
        value: f64,
        /// Lower limit.
        lower: f64,
        /// Upper limit.
        upper: f64,
    },
    /// The QP has an empty box (lower bound above upper bound) at a variable.
    #[error("QP variable {index}: lower bound {lower} > upper bound {upper}")]
    InfeasibleBox {
        /// Variable index.
        index: usize,
        /// Lower bound.
        lower: f64,
        /// Upper bound.
        upper: f64,
    },
    /// The QP Hessian is not positive definite (the active-set solver needs it strictly convex).
    #[error("QP Hessian is not positive definite (pivot {pivot} at variable {index})")]
    NotPositiveDefinite {
        /// Variable index of the failed pivot.
        index: usize,
        /// The pivot value.
        pivot: f64,
    },
    /// The QP solver did not reach a solution.
    #[error("QP solver `{solver}` failed: {reason}")]
    SolverFailed {
        /// Solver name.
        solver: &'static str,
        /// Status or reason reported.
        reason: String,
    },
    /// The kinematics (hafo-dynamics) rejected an input.
    #[error("kinematics: {0}")]
    Kinematics(#[from] hafo_dynamics::InputError),
    /// A pose stream could not be read or parsed.
    #[error("pose stream, line {line}: {reason}")]
    Stream {
        /// 1-based line number (0 when not tied to a line).
        line: usize,
        /// What was wrong.
        reason: String,
    },
}

/// Checks that `value` is finite and strictly positive.
pub(crate) fn check_positive(what: &'static str, value: f64) -> Result<f64, IkError> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(IkError::BadNumber {
            what,
            extra: " and > 0",
            value,
        })
    }
}

/// Checks that `value` is finite and non-negative.
pub(crate) fn check_non_negative(what: &'static str, value: f64) -> Result<f64, IkError> {
    if value.is_finite() && value >= 0.0 {
        Ok(value)
    } else {
        Err(IkError::BadNumber {
            what,
            extra: " and >= 0",
            value,
        })
    }
}
