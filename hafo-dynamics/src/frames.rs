//! Frames: placements, velocities and accelerations of frames and of body points.

use crate::data::Data;
use crate::error::InputError;
use crate::forward_kinematics::forward_kinematics;
use crate::ids::{BodyId, FrameId};
use crate::model::{Model, PlacementShape};
use crate::spatial::{Motion, SE3};
use nalgebra::Vector3;

/// In which frame a velocity, acceleration or Jacobian is expressed (Pinocchio's `ReferenceFrame`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReferenceFrame {
    /// The frame itself: spatial vector at the frame origin, in the frame's axes.
    Local,
    /// The world: spatial vector at the world origin, in world axes.
    World,
    /// At the frame origin, in world axes (linear part = velocity of the frame origin in the world).
    LocalWorldAligned,
}

/// Recomputes `data.world_from_frame` (`[nframes]`) from `data.world_from_body` (run forward kinematics
/// first).
pub fn update_frame_placements(model: &Model, data: &mut Data) {
    // Frames at their body origin copy it; translated frames skip the rotation product.
    for ((f, shape), out) in model
        .frames
        .iter()
        .zip(&model.frame_shape)
        .zip(data.world_from_frame.iter_mut())
    {
        let ob = &data.world_from_body[f.body.0];
        *out = match shape {
            PlacementShape::Identity => *ob,
            PlacementShape::Translation => SE3 {
                rotation: ob.rotation,
                translation: ob.rotation * f.placement.translation + ob.translation,
            },
            PlacementShape::General => ob.compose(&f.placement),
        };
    }
}

/// Forward kinematics of positions followed by [`update_frame_placements`].
///
/// Writes `data.parent_from_body`, `data.world_from_body`, `data.world_from_frame`.
pub fn frames_forward_kinematics(
    model: &Model,
    data: &mut Data,
    q: &[f64],
) -> Result<(), InputError> {
    forward_kinematics(model, data, q)?;
    update_frame_placements(model, data);
    Ok(())
}

/// `world_from_frame` of one frame, computed from `data.world_from_body` (forward kinematics first).
pub fn frame_placement(model: &Model, data: &Data, frame: FrameId) -> Result<SE3, InputError> {
    let f = model
        .frames
        .get(frame.0)
        .ok_or(InputError::UnknownFrame(frame.0))?;
    Ok(data.world_from_body[f.body.0].compose(&f.placement))
}

/// Expresses a spatial vector given at the frame origin in frame axes (LOCAL) in `rf`.
fn express(local: Motion, world_from_frame: &SE3, rf: ReferenceFrame) -> Motion {
    match rf {
        ReferenceFrame::Local => local,
        ReferenceFrame::World => world_from_frame.act(&local),
        ReferenceFrame::LocalWorldAligned => Motion {
            linear: world_from_frame.rotation * local.linear,
            angular: world_from_frame.rotation * local.angular,
        },
    }
}

/// Spatial velocity of a frame in `rf` (needs `forward_kinematics_with_velocity` first).
pub fn frame_velocity(
    model: &Model,
    data: &Data,
    frame: FrameId,
    rf: ReferenceFrame,
) -> Result<Motion, InputError> {
    let f = model
        .frames
        .get(frame.0)
        .ok_or(InputError::UnknownFrame(frame.0))?;
    let local = f.placement.act_inv(&data.body_velocity[f.body.0]);
    let of = data.world_from_body[f.body.0].compose(&f.placement);
    Ok(express(local, &of, rf))
}

/// Spatial acceleration of a frame in `rf` (needs `forward_kinematics_with_acceleration` first). This is
/// the derivative of the LOCAL spatial velocity, not the classical acceleration of the origin.
pub fn frame_acceleration(
    model: &Model,
    data: &Data,
    frame: FrameId,
    rf: ReferenceFrame,
) -> Result<Motion, InputError> {
    let f = model
        .frames
        .get(frame.0)
        .ok_or(InputError::UnknownFrame(frame.0))?;
    let local = f.placement.act_inv(&data.body_acceleration[f.body.0]);
    let of = data.world_from_body[f.body.0].compose(&f.placement);
    Ok(express(local, &of, rf))
}

/// Classical (second time derivative of position) acceleration of a frame origin, with the angular
/// acceleration, in `rf` axes (`Local` or `LocalWorldAligned`; `World` is treated as
/// `LocalWorldAligned`). Needs `forward_kinematics_with_acceleration` first.
pub fn frame_classical_acceleration(
    model: &Model,
    data: &Data,
    frame: FrameId,
    rf: ReferenceFrame,
) -> Result<Motion, InputError> {
    let f = model
        .frames
        .get(frame.0)
        .ok_or(InputError::UnknownFrame(frame.0))?;
    let v = f.placement.act_inv(&data.body_velocity[f.body.0]);
    let a = f.placement.act_inv(&data.body_acceleration[f.body.0]);
    let local = Motion {
        linear: a.linear + v.angular.cross(&v.linear),
        angular: a.angular,
    };
    let of = data.world_from_body[f.body.0].compose(&f.placement);
    Ok(match rf {
        ReferenceFrame::Local => local,
        _ => express(local, &of, ReferenceFrame::LocalWorldAligned),
    })
}

/// World-frame position of a point given in a body's frame (forward kinematics first).
pub fn body_point_position(
    data: &Data,
    body: BodyId,
    point: &Vector3<f64>,
) -> Result<Vector3<f64>, InputError> {
    let m = data
        .world_from_body
        .get(body.0)
        .ok_or(InputError::UnknownBody(body.0))?;
    Ok(m.transform_point(point))
}

/// World-axes velocity of a point fixed in a body (given in the body frame); needs
/// `forward_kinematics_with_velocity` first.
pub fn body_point_velocity(
    data: &Data,
    body: BodyId,
    point: &Vector3<f64>,
) -> Result<Vector3<f64>, InputError> {
    let v = data
        .body_velocity
        .get(body.0)
        .ok_or(InputError::UnknownBody(body.0))?;
    let local = v.linear + v.angular.cross(point);
    Ok(data.world_from_body[body.0].rotation * local)
}

/// World-axes classical acceleration of a point fixed in a body (given in the body frame); needs
/// `forward_kinematics_with_acceleration` first: `a + α × p + ω × (v + ω × p)` rotated to the world.
pub fn body_point_acceleration(
    data: &Data,
    body: BodyId,
    point: &Vector3<f64>,
) -> Result<Vector3<f64>, InputError> {
    let v = data
        .body_velocity
        .get(body.0)
        .ok_or(InputError::UnknownBody(body.0))?;
    let a = &data.body_acceleration[body.0];
    let vp = v.linear + v.angular.cross(point);
    let local = a.linear + a.angular.cross(point) + v.angular.cross(&vp);
    Ok(data.world_from_body[body.0].rotation * local)
}
