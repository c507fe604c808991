//! The built-in Unitree G1 29-DoF (hardware revision 1.0): our table of its published figures and its
//! controller facts.
//!
//! The numbers (masses, centres of mass, inertias, joint placements, axes, limits, collision shapes) are the
//! robot's published figures as Unitree gives them for the 29-DoF rev 1.0 G1 (unitree_rl_gym, commit
//! 276801e); they are written here in this crate's own table format. A test builds the model from this table
//! and from the URDF and compares every number.
//!
//! Facts not in the URDF:
//! * groups: `lower` = the 12 leg joints then waist yaw, roll, pitch (15); `upper` = the 7 left then the 7 right
//!   arm joints (14) — FALCON's and HAFO's action split;
//! * default standing pose: hip_pitch -0.1, knee 0.3, ankle_pitch -0.2 (both legs), everything else 0; pelvis at
//!   0.8 m;
//! * RL gains (FALCON's G1 29-DoF set-up): hips 100 / 2.5, knees 200 / 5, ankle pitch 20 / 0.2, ankle roll
//!   20 / 0.1, waist 300 / 5, shoulder pitch 90 / 2, shoulder roll 60 / 1, shoulder yaw 20 / 0.4, elbow 60 / 1,
//!   wrists 4 / 0.2 (kp N m/rad / kd N m s/rad);
//! * MuJoCo-comparison gains: hips 100 / 2, knees 150 / 4, ankles 40 / 2, waist 100 / 2, shoulders and elbows
//!   40 / 2, wrists 20 / 1.

// The published figures are written as published (e.g. 0.5236 rad, 3.14 rad), not as exact constants.
#![allow(clippy::approx_constant)]

use crate::assemble::LoadOptions;
use crate::description::RobotDescription;
use crate::error::RobotError;
use crate::spec::{JointFacts, JointGroup, PdGains, RobotSpec};
use crate::table::ShapeRow::*;
use crate::table::*;

/// The URDF robot name.
const NAME: &str = "g1_29dof_rev_1_0";

/// Links in document order: name, mass (kg), centre of mass xyz (m) and rpy (rad) in the link frame,
/// rotational inertia at the centre of mass [ixx, ixy, ixz, iyy, iyz, izz] (kg m^2).
#[rustfmt::skip]
const LINKS: &[LinkRow] = &[
    link("pelvis", 3.813, [0.0, 0.0, -0.07605], Z3, [0.010549, 0.0, 2.1e-06, 0.0093089, 0.0, 0.0079184]),
    link("pelvis_contour_link", 0.001, Z3, Z3, [1e-07, 0.0, 0.0, 1e-07, 0.0, 1e-07]),
    link("left_hip_pitch_link", 1.35, [0.002741, 0.047791, -0.02606], Z3, [0.001811, 3.68e-05, -3.44e-05, 0.0014193, 0.000171, 0.0012812]),
    link("left_hip_roll_link", 1.52, [0.029812, -0.001045, -0.087934], Z3, [0.0023773, -3.8e-06, -0.0003908, 0.0024123, 1.84e-05, 0.0016595]),
    link("left_hip_yaw_link", 1.702, [-0.057709, -0.010981, -0.15078], Z3, [0.0057774, -0.0005411, -0.0023948, 0.0076124, -0.0007072, 0.003149]),
    link("left_knee_link", 1.932, [0.005457, 0.003964, -0.12074], Z3, [0.011329, 4.82e-05, -4.49e-05, 0.011277, -0.0007146, 0.0015168]),
    link("left_ankle_pitch_link", 0.074, [-0.007269, 0.0, 0.011137], Z3, [8.4e-06, 0.0, -2.9e-06, 1.89e-05, 0.0, 1.26e-05]),
    link("left_ankle_roll_link", 0.608, [0.026505, 0.0, -0.016425], Z3, [0.0002231, 2e-07, 8.91e-05, 0.0016161, -1e-07, 0.0016667]),
    link("right_hip_pitch_link", 1.35, [0.002741, -0.047791, -0.02606], Z3, [0.001811, -3.68e-05, -3.44e-05, 0.0014193, -0.000171, 0.0012812]),
    link("right_hip_roll_link", 1.52, [0.029812, 0.001045, -0.087934], Z3, [0.0023773, 3.8e-06, -0.0003908, 0.0024123, -1.84e-05, 0.0016595]),
    link("right_hip_yaw_link", 1.702, [-0.057709, 0.010981, -0.15078], Z3, [0.0057774, 0.0005411, -0.0023948, 0.0076124, 0.0007072, 0.003149]),
    link("right_knee_link", 1.932, [0.005457, -0.003964, -0.12074], Z3, [0.011329, -4.82e-05, 4.49e-05, 0.011277, 0.0007146, 0.0015168]),
    link("right_ankle_pitch_link", 0.074, [-0.007269, 0.0, 0.011137], Z3, [8.4e-06, 0.0, -2.9e-06, 1.89e-05, 0.0, 1.26e-05]),
    link("right_ankle_roll_link", 0.608, [0.026505, 0.0, -0.016425], Z3, [0.0002231, -2e-07, 8.91e-05, 0.0016161, 1e-07, 0.0016667]),
    link("waist_yaw_link", 0.214, [0.003494, 0.000233, 0.018034], Z3, [0.00010673, 2.703e-06, -7.631e-06, 0.00010422, -2.01e-07, 0.0001625]),
    link("waist_roll_link", 0.086, [0.0, 2.3e-05, 0.0], Z3, [7.079e-06, 0.0, 0.0, 6.339e-06, 0.0, 8.245e-06]),
    link("torso_link", 6.78, [0.000931, 0.000346, 0.15082], Z3, [0.05905, 3.3302e-05, -0.0017715, 0.047014, -2.2399e-05, 0.025652]),
    link("logo_link", 0.001, Z3, Z3, [1e-07, 0.0, 0.0, 1e-07, 0.0, 1e-07]),
    link("head_link", 1.036, [0.005267, 0.000299, 0.449869], Z3, [0.004085051, -2.543e-06, -6.9455e-05, 0.004185212, -3.726e-06, 0.001807911]),
    massless("imu_in_torso"),
    massless("imu_in_pelvis"),
    massless("d435_link"),
    massless("mid360_link"),
    link("left_shoulder_pitch_link", 0.718, [0.0, 0.035892, -0.011628], Z3, [0.0004291, -9.2e-06, 6.4e-06, 0.000453, 2.26e-05, 0.000423]),
    link("left_shoulder_roll_link", 0.643, [-0.000227, 0.00727, -0.063243], Z3, [0.0006177, -1e-06, 8.7e-06, 0.0006912, -5.3e-06, 0.0003894]),
    link("left_shoulder_yaw_link", 0.734, [0.010773, -0.002949, -0.072009], Z3, [0.0009988, 7.9e-06, 0.0001412, 0.0010605, -2.86e-05, 0.0004354]),
    link("left_elbow_link", 0.6, [0.064956, 0.004454, -0.010062], Z3, [0.0002891, 6.53e-05, 1.72e-05, 0.0004152, -5.6e-06, 0.0004197]),
    link("left_wrist_roll_link", 0.08544498, [0.01713944778, 0.00053759094, 4.8864e-07], Z3, [4.821544023e-05, -4.24511021e-06, 5.10599e-09, 3.722899093e-05, -1.23525e-09, 5.482106541e-05]),
    link("left_wrist_pitch_link", 0.48404956, [0.02299989837, -0.00111685314, -0.00111658096], Z3, [0.00016579646273, -1.231206746e-05, 1.231699194e-05, 0.0004295405741, 8.1417712e-07, 0.00042953697654]),
    link("left_wrist_yaw_link", 0.08457647, [0.02200381568, 0.00049485096, 0.00053861123], Z3, [4.929128828e-05, -4.5735494e-07, 4.45867591e-06, 5.973338134e-05, 4.3217198e-07, 3.928083826e-05]),
    link("left_rubber_hand", 0.17, [0.05361310808, -0.0029590524, 0.00215413091], Z3, [0.00010099485234748, 3.618590790516e-05, -7.4301518642e-07, 0.00028135871571621, 3.30189743286e-06, 0.00021894770413514]),
    link("right_shoulder_pitch_link", 0.718, [0.0, -0.035892, -0.011628], Z3, [0.0004291, 9.2e-06, 6.4e-06, 0.000453, -2.26e-05, 0.000423]),
    link("right_shoulder_roll_link", 0.643, [-0.000227, -0.00727, -0.063243], Z3, [0.0006177, 1e-06, 8.7e-06, 0.0006912, 5.3e-06, 0.0003894]),
    link("right_shoulder_yaw_link", 0.734, [0.010773, 0.002949, -0.072009], Z3, [0.0009988, -7.9e-06, 0.0001412, 0.0010605, 2.86e-05, 0.0004354]),
    link("right_elbow_link", 0.6, [0.064956, -0.004454, -0.010062], Z3, [0.0002891, -6.53e-05, 1.72e-05, 0.0004152, 5.6e-06, 0.0004197]),
    link("right_wrist_roll_link", 0.08544498, [0.01713944778, -0.00053759094, 4.8864e-07], Z3, [4.821544023e-05, 4.24511021e-06, 5.10599e-09, 3.722899093e-05, 1.23525e-09, 5.482106541e-05]),
    link("right_wrist_pitch_link", 0.48404956, [0.02299989837, 0.00111685314, -0.00111658096], Z3, [0.00016579646273, 1.231206746e-05, 1.231699194e-05, 0.0004295405741, -8.1417712e-07, 0.00042953697654]),
    link("right_wrist_yaw_link", 0.08457647, [0.02200381568, -0.00049485096, 0.00053861123], Z3, [4.929128828e-05, 4.5735494e-07, 4.45867591e-06, 5.973338134e-05, -4.3217198e-07, 3.928083826e-05]),
    link("right_rubber_hand", 0.17, [0.05361310808, 0.0029590524, 0.00215413091], Z3, [0.00010099485234748, -3.618590790516e-05, -7.4301518642e-07, 0.00028135871571621, -3.30189743286e-06, 0.00021894770413514]),
];

/// Joints in document order: name, parent link, child link, origin xyz / rpy, axis, [lower, upper, effort, velocity].
#[rustfmt::skip]
const JOINTS: &[JointRow] = &[
    fixed("pelvis_contour_joint", "pelvis", "pelvis_contour_link", Z3, Z3),
    revolute("left_hip_pitch_joint", "pelvis", "left_hip_pitch_link", [0.0, 0.064452, -0.1027], Z3, Y, [-2.5307, 2.8798, 88.0, 32.0]),
    revolute("left_hip_roll_joint", "left_hip_pitch_link", "left_hip_roll_link", [0.0, 0.052, -0.030465], [0.0, -0.1749, 0.0], X, [-0.5236, 2.9671, 139.0, 20.0]),
    revolute("left_hip_yaw_joint", "left_hip_roll_link", "left_hip_yaw_link", [0.025001, 0.0, -0.12412], Z3, Z, [-2.7576, 2.7576, 88.0, 32.0]),
    revolute("left_knee_joint", "left_hip_yaw_link", "left_knee_link", [-0.078273, 0.0021489, -0.17734], [0.0, 0.1749, 0.0], Y, [-0.087267, 2.8798, 139.0, 20.0]),
    revolute("left_ankle_pitch_joint", "left_knee_link", "left_ankle_pitch_link", [0.0, -9.4445e-05, -0.30001], Z3, Y, [-0.87267, 0.5236, 50.0, 37.0]),
    revolute("left_ankle_roll_joint", "left_ankle_pitch_link", "left_ankle_roll_link", [0.0, 0.0, -0.017558], Z3, X, [-0.2618, 0.2618, 50.0, 37.0]),
    revolute("right_hip_pitch_joint", "pelvis", "right_hip_pitch_link", [0.0, -0.064452, -0.1027], Z3, Y, [-2.5307, 2.8798, 88.0, 32.0]),
    revolute("right_hip_roll_joint", "right_hip_pitch_link", "right_hip_roll_link", [0.0, -0.052, -0.030465], [0.0, -0.1749, 0.0], X, [-2.9671, 0.5236, 139.0, 20.0]),
    revolute("right_hip_yaw_joint", "right_hip_roll_link", "right_hip_yaw_link", [0.025001, 0.0, -0.12412], Z3, Z, [-2.7576, 2.7576, 88.0, 32.0]),
    revolute("right_knee_joint", "right_hip_yaw_link", "right_knee_link", [-0.078273, -0.0021489, -0.17734], [0.0, 0.1749, 0.0], Y, [-0.087267, 2.8798, 139.0, 20.0]),
    revolute("right_ankle_pitch_joint", "right_knee_link", "right_ankle_pitch_link", [0.0, 9.4445e-05, -0.30001], Z3, Y, [-0.87267, 0.5236, 50.0, 37.0]),
    revolute("right_ankle_roll_joint", "right_ankle_pitch_link", "right_ankle_roll_link", [0.0, 0.0, -0.017558], Z3, X, [-0.2618, 0.2618, 50.0, 37.0]),
    revolute("waist_yaw_joint", "pelvis", "waist_yaw_link", Z3, Z3, Z, [-2.618, 2.618, 88.0, 32.0]),
    revolute("waist_roll_joint", "waist_yaw_link", "waist_roll_link", [-0.0039635, 0.0, 0.044], Z3, X, [-0.52, 0.52, 50.0, 37.0]),
    revolute("waist_pitch_joint", "waist_roll_link", "torso_link", Z3, Z3, Y, [-0.52, 0.52, 50.0, 37.0]),
    fixed("logo_joint", "torso_link", "logo_link", [0.0039635, 0.0, -0.044], Z3),
    fixed("head_joint", "torso_link", "head_link", [0.0039635, 0.0, -0.044], Z3),
    fixed("imu_in_torso_joint", "torso_link", "imu_in_torso", [-0.03959, -0.00224, 0.14792], Z3),
    fixed("imu_in_pelvis_joint", "pelvis", "imu_in_pelvis", [0.04525, 0.0, -0.08339], Z3),
    fixed("d435_joint", "torso_link", "d435_link", [0.0576235, 0.01753, 0.42987], [0.0, 0.8307767239493009, 0.0]),
    fixed("mid360_joint", "torso_link", "mid360_link", [0.0002835, 3e-05, 0.41618], [0.0, 0.04014257279586953, 0.0]),
    revolute("left_shoulder_pitch_joint", "torso_link", "left_shoulder_pitch_link", [0.0039563, 0.10022, 0.24778], [0.27931, 5.4949e-05, -0.00019159], Y, [-3.0892, 2.6704, 25.0, 37.0]),
    revolute("left_shoulder_roll_joint", "left_shoulder_pitch_link", "left_shoulder_roll_link", [0.0, 0.038, -0.013831], [-0.27925, 0.0, 0.0], X, [-1.5882, 2.2515, 25.0, 37.0]),
    revolute("left_shoulder_yaw_joint", "left_shoulder_roll_link", "left_shoulder_yaw_link", [0.0, 0.00624, -0.1032], Z3, Z, [-2.618, 2.618, 25.0, 37.0]),
    revolute("left_elbow_joint", "left_shoulder_yaw_link", "left_elbow_link", [0.015783, 0.0, -0.080518], Z3, Y, [-1.0472, 2.0944, 25.0, 37.0]),
    revolute("left_wrist_roll_joint", "left_elbow_link", "left_wrist_roll_link", [0.1, 0.00188791, -0.01], Z3, X, [-1.972222054, 1.972222054, 25.0, 37.0]),
    revolute("left_wrist_pitch_joint", "left_wrist_roll_link", "left_wrist_pitch_link", [0.038, 0.0, 0.0], Z3, Y, [-1.614429558, 1.614429558, 5.0, 22.0]),
    revolute("left_wrist_yaw_joint", "left_wrist_pitch_link", "left_wrist_yaw_link", [0.046, 0.0, 0.0], Z3, Z, [-1.614429558, 1.614429558, 5.0, 22.0]),
    fixed("left_hand_palm_joint", "left_wrist_yaw_link", "left_rubber_hand", [0.0415, 0.003, 0.0], Z3),
    revolute("right_shoulder_pitch_joint", "torso_link", "right_shoulder_pitch_link", [0.0039563, -0.10021, 0.24778], [-0.27931, 5.4949e-05, 0.00019159], Y, [-3.0892, 2.6704, 25.0, 37.0]),
    revolute("right_shoulder_roll_joint", "right_shoulder_pitch_link", "right_shoulder_roll_link", [0.0, -0.038, -0.013831], [0.27925, 0.0, 0.0], X, [-2.2515, 1.5882, 25.0, 37.0]),
    revolute("right_shoulder_yaw_joint", "right_shoulder_roll_link", "right_shoulder_yaw_link", [0.0, -0.00624, -0.1032], Z3, Z, [-2.618, 2.618, 25.0, 37.0]),
    revolute("right_elbow_joint", "right_shoulder_yaw_link", "right_elbow_link", [0.015783, 0.0, -0.080518], Z3, Y, [-1.0472, 2.0944, 25.0, 37.0]),
    revolute("right_wrist_roll_joint", "right_elbow_link", "right_wrist_roll_link", [0.1, -0.00188791, -0.01], Z3, X, [-1.972222054, 1.972222054, 25.0, 37.0]),
    revolute("right_wrist_pitch_joint", "right_wrist_roll_link", "right_wrist_pitch_link", [0.038, 0.0, 0.0], Z3, Y, [-1.614429558, 1.614429558, 5.0, 22.0]),
    revolute("right_wrist_yaw_joint", "right_wrist_pitch_link", "right_wrist_yaw_link", [0.046, 0.0, 0.0], Z3, Z, [-1.614429558, 1.614429558, 5.0, 22.0]),
    fixed("right_hand_palm_joint", "right_wrist_yaw_link", "right_rubber_hand", [0.0415, -0.003, 0.0], Z3),
];

/// Collision geometry in document order: link, origin xyz / rpy, shape.
#[rustfmt::skip]
const COLLISIONS: &[CollisionRow] = &[
    collision("pelvis_contour_link", Z3, Z3, Mesh("meshes/pelvis_contour_link.STL", [1.0, 1.0, 1.0])),
    collision("left_hip_pitch_link", Z3, Z3, Mesh("meshes/left_hip_pitch_link.STL", [1.0, 1.0, 1.0])),
    collision("left_hip_roll_link", Z3, Z3, Mesh("meshes/left_hip_roll_link.STL", [1.0, 1.0, 1.0])),
    collision("left_hip_yaw_link", Z3, Z3, Mesh("meshes/left_hip_yaw_link.STL", [1.0, 1.0, 1.0])),
    collision("left_knee_link", Z3, Z3, Mesh("meshes/left_knee_link.STL", [1.0, 1.0, 1.0])),
    collision("left_ankle_pitch_link", Z3, Z3, Mesh("meshes/left_ankle_pitch_link.STL", [1.0, 1.0, 1.0])),
    collision("left_ankle_roll_link", [-0.05, 0.025, -0.03], Z3, Sphere(0.005)),
    collision("left_ankle_roll_link", [-0.05, -0.025, -0.03], Z3, Sphere(0.005)),
    collision("left_ankle_roll_link", [0.12, 0.03, -0.03], Z3, Sphere(0.005)),
    collision("left_ankle_roll_link", [0.12, -0.03, -0.03], Z3, Sphere(0.005)),
    collision("right_hip_pitch_link", Z3, Z3, Mesh("meshes/right_hip_pitch_link.STL", [1.0, 1.0, 1.0])),
    collision("right_hip_roll_link", Z3, Z3, Mesh("meshes/right_hip_roll_link.STL", [1.0, 1.0, 1.0])),
    collision("right_hip_yaw_link", Z3, Z3, Mesh("meshes/right_hip_yaw_link.STL", [1.0, 1.0, 1.0])),
    collision("right_knee_link", Z3, Z3, Mesh("meshes/right_knee_link.STL", [1.0, 1.0, 1.0])),
    collision("right_ankle_pitch_link", Z3, Z3, Mesh("meshes/right_ankle_pitch_link.STL", [1.0, 1.0, 1.0])),
    collision("right_ankle_roll_link", [-0.05, 0.025, -0.03], Z3, Sphere(0.005)),
    collision("right_ankle_roll_link", [-0.05, -0.025, -0.03], Z3, Sphere(0.005)),
    collision("right_ankle_roll_link", [0.12, 0.03, -0.03], Z3, Sphere(0.005)),
    collision("right_ankle_roll_link", [0.12, -0.03, -0.03], Z3, Sphere(0.005)),
    collision("torso_link", Z3, Z3, Mesh("meshes/torso_link_rev_1_0.STL", [1.0, 1.0, 1.0])),
    collision("logo_link", Z3, Z3, Mesh("meshes/logo_link.STL", [1.0, 1.0, 1.0])),
    collision("head_link", Z3, Z3, Mesh("meshes/head_link.STL", [1.0, 1.0, 1.0])),
    collision("left_shoulder_pitch_link", [0.0, 0.04, -0.01], [0.0, 1.5707963267948966, 0.0], Cylinder(0.03, 0.05)),
    collision("left_shoulder_roll_link", [-0.004, 0.006, -0.053], Z3, Cylinder(0.03, 0.03)),
    collision("left_shoulder_yaw_link", Z3, Z3, Mesh("meshes/left_shoulder_yaw_link.STL", [1.0, 1.0, 1.0])),
    collision("left_elbow_link", Z3, Z3, Mesh("meshes/left_elbow_link.STL", [1.0, 1.0, 1.0])),
    collision("left_wrist_roll_link", Z3, Z3, Mesh("meshes/left_wrist_roll_link.STL", [1.0, 1.0, 1.0])),
    collision("left_wrist_pitch_link", Z3, Z3, Mesh("meshes/left_wrist_pitch_link.STL", [1.0, 1.0, 1.0])),
    collision("left_wrist_yaw_link", Z3, Z3, Mesh("meshes/left_wrist_yaw_link.STL", [1.0, 1.0, 1.0])),
    collision("right_shoulder_pitch_link", [0.0, -0.04, -0.01], [0.0, 1.5707963267948966, 0.0], Cylinder(0.03, 0.05)),
    collision("right_shoulder_roll_link", [-0.004, -0.006, -0.053], Z3, Cylinder(0.03, 0.03)),
    collision("right_shoulder_yaw_link", Z3, Z3, Mesh("meshes/right_shoulder_yaw_link.STL", [1.0, 1.0, 1.0])),
    collision("right_elbow_link", Z3, Z3, Mesh("meshes/right_elbow_link.STL", [1.0, 1.0, 1.0])),
    collision("right_wrist_roll_link", Z3, Z3, Mesh("meshes/right_wrist_roll_link.STL", [1.0, 1.0, 1.0])),
    collision("right_wrist_pitch_link", Z3, Z3, Mesh("meshes/right_wrist_pitch_link.STL", [1.0, 1.0, 1.0])),
    collision("right_wrist_yaw_link", Z3, Z3, Mesh("meshes/right_wrist_yaw_link.STL", [1.0, 1.0, 1.0])),
];

/// The G1's description (links, joints, collision shapes) from the table above.
pub fn g1_29dof_description() -> RobotDescription {
    description(NAME, LINKS, JOINTS, COLLISIONS)
}

/// The `lower` group: 12 leg joints, then waist yaw, roll, pitch.
const LOWER: [&str; 15] = [
    "left_hip_pitch_joint",
    "left_hip_roll_joint",
    "left_hip_yaw_joint",
    "left_knee_joint",
    "left_ankle_pitch_joint",
    "left_ankle_roll_joint",
    "right_hip_pitch_joint",
    "right_hip_roll_joint",
    "right_hip_yaw_joint",
    "right_knee_joint",
    "right_ankle_pitch_joint",
    "right_ankle_roll_joint",
    "waist_yaw_joint",
    "waist_roll_joint",
    "waist_pitch_joint",
];

/// The `upper` group: 7 left arm joints, then 7 right arm joints.
const UPPER: [&str; 14] = [
    "left_shoulder_pitch_joint",
    "left_shoulder_roll_joint",
    "left_shoulder_yaw_joint",
    "left_elbow_joint",
    "left_wrist_roll_joint",
    "left_wrist_pitch_joint",
    "left_wrist_yaw_joint",
    "right_shoulder_pitch_joint",
    "right_shoulder_roll_joint",
    "right_shoulder_yaw_joint",
    "right_elbow_joint",
    "right_wrist_roll_joint",
    "right_wrist_pitch_joint",
    "right_wrist_yaw_joint",
];

/// Default pose and gains of a G1 joint, by the part of its name after `left_`/`right_`.
fn facts(joint: &str) -> JointFacts {
    let part = joint
        .strip_prefix("left_")
        .or_else(|| joint.strip_prefix("right_"))
        .unwrap_or(joint);
    let default_position = match part {
        "hip_pitch_joint" => -0.1,
        "knee_joint" => 0.3,
        "ankle_pitch_joint" => -0.2,
        _ => 0.0,
    };
    // (RL kp, RL kd, comparison kp, comparison kd)
    let (kp, kd, ckp, ckd) = match part {
        "hip_pitch_joint" | "hip_roll_joint" | "hip_yaw_joint" => (100.0, 2.5, 100.0, 2.0),
        "knee_joint" => (200.0, 5.0, 150.0, 4.0),
        "ankle_pitch_joint" => (20.0, 0.2, 40.0, 2.0),
        "ankle_roll_joint" => (20.0, 0.1, 40.0, 2.0),
        "waist_yaw_joint" | "waist_roll_joint" | "waist_pitch_joint" => (300.0, 5.0, 100.0, 2.0),
        "shoulder_pitch_joint" => (90.0, 2.0, 40.0, 2.0),
        "shoulder_roll_joint" => (60.0, 1.0, 40.0, 2.0),
        "shoulder_yaw_joint" => (20.0, 0.4, 40.0, 2.0),
        "elbow_joint" => (60.0, 1.0, 40.0, 2.0),
        // The three wrist joints.
        _ => (4.0, 0.2, 20.0, 1.0),
    };
    JointFacts {
        default_position,
        rl: PdGains::new(kp, kd),
        comparison: PdGains::new(ckp, ckd),
    }
}

/// The G1 with the base of `options` (free flyer or fixed pelvis).
pub fn g1_29dof_with(options: &LoadOptions) -> Result<RobotSpec, RobotError> {
    RobotSpec::assemble(
        "g1_29dof",
        g1_29dof_description(),
        options,
        0.8,
        facts,
        vec![
            JointGroup {
                name: "lower".into(),
                joints: LOWER.iter().map(|s| s.to_string()).collect(),
            },
            JointGroup {
                name: "upper".into(),
                joints: UPPER.iter().map(|s| s.to_string()).collect(),
            },
        ],
        [
            "pelvis",
            "torso_link",
            "left_rubber_hand",
            "right_rubber_hand",
            "left_ankle_roll_link",
            "right_ankle_roll_link",
        ],
        ["left_ankle_roll_link", "right_ankle_roll_link"],
    )
}

/// The G1 29-DoF with a free-flyer base (nq 36, nv 35).
///
/// # Panics
/// Never: the built-in table is valid (the crate's tests build it).
pub fn g1_29dof() -> RobotSpec {
    g1_29dof_with(&LoadOptions::default()).expect("the built-in G1 table is a valid robot")
}
