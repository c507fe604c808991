//! URDF text → [`RobotDescription`] with urdf-rs, and the one-call loaders URDF → `Model`.

use std::path::Path;

use hafo_dynamics::Model;

use crate::assemble::LoadOptions;
use crate::description::{
    CollisionDescription, InertialDescription, JointDescription, JointType, LimitDescription,
    LinkDescription, MimicDescription, Origin, RobotDescription, Shape,
};
use crate::error::RobotError;

/// Parses URDF text into a description (no model yet). Only XML and URDF schema errors and unsupported joint
/// types are reported here; [`RobotDescription::validate`] does the numeric and structural checks.
pub fn parse_urdf_str(xml: &str) -> Result<RobotDescription, RobotError> {
    let robot = urdf_rs::read_from_string(xml).map_err(|e| RobotError::Parse {
        message: e.to_string(),
    })?;
    from_urdf_rs(&robot)
}

/// Reads and parses a URDF file (see [`parse_urdf_str`]).
pub fn parse_urdf_file(path: impl AsRef<Path>) -> Result<RobotDescription, RobotError> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(|e| RobotError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    parse_urdf_str(&text)
}

/// URDF text → `Model` (parse, validate, build).
pub fn load_urdf_str(xml: &str, options: &LoadOptions) -> Result<Model, RobotError> {
    parse_urdf_str(xml)?.build_model(options)
}

/// URDF file → `Model` (read, parse, validate, build).
pub fn load_urdf_file(path: impl AsRef<Path>, options: &LoadOptions) -> Result<Model, RobotError> {
    parse_urdf_file(path)?.build_model(options)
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
