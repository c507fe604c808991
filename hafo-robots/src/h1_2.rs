//! The built-in Unitree H1-2 (URDF robot name `h1_5`, 51 DoF including two 12-joint hands): our table of its
//! published figures and its controller facts.
//!
//! The numbers are the robot's published figures as Unitree gives them (unitree_rl_gym, commit 276801e),
//! written in this crate's table format; a test compares the model built from this table with the one built
//! from the URDF. Mimic tags of the hand joints are recorded in the description but the model keeps every
//! hand joint independent (as Pinocchio's default parser and the reference files do).
//!
//! Facts not in the URDF (our choices where nothing is published):
//! * groups: `lower` = the 12 leg joints then `torso_joint` (13); `upper` = the 7 left then the 7 right arm
//!   joints (14); `hands` = the 12 left then the 12 right hand joints (24), in document order;
//! * default standing pose (unitree_rl_gym's H1-2 configurations): hip_pitch -0.16, knee 0.36, ankle_pitch -0.2,
//!   shoulder_pitch 0.4, elbow_pitch 0.3, everything else 0; pelvis at 1.05 m;
//! * RL gains (kp / kd) from unitree_rl_gym's H1-2 configuration: hips 200 / 5, knees 300 / 7.5, ankle pitch
//!   60 / 1, ankle roll 40 / 0.3, torso 600 / 15, shoulder pitch and roll 80 / 2, shoulder yaw 40 / 1,
//!   elbow pitch 60 / 1; OUR choice for the joints that configuration leaves out: elbow roll and wrists 20 / 1,
//!   hand joints 1 / 0.05;
//! * no MuJoCo comparison exists for the H1-2: the comparison gains equal the RL gains.

// The published figures are written as published (e.g. 0.5236 rad, 3.14 rad), not as exact constants.
#![allow(clippy::approx_constant)]

use crate::assemble::LoadOptions;
use crate::description::RobotDescription;
use crate::error::RobotError;
use crate::spec::{JointFacts, JointGroup, PdGains, RobotSpec};
use crate::table::ShapeRow::*;
use crate::table::*;

/// The URDF robot name.
const NAME: &str = "h1_5";

/// Links in document order: name, mass (kg), centre of mass xyz (m) and rpy (rad) in the link frame,
/// rotational inertia at the centre of mass [ixx, ixy, ixz, iyy, iyz, izz] (kg m^2).
#[rustfmt::skip]
const LINKS: &[LinkRow] = &[
    link("pelvis", 5.983, [-0.0004, 3.7e-05, -0.046864], Z3, [0.049168411, -1.9869e-05, -4.846e-05, 0.009025844, 3.431e-06, 0.053155891]),
    link("left_hip_yaw_link", 2.829, [0.0, -0.026197, 0.006647], Z3, [0.004553605, 5e-09, 8.17e-07, 0.00568873, -0.000345157, 0.003548907]),
    link("left_hip_pitch_link", 2.92, [-0.00781, -0.004724, -6.3e-05], Z3, [0.0055947, 0.000143308, -1.1847e-05, 0.003862581, -9.607e-06, 0.004450563]),
    link("left_hip_roll_link", 4.962, [0.004171, -0.008576, -0.194509], Z3, [0.046305869, -0.000322626, -0.001199703, 0.047955402, 0.000288147, 0.008914518]),
    link("left_knee_link", 3.839, [0.000179, 0.000121, -0.168936], Z3, [0.039002363, -7.2364e-05, -0.000794506, 0.039042376, -1.8663e-05, 0.005029829]),
    link("left_ankle_pitch_link", 0.102, [-0.000294, 0.0, -0.010794], Z3, [2.3944e-05, 0.0, 1.21e-07, 2.1837e-05, 0.0, 1.3414e-05]),
    link("left_ankle_roll_link", 0.747, [0.029589, 0.0, -0.015973], Z3, [0.00064883, 0.0, 0.00015838, 0.003435339, 0.0, 0.003583259]),
    link("right_hip_yaw_link", 2.829, [0.0, 0.026197, 0.006647], Z3, [0.004553605, -5e-09, 8.17e-07, 0.00568873, 0.000345157, 0.003548907]),
    link("right_hip_pitch_link", 2.92, [-0.00781, 0.004724, -6.3e-05], Z3, [0.0055947, -0.000143308, -1.1847e-05, 0.003862581, 9.607e-06, 0.004450563]),
    link("right_hip_roll_link", 4.962, [0.004171, 0.008576, -0.194509], Z3, [0.046305869, 0.000322626, -0.001199703, 0.047955402, -0.000288147, 0.008914518]),
    link("right_knee_link", 3.839, [0.000179, -0.000121, -0.168936], Z3, [0.039002363, 7.2364e-05, -0.000794506, 0.039042376, 1.8663e-05, 0.005029829]),
    link("right_ankle_pitch_link", 0.102, [-0.000294, 0.0, -0.010794], Z3, [2.3944e-05, 0.0, 1.21e-07, 2.1837e-05, 0.0, 1.3414e-05]),
    link("right_ankle_roll_link", 0.747, [0.029589, 0.0, -0.015973], Z3, [0.00064883, 0.0, 0.00015838, 0.003435339, 0.0, 0.003583259]),
    link("torso_link", 17.789, [0.000489, 0.002797, 0.20484], Z3, [0.4873, -0.00053763, 0.0020276, 0.40963, -0.00074582, 0.12785]),
    link("left_shoulder_pitch_link", 1.327, [0.003053, 0.06042, -0.0059], Z3, [0.00058661, -2.0157e-05, 2.985e-06, 0.0003989, 2.238e-05, 0.00052936]),
    link("left_shoulder_roll_link", 1.393, [-0.030932, -1e-06, -0.10609], Z3, [0.0018408, 3.98e-07, -0.00048324, 0.001934638, 1.61e-07, 0.000617733]),
    link("left_shoulder_yaw_link", 1.505, [0.004583, 0.001128, -0.001128], Z3, [0.004199, -1.7786e-05, 0.00018372, 0.0043139, 9.278e-05, 0.00065755]),
    link("left_elbow_pitch_link", 0.691, [0.077092, -0.028751, -0.009714], Z3, [0.000318491, 0.000224554, 6.62076e-05, 0.000861224, -2.3329e-05, 0.000897899]),
    link("left_elbow_roll_link", 0.683, [0.035281, -0.00232, 0.000337], Z3, [0.000313275, 1.6521e-05, -2.501e-06, 0.000310412, 5.435e-06, 0.000345998]),
    link("left_wrist_pitch_link", 0.484, [0.020395, 3.6e-05, -0.002973], Z3, [7.1364e-05, 3.08e-07, 1.485e-06, 6.9915e-05, -8.8e-08, 7.0702e-05]),
    link("left_wrist_yaw_link", 0.124, [0.027967, 9.6e-05, 0.000739], Z3, [0.0001373, -1.71e-07, 2.942e-06, 0.000169998, -2.5e-08, 8.4808e-05]),
    link("right_shoulder_pitch_link", 1.327, [0.003053, -0.06042, -0.0059], Z3, [0.00058661, 2.0157e-05, 2.985e-06, 0.0003989, -2.238e-05, 0.00052936]),
    link("right_shoulder_roll_link", 1.393, [-0.030932, 1e-06, -0.10609], Z3, [0.0018408, -3.98e-07, -0.00048324, 0.001934638, -1.61e-07, 0.000617733]),
    link("right_shoulder_yaw_link", 1.505, [0.004583, -0.001128, -0.001128], Z3, [0.004199, 1.7786e-05, 0.00018372, 0.0043139, -9.278e-05, 0.00065755]),
    link("right_elbow_pitch_link", 0.691, [0.077092, 0.028751, -0.009714], Z3, [0.000318491, -0.000224554, 6.62076e-05, 0.000861224, 2.3329e-05, 0.000897899]),
    link("right_elbow_roll_link", 0.683, [0.035281, -0.00232, 0.000337], Z3, [0.000313275, 1.6521e-05, -2.501e-06, 0.000310412, 5.435e-06, 0.000345998]),
    link("right_wrist_pitch_link", 0.484, [0.020395, 3.6e-05, -0.002973], Z3, [7.1364e-05, 3.08e-07, 1.485e-06, 6.9915e-05, -8.8e-08, 7.0702e-05]),
    link("right_wrist_yaw_link", 0.124, [0.027967, -9.6e-05, 0.000739], Z3, [0.0001373, 1.71e-07, 2.942e-06, 0.000169998, 2.5e-08, 8.4808e-05]),
    massless("logo_link"),
    massless("imu_link"),
    link("L_hand_base_link", 0.14143, [-0.002551, -0.066047, -0.0019357], Z3, [0.0001234, 2.1995e-06, -1.7694e-06, 8.3835e-05, 1.5968e-06, 7.7231e-05]),
    link("L_thumb_proximal_base", 0.0018869, [0.0048817, 0.00038782, -0.00722], Z3, [5.5158e-08, -1.1803e-08, -4.6743e-09, 8.2164e-08, -1.3521e-09, 6.7434e-08]),
    link("L_thumb_proximal", 0.0066101, [0.021936, -0.01279, -0.0080386], Z3, [1.5693e-06, 7.8339e-07, 8.5959e-10, 1.7356e-06, 1.0378e-09, 2.787e-06]),
    link("L_thumb_intermediate", 0.0037844, [0.0095531, 0.0016282, -0.0072002], Z3, [3.6981e-07, 9.8603e-08, -2.8173e-12, 3.2395e-07, -2.8028e-12, 4.6532e-07]),
    link("L_thumb_distal", 0.003344, [0.0092888, -0.004953, -0.0060033], Z3, [1.3632e-07, 5.6787e-08, -9.1939e-11, 1.4052e-07, 1.2145e-10, 2.0026e-07]),
    link("L_index_proximal", 0.0042405, [0.0012971, -0.011934, -0.0059998], Z3, [6.6215e-07, 1.8442e-08, 1.3746e-12, 2.1167e-07, -1.4773e-11, 6.9402e-07]),
    link("L_index_intermediate", 0.0045682, [0.0021753, -0.019567, -0.005], Z3, [7.6284e-07, -8.063e-08, 3.6797e-13, 9.4308e-08, 1.5743e-13, 7.8176e-07]),
    link("L_middle_proximal", 0.0042405, [0.0012971, -0.011934, -0.0059999], Z3, [6.6215e-07, 1.8442e-08, 1.2299e-12, 2.1167e-07, -1.4484e-11, 6.9402e-07]),
    link("L_middle_intermediate", 0.0050397, [0.001921, -0.020796, -0.0049999], Z3, [9.5823e-07, -1.1425e-07, -2.4186e-12, 1.0646e-07, 3.6974e-12, 9.8385e-07]),
    link("L_ring_proximal", 0.0042405, [0.0012971, -0.011934, -0.0059999], Z3, [6.6215e-07, 1.8442e-08, 9.6052e-13, 2.1167e-07, -1.4124e-11, 6.9402e-07]),
    link("L_ring_intermediate", 0.0045682, [0.0021753, -0.019567, -0.005], Z3, [7.6285e-07, -8.0631e-08, 3.3472e-14, 9.4308e-08, -4.4773e-13, 7.8176e-07]),
    link("L_pinky_proximal", 0.0042405, [0.0012971, -0.011934, -0.0059999], Z3, [6.6215e-07, 1.8442e-08, 1.0279e-12, 2.1167e-07, -1.4277e-11, 6.9402e-07]),
    link("L_pinky_intermediate", 0.0036036, [0.0024788, -0.016208, -0.0050001], Z3, [4.3923e-07, -4.1355e-08, 1.2263e-12, 7.0315e-08, 3.1311e-12, 4.4881e-07]),
    link("R_hand_base_link", 0.14143, [-0.0025264, -0.066047, 0.0019598], Z3, [0.00012281, 2.1711e-06, 1.7709e-06, 8.3832e-05, -1.6551e-06, 7.6663e-05]),
    link("R_thumb_proximal_base", 0.0018869, [-0.0048064, 0.0009382, -0.00757], Z3, [5.816e-08, 1.4539e-08, 4.491e-09, 7.9161e-08, -1.8727e-09, 6.7433e-08]),
    link("R_thumb_proximal", 0.0066075, [0.021932, 0.012785, -0.0080386], Z3, [1.5686e-06, -7.8296e-07, 8.9143e-10, 1.7353e-06, -1.0191e-09, 2.786e-06]),
    link("R_thumb_intermediate", 0.0037847, [0.0095544, -0.0016282, -0.0071997], Z3, [3.6981e-07, -9.8581e-08, -4.7469e-12, 3.2394e-07, 1.0939e-12, 4.6531e-07]),
    link("R_thumb_distal", 0.0033441, [0.0092888, 0.0049529, -0.0060033], Z3, [1.3632e-07, -5.6788e-08, -9.2764e-11, 1.4052e-07, -1.2283e-10, 2.0026e-07]),
    link("R_index_proximal", 0.0042403, [0.0012259, 0.011942, -0.0060001], Z3, [6.6232e-07, -1.5775e-08, 1.8515e-12, 2.1146e-07, -5.0828e-12, 6.9398e-07]),
    link("R_index_intermediate", 0.0045683, [0.0019697, 0.019589, -0.005], Z3, [7.6111e-07, 8.7637e-08, -3.7751e-13, 9.6076e-08, 9.9444e-13, 7.8179e-07]),
    link("R_middle_proximal", 0.0042403, [0.001297, 0.011934, -0.0060001], Z3, [6.6211e-07, -1.8461e-08, 1.8002e-12, 2.1167e-07, -6.6808e-12, 6.9397e-07]),
    link("R_middle_intermediate", 0.0050396, [0.001921, 0.020796, -0.005], Z3, [9.5822e-07, 1.1425e-07, -2.4791e-12, 1.0646e-07, 5.9173e-12, 9.8384e-07]),
    link("R_ring_proximal", 0.0042403, [0.001297, 0.011934, -0.0060002], Z3, [6.6211e-07, -1.8461e-08, 1.5793e-12, 2.1167e-07, -6.6868e-12, 6.9397e-07]),
    link("R_ring_intermediate", 0.0045683, [0.0021753, 0.019567, -0.005], Z3, [7.6286e-07, 8.0635e-08, -6.1562e-13, 9.431e-08, 5.8619e-13, 7.8177e-07]),
    link("R_pinky_proximal", 0.0042403, [0.001297, 0.011934, -0.0060001], Z3, [6.6211e-07, -1.8461e-08, 1.6907e-12, 2.1167e-07, -6.9334e-12, 6.9397e-07]),
    link("R_pinky_intermediate", 0.0035996, [0.0024748, 0.016203, -0.0050031], Z3, [4.3913e-07, 4.1418e-08, 3.7168e-11, 7.0247e-08, 5.8613e-11, 4.4867e-07]),
];

/// Joints in document order: name, parent link, child link, origin xyz / rpy, axis, [lower, upper, effort, velocity].
#[rustfmt::skip]
const JOINTS: &[JointRow] = &[
    revolute("left_hip_yaw_joint", "pelvis", "left_hip_yaw_link", [0.0, 0.0875, -0.1632], Z3, Z, [-0.43, 0.43, 200.0, 23.0]),
    revolute("left_hip_pitch_joint", "left_hip_yaw_link", "left_hip_pitch_link", [0.0, 0.0755, 0.0], Z3, Y, [-3.14, 2.5, 200.0, 23.0]),
    revolute("left_hip_roll_joint", "left_hip_pitch_link", "left_hip_roll_link", Z3, Z3, X, [-0.43, 3.14, 200.0, 23.0]),
    revolute("left_knee_joint", "left_hip_roll_link", "left_knee_link", [0.0, 0.0, -0.4], Z3, Y, [-0.26, 2.05, 300.0, 14.0]),
    revolute("left_ankle_pitch_joint", "left_knee_link", "left_ankle_pitch_link", [0.0, 0.0, -0.4], Z3, Y, [-0.897334, 0.523598, 60.0, 9.0]),
    revolute("left_ankle_roll_joint", "left_ankle_pitch_link", "left_ankle_roll_link", [0.0, 0.0, -0.02], Z3, X, [-0.261799, 0.261799, 40.0, 9.0]),
    revolute("right_hip_yaw_joint", "pelvis", "right_hip_yaw_link", [0.0, -0.0875, -0.1632], Z3, Z, [-0.43, 0.43, 200.0, 23.0]),
    revolute("right_hip_pitch_joint", "right_hip_yaw_link", "right_hip_pitch_link", [0.0, -0.0755, 0.0], Z3, Y, [-3.14, 2.5, 200.0, 23.0]),
    revolute("right_hip_roll_joint", "right_hip_pitch_link", "right_hip_roll_link", Z3, Z3, X, [-3.14, 0.43, 200.0, 23.0]),
    revolute("right_knee_joint", "right_hip_roll_link", "right_knee_link", [0.0, 0.0, -0.4], Z3, Y, [-0.26, 2.05, 300.0, 14.0]),
    revolute("right_ankle_pitch_joint", "right_knee_link", "right_ankle_pitch_link", [0.0, 0.0, -0.4], Z3, Y, [-0.897334, 0.523598, 60.0, 9.0]),
    revolute("right_ankle_roll_joint", "right_ankle_pitch_link", "right_ankle_roll_link", [0.0, 0.0, -0.02], Z3, X, [-0.261799, 0.261799, 40.0, 9.0]),
    revolute("torso_joint", "pelvis", "torso_link", Z3, Z3, Z, [-2.35, 2.35, 200.0, 23.0]),
    revolute("left_shoulder_pitch_joint", "torso_link", "left_shoulder_pitch_link", [0.0, 0.14806, 0.42333], [0.2618, 0.0, 0.0], Y, [-3.14, 1.57, 40.0, 9.0]),
    revolute("left_shoulder_roll_joint", "left_shoulder_pitch_link", "left_shoulder_roll_link", [0.0342, 0.061999, -0.0060011], [-0.2618, 0.0, 0.0], X, [-0.38, 3.4, 40.0, 9.0]),
    revolute("left_shoulder_yaw_joint", "left_shoulder_roll_link", "left_shoulder_yaw_link", [-0.0342, 0.0, -0.1456], Z3, Z, [-2.66, 3.01, 18.0, 20.0]),
    revolute("left_elbow_pitch_joint", "left_shoulder_yaw_link", "left_elbow_pitch_link", [0.006, 0.0329, -0.182], Z3, Y, [-0.95, 3.18, 18.0, 20.0]),
    revolute("left_elbow_roll_joint", "left_elbow_pitch_link", "left_elbow_roll_link", [0.121, -0.0329, -0.011], Z3, X, [-3.01, 2.75, 19.0, 31.4]),
    revolute("left_wrist_pitch_joint", "left_elbow_roll_link", "left_wrist_pitch_link", [0.085, 0.0, 0.0], Z3, Y, [-0.47, 0.47, 19.0, 31.4]),
    revolute("left_wrist_yaw_joint", "left_wrist_pitch_link", "left_wrist_yaw_link", [0.02, 0.0, 0.0], Z3, Z, [-1.27, 1.27, 19.0, 31.4]),
    revolute("right_shoulder_pitch_joint", "torso_link", "right_shoulder_pitch_link", [0.0, -0.14806, 0.42333], [-0.2618, 0.0, 0.0], Y, [-3.14, 1.57, 40.0, 9.0]),
    revolute("right_shoulder_roll_joint", "right_shoulder_pitch_link", "right_shoulder_roll_link", [0.0342, -0.061999, -0.0060011], [0.2618, 0.0, 0.0], X, [-3.4, 0.38, 40.0, 9.0]),
    revolute("right_shoulder_yaw_joint", "right_shoulder_roll_link", "right_shoulder_yaw_link", [-0.0342, 0.0, -0.1456], Z3, Z, [-3.01, 2.66, 18.0, 20.0]),
    revolute("right_elbow_pitch_joint", "right_shoulder_yaw_link", "right_elbow_pitch_link", [0.006, -0.0329, -0.182], Z3, Y, [-0.95, 3.18, 18.0, 20.0]),
    revolute("right_elbow_roll_joint", "right_elbow_pitch_link", "right_elbow_roll_link", [0.121, 0.0329, -0.011], Z3, X, [-2.75, 3.01, 19.0, 31.4]),
    revolute("right_wrist_pitch_joint", "right_elbow_roll_link", "right_wrist_pitch_link", [0.085, 0.0, 0.0], Z3, Y, [-0.47, 0.47, 19.0, 31.4]),
    revolute("right_wrist_yaw_joint", "right_wrist_pitch_link", "right_wrist_yaw_link", [0.02, 0.0, 0.0], Z3, Z, [-1.27, 1.27, 19.0, 31.4]),
    fixed("logo_joint", "torso_link", "logo_link", Z3, Z3),
    fixed("imu_joint", "torso_link", "imu_link", [-0.04233868314, 0.00166, 0.152067], Z3),
    fixed("L_base_link_joint", "left_wrist_yaw_link", "L_hand_base_link", [0.054, 0.0, 0.0], [0.0, 0.0, 1.5707963267948966]),
    revolute("L_thumb_proximal_yaw_joint", "L_hand_base_link", "L_thumb_proximal_base", [-0.01696, -0.0691, 0.02045], [1.5708, -1.5708, 0.0], Z, [-0.1, 1.3, 1.0, 0.5]),
    revolute("L_thumb_proximal_pitch_joint", "L_thumb_proximal_base", "L_thumb_proximal", [0.0099867, 0.0098242, -0.0089], [-1.5708, 0.0, 0.16939], NEG_Z, [-0.1, 0.6, 1.0, 0.5]),
    revolute("L_thumb_intermediate_joint", "L_thumb_proximal", "L_thumb_intermediate", [0.04407, -0.034553, -0.0008], Z3, NEG_Z, [0.0, 0.8, 1.0, 0.5])
        .mimic("L_thumb_proximal_pitch_joint", 1.6, 0.0),
    revolute("L_thumb_distal_joint", "L_thumb_intermediate", "L_thumb_distal", [0.020248, -0.010156, -0.0012], Z3, NEG_Z, [0.0, 1.2, 1.0, 0.5])
        .mimic("L_thumb_proximal_pitch_joint", 2.4, 0.0),
    revolute("L_index_proximal_joint", "L_hand_base_link", "L_index_proximal", [0.00028533, -0.13653, 0.032268], [-0.034907, 0.0, 0.0], NEG_Z, [0.0, 1.7, 1.0, 0.5]),
    revolute("L_index_intermediate_joint", "L_index_proximal", "L_index_intermediate", [-0.0024229, -0.032041, -0.001], Z3, NEG_Z, [0.0, 1.7, 1.0, 0.5])
        .mimic("L_index_proximal_joint", 1.0, 0.0),
    revolute("L_middle_proximal_joint", "L_hand_base_link", "L_middle_proximal", [0.00028533, -0.1371, 0.01295], Z3, NEG_Z, [0.0, 1.7, 1.0, 0.5]),
    revolute("L_middle_intermediate_joint", "L_middle_proximal", "L_middle_intermediate", [-0.0024229, -0.032041, -0.001], Z3, NEG_Z, [0.0, 1.7, 1.0, 0.5])
        .mimic("L_middle_proximal_joint", 1.0, 0.0),
    revolute("L_ring_proximal_joint", "L_hand_base_link", "L_ring_proximal", [0.00028533, -0.13691, -0.0062872], [0.05236, 0.0, 0.0], NEG_Z, [0.0, 1.7, 1.0, 0.5]),
    revolute("L_ring_intermediate_joint", "L_ring_proximal", "L_ring_intermediate", [-0.0024229, -0.032041, -0.001], Z3, NEG_Z, [0.0, 1.7, 1.0, 0.5])
        .mimic("L_ring_proximal_joint", 1.0, 0.0),
    revolute("L_pinky_proximal_joint", "L_hand_base_link", "L_pinky_proximal", [0.00028533, -0.13571, -0.025488], [0.10472, 0.0, 0.0], NEG_Z, [0.0, 1.7, 1.0, 0.5]),
    revolute("L_pinky_intermediate_joint", "L_pinky_proximal", "L_pinky_intermediate", [-0.0024229, -0.032041, -0.001], Z3, NEG_Z, [0.0, 1.7, 1.0, 0.5])
        .mimic("L_pinky_proximal_joint", 1.0, 0.0),
    fixed("R_base_link_joint", "right_wrist_yaw_link", "R_hand_base_link", [0.054, 0.0, 0.0], [3.141592653589793, 0.0, -1.5707963267948966]),
    revolute("R_thumb_proximal_yaw_joint", "R_hand_base_link", "R_thumb_proximal_base", [-0.01696, -0.0691, -0.02045], [1.5708, -1.5708, 0.0], NEG_Z, [-0.1, 1.3, 1.0, 0.5]),
    revolute("R_thumb_proximal_pitch_joint", "R_thumb_proximal_base", "R_thumb_proximal", [-0.0088099, 0.010892, -0.00925], [1.5708, 0.0, 2.8587], Z, [-0.1, 0.6, 1.0, 0.5]),
    revolute("R_thumb_intermediate_joint", "R_thumb_proximal", "R_thumb_intermediate", [0.04407, 0.034553, -0.0008], Z3, Z, [0.0, 0.8, 1.0, 0.5])
        .mimic("R_thumb_proximal_pitch_joint", 1.6, 0.0),
    revolute("R_thumb_distal_joint", "R_thumb_intermediate", "R_thumb_distal", [0.020248, 0.010156, -0.0012], Z3, Z, [0.0, 1.2, 1.0, 0.5])
        .mimic("R_thumb_proximal_pitch_joint", 2.4, 0.0),
    revolute("R_index_proximal_joint", "R_hand_base_link", "R_index_proximal", [0.00028533, -0.13653, -0.032268], [-3.1067, 0.0, 0.0], Z, [0.0, 1.7, 1.0, 0.5]),
    revolute("R_index_intermediate_joint", "R_index_proximal", "R_index_intermediate", [-0.0026138, 0.032026, -0.001], Z3, Z, [0.0, 1.7, 1.0, 0.5])
        .mimic("R_index_proximal_joint", 1.0, 0.0),
    revolute("R_middle_proximal_joint", "R_hand_base_link", "R_middle_proximal", [0.00028533, -0.1371, -0.01295], [-3.1416, 0.0, 0.0], Z, [0.0, 1.7, 1.0, 0.5]),
    revolute("R_middle_intermediate_joint", "R_middle_proximal", "R_middle_intermediate", [-0.0024229, 0.032041, -0.001], Z3, Z, [0.0, 1.7, 1.0, 0.5])
        .mimic("R_middle_proximal_joint", 1.0, 0.0),
    revolute("R_ring_proximal_joint", "R_hand_base_link", "R_ring_proximal", [0.00028533, -0.13691, 0.0062872], [3.0892, 0.0, 0.0], Z, [0.0, 1.7, 1.0, 0.5]),
    revolute("R_ring_intermediate_joint", "R_ring_proximal", "R_ring_intermediate", [-0.0024229, 0.032041, -0.001], Z3, Z, [0.0, 1.7, 1.0, 0.5])
        .mimic("R_ring_proximal_joint", 1.0, 0.0),
    revolute("R_pinky_proximal_joint", "R_hand_base_link", "R_pinky_proximal", [0.00028533, -0.13571, 0.025488], [3.0369, 0.0, 0.0], Z, [0.0, 1.7, 1.0, 0.5]),
    revolute("R_pinky_intermediate_joint", "R_pinky_proximal", "R_pinky_intermediate", [-0.0024229, 0.032041, -0.001], Z3, Z, [0.0, 1.7, 1.0, 0.5])
        .mimic("R_pinky_proximal_joint", 1.0, 0.0),
];

/// Collision geometry in document order: link, origin xyz / rpy, shape.
#[rustfmt::skip]
const COLLISIONS: &[CollisionRow] = &[
    collision("pelvis", Z3, Z3, Sphere(0.05)),
    collision("left_hip_yaw_link", [0.02, 0.0, 0.0], [0.0, 1.5707963267948966, 0.0], Cylinder(0.01, 0.02)),
    collision("left_hip_pitch_link", [0.0, 0.0, -0.2], Z3, Cylinder(0.02, 0.2)),
    collision("left_hip_roll_link", [0.0, 0.06, 0.0], [1.5707963267948966, 0.0, 0.0], Cylinder(0.02, 0.01)),
    collision("left_knee_link", [0.0, 0.0, -0.2], Z3, Cylinder(0.02, 0.2)),
    collision("left_ankle_pitch_link", Z3, Z3, Mesh("meshes/left_ankle_pitch_link.STL", [1.0, 1.0, 1.0])),
    collision("left_ankle_roll_link", Z3, Z3, Mesh("meshes/left_ankle_roll_link.STL", [1.0, 1.0, 1.0])),
    collision("right_hip_yaw_link", [0.02, 0.0, 0.0], [0.0, 1.5707963267948966, 0.0], Cylinder(0.01, 0.02)),
    collision("right_hip_pitch_link", [0.0, 0.0, -0.2], Z3, Cylinder(0.02, 0.2)),
    collision("right_hip_roll_link", [0.0, -0.06, 0.0], [1.5707963267948966, 0.0, 0.0], Cylinder(0.02, 0.01)),
    collision("right_knee_link", [0.0, 0.0, -0.2], Z3, Cylinder(0.02, 0.2)),
    collision("right_ankle_pitch_link", Z3, Z3, Mesh("meshes/right_ankle_pitch_link.STL", [1.0, 1.0, 1.0])),
    collision("right_ankle_roll_link", Z3, Z3, Mesh("meshes/right_ankle_roll_link.STL", [1.0, 1.0, 1.0])),
    collision("torso_link", [0.0, 0.0, 0.15], Z3, Box([0.08, 0.16, 0.1])),
    collision("left_shoulder_pitch_link", Z3, Z3, Mesh("meshes/left_shoulder_pitch_link.STL", [1.0, 1.0, 1.0])),
    collision("left_shoulder_roll_link", Z3, Z3, Mesh("meshes/left_shoulder_roll_link.STL", [1.0, 1.0, 1.0])),
    collision("left_shoulder_yaw_link", Z3, Z3, Mesh("meshes/left_shoulder_yaw_link.STL", [1.0, 1.0, 1.0])),
    collision("left_elbow_pitch_link", Z3, Z3, Mesh("meshes/left_elbow_pitch_link.STL", [1.0, 1.0, 1.0])),
    collision("left_elbow_roll_link", Z3, Z3, Mesh("meshes/left_elbow_roll_link.STL", [1.0, 1.0, 1.0])),
    collision("left_wrist_pitch_link", Z3, Z3, Mesh("meshes/left_wrist_pitch_link.STL", [1.0, 1.0, 1.0])),
    collision("right_shoulder_pitch_link", Z3, Z3, Mesh("meshes/right_shoulder_pitch_link.STL", [1.0, 1.0, 1.0])),
    collision("right_shoulder_roll_link", Z3, Z3, Mesh("meshes/right_shoulder_roll_link.STL", [1.0, 1.0, 1.0])),
    collision("right_shoulder_yaw_link", Z3, Z3, Mesh("meshes/right_shoulder_yaw_link.STL", [1.0, 1.0, 1.0])),
    collision("right_elbow_pitch_link", Z3, Z3, Mesh("meshes/right_elbow_pitch_link.STL", [1.0, 1.0, 1.0])),
    collision("right_elbow_roll_link", Z3, Z3, Mesh("meshes/right_elbow_roll_link.STL", [1.0, 1.0, 1.0])),
    collision("right_wrist_pitch_link", Z3, Z3, Mesh("meshes/right_wrist_pitch_link.STL", [1.0, 1.0, 1.0])),
    collision("L_hand_base_link", Z3, Z3, Mesh("meshes/L_hand_base_link.STL", [1.0, 1.0, 1.0])),
    collision("L_thumb_proximal_base", Z3, Z3, Mesh("meshes/link11_L.STL", [1.0, 1.0, 1.0])),
    collision("L_thumb_proximal", Z3, Z3, Mesh("meshes/link12_L.STL", [1.0, 1.0, 1.0])),
    collision("L_thumb_intermediate", Z3, Z3, Mesh("meshes/link13_L.STL", [1.0, 1.0, 1.0])),
    collision("L_thumb_distal", Z3, Z3, Mesh("meshes/link14_L.STL", [1.0, 1.0, 1.0])),
    collision("L_index_proximal", Z3, Z3, Mesh("meshes/link15_L.STL", [1.0, 1.0, 1.0])),
    collision("L_index_intermediate", Z3, Z3, Mesh("meshes/link16_L.STL", [1.0, 1.0, 1.0])),
    collision("L_middle_proximal", Z3, Z3, Mesh("meshes/link17_L.STL", [1.0, 1.0, 1.0])),
    collision("L_middle_intermediate", Z3, Z3, Mesh("meshes/link18_L.STL", [1.0, 1.0, 1.0])),
    collision("L_ring_proximal", Z3, Z3, Mesh("meshes/link19_L.STL", [1.0, 1.0, 1.0])),
    collision("L_ring_intermediate", Z3, Z3, Mesh("meshes/link20_L.STL", [1.0, 1.0, 1.0])),
    collision("L_pinky_proximal", Z3, Z3, Mesh("meshes/link21_L.STL", [1.0, 1.0, 1.0])),
    collision("L_pinky_intermediate", Z3, Z3, Mesh("meshes/link22_L.STL", [1.0, 1.0, 1.0])),
    collision("R_hand_base_link", Z3, Z3, Mesh("meshes/R_hand_base_link.STL", [1.0, 1.0, 1.0])),
    collision("R_thumb_proximal_base", Z3, Z3, Mesh("meshes/link11_R.STL", [1.0, 1.0, 1.0])),
    collision("R_thumb_proximal", Z3, Z3, Mesh("meshes/link12_R.STL", [1.0, 1.0, 1.0])),
    collision("R_thumb_intermediate", Z3, Z3, Mesh("meshes/link13_R.STL", [1.0, 1.0, 1.0])),
    collision("R_thumb_distal", Z3, Z3, Mesh("meshes/link14_R.STL", [1.0, 1.0, 1.0])),
    collision("R_index_proximal", Z3, Z3, Mesh("meshes/link15_R.STL", [1.0, 1.0, 1.0])),
    collision("R_index_intermediate", Z3, Z3, Mesh("meshes/link16_R.STL", [1.0, 1.0, 1.0])),
    collision("R_middle_proximal", Z3, Z3, Mesh("meshes/link17_R.STL", [1.0, 1.0, 1.0])),
    collision("R_middle_intermediate", Z3, Z3, Mesh("meshes/link18_R.STL", [1.0, 1.0, 1.0])),
    collision("R_ring_proximal", Z3, Z3, Mesh("meshes/link19_R.STL", [1.0, 1.0, 1.0])),
    collision("R_ring_intermediate", Z3, Z3, Mesh("meshes/link20_R.STL", [1.0, 1.0, 1.0])),
    collision("R_pinky_proximal", Z3, Z3, Mesh("meshes/link21_R.STL", [1.0, 1.0, 1.0])),
    collision("R_pinky_intermediate", Z3, Z3, Mesh("meshes/link22_R.STL", [1.0, 1.0, 1.0])),
];

/// The H1-2's description (links, joints, collision shapes) from the table above.
pub fn h1_2_description() -> RobotDescription {
    description(NAME, LINKS, JOINTS, COLLISIONS)
}

/// The `lower` group: 12 leg joints, then the torso joint.
const LOWER: [&str; 13] = [
    "left_hip_yaw_joint",
    "left_hip_pitch_joint",
    "left_hip_roll_joint",
    "left_knee_joint",
    "left_ankle_pitch_joint",
    "left_ankle_roll_joint",
    "right_hip_yaw_joint",
    "right_hip_pitch_joint",
    "right_hip_roll_joint",
    "right_knee_joint",
    "right_ankle_pitch_joint",
    "right_ankle_roll_joint",
    "torso_joint",
];

/// The `upper` group: 7 left arm joints, then 7 right arm joints.
const UPPER: [&str; 14] = [
    "left_shoulder_pitch_joint",
    "left_shoulder_roll_joint",
    "left_shoulder_yaw_joint",
    "left_elbow_pitch_joint",
    "left_elbow_roll_joint",
    "left_wrist_pitch_joint",
    "left_wrist_yaw_joint",
    "right_shoulder_pitch_joint",
    "right_shoulder_roll_joint",
    "right_shoulder_yaw_joint",
    "right_elbow_pitch_joint",
    "right_elbow_roll_joint",
    "right_wrist_pitch_joint",
    "right_wrist_yaw_joint",
];

/// Default pose and gains of an H1-2 joint, by the part of its name after `left_`/`right_`.
fn facts(joint: &str) -> JointFacts {
    let is_hand = joint.starts_with("L_") || joint.starts_with("R_");
    let part = joint
        .strip_prefix("left_")
        .or_else(|| joint.strip_prefix("right_"))
        .unwrap_or(joint);
    let default_position = match part {
        "hip_pitch_joint" => -0.16,
        "knee_joint" => 0.36,
        "ankle_pitch_joint" => -0.2,
        "shoulder_pitch_joint" => 0.4,
        "elbow_pitch_joint" => 0.3,
        _ => 0.0,
    };
    let (kp, kd) = match part {
        _ if is_hand => (1.0, 0.05),
        "hip_yaw_joint" | "hip_pitch_joint" | "hip_roll_joint" => (200.0, 5.0),
        "knee_joint" => (300.0, 7.5),
        "ankle_pitch_joint" => (60.0, 1.0),
        "ankle_roll_joint" => (40.0, 0.3),
        "torso_joint" => (600.0, 15.0),
        "shoulder_pitch_joint" | "shoulder_roll_joint" => (80.0, 2.0),
        "shoulder_yaw_joint" => (40.0, 1.0),
        "elbow_pitch_joint" => (60.0, 1.0),
        // Elbow roll and the two wrist joints.
        _ => (20.0, 1.0),
    };
    JointFacts {
        default_position,
        rl: PdGains::new(kp, kd),
        comparison: PdGains::new(kp, kd),
    }
}

/// The H1-2 with the base of `options`.
pub fn h1_2_with(options: &LoadOptions) -> Result<RobotSpec, RobotError> {
    let desc = h1_2_description();
    let hands: Vec<String> = desc
        .moving_joint_names()
        .filter(|n| n.starts_with("L_") || n.starts_with("R_"))
        .map(str::to_owned)
        .collect();
    RobotSpec::assemble(
        "h1_2",
        desc,
        options,
        1.05,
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
            JointGroup {
                name: "hands".into(),
                joints: hands,
            },
        ],
        [
            "pelvis",
            "torso_link",
            "L_hand_base_link",
            "R_hand_base_link",
            "left_ankle_roll_link",
            "right_ankle_roll_link",
        ],
        ["left_ankle_roll_link", "right_ankle_roll_link"],
    )
}

/// The H1-2 with a free-flyer base (nq 58, nv 57).
///
/// # Panics
/// Never: the built-in table is valid (the crate's tests build it).
pub fn h1_2() -> RobotSpec {
    h1_2_with(&LoadOptions::default()).expect("the built-in H1-2 table is a valid robot")
}
