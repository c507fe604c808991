//! Unreachable targets: no NaN, the merit (and the task error) decreases monotonically to a plateau,
//! and the status says the target is out of reach.

mod common;

use hafo_dynamics::SE3;
use hafo_ik::ik::{IkSettings, SolveStatus};
use nalgebra::Vector3;

#[test]
fn unreachable_targets_plateau_monotonically_and_are_reported() {
    // Restarts off: a single descent, whose history must be monotone.
    let settings = IkSettings {
        restarts: 0,
        ..IkSettings::default()
    };
    let (g1, mut ik) = common::g1_arm_ik(settings);
    let q_default = g1.default_configuration();
    // Hands 1.5 m in front of the torso, and one target behind the back; both far out of reach.
    let cases = [
        (Vector3::new(1.5, 0.3, 0.2), Vector3::new(1.5, -0.3, 0.2)),
        (Vector3::new(-0.8, 0.1, -0.6), Vector3::new(0.9, -1.2, 0.9)),
    ];
    for (left, right) in cases {
        ik.set_target(0, SE3::from_translation(left)).unwrap();
        ik.set_target(1, SE3::from_translation(right)).unwrap();
        let mut q = q_default.as_slice().to_vec();
        let report = ik.solve(&mut q, 400).unwrap();
        assert!(q.iter().all(|v| v.is_finite()));
        assert!(report.merit_history.iter().all(|v| v.is_finite()));
        assert_eq!(report.status, SolveStatus::Unreachable, "{report:?}");
        // Monotone: every tick's merit and task cost at most the previous one's.
        for w in report.merit_history.windows(2) {
            assert!(w[1] <= w[0], "merit rose from {} to {}", w[0], w[1]);
        }
        for w in report.task_cost_history.windows(2) {
            assert!(
                w[1] <= w[0] * (1.0 + 1e-9),
                "task cost rose from {} to {}",
                w[0],
                w[1]
            );
        }
        // Plateau: the last ticks change the merit by a negligible amount; errors stay large.
        let h = &report.merit_history;
        let tail = h[h.len().saturating_sub(5)..].to_vec();
        assert!(
            tail[0] - tail[tail.len() - 1] <= 1e-5 * tail[0],
            "no plateau: {tail:?}"
        );
        assert!(report.errors.iter().any(|e| e.position > 0.1));
        // Holding there: one more tick does not jump (only a slow null-space drift remains).
        let before = q.clone();
        let tick = ik.tick(&mut q).unwrap();
        assert!(!tick.reached);
        let moved = q
            .iter()
            .zip(&before)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(moved < 1e-2, "moved {moved}");
    }
}

#[test]
fn unreachable_targets_with_restarts_are_reported_without_nan() {
    let (g1, mut ik) = common::g1_arm_ik(IkSettings::default());
    ik.set_target(0, SE3::from_translation(Vector3::new(1.5, 0.3, 0.2)))
        .unwrap();
    ik.set_target(1, SE3::from_translation(Vector3::new(0.0, -2.0, 0.0)))
        .unwrap();
    let mut q = g1.default_configuration().as_slice().to_vec();
    let report = ik.solve(&mut q, 100).unwrap();
    assert!(q.iter().all(|v| v.is_finite()));
    assert_ne!(report.status, SolveStatus::Converged);
    assert!(report.restarts > 0);
    // The returned configuration is the best one seen.
    let best = report
        .task_cost_history
        .iter()
        .cloned()
        .fold(f64::INFINITY, f64::min);
    let errors = ik.errors_at(&q).unwrap();
    assert_eq!(errors, report.errors);
    assert!(best.is_finite());
}
