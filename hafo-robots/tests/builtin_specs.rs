//! The built-in robots' controller facts: groups, pose, gains, limits, frames, collision geometry.

use hafo_robots::{g1_29dof, g1_29dof_with, h1_2, Base, GainSet, LoadOptions};

#[test]
fn g1_sizes_masses_and_base_options() {
    let g1 = g1_29dof();
    assert_eq!((g1.model.nq, g1.model.nv), (36, 35));
    assert_eq!(g1.base, Base::FreeFlyer);
    assert!((g1.model.total_mass() - 33.34114202).abs() < 1e-9);
    assert_eq!(g1.joints.len(), 29);
    let fixed = g1_29dof_with(&LoadOptions::fixed_base()).unwrap();
    assert_eq!((fixed.model.nq, fixed.model.nv), (29, 29));
    // The pelvis (3.813) and pelvis_contour_link (0.001) merge into the world.
    assert!((fixed.model.total_mass() - 29.52714202).abs() < 1e-9);
    assert!(fixed.model.frame_id("root_joint").is_none());
    assert_eq!(fixed.default_configuration().len(), 29);
}

#[test]
fn g1_groups_follow_falcon_order() {
    let g1 = g1_29dof();
    let lower = &g1.group("lower").unwrap().joints;
    let upper = &g1.group("upper").unwrap().joints;
    assert_eq!(lower.len(), 15);
    assert_eq!(upper.len(), 14);
    assert_eq!(lower[0], "left_hip_pitch_joint");
    assert_eq!(lower[11], "right_ankle_roll_joint");
    assert_eq!(
        &lower[12..],
        ["waist_yaw_joint", "waist_roll_joint", "waist_pitch_joint"]
    );
    assert_eq!(upper[0], "left_shoulder_pitch_joint");
    assert_eq!(upper[7], "right_shoulder_pitch_joint");
    // Together they are the 29 DoF in v order: the action vector [lower, upper] is the DoF order.
    let v: Vec<usize> = [
        g1.group_v_indices("lower").unwrap(),
        g1.group_v_indices("upper").unwrap(),
    ]
    .concat();
    assert_eq!(v, (6..35).collect::<Vec<_>>());
    assert!(g1.group("hands").is_err());
}

#[test]
fn g1_default_pose_gains_and_limits() {
    let g1 = g1_29dof();
    let q = g1.default_configuration();
    assert_eq!(q.len(), 36);
    assert_eq!((q[2], q[6]), (0.8, 1.0));
    for (name, expected) in [
        ("left_hip_pitch_joint", -0.1),
        ("right_knee_joint", 0.3),
        ("left_ankle_pitch_joint", -0.2),
        ("waist_yaw_joint", 0.0),
        ("right_elbow_joint", 0.0),
    ] {
        let j = g1.joint(name).unwrap();
        assert_eq!(j.default_position, expected, "{name}");
        assert_eq!(q[j.idx_q], expected, "{name}");
    }
    let nonzero = g1
        .default_joint_positions()
        .iter()
        .filter(|x| **x != 0.0)
        .count();
    assert_eq!(nonzero, 6);
    // FALCON's gains and the MuJoCo-comparison gains.
    let gains = |n: &str, s: GainSet| {
        let g = g1.joint(n).unwrap().gains(s);
        (g.kp, g.kd)
    };
    assert_eq!(gains("left_hip_yaw_joint", GainSet::Rl), (100.0, 2.5));
    assert_eq!(gains("left_knee_joint", GainSet::Rl), (200.0, 5.0));
    assert_eq!(gains("left_ankle_pitch_joint", GainSet::Rl), (20.0, 0.2));
    assert_eq!(gains("right_ankle_roll_joint", GainSet::Rl), (20.0, 0.1));
    assert_eq!(gains("waist_pitch_joint", GainSet::Rl), (300.0, 5.0));
    assert_eq!(gains("left_shoulder_pitch_joint", GainSet::Rl), (90.0, 2.0));
    assert_eq!(gains("left_shoulder_roll_joint", GainSet::Rl), (60.0, 1.0));
    assert_eq!(gains("left_shoulder_yaw_joint", GainSet::Rl), (20.0, 0.4));
    assert_eq!(gains("right_elbow_joint", GainSet::Rl), (60.0, 1.0));
    assert_eq!(gains("right_wrist_yaw_joint", GainSet::Rl), (4.0, 0.2));
    assert_eq!(
        gains("left_hip_pitch_joint", GainSet::MujocoComparison),
        (100.0, 2.0)
    );
    assert_eq!(
        gains("left_knee_joint", GainSet::MujocoComparison),
        (150.0, 4.0)
    );
    assert_eq!(
        gains("left_ankle_roll_joint", GainSet::MujocoComparison),
        (40.0, 2.0)
    );
    assert_eq!(
        gains("waist_roll_joint", GainSet::MujocoComparison),
        (100.0, 2.0)
    );
    assert_eq!(
        gains("left_elbow_joint", GainSet::MujocoComparison),
        (40.0, 2.0)
    );
    assert_eq!(
        gains("left_wrist_pitch_joint", GainSet::MujocoComparison),
        (20.0, 1.0)
    );
    assert_eq!(g1.gains(GainSet::Rl).len(), 29);
    // Effort limits as published: hip 88/139, knee 139, ankle 50, waist 88/50, arms 25, wrist pitch/yaw 5.
    let effort: f64 = g1.effort_limits().iter().sum();
    assert_eq!(
        effort,
        2.0 * (88.0 + 139.0 + 88.0 + 139.0 + 50.0 + 50.0)
            + 88.0
            + 50.0
            + 50.0
            + 2.0 * (5.0 * 25.0 + 2.0 * 5.0)
    );
    assert_eq!(
        g1.joint("left_wrist_pitch_joint").unwrap().effort_limit,
        5.0
    );
    assert_eq!(g1.joint("left_knee_joint").unwrap().velocity_limit, 20.0);
    // The model carries the same effort limits.
    for j in &g1.joints {
        assert_eq!(
            g1.model.effort_limit()[j.idx_v],
            j.effort_limit,
            "{}",
            j.name
        );
    }
}

#[test]
fn g1_frames_and_collision_geometry() {
    let g1 = g1_29dof();
    let f = &g1.frames;
    assert_eq!(
        [
            &f.pelvis.name,
            &f.torso.name,
            &f.left_hand.name,
            &f.right_hand.name,
            &f.left_foot.name,
            &f.right_foot.name
        ],
        [
            "pelvis",
            "torso_link",
            "left_rubber_hand",
            "right_rubber_hand",
            "left_ankle_roll_link",
            "right_ankle_roll_link"
        ]
    );
    assert_eq!(g1.model.frame_id("left_rubber_hand"), Some(f.left_hand.id));
    // No `*_hand_palm_link` exists; the palm joints' frames do.
    assert!(g1.model.frame_id("left_hand_palm_link").is_none());
    assert!(g1.model.frame_id("left_hand_palm_joint").is_some());
    // 8 foot spheres of radius 5 mm, 4 shoulder cylinders, 24 meshes.
    assert_eq!(g1.left_foot_spheres.len(), 4);
    assert_eq!(g1.right_foot_spheres.len(), 4);
    let foot = g1.model.body_id("left_ankle_roll_link").unwrap();
    let mut spheres = 0;
    let mut cylinders = 0;
    let mut meshes = 0;
    for c in &g1.model.collisions {
        match &c.geometry {
            hafo_dynamics::Geometry::Sphere { radius } => {
                spheres += 1;
                assert_eq!(*radius, 0.005);
            }
            hafo_dynamics::Geometry::Cylinder { .. } => cylinders += 1,
            hafo_dynamics::Geometry::Mesh { .. } => meshes += 1,
            other => panic!("unexpected {other:?}"),
        }
    }
    assert_eq!((spheres, cylinders, meshes), (8, 4, 24));
    let heel = g1
        .model
        .collisions
        .iter()
        .find(|c| c.name == g1.left_foot_spheres[0])
        .unwrap();
    assert_eq!(heel.body, foot);
    assert_eq!(
        heel.body_from_geom.translation,
        nalgebra::Vector3::new(-0.05, 0.025, -0.03)
    );
    // The shoulder cylinder: r 0.03, length 0.05 → half length 0.025.
    let c = g1
        .model
        .collisions
        .iter()
        .find(|c| c.name == "left_shoulder_pitch_link_0")
        .unwrap();
    assert_eq!(
        c.geometry,
        hafo_dynamics::Geometry::Cylinder {
            radius: 0.03,
            half_length: 0.025
        }
    );
}

#[test]
fn h1_2_sizes_groups_pose_and_frames() {
    let h1 = h1_2();
    assert_eq!((h1.model.nq, h1.model.nv), (58, 57));
    assert!((h1.model.total_mass() - 67.3675873).abs() < 1e-9);
    assert_eq!(h1.joints.len(), 51);
    assert_eq!(h1.group("lower").unwrap().joints.len(), 13);
    assert_eq!(h1.group("lower").unwrap().joints[12], "torso_joint");
    assert_eq!(h1.group("upper").unwrap().joints.len(), 14);
    assert_eq!(h1.group("hands").unwrap().joints.len(), 24);
    let mimics = h1
        .description
        .joints
        .iter()
        .filter(|j| j.mimic.is_some())
        .count();
    assert_eq!(mimics, 12, "mimic tags recorded, joints kept independent");
    assert_eq!(h1.joint("left_knee_joint").unwrap().default_position, 0.36);
    assert_eq!(
        h1.joint("right_elbow_pitch_joint")
            .unwrap()
            .default_position,
        0.3
    );
    assert_eq!(h1.default_configuration()[2], 1.05);
    assert_eq!(
        h1.joint("torso_joint").unwrap().gains(GainSet::Rl).kp,
        600.0
    );
    assert_eq!(h1.frames.left_hand.name, "L_hand_base_link");
    assert!(h1.left_foot_spheres.is_empty(), "the H1-2 feet are meshes");
    let boxes = h1
        .model
        .collisions
        .iter()
        .filter(|c| matches!(c.geometry, hafo_dynamics::Geometry::Box { .. }))
        .count();
    assert_eq!(boxes, 1);
    assert_eq!(h1.model.collisions.len(), 10 + 42);
}
