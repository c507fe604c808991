//! Articulated-body algorithm (forward dynamics, O(n)), in the world frame.
//!
//! Featherstone's three passes with every spatial quantity in world coordinates (as Pinocchio's
//! WORLD-convention ABA): articulated inertias of children are then added to their parents without any
//! change of frame.

use crate::crba::{column, write_world_subspace};
use crate::data::Data;
use crate::error::{check_vec, InputError};
use crate::forward_kinematics::placement_step;
use crate::model::{JointType, Model};
use crate::spatial::{Force, Motion, OriginInertia};
use nalgebra::{Vector3, Vector6};

#[inline(always)]
fn mv(m: &Motion) -> Vector6<f64> {
    Vector6::new(
        m.linear.x,
        m.linear.y,
        m.linear.z,
        m.angular.x,
        m.angular.y,
        m.angular.z,
    )
}

#[inline(always)]
fn fv(f: &Force) -> Vector6<f64> {
    Vector6::new(
        f.linear.x,
        f.linear.y,
        f.linear.z,
        f.angular.x,
        f.angular.y,
        f.angular.z,
    )
}

#[inline(always)]
fn to_motion(v: &Vector6<f64>) -> Motion {
    Motion::new(
        Vector3::new(v[0], v[1], v[2]),
        Vector3::new(v[3], v[4], v[5]),
    )
}

/// Forward dynamics `q̈ = M(q)⁻¹ (τ - C(q, v) v - g(q))` by the articulated-body algorithm, armature
/// included (as if added to the mass-matrix diagonal).
///
/// Writes `data.ddq` (`[nv]`), `data.parent_from_body`, `data.world_from_body`, `data.joint_jacobians`.
pub fn aba(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
) -> Result<(), InputError> {
    check_vec("q", q, model.nq)?;
    check_vec("v", v, model.nv)?;
    check_vec("tau", tau, model.nv)?;
    aba_impl(model, data, q, v, tau, None)
}

/// [`aba`] with external forces: `fext[i]` (`[njoints]`, entry 0 ignored) acts on body `i`, expressed in
/// body frame `i` at its origin.
pub fn aba_with_external_forces(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
    fext: &[crate::Force],
) -> Result<(), InputError> {
    check_vec("q", q, model.nq)?;
    check_vec("v", v, model.nv)?;
    check_vec("tau", tau, model.nv)?;
    if fext.len() != model.njoints() {
        return Err(InputError::WrongLength {
            what: "fext",
            expected: model.njoints(),
            got: fext.len(),
        });
    }
    if let Some((index, _)) = fext.iter().enumerate().find(|(_, f)| !f.is_finite()) {
        return Err(InputError::NonFinite {
            what: "fext",
            index,
            value: f64::NAN,
        });
    }
    aba_impl(model, data, q, v, tau, Some(fext))
}

fn aba_impl(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    v: &[f64],
    tau: &[f64],
    fext: Option<&[crate::Force]>,
) -> Result<(), InputError> {
    let nj = model.njoints();
    // Pass 1 (root to leaves): placements, world motion subspaces, velocities, velocity-product
    // accelerations c_i, rigid-body inertias and bias forces pA_i = v ×* I v - f_ext.
    for i in 1..nj {
        placement_step(model, data, i, q)?;
        let j = &model.joints[i];
        let omi = data.world_from_body[i];
        write_world_subspace(&j.jtype, &omi, j.idx_v, &mut data.joint_jacobians);
        let mut vj = Motion::zero();
        for k in 0..j.nv {
            vj += column(&data.joint_jacobians, j.idx_v + k) * v[j.idx_v + k];
        }
        let p = j.parent.0;
        let (vi, ci) = if p == 0 {
            (vj, Motion::zero())
        } else {
            let vp = data.world_velocity[p];
            (vp + vj, vp.cross(&vj))
        };
        let inertia = OriginInertia::from_inertia(&model.bodies[i].inertia, &omi);
        let mut pa = vi.cross_force(&inertia.mul_motion(&vi));
        if let Some(fe) = fext {
            pa -= omi.act_force(&fe[i]);
        }
        data.world_velocity[i] = vi;
        data.world_acceleration[i] = ci;
        data.articulated_inertia[i] = inertia.matrix();
        data.articulated_bias[i] = fv(&pa);
    }
    // Pass 2 (leaves to root): project each articulated body through its joint into the parent.
    for i in (1..nj).rev() {
        let j = &model.joints[i];
        let iv = j.idx_v;
        let ia = data.articulated_inertia[i];
        let pa = data.articulated_bias[i];
        let c = mv(&data.world_acceleration[i]);
        let p = j.parent.0;
        if j.jtype == JointType::FreeFlyer {
            // Six columns: U = IA S, D = Sᵀ U, u = τ - Sᵀ pA.
            let s = data.joint_jacobians.fixed_view::<6, 6>(0, iv).into_owned();
            let u = ia * s;
            let mut d = s.transpose() * u;
            for k in 0..6 {
                d[(k, k)] += model.armature[iv + k];
            }
            let dinv = d.try_inverse().ok_or(InputError::NotPositiveDefinite {
                dof: iv,
                value: d.determinant(),
            })?;
            let uv = Vector6::from_column_slice(&tau[iv..iv + 6]) - s.transpose() * pa;
            data.aba_uvec.rows_mut(iv, 6).copy_from(&uv);
            data.aba_u[i] = u;
            data.aba_dinv[i] = dinv;
            if p != 0 {
                let ud = u * dinv;
                let ia_a = ia - ud * u.transpose();
                let pa_a = pa + ia_a * c + ud * uv;
                data.articulated_inertia[p] += ia_a;
                data.articulated_bias[p] += pa_a;
            }
        } else {
            // One column: U = IA S, D = Sᵀ U + armature, u = τ - Sᵀ pA.
            let s = data.joint_jacobians.fixed_view::<6, 1>(0, iv).into_owned();
            let u = ia * s;
            let d = s.dot(&u) + model.armature[iv];
            if d.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
                return Err(InputError::NotPositiveDefinite { dof: iv, value: d });
            }
            let dinv = 1.0 / d;
            let uv = tau[iv] - s.dot(&pa);
            data.aba_uvec[iv] = uv;
            data.aba_u[i].fixed_view_mut::<6, 1>(0, 0).copy_from(&u);
            data.aba_dinv[i][(0, 0)] = dinv;
            if p != 0 {
                let ud = u * dinv;
                let ia_a = ia - ud * u.transpose();
                let pa_a = pa + ia_a * c + ud * uv;
                data.articulated_inertia[p] += ia_a;
                data.articulated_bias[p] += pa_a;
            }
        }
    }
    // Pass 3 (root to leaves): accelerations a_i = a_parent + c_i + S q̈_i, q̈_i = D⁻¹ (u - Uᵀ a).
    let a0 = Vector6::new(
        -model.gravity.x,
        -model.gravity.y,
        -model.gravity.z,
        0.0,
        0.0,
        0.0,
    );
    for i in 1..nj {
        let j = &model.joints[i];
        let iv = j.idx_v;
        let p = j.parent.0;
        let ap = if p == 0 {
            a0
        } else {
            mv(&data.world_acceleration[p])
        };
        let mut ai = ap + mv(&data.world_acceleration[i]);
        if j.jtype == JointType::FreeFlyer {
            let uv = Vector6::from_column_slice(&data.aba_uvec.as_slice()[iv..iv + 6]);
            let qdd = data.aba_dinv[i] * (uv - data.aba_u[i].transpose() * ai);
            data.ddq.rows_mut(iv, 6).copy_from(&qdd);
            ai += data.joint_jacobians.fixed_view::<6, 6>(0, iv) * qdd;
        } else {
            let u = data.aba_u[i].fixed_view::<6, 1>(0, 0).into_owned();
            let qdd = data.aba_dinv[i][(0, 0)] * (data.aba_uvec[iv] - u.dot(&ai));
            data.ddq[iv] = qdd;
            ai += data.joint_jacobians.fixed_view::<6, 1>(0, iv) * qdd;
        }
        data.world_acceleration[i] = to_motion(&ai);
    }
    Ok(())
}
