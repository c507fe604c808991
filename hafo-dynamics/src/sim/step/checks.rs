//! Finiteness checks: the inputs before a step changes anything, the new state after it, and the
//! translation of the rigid-body algorithms' input errors into step errors naming environment and body.

use nalgebra::DVector;

use crate::error::InputError;
use crate::sim::error::StepError;

use super::data::SimData;
use super::model::SimModel;

/// `Err(NonFinite)` for the first non-finite `(index, value)` of `values`; `body_of` names the body of
/// an index.
pub(super) fn ensure_finite<'a>(
    env: usize,
    quantity: &'static str,
    mut values: impl Iterator<Item = (usize, f64)>,
    body_of: impl FnOnce(usize) -> &'a str,
) -> Result<(), StepError> {
    match values.find(|(_, x)| !x.is_finite()) {
        None => Ok(()),
        Some((index, value)) => Err(StepError::NonFinite {
            env,
            body: body_of(index).to_string(),
            quantity,
            index,
            value,
        }),
    }
}

/// `(index, value)` pairs of a vector.
fn indexed(x: &DVector<f64>) -> impl Iterator<Item = (usize, f64)> + '_ {
    x.iter().copied().enumerate()
}

/// A rigid-body algorithm's input error as a step error naming the environment and the body.
pub(crate) fn input_error(sm: &SimModel, env: usize, e: InputError) -> StepError {
    match e {
        InputError::DegenerateQuaternion { joint, norm } => StepError::Degenerate {
            env,
            body: sm
                .model
                .joint_id(&joint)
                .map_or(joint, |j| sm.model.bodies()[j.0].name.clone()),
            quantity: "free-flyer quaternion norm",
            value: norm,
        },
        InputError::NotPositiveDefinite { dof, value } => StepError::Degenerate {
            env,
            body: sm.body_name_of_dof(dof).to_string(),
            quantity: "mass matrix pivot",
            value,
        },
        InputError::NonFinite { what, index, value } => StepError::NonFinite {
            env,
            body: if what == "q" {
                sm.body_name_of_q(index)
            } else {
                sm.body_name_of_dof(index)
            }
            .to_string(),
            quantity: what,
            index,
            value,
        },
        error => StepError::Input { env, error },
    }
}

/// True when every entry is finite.
#[inline]
fn all_finite(x: &[f64]) -> bool {
    x.iter().all(|v| v.is_finite())
}

/// Rejects non-finite state, PD commands and wrenches before anything is computed.
pub(super) fn check_inputs(sm: &SimModel, sd: &SimData) -> Result<(), StepError> {
    // Fast path: everything finite.
    let pd = &sd.pd;
    if all_finite(sd.q.as_slice())
        && all_finite(sd.v.as_slice())
        && [&pd.kp, &pd.kd, &pd.q_target, &pd.v_target, &pd.tau_ff]
            .iter()
            .all(|x| all_finite(x))
        && sd.external.iter().all(|w| {
            all_finite(w.force.as_slice())
                && all_finite(w.torque.as_slice())
                && all_finite(w.point.as_slice())
        })
    {
        return Ok(());
    }
    // Find and name the first offending value.
    let env = sd.env_index;
    let bodies = sm.model.bodies();
    ensure_finite(env, "q", indexed(&sd.q), |i| sm.body_name_of_q(i))?;
    ensure_finite(env, "v", indexed(&sd.v), |i| sm.body_name_of_dof(i))?;
    let commands = (0..sm.actuators.len()).flat_map(|a| {
        [
            pd.kp[a],
            pd.kd[a],
            pd.q_target[a],
            pd.v_target[a],
            pd.tau_ff[a],
        ]
        .map(|x| (a, x))
    });
    ensure_finite(env, "pd command", commands, |a| {
        &bodies[sm.actuators[a].joint.0].name
    })?;
    let wrenches = sd.external.iter().enumerate().flat_map(|(b, w)| {
        w.force
            .iter()
            .chain(w.torque.iter())
            .chain(w.point.iter())
            .map(move |&x| (b, x))
    });
    ensure_finite(env, "external wrench", wrenches, |b| &bodies[b].name)
}

/// Checks the new state for non-finite values.
pub(super) fn check_state(sm: &SimModel, sd: &SimData) -> Result<(), StepError> {
    let env = sd.env_index;
    ensure_finite(env, "acceleration", indexed(&sd.acc), |i| {
        sm.body_name_of_dof(i)
    })?;
    ensure_finite(env, "v", indexed(&sd.v), |i| sm.body_name_of_dof(i))?;
    ensure_finite(env, "q", indexed(&sd.q), |i| sm.body_name_of_q(i))
}
