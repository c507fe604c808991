//! Classic fourth-order Runge-Kutta for contact-free validation runs (contacts and joint limits are
//! ignored; PD, damping and external wrenches are explicit).

use nalgebra::DVector;

use crate::sim::core;
use crate::sim::error::StepError;

use super::checks::{check_state, input_error};
use super::data::SimData;
use super::forces::{external_forces, pd_torques};
use super::model::SimModel;

/// Contact-free acceleration at (q, v) with explicit PD, damping and external wrenches, into
/// `sd.rk.ka[which]`.
fn free_acceleration(
    sm: &SimModel,
    sd: &mut SimData,
    q: &DVector<f64>,
    v: &DVector<f64>,
    which: usize,
) -> Result<(), StepError> {
    let m = &sm.model;
    let env = sd.env_index;
    crate::crba(m, &mut sd.data, q.as_slice()).map_err(|e| input_error(sm, env, e))?;
    core::bias_forces(
        m,
        &sd.data.world_from_body,
        &sd.data.joint_jacobians,
        v.as_slice(),
        &mut sd.world_velocity,
        &mut sd.bias,
        &mut sd.data.nle,
    );
    crate::ltdl_factor(m, &mut sd.data).map_err(|e| input_error(sm, env, e))?;
    pd_torques(
        sm,
        &sd.pd,
        q.as_slice(),
        v.as_slice(),
        &mut sd.tau_actuator,
        &mut sd.clipped,
    );
    external_forces(sm, sd);
    let damping = m.damping();
    let out = &mut sd.rk.ka[which];
    for k in 0..m.nv {
        out[k] = sd.tau_actuator[k] + sd.tau_external[k] - damping[k] * v[k] - sd.data.nle[k];
    }
    crate::ltdl_solve_in_place(m, &sd.data, out.as_mut_slice()).map_err(|e| input_error(sm, env, e))
}

/// Classic RK4 on (q, v), in its Runge-Kutta-Munthe-Kaas form on the free flyer's SE(3) (stage
/// velocities mapped to the tangent space at q0 by dexp⁻¹); no contacts or limits.
pub(super) fn step_rk4(sm: &SimModel, sd: &mut SimData) -> Result<(), StepError> {
    let m = &sm.model;
    let dt = sm.config.dt;
    let env = sd.env_index;
    sd.rk.q0.copy_from(&sd.q);
    sd.rk.v0.copy_from(&sd.v);
    let weights = [0.5 * dt, 0.5 * dt, dt];
    // Stage 1 at (q0, v0).
    sd.rk.kv[0].copy_from(&sd.rk.v0);
    let mut qs = std::mem::take(&mut sd.rk.qs);
    let mut vs = std::mem::take(&mut sd.tmp_nv);
    qs.copy_from(&sd.rk.q0);
    vs.copy_from(&sd.rk.v0);
    let mut result = free_acceleration(sm, sd, &qs, &vs, 0);
    for s in 1..4 {
        if result.is_err() {
            break;
        }
        // State of stage s: q = q0 ⊕ h·kv[s−1], v = v0 + h·ka[s−1].
        let h = weights[s - 1];
        for k in 0..m.nv {
            sd.rk.dq[k] = h * sd.rk.kv[s - 1][k];
            vs[k] = sd.rk.v0[k] + h * sd.rk.ka[s - 1][k];
        }
        result = crate::integrate(
            m,
            sd.rk.q0.as_slice(),
            sd.rk.dq.as_slice(),
            qs.as_mut_slice(),
        )
        .map_err(|e| input_error(sm, env, e));
        if result.is_err() {
            break;
        }
        // Tangent velocity at q0 (RKMK): kv = dexp⁻¹(ξ) v with ξ = h·kv[s−1] for the free flyer.
        let (done, rest) = sd.rk.kv.split_at_mut(s);
        rest[0].copy_from(&vs);
        core::dexp_inv_correct(m, &done[s - 1], h, &mut rest[0]);
        result = free_acceleration(sm, sd, &qs, &vs, s);
    }
    if result.is_ok() {
        // Combine: v = v0 + dt/6 (a1 + 2a2 + 2a3 + a4), q = q0 ⊕ dt/6 (v1 + 2v2 + 2v3 + v4).
        let (kv, ka) = (&sd.rk.kv, &sd.rk.ka);
        for k in 0..m.nv {
            let vk = (kv[0][k] + 2.0 * kv[1][k] + 2.0 * kv[2][k] + kv[3][k]) / 6.0;
            let ak = (ka[0][k] + 2.0 * ka[1][k] + 2.0 * ka[2][k] + ka[3][k]) / 6.0;
            sd.rk.dq[k] = dt * vk;
            sd.acc[k] = ak;
            sd.v[k] = sd.rk.v0[k] + dt * ak;
        }
        result = crate::integrate(
            m,
            sd.rk.q0.as_slice(),
            sd.rk.dq.as_slice(),
            sd.q.as_mut_slice(),
        )
        .map_err(|e| input_error(sm, env, e));
    }
    sd.rk.qs = qs;
    sd.tmp_nv = vs;
    result?;
    sd.contacts.clear();
    sd.contact_forces.clear();
    check_state(sm, sd)
}
