//! No panic on any input: a proptest mutation harness for the URDF loader.
//!
//! A small but complete URDF document (every joint kind the loader reads, each collision shape, inertials with
//! origins, limits, dynamics, a mimic joint, and the visual/material/transmission/gazebo elements the pre-pass
//! skips) is mutated at random, one to five times per case:
//!
//! * structurally, on an element tree: an attribute removed, added, or given a garbage value (NaN, ±inf, 1e309,
//!   subnormals, huge and negative numbers, hex floats, the wrong number of components, text, very long
//!   digit strings, empty), one number of a vector attribute replaced, an element duplicated, removed,
//!   renamed (to an unknown tag or to another URDF tag) or moved under another element, a joint pointing at
//!   an unknown link, at the root (a cycle) or with parent and child swapped;
//! * textually, on the serialised document: truncated, a span deleted, or XML debris inserted (`<`, `&`,
//!   `]]>`, a NUL, unclosed tags, a stray `</robot>`).
//!
//! Each mutated document is loaded with a free-flyer and with a fixed base. The loader must return a model or a
//! typed [`RobotError`] (with a message); a model that loads must go through forward kinematics and ABA at its
//! neutral configuration and one simulation step on flat ground without panicking (their errors are typed too).
//! A panic is caught with `catch_unwind` and turned into a test failure that prints the offending document.
//! 1024 cases (10 240 with `HAFO_LONG_TESTS` set), about 2 s in the test profile.

mod common;

use std::cell::Cell;
use std::panic::{catch_unwind, AssertUnwindSafe};

use hafo_dynamics::sim::{step, Environment, SimConfig, SimData, SimModel};
use hafo_dynamics::{aba, forward_kinematics, neutral, Data, Model};
use hafo_robots::{load_urdf_str_with_report, parse_urdf_str, LoadOptions, RobotError};
use proptest::prelude::*;
use proptest::test_runner::{Config, TestCaseError, TestRunner};

/// A minimal XML element tree (our own, so that mutations can break what a real XML library would refuse to
/// build).
#[derive(Clone, Debug)]
struct Node {
    name: String,
    attrs: Vec<(String, String)>,
    children: Vec<Node>,
}

fn el(name: &str, attrs: &[(&str, &str)], children: Vec<Node>) -> Node {
    Node {
        name: name.to_owned(),
        attrs: attrs
            .iter()
            .map(|(k, v)| ((*k).to_owned(), (*v).to_owned()))
            .collect(),
        children,
    }
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

impl Node {
    fn write(&self, out: &mut String) {
        out.push('<');
        out.push_str(&self.name);
        for (k, v) in &self.attrs {
            out.push_str(&format!(" {k}=\"{}\"", escape(v)));
        }
        if self.children.is_empty() {
            out.push_str("/>");
            return;
        }
        out.push('>');
        for c in &self.children {
            c.write(out);
        }
        out.push_str(&format!("</{}>", self.name));
    }

    fn xml(&self) -> String {
        let mut s = String::from("<?xml version=\"1.0\"?>\n");
        self.write(&mut s);
        s
    }

    /// Paths (child indices from the root) of every element, depth first; the root is `[]`.
    fn paths(&self) -> Vec<Vec<usize>> {
        let mut out = vec![Vec::new()];
        for (i, c) in self.children.iter().enumerate() {
            for mut p in c.paths() {
                p.insert(0, i);
                out.push(p);
            }
        }
        out
    }

    fn at(&mut self, path: &[usize]) -> &mut Node {
        match path.split_first() {
            None => self,
            Some((&i, rest)) => self.children[i].at(rest),
        }
    }
}

fn inertial(mass: &str, com: &str, moments: [&str; 3]) -> Node {
    el(
        "inertial",
        &[],
        vec![
            el("origin", &[("xyz", com), ("rpy", "0.1 -0.2 0.3")], vec![]),
            el("mass", &[("value", mass)], vec![]),
            el(
                "inertia",
                &[
                    ("ixx", moments[0]),
                    ("ixy", "0.0001"),
                    ("ixz", "0"),
                    ("iyy", moments[1]),
                    ("iyz", "-0.0002"),
                    ("izz", moments[2]),
                ],
                vec![],
            ),
        ],
    )
}

fn collision(shape: Node) -> Node {
    el(
        "collision",
        &[("name", "c")],
        vec![
            el(
                "origin",
                &[("xyz", "0 0 0.05"), ("rpy", "0 1.5708 0")],
                vec![],
            ),
            el("geometry", &[], vec![shape]),
        ],
    )
}

fn link(name: &str, mass: &str, shapes: Vec<Node>) -> Node {
    let mut children = vec![inertial(mass, "0 0.01 -0.1", ["0.02", "0.03", "0.04"])];
    children.push(el(
        "visual",
        &[],
        vec![
            el(
                "geometry",
                &[],
                vec![el("mesh", &[("filename", "package://r/m.stl")], vec![])],
            ),
            el("material", &[("name", "grey")], vec![]),
        ],
    ));
    children.extend(shapes.into_iter().map(collision));
    el("link", &[("name", name)], children)
}

fn joint(name: &str, kind: &str, parent: &str, child: &str, axis: &str, extra: Vec<Node>) -> Node {
    let mut children = vec![
        el(
            "origin",
            &[("xyz", "0 0.1 -0.2"), ("rpy", "0 0 0.5")],
            vec![],
        ),
        el("parent", &[("link", parent)], vec![]),
        el("child", &[("link", child)], vec![]),
        el("axis", &[("xyz", axis)], vec![]),
    ];
    children.extend(extra);
    el("joint", &[("name", name), ("type", kind)], children)
}

fn limit(lower: &str, upper: &str) -> Node {
    el(
        "limit",
        &[
            ("lower", lower),
            ("upper", upper),
            ("effort", "40"),
            ("velocity", "5"),
        ],
        vec![],
    )
}

/// The document every case starts from: a free-floating torso with two arms (revolute, continuous,
/// prismatic, a fixed hand, a mimic joint) and every collision shape.
fn base_document() -> Node {
    let dynamics = || {
        el(
            "dynamics",
            &[("damping", "0.1"), ("friction", "0.05")],
            vec![],
        )
    };
    el(
        "robot",
        &[("name", "mutant")],
        vec![
            el(
                "material",
                &[("name", "grey")],
                vec![el("color", &[("rgba", "0.5 0.5 0.5 1")], vec![])],
            ),
            link(
                "torso",
                "8",
                vec![
                    el("box", &[("size", "0.2 0.3 0.4")], vec![]),
                    el("sphere", &[("radius", "0.05")], vec![]),
                ],
            ),
            link(
                "upper_arm",
                "1.5",
                vec![el(
                    "cylinder",
                    &[("radius", "0.03"), ("length", "0.25")],
                    vec![],
                )],
            ),
            link(
                "forearm",
                "1",
                vec![el(
                    "capsule",
                    &[("radius", "0.02"), ("length", "0.2")],
                    vec![],
                )],
            ),
            link(
                "hand",
                "0.3",
                vec![el(
                    "mesh",
                    &[
                        ("filename", "package://r/hand.stl"),
                        ("scale", "0.001 -0.001 0.001"),
                    ],
                    vec![],
                )],
            ),
            link("wheel", "0.5", vec![]),
            link("slider", "0.4", vec![]),
            link("twin", "0.2", vec![]),
            joint(
                "shoulder",
                "revolute",
                "torso",
                "upper_arm",
                "0 1 0",
                vec![limit("-1.5", "2"), dynamics()],
            ),
            joint(
                "elbow",
                "revolute",
                "upper_arm",
                "forearm",
                "0 0.6 0.8",
                vec![
                    limit("0", "2.5"),
                    el("safety_controller", &[("soft_lower_limit", "0")], vec![]),
                ],
            ),
            joint("wrist_mount", "fixed", "forearm", "hand", "1 0 0", vec![]),
            joint(
                "spin",
                "continuous",
                "torso",
                "wheel",
                "0 0 1",
                vec![dynamics()],
            ),
            joint(
                "lift",
                "prismatic",
                "torso",
                "slider",
                "0 0 1",
                vec![limit("-0.1", "0.2")],
            ),
            joint(
                "follow",
                "revolute",
                "slider",
                "twin",
                "1 0 0",
                vec![
                    limit("-1", "1"),
                    el(
                        "mimic",
                        &[
                            ("joint", "shoulder"),
                            ("multiplier", "-1"),
                            ("offset", "0.1"),
                        ],
                        vec![],
                    ),
                ],
            ),
            el(
                "transmission",
                &[("name", "t")],
                vec![el("type", &[], vec![])],
            ),
            el("gazebo", &[("reference", "hand")], vec![]),
        ],
    )
}

/// Attribute values that real files (or broken tools) produce.
const GARBAGE: &[&str] = &[
    "nan",
    "NaN",
    "-nan",
    "inf",
    "-inf",
    "+infinity",
    "1e308",
    "1e309",
    "-1e309",
    "1e-320",
    "0",
    "-0",
    "-1",
    "-1e-12",
    "1e20",
    "-3.5e-8",
    "abc",
    "",
    " ",
    "1 2",
    "1 2 3 4",
    "0x1p3",
    "1,5",
    "\u{0661}",
    "99999999999999999999999999999999999999999999999999999999999999999999999999999999",
    "1e999999",
    "true",
    "nan nan nan",
    "0 0 0",
    "1e308 1e308 1e308",
    "ghost",
    "torso",
    "world",
    "floating",
    "planar",
    "spherical",
    "revolute",
];

const TAGS: &[&str] = &[
    "link",
    "joint",
    "inertial",
    "inertia",
    "mass",
    "origin",
    "collision",
    "geometry",
    "box",
    "mesh",
    "limit",
    "parent",
    "child",
    "axis",
    "mimic",
    "inertia1",
    "xacro:property",
    "robot",
];

const DEBRIS: &[&str] = &[
    "<",
    "&",
    "]]>",
    "\0",
    "<link name=\"x\">",
    "</robot>",
    "<!--",
    "\"",
    "<joint name=\"j\" type=\"fixed\"><parent link=\"torso\"/><child link=\"torso\"/></joint>",
    "<?xml version=\"1.0\"?>",
    "\u{FEFF}",
];

/// One mutation: what to do, where, and which value.
#[derive(Clone, Debug)]
struct Mutation {
    op: u8,
    target: usize,
    aux: usize,
    value: usize,
}

fn mutation() -> impl Strategy<Value = Mutation> {
    (0u8..14, any::<usize>(), any::<usize>(), any::<usize>()).prop_map(
        |(op, target, aux, value)| Mutation {
            op,
            target,
            aux,
            value,
        },
    )
}

/// The largest index at most `i` that is a char boundary of `s`.
fn boundary(s: &str, i: usize) -> usize {
    let mut i = i.min(s.len());
    while !s.is_char_boundary(i) {
        i -= 1;
    }
    i
}

/// Applies the tree mutations to the base document, then the text mutation (op >= 11) if any.
fn mutate(mutations: &[Mutation]) -> String {
    let mut doc = base_document();
    let mut text_ops = Vec::new();
    for m in mutations {
        if m.op >= 11 {
            text_ops.push(m.clone());
            continue;
        }
        let paths = doc.paths();
        let path = paths[m.target % paths.len()].clone();
        let garbage = GARBAGE[m.value % GARBAGE.len()];
        match m.op {
            // Remove an attribute.
            0 => {
                let n = doc.at(&path);
                if !n.attrs.is_empty() {
                    let k = m.aux % n.attrs.len();
                    n.attrs.remove(k);
                }
            }
            // A garbage value.
            1 => {
                let n = doc.at(&path);
                if !n.attrs.is_empty() {
                    let k = m.aux % n.attrs.len();
                    n.attrs[k].1 = garbage.to_owned();
                }
            }
            // One component of a vector attribute.
            2 => {
                let n = doc.at(&path);
                if !n.attrs.is_empty() {
                    let k = m.aux % n.attrs.len();
                    let mut parts: Vec<String> =
                        n.attrs[k].1.split(' ').map(str::to_owned).collect();
                    let c = m.value % parts.len();
                    parts[c] = GARBAGE[(m.value / 7) % GARBAGE.len()].to_owned();
                    n.attrs[k].1 = parts.join(" ");
                }
            }
            // Duplicate an element (the root gets a duplicated child instead).
            3 => {
                if let Some((&last, parent)) = path.split_last() {
                    let p = doc.at(parent);
                    let copy = p.children[last].clone();
                    p.children.insert(last + 1, copy);
                }
            }
            // Remove an element.
            4 => {
                if let Some((&last, parent)) = path.split_last() {
                    doc.at(parent).children.remove(last);
                }
            }
            // Rename an element.
            5 => doc.at(&path).name = TAGS[m.aux % TAGS.len()].to_owned(),
            // Move an element under another one.
            6 => {
                if let Some((&last, parent)) = path.split_last() {
                    let moved = doc.at(parent).children.remove(last);
                    let paths = doc.paths();
                    let to = paths[m.aux % paths.len()].clone();
                    let dest = doc.at(&to);
                    let at = m.value % (dest.children.len() + 1);
                    dest.children.insert(at, moved);
                }
            }
            // Add an attribute (possibly one that already exists).
            7 => {
                let key = ["name", "xyz", "value", "link", "type", "scale", "foo"][m.aux % 7];
                doc.at(&path)
                    .attrs
                    .push((key.to_owned(), garbage.to_owned()));
            }
            // Re-point a joint: unknown link, the root link (a cycle), or swap parent and child.
            8..=10 => {
                let joints: Vec<usize> = doc
                    .children
                    .iter()
                    .enumerate()
                    .filter(|(_, c)| c.name == "joint")
                    .map(|(i, _)| i)
                    .collect();
                if joints.is_empty() {
                    continue;
                }
                let j = &mut doc.children[joints[m.target % joints.len()]];
                let ends: Vec<usize> = j
                    .children
                    .iter()
                    .enumerate()
                    .filter(|(_, c)| c.name == "parent" || c.name == "child")
                    .map(|(i, _)| i)
                    .collect();
                match m.op {
                    8 if !ends.is_empty() => {
                        let e = &mut j.children[ends[m.aux % ends.len()]];
                        e.attrs = vec![("link".to_owned(), "ghost_link".to_owned())];
                    }
                    9 => {
                        if let Some(c) = j.children.iter_mut().find(|c| c.name == "child") {
                            c.attrs = vec![("link".to_owned(), "torso".to_owned())];
                        }
                    }
                    _ => {
                        for c in &mut j.children {
                            c.name = match c.name.as_str() {
                                "parent" => "child".to_owned(),
                                "child" => "parent".to_owned(),
                                other => other.to_owned(),
                            };
                        }
                    }
                }
            }
            _ => unreachable!("op {}", m.op),
        }
    }
    let mut text = doc.xml();
    for m in text_ops {
        let at = boundary(&text, m.target % (text.len() + 1));
        match m.op {
            // Truncate.
            11 => text.truncate(at),
            // Delete a span.
            12 => {
                let end = boundary(&text, at + m.aux % 64);
                text.replace_range(at..end.max(at), "");
            }
            // Insert debris.
            _ => text.insert_str(at, DEBRIS[m.value % DEBRIS.len()]),
        }
    }
    text
}

/// Runs a loaded model through the code a user would call next; errors are fine, panics are not.
fn exercise(model: &Model) -> String {
    let mut data = Data::new(model);
    let q = neutral(model);
    let fk = forward_kinematics(model, &mut data, q.as_slice()).map(|_| ());
    let zeros = vec![0.0; model.nv];
    let fd = aba(model, &mut data, q.as_slice(), &zeros, &zeros).map(|_| ());
    let sim = match SimModel::new(
        model.clone(),
        Environment::flat_ground(1.0),
        SimConfig::default(),
        1.0,
    ) {
        Ok(sm) => {
            let mut sd = SimData::new(&sm);
            format!(
                "{:?}",
                step(&sm, &mut sd).map(|_| ()).map_err(|e| e.to_string())
            )
        }
        Err(e) => format!("sim build: {e}"),
    };
    format!(
        "fk {:?} aba {:?} sim {sim}",
        fk.map_err(|e| e.to_string()),
        fd.map_err(|e| e.to_string())
    )
}

/// Loads `xml` both ways; returns how many loads gave a model and how many a typed error. `Err` describes a
/// contract violation other than a panic (an error without a message).
fn check(xml: &str) -> Result<(u32, u32), String> {
    let (mut loaded, mut refused) = (0, 0);
    // The description level alone, as verify_dynamics and the tests use it.
    if let Ok(d) = parse_urdf_str(xml) {
        let _ = d.validate();
    }
    for options in [LoadOptions::default(), LoadOptions::fixed_base()] {
        match load_urdf_str_with_report(xml, &options) {
            Ok((model, report)) => {
                for item in &report {
                    if item.to_string().is_empty() {
                        return Err(format!("an empty report entry {item:?}"));
                    }
                }
                let _ = exercise(&model);
                loaded += 1;
            }
            Err(e) => {
                let e: RobotError = e;
                if e.to_string().trim().is_empty() {
                    return Err(format!("an error without a message: {e:?}"));
                }
                refused += 1;
            }
        }
    }
    Ok((loaded, refused))
}

fn panic_message(p: &(dyn std::any::Any + Send)) -> String {
    p.downcast_ref::<&str>()
        .map(|s| (*s).to_owned())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "<non-string panic payload>".to_owned())
}

#[test]
fn the_base_document_loads() {
    let xml = base_document().xml();
    let (model, report) = load_urdf_str_with_report(&xml, &LoadOptions::default()).unwrap();
    // 6 (free flyer) + shoulder, elbow, spin, lift, follow.
    assert_eq!(model.nv, 11);
    assert!(report.iter().any(|t| t.kind() == "mimic_independent"));
    assert!(report.iter().any(|t| t.kind() == "mirrored_mesh"));
    let summary = exercise(&model);
    assert!(summary.starts_with("fk Ok(()) aba Ok(())"), "{summary}");
}

/// Every mutated document loads or is refused with a typed error; nothing panics. The cases must reach both
/// outcomes (some documents load, some are refused), or the harness would be vacuous.
#[test]
fn mutated_urdf_never_panics() {
    let cases = 1024 * common::long_factor();
    let mut runner = TestRunner::new(Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    });
    let (loaded, refused) = (Cell::new(0u32), Cell::new(0u32));
    let result = runner.run(&proptest::collection::vec(mutation(), 1..6), |mutations| {
        let xml = mutate(&mutations);
        match catch_unwind(AssertUnwindSafe(|| check(&xml))) {
            Ok(Ok((l, r))) => {
                loaded.set(loaded.get() + l);
                refused.set(refused.get() + r);
                Ok(())
            }
            Ok(Err(violation)) => Err(TestCaseError::fail(format!(
                "{violation}\n--- input ---\n{xml}"
            ))),
            Err(p) => Err(TestCaseError::fail(format!(
                "the loader panicked: {}\n--- input ---\n{xml}",
                panic_message(p.as_ref())
            ))),
        }
    });
    if let Err(e) = result {
        panic!("{e}");
    }
    let (loaded, refused) = (loaded.get(), refused.get());
    println!("{cases} documents, two loads each: {loaded} models, {refused} typed errors");
    assert!(
        loaded > 0 && refused > 0,
        "the mutations should both break and keep documents ({loaded} loaded, {refused} refused)"
    );
}
