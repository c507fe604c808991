//! Composite rigid-body algorithm: the joint-space mass matrix.

use crate::data::Data;
use crate::error::{check_vec, InputError};
use crate::forward_kinematics::placement_step;
use crate::joint_calc::{free_flyer_world_column, world_axis_motion};
use crate::model::{JointType, Model};
use crate::simd::Pair6;
use crate::spatial::{Motion, OriginInertia};

/// Placements, world inertias and world motion subspaces of every joint.
///
/// Writes `data.parent_from_body`, `data.world_from_body`, `data.joint_jacobians` and the world
/// inertias (scratch).
fn world_positions_pass(model: &Model, data: &mut Data, q: &[f64]) -> Result<(), InputError> {
    for i in 1..model.njoints() {
        placement_step(model, data, i, q)?;
        let j = &model.joints[i];
        let omi = &data.world_from_body[i];
        data.world_inertia[i] = OriginInertia::from_inertia(&model.bodies[i].inertia, omi);
        write_world_subspace(&j.jtype, omi, j.idx_v, &mut data.joint_jacobians);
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
    let nv = model.nv;
    check_buffer("data.mass_matrix", data.mass_matrix.len(), nv * nv)?;
    check_buffer("data.joint_jacobians", data.joint_jacobians.len(), 6 * nv)?;
    world_positions_pass(model, data, q)?;
    let m = data.mass_matrix.as_mut_slice();
    let (cols, _) = data.joint_jacobians.as_slice().as_chunks::<6>();
    // A free-flyer root (dofs 0..6) is an ancestor of every other dof: its six rows of each column
    // come from two rotations instead of six dot products (below).
    let ff_root = model.njoints() > 1
        && model.joints[1].jtype == JointType::FreeFlyer
        && model.joints[1].idx_v == 0;
    let root = data.world_from_body.get(1).copied().unwrap_or_default();
    for i in (1..model.njoints()).rev() {
        let j = &model.joints[i];
        let yc = &data.world_inertia[i];
        // Column k of M: F = Ic S_k, then M[r, k] = S_rᵀ F for every dof r on the path to the root.
        for k in j.idx_v..j.idx_v + j.nv {
            let f = yc.mul_motion(&column(&data.joint_jacobians, k));
            let fp = Pair6::new(&[
                f.linear.x,
                f.linear.y,
                f.linear.z,
                f.angular.x,
                f.angular.y,
                f.angular.z,
            ]);
            let mut chain =
                &model.dof_chain[model.dof_chain_start[k]..model.dof_chain_start[k + 1]];
            let col_k = k * nv;
            if ff_root && chain.len() > 6 && chain[chain.len() - 6] == 5 {
                // k descends from the root: the last six chain entries are its dofs 5, 4, ..., 0.
                // With the root's world subspace [R 0; [p]×R R]: rows 0..3 are Rᵀ f, rows 3..6 are
                // Rᵀ (n - p × f).
                chain = &chain[..chain.len() - 6];
                let lin = root.rotation.tr_mul(&f.linear);
                let ang = root
                    .rotation
                    .tr_mul(&(f.angular - root.translation.cross(&f.linear)));
                let rows = [lin.x, lin.y, lin.z, ang.x, ang.y, ang.z];
                m[col_k..col_k + 6].copy_from_slice(&rows);
                for (r, val) in rows.into_iter().enumerate() {
                    // SAFETY: r < 6 <= k < nv and `m` has nv² entries (checked on entry).
                    unsafe { *m.get_unchecked_mut(k + r * nv) = val };
                }
            }
            for &r in chain {
                // SAFETY: chain entries are dofs (< nv, a Model invariant), k < nv, and the
                // lengths of `cols` (nv) and `m` (nv²) were checked on entry.
                unsafe {
                    let val = fp.dot(cols.get_unchecked(r));
                    *m.get_unchecked_mut(r + col_k) = val;
                    *m.get_unchecked_mut(k + r * nv) = val;
                }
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

/// A `Data` buffer of the wrong size (a field replaced by the caller) is an error, not a panic.
fn check_buffer(what: &'static str, got: usize, expected: usize) -> Result<(), InputError> {
    if got == expected {
        Ok(())
    } else {
        Err(InputError::WrongLength {
            what,
            got,
            expected,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{BodyId, Inertia, JointDynamics, JointKind, JointLimits, ModelBuilder, SE3};
    use nalgebra::{DVector, Vector3};

    /// A free-flyer tree, plus a second tree on the world (a revolute pendulum) that does not
    /// descend from the free flyer.
    fn two_roots() -> Model {
        let mut b = ModelBuilder::new("two roots");
        let body = |m: f64| Inertia::solid_box(m, Vector3::new(0.1, 0.2, 0.15));
        let dynamics = JointDynamics::new(0.0, 0.0, 0.02);
        let base = b.add_free_flyer_root("base", body(5.0));
        let mut parent = base;
        for (k, axis) in [Vector3::x(), Vector3::y(), Vector3::new(0.6, 0.0, 0.8)]
            .into_iter()
            .enumerate()
        {
            parent = b
                .add_joint(
                    parent,
                    &format!("j{k}"),
                    JointKind::Revolute { axis },
                    SE3::from_rpy_xyz([0.1 * k as f64, -0.2, 0.3], [0.05, 0.1, -0.2]),
                    JointLimits::unlimited(),
                    dynamics,
                    &format!("b{k}"),
                    body(1.0 + k as f64),
                )
                .unwrap();
        }
        b.add_joint(
            BodyId(0),
            "pendulum",
            JointKind::Revolute { axis: Vector3::z() },
            SE3::from_rpy_xyz([0.0, 0.4, 0.0], [1.0, 0.0, 0.5]),
            JointLimits::unlimited(),
            dynamics,
            "bob",
            body(0.5),
        )
        .unwrap();
        b.build().unwrap()
    }

    #[test]
    fn mass_matrix_columns_are_rnea_of_unit_accelerations() {
        let mut model = two_roots();
        model.set_gravity(Vector3::zeros()).unwrap();
        let mut data = Data::new(&model);
        let mut q = crate::configuration::neutral(&model);
        q[0] = 0.3;
        q[3] = 0.2;
        crate::configuration::normalize(&model, q.as_mut_slice()).unwrap();
        for (k, x) in q.iter_mut().enumerate().skip(7) {
            *x = 0.4 * k as f64 - 2.0;
        }
        crba(&model, &mut data, q.as_slice()).unwrap();
        let m = data.mass_matrix.clone();
        let nv = model.nv;
        let v = DVector::zeros(nv);
        for k in 0..nv {
            let mut a = DVector::zeros(nv);
            a[k] = 1.0;
            crate::rnea(&model, &mut data, q.as_slice(), v.as_slice(), a.as_slice()).unwrap();
            for r in 0..nv {
                // (rnea includes the rotor inertias, armature · a.)
                let expected = data.tau[r];
                assert!(
                    (m[(r, k)] - expected).abs() < 1e-12,
                    "M[{r}, {k}] = {} vs {expected}",
                    m[(r, k)]
                );
            }
        }
    }

    #[test]
    fn wrong_data_buffers_are_errors() {
        let model = two_roots();
        let mut data = Data::new(&model);
        let q = crate::configuration::neutral(&model);
        data.mass_matrix = nalgebra::DMatrix::zeros(2, 2);
        assert!(matches!(
            crba(&model, &mut data, q.as_slice()),
            Err(InputError::WrongLength {
                what: "data.mass_matrix",
                ..
            })
        ));
    }
}
