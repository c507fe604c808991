//! Configuration-space operations: neutral, integrate, difference, random, normalise.
//!
//! 1-DoF joints live in ℝ; a free flyer lives in SE(3) with q = [x y z, qx qy qz qw] and a body-frame
//! twist as velocity, so `integrate(q, v) = q · exp6(v)` (pose composed on the right, Pinocchio).

use crate::error::{check_vec, InputError};
use crate::joint_calc::quat_to_matrix;
use crate::model::{JointType, Model};
use crate::spatial::{Motion, SE3};
use nalgebra::{Quaternion, UnitQuaternion, Vector3};
use rand::Rng;

fn check_out(what: &'static str, out: &[f64], n: usize) -> Result<(), InputError> {
    if out.len() != n {
        return Err(InputError::WrongLength {
            what,
            expected: n,
            got: out.len(),
        });
    }
    Ok(())
}

/// Writes the neutral configuration (zeros, identity quaternions [0 0 0 1]) into `out` (`[nq]`).
pub fn neutral_into(model: &Model, out: &mut [f64]) -> Result<(), InputError> {
    check_out("out", out, model.nq)?;
    out.fill(0.0);
    for j in &model.joints[1..] {
        if j.jtype == JointType::FreeFlyer {
            out[j.idx_q + 6] = 1.0;
        }
    }
    Ok(())
}

/// The neutral configuration (`[nq]`).
pub fn neutral(model: &Model) -> nalgebra::DVector<f64> {
    let mut q = nalgebra::DVector::zeros(model.nq);
    // The length is right by construction.
    let _ = neutral_into(model, q.as_mut_slice());
    q
}

/// `out = q ⊕ v`: the configuration reached from `q` moving with constant velocity `v` for unit time
/// (scale `v` by dt for a time step). `out` (`[nq]`) may not alias `q`.
pub fn integrate(model: &Model, q: &[f64], v: &[f64], out: &mut [f64]) -> Result<(), InputError> {
    check_vec("q", q, model.nq)?;
    check_vec("v", v, model.nv)?;
    check_out("out", out, model.nq)?;
    for j in &model.joints[1..] {
        let (iq, iv) = (j.idx_q, j.idx_v);
        if j.jtype == JointType::FreeFlyer {
            // Pose ∘ exp6(v): translation p + R t, quaternion q ⊗ exp(ω) in the same hemisphere as q.
            let r0 = quat_to_matrix(&q[iq + 3..iq + 7], j)?;
            let step = SE3::exp6(&Motion::from_slice(&v[iv..iv + 6]));
            let t = Vector3::new(q[iq], q[iq + 1], q[iq + 2]) + r0 * step.translation;
            let q0 = Quaternion::new(q[iq + 6], q[iq + 3], q[iq + 4], q[iq + 5]);
            let dq =
                UnitQuaternion::from_scaled_axis(Vector3::new(v[iv + 3], v[iv + 4], v[iv + 5]));
            let mut q1 = (q0 / q0.norm()) * dq.into_inner();
            q1 /= q1.norm();
            if q1.dot(&q0) < 0.0 {
                q1 = -q1;
            }
            out[iq..iq + 3].copy_from_slice(t.as_slice());
            out[iq + 3] = q1.i;
            out[iq + 4] = q1.j;
            out[iq + 5] = q1.k;
            out[iq + 6] = q1.w;
        } else {
            out[iq] = q[iq] + v[iv];
        }
    }
    Ok(())
}

/// `out = q1 ⊖ q0`: the velocity `v` (`[nv]`) with `integrate(q0, v) = q1` (free flyer:
/// `log6(M0⁻¹ M1)`, the shortest rotation).
pub fn difference(
    model: &Model,
    q0: &[f64],
    q1: &[f64],
    out: &mut [f64],
) -> Result<(), InputError> {
    check_vec("q0", q0, model.nq)?;
    check_vec("q1", q1, model.nq)?;
    check_out("out", out, model.nv)?;
    for j in &model.joints[1..] {
        let (iq, iv) = (j.idx_q, j.idx_v);
        if j.jtype == JointType::FreeFlyer {
            let m0 = SE3::new(
                quat_to_matrix(&q0[iq + 3..iq + 7], j)?,
                Vector3::from_column_slice(&q0[iq..iq + 3]),
            );
            let m1 = SE3::new(
                quat_to_matrix(&q1[iq + 3..iq + 7], j)?,
                Vector3::from_column_slice(&q1[iq..iq + 3]),
            );
            let d = m0.inverse_compose(&m1).log6();
            out[iv..iv + 3].copy_from_slice(d.linear.as_slice());
            out[iv + 3..iv + 6].copy_from_slice(d.angular.as_slice());
        } else {
            out[iv] = q1[iq] - q0[iq];
        }
    }
    Ok(())
}

/// A sampling interval for a coordinate with bounds `[lo, hi]` (infinite sides replaced by a window of
/// half-width `w`).
fn interval(lo: f64, hi: f64, w: f64) -> (f64, f64) {
    match (lo.is_finite(), hi.is_finite()) {
        (true, true) => (lo, hi),
        (true, false) => (lo, lo + 2.0 * w),
        (false, true) => (hi - 2.0 * w, hi),
        (false, false) => (-w, w),
    }
}

/// A random configuration (`[nq]` into `out`): every coordinate uniform within its limits (unbounded
/// revolute joints in [-π, π], unbounded translations in [-1, 1] m), free-flyer rotations uniform on
/// SO(3). Deterministic for a seeded `rng`.
pub fn random_configuration<R: Rng + ?Sized>(
    model: &Model,
    rng: &mut R,
    out: &mut [f64],
) -> Result<(), InputError> {
    check_out("out", out, model.nq)?;
    let (lo, hi) = (&model.lower_position_limit, &model.upper_position_limit);
    for j in &model.joints[1..] {
        let iq = j.idx_q;
        let w = if matches!(j.jtype, JointType::Revolute(_)) {
            std::f64::consts::PI
        } else {
            1.0
        };
        let n = if j.jtype == JointType::FreeFlyer {
            3
        } else {
            1
        };
        for k in iq..iq + n {
            let (a, b) = interval(lo[k], hi[k], w);
            out[k] = a + (b - a) * rng.random::<f64>();
        }
        if j.jtype == JointType::FreeFlyer {
            // Shoemake's uniform quaternion.
            let (u1, u2, u3): (f64, f64, f64) = (rng.random(), rng.random(), rng.random());
            let tau = std::f64::consts::TAU;
            let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
            out[iq + 3] = a * (tau * u2).sin();
            out[iq + 4] = a * (tau * u2).cos();
            out[iq + 5] = b * (tau * u3).sin();
            out[iq + 6] = b * (tau * u3).cos();
        }
    }
    Ok(())
}

/// Normalises the free-flyer quaternions of `q` in place (`[nq]`).
pub fn normalize(model: &Model, q: &mut [f64]) -> Result<(), InputError> {
    check_vec("q", q, model.nq)?;
    for j in &model.joints[1..] {
        if j.jtype == JointType::FreeFlyer {
            let s = &mut q[j.idx_q + 3..j.idx_q + 7];
            let n = s.iter().map(|x| x * x).sum::<f64>().sqrt();
            if n < 1e-10 {
                return Err(InputError::DegenerateQuaternion {
                    joint: j.name.clone(),
                    norm: n,
                });
            }
            s.iter_mut().for_each(|x| *x /= n);
        }
    }
    Ok(())
}
