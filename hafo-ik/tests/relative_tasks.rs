//! Tasks relative to a frame that moves with IK joints: the hand relative to the torso with the
//! waist in the joint set. The waist cannot change that relative pose, so with a correct relative
//! Jacobian (`J_hand − Ad(T_rel⁻¹) J_torso`) its columns vanish and the waist stays put.

mod common;

use hafo_ik::ik::{FrameTask, IkSettings, IkSolver, JointSet, SolveStatus, TaskKind};
use rand::Rng;

#[test]
fn waist_does_not_move_for_torso_relative_hand_tasks() {
    let g1 = hafo_robots::g1_29dof();
    let mut names = vec!["waist_yaw_joint", "waist_roll_joint", "waist_pitch_joint"];
    names.extend([
        "left_shoulder_pitch_joint",
        "left_shoulder_roll_joint",
        "left_shoulder_yaw_joint",
        "left_elbow_joint",
        "left_wrist_roll_joint",
        "left_wrist_pitch_joint",
        "left_wrist_yaw_joint",
    ]);
    let joints = JointSet::new(&g1.model, &names).unwrap();
    let task = FrameTask::new(
        &g1.model,
        "left_rubber_hand",
        Some("torso_link"),
        TaskKind::Pose,
    )
    .unwrap();
    let q0 = g1.default_configuration().as_slice().to_vec();
    let mut ik = IkSolver::new(&g1.model, joints, vec![task], &q0, IkSettings::default()).unwrap();
    let mut rng = common::rng(11);
    let mut converged = 0;
    for _ in 0..20 {
        // Target from a random arm and waist configuration.
        let mut q_target = q0.clone();
        let j = ik.joints().clone();
        for k in 0..j.len() {
            q_target[j.idx_q[k]] = rng.random_range(j.lower[k]..=j.upper[k]);
        }
        let pose = ik.task_pose(0, &q_target).unwrap();
        ik.set_target(0, pose).unwrap();
        // A short descent without restarts: the waist must not move.
        let mut q = q0.clone();
        for _ in 0..30 {
            ik.tick(&mut q).unwrap();
        }
        for k in 0..3 {
            let moved = (q[j.idx_q[k]] - q0[j.idx_q[k]]).abs();
            assert!(moved < 1e-6, "{} moved {moved}", j.names[k]);
        }
        let mut q = q0.clone();
        if ik.solve(&mut q, 100).unwrap().status == SolveStatus::Converged {
            converged += 1;
        }
    }
    assert!(converged >= 17, "{converged}/20");
}
