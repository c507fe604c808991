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
//!   merges into the world and gets only its link frame (a URDF root named `world` is the usual case);
//! * axes are normalised; a zero axis is an error; continuous joints are unbounded angles (nq = 1; Pinocchio's
//!   (cos θ, sin θ) pair is converted by [`mod@reference`]);
//! * `<dynamics damping friction>` become the joint's damping and Coulomb friction;
//! * collision shapes (box, cylinder, sphere, capsule, mesh file name + scale) are named `<link>_<index>`
//!   and stored on the moving body they end on; sizes become half sizes.
//!
//! ## The load report: what is tolerated
//! Real URDF files have quirks that urdfdom and Pinocchio accept: a `<texture/>` without `filename`,
//! mirrored meshes (negative scales), Gazebo-style 1e-6 kg roots with zero inertia, CAD inertias with a
//! -3.5e-8 kg m² principal moment, `<transmission>` and `<gazebo>` blocks, incomplete `<inertial>`s. The
//! loader accepts them by documented rules and lists every one in a [`LoadReport`] of [`Tolerated`] entries,
//! returned beside the model by [`load_urdf_str_with_report`], [`load_urdf_file_with_report`],
//! [`parse_urdf_str_with_report`] and [`RobotDescription::build_model_with_report`] (the plain loaders apply
//! the same rules and drop the report). In short: elements the model does not use are skipped and counted;
//! unreadable collisions and flat meshes are dropped; negative mesh scales mirror; an inertia within
//! [`InertiaTolerance`] of a physical one is projected onto it (nearest PSD + triangle inequality, principal
//! axes kept); a singular moving body is regularised when near-massless (a 1 mm sphere of its mass) or
//! rod-like, refused when it is a massive point mass. The full table (quirk → behaviour → why) is
//! `docs/reliability.md`.
//!
//! ```
//! let urdf = r#"<robot name="arm">
//!   <material name="blue"><texture/></material>
//!   <link name="world"/>
//!   <joint name="world_joint" type="fixed"><parent link="world"/><child link="base"/></joint>
//!   <link name="base"><inertial><mass value="2"/>
//!     <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
//!   <joint name="spin" type="continuous"><parent link="base"/><child link="disc"/><axis xyz="0 0 1"/></joint>
//!   <link name="disc">
//!     <inertial><mass value="0.5"/>
//!       <inertia ixx="1e-3" ixy="0" ixz="0" iyy="1e-3" iyz="0" izz="-3.5e-8"/></inertial>
//!     <collision><geometry><mesh filename="package://arm/disc.stl" scale="-1 1 1"/></geometry></collision>
//!   </link>
//!   <transmission name="t"><type>SimpleTransmission</type></transmission>
//! </robot>"#;
//! let options = hafo_robots::LoadOptions::fixed_base();
//! let (model, report) = hafo_robots::load_urdf_str_with_report(urdf, &options).unwrap();
//! assert_eq!((model.nq, model.nv), (1, 1));
//! let kinds: Vec<&str> = report.iter().map(|t| t.kind()).collect();
//! assert_eq!(
//!     kinds,
//!     ["skipped_elements", "skipped_elements", "inertia_projected", "singular_inertia_regularised",
//!      "mirrored_mesh"]
//! );
//! assert!(report.changes_dynamics());
//! ```
//!
//! The built-in robots ([`g1_29dof`], [`h1_2`]) are tables of the robots' published figures in this crate's
//! own format; they go through the same [`RobotDescription::build_model`], and the tests check that they give
//! exactly the numbers of the URDF path and of Pinocchio ([`mod@reference`]).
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
//!   kept in [`MimicDescription`] for information, and reported as [`Tolerated::MimicIndependent`]). This is
//!   what Pinocchio's default parser does and what the reference files assume (the H1-2 hands have 12 mimic
//!   joints).
//! * **Transmissions are ignored** (`<transmission>` elements are not read); every moving joint is
//!   directly actuated with the effort limit of its `<limit>`.
//! * Joint types `floating`, `planar` and `spherical` are rejected with an error; a floating base is added
//!   by [`LoadOptions`] (free flyer) instead.
//! * A moving joint whose whole subtree is massless is rejected (`ModelError::MasslessSubtree`): its mass
//!   matrix would be singular (Pinocchio builds such a model, and its ABA returns NaN).
//! * Closed loops (a link with two parent joints) are rejected.
//! * Visual elements, materials, `<calibration>`, `<safety_controller>` and Gazebo/MuJoCo extensions are
//!   skipped (and counted in the [`LoadReport`]); mesh files are named but not loaded.
//! * urdf-rs's URDF 1.0 defaults apply: an absent `<limit>` attribute reads as 0 (so a revolute joint without
//!   `effort` has an effort limit of 0).
//! * A truly unknown joint `type` string (not one of URDF's seven) is reported by urdf-rs as a parse error
//!   naming the value, not as [`RobotError::UnsupportedJointType`].

#![warn(missing_docs)]

mod assemble;
mod description;
mod error;
mod g1;
mod h1_2;
mod inertia;
pub mod mjcf;
pub mod reference;
mod report;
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
pub use inertia::InertiaTolerance;
pub use report::{LoadReport, Tolerated};
pub use spec::{ActuatedJoint, GainSet, JointGroup, KeyFrames, NamedFrame, PdGains, RobotSpec};
pub use urdf::{
    load_urdf_file, load_urdf_file_with_report, load_urdf_str, load_urdf_str_with_report,
    parse_urdf_file, parse_urdf_file_with_report, parse_urdf_str, parse_urdf_str_with_report,
};
