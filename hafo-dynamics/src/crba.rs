//! Composite rigid-body algorithm: the joint-space mass matrix.

use crate::data::Data;
use crate::error::{check_vec, InputError};
use crate::forward_kinematics::placement_step;
use crate::joint_calc::{free_flyer_world_column, world_axis_motion};
use crate::model::{JointType, Model};
use crate::spatial::{Motion, OriginInertia};

/// Placements, world inertias and world motion subspaces of every joint (shared with ABA).
///
/// Writes `data.parent_from_body`, `data.world_from_body`, `data.joint_jacobians` and the world
/// inertias (scratch).
pub(crate) fn world_positions_pass(
    model: &Model,
    data: &mut Data,
    q: &[f64],
) -> Result<(), InputError> {
    for i in 1..model.njoints() {
        placement_step(model, data, i, q)?;
        let j = &model.joints[i];
        let omi = data.world_from_body[i];
        data.world_inertia[i] = OriginInertia::from_inertia(&model.bodies[i].inertia, &omi);
        write_world_subspace(&j.jtype, &omi, j.idx_v, &mut data.joint_jacobians);
    }
    Ok(())
}

/// Writes the world-frame motion subspace columns of a joint into `jac` starting at column `iv`.
#[inline(always)]
pub(crate) fn write_world_subspace(
    jt: &JointType,
    omi: &crate::SE3,
    iv: usize,
    jac: &mut nalgebra::Matrix6xX<f64>,
) {
    match world_axis_motion(jt, omi) {
        Some(s) => set_column(jac, iv, &s),
        None => {
            if *jt == JointType::FreeFlyer {
                for k in 0..6 {
                    set_column(jac, iv + k, &free_flyer_world_column(omi, k));
                }
            }
        }
    }
}

#[inline(always)]
pub(crate) fn set_column(jac: &mut nalgebra::Matrix6xX<f64>, k: usize, m: &Motion) {
    let mut c = jac.fixed_view_mut::<6, 1>(0, k);
    c[0] = m.linear.x;
    c[1] = m.linear.y;
    c[2] = m.linear.z;
    c[3] = m.angular.x;
    c[4] = m.angular.y;
    c[5] = m.angular.z;
}

#[inline(always)]
pub(crate) fn column(jac: &nalgebra::Matrix6xX<f64>, k: usize) -> Motion {
    let c = jac.fixed_view::<6, 1>(0, k);
    Motion::new(
        nalgebra::Vector3::new(c[0], c[1], c[2]),
        nalgebra::Vector3::new(c[3], c[4], c[5]),
    )
}

/// The joint-space mass matrix `M(q)` (composite rigid bodies, world frame), armature on the diagonal.
///
/// Writes `data.mass_matrix` (`[nv × nv]`, both triangles; entries between dofs that are not on one
/// branch are structurally zero and never written, so do not modify it in place), plus
/// `data.parent_from_body`, `data.world_from_body` and `data.joint_jacobians`.
pub fn crba(model: &Model, data: &mut Data, q: &[f64]) -> Result<(), InputError> {
    check_vec("q", q, model.nq)?;
    world_positions_pass(model, data, q)?;
    let nv = model.nv;
    let m = data.mass_matrix.as_mut_slice();
    let jac = data.joint_jacobians.as_slice();
    for i in (1..model.njoints()).rev() {
        let j = &model.joints[i];
        let yc = data.world_inertia[i];
        // Column k of M: F = Ic S_k, then M[r, k] = S_rᵀ F for every dof r on the path to the root.
        for k in j.idx_v..j.idx_v + j.nv {
            let f = yc.mul_motion(&column(&data.joint_jacobians, k));
            let fv = [
                f.linear.x,
                f.linear.y,
                f.linear.z,
                f.angular.x,
                f.angular.y,
                f.angular.z,
            ];
            let chain = &model.dof_chain[model.dof_chain_start[k]..model.dof_chain_start[k + 1]];
            for &r in chain {
                let s = &jac[6 * r..6 * r + 6];
                let val = (s[0] * fv[0] + s[1] * fv[1] + s[2] * fv[2])
                    + (s[3] * fv[3] + s[4] * fv[4] + s[5] * fv[5]);
                m[r + k * nv] = val;
                m[k + r * nv] = val;
            }
        }
        // Accumulate the composite inertia into the parent.
        let p = j.parent.0;
        if p != 0 {
            let (lo, hi) = data.world_inertia.split_at_mut(i);
            lo[p].add_assign(&hi[0]);
        }
    }
    // Rotor inertias on the diagonal.
    for k in 0..nv {
        m[k + k * nv] += model.armature[k];
    }
    Ok(())
}
