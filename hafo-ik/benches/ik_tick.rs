//! Criterion benchmarks: one IK tick for two hand pose tasks on the G1's 14 arm joints (both QP
//! backends), and a full solve to convergence from the default pose.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use hafo_ik::ik::{FrameTask, IkSettings, IkSolver, JointSet, TaskKind};
use hafo_ik::qp::QpBackend;

fn solver(backend: QpBackend) -> (Vec<f64>, IkSolver) {
    let g1 = hafo_robots::g1_29dof();
    let arms = &g1.group("upper").unwrap().joints;
    let joints = JointSet::new(&g1.model, arms).unwrap();
    let tasks = ["left_rubber_hand", "right_rubber_hand"]
        .iter()
        .map(|f| FrameTask::new(&g1.model, f, Some("torso_link"), TaskKind::Pose).unwrap())
        .collect();
    let q0 = g1.default_configuration().as_slice().to_vec();
    let settings = IkSettings {
        backend,
        ..IkSettings::default()
    };
    let mut ik = IkSolver::new(&g1.model, joints, tasks, &q0, settings).unwrap();
    // A reachable target: FK of a bent-arm configuration.
    let mut q_target = q0.clone();
    let values = [0.4, 0.3, -0.2, 0.9, 0.2, -0.3, 0.1];
    for (k, &i) in ik.joints().idx_q.clone().iter().enumerate() {
        q_target[i] = if k < 7 {
            values[k]
        } else {
            values[k - 7] * if k % 2 == 0 { 1.0 } else { -1.0 }
        };
    }
    for k in 0..2 {
        let pose = ik.task_pose(k, &q_target).unwrap();
        ik.set_target(k, pose).unwrap();
    }
    (q0, ik)
}

fn bench(c: &mut Criterion) {
    for (name, backend) in [
        ("active_set", QpBackend::ActiveSet),
        ("clarabel", QpBackend::Clarabel),
    ] {
        let (q0, mut ik) = solver(backend);
        c.bench_function(&format!("ik_tick_two_hands_14_joints_{name}"), |b| {
            b.iter(|| {
                let mut q = q0.clone();
                black_box(ik.tick(&mut q).unwrap());
            })
        });
    }
    let (q0, mut ik) = solver(QpBackend::ActiveSet);
    c.bench_function("ik_solve_from_default_pose", |b| {
        b.iter(|| {
            let mut q = q0.clone();
            black_box(ik.solve(&mut q, 100).unwrap());
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
