//! Shared set-up of the G1 arm IK for the integration tests.
#![allow(dead_code)]

use hafo_ik::ik::{FrameTask, IkSettings, IkSolver, JointSet, TaskKind};
use hafo_robots::RobotSpec;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The G1 with the 14 arm joints as IK variables and two hand pose tasks relative to the torso.
pub fn g1_arm_ik(settings: IkSettings) -> (RobotSpec, IkSolver) {
    let g1 = hafo_robots::g1_29dof();
    let arms = &g1.group("upper").expect("G1 has an upper group").joints;
    let joints = JointSet::new(&g1.model, arms).unwrap();
    let tasks = ["left_rubber_hand", "right_rubber_hand"]
        .iter()
        .map(|f| FrameTask::new(&g1.model, f, Some("torso_link"), TaskKind::Pose).unwrap())
        .collect();
    let q0 = g1.default_configuration();
    let ik = IkSolver::new(&g1.model, joints, tasks, q0.as_slice(), settings).unwrap();
    (g1, ik)
}

/// A configuration with the IK joints drawn uniformly within their limits (others at default).
pub fn random_arm_configuration(ik: &IkSolver, base: &[f64], rng: &mut ChaCha8Rng) -> Vec<f64> {
    let mut q = base.to_vec();
    let j = ik.joints();
    for k in 0..j.len() {
        q[j.idx_q[k]] = rng.random_range(j.lower[k]..=j.upper[k]);
    }
    q
}

/// A seeded generator.
pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}
