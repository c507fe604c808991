//! Malformed URDFs: each case gets its own error variant, and the message names the element and value.
//! None of them panics.

use hafo_robots::{load_urdf_file, load_urdf_str, LinkRole, LoadOptions, RobotError};

/// A link with a valid inertial.
fn link(name: &str) -> String {
    link_with(name, "1", "0.01 0 0 0.01 0 0.01")
}

/// A link with the given mass and inertia `ixx ixy ixz iyy iyz izz`.
fn link_with(name: &str, mass: &str, inertia: &str) -> String {
    let i: Vec<&str> = inertia.split(' ').collect();
    format!(
        r#"<link name="{name}"><inertial><origin xyz="0 0 0.1" rpy="0 0 0"/><mass value="{mass}"/>
           <inertia ixx="{}" ixy="{}" ixz="{}" iyy="{}" iyz="{}" izz="{}"/></inertial></link>"#,
        i[0], i[1], i[2], i[3], i[4], i[5]
    )
}

/// A revolute joint.
fn joint(name: &str, parent: &str, child: &str) -> String {
    joint_with(name, "revolute", parent, child, "0 0 0.1", "0 0 1")
}

fn joint_with(name: &str, kind: &str, parent: &str, child: &str, xyz: &str, axis: &str) -> String {
    format!(
        r#"<joint name="{name}" type="{kind}"><origin xyz="{xyz}" rpy="0 0 0"/><parent link="{parent}"/>
           <child link="{child}"/><axis xyz="{axis}"/><limit lower="-1" upper="1" effort="10" velocity="3"/></joint>"#
    )
}

fn robot(parts: &[String]) -> String {
    format!("<robot name=\"test\">{}</robot>", parts.concat())
}

fn load(xml: &str) -> Result<hafo_dynamics::Model, RobotError> {
    load_urdf_str(xml, &LoadOptions::default())
}

/// Asserts that the message contains every fragment.
fn names(e: &RobotError, fragments: &[&str]) {
    let msg = e.to_string();
    for f in fragments {
        assert!(msg.contains(f), "message `{msg}` does not name `{f}`");
    }
}

#[test]
fn a_valid_robot_loads() {
    let xml = robot(&[link("a"), link("b"), joint("j", "a", "b")]);
    let m = load(&xml).unwrap();
    assert_eq!((m.nq, m.nv), (8, 7));
}

#[test]
fn bad_xml() {
    let e = load("<robot name=\"x\"><link name=\"a\"></robot>").unwrap_err();
    assert!(matches!(e, RobotError::Parse { .. }), "{e:?}");
    names(&e, &["malformed URDF"]);
    let e = load("this is not xml").unwrap_err();
    assert!(matches!(e, RobotError::Parse { .. }), "{e:?}");
}

#[test]
fn unparsable_number_is_a_parse_error_naming_it() {
    let xml = robot(&[link_with("a", "heavy", "0.01 0 0 0.01 0 0.01")]);
    let e = load(&xml).unwrap_err();
    assert!(matches!(e, RobotError::Parse { .. }), "{e:?}");
}

#[test]
fn missing_parent_link() {
    let xml = robot(&[link("a"), link("b"), joint("j", "ghost", "b")]);
    let e = load(&xml).unwrap_err();
    match &e {
        RobotError::MissingLink { joint, role, link } => {
            assert_eq!(
                (joint.as_str(), *role, link.as_str()),
                ("j", LinkRole::Parent, "ghost")
            )
        }
        other => panic!("{other:?}"),
    }
    names(&e, &["`j`", "parent", "`ghost`"]);
}

#[test]
fn missing_child_link() {
    let xml = robot(&[link("a"), joint("j", "a", "nowhere")]);
    let e = load(&xml).unwrap_err();
    assert!(
        matches!(&e, RobotError::MissingLink { role: LinkRole::Child, link, .. } if link == "nowhere"),
        "{e:?}"
    );
    names(&e, &["child", "`nowhere`"]);
}

#[test]
fn cycle() {
    // a is the root; b -> c -> d -> b is a loop hanging nowhere.
    let xml = robot(&[
        link("a"),
        link("b"),
        link("c"),
        link("d"),
        joint("j2", "b", "c"),
        joint("j3", "c", "d"),
        joint("j4", "d", "b"),
    ]);
    let e = load(&xml).unwrap_err();
    match &e {
        RobotError::Cycle { links } => {
            for l in ["b", "c", "d"] {
                assert!(links.iter().any(|x| x == l), "{links:?}");
            }
            assert!(!links.iter().any(|x| x == "a"));
        }
        other => panic!("{other:?}"),
    }
    names(&e, &["cycle", "b", "c", "d"]);
}

#[test]
fn cycle_through_every_link() {
    let xml = robot(&[
        link("a"),
        link("b"),
        joint("j1", "a", "b"),
        joint("j2", "b", "a"),
    ]);
    let e = load(&xml).unwrap_err();
    assert!(matches!(e, RobotError::Cycle { .. }), "{e:?}");
}

#[test]
fn several_roots() {
    let xml = robot(&[
        link("a"),
        link("b"),
        link("c"),
        link("lonely"),
        joint("j", "a", "b"),
    ]);
    let e = load(&xml).unwrap_err();
    match &e {
        RobotError::SeveralRoots { roots } => assert_eq!(roots, &["a", "c", "lonely"]),
        other => panic!("{other:?}"),
    }
    names(&e, &["root", "a", "c", "lonely"]);
}

#[test]
fn link_with_two_parents() {
    let xml = robot(&[
        link("a"),
        link("b"),
        link("c"),
        joint("j1", "a", "c"),
        joint("j2", "b", "c"),
    ]);
    let e = load(&xml).unwrap_err();
    assert!(
        matches!(&e, RobotError::SeveralParents { link, joints } if link == "c" && joints.len() == 2),
        "{e:?}"
    );
    names(&e, &["`c`", "j1", "j2"]);
}

#[test]
fn floating_and_planar_joints_are_unsupported() {
    for kind in ["floating", "planar", "spherical"] {
        let xml = robot(&[
            link("a"),
            link("b"),
            joint_with("free", kind, "a", "b", "0 0 0", "0 0 1"),
        ]);
        let e = load(&xml).unwrap_err();
        assert!(
            matches!(&e, RobotError::UnsupportedJointType { joint, kind: k } if joint == "free" && k == kind),
            "{e:?}"
        );
        names(&e, &["`free`", kind, "not supported"]);
    }
}

#[test]
fn unknown_joint_type_names_the_value() {
    let xml = robot(&[
        link("a"),
        link("b"),
        joint_with("j", "hinge", "a", "b", "0 0 0", "0 0 1"),
    ]);
    let e = load(&xml).unwrap_err();
    assert!(matches!(e, RobotError::Parse { .. }), "{e:?}");
    names(&e, &["hinge"]);
}

#[test]
fn non_finite_numbers() {
    // NaN mass.
    let xml = robot(&[link_with("a", "NaN", "0.01 0 0 0.01 0 0.01")]);
    let e = load(&xml).unwrap_err();
    assert!(
        matches!(&e, RobotError::NonFinite { element, value } if element.contains("`a`") && value.is_nan()),
        "{e:?}"
    );
    names(&e, &["`a`", "mass", "NaN"]);
    // Infinite joint origin.
    let xml = robot(&[
        link("a"),
        link("b"),
        joint_with("j", "revolute", "a", "b", "0 inf 0", "0 0 1"),
    ]);
    let e = load(&xml).unwrap_err();
    assert!(
        matches!(&e, RobotError::NonFinite { value, .. } if *value == f64::INFINITY),
        "{e:?}"
    );
    names(&e, &["`j`", "origin xyz[1]", "inf"]);
    // NaN inertia entry.
    let xml = robot(&[link_with("a", "1", "0.01 0 NaN 0.01 0 0.01")]);
    let e = load(&xml).unwrap_err();
    names(&e, &["`a`", "inertia", "[2]", "NaN"]);
}

#[test]
fn negative_mass() {
    let xml = robot(&[
        link("a"),
        link_with("b", "-2.5", "0.01 0 0 0.01 0 0.01"),
        joint("j", "a", "b"),
    ]);
    let e = load(&xml).unwrap_err();
    assert!(
        matches!(&e, RobotError::NegativeMass { link, mass } if link == "b" && *mass == -2.5),
        "{e:?}"
    );
    names(&e, &["`b`", "-2.5"]);
}

#[test]
fn inertia_not_positive_definite_on_a_moving_body() {
    let xml = robot(&[
        link("a"),
        link_with("arm", "1", "0.01 0 0 -0.01 0 0.01"),
        joint("j", "a", "arm"),
    ]);
    let e = load(&xml).unwrap_err();
    assert!(
        matches!(&e, RobotError::InertiaNotPositiveDefinite { link, min_eigenvalue, .. } if link == "arm" && *min_eigenvalue < 0.0),
        "{e:?}"
    );
    names(&e, &["`arm`", "positive definite", "-0.01"]);
    // A zero inertia with mass on a moving body is also rejected.
    let xml = robot(&[
        link("a"),
        link_with("arm", "1", "0 0 0 0 0 0"),
        joint("j", "a", "arm"),
    ]);
    assert!(matches!(
        load(&xml).unwrap_err(),
        RobotError::InertiaNotPositiveDefinite { .. }
    ));
    // The free-flyer root is a moving body too.
    let xml = robot(&[
        link_with("base", "1", "0 0 0 0 0 0"),
        link("b"),
        joint("j", "base", "b"),
    ]);
    let e = load(&xml).unwrap_err();
    assert!(
        matches!(&e, RobotError::InertiaNotPositiveDefinite { link, .. } if link == "base"),
        "{e:?}"
    );
    // With a fixed base the root merges into the world: a point mass is fine there.
    assert!(load_urdf_str(&xml, &LoadOptions::fixed_base()).is_ok());
    // An impossible (indefinite) inertia on a merged fixed link is caught by hafo-dynamics, naming the link.
    let xml = robot(&[
        link("base"),
        link_with("plate", "1", "0.01 0.02 0 0.01 0 0.01"),
        joint_with("weld", "fixed", "base", "plate", "0 0 0", "0 0 1"),
    ]);
    let e = load(&xml).unwrap_err();
    assert!(matches!(e, RobotError::Model(_)), "{e:?}");
    names(&e, &["plate", "positive definite"]);
}

#[test]
fn zero_axis() {
    let xml = robot(&[
        link("a"),
        link("b"),
        joint_with("j", "revolute", "a", "b", "0 0 0", "0 0 0"),
    ]);
    let e = load(&xml).unwrap_err();
    assert!(
        matches!(&e, RobotError::ZeroAxis { joint, .. } if joint == "j"),
        "{e:?}"
    );
    names(&e, &["`j`", "zero axis"]);
}

#[test]
fn duplicate_names() {
    let xml = robot(&[link("a"), link("a")]);
    let e = load(&xml).unwrap_err();
    assert!(
        matches!(&e, RobotError::DuplicateLink { name } if name == "a"),
        "{e:?}"
    );
    let xml = robot(&[
        link("a"),
        link("b"),
        link("c"),
        joint("j", "a", "b"),
        joint("j", "a", "c"),
    ]);
    let e = load(&xml).unwrap_err();
    assert!(
        matches!(&e, RobotError::DuplicateJoint { name } if name == "j"),
        "{e:?}"
    );
}

#[test]
fn reversed_limits_and_negative_sizes() {
    let xml = robot(&[
        link("a"),
        link("b"),
        joint("j", "a", "b").replace("lower=\"-1\" upper=\"1\"", "lower=\"2\" upper=\"1\""),
    ]);
    let e = load(&xml).unwrap_err();
    assert!(
        matches!(&e, RobotError::InvalidValue { value, .. } if *value == 2.0),
        "{e:?}"
    );
    names(&e, &["`j`", "lower", "2"]);
    let xml = robot(&[
        r#"<link name="a"><collision><geometry><sphere radius="-0.1"/></geometry></collision></link>"#.to_string(),
    ]);
    let e = load(&xml).unwrap_err();
    assert!(
        matches!(&e, RobotError::InvalidValue { value, .. } if *value == -0.1),
        "{e:?}"
    );
    names(&e, &["`a`", "sphere radius", "-0.1"]);
}

#[test]
fn empty_robot_and_missing_file() {
    let e = load("<robot name=\"nothing\"></robot>").unwrap_err();
    assert!(
        matches!(&e, RobotError::NoLinks { robot } if robot == "nothing"),
        "{e:?}"
    );
    let e = load_urdf_file("/definitely/not/here.urdf", &LoadOptions::default()).unwrap_err();
    assert!(matches!(e, RobotError::Io { .. }), "{e:?}");
    names(&e, &["/definitely/not/here.urdf"]);
}
