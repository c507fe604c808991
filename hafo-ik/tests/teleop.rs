//! Teleop retargeting on the G1: the figure-eight is tracked, joint targets are continuous (steps
//! within v_max · dt), unusable input is rejected and held, unreachable targets are reported.

use hafo_ik::stream::HandPoseSample;
use hafo_ik::teleop::{HandStatus, Teleop, TeleopConfig};
use hafo_ik::trajectory::FigureEight;
use nalgebra::{Isometry3, Translation3};

fn teleop() -> (Teleop, Vec<f64>) {
    let g1 = hafo_robots::g1_29dof();
    let arms: Vec<&str> = g1
        .group("upper")
        .unwrap()
        .joints
        .iter()
        .map(String::as_str)
        .collect();
    let config = TeleopConfig::new(
        ["left_rubber_hand", "right_rubber_hand"],
        "torso_link",
        "pelvis",
        &arms,
    );
    let q0 = g1.default_configuration().as_slice().to_vec();
    let velocity: Vec<f64> = arms
        .iter()
        .map(|n| g1.joint(n).unwrap().velocity_limit)
        .collect();
    (Teleop::new(&g1.model, config, &q0, None).unwrap(), velocity)
}

#[test]
fn figure_eight_is_tracked_continuously() {
    let (mut t, velocity) = teleop();
    let dt = 0.02;
    let samples = FigureEight::new(t.robot_reference_poses()).samples(400, dt);
    let mut previous: Option<Vec<f64>> = None;
    let mut worst_mm: f64 = 0.0;
    for (k, s) in samples.iter().enumerate() {
        let out = t.step(s, dt).unwrap();
        assert!(out.joint_targets.iter().all(|v| v.is_finite()));
        if let Some(p) = &previous {
            for (i, (a, b)) in out.joint_targets.iter().zip(p).enumerate() {
                assert!((a - b).abs() <= velocity[i] * dt + 1e-12);
            }
        }
        previous = Some(out.joint_targets.clone());
        if k > 10 {
            assert!(
                out.status.iter().all(|s| *s != HandStatus::Unreachable),
                "tick {k}: {:?}",
                out.status
            );
            worst_mm = worst_mm.max(out.errors[0].position.max(out.errors[1].position) * 1e3);
        }
    }
    println!("worst tracking error {worst_mm:.3} mm");
    assert!(worst_mm < 1.0, "worst tracking error {worst_mm} mm");
}

#[test]
fn the_first_sample_is_rate_limited_and_smoothed_from_the_hands_poses() {
    let (mut t, _) = teleop();
    let dt = 0.02;
    let reference = t.robot_reference_poses();
    let config = t.config().clone();
    // Both hands asked 0.5 m forward at once: the first target moves at most the rate limit's
    // distance, and the smoothing then takes a fraction of that.
    let far = |p: &Isometry3<f64>| {
        Isometry3::from_parts(
            Translation3::from(p.translation.vector + nalgebra::Vector3::new(0.5, 0.0, 0.0)),
            p.rotation,
        )
    };
    let sample = HandPoseSample {
        time: 0.0,
        left: far(&reference[0]),
        right: far(&reference[1]),
    };
    let out = t.step(&sample, dt).unwrap();
    let blend = 1.0 - (-dt / config.smoothing_time_constant).exp();
    for (k, (target, start)) in out.targets.iter().zip(&reference).enumerate() {
        let moved = (target.translation.vector - start.translation.vector).norm();
        let expected = blend * config.max_hand_speed * dt;
        assert!(
            (moved - expected).abs() < 1e-9,
            "hand {k}: {moved} m, expected {expected} m"
        );
    }
}

#[test]
fn bad_input_is_held_and_unreachable_targets_are_reported_without_jumps() {
    let (mut t, velocity) = teleop();
    let dt = 0.02;
    let reference = t.robot_reference_poses();
    let mut sample = HandPoseSample {
        time: 0.0,
        left: reference[0],
        right: reference[1],
    };
    let first = t.step(&sample, dt).unwrap();
    // A NaN sample: rejected, the joints hold.
    sample.left =
        Isometry3::from_parts(Translation3::new(f64::NAN, 0.0, 0.0), reference[0].rotation);
    let held = t.step(&sample, dt).unwrap();
    assert_eq!(held.status[0], HandStatus::InputRejected);
    assert!(held
        .joint_targets
        .iter()
        .zip(&first.joint_targets)
        .all(|(a, b)| (a - b).abs() < 1e-6));
    // The left hand asked 2 m forward: it converges, then is reported unreachable; no NaN, no jump.
    sample.left = Isometry3::from_parts(Translation3::new(2.0, 0.3, 0.2), reference[0].rotation);
    let mut previous = held.joint_targets.clone();
    let mut last = held;
    for _ in 0..300 {
        last = t.step(&sample, dt).unwrap();
        for (i, (a, b)) in last.joint_targets.iter().zip(&previous).enumerate() {
            assert!(a.is_finite() && (a - b).abs() <= velocity[i] * dt + 1e-12);
        }
        previous = last.joint_targets.clone();
    }
    assert_eq!(last.status[0], HandStatus::Unreachable);
    assert_eq!(last.status[1], HandStatus::Tracking);
}

#[test]
fn waist_joints_join_the_ik_with_pelvis_relative_tasks() {
    let g1 = hafo_robots::g1_29dof();
    let arms: Vec<&str> = g1
        .group("upper")
        .unwrap()
        .joints
        .iter()
        .map(String::as_str)
        .collect();
    let waist = ["waist_yaw_joint", "waist_roll_joint", "waist_pitch_joint"];
    let config = TeleopConfig::new(
        ["left_rubber_hand", "right_rubber_hand"],
        "torso_link",
        "pelvis",
        &arms,
    )
    .with_waist(&waist);
    let q0 = g1.default_configuration().as_slice().to_vec();
    let mut t = Teleop::new(&g1.model, config, &q0, None).unwrap();
    assert_eq!(t.joint_names().len(), 17);
    // Both hands 0.15 m further forward than the default: the arms and the waist move together.
    let reference = t.robot_reference_poses();
    let shift = |p: &Isometry3<f64>| {
        Isometry3::from_parts(
            Translation3::from(p.translation.vector + nalgebra::Vector3::new(0.15, 0.0, 0.0)),
            p.rotation,
        )
    };
    let sample = HandPoseSample {
        time: 0.0,
        left: shift(&reference[0]),
        right: shift(&reference[1]),
    };
    let mut last = None;
    for _ in 0..200 {
        last = Some(t.step(&sample, 0.02).unwrap());
    }
    let out = last.unwrap();
    assert_eq!(out.status, [HandStatus::Tracking; 2], "{:?}", out.errors);
    assert!(out.joint_targets.iter().all(|v| v.is_finite()));
}
