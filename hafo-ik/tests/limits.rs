//! Property test: whatever the target and the start, every configuration the IK returns is within
//! the joint limits and every step within the velocity limits.

mod common;

use hafo_dynamics::SE3;
use hafo_ik::ik::{IkSettings, IkSolver};
use nalgebra::{UnitQuaternion, Vector3};
use proptest::prelude::*;

fn check_tick_invariants(ik: &mut IkSolver, q: &mut [f64], ticks: usize) {
    let dt = ik.settings().dt;
    let j = ik.joints().clone();
    for _ in 0..ticks {
        let before = q.to_vec();
        let report = ik.tick(q).unwrap();
        assert!(report.merit_after <= report.merit_before);
        for k in 0..j.len() {
            let (v, v0) = (q[j.idx_q[k]], before[j.idx_q[k]]);
            assert!(v.is_finite());
            assert!(
                v >= j.lower[k] && v <= j.upper[k],
                "{} = {v} outside limits",
                j.names[k]
            );
            assert!(
                (v - v0).abs() <= j.velocity[k] * dt + 1e-12,
                "{} stepped {}",
                j.names[k],
                v - v0
            );
        }
        // Only the IK joints move.
        for (i, (a, b)) in q.iter().zip(&before).enumerate() {
            if !j.idx_q.contains(&i) {
                assert_eq!(a, b);
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn configurations_stay_within_position_and_velocity_limits(
        seed in 0u64..1_000_000,
        position in prop::array::uniform3(-1.5f64..1.5),
        axis in prop::array::uniform3(-1.0f64..1.0),
        angle in -3.1f64..3.1,
        dt in 0.002f64..0.05,
    ) {
        let settings = IkSettings { dt, ..IkSettings::default() };
        let (g1, mut ik) = common::g1_arm_ik(settings);
        let mut rng = common::rng(seed);
        let mut q = common::random_arm_configuration(&ik, g1.default_configuration().as_slice(), &mut rng);
        let axis = Vector3::from(axis);
        let rotation = if axis.norm() > 1e-3 {
            UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(axis), angle)
        } else {
            UnitQuaternion::identity()
        };
        for k in 0..2 {
            let target = SE3::from_quaternion(&rotation, Vector3::from(position) * (1.0 + k as f64 * 0.1));
            ik.set_target(k, target).unwrap();
        }
        check_tick_invariants(&mut ik, &mut q, 25);
    }
}
