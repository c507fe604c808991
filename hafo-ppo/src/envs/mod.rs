//! Small built-in vectorised environments with known solutions, for tests and examples.

pub mod point_mass;

pub use point_mass::{PointMassConfig, PointMassEnv};
