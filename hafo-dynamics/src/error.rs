//! Error types: [`ModelError`] for building and editing a model, [`InputError`] for algorithm inputs.

use thiserror::Error;

/// What went wrong while building or editing a [`Model`](crate::Model).
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ModelError {
    /// A number that must be finite is not (NaN or infinite).
    #[error("{what} of '{name}' is not finite: {value}")]
    NonFinite {
        /// The element (joint, body, frame, geometry) name.
        name: String,
        /// Which quantity.
        what: &'static str,
        /// The offending value.
        value: f64,
    },
    /// A body with negative mass.
    #[error("body '{body}' has negative mass {mass}")]
    NegativeMass {
        /// Body name.
        body: String,
        /// The mass.
        mass: f64,
    },
    /// The rotational inertia of a massive moving body is not symmetric positive definite.
    #[error("rotational inertia of body '{body}' is not symmetric positive definite (smallest eigenvalue {min_eigenvalue}, asymmetry {asymmetry})")]
    InertiaNotPositiveDefinite {
        /// Body name.
        body: String,
        /// Smallest eigenvalue of the symmetric part.
        min_eigenvalue: f64,
        /// Largest |I - Iᵀ| entry.
        asymmetry: f64,
    },
    /// A moving joint carries nothing with mass or armature: the mass matrix would be singular.
    #[error(
        "joint '{joint}' moves a subtree without mass, inertia or armature (singular mass matrix)"
    )]
    MasslessSubtree {
        /// Joint name.
        joint: String,
    },
    /// A joint axis that is zero or not finite.
    #[error("axis of joint '{joint}' is zero or not finite: [{}, {}, {}]", axis[0], axis[1], axis[2])]
    InvalidAxis {
        /// Joint name.
        joint: String,
        /// The axis.
        axis: [f64; 3],
    },
    /// Position limits with lower > upper, NaN, or negative velocity/effort limits.
    #[error("joint '{joint}' has invalid {what}: {value}")]
    InvalidLimits {
        /// Joint name.
        joint: String,
        /// Which limit.
        what: &'static str,
        /// The offending value.
        value: f64,
    },
    /// Negative damping, friction or armature.
    #[error("joint '{joint}' has negative {what}: {value}")]
    NegativeDynamics {
        /// Joint name.
        joint: String,
        /// Which quantity.
        what: &'static str,
        /// The value.
        value: f64,
    },
    /// A rotation matrix that is not orthonormal with determinant 1.
    #[error(
        "placement of '{name}' has an invalid rotation (orthonormality/determinant error {error})"
    )]
    InvalidRotation {
        /// Element name.
        name: String,
        /// Largest deviation found.
        error: f64,
    },
    /// Two elements of the same kind (or two frames) share a name.
    #[error("duplicate {kind} name '{name}'")]
    DuplicateName {
        /// "joint", "frame", "body" or "collision".
        kind: &'static str,
        /// The name.
        name: String,
    },
    /// An empty name.
    #[error("empty {kind} name")]
    EmptyName {
        /// "joint", "frame", "body" or "collision".
        kind: &'static str,
    },
    /// A body id that does not exist (yet).
    #[error("unknown body id {0}")]
    UnknownBody(usize),
    /// A joint id that does not exist.
    #[error("unknown joint id {0}")]
    UnknownJoint(usize),
    /// A frame id that does not exist (yet).
    #[error("unknown frame id {0}")]
    UnknownFrame(usize),
    /// A collision geometry with bad dimensions.
    #[error("collision geometry '{name}': {reason}")]
    InvalidGeometry {
        /// Geometry name.
        name: String,
        /// What is wrong.
        reason: String,
    },
    /// A second free flyer, or a free flyer below another joint (not supported).
    #[error("free-flyer joint '{joint}' must be attached to the world")]
    FreeFlyerNotAtRoot {
        /// Joint name.
        joint: String,
    },
}

/// Bad input to an algorithm: wrong vector length, non-finite entries or an unknown id.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum InputError {
    /// A vector has the wrong length.
    #[error("{what} has length {got}, expected {expected}")]
    WrongLength {
        /// Which input ("q", "v", "a", "tau", ...).
        what: &'static str,
        /// Expected length.
        expected: usize,
        /// Given length.
        got: usize,
    },
    /// A vector contains NaN or infinity.
    #[error("{what}[{index}] is not finite: {value}")]
    NonFinite {
        /// Which input.
        what: &'static str,
        /// First offending index.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// A free-flyer quaternion that is zero (cannot be normalised).
    #[error("quaternion of joint '{joint}' has norm {norm}")]
    DegenerateQuaternion {
        /// Joint name.
        joint: String,
        /// Its norm.
        norm: f64,
    },
    /// A frame id out of range.
    #[error("unknown frame id {0}")]
    UnknownFrame(usize),
    /// A joint id out of range.
    #[error("unknown joint id {0}")]
    UnknownJoint(usize),
    /// A body id out of range.
    #[error("unknown body id {0}")]
    UnknownBody(usize),
    /// The mass matrix factor has a non-positive pivot (the matrix is not positive definite).
    #[error("mass matrix not positive definite: pivot {value} at dof {dof}")]
    NotPositiveDefinite {
        /// Velocity index of the pivot.
        dof: usize,
        /// The pivot.
        value: f64,
    },
}

/// Checks the length and finiteness of an input vector.
#[inline]
pub(crate) fn check_vec(what: &'static str, x: &[f64], expected: usize) -> Result<(), InputError> {
    if x.len() != expected {
        return Err(InputError::WrongLength {
            what,
            expected,
            got: x.len(),
        });
    }
    // A sum is cheap and is NaN/inf exactly when some entry is (or when finite entries overflow).
    let s: f64 = x.iter().map(|v| v * 0.0).sum();
    if s.is_nan() {
        let (index, &value) = x
            .iter()
            .enumerate()
            .find(|(_, v)| !v.is_finite())
            .unwrap_or((0, &f64::NAN));
        return Err(InputError::NonFinite { what, index, value });
    }
    Ok(())
}
