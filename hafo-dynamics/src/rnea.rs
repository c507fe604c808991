//! Recursive Newton-Euler algorithm (inverse dynamics), non-linear effects and generalised gravity.

use crate::data::Data;
use crate::error::{check_vec, InputError};
use crate::forward_kinematics::placement_step;
use crate::joint_calc::{add_joint_motion, joint_force, joint_motion};
use crate::model::Model;
use crate::spatial::{Force, Motion};
use nalgebra::DVector;

/// What the forward pass includes.
#[derive(Clone, Copy, PartialEq)]
enum Terms {
    /// Velocity, acceleration and gravity.
    Full,
    /// Velocity and gravity (a = 0).
    NoAcceleration,
    /// Gravity only (v = a = 0).
    GravityOnly,
}

/// Forward pass (body frames): placements, velocities, accelerations with gravity, body forces.
fn forward_pass(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    v: &[f64],
    a: &[f64],
    terms: Terms,
    fext: Option<&[Force]>,
) -> Result<(), InputError> {
    // The world "accelerates" upwards by -g so that gravity enters as an inertial force.
    let a0 = Motion::new(-model.gravity, nalgebra::Vector3::zeros());
    for i in 1..model.njoints() {
        placement_step(model, data, i, q)?;
        let j = &model.joints[i];
        let (iv, nv) = (j.idx_v, j.nv);
        let p = j.parent.0;
        let x = &data.parent_from_body[i];
        let inertia = &model.bodies[i].inertia;
        // Propagate the velocity and the acceleration (minus gravity) from the parent.
        let (vi, mut ai) = match terms {
            Terms::GravityOnly => {
                let ap = if p == 0 {
                    a0
                } else {
                    data.body_acceleration_gravity[p]
                };
                (Motion::zero(), x.act_inv(&ap))
            }
            _ => {
                let vj = joint_motion(&j.jtype, &v[iv..iv + nv]);
                if p == 0 {
                    (vj, x.act_inv(&a0))
                } else {
                    let vp = x.act_inv(&data.body_velocity[p]);
                    (
                        vp + vj,
                        x.act_inv(&data.body_acceleration_gravity[p]) + vp.cross(&vj),
                    )
                }
            }
        };
        if terms == Terms::Full {
            add_joint_motion(&j.jtype, &mut ai, &a[iv..iv + nv]);
        }
        // Body force f_i = I a_i + v_i ×* I v_i - f_ext,i.
        let mut fi = inertia.mul_motion(&ai);
        if terms != Terms::GravityOnly {
            fi += vi.cross_force(&inertia.mul_motion(&vi));
        }
        if let Some(fe) = fext {
            fi -= fe[i];
        }
        data.body_velocity[i] = vi;
        data.body_acceleration_gravity[i] = ai;
        data.body_force[i] = fi;
    }
    Ok(())
}

/// Backward pass: joint torques `out = Sᵀ f_i` and force accumulation into the parents.
fn backward_pass(model: &Model, data: &mut Data, out: &mut DVector<f64>) {
    for i in (1..model.njoints()).rev() {
        let j = &model.joints[i];
        let fi = data.body_force[i];
        joint_force(
            &j.jtype,
            &fi,
            &mut out.as_mut_slice()[j.idx_v..j.idx_v + j.nv],
        );
        let p = j.parent.0;
        if p != 0 {
            let fp = data.parent_from_body[i].act_force(&fi);
            data.body_force[p] += fp;
        }
    }
}

/// Rotor inertia torques `armature ∘ a` (as Pinocchio, consistent with the CRBA diagonal).
fn add_armature(model: &Model, a: &[f64], tau: &mut DVector<f64>) {
    for ((t, arm), acc) in tau.iter_mut().zip(model.armature.iter()).zip(a) {
        *t += arm * acc;
    }
}

fn check_fext(model: &Model, fext: &[Force]) -> Result<(), InputError> {
    if fext.len() != model.njoints() {
        return Err(InputError::WrongLength {
            what: "fext",
            expected: model.njoints(),
            got: fext.len(),
        });
    }
    if let Some((index, f)) = fext.iter().enumerate().find(|(_, f)| !f.is_finite()) {
        let value = f
            .linear
            .iter()
            .chain(f.angular.iter())
            .copied()
            .find(|x| !x.is_finite())
            .unwrap_or(f64::NAN);
        return Err(InputError::NonFinite {
            what: "fext",
            index,
            value,
        });
    }
    Ok(())
}

/// Inverse dynamics `τ = M(q) a + C(q, v) v + g(q)` (recursive Newton-Euler, body frames), armature
/// torques `armature ∘ a` included (as in Pinocchio, matching the CRBA diagonal).
///
/// Writes `data.tau` (`[nv]`), and `data.parent_from_body`, `data.world_from_body`, `data.body_velocity`,
/// `data.body_acceleration_gravity`, `data.body_force` (subtree forces after the call).
pub fn rnea(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    v: &[f64],
    a: &[f64],
) -> Result<(), InputError> {
    check_vec("q", q, model.nq)?;
    check_vec("v", v, model.nv)?;
    check_vec("a", a, model.nv)?;
    forward_pass(model, data, q, v, a, Terms::Full, None)?;
    let mut tau = std::mem::take(&mut data.tau);
    backward_pass(model, data, &mut tau);
    add_armature(model, a, &mut tau);
    data.tau = tau;
    Ok(())
}

/// [`rnea`] with external forces: `fext[i]` (`[njoints]`, entry 0 ignored) acts on body `i` and is
/// expressed in body frame `i` (at its origin). `τ = M a + C v + g - Σ Jᵢᵀ fext,i`.
pub fn rnea_with_external_forces(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    v: &[f64],
    a: &[f64],
    fext: &[Force],
) -> Result<(), InputError> {
    check_vec("q", q, model.nq)?;
    check_vec("v", v, model.nv)?;
    check_vec("a", a, model.nv)?;
    check_fext(model, fext)?;
    forward_pass(model, data, q, v, a, Terms::Full, Some(fext))?;
    let mut tau = std::mem::take(&mut data.tau);
    backward_pass(model, data, &mut tau);
    add_armature(model, a, &mut tau);
    data.tau = tau;
    Ok(())
}

/// Non-linear effects `C(q, v) v + g(q)` (= rnea(q, v, 0)).
///
/// Writes `data.nle` (`[nv]`) and the same kinematic fields as [`rnea`].
pub fn nonlinear_effects(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    v: &[f64],
) -> Result<(), InputError> {
    check_vec("q", q, model.nq)?;
    check_vec("v", v, model.nv)?;
    forward_pass(model, data, q, v, &[], Terms::NoAcceleration, None)?;
    let mut nle = std::mem::take(&mut data.nle);
    backward_pass(model, data, &mut nle);
    data.nle = nle;
    Ok(())
}

/// Generalised gravity `g(q)` (= rnea(q, 0, 0)).
///
/// Writes `data.gravity_torque` (`[nv]`), placements, and `data.body_force`; `data.body_velocity` is
/// set to zero.
pub fn generalized_gravity(model: &Model, data: &mut Data, q: &[f64]) -> Result<(), InputError> {
    check_vec("q", q, model.nq)?;
    forward_pass(model, data, q, &[], &[], Terms::GravityOnly, None)?;
    let mut g = std::mem::take(&mut data.gravity_torque);
    backward_pass(model, data, &mut g);
    data.gravity_torque = g;
    Ok(())
}
