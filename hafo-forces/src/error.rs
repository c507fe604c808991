//! The crate's single error type and the input checks every model shares.

use nalgebra::{UnitQuaternion, Vector3};

/// Everything that can go wrong in a force model. Each variant names the offending quantity and carries its value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ForceError {
    /// An input number was NaN or infinite.
    #[error("non-finite input `{quantity}`: {value}")]
    NonFinite {
        /// Name of the input (e.g. `"body.position"`).
        quantity: &'static str,
        /// The first non-finite value found.
        value: f64,
    },
    /// A configuration value is outside its valid range.
    #[error("invalid configuration `{field}` = {value}: {reason}")]
    InvalidConfig {
        /// Name of the configuration field.
        field: &'static str,
        /// The offending value.
        value: f64,
        /// What the field must satisfy.
        reason: &'static str,
    },
    /// A slice input has the wrong length.
    #[error("`{quantity}` has length {got}, expected {expected}")]
    Dimension {
        /// Name of the input.
        quantity: &'static str,
        /// Length required.
        expected: usize,
        /// Length given.
        got: usize,
    },
}

/// Checks that a scalar is finite.
pub(crate) fn finite(quantity: &'static str, value: f64) -> Result<f64, ForceError> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(ForceError::NonFinite { quantity, value })
    }
}

/// Checks that all components of a vector are finite.
pub(crate) fn finite3(quantity: &'static str, v: &Vector3<f64>) -> Result<(), ForceError> {
    match v.iter().find(|x| !x.is_finite()) {
        Some(&value) => Err(ForceError::NonFinite { quantity, value }),
        None => Ok(()),
    }
}

/// Checks that all entries of a slice are finite.
pub(crate) fn finite_slice(quantity: &'static str, v: &[f64]) -> Result<(), ForceError> {
    match v.iter().find(|x| !x.is_finite()) {
        Some(&value) => Err(ForceError::NonFinite { quantity, value }),
        None => Ok(()),
    }
}

/// Checks that all components of a unit quaternion are finite.
pub(crate) fn finite_quat(
    quantity: &'static str,
    q: &UnitQuaternion<f64>,
) -> Result<(), ForceError> {
    match q.coords.iter().find(|x| !x.is_finite()) {
        Some(&value) => Err(ForceError::NonFinite { quantity, value }),
        None => Ok(()),
    }
}

/// Checks a configuration scalar: finite and at least `min`.
pub(crate) fn config_at_least(field: &'static str, value: f64, min: f64) -> Result<(), ForceError> {
    if value.is_finite() && value >= min {
        Ok(())
    } else {
        Err(ForceError::InvalidConfig {
            field,
            value,
            reason: if min == 0.0 {
                "must be finite and >= 0"
            } else {
                "must be finite and >= its minimum"
            },
        })
    }
}

/// Checks a configuration scalar: finite and strictly positive.
pub(crate) fn config_positive(field: &'static str, value: f64) -> Result<(), ForceError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(ForceError::InvalidConfig {
            field,
            value,
            reason: "must be finite and > 0",
        })
    }
}

/// Checks a probability: finite and in [0, 1].
pub(crate) fn config_probability(field: &'static str, value: f64) -> Result<(), ForceError> {
    if (0.0..=1.0).contains(&value) {
        Ok(())
    } else {
        Err(ForceError::InvalidConfig {
            field,
            value,
            reason: "must be a probability in [0, 1]",
        })
    }
}

/// Checks a `(min, max)` range: both finite, `min <= max`, `min >= lower`.
pub(crate) fn config_range(
    field: &'static str,
    range: (f64, f64),
    lower: f64,
) -> Result<(), ForceError> {
    config_at_least(field, range.0, lower)?;
    if !range.1.is_finite() || range.1 < range.0 {
        return Err(ForceError::InvalidConfig {
            field,
            value: range.1,
            reason: "range maximum must be finite and >= its minimum",
        });
    }
    Ok(())
}

/// Checks that every component of a configuration vector is finite.
pub(crate) fn config_finite3(field: &'static str, v: &Vector3<f64>) -> Result<(), ForceError> {
    match v.iter().find(|x| !x.is_finite()) {
        Some(&value) => Err(ForceError::InvalidConfig {
            field,
            value,
            reason: "must be finite",
        }),
        None => Ok(()),
    }
}

/// Checks a curriculum level (or any scale) lies in [0, 1].
pub(crate) fn level(value: f64) -> Result<f64, ForceError> {
    finite("level", value)?;
    if (0.0..=1.0).contains(&value) {
        Ok(value)
    } else {
        Err(ForceError::InvalidConfig {
            field: "level",
            value,
            reason: "curriculum level must lie in [0, 1]",
        })
    }
}

/// Checks a time step: finite and >= 0.
pub(crate) fn time_step(dt: f64) -> Result<f64, ForceError> {
    finite("dt", dt)?;
    if dt < 0.0 {
        return Err(ForceError::InvalidConfig {
            field: "dt",
            value: dt,
            reason: "time step must be >= 0",
        });
    }
    Ok(dt)
}
