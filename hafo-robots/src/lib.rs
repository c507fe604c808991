//! # hafo-robots
//!
//! Robot descriptions for [`hafo_dynamics`]: a URDF loader (through urdf-rs) and two built-in humanoids,
//! the Unitree G1 29-DoF and the Unitree H1-2, each with the facts a controller needs (joint groups,
//! standing pose, PD gains, effort limits, named frames).
//!
//! ```
//! let g1 = hafo_robots::g1_29dof();
//! assert_eq!((g1.model.nq, g1.model.nv), (36, 35));
//! assert!((g1.model.total_mass() - 33.34114202).abs() < 1e-9);
//! // FALCON's action split: 15 lower-body joints, 14 upper-body joints.
//! assert_eq!(g1.group("lower").unwrap().joints.len(), 15);
//! assert_eq!(g1.group("upper").unwrap().joints.len(), 14);
//! let knee = g1.joint("left_knee_joint").unwrap();
//! assert_eq!(knee.default_position, 0.3);
//! assert_eq!(knee.effort_limit, 139.0);
//! let q = g1.default_configuration();
//! assert_eq!(q[2], 0.8);
//! assert!(g1.model.frame_id("left_rubber_hand").is_some());
//!
//! // The same robot from URDF text (here a two-link pendulum), fixed to the world.
//! let urdf = r#"<robot name="pendulum">
//!   <link name="base"/>
//!   <link name="arm">
//!     <inertial><origin xyz="0 0 -0.5"/><mass value="1"/>
//!       <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.001"/></inertial>
//!   </link>
//!   <joint name="hinge" type="revolute">
//!     <parent link="base"/><child link="arm"/><axis xyz="0 1 0"/>
//!     <limit lower="-1" upper="1" effort="10" velocity="5"/>
//!   </joint>
//! </robot>"#;
//! let model = hafo_robots::load_urdf_str(urdf, &hafo_robots::LoadOptions::fixed_base()).unwrap();
//! assert_eq!((model.nq, model.nv), (1, 1));
//! ```
//!
//! ## How a description becomes a model
//! URDF text or a built-in table → [`RobotDescription`] (plain data, numbers as written) →
//! [`RobotDescription::validate`] (finite numbers, masses, sizes, limits, axes; unique names, existing links,
//! one parent per link, a single root, no cycle) → [`RobotDescription::build_model`]:
//! * joints are added in document order, except that a joint whose parent link is not placed yet is deferred
//!   until it is (parents before children); the model's joint order is therefore the document order for
//!   well-ordered files — it may differ from Pinocchio's (which sorts children by name), so compare by name;
//! * inertias: mass at the `<inertial>` origin, rotational inertia rotated into the link frame (`R I Rᵀ`);
//! * fixed joints merge their child link's inertia into the moving parent body; a frame named after the joint
//!   and a frame named after the link are kept (Pinocchio's frame semantics); with a fixed base the root link
//!   merges into the world and gets only its link frame;
//! * axes are normalised; a zero axis is an error; continuous joints are unbounded angles (nq = 1);
//! * `<dynamics damping friction>` become the joint's damping and Coulomb friction;
//! * collision shapes (box, cylinder, sphere, capsule, mesh file name + scale) are named `<link>_<index>`
//!   and stored on the moving body they end on; sizes become half sizes.
//!
//! The built-in robots ([`g1_29dof`], [`h1_2`]) are tables of the robots' published figures in this crate's
//! own format; they go through the same [`RobotDescription::build_model`], and the tests check that they give
//! exactly the numbers of the URDF path and of Pinocchio ([`reference`]).
//!
//! ## MuJoCo export
//! [`mjcf::to_mjcf`] writes a simulation set-up (a `hafo_dynamics::sim::SimModel`: this crate's model, the
//! collision shapes the simulator uses, the ground, the step and contact settings, the default PD set-up) as a
//! MuJoCo MJCF document with the same bodies, inertias, joints, limits, collision primitives and contact
//! parameters, and one torque `motor` per joint (`docs/sim2sim.md`; `examples/export_mjcf.rs`).
//!
//! ```
//! use hafo_dynamics::sim::{Environment, SimConfig, SimModel};
//! let g1 = hafo_robots::g1_29dof();
//! let sim = SimModel::new(g1.model.clone(), Environment::flat_ground(1.0), SimConfig::default(), 1.0)
//!     .unwrap();
//! let xml = hafo_robots::mjcf::to_mjcf(&sim, &hafo_robots::mjcf::MjcfOptions::default()).unwrap();
//! assert!(xml.contains(r#"<freejoint name="root_joint"/>"#));
//! assert!(xml.contains(r#"<motor name="left_knee_joint" joint="left_knee_joint" ctrllimited="true" ctrlrange="-139 139"/>"#));
//! ```
//!
//! ## Limitations
//! * **Mimic joints are ignored**: a joint with `<mimic>` stays an independent degree of freedom (the tag is
//!   kept in [`MimicDescription`] for information). This is what Pinocchio's default parser does and what the
//!   reference files assume (the H1-2 hands have 12 mimic joints).
//! * **Transmissions are ignored** (`<transmission>` elements are not read); every moving joint is
//!   directly actuated with the effort limit of its `<limit>`.
//! * Joint types `floating`, `planar` and `spherical` are rejected with an error; a floating base is added
//!   by [`LoadOptions`] (free flyer) instead.
//! * Closed loops (a link with two parent joints) are rejected.
//! * Visual elements, materials, `<calibration>`, `<safety_controller>` and Gazebo/MuJoCo extensions are
//!   ignored; mesh files are named but not loaded.
//! * urdf-rs's URDF 1.0 defaults apply: an absent `<limit>` attribute reads as 0 (so a revolute joint without
//!   `effort` has an effort limit of 0).
//! * A truly unknown joint `type` string (not one of URDF's seven) is reported by urdf-rs as a parse error
//!   naming the value, not as [`RobotError::UnsupportedJointType`].

mod assemble;
mod description;
mod error;
mod g1;
mod h1_2;
pub mod mjcf;
pub mod reference;
mod spec;
mod table;
mod urdf;

pub use assemble::{collision_name, Base, LoadOptions};
pub use description::{
    CollisionDescription, InertialDescription, JointDescription, JointType, LimitDescription,
    LinkDescription, MimicDescription, Origin, RobotDescription, Shape, Topology,
};
pub use error::{LinkRole, RobotError};
pub use g1::{g1_29dof, g1_29dof_description, g1_29dof_with};
pub use h1_2::{h1_2, h1_2_description, h1_2_with};
pub use spec::{ActuatedJoint, GainSet, JointGroup, KeyFrames, NamedFrame, PdGains, RobotSpec};
pub use urdf::{load_urdf_file, load_urdf_str, parse_urdf_file, parse_urdf_str};
