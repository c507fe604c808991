//! Tests of the MJCF export: the G1 and H1-2 written and parsed back, element by element.

use super::text::{esc, num};
use super::*;
use crate::error::RobotError;
use hafo_dynamics::sim::{shapes::g1_extra_shapes, Environment, SimConfig};
use hafo_dynamics::sim::{ConeKind, Shape, SimModel};
use hafo_dynamics::{JointKind, Model};
use nalgebra::{Matrix3, UnitQuaternion, Vector3};

/// The G1 as our examples simulate it: foot spheres, shoulder cylinders and our primitive shapes.
fn g1_sim() -> SimModel {
    let g1 = crate::g1_29dof();
    let mut sim = SimModel::new(
        g1.model.clone(),
        Environment::flat_ground(1.0),
        SimConfig::default(),
        1.0,
    )
    .unwrap();
    for s in g1_extra_shapes(&sim.model, 1.0) {
        sim = sim.with_shape(s).unwrap();
    }
    for j in &g1.joints {
        let g = j.comparison_gains;
        sim.set_gains(&j.name, g.kp, g.kd).unwrap();
        sim.set_default_target(&j.name, j.default_position).unwrap();
    }
    sim
}

/// One element of a parsed document: its tag, attributes and children.
#[derive(Debug)]
struct Element {
    tag: String,
    attrs: Vec<(String, String)>,
    children: Vec<Element>,
}

impl Element {
    fn attr(&self, name: &str) -> Option<&str> {
        self.attrs
            .iter()
            .find(|(k, _)| k == name)
            .map(|(_, v)| v.as_str())
    }

    fn numbers(&self, name: &str) -> Vec<f64> {
        self.attr(name)
            .map(|v| v.split_whitespace().map(|x| x.parse().unwrap()).collect())
            .unwrap_or_default()
    }

    fn all<'a>(&'a self, tag: &str, out: &mut Vec<&'a Element>) {
        if self.tag == tag {
            out.push(self);
        }
        for c in &self.children {
            c.all(tag, out);
        }
    }

    fn child(&self, tag: &str) -> Option<&Element> {
        self.children.iter().find(|c| c.tag == tag)
    }
}

/// A tiny XML reader for the exporter's own output (elements, double-quoted attributes, comments):
/// panics on anything malformed, such as an unclosed or mismatched tag.
fn parse(xml: &str) -> Element {
    let mut stack = vec![Element {
        tag: "#document".into(),
        attrs: vec![],
        children: vec![],
    }];
    let mut rest = xml;
    while let Some(start) = rest.find('<') {
        assert!(
            rest[..start].trim().is_empty(),
            "text outside tags: {}",
            &rest[..start]
        );
        rest = &rest[start..];
        if let Some(r) = rest.strip_prefix("<!--") {
            let end = r.find("-->").expect("unterminated comment");
            rest = &r[end + 3..];
            continue;
        }
        let end = rest.find('>').expect("unterminated tag");
        let tag = &rest[1..end];
        rest = &rest[end + 1..];
        if let Some(name) = tag.strip_prefix('/') {
            let done = stack.pop().unwrap();
            assert_eq!(done.tag, name, "mismatched closing tag");
            stack.last_mut().unwrap().children.push(done);
            continue;
        }
        let self_closing = tag.ends_with('/');
        let tag = tag.trim_end_matches('/');
        let (name, mut attrs_text) = tag.split_once(' ').unwrap_or((tag, ""));
        let mut attrs = Vec::new();
        loop {
            attrs_text = attrs_text.trim_start();
            if attrs_text.is_empty() {
                break;
            }
            let (key, after) = attrs_text
                .split_once("=\"")
                .expect("attribute without value");
            let (value, after) = after.split_once('"').expect("unterminated attribute");
            assert!(
                !attrs.iter().any(|(k, _)| k == key),
                "repeated attribute {key}"
            );
            attrs.push((key.trim().to_string(), value.to_string()));
            attrs_text = after;
        }
        let e = Element {
            tag: name.to_string(),
            attrs,
            children: vec![],
        };
        if self_closing {
            stack.last_mut().unwrap().children.push(e);
        } else {
            stack.push(e);
        }
    }
    assert!(rest.trim().is_empty());
    assert_eq!(stack.len(), 1, "unclosed elements");
    let mut doc = stack.pop().unwrap();
    assert_eq!(doc.children.len(), 1, "one root element");
    doc.children.pop().unwrap()
}

fn quat_matrix(q: &[f64]) -> Matrix3<f64> {
    let q = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[0], q[1], q[2], q[3]));
    *q.to_rotation_matrix().matrix()
}

#[test]
fn g1_export_parses_back_with_every_body_joint_and_shape_once() {
    let sim = g1_sim();
    let xml = to_mjcf(&sim, &MjcfOptions::default()).unwrap();
    let root = parse(&xml);
    assert_eq!(root.tag, "mujoco");
    assert_eq!(root.attr("model"), Some("g1_29dof_rev_1_0"));
    let mut bodies = vec![];
    root.all("body", &mut bodies);
    let model = &sim.model;
    assert_eq!(bodies.len(), model.njoints() - 1);
    for b in model.bodies().iter().skip(1) {
        let n = bodies
            .iter()
            .filter(|e| e.attr("name") == Some(&b.name))
            .count();
        assert_eq!(n, 1, "body {}", b.name);
    }
    let mut joints = vec![];
    root.all("joint", &mut joints);
    let mut free = vec![];
    root.all("freejoint", &mut free);
    assert_eq!(free.len(), 1);
    assert_eq!(free[0].attr("name"), Some("root_joint"));
    // The <default> joint plus one per hinge.
    assert_eq!(joints.len(), 1 + 29);
    for name in model.joint_names().skip(1) {
        let n = joints
            .iter()
            .filter(|e| e.attr("name") == Some(name))
            .count();
        assert_eq!(n, 1, "joint {name}");
    }
    let mut geoms = vec![];
    root.all("geom", &mut geoms);
    // The default geom, the floor and every simulator shape.
    assert_eq!(geoms.len(), 2 + sim.shapes.len());
    for s in &sim.shapes {
        assert_eq!(
            geoms
                .iter()
                .filter(|g| g.attr("name") == Some(&s.name))
                .count(),
            1,
            "{}",
            s.name
        );
    }
    let mut motors = vec![];
    root.all("motor", &mut motors);
    assert_eq!(motors.len(), 1 + 29);
    let mut sites = vec![];
    root.all("site", &mut sites);
    assert!(sites
        .iter()
        .any(|s| s.attr("name") == Some("left_rubber_hand")));
}

#[test]
fn g1_export_keeps_masses_inertias_placements_limits_and_efforts() {
    let sim = g1_sim();
    let model = &sim.model;
    let root = parse(&to_mjcf(&sim, &MjcfOptions::default()).unwrap());
    let mut bodies = vec![];
    root.all("body", &mut bodies);
    // Masses sum to the model's total mass (every link merged into its body).
    let total: f64 = bodies
        .iter()
        .map(|b| b.child("inertial").unwrap().numbers("mass")[0])
        .sum();
    assert!((total - model.total_mass()).abs() < 1e-12, "{total}");
    assert!((total - 33.34114202).abs() < 1e-9);
    for (j, joint) in model.joints().iter().enumerate().skip(1) {
        let body = &model.bodies()[j];
        let e = bodies
            .iter()
            .find(|e| e.attr("name") == Some(&body.name))
            .unwrap();
        // Placement in the parent body (the free-flyer root at the base height).
        let pos = e.numbers("pos");
        let pos = if pos.is_empty() { vec![0.0; 3] } else { pos };
        let mut expected = joint.placement.translation;
        if j == 1 {
            expected.z = 0.8;
        }
        assert_eq!(Vector3::from_column_slice(&pos), expected, "{}", body.name);
        let q = e.numbers("quat");
        let r = if q.is_empty() {
            Matrix3::identity()
        } else {
            quat_matrix(&q)
        };
        assert!(
            (r - joint.placement.rotation).abs().max() < 1e-15,
            "{}",
            body.name
        );
        // Inertia, exactly as the model's.
        let inertial = e.child("inertial").unwrap();
        assert_eq!(inertial.numbers("mass")[0], body.inertia.mass);
        assert_eq!(inertial.numbers("pos"), body.inertia.com.as_slice());
        let i = &body.inertia.rotational_inertia_at_com;
        assert_eq!(
            inertial.numbers("fullinertia"),
            vec![
                i[(0, 0)],
                i[(1, 1)],
                i[(2, 2)],
                i[(0, 1)],
                i[(0, 2)],
                i[(1, 2)]
            ]
        );
        if j == 1 {
            continue;
        }
        // Joint axis and limits.
        let je = e.child("joint").unwrap();
        assert_eq!(je.attr("name"), Some(joint.name.as_str()));
        assert_eq!(je.attr("limited"), Some("true"));
        assert_eq!(
            je.numbers("range"),
            vec![joint.limits.lower, joint.limits.upper]
        );
        let JointKind::Revolute { axis } = &joint.kind else {
            panic!("G1 joints are revolute");
        };
        assert_eq!(je.numbers("axis"), axis.as_slice());
        assert_eq!(je.attr("armature"), None, "no armature in the built-in G1");
    }
    // Motors: gear 1 by default, ctrlrange = effort limit.
    let mut motors = vec![];
    root.all("motor", &mut motors);
    for a in &sim.actuators {
        let m = motors
            .iter()
            .find(|m| m.attr("name") == Some(&a.name))
            .unwrap();
        assert_eq!(m.attr("joint"), Some(a.name.as_str()));
        let e = model.effort_limit()[a.idx_v];
        assert_eq!(m.numbers("ctrlrange"), vec![-e, e]);
    }
}

#[test]
fn shapes_options_pd_and_keyframe_follow_the_simulator() {
    let mut sim = g1_sim();
    sim.config.dt = 0.002;
    sim.config.contact.cone = ConeKind::Pyramidal;
    let knee = sim.model.joint_id("left_knee_joint").unwrap();
    sim.model.set_armature(knee, 0.01).unwrap();
    let options = MjcfOptions::default()
        .with_integrator(MjcfIntegrator::ImplicitFast)
        .with_base_height(0.75);
    let root = parse(&to_mjcf(&sim, &options).unwrap());
    let opt = root.child("option").unwrap();
    assert_eq!(opt.attr("timestep"), Some("0.002"));
    assert_eq!(opt.attr("integrator"), Some("implicitfast"));
    assert_eq!(opt.attr("cone"), Some("pyramidal"));
    assert_eq!(opt.numbers("gravity"), vec![0.0, 0.0, -9.81]);
    let defaults = root.child("default").unwrap();
    let g = defaults.child("geom").unwrap();
    assert_eq!(g.numbers("solref"), vec![0.02, 1.0]);
    assert_eq!(g.numbers("solimp"), vec![0.9, 0.95, 0.001, 0.5, 2.0]);
    assert_eq!(
        (g.attr("contype"), g.attr("conaffinity")),
        (Some("1"), Some("0"))
    );
    let mut joints = vec![];
    root.all("joint", &mut joints);
    let k = joints
        .iter()
        .find(|j| j.attr("name") == Some("left_knee_joint"))
        .unwrap();
    assert_eq!(k.numbers("armature"), vec![0.01]);
    // Foot spheres where the simulator has them; the capsules of our extra shapes with their sizes.
    let mut geoms = vec![];
    root.all("geom", &mut geoms);
    let floor = geoms
        .iter()
        .find(|g| g.attr("name") == Some("floor"))
        .unwrap();
    assert_eq!(floor.attr("type"), Some("plane"));
    assert_eq!(
        (floor.attr("contype"), floor.attr("conaffinity")),
        (Some("0"), Some("1"))
    );
    for s in &sim.shapes {
        let e = geoms
            .iter()
            .find(|g| g.attr("name") == Some(&s.name))
            .unwrap();
        let (kind, size) = match &s.shape {
            Shape::Sphere { radius } => ("sphere", vec![*radius]),
            Shape::Capsule {
                radius,
                half_length,
            } => ("capsule", vec![*radius, *half_length]),
            Shape::Cylinder {
                radius,
                half_length,
            } => ("cylinder", vec![*radius, *half_length]),
            Shape::Box { half_extents } => ("box", half_extents.as_slice().to_vec()),
            Shape::ConvexHull { .. } => unreachable!("no hull on the G1"),
        };
        assert_eq!(e.attr("type"), Some(kind), "{}", s.name);
        assert_eq!(e.numbers("size"), size, "{}", s.name);
        assert_eq!(e.numbers("friction"), vec![1.0, 0.0, 0.0]);
        let pos = e.numbers("pos");
        if !pos.is_empty() {
            assert_eq!(pos, s.body_from_geom.translation.as_slice(), "{}", s.name);
        }
    }
    let foot = geoms
        .iter()
        .find(|g| g.attr("name") == Some("left_ankle_roll_link_0"))
        .unwrap();
    assert_eq!(foot.numbers("pos"), vec![-0.05, 0.025, -0.03]);
    // PD set-up per actuator and the keyframe in MuJoCo's qpos order (G1: document order = model order).
    let custom = root.child("custom").unwrap();
    let kp = custom
        .children
        .iter()
        .find(|c| c.attr("name") == Some("hafo_kp"))
        .unwrap();
    assert_eq!(kp.numbers("data"), sim.default_pd.kp);
    let key = root.child("keyframe").unwrap().child("key").unwrap();
    let qpos = key.numbers("qpos");
    assert_eq!(qpos.len(), sim.model.nq);
    assert_eq!(&qpos[..7], &[0.0, 0.0, 0.75, 1.0, 0.0, 0.0, 0.0]);
    for (a, act) in sim.actuators.iter().enumerate() {
        assert_eq!(qpos[act.idx_q], sim.default_pd.q_target[a]);
    }
}

#[test]
fn h1_2_exports_with_its_hands_and_keyframe_in_document_order() {
    let h1 = crate::h1_2();
    let sim = SimModel::new(
        h1.model.clone(),
        Environment::flat_ground(1.0),
        SimConfig::default(),
        1.0,
    )
    .unwrap();
    let xml = to_mjcf(
        &sim,
        &MjcfOptions::default().with_base_height(h1.default_base_height),
    )
    .unwrap();
    let root = parse(&xml);
    let mut bodies = vec![];
    root.all("body", &mut bodies);
    assert_eq!(bodies.len(), sim.model.njoints() - 1);
    let total: f64 = bodies
        .iter()
        .map(|b| b.child("inertial").map_or(0.0, |i| i.numbers("mass")[0]))
        .sum();
    assert!((total - sim.model.total_mass()).abs() < 1e-9, "{total}");
    let mut motors = vec![];
    root.all("motor", &mut motors);
    assert_eq!(motors.len(), 1 + 51);
    // Parent-child nesting is the model's.
    fn check(e: &Element, parent: usize, model: &Model) {
        for c in e.children.iter().filter(|c| c.tag == "body") {
            let b = model.body_id(c.attr("name").unwrap()).unwrap();
            assert_eq!(model.joints()[b.0].parent.0, parent);
            check(c, b.0, model);
        }
    }
    check(root.child("worldbody").unwrap(), 0, &sim.model);
    let key = root.child("keyframe").unwrap().child("key").unwrap();
    assert_eq!(key.numbers("qpos").len(), sim.model.nq);
}

#[test]
fn bad_values_and_names_are_named() {
    let sim = g1_sim();
    let e = to_mjcf(&sim, &MjcfOptions::default().with_base_height(f64::NAN)).unwrap_err();
    assert!(matches!(e, RobotError::Mjcf { .. }), "{e:?}");
    assert!(e.to_string().contains("base_height"), "{e}");
    let mut twice = sim.clone();
    let copy = twice.shapes[0].clone();
    twice.shapes.push(copy);
    let e = to_mjcf(&twice, &MjcfOptions::default()).unwrap_err();
    assert!(e.to_string().contains("left_ankle_roll_link_0"), "{e}");
    assert!(e.to_string().contains("twice"), "{e}");
}

#[test]
fn names_are_escaped() {
    assert_eq!(esc(r#"a<b>&"c'"#), "a&lt;b&gt;&amp;&quot;c&apos;");
    assert_eq!(num("x", -0.0).unwrap(), "0");
    assert_eq!(num("x", 1e-7).unwrap().parse::<f64>().unwrap(), 1e-7);
    assert!(num("x", f64::INFINITY).is_err());
}
