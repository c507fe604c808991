//! Quirks of public robot URDFs, each reproduced by a small synthetic file that the test writes and loads:
//! what the loader tolerates (and reports), and what it refuses (with a typed error). The rules are the table
//! of `docs/reliability.md`.

use std::path::PathBuf;

use hafo_dynamics::{Data, Geometry, JointKind, Model, ModelError};
use hafo_robots::{
    load_urdf_file_with_report, InertiaTolerance, LoadOptions, LoadReport, RobotError, Tolerated,
};
use nalgebra::{Matrix3, Rotation3, SymmetricEigen, Vector3};

/// Writes `text` to a file of the tests' temporary folder (under `target/`) and returns its path.
fn write_urdf(name: &str, text: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("hafo-robots-quirks");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(format!("{name}.urdf"));
    std::fs::write(&path, text).unwrap();
    path
}

/// Writes, loads and removes a quirk file.
fn load(name: &str, text: &str, options: &LoadOptions) -> Result<(Model, LoadReport), RobotError> {
    let path = write_urdf(name, text);
    let loaded = load_urdf_file_with_report(&path, options);
    std::fs::remove_file(&path).unwrap();
    loaded
}

/// A link with an inertial (`inertia` = `ixx ixy ixz iyy iyz izz`) at `com`, and extra elements.
fn link(name: &str, mass: &str, com: &str, inertia: &str, extra: &str) -> String {
    let i: Vec<&str> = inertia.split(' ').collect();
    format!(
        r#"<link name="{name}"><inertial><origin xyz="{com}" rpy="0 0 0"/><mass value="{mass}"/>
           <inertia ixx="{}" ixy="{}" ixz="{}" iyy="{}" iyz="{}" izz="{}"/></inertial>{extra}</link>"#,
        i[0], i[1], i[2], i[3], i[4], i[5]
    )
}

/// A plain 1 kg link.
fn body(name: &str) -> String {
    link(name, "1", "0 0 0.1", "0.01 0 0 0.01 0 0.01", "")
}

/// A joint of `kind` with an axis and limits.
fn joint(name: &str, kind: &str, parent: &str, child: &str, axis: &str, extra: &str) -> String {
    format!(
        r#"<joint name="{name}" type="{kind}"><origin xyz="0 0 0.2" rpy="0 0 0"/><parent link="{parent}"/>
           <child link="{child}"/><axis xyz="{axis}"/><limit lower="-1" upper="1" effort="10" velocity="3"/>{extra}</joint>"#
    )
}

fn robot(parts: &[String]) -> String {
    format!(
        "<?xml version=\"1.0\"?>\n<robot name=\"quirk\">{}</robot>",
        parts.concat()
    )
}

fn kinds(report: &LoadReport) -> Vec<&'static str> {
    report.iter().map(Tolerated::kind).collect()
}

/// The smallest principal moment of a body's rotational inertia.
fn min_moment(model: &Model, body: &str) -> f64 {
    let i = model
        .body_inertia(model.body_id(body).unwrap())
        .unwrap()
        .rotational_inertia_at_com;
    SymmetricEigen::new(i).eigenvalues.min()
}

#[test]
fn texture_without_filename_urdf_rs_refuses_we_skip_visuals_and_materials() {
    // urdfdom accepts a <texture/> without filename (it logs "material not defined"); urdf-rs does not.
    let visual = r#"<visual><geometry><box size="0.1 0.1 0.1"/></geometry>
                    <material name="grey"><color rgba="0.5 0.5 0.5 1"/><texture/></material></visual>"#;
    let text = robot(&[
        r#"<material name="blue"><color rgba="0 0 1 1"/><texture/></material>"#.to_owned(),
        link("a", "1", "0 0 0", "0.01 0 0 0.01 0 0.01", visual),
        body("b"),
        joint("j", "revolute", "a", "b", "0 0 1", ""),
    ]);
    let e = urdf_rs::read_from_string(&text).unwrap_err();
    assert!(e.to_string().contains("filename"), "{e}");
    let (model, report) = load("texture", &text, &LoadOptions::fixed_base()).unwrap();
    assert_eq!(model.nv, 1);
    assert!(!report.changes_dynamics());
    assert!(report.iter().any(|t| matches!(t,
        Tolerated::SkippedElements { element, parent, count: 1, .. } if element == "visual" && parent == "link")));
    assert!(report.iter().any(|t| matches!(t,
        Tolerated::SkippedElements { element, parent, count: 1, .. } if element == "material" && parent == "robot")));
}

#[test]
fn unreadable_collisions_are_dropped_and_reported() {
    let collisions = r#"<collision><geometry><sphere radius="0.05"/></geometry></collision>
        <collision><geometry><mesh/></geometry></collision>
        <collision><geometry><plane normal="0 0 1"/></geometry></collision>
        <collision><geometry/></collision>
        <collision><origin xyz="0 0 1"/></collision>
        <collision><geometry><box size="0.1 0.2 0.3"/><sphere radius="1"/></geometry></collision>
        <collision><geometry><mesh filename="package://r/a.stl" scale="0.001 0.001"/></geometry></collision>
        <collision><geometry><cylinder radius="wide" length="0.1"/></geometry></collision>"#;
    let text = robot(&[
        link("a", "1", "0 0 0", "0.01 0 0 0.01 0 0.01", collisions),
        body("b"),
        joint("j", "revolute", "a", "b", "0 0 1", ""),
    ]);
    let (model, report) = load("collisions", &text, &LoadOptions::default()).unwrap();
    let dropped: Vec<(usize, &str)> = report
        .iter()
        .filter_map(|t| match t {
            Tolerated::DroppedCollision {
                link,
                index,
                reason,
            } if link == "a" => Some((*index, reason.as_str())),
            _ => None,
        })
        .collect();
    assert_eq!(dropped.len(), 6, "{report}");
    assert_eq!(dropped[0], (1, "<mesh> without `filename`"));
    assert!(
        dropped[1].0 == 2 && dropped[1].1.contains("plane"),
        "{dropped:?}"
    );
    assert_eq!(dropped[2], (3, "empty <geometry>"));
    assert_eq!(dropped[3], (4, "no <geometry>"));
    assert_eq!(
        dropped[4],
        (6, "<mesh> scale `0.001 0.001` is not 3 number(s)")
    );
    assert_eq!(
        dropped[5],
        (7, "<cylinder> radius `wide` is not 1 number(s)")
    );
    // The readable ones are numbered in order; only the first shape of a <geometry> is read.
    let names: Vec<&str> = model.collisions.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names, ["a_0", "a_1"]);
    assert!(matches!(model.collisions[1].geometry, Geometry::Box { .. }));
    assert!(report.iter().any(|t| matches!(t,
        Tolerated::SkippedElements { element, parent, .. } if element == "sphere" && parent == "geometry")));
}

#[test]
fn negative_mesh_scales_mirror_and_zero_scales_are_dropped() {
    let collisions = r#"<collision><geometry><mesh filename="package://r/left.stl" scale="-1 1 1"/></geometry></collision>
        <collision><geometry><mesh filename="package://r/foot.stl" scale="0.001 -0.001 0.001"/></geometry></collision>
        <collision><geometry><mesh filename="package://r/flat.stl" scale="1 0 1"/></geometry></collision>"#;
    // Visual meshes are not read at all, whatever their scale.
    let visual = r#"<visual><geometry><mesh filename="package://r/v.dae" scale="-1 -1 0"/></geometry></visual>"#;
    let text = robot(&[
        link(
            "a",
            "1",
            "0 0 0",
            "0.01 0 0 0.01 0 0.01",
            &format!("{collisions}{visual}"),
        ),
        body("b"),
        joint("j", "revolute", "a", "b", "0 0 1", ""),
    ]);
    let (model, report) = load("mirror", &text, &LoadOptions::default()).unwrap();
    let scales: Vec<(String, Vector3<f64>)> = model
        .collisions
        .iter()
        .map(|c| match &c.geometry {
            Geometry::Mesh { scale, .. } => (c.name.clone(), *scale),
            other => panic!("{other:?}"),
        })
        .collect();
    assert_eq!(
        scales,
        [
            ("a_0".to_owned(), Vector3::new(-1.0, 1.0, 1.0)),
            ("a_1".to_owned(), Vector3::new(0.001, -0.001, 0.001))
        ]
    );
    assert_eq!(
        kinds(&report),
        [
            "skipped_elements",
            "mirrored_mesh",
            "mirrored_mesh",
            "flat_mesh_dropped"
        ]
    );
    assert!(matches!(&report.items[3],
        Tolerated::FlatMeshDropped { link, index: 2, scale } if link == "a" && *scale == [1.0, 0.0, 1.0]));
}

#[test]
fn unknown_and_unused_elements_are_skipped_with_a_warning() {
    let text = format!(
        r#"<?xml version="1.0"?>
<robot name="quirk" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:property name="l" value="0.2"/>
  {a}{b}
  <joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
    <calibration rising="0.1"/><safety_controller soft_lower_limit="-1" soft_upper_limit="1" k_position="1"/>
    <hardware_hint value="x"/></joint>
  <transmission name="t"><type>SimpleTransmission</type></transmission>
  <transmission name="t2"><type>SimpleTransmission</type></transmission>
  <gazebo reference="a"><mu1>0.5</mu1></gazebo>
  <ros2_control name="r" type="system"/>
  <drake_extension/>
</robot>"#,
        a = link(
            "a",
            "1",
            "0 0 0",
            "0.01 0 0 0.01 0 0.01",
            r#"<sensor name="imu"/><self_collision_checking/>"#
        ),
        b = body("b"),
    );
    let (model, report) = load("unknown", &text, &LoadOptions::default()).unwrap();
    assert_eq!(model.nv, 7);
    assert!(!report.changes_dynamics());
    let lines = report.to_string();
    let count = |element: &str| {
        report
            .iter()
            .find_map(|t| match t {
                Tolerated::SkippedElements {
                    element: e, count, ..
                }
                | Tolerated::UnknownElements {
                    element: e, count, ..
                } if e == element => Some(*count),
                _ => None,
            })
            .unwrap_or_else(|| panic!("{element} not reported:\n{lines}"))
    };
    assert_eq!(count("transmission"), 2);
    assert_eq!(count("gazebo"), 1);
    assert_eq!(count("ros2_control"), 1);
    assert_eq!(count("calibration"), 1);
    // urdf-rs would refuse this <safety_controller> (no k_velocity); the model does not use it.
    assert_eq!(count("safety_controller"), 1);
    assert_eq!(count("{http://www.ros.org/wiki/xacro}property"), 1);
    for unknown in [
        "drake_extension",
        "sensor",
        "self_collision_checking",
        "hardware_hint",
    ] {
        assert!(
            report.iter().any(|t| matches!(t,
                Tolerated::UnknownElements { element, .. } if element == unknown)),
            "{unknown}:\n{lines}"
        );
    }
}

#[test]
fn a_default_namespace_on_robot_is_the_document_namespace() {
    let text = robot(&[
        body("a"),
        body("b"),
        joint("j", "revolute", "a", "b", "0 0 1", ""),
    ])
    .replace(
        r#"<robot name="quirk">"#,
        r#"<robot name="quirk" xmlns="http://example.org/urdf">"#,
    );
    let (model, report) = load("default_ns", &text, &LoadOptions::default()).unwrap();
    assert_eq!(model.nv, 7);
    assert!(report.is_empty(), "{report}");
}

#[test]
fn incomplete_inertials_are_read_as_urdfdom_reads_them() {
    // <inertial> without <inertia>: the mass as written, zero rotational inertia (a point mass, here welded to
    // the trunk). Without <mass>: a massless link. urdfdom reads both so (and Pinocchio then uses them).
    let text = robot(&[
        body("trunk"),
        r#"<link name="battery"><inertial><origin xyz="0 0 -0.1"/><mass value="0.5"/></inertial></link>"#.to_owned(),
        r#"<link name="lidar"><inertial><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>"#.to_owned(),
        r#"<link name="cam"><inertial><mass value="0.2"/><inertia ixx="1e-4" ixz="0" iyy="1e-4" iyz="0" izz="1e-4"/></inertial></link>"#.to_owned(),
        joint("battery_joint", "fixed", "trunk", "battery", "1 0 0", ""),
        joint("lidar_joint", "fixed", "trunk", "lidar", "1 0 0", ""),
        joint("cam_joint", "fixed", "trunk", "cam", "1 0 0", ""),
    ]);
    let (model, report) = load("inertial", &text, &LoadOptions::default()).unwrap();
    assert!((model.total_mass() - 1.7).abs() < 1e-12);
    let trunk = model.body_inertia(model.body_id("trunk").unwrap()).unwrap();
    // Battery at (0, 0, 0.2 - 0.1), camera at (0, 0, 0.2), trunk's own com at (0, 0, 0.1).
    let com = (Vector3::new(0.0, 0.0, 0.1) * 1.0
        + Vector3::new(0.0, 0.0, 0.1) * 0.5
        + Vector3::new(0.0, 0.0, 0.2) * 0.2)
        / 1.7;
    assert!((trunk.com - com).norm() < 1e-15);
    let missing: Vec<(&str, &str)> = report
        .iter()
        .filter_map(|t| match t {
            Tolerated::IncompleteInertial { link, missing, .. } => {
                Some((link.as_str(), missing.as_str()))
            }
            _ => None,
        })
        .collect();
    assert_eq!(
        missing,
        [
            ("battery", "<inertia>"),
            ("lidar", "<mass value>"),
            ("cam", "<inertia> attribute `ixy`")
        ]
    );
}

#[test]
fn near_massless_zero_inertia_root_welded_to_the_trunk_loads_unchanged() {
    // Gazebo exports of quadrupeds: a 1e-6 kg `base` with zero inertia, the real trunk on a fixed joint.
    let text = robot(&[
        link("base", "1e-6", "0 0 0", "0 0 0 0 0 0", ""),
        link("trunk", "6", "0.01 0 0", "0.02 0 0 0.05 0 0.06", ""),
        body("leg"),
        joint("floating_base", "fixed", "base", "trunk", "1 0 0", ""),
        joint("hip", "revolute", "trunk", "leg", "0 1 0", ""),
    ]);
    let (model, report) = load("dog_root", &text, &LoadOptions::default()).unwrap();
    assert!(report.is_empty(), "{report}");
    assert!((model.total_mass() - 7.000001).abs() < 1e-12);
    assert!(min_moment(&model, "base") > 0.01);
    // The same root without a trunk welded to it: the root body itself is near-massless and singular, and
    // is raised to a 1 mm sphere of its mass (0.4 m r^2 = 4e-13 kg m^2).
    let text = robot(&[
        link("base", "1e-6", "0 0 0", "0 0 0 0 0 0", ""),
        body("leg"),
        joint("hip", "revolute", "base", "leg", "0 1 0", ""),
    ]);
    let (model, report) = load("bare_root", &text, &LoadOptions::default()).unwrap();
    let base = model.body_inertia(model.body_id("base").unwrap()).unwrap();
    assert!((base.rotational_inertia_at_com - Matrix3::identity() * 4e-13).amax() < 1e-27);
    assert!(matches!(&report.items[..],
        [Tolerated::NearMasslessRegularised { body, mass, raised_to, .. }]
            if body == "base" && *mass == 1e-6 && (*raised_to - 4e-13).abs() < 1e-27));
    // With the near-massless rule off, that is refused as before.
    let e = load(
        "bare_root_strict",
        &text,
        &LoadOptions::default().with_near_massless_mass(0.0),
    )
    .unwrap_err();
    assert!(
        matches!(&e, RobotError::InertiaNotPositiveDefinite { link, .. } if link == "base"),
        "{e:?}"
    );
}

#[test]
fn near_massless_leaf_mass_matrix_is_hand_derivable() {
    // A 1e-6 kg point mass 0.05 m off a revolute z axis: M = m r^2 + (raised moment about z) = 2.5e-9 + 4e-13.
    let text = robot(&[
        r#"<link name="world"/>"#.to_owned(),
        link("probe", "1e-6", "0.05 0 0", "0 0 0 0 0 0", ""),
        joint("pan", "revolute", "world", "probe", "0 0 1", ""),
    ]);
    let (model, report) = load("probe", &text, &LoadOptions::fixed_base()).unwrap();
    assert_eq!(kinds(&report), ["near_massless_regularised"]);
    let mut data = Data::new(&model);
    hafo_dynamics::crba(&model, &mut data, &[0.3]).unwrap();
    let expected = 1e-6 * 0.05 * 0.05 + 4e-13;
    assert!(
        (data.mass_matrix[(0, 0)] - expected).abs() < 1e-12 * expected,
        "{}",
        data.mass_matrix[(0, 0)]
    );
}

/// A link inertia `R diag(moments) Rᵀ` written with 12 significant digits.
fn rotated_inertia(moments: [f64; 3]) -> (String, Rotation3<f64>) {
    let r = Rotation3::from_euler_angles(0.3, -0.2, 0.7);
    let m = r.matrix() * Matrix3::from_diagonal(&Vector3::from(moments)) * r.matrix().transpose();
    let text = format!(
        "{:.12e} {:.12e} {:.12e} {:.12e} {:.12e} {:.12e}",
        m[(0, 0)],
        m[(0, 1)],
        m[(0, 2)],
        m[(1, 1)],
        m[(1, 2)],
        m[(2, 2)]
    );
    (text, r)
}

#[test]
fn cad_inertia_with_a_small_negative_moment_is_projected() {
    // A thin CAD part: moments (-3.5e-8, 2e-3, 2.00002e-3) in rotated axes, written with 12 digits.
    let (inertia, r) = rotated_inertia([-3.5e-8, 2e-3, 2.00002e-3]);
    let text = robot(&[
        r#"<link name="base"/>"#.to_owned(),
        link("link1", "0.8", "0.12 0.01 0", &inertia, ""),
        joint("j1", "revolute", "base", "link1", "0 0 1", ""),
    ]);
    let (model, report) = load("cad", &text, &LoadOptions::fixed_base()).unwrap();
    // Projected onto the physical cone: both violations are within tolerance, the nearest point is the edge
    // {λ1 = 0, λ2 = λ3}; then the rod's zero moment is raised to 1e-9 of the largest.
    match &report.items[..] {
        [Tolerated::InertiaProjected {
            link,
            principal_moments,
            projected,
            triangle_enforced: true,
            change,
        }, Tolerated::SingularInertiaRegularised {
            body, raised_to, ..
        }] => {
            assert_eq!((link.as_str(), body.as_str()), ("link1", "link1"));
            assert!((principal_moments[0] + 3.5e-8).abs() < 1e-15);
            assert_eq!(projected[0], 0.0);
            assert!((projected[1] - 2.00001e-3).abs() < 1e-15);
            assert!((projected[2] - 2.00001e-3).abs() < 1e-15);
            assert!((change - 14.25f64.sqrt() * 1e-8).abs() < 1e-15, "{change}");
            assert!((raised_to - 2.00001e-12).abs() < 1e-20);
        }
        other => panic!("{other:?}"),
    }
    let i = model
        .body_inertia(model.body_id("link1").unwrap())
        .unwrap()
        .rotational_inertia_at_com;
    let expected = r.matrix()
        * Matrix3::from_diagonal(&Vector3::new(2.00001e-12, 2.00001e-3, 2.00001e-3))
        * r.matrix().transpose();
    assert!((i - expected).amax() < 1e-14, "{i} vs {expected}");
    // With no tolerance, the inertia is refused as before.
    let e = load(
        "cad_strict",
        &text,
        &LoadOptions::fixed_base().with_inertia_tolerance(InertiaTolerance::strict()),
    )
    .unwrap_err();
    assert!(
        matches!(&e, RobotError::InertiaNotPositiveDefinite { link, min_eigenvalue, .. }
            if link == "link1" && (*min_eigenvalue + 3.5e-8).abs() < 1e-15),
        "{e:?}"
    );
}

#[test]
fn inertia_far_from_physical_is_refused() {
    // -1e-4 on moments of 1e-3: beyond max(1e-7, 1e-3 * 1e-3).
    let (inertia, _) = rotated_inertia([-1e-4, 1e-3, 1e-3]);
    let text = robot(&[
        r#"<link name="base"/>"#.to_owned(),
        link("link1", "0.8", "0.12 0 0", &inertia, ""),
        joint("j1", "revolute", "base", "link1", "0 0 1", ""),
    ]);
    let e = load("far", &text, &LoadOptions::fixed_base()).unwrap_err();
    assert!(
        matches!(&e, RobotError::InertiaNotPositiveDefinite { link, .. } if link == "link1"),
        "{e:?}"
    );
    // On a fixed link, hafo-dynamics refuses it (naming the link).
    let text = robot(&[
        body("base"),
        link("plate", "0.8", "0 0 0", &inertia, ""),
        joint("weld", "fixed", "base", "plate", "1 0 0", ""),
    ]);
    let e = load("far_fixed", &text, &LoadOptions::default()).unwrap_err();
    assert!(
        matches!(&e, RobotError::Model(ModelError::InertiaNotPositiveDefinite { body, .. }) if body == "plate"),
        "{e:?}"
    );
}

#[test]
fn triangle_inequality_violations_are_kept_or_projected() {
    // Positive definite, but 0.05 > 0.01 + 0.01: physically impossible, kept as written (Pinocchio does).
    let text = robot(&[
        r#"<link name="base"/>"#.to_owned(),
        link("arm", "1", "0.1 0 0", "0.01 0 0 0.01 0 0.05", ""),
        joint("j", "revolute", "base", "arm", "0 0 1", ""),
    ]);
    let (model, report) = load("triangle", &text, &LoadOptions::fixed_base()).unwrap();
    assert!(matches!(&report.items[..],
        [Tolerated::TriangleInequalityKept { link, excess, .. }] if link == "arm" && (excess - 0.03).abs() < 1e-15));
    assert!(!report.changes_dynamics());
    let arm = model.body_inertia(model.body_id("arm").unwrap()).unwrap();
    assert_eq!(arm.rotational_inertia_at_com[(2, 2)], 0.05);
    // A rounding-size violation is projected on request, onto the face λ3 = λ1 + λ2.
    let text = robot(&[
        r#"<link name="base"/>"#.to_owned(),
        link("arm", "1", "0.1 0 0", "0.01 0 0 0.01 0 0.020003", ""),
        joint("j", "revolute", "base", "arm", "0 0 1", ""),
    ]);
    let tolerance = InertiaTolerance {
        project_triangle: true,
        ..InertiaTolerance::default()
    };
    let (model, report) = load(
        "triangle_projected",
        &text,
        &LoadOptions::fixed_base().with_inertia_tolerance(tolerance),
    )
    .unwrap();
    assert_eq!(kinds(&report), ["triangle_inequality_projected"]);
    let i = model
        .body_inertia(model.body_id("arm").unwrap())
        .unwrap()
        .rotational_inertia_at_com;
    assert!((i[(2, 2)] - i[(0, 0)] - i[(1, 1)]).abs() < 1e-15);
    assert!((i[(2, 2)] - 0.020002).abs() < 1e-12, "{i}");
}

#[test]
fn massive_rod_is_regularised_but_a_massive_point_mass_is_refused() {
    let text = robot(&[
        r#"<link name="base"/>"#.to_owned(),
        link("rod", "1", "0.1 0 0", "0 0 0 0.01 0 0.01", ""),
        joint("j", "revolute", "base", "rod", "0 0 1", ""),
    ]);
    let (model, report) = load("rod", &text, &LoadOptions::fixed_base()).unwrap();
    assert_eq!(kinds(&report), ["singular_inertia_regularised"]);
    assert!((min_moment(&model, "rod") - 1e-11).abs() < 1e-20);
    let text = robot(&[
        r#"<link name="base"/>"#.to_owned(),
        link("bob", "1", "0.1 0 0", "0 0 0 0 0 0", ""),
        joint("j", "revolute", "base", "bob", "0 0 1", ""),
    ]);
    let e = load("bob", &text, &LoadOptions::fixed_base()).unwrap_err();
    assert!(
        matches!(&e, RobotError::InertiaNotPositiveDefinite { link, min_eigenvalue, .. } if link == "bob" && *min_eigenvalue == 0.0),
        "{e:?}"
    );
    // A point mass welded to a body with rotational inertia is fine (the merged body is positive definite).
    let text = robot(&[
        body("base"),
        link("bob", "1", "0.1 0 0", "0 0 0 0 0 0", ""),
        body("tip"),
        joint("j", "revolute", "base", "bob", "0 0 1", ""),
        joint("w", "fixed", "bob", "tip", "1 0 0", ""),
    ]);
    let (_, report) = load("bob_welded", &text, &LoadOptions::default()).unwrap();
    assert!(report.is_empty(), "{report}");
}

#[test]
fn massless_moving_leaf_is_refused_with_the_joint_named() {
    // Pinocchio builds it, but its mass matrix is singular (its ABA returns NaN): refused here.
    let text = robot(&[
        body("base"),
        r#"<link name="camera"/>"#.to_owned(),
        joint("camera_pan", "continuous", "base", "camera", "0 0 1", ""),
    ]);
    let e = load("massless_leaf", &text, &LoadOptions::default()).unwrap_err();
    assert!(
        matches!(&e, RobotError::Model(ModelError::MasslessSubtree { joint }) if joint == "camera_pan"),
        "{e:?}"
    );
    // A massless link inside the tree (a universal joint's cross) is fine.
    let text = robot(&[
        body("base"),
        r#"<link name="cross"/>"#.to_owned(),
        body("leg"),
        joint("hip_x", "revolute", "base", "cross", "1 0 0", ""),
        joint("hip_y", "revolute", "cross", "leg", "0 1 0", ""),
    ]);
    let (model, report) = load("cross", &text, &LoadOptions::default()).unwrap();
    assert_eq!(model.nv, 8);
    assert!(report.is_empty(), "{report}");
}

#[test]
fn mimic_joints_stay_independent_and_are_reported() {
    let text = robot(&[
        body("base"),
        body("a"),
        body("b"),
        body("c"),
        joint("j", "revolute", "base", "a", "0 0 1", ""),
        joint(
            "follower",
            "revolute",
            "a",
            "b",
            "0 1 0",
            r#"<mimic joint="j" multiplier="-1" offset="0.2"/>"#,
        ),
        joint(
            "orphan",
            "revolute",
            "b",
            "c",
            "0 1 0",
            r#"<mimic joint="ghost"/>"#,
        ),
    ]);
    let (model, report) = load("mimic", &text, &LoadOptions::fixed_base()).unwrap();
    assert_eq!(model.nv, 3);
    assert_eq!(
        report.items,
        [
            Tolerated::MimicIndependent {
                joint: "follower".into(),
                mimicked: "j".into(),
                mimicked_exists: true
            },
            Tolerated::MimicIndependent {
                joint: "orphan".into(),
                mimicked: "ghost".into(),
                mimicked_exists: false
            }
        ]
    );
}

#[test]
fn world_root_continuous_and_prismatic_joints() {
    let text = robot(&[
        r#"<link name="world"/>"#.to_owned(),
        body("base_link"),
        body("wheel"),
        body("slider"),
        r#"<joint name="world_joint" type="fixed"><parent link="world"/><child link="base_link"/></joint>"#
            .to_owned(),
        joint("spin", "continuous", "base_link", "wheel", "0 1 0", ""),
        joint("slide", "prismatic", "wheel", "slider", "1 0 0", ""),
    ]);
    let (model, report) = load("world_root", &text, &LoadOptions::fixed_base()).unwrap();
    assert!(report.is_empty(), "{report}");
    assert_eq!((model.nq, model.nv), (2, 2));
    for frame in ["universe", "world", "world_joint", "base_link"] {
        let f = model.frame(model.frame_id(frame).unwrap()).unwrap();
        assert_eq!(f.body.0, 0, "{frame} is on the world");
    }
    let spin = model.joint(model.joint_id("spin").unwrap()).unwrap();
    assert!(matches!(spin.kind, JointKind::Continuous { .. }));
}

#[test]
fn floating_planar_and_spherical_joints_are_typed_errors() {
    for kind in ["floating", "planar", "spherical"] {
        let text = robot(&[
            body("a"),
            body("b"),
            joint("j", kind, "a", "b", "0 0 1", ""),
        ]);
        let e = load(kind, &text, &LoadOptions::default()).unwrap_err();
        assert!(
            matches!(&e, RobotError::UnsupportedJointType { joint, kind: k } if joint == "j" && k == kind),
            "{e:?}"
        );
    }
}
