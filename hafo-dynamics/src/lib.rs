//! hafo-dynamics: rigid-body dynamics for humanoids, with Pinocchio's conventions.
//!
//! A [`Model`] (built once with [`ModelBuilder`]) describes joints, bodies, frames and collision
//! geometry; a [`Data`] holds every buffer the algorithms use. Spatial vectors are `[linear; angular]`;
//! a free flyer has q = [x y z, qx qy qz qw] and v = [linear; angular] body twist (Pinocchio LOCAL).
//! See `docs/conventions.md`.

pub mod aba;
pub mod builder;
pub mod center_of_mass;
pub mod cholesky;
pub mod configuration;
pub mod crba;
pub mod data;
pub mod energy;
pub mod error;
pub mod forward_kinematics;
pub mod frames;
pub mod geometry;
pub mod ids;
pub mod jacobian;
pub mod joint;
mod joint_calc;
pub mod model;
pub mod rnea;
pub mod sim;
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
pub use model::{Body, Frame, FrameKind, FrameOrBody, Joint, JointType, Model};
pub use rnea::{generalized_gravity, nonlinear_effects, rnea, rnea_with_external_forces};
pub use spatial::{Force, Inertia, Motion, SE3};
