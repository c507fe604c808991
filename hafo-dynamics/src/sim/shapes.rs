//! Primitive collision shapes generated from a model's kinematic skeleton.
//!
//! Robot descriptions often give meshes (which need files) or nothing for most links. So that a fallen
//! robot lies on the ground, [`skeleton_capsules`] puts a capsule along each link from its joint to each
//! child joint (ends pulled in so neighbouring links do not reach below the joint they share), and
//! [`g1_extra_shapes`] chooses radii for the Unitree G1 (legs, torso, arms, hands, head), leaving the
//! feet to the description's contact spheres.

use nalgebra::{Matrix3, Rotation3, Vector3};

use crate::ids::BodyId;
use crate::model::Model;
use crate::spatial::SE3;

use super::collision::{BodyShape, Shape};

/// A capsule placement whose local z axis runs from `a` to `b` (body frame).
fn segment_placement(a: &Vector3<f64>, b: &Vector3<f64>) -> SE3 {
    let d = b - a;
    let len = d.norm();
    let z = if len > 1e-12 { d / len } else { Vector3::z() };
    let rot = Rotation3::rotation_between(&Vector3::z(), &z)
        .unwrap_or_else(|| Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI));
    SE3::new(*rot.matrix(), (a + b) * 0.5)
}

/// Capsules along every link whose name gives a radius, from its joint to each child joint (spheres for
/// links without a long enough child segment). `pull_in` (a multiple of the radius) shortens each end.
#[must_use]
pub fn skeleton_capsules(
    model: &Model,
    radius_of: impl Fn(&str) -> Option<f64>,
    pull_in: f64,
    mu: f64,
) -> Vec<BodyShape> {
    let mut out = Vec::new();
    for (b, body) in model.bodies().iter().enumerate().skip(1) {
        let Some(r) = radius_of(&body.name) else {
            continue;
        };
        let mut any = false;
        for (c, child) in model.joints().iter().enumerate().skip(1) {
            if child.parent.0 != b {
                continue;
            }
            let end = child.placement.translation;
            let len = end.norm();
            let cut = pull_in * r;
            if len <= 2.0 * cut + 1e-3 {
                continue;
            }
            let dir = end / len;
            let (a, e) = (dir * cut, end - dir * cut);
            out.push(BodyShape {
                name: format!("{}_capsule_{}", body.name, model.bodies()[c].name),
                body: BodyId(b),
                body_from_geom: segment_placement(&a, &e),
                shape: Shape::Capsule {
                    radius: r,
                    half_length: 0.5 * (e - a).norm(),
                },
                friction: mu,
            });
            any = true;
        }
        if !any {
            out.push(BodyShape {
                name: format!("{}_sphere", body.name),
                body: BodyId(b),
                body_from_geom: SE3::new(Matrix3::identity(), body.inertia.com),
                shape: Shape::Sphere { radius: r },
                friction: mu,
            });
        }
    }
    out
}

/// Our primitive shapes for the G1's links other than the feet: capsules along the thighs, shins, waist,
/// upper and lower arms, a sphere at each hand and a box for the torso (placed from the model's frames when they exist).
#[must_use]
pub fn g1_extra_shapes(model: &Model, mu: f64) -> Vec<BodyShape> {
    let radius = |name: &str| -> Option<f64> {
        let part = name
            .strip_prefix("left_")
            .or_else(|| name.strip_prefix("right_"))
            .unwrap_or(name);
        match part {
            "hip_roll_link" | "hip_yaw_link" => Some(0.05),
            "knee_link" => Some(0.04),
            "pelvis" => Some(0.07),
            "shoulder_roll_link" | "shoulder_yaw_link" | "elbow_link" => Some(0.035),
            "wrist_roll_link" | "wrist_pitch_link" => Some(0.03),
            _ => None,
        }
    };
    let mut out = skeleton_capsules(model, radius, 1.0, mu);
    // Torso: a box around the torso link frame; head and hands: spheres at their frames.
    let mut frame_shape = |frame: &str, shape: Shape, offset: Vector3<f64>| {
        if let Some(f) = model.frame_id(frame).and_then(|id| model.frame(id)) {
            let placement = f.placement.compose(&SE3::new(Matrix3::identity(), offset));
            out.push(BodyShape {
                name: format!("{frame}_shape"),
                body: f.body,
                body_from_geom: placement,
                shape,
                friction: mu,
            });
        }
    };
    frame_shape(
        "torso_link",
        Shape::Box {
            half_extents: Vector3::new(0.07, 0.11, 0.1),
        },
        Vector3::new(0.0, 0.0, 0.15),
    );
    frame_shape(
        "left_rubber_hand",
        Shape::Sphere { radius: 0.04 },
        Vector3::zeros(),
    );
    frame_shape(
        "right_rubber_hand",
        Shape::Sphere { radius: 0.04 },
        Vector3::zeros(),
    );
    out
}
