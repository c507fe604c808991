//! The semi-implicit Euler step: positions → velocities → actuation → external wrenches → the factor of
//! M̃ = M + dt·K and the free acceleration → constraint solve → integration on the manifold.

use crate::sim::collision::collide;
use crate::sim::core;
use crate::sim::error::StepError;

use super::checks::{check_state, input_error};
use super::constraints::constraints;
use super::data::SimData;
use super::forces::{external_forces, pd_torques};
use super::model::SimModel;

/// Semi-implicit Euler step with contacts, limits, implicit PD and damping.
pub(super) fn step_euler(sm: &SimModel, sd: &mut SimData) -> Result<(), StepError> {
    let m = &sm.model;
    let dt = sm.config.dt;
    let nv = m.nv;
    let env = sd.env_index;
    // ---- positions: placements, world motion subspaces and M (the crate's CRBA); narrow phase ----
    crate::crba(m, &mut sd.data, sd.q.as_slice()).map_err(|e| input_error(sm, env, e))?;
    collide(
        &sm.shapes,
        &sm.env,
        |b| sd.data.world_from_body[b.0],
        &mut sd.contacts,
    );
    if sd.contacts.len() > sm.max_contacts {
        return Err(StepError::TooManyContacts {
            env,
            contacts: sd.contacts.len(),
            capacity: sm.max_contacts,
        });
    }
    // ---- velocities: bias forces (and body twists) from the CRBA's kinematics; passive damping ----
    core::bias_forces(
        m,
        &sd.data.world_from_body,
        &sd.data.joint_jacobians,
        sd.v.as_slice(),
        &mut sd.world_velocity,
        &mut sd.bias,
        &mut sd.data.nle,
    );
    let damping = m.damping();
    for k in 0..nv {
        sd.tau_passive[k] = -damping[k] * sd.v[k];
        sd.implicit_diag[k] = damping[k];
    }
    // ---- actuation: PD with clipping; unclipped kd goes to the implicit diagonal ----
    pd_torques(
        sm,
        &sd.pd,
        sd.q.as_slice(),
        sd.v.as_slice(),
        &mut sd.tau_actuator,
        &mut sd.clipped,
    );
    for (a, act) in sm.actuators.iter().enumerate() {
        if !sd.clipped[a] {
            sd.implicit_diag[act.idx_v] += sd.pd.kd[a];
        }
    }
    // ---- external wrenches ----
    external_forces(sm, sd);
    // ---- factor M̃ = M + dt·K (the crate's LTDL) and the free acceleration ----
    let mm = sd.data.mass_matrix.as_mut_slice();
    for (k, kd) in sd.implicit_diag.iter().enumerate() {
        mm[k * nv + k] += dt * kd;
    }
    crate::ltdl_factor(m, &mut sd.data).map_err(|e| input_error(sm, env, e))?;
    for k in 0..nv {
        sd.acc_free[k] =
            sd.tau_actuator[k] + sd.tau_passive[k] + sd.tau_external[k] - sd.data.nle[k];
    }
    crate::ltdl_solve_in_place(m, &sd.data, sd.acc_free.as_mut_slice())
        .map_err(|e| input_error(sm, env, e))?;
    // ---- constraint solve ----
    constraints(sm, sd)?;
    // ---- integration on the manifold: v ← v + dt·a, q ← q ⊕ dt·v (the crate's integrate) ----
    for k in 0..nv {
        sd.v[k] += dt * sd.acc[k];
        sd.rk.dq[k] = dt * sd.v[k];
    }
    crate::integrate(
        m,
        sd.q.as_slice(),
        sd.rk.dq.as_slice(),
        sd.rk.qs.as_mut_slice(),
    )
    .map_err(|e| input_error(sm, env, e))?;
    std::mem::swap(&mut sd.q, &mut sd.rk.qs);
    check_state(sm, sd)
}
