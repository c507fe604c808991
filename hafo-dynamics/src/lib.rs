//! hafo-dynamics: rigid-body dynamics for humanoids, with Pinocchio's conventions and speed.
//!
//! * [`Model`] (built once with [`ModelBuilder`], immutable, `Send + Sync`) describes joints (revolute,
//!   continuous, prismatic, free flyer; fixed joints merged at build time with their frames kept),
//!   bodies, frames and collision geometry.
//! * [`Data`] holds every buffer; each field documents its shape and the algorithm that writes it.
//! * Algorithms, one per module, `algorithm(&model, &mut data, inputs...) -> Result<(), InputError>`,
//!   results in `data`: [`forward_kinematics`](fn@forward_kinematics) (+ velocities, accelerations), [`frames_forward_kinematics`],
//!   [`rnea`](fn@rnea), [`nonlinear_effects`], [`generalized_gravity`], [`crba`](fn@crba), [`aba`](fn@aba), [`ltdl_factor`] /
//!   [`ltdl_solve`] / [`mass_matrix_inverse`], [`mass_matrix_inverse_from_q`] (M⁻¹ straight from q),
//!   [`frame_jacobian`], [`compute_joint_jacobians`], [`center_of_mass`](fn@center_of_mass),
//!   [`jacobian_center_of_mass`], [`kinetic_energy`], [`potential_energy`]; configuration-space
//!   operations [`integrate`], [`difference`], [`neutral`], [`random_configuration`], [`normalize`].
//!
//! Spatial vectors are `[linear; angular]`; a free flyer has q = [x y z, qx qy qz qw] and v = the base
//! twist in the base frame (Pinocchio LOCAL). See `docs/conventions.md`.
//!
//! A two-link planar arm: inverse dynamics, then forward dynamics inverts it.
//!
//! ```
//! use hafo_dynamics::*;
//! use nalgebra::{Matrix3, Vector3};
//!
//! # fn main() -> Result<(), Box<dyn std::error::Error>> {
//! // Two 1 kg links of 0.5 m hanging from the world, both hinges about y.
//! let link = Inertia::new(1.0, Vector3::new(0.0, 0.0, -0.25), Matrix3::from_diagonal_element(0.02));
//! let hinge = JointKind::Revolute { axis: Vector3::y() };
//! let mut b = ModelBuilder::new("arm");
//! let upper = b.add_joint(BodyId(0), "shoulder", hinge.clone(), SE3::identity(),
//!     JointLimits::unlimited(), JointDynamics::default(), "upper", link)?;
//! b.add_joint(upper, "elbow", hinge, SE3::from_translation(Vector3::new(0.0, 0.0, -0.5)),
//!     JointLimits::unlimited(), JointDynamics::default(), "lower", link)?;
//! let model = b.build()?;
//! let mut data = Data::new(&model);
//!
//! let (q, v, a) = ([0.3, -0.5], [1.0, 0.5], [0.2, -1.0]);
//! rnea(&model, &mut data, &q, &v, &a)?;              // τ = M a + C v + g  → data.tau
//! let tau = data.tau.clone();
//! aba(&model, &mut data, &q, &v, tau.as_slice())?;    // q̈ = M⁻¹ (τ - C v - g) → data.ddq
//! assert!((data.ddq[0] - a[0]).abs() < 1e-12 && (data.ddq[1] - a[1]).abs() < 1e-12);
//!
//! // Hanging straight down at rest, gravity needs no torque.
//! rnea(&model, &mut data, &[0.0, 0.0], &[0.0, 0.0], &[0.0, 0.0])?;
//! assert!(data.tau.amax() < 1e-12);
//! # Ok(())
//! # }
//! ```

#![warn(missing_docs)]

pub mod aba;
pub mod builder;
pub mod center_of_mass;
pub mod cholesky;
pub mod configuration;
pub mod crba;
pub mod data;
pub mod energy;
pub mod error;
mod fast_math;
pub mod forward_kinematics;
pub mod frames;
pub mod geometry;
pub mod ids;
pub mod jacobian;
pub mod joint;
mod joint_calc;
pub mod joint_spec;
pub mod minverse;
pub mod model;
pub mod rnea;
pub mod sim;
mod simd;
pub mod spatial;

pub use aba::{aba, aba_with_external_forces};
pub use builder::ModelBuilder;
pub use center_of_mass::{center_of_mass, jacobian_center_of_mass};
pub use cholesky::{ltdl_factor, ltdl_solve, ltdl_solve_in_place, mass_matrix_inverse};
pub use configuration::{
    difference, integrate, neutral, neutral_into, normalize, random_configuration,
};
pub use crba::crba;
pub use data::Data;
pub use energy::{kinetic_energy, potential_energy};
pub use error::{InputError, ModelError};
pub use forward_kinematics::{
    forward_kinematics, forward_kinematics_with_acceleration, forward_kinematics_with_velocity,
};
pub use frames::{
    body_point_acceleration, body_point_position, body_point_velocity, frame_acceleration,
    frame_classical_acceleration, frame_placement, frame_velocity, frames_forward_kinematics,
    update_frame_placements, ReferenceFrame,
};
pub use geometry::{CollisionGeometry, Geometry};
pub use ids::{BodyId, FrameId, JointId};
pub use jacobian::{
    compute_joint_jacobians, frame_jacobian, get_frame_jacobian, get_joint_jacobian,
};
pub use joint::{Axis, JointDynamics, JointKind, JointLimits};
pub use joint_spec::JointSpec;
pub use minverse::mass_matrix_inverse_from_q;
pub use model::{Body, Frame, FrameKind, FrameOrBody, Joint, JointType, Model};
pub use rnea::{generalized_gravity, nonlinear_effects, rnea, rnea_with_external_forces};
pub use spatial::{Force, Inertia, Motion, SE3};
