//! The compact table format of the built-in robots: one row per link, joint and collision shape, written as
//! `const` Rust data and turned into a [`RobotDescription`] (the same structure the URDF loader produces, so
//! both paths share one model builder).

use crate::description::{
    CollisionDescription, InertialDescription, JointDescription, JointType, LimitDescription,
    LinkDescription, MimicDescription, Origin, RobotDescription, Shape,
};

/// The zero vector (no offset, no rotation).
pub(crate) const Z3: [f64; 3] = [0.0, 0.0, 0.0];
/// Unit x axis.
pub(crate) const X: [f64; 3] = [1.0, 0.0, 0.0];
/// Unit y axis.
pub(crate) const Y: [f64; 3] = [0.0, 1.0, 0.0];
/// Unit z axis.
pub(crate) const Z: [f64; 3] = [0.0, 0.0, 1.0];
/// Negative z axis.
pub(crate) const NEG_Z: [f64; 3] = [0.0, 0.0, -1.0];

/// A link: name, mass (kg), centre of mass (m) and inertial-frame rpy (rad) in the link frame, rotational
/// inertia at the centre of mass `[ixx, ixy, ixz, iyy, iyz, izz]` (kg m^2) in the inertial frame.
pub(crate) struct LinkRow {
    name: &'static str,
    mass: f64,
    com: [f64; 3],
    com_rpy: [f64; 3],
    inertia: [f64; 6],
}

/// A link with mass properties.
pub(crate) const fn link(
    name: &'static str,
    mass: f64,
    com: [f64; 3],
    com_rpy: [f64; 3],
    inertia: [f64; 6],
) -> LinkRow {
    LinkRow {
        name,
        mass,
        com,
        com_rpy,
        inertia,
    }
}

/// A link without mass (sensor mounts and other pure frames).
pub(crate) const fn massless(name: &'static str) -> LinkRow {
    link(name, 0.0, Z3, Z3, [0.0; 6])
}

/// A joint: name, parent and child link, origin xyz (m) / rpy (rad), axis, `[lower, upper, effort, velocity]`.
pub(crate) struct JointRow {
    name: &'static str,
    kind: JointType,
    parent: &'static str,
    child: &'static str,
    xyz: [f64; 3],
    rpy: [f64; 3],
    axis: [f64; 3],
    limit: [f64; 4],
    mimic: Option<(&'static str, f64, f64)>,
}

impl JointRow {
    /// Records a mimic relation (informational; the model keeps the joint independent).
    pub(crate) const fn mimic(mut self, joint: &'static str, multiplier: f64, offset: f64) -> Self {
        self.mimic = Some((joint, multiplier, offset));
        self
    }
}

/// A revolute joint.
pub(crate) const fn revolute(
    name: &'static str,
    parent: &'static str,
    child: &'static str,
    xyz: [f64; 3],
    rpy: [f64; 3],
    axis: [f64; 3],
    limit: [f64; 4],
) -> JointRow {
    JointRow {
        name,
        kind: JointType::Revolute,
        parent,
        child,
        xyz,
        rpy,
        axis,
        limit,
        mimic: None,
    }
}

/// A fixed joint (the child link is merged into the parent body; its frames are kept).
pub(crate) const fn fixed(
    name: &'static str,
    parent: &'static str,
    child: &'static str,
    xyz: [f64; 3],
    rpy: [f64; 3],
) -> JointRow {
    JointRow {
        name,
        kind: JointType::Fixed,
        parent,
        child,
        xyz,
        rpy,
        axis: X,
        limit: [0.0; 4],
        mimic: None,
    }
}

/// A collision shape with URDF's sizes.
#[allow(dead_code)] // Capsule is part of the format although neither robot uses one.
pub(crate) enum ShapeRow {
    /// Radius.
    Sphere(f64),
    /// Edge lengths.
    Box([f64; 3]),
    /// Radius, full length.
    Cylinder(f64, f64),
    /// Radius, length of the cylindrical part.
    Capsule(f64, f64),
    /// File name as written, scale.
    Mesh(&'static str, [f64; 3]),
}

/// A collision shape on a link: link, origin xyz / rpy, shape.
pub(crate) struct CollisionRow {
    link: &'static str,
    xyz: [f64; 3],
    rpy: [f64; 3],
    shape: ShapeRow,
}

/// A collision row.
pub(crate) const fn collision(
    link: &'static str,
    xyz: [f64; 3],
    rpy: [f64; 3],
    shape: ShapeRow,
) -> CollisionRow {
    CollisionRow {
        link,
        xyz,
        rpy,
        shape,
    }
}

/// Turns the three tables into a description. Collision rows are attached to their link in row order.
pub(crate) fn description(
    name: &str,
    links: &[LinkRow],
    joints: &[JointRow],
    collisions: &[CollisionRow],
) -> RobotDescription {
    let links = links
        .iter()
        .map(|l| LinkDescription {
            name: l.name.to_owned(),
            inertial: InertialDescription {
                origin: Origin {
                    xyz: l.com,
                    rpy: l.com_rpy,
                },
                mass: l.mass,
                inertia: l.inertia,
            },
            collisions: collisions
                .iter()
                .filter(|c| c.link == l.name)
                .map(|c| CollisionDescription {
                    origin: Origin {
                        xyz: c.xyz,
                        rpy: c.rpy,
                    },
                    shape: match c.shape {
                        ShapeRow::Sphere(radius) => Shape::Sphere { radius },
                        ShapeRow::Box(size) => Shape::Box { size },
                        ShapeRow::Cylinder(radius, length) => Shape::Cylinder { radius, length },
                        ShapeRow::Capsule(radius, length) => Shape::Capsule { radius, length },
                        ShapeRow::Mesh(filename, scale) => Shape::Mesh {
                            filename: filename.to_owned(),
                            scale,
                        },
                    },
                })
                .collect(),
        })
        .collect();
    let joints = joints
        .iter()
        .map(|j| JointDescription {
            name: j.name.to_owned(),
            joint_type: j.kind,
            parent: j.parent.to_owned(),
            child: j.child.to_owned(),
            origin: Origin {
                xyz: j.xyz,
                rpy: j.rpy,
            },
            axis: j.axis,
            limit: LimitDescription {
                lower: j.limit[0],
                upper: j.limit[1],
                effort: j.limit[2],
                velocity: j.limit[3],
            },
            damping: 0.0,
            friction: 0.0,
            mimic: j.mimic.map(|(joint, multiplier, offset)| MimicDescription {
                joint: joint.to_owned(),
                multiplier,
                offset,
            }),
        })
        .collect();
    RobotDescription {
        name: name.to_owned(),
        links,
        joints,
    }
}
