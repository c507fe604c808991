//! Joint and frame Jacobians (Pinocchio semantics for LOCAL, WORLD and LOCAL_WORLD_ALIGNED).
//!
//! Column k of a Jacobian is the spatial velocity `[linear; angular]` produced by a unit rate of dof k
//! (free-flyer columns are with respect to its body twist). `World`: at the world origin in world
//! axes. `LocalWorldAligned`: linear part = velocity of the frame origin, world axes. `Local`: at the
//! frame origin in frame axes.

use crate::crba::{column, set_column, write_world_subspace};
use crate::data::Data;
use crate::error::{check_vec, InputError};
use crate::forward_kinematics::placement_step;
use crate::frames::ReferenceFrame;
use crate::ids::{FrameId, JointId};
use crate::model::Model;
use crate::spatial::SE3;

/// All joint motion subspaces in the world frame (Pinocchio `computeJointJacobians`).
///
/// Writes `data.parent_from_body`, `data.world_from_body` and `data.joint_jacobians` (`[6 × nv]`).
pub fn compute_joint_jacobians(
    model: &Model,
    data: &mut Data,
    q: &[f64],
) -> Result<(), InputError> {
    check_vec("q", q, model.nq)?;
    for i in 1..model.njoints() {
        placement_step(model, data, i, q)?;
        let j = &model.joints[i];
        write_world_subspace(
            &j.jtype,
            &data.world_from_body[i],
            j.idx_v,
            &mut data.joint_jacobians,
        );
    }
    Ok(())
}

/// Fills `data.frame_jacobian` from the world columns of the support of `body`, expressed at a frame
/// placed at `world_from_frame`; other columns are zeroed.
fn express(
    model: &Model,
    data: &mut Data,
    body: usize,
    world_from_frame: &SE3,
    rf: ReferenceFrame,
) {
    data.frame_jacobian.as_mut_slice().fill(0.0);
    let p = world_from_frame.translation;
    for &i in &model.supports[body] {
        let j = &model.joints[i];
        for k in j.idx_v..j.idx_v + j.nv {
            let s = column(&data.joint_jacobians, k);
            let c = match rf {
                ReferenceFrame::World => s,
                ReferenceFrame::LocalWorldAligned => {
                    crate::Motion::new(s.linear + s.angular.cross(&p), s.angular)
                }
                ReferenceFrame::Local => world_from_frame.act_inv(&s),
            };
            set_column(&mut data.frame_jacobian, k, &c);
        }
    }
}

/// The Jacobian of a frame at configuration `q`, computing only the kinematics of the frame's support
/// chain (Pinocchio `computeFrameJacobian`).
///
/// Writes `data.frame_jacobian` (`[6 × nv]`, zero outside the support), `data.world_from_frame[frame]`,
/// and for the support joints `data.parent_from_body`, `data.world_from_body`, `data.joint_jacobians`.
pub fn frame_jacobian(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    frame: FrameId,
    rf: ReferenceFrame,
) -> Result<(), InputError> {
    check_vec("q", q, model.nq)?;
    let f = model
        .frames
        .get(frame.0)
        .ok_or(InputError::UnknownFrame(frame.0))?;
    let body = f.body.0;
    // Kinematics of the support only, root first.
    for &i in &model.supports[body] {
        placement_step(model, data, i, q)?;
        let j = &model.joints[i];
        write_world_subspace(
            &j.jtype,
            &data.world_from_body[i],
            j.idx_v,
            &mut data.joint_jacobians,
        );
    }
    let of = data.world_from_body[body].compose(&f.placement);
    data.world_from_frame[frame.0] = of;
    express(model, data, body, &of, rf);
    Ok(())
}

/// The Jacobian of a frame from `data.joint_jacobians` and `data.world_from_body` (run
/// [`compute_joint_jacobians`] first). Writes `data.frame_jacobian`.
pub fn get_frame_jacobian(
    model: &Model,
    data: &mut Data,
    frame: FrameId,
    rf: ReferenceFrame,
) -> Result<(), InputError> {
    let f = model
        .frames
        .get(frame.0)
        .ok_or(InputError::UnknownFrame(frame.0))?;
    let body = f.body.0;
    let of = data.world_from_body[body].compose(&f.placement);
    express(model, data, body, &of, rf);
    Ok(())
}

/// The Jacobian of a joint frame (the body frame of joint `joint`) from `data.joint_jacobians` and
/// `data.world_from_body` (run [`compute_joint_jacobians`] first). Writes `data.frame_jacobian`.
pub fn get_joint_jacobian(
    model: &Model,
    data: &mut Data,
    joint: JointId,
    rf: ReferenceFrame,
) -> Result<(), InputError> {
    if joint.0 >= model.njoints() {
        return Err(InputError::UnknownJoint(joint.0));
    }
    let of = data.world_from_body[joint.0];
    express(model, data, joint.0, &of, rf);
    Ok(())
}
