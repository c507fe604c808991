//! URDF loader features: joint types, axes, limits, dynamics, fixed-link merging, frames, shapes, ordering,
//! and a property test on random trees.

use hafo_dynamics::{FrameKind, Geometry, JointKind};
use hafo_robots::{load_urdf_str, parse_urdf_str, JointType, LoadOptions, RobotDescription};
use nalgebra::{Matrix3, Vector3};
use proptest::prelude::*;

const FEATURES: &str = r#"<robot name="features">
  <link name="base">
    <inertial><origin xyz="0 0 0"/><mass value="2"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>
    <collision><origin xyz="0 0 0.1" rpy="0 0 0"/><geometry><box size="0.2 0.4 0.6"/></geometry></collision>
  </link>
  <!-- the child joint comes first in the document: it must be deferred -->
  <joint name="slide" type="prismatic">
    <parent link="arm"/><child link="slider"/><origin xyz="0.5 0 0"/><axis xyz="0 0 2"/>
    <limit lower="-0.1" upper="0.2" effort="50" velocity="1.5"/>
  </joint>
  <link name="arm">
    <inertial><origin xyz="0.25 0 0" rpy="0 0 1.5707963267948966"/><mass value="1"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.03"/></inertial>
    <collision><geometry><capsule radius="0.05" length="0.4"/></geometry></collision>
    <collision><geometry><mesh filename="package://arm.stl" scale="0.001 0.001 0.002"/></geometry></collision>
  </link>
  <link name="slider">
    <inertial><mass value="0.5"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial>
  </link>
  <link name="sensor"/>
  <link name="tip">
    <inertial><origin xyz="0 0 0.05"/><mass value="0.2"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial>
    <collision><origin xyz="0 0 0.02"/><geometry><sphere radius="0.01"/></geometry></collision>
  </link>
  <link name="wheel">
    <inertial><mass value="0.3"/><inertia ixx="1e-3" ixy="0" ixz="0" iyy="1e-3" iyz="0" izz="2e-3"/></inertial>
    <collision><geometry><cylinder radius="0.1" length="0.04"/></geometry></collision>
  </link>
  <joint name="shoulder" type="revolute">
    <parent link="base"/><child link="arm"/><origin xyz="0 0 0.3" rpy="0.1 0.2 0.3"/><axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="2.5" effort="80" velocity="4"/><dynamics damping="0.7" friction="0.2"/>
  </joint>
  <joint name="sensor_mount" type="fixed">
    <parent link="slider"/><child link="sensor"/><origin xyz="0 0.1 0" rpy="0 0 0.5"/>
  </joint>
  <joint name="tip_mount" type="fixed">
    <parent link="sensor"/><child link="tip"/><origin xyz="0 0 0.1"/>
  </joint>
  <joint name="spin" type="continuous">
    <parent link="tip"/><child link="wheel"/><origin xyz="0.1 0 0"/><axis xyz="1 0 0"/>
    <limit effort="3" velocity="10"/>
  </joint>
  <joint name="follower" type="revolute">
    <parent link="base"/><child link="dummy"/><axis xyz="1 0 0"/><limit lower="0" upper="1" effort="1" velocity="1"/>
    <mimic joint="shoulder" multiplier="2" offset="0.1"/>
  </joint>
  <link name="dummy">
    <inertial><mass value="0.1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial>
  </link>
  <transmission name="t"><type>transmission_interface/SimpleTransmission</type></transmission>
</robot>"#;

#[test]
fn joints_are_built_parents_first_in_document_order() {
    let m = load_urdf_str(FEATURES, &LoadOptions::default()).unwrap();
    let names: Vec<&str> = m.joint_names().collect();
    // `slide` is deferred after `shoulder`; `follower` (mimic) stays an independent DoF.
    assert_eq!(
        names,
        ["root_joint", "shoulder", "slide", "spin", "follower"]
    );
    assert_eq!((m.nq, m.nv), (7 + 4, 6 + 4));
}

#[test]
fn joint_kinds_axes_limits_and_dynamics() {
    let m = load_urdf_str(FEATURES, &LoadOptions::fixed_base()).unwrap();
    let j = |n: &str| m.joint(m.joint_id(n).unwrap()).unwrap().clone();
    let shoulder = j("shoulder");
    assert_eq!(shoulder.kind, JointKind::Revolute { axis: Vector3::y() });
    assert_eq!((shoulder.limits.lower, shoulder.limits.upper), (-1.5, 2.5));
    assert_eq!(
        (shoulder.limits.effort, shoulder.limits.velocity),
        (80.0, 4.0)
    );
    assert_eq!(
        (shoulder.dynamics.damping, shoulder.dynamics.friction),
        (0.7, 0.2)
    );
    // The axis "0 0 2" is normalised.
    assert_eq!(j("slide").kind, JointKind::Prismatic { axis: Vector3::z() });
    let spin = j("spin");
    assert_eq!(spin.kind, JointKind::Continuous { axis: Vector3::x() });
    assert_eq!(
        (spin.limits.lower, spin.limits.upper),
        (f64::NEG_INFINITY, f64::INFINITY)
    );
    assert_eq!(spin.limits.effort, 3.0);
    // The joint placement is R = Rz(0.3) Ry(0.2) Rx(0.1).
    let (r, p, y) = (0.1f64, 0.2f64, 0.3f64);
    let expected = nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), y)
        * nalgebra::Rotation3::from_axis_angle(&Vector3::y_axis(), p)
        * nalgebra::Rotation3::from_axis_angle(&Vector3::x_axis(), r);
    assert!((shoulder.placement.rotation - expected.matrix()).amax() < 1e-15);
    assert_eq!(shoulder.placement.translation, Vector3::new(0.0, 0.0, 0.3));
}

#[test]
fn inertial_rotation_and_fixed_link_merge() {
    let m = load_urdf_str(FEATURES, &LoadOptions::default()).unwrap();
    // The arm's inertial frame is yawed by 90°: ixx and iyy swap in the link frame.
    let arm = m.body_inertia(m.body_id("arm").unwrap()).unwrap();
    assert!(
        (arm.rotational_inertia_at_com - Matrix3::from_diagonal(&Vector3::new(0.02, 0.01, 0.03)))
            .amax()
            < 1e-15
    );
    assert_eq!(arm.com, Vector3::new(0.25, 0.0, 0.0));
    // The slider body carries the merged tip (0.2 kg at sensor (0, 0.1, 0) + Rz(0.5) (0, 0, 0.1 + 0.05)).
    let slider = m.body_inertia(m.body_id("slider").unwrap()).unwrap();
    assert!((slider.mass - 0.7).abs() < 1e-15);
    let tip_com = Vector3::new(0.0, 0.1, 0.15);
    let com = (Vector3::zeros() * 0.5 + tip_com * 0.2) / 0.7;
    assert!((slider.com - com).norm() < 1e-15);
    // Total mass counts every link; the merged links are not bodies but keep their frames.
    assert!((m.total_mass() - (2.0 + 1.0 + 0.5 + 0.2 + 0.3 + 0.1)).abs() < 1e-12);
    assert!(m.body_id("tip").is_none());
    let kind = |n: &str| m.frame(m.frame_id(n).unwrap()).unwrap().kind;
    assert_eq!(kind("sensor_mount"), FrameKind::FixedJoint);
    assert_eq!(kind("sensor"), FrameKind::Body);
    assert_eq!(kind("tip"), FrameKind::Body);
    let tip = m.frame(m.frame_id("tip").unwrap()).unwrap();
    assert_eq!(tip.body, m.body_id("slider").unwrap());
    assert!((tip.placement.translation - Vector3::new(0.0, 0.1, 0.1)).norm() < 1e-15);
    // The continuous joint hangs off the merged tip: its placement composes the fixed chain.
    let spin = m.joint(m.joint_id("spin").unwrap()).unwrap();
    let expected = tip.placement.transform_point(&Vector3::new(0.1, 0.0, 0.0));
    assert!((spin.placement.translation - expected).norm() < 1e-15);
}

#[test]
fn collision_shapes_named_and_sized() {
    let m = load_urdf_str(FEATURES, &LoadOptions::default()).unwrap();
    let get = |n: &str| {
        m.collisions
            .iter()
            .find(|c| c.name == n)
            .unwrap_or_else(|| panic!("{n}"))
    };
    assert_eq!(
        get("base_0").geometry,
        Geometry::Box {
            half_extents: Vector3::new(0.1, 0.2, 0.3)
        }
    );
    assert_eq!(
        get("arm_0").geometry,
        Geometry::Capsule {
            radius: 0.05,
            half_length: 0.2
        }
    );
    assert_eq!(
        get("arm_1").geometry,
        Geometry::Mesh {
            filename: "package://arm.stl".into(),
            scale: Vector3::new(0.001, 0.001, 0.002)
        }
    );
    assert_eq!(
        get("wheel_0").geometry,
        Geometry::Cylinder {
            radius: 0.1,
            half_length: 0.02
        }
    );
    // The tip's sphere lives on the slider body, placed through the fixed chain.
    let sphere = get("tip_0");
    assert_eq!(sphere.body, m.body_id("slider").unwrap());
    let tip = m.frame(m.frame_id("tip").unwrap()).unwrap();
    let expected = tip.placement.transform_point(&Vector3::new(0.0, 0.0, 0.02));
    assert!((sphere.body_from_geom.translation - expected).norm() < 1e-15);
}

#[test]
fn description_keeps_the_numbers_as_written() {
    let d = parse_urdf_str(FEATURES).unwrap();
    let slide = d.joint("slide").unwrap();
    assert_eq!(slide.axis, [0.0, 0.0, 2.0]);
    assert_eq!(slide.joint_type, JointType::Prismatic);
    let follower = d.joint("follower").unwrap();
    let mimic = follower.mimic.as_ref().unwrap();
    assert_eq!(
        (mimic.joint.as_str(), mimic.multiplier, mimic.offset),
        ("shoulder", 2.0, 0.1)
    );
    assert_eq!(d.link("sensor").unwrap().inertial.mass, 0.0);
    assert_eq!(d.moving_joint_names().count(), 4);
}

/// A random tree: link i > 0 hangs from a random earlier link, joints listed in a random order.
fn random_tree(parents: &[usize], order: &[usize], kinds: &[u8]) -> String {
    let mut s = String::from("<robot name=\"random\">");
    for i in 0..=parents.len() {
        s += &format!(
            r#"<link name="l{i}"><inertial><origin xyz="0 0 0.1"/><mass value="1"/>
               <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.03"/></inertial></link>"#
        );
    }
    for &k in order {
        let kind = ["revolute", "fixed", "prismatic", "continuous"][kinds[k] as usize % 4];
        s += &format!(
            r#"<joint name="j{c}" type="{kind}"><parent link="l{p}"/><child link="l{c}"/>
               <origin xyz="0.1 0 0.2" rpy="0.3 0 0"/><axis xyz="0 1 1"/>
               <limit lower="-1" upper="1" effort="5" velocity="2"/></joint>"#,
            c = k + 1,
            p = parents[k]
        );
    }
    s + "</robot>"
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Whatever the document order, parents come before children, the mass is conserved, and every link
    /// keeps a body frame.
    #[test]
    fn random_trees_build_parents_first(
        raw in proptest::collection::vec((any::<usize>(), any::<u8>()), 1..12),
        perm_seed in any::<u64>(),
    ) {
        let n = raw.len();
        let parents: Vec<usize> = raw.iter().enumerate().map(|(i, (p, _))| p % (i + 1)).collect();
        let kinds: Vec<u8> = raw.iter().map(|(_, k)| *k).collect();
        // A deterministic shuffle of the joint order.
        let mut order: Vec<usize> = (0..n).collect();
        let mut s = perm_seed;
        for i in (1..n).rev() {
            s = s.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            order.swap(i, (s >> 33) as usize % (i + 1));
        }
        let xml = random_tree(&parents, &order, &kinds);
        let d: RobotDescription = parse_urdf_str(&xml).unwrap();
        let t = d.validate().unwrap();
        let mut placed = vec![false; n + 1];
        placed[t.root] = true;
        for &j in &t.joint_order {
            let joint = &d.joints[j];
            let p: usize = joint.parent[1..].parse().unwrap();
            let c: usize = joint.child[1..].parse().unwrap();
            prop_assert!(placed[p]);
            placed[c] = true;
        }
        let m = load_urdf_str(&xml, &LoadOptions::default()).unwrap();
        prop_assert!((m.total_mass() - (n + 1) as f64).abs() < 1e-12);
        for i in 0..=n {
            let name = format!("l{i}");
            prop_assert!(m.frame_id(&name).is_some());
        }
        let moving = kinds.iter().filter(|k| **k % 4 != 1).count();
        prop_assert_eq!(m.nv, 6 + moving);
        // Model order respects the tree too: every joint's parent precedes it.
        for (k, j) in m.joints().iter().enumerate().skip(1) {
            prop_assert!(j.parent.0 < k);
        }
    }
}
