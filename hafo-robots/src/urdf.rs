//! URDF text → [`RobotDescription`] with urdf-rs, and the one-call loaders URDF → `Model`.
//!
//! urdf-rs is stricter than urdfdom (the parser behind Pinocchio and ROS) on elements the model never uses,
//! e.g. it refuses a `<texture/>` without `filename` inside a `<material>` ("missing field `filename`"),
//! which urdfdom accepts. So the text goes through a small pre-pass first ([`tolerant_prepass`]): the
//! document is read as XML (with RustyXML, the reader urdf-rs itself uses), the elements the model does not use
//! are removed and counted (`<visual>`, `<material>`, `<transmission>`, `<gazebo>`, `<calibration>`,
//! `<safety_controller>`, anything not URDF), collisions urdfdom cannot read are dropped, incomplete
//! `<inertial>`s are completed as urdfdom reads them, and the rest is handed to urdf-rs unchanged. Every
//! such change is a [`Tolerated`] entry of the returned [`LoadReport`].

use std::path::Path;

use hafo_dynamics::Model;
use xml::{Element, Xml};

use crate::assemble::LoadOptions;
use crate::description::{
    CollisionDescription, InertialDescription, JointDescription, JointType, LimitDescription,
    LinkDescription, MimicDescription, Origin, RobotDescription, Shape,
};
use crate::error::RobotError;
use crate::report::{LoadReport, Tolerated};

/// Parses URDF text into a description (no model yet). Only XML and URDF schema errors and unsupported joint
/// types are reported here; [`RobotDescription::validate`] does the numeric and structural checks. What the
/// parser tolerated is dropped; [`parse_urdf_str_with_report`] returns it.
pub fn parse_urdf_str(xml: &str) -> Result<RobotDescription, RobotError> {
    parse_urdf_str_with_report(xml).map(|(d, _)| d)
}

/// [`parse_urdf_str`], and the report of what the pre-pass skipped, dropped or completed and of the mimic
/// joints (kept independent).
pub fn parse_urdf_str_with_report(xml: &str) -> Result<(RobotDescription, LoadReport), RobotError> {
    let mut report = LoadReport::new();
    let cleaned = tolerant_prepass(xml, &mut report)?;
    let robot = urdf_rs::read_from_string(&cleaned).map_err(|e| RobotError::Parse {
        message: e.to_string(),
    })?;
    let description = from_urdf_rs(&robot)?;
    for joint in &description.joints {
        if let Some(m) = &joint.mimic {
            report.push(Tolerated::MimicIndependent {
                joint: joint.name.clone(),
                mimicked: m.joint.clone(),
                mimicked_exists: description.moving_joint_names().any(|name| name == m.joint),
            });
        }
    }
    Ok((description, report))
}

/// Reads and parses a URDF file (see [`parse_urdf_str`]).
pub fn parse_urdf_file(path: impl AsRef<Path>) -> Result<RobotDescription, RobotError> {
    parse_urdf_file_with_report(path).map(|(d, _)| d)
}

/// Reads and parses a URDF file, with the report (see [`parse_urdf_str_with_report`]).
pub fn parse_urdf_file_with_report(
    path: impl AsRef<Path>,
) -> Result<(RobotDescription, LoadReport), RobotError> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|e| RobotError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    parse_urdf_str_with_report(&text)
}

/// URDF text → `Model` (parse, validate, build).
pub fn load_urdf_str(xml: &str, options: &LoadOptions) -> Result<Model, RobotError> {
    load_urdf_str_with_report(xml, options).map(|(m, _)| m)
}

/// URDF text → `Model`, with the [`LoadReport`] of everything tolerated on the way (parsing, then building).
///
/// ```
/// // A Gazebo-style quadruped root: a 1e-6 kg `base` with zero inertia welded to the real trunk.
/// let urdf = r#"<robot name="dog">
///   <link name="base"><inertial><mass value="1e-6"/>
///     <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>
///   <joint name="floating_base" type="fixed"><parent link="base"/><child link="trunk"/></joint>
///   <link name="trunk"><inertial><mass value="5"/>
///     <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.05" iyz="0" izz="0.06"/></inertial></link>
/// </robot>"#;
/// let (model, report) =
///     hafo_robots::load_urdf_str_with_report(urdf, &hafo_robots::LoadOptions::default()).unwrap();
/// assert_eq!(model.nv, 6);
/// assert!(report.is_empty()); // merged with the trunk, the root body is an ordinary one
/// ```
pub fn load_urdf_str_with_report(
    xml: &str,
    options: &LoadOptions,
) -> Result<(Model, LoadReport), RobotError> {
    let (description, mut report) = parse_urdf_str_with_report(xml)?;
    let (model, built) = description.build_model_with_report(options)?;
    report.extend(built);
    Ok((model, report))
}

/// URDF file → `Model` (read, parse, validate, build).
pub fn load_urdf_file(path: impl AsRef<Path>, options: &LoadOptions) -> Result<Model, RobotError> {
    load_urdf_file_with_report(path, options).map(|(m, _)| m)
}

/// URDF file → `Model`, with the [`LoadReport`] (see [`load_urdf_str_with_report`]).
pub fn load_urdf_file_with_report(
    path: impl AsRef<Path>,
    options: &LoadOptions,
) -> Result<(Model, LoadReport), RobotError> {
    let (description, mut report) = parse_urdf_file_with_report(path)?;
    let (model, built) = description.build_model_with_report(options)?;
    report.extend(built);
    Ok((model, report))
}

/// Why the model does not need a URDF element that is skipped.
fn unused_element(parent: &str, name: &str) -> Option<&'static str> {
    Some(match (parent, name) {
        ("robot", "material") => "materials only colour visual geometry",
        ("robot", "transmission") => {
            "transmissions are not modelled: every moving joint is directly actuated"
        }
        ("robot", "gazebo") => "simulator-specific extension",
        ("robot", "ros2_control") => "controller configuration, not part of the model",
        ("link", "visual") => "visual geometry is not part of the model",
        ("joint", "calibration") => "calibration is not used by the model",
        ("joint", "safety_controller") => "soft limits are not used by the model",
        _ => return None,
    })
}

/// The elements kept under each parent (the rest is skipped, as unused or as unknown).
fn kept_element(parent: &str, name: &str) -> bool {
    matches!(
        (parent, name),
        ("robot", "link" | "joint")
            | ("link", "inertial" | "collision")
            | (
                "joint",
                "origin" | "parent" | "child" | "axis" | "limit" | "dynamics" | "mimic"
            )
            | ("inertial", "origin" | "mass" | "inertia")
            | ("collision", "origin" | "geometry")
    )
}

/// A name for messages: the element's name, with its namespace in braces when it has one.
fn display_name(e: &Element) -> String {
    match &e.ns {
        Some(ns) => format!("{{{ns}}}{}", e.name),
        None => e.name.clone(),
    }
}

/// Keeps the children of `e` that the model reads (recursing into links, joints, inertials and collisions)
/// and counts the others in `report`. Elements in a namespace other than the document's (`ns`, the
/// `<robot>`'s, normally none) are not URDF: left-over xacro, vendor extensions.
fn prune(e: &mut Element, ns: &Option<String>, report: &mut LoadReport) {
    let parent = e.name.clone();
    let link = e.get_attribute("name", None).unwrap_or_default().to_owned();
    let mut collision_index = 0;
    let children = std::mem::take(&mut e.children);
    for child in children {
        let Xml::ElementNode(mut c) = child else {
            e.children.push(child);
            continue;
        };
        let foreign = c.ns != *ns;
        if foreign || !kept_element(&parent, &c.name) {
            let reason = if !foreign {
                unused_element(&parent, &c.name)
            } else {
                None
            };
            report.count_skipped(&display_name(&c), &parent, reason);
            continue;
        }
        match c.name.as_str() {
            "collision" => {
                let index = collision_index;
                collision_index += 1;
                prune(&mut c, ns, report);
                if let Some(reason) = unreadable_collision(&mut c, report) {
                    report.push(Tolerated::DroppedCollision {
                        link: link.clone(),
                        index,
                        reason,
                    });
                    continue;
                }
            }
            "inertial" => {
                prune(&mut c, ns, report);
                complete_inertial(&mut c, &link, report);
            }
            "link" | "joint" => prune(&mut c, ns, report),
            _ => {}
        }
        e.children.push(Xml::ElementNode(c));
    }
}

/// Why urdfdom could not read this `<collision>` (then it is dropped), or `None`. Keeps only the first shape
/// of its `<geometry>`, as urdfdom reads it.
fn unreadable_collision(collision: &mut Element, report: &mut LoadReport) -> Option<String> {
    let ns = collision.ns.clone();
    let Some(geometry) = collision.children.iter_mut().find_map(|c| match c {
        Xml::ElementNode(g) if g.name == "geometry" => Some(g),
        _ => None,
    }) else {
        return Some("no <geometry>".to_owned());
    };
    let mut shapes = 0;
    geometry.children.retain(|c| match c {
        Xml::ElementNode(s) => {
            shapes += 1;
            if shapes > 1 {
                report.count_skipped(
                    &display_name(s),
                    "geometry",
                    Some("only the first shape of a <geometry> is read (as urdfdom does)"),
                );
            }
            shapes == 1
        }
        _ => true,
    });
    let Some(shape) = geometry.children.iter().find_map(|c| match c {
        Xml::ElementNode(s) => Some(s),
        _ => None,
    }) else {
        return Some("empty <geometry>".to_owned());
    };
    let required: &[&str] = match (shape.ns != ns, shape.name.as_str()) {
        (false, "box") => &["size"],
        (false, "sphere") => &["radius"],
        (false, "cylinder" | "capsule") => &["radius", "length"],
        (false, "mesh") => &["filename"],
        _ => return Some(format!("unknown geometry <{}>", display_name(shape))),
    };
    if let Some(a) = required
        .iter()
        .find(|a| shape.get_attribute(a, None).is_none())
    {
        return Some(format!("<{}> without `{a}`", shape.name));
    }
    // Numbers urdfdom cannot read make it drop the collision too.
    let vector = |a: &str| matches!(a, "size" | "scale");
    required
        .iter()
        .copied()
        .filter(|a| *a != "filename")
        .chain((shape.name == "mesh").then_some("scale"))
        .find_map(|a| {
            let value = shape.get_attribute(a, None)?;
            let numbers: Vec<Option<f64>> = value
                .split_whitespace()
                .map(|x| x.parse::<f64>().ok())
                .collect();
            let expected = if vector(a) { 3 } else { 1 };
            let readable = numbers.len() == expected && numbers.iter().all(Option::is_some);
            (!readable)
                .then(|| format!("<{}> {a} `{value}` is not {expected} number(s)", shape.name))
        })
}

/// Completes an `<inertial>` as urdfdom reads an incomplete one: without `<mass value>` the link is massless
/// (urdfdom stops there, so the rotational inertia is zero too); without `<inertia>` or with one of its six
/// attributes missing, the rotational inertia is zero and the mass is kept.
fn complete_inertial(inertial: &mut Element, link: &str, report: &mut LoadReport) {
    const ENTRIES: [&str; 6] = ["ixx", "ixy", "ixz", "iyy", "iyz", "izz"];
    let has_mass = inertial.children.iter().any(|c| {
        matches!(c, Xml::ElementNode(m) if m.name == "mass" && m.get_attribute("value", None).is_some())
    });
    let inertia = inertial.children.iter().find_map(|c| match c {
        Xml::ElementNode(i) if i.name == "inertia" => Some(i),
        _ => None,
    });
    let missing_entry = match inertia {
        None => Some("<inertia>".to_owned()),
        Some(i) => ENTRIES
            .iter()
            .find(|a| i.get_attribute(a, None).is_none())
            .map(|a| format!("<inertia> attribute `{a}`")),
    };
    if has_mass && missing_entry.is_none() {
        return;
    }
    if has_mass {
        report.push(Tolerated::IncompleteInertial {
            link: link.to_owned(),
            missing: missing_entry.unwrap_or_default(),
            used: "zero rotational inertia, the mass as written",
        });
    } else {
        report.push(Tolerated::IncompleteInertial {
            link: link.to_owned(),
            missing: "<mass value>".to_owned(),
            used: "a massless link (mass 0, zero rotational inertia)",
        });
    }
    inertial.children.retain(|c| {
        !matches!(c, Xml::ElementNode(e) if e.name == "inertia" || (!has_mass && e.name == "mass"))
    });
    if !has_mass {
        inertial.children.push(Xml::ElementNode(Element::new(
            "mass".to_owned(),
            None,
            vec![("value".to_owned(), None, "0".to_owned())],
        )));
    }
    inertial.children.push(Xml::ElementNode(Element::new(
        "inertia".to_owned(),
        None,
        ENTRIES.map(|a| (a.to_owned(), None, "0".to_owned())),
    )));
}

/// The tolerant pre-pass: parses the XML, keeps what the model reads (see the module docs), reports the rest,
/// and writes the document back for urdf-rs.
pub(crate) fn tolerant_prepass(text: &str, report: &mut LoadReport) -> Result<String, RobotError> {
    let mut root: Element = text
        .parse()
        .map_err(|e: xml::BuilderError| RobotError::Parse {
            message: e.to_string(),
        })?;
    if root.name != "robot" {
        return Err(RobotError::Parse {
            message: format!("the root element is <{}>, not <robot>", display_name(&root)),
        });
    }
    let ns = root.ns.clone();
    prune(&mut root, &ns, report);
    Ok(root.to_string())
}

/// Converts urdf-rs's structures, keeping every number as parsed.
fn from_urdf_rs(robot: &urdf_rs::Robot) -> Result<RobotDescription, RobotError> {
    let links = robot.links.iter().map(link_from_urdf_rs).collect();
    let joints = robot
        .joints
        .iter()
        .map(joint_from_urdf_rs)
        .collect::<Result<Vec<_>, _>>()?;
    Ok(RobotDescription {
        name: robot.name.clone(),
        links,
        joints,
    })
}

/// A urdf-rs pose as an [`Origin`].
fn origin(pose: &urdf_rs::Pose) -> Origin {
    Origin {
        xyz: pose.xyz.0,
        rpy: pose.rpy.0,
    }
}

/// One link: inertial (urdf-rs gives zeros when it is absent) and collision shapes.
fn link_from_urdf_rs(link: &urdf_rs::Link) -> LinkDescription {
    let i = &link.inertial.inertia;
    let inertial = InertialDescription {
        origin: origin(&link.inertial.origin),
        mass: link.inertial.mass.value,
        inertia: [i.ixx, i.ixy, i.ixz, i.iyy, i.iyz, i.izz],
    };
    let collisions = link
        .collision
        .iter()
        .map(|c| CollisionDescription {
            origin: origin(&c.origin),
            shape: match &c.geometry {
                urdf_rs::Geometry::Sphere { radius } => Shape::Sphere { radius: *radius },
                urdf_rs::Geometry::Box { size } => Shape::Box { size: size.0 },
                urdf_rs::Geometry::Cylinder { radius, length } => Shape::Cylinder {
                    radius: *radius,
                    length: *length,
                },
                urdf_rs::Geometry::Capsule { radius, length } => Shape::Capsule {
                    radius: *radius,
                    length: *length,
                },
                urdf_rs::Geometry::Mesh { filename, scale } => Shape::Mesh {
                    filename: filename.clone(),
                    scale: scale.map_or([1.0, 1.0, 1.0], |s| s.0),
                },
            },
        })
        .collect();
    LinkDescription {
        name: link.name.clone(),
        inertial,
        collisions,
    }
}

/// One joint. Fixed joints get a canonical axis and zero limits (URDF ignores them there).
fn joint_from_urdf_rs(joint: &urdf_rs::Joint) -> Result<JointDescription, RobotError> {
    let joint_type = match joint.joint_type {
        urdf_rs::JointType::Fixed => JointType::Fixed,
        urdf_rs::JointType::Revolute => JointType::Revolute,
        urdf_rs::JointType::Continuous => JointType::Continuous,
        urdf_rs::JointType::Prismatic => JointType::Prismatic,
        urdf_rs::JointType::Floating => return Err(unsupported(joint, "floating")),
        urdf_rs::JointType::Planar => return Err(unsupported(joint, "planar")),
        urdf_rs::JointType::Spherical => return Err(unsupported(joint, "spherical")),
    };
    let fixed = joint_type == JointType::Fixed;
    let (axis, limit, damping, friction) = if fixed {
        ([1.0, 0.0, 0.0], LimitDescription::default(), 0.0, 0.0)
    } else {
        let l = &joint.limit;
        let dynamics = joint.dynamics.as_ref();
        (
            joint.axis.xyz.0,
            LimitDescription {
                lower: l.lower,
                upper: l.upper,
                effort: l.effort,
                velocity: l.velocity,
            },
            dynamics.map_or(0.0, |d| d.damping),
            dynamics.map_or(0.0, |d| d.friction),
        )
    };
    let mimic = match (&joint.mimic, fixed) {
        (Some(m), false) => Some(MimicDescription {
            joint: m.joint.clone(),
            multiplier: m.multiplier.unwrap_or(1.0),
            offset: m.offset.unwrap_or(0.0),
        }),
        _ => None,
    };
    Ok(JointDescription {
        name: joint.name.clone(),
        joint_type,
        parent: joint.parent.link.clone(),
        child: joint.child.link.clone(),
        origin: origin(&joint.origin),
        axis,
        limit,
        damping,
        friction,
        mimic,
    })
}

/// The error for a URDF joint type without a model here.
fn unsupported(joint: &urdf_rs::Joint, kind: &str) -> RobotError {
    RobotError::UnsupportedJointType {
        joint: joint.name.clone(),
        kind: kind.to_owned(),
    }
}
