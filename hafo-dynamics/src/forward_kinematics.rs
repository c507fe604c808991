//! Forward kinematics: body placements, and optionally body velocities and accelerations.

use crate::data::Data;
use crate::error::{check_vec, InputError};
use crate::fast_math::sin_cos;
use crate::joint_calc::{
    add_joint_motion, joint_motion, joint_placement, quat_to_matrix, rotate_about,
};
use crate::model::{JointType, Model};
use crate::spatial::{Motion, SE3};
use nalgebra::{Matrix3, Vector3};

/// Placement of joint `i` from q: writes `data.parent_from_body[i]` and `data.world_from_body[i]`
/// (the parent's `world_from_body` must be up to date).
#[inline(always)]
pub(crate) fn placement_step(
    model: &Model,
    data: &mut Data,
    i: usize,
    q: &[f64],
) -> Result<(), InputError> {
    let j = &model.joints[i];
    let p = j.parent.0;
    if let JointType::Revolute(axis) = &j.jtype {
        // Revolute: rotate the columns of the placement (and of the parent) in the joint's plane.
        let angle = q[j.idx_q];
        let (s, c) = sin_cos(angle);
        let t = j.placement.translation;
        let (li, oi) = if model.placement_rotation_free[i] {
            let li = SE3 {
                rotation: rotate_about(&Matrix3::identity(), axis, c, s, angle),
                translation: t,
            };
            let oi = if p == 0 {
                li
            } else {
                let op = &data.world_from_body[p];
                SE3 {
                    rotation: rotate_about(&op.rotation, axis, c, s, angle),
                    translation: op.rotation * t + op.translation,
                }
            };
            (li, oi)
        } else {
            let li = SE3 {
                rotation: rotate_about(&j.placement.rotation, axis, c, s, angle),
                translation: t,
            };
            let oi = if p == 0 {
                li
            } else {
                data.world_from_body[p].compose(&li)
            };
            (li, oi)
        };
        data.parent_from_body[i] = li;
        data.world_from_body[i] = oi;
        return Ok(());
    }
    let qj = &q[j.idx_q..j.idx_q + j.nq];
    let li = if j.jtype == JointType::FreeFlyer && model.placement_rotation_free[i] {
        // Free flyer under an unrotated placement: only the translations add.
        SE3 {
            rotation: quat_to_matrix(&qj[3..7], j)?,
            translation: Vector3::new(qj[0], qj[1], qj[2]) + j.placement.translation,
        }
    } else {
        joint_placement(j, qj)?
    };
    data.world_from_body[i] = if p == 0 {
        li
    } else {
        data.world_from_body[p].compose(&li)
    };
    data.parent_from_body[i] = li;
    Ok(())
}

/// Forward kinematics of positions.
///
/// Writes `data.parent_from_body` and `data.world_from_body` (`[njoints]`).
pub fn forward_kinematics(model: &Model, data: &mut Data, q: &[f64]) -> Result<(), InputError> {
    check_vec("q", q, model.nq)?;
    for i in 1..model.njoints() {
        placement_step(model, data, i, q)?;
    }
    Ok(())
}

/// Forward kinematics of positions and velocities.
///
/// Writes `data.parent_from_body`, `data.world_from_body` and `data.body_velocity` (body twists in body
/// frames, Pinocchio LOCAL).
pub fn forward_kinematics_with_velocity(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    v: &[f64],
) -> Result<(), InputError> {
    check_vec("q", q, model.nq)?;
    check_vec("v", v, model.nv)?;
    for i in 1..model.njoints() {
        // Placement, then v_i = X_i⁻¹ v_parent + S_i q̇_i.
        placement_step(model, data, i, q)?;
        let j = &model.joints[i];
        let vj = joint_motion(&j.jtype, &v[j.idx_v..j.idx_v + j.nv]);
        let p = j.parent.0;
        data.body_velocity[i] = if p == 0 {
            vj
        } else {
            data.parent_from_body[i].act_inv(&data.body_velocity[p]) + vj
        };
    }
    Ok(())
}

/// Forward kinematics of positions, velocities and accelerations (gravity not included).
///
/// Writes `data.parent_from_body`, `data.world_from_body`, `data.body_velocity` and
/// `data.body_acceleration` (body frames: `a_i = X_i⁻¹ a_parent + S_i q̈_i + v_i × S_i q̇_i`).
pub fn forward_kinematics_with_acceleration(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    v: &[f64],
    a: &[f64],
) -> Result<(), InputError> {
    check_vec("q", q, model.nq)?;
    check_vec("v", v, model.nv)?;
    check_vec("a", a, model.nv)?;
    for i in 1..model.njoints() {
        placement_step(model, data, i, q)?;
        let j = &model.joints[i];
        let (iv, nv) = (j.idx_v, j.nv);
        let vj = joint_motion(&j.jtype, &v[iv..iv + nv]);
        let p = j.parent.0;
        // Velocity and acceleration propagated from the parent (the world is at rest).
        let (vi, mut ai) = if p == 0 {
            (vj, Motion::zero())
        } else {
            let x = &data.parent_from_body[i];
            let vp = x.act_inv(&data.body_velocity[p]);
            (
                vp + vj,
                x.act_inv(&data.body_acceleration[p]) + vp.cross(&vj),
            )
        };
        add_joint_motion(&j.jtype, &mut ai, &a[iv..iv + nv]);
        data.body_velocity[i] = vi;
        data.body_acceleration[i] = ai;
    }
    Ok(())
}
