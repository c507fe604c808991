//! Generalised forces the step applies besides the constraints: the PD actuators (with clipping at the
//! effort limit) and the external wrenches.

use nalgebra::{DVector, Vector3};

use crate::sim::actuator::{pd_torque, PdControl};
use crate::sim::core;

use super::data::SimData;
use super::model::SimModel;

/// PD torques of every actuator at (q, v) into `tau` (other entries zero) and their clipping flags.
pub(super) fn pd_torques(
    sm: &SimModel,
    pd: &PdControl,
    q: &[f64],
    v: &[f64],
    tau: &mut DVector<f64>,
    clipped: &mut [bool],
) {
    tau.fill(0.0);
    let effort = sm.model.effort_limit();
    for (a, act) in sm.actuators.iter().enumerate() {
        let k = act.idx_v;
        let (t, c) = pd_torque(
            pd.kp[a],
            pd.kd[a],
            pd.q_target[a],
            pd.v_target[a],
            pd.tau_ff[a],
            q[act.idx_q],
            v[k],
            effort[k],
        );
        tau[k] = t;
        clipped[a] = c;
    }
}

/// Generalised forces of the external wrenches: τ = J_pᵀ f + J_ωᵀ τ_w, into `sd.tau_external`.
pub(super) fn external_forces(sm: &SimModel, sd: &mut SimData) {
    sd.tau_external.fill(0.0);
    for (b, w) in sd.external.iter().enumerate().skip(1) {
        if w.force == Vector3::zeros() && w.torque == Vector3::zeros() {
            continue;
        }
        for &k in &sm.chains[b] {
            let s = core::jac_column(&sd.data.joint_jacobians, k);
            let vp = s.linear + s.angular.cross(&w.point);
            sd.tau_external[k] += vp.dot(&w.force) + s.angular.dot(&w.torque);
        }
    }
}
