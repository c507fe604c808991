//! The crate's single error type.

use thiserror::Error;

use crate::term::RewardTerm;

/// Everything that can go wrong when configuring or evaluating rewards.
///
/// Every variant names the offending field (and element index where there is one) and carries the offending value, so a
/// bad snapshot can be traced back to the simulator state that produced it.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum RewardError {
    /// An input field holds NaN or an infinity.
    #[error("input `{field}`[{index}] is not finite: {value}")]
    NonFiniteInput {
        /// Name of the [`RewardInputs`](crate::RewardInputs) field.
        field: &'static str,
        /// Element index inside the field (0 for scalars; for 3-vectors `3·item + axis`).
        index: usize,
        /// The offending value.
        value: f64,
    },
    /// Two inputs that must have matching lengths do not.
    #[error("input `{field}` has length {found}, expected {expected}")]
    LengthMismatch {
        /// Name of the field whose length is wrong.
        field: &'static str,
        /// Length implied by the other inputs.
        expected: usize,
        /// Length found.
        found: usize,
    },
    /// A finite input value outside its domain (negative dt, negative spring-force magnitude, inverted limits, ...).
    #[error("input `{field}`[{index}] = {value} is invalid: {reason}")]
    InvalidInput {
        /// Name of the input field.
        field: &'static str,
        /// Element index inside the field (0 for scalars).
        index: usize,
        /// The offending value.
        value: f64,
        /// What the value must satisfy.
        reason: &'static str,
    },
    /// A configuration value outside its domain (non-finite weight, non-positive kernel width, ...).
    #[error("config `{field}` = {value} is invalid: {reason}")]
    InvalidConfig {
        /// Name of the configuration field.
        field: &'static str,
        /// The offending value.
        value: f64,
        /// What the value must satisfy.
        reason: &'static str,
    },
    /// A term evaluated to a non-finite value although all inputs were finite (floating-point overflow, e.g. a squared
    /// torque of 1e200). Reported instead of letting an infinity reach the learner.
    #[error("term `{}` evaluated to a non-finite value {value} (overflow from extreme but finite inputs)", term.name())]
    NonFiniteTerm {
        /// The term that overflowed.
        term: RewardTerm,
        /// The value it produced.
        value: f64,
    },
    /// A caller-provided output buffer has the wrong length for a batched evaluation.
    #[error("output buffer has length {found}, expected {expected} (one slot per environment)")]
    OutputLength {
        /// Number of environments in the batch.
        expected: usize,
        /// Length of the output buffer.
        found: usize,
    },
    /// An error in one environment of a batched evaluation.
    #[error("environment {env}: {source}")]
    InEnv {
        /// Index of the environment in the batch.
        env: usize,
        /// The error raised for that environment.
        #[source]
        source: Box<RewardError>,
    },
}
