//! Reusable proptest strategies: random but physically plausible reward snapshots.

use hafo_rewards::RewardSnapshot;
use proptest::collection::vec;
use proptest::prelude::*;

/// A 3-vector with components in ±`r`.
pub fn v3(r: f64) -> impl Strategy<Value = [f64; 3]> {
    [-r..=r, -r..=r, -r..=r]
}

/// Spring-force magnitude: exactly 0 half of the time, else in (0, 1000] N.
pub fn spring_norm() -> impl Strategy<Value = f64> {
    prop_oneof![Just(0.0), 1e-9..1000.0f64]
}

/// A random snapshot: 1..=15 lower and 0..=14 upper joints, 0..=4 feet, 1..=4 foot-point pairs. Joint errors are kept
/// within ±1.5 rad of defaults/targets and velocity errors within ±6 m/s, so every tracking kernel's exponent stays
/// far above the underflow limit (e²/σ < 745).
pub fn snapshot() -> impl Strategy<Value = RewardSnapshot> {
    (1usize..=15, 0usize..=14, 0usize..=4, 1usize..=4).prop_flat_map(|(nl, nu, nf, np)| {
        let n = nl + nu;
        let joints = (
            vec(-1.0..1.0f64, n),                // defaults
            vec(-1.5..1.5f64, n),                // offsets of q from defaults
            vec(-1.0..1.0f64, nu),               // offsets of the upper targets from q
            vec(-20.0..20.0f64, n),              // q̇
            vec(-1e3..1e3f64, n),                // q̈
            vec(-300.0..300.0f64, n),            // τ
            vec(0.0..300.0f64, n),               // τ_max
            vec((-3.0..0.0f64, 0.0..6.0f64), n), // lower limit, range width
        );
        let actions = (
            vec(-5.0..5.0f64, nl),
            vec(-5.0..5.0f64, nl),
            vec(-5.0..5.0f64, nu),
            vec(-5.0..5.0f64, nu),
        );
        let feet = (
            vec(v3(1.0), nf),
            vec(v3(3.0), nf),
            vec(v3(800.0), nf),
            vec(0.0..2.0f64, nf),
            vec(any::<bool>(), nf),
            vec(v3(0.5), np),
            vec(v3(0.5), np),
        );
        let base = (
            (1e-3..0.1f64, v3(1.0), v3(1.0)),
            (0.0..1.5f64, 0.3..1.0f64),
            (v3(3.0), v3(3.0), [-3.0..3.0f64, -3.0..3.0f64], -3.0..3.0f64),
            (spring_norm(), any::<bool>()),
        );
        (Just(nl), joints, actions, feet, base).prop_map(|(nl, j, a, f, b)| {
            let (q0, dq, dt_up, qd, qdd, tau, tau_max, lim) = j;
            let q: Vec<f64> = q0.iter().zip(&dq).map(|(a, b)| a + b).collect();
            let targets: Vec<f64> = q[nl..].iter().zip(&dt_up).map(|(a, b)| a + b).collect();
            let (lo, hi): (Vec<f64>, Vec<f64>) = lim.iter().map(|(l, w)| (*l, l + w)).unzip();
            let ((dt, g, gt), (h, ht), (v, w, c, cw), (spring, term)) = b;
            RewardSnapshot {
                dt,
                projected_gravity: g,
                torso_projected_gravity: gt,
                feet_projected_gravity: f.0,
                base_height: h,
                base_height_target: ht,
                base_lin_vel: v,
                base_ang_vel: w,
                lin_vel_command: c,
                yaw_rate_command: cw,
                n_lower_dofs: nl,
                dof_pos: q,
                default_dof_pos: q0,
                dof_vel: qd,
                dof_acc: qdd,
                torques: tau,
                torque_limits: tau_max,
                dof_pos_limits_low: lo,
                dof_pos_limits_high: hi,
                upper_dof_targets: targets,
                lower_actions: a.0,
                last_lower_actions: a.1,
                upper_actions: a.2,
                last_upper_actions: a.3,
                feet_velocities: f.1,
                feet_contact_forces: f.2,
                feet_air_time: f.3,
                feet_first_contact: f.4,
                left_foot_points: f.5,
                right_foot_points: f.6,
                spring_force_norm: spring,
                terminated: term,
            }
        })
    })
}

/// The names of the snapshot's floating-point fields, in the order [`poison`] indexes them.
pub const FLOAT_FIELDS: [&str; 30] = [
    "dt",
    "projected_gravity",
    "torso_projected_gravity",
    "feet_projected_gravity",
    "base_height",
    "base_height_target",
    "base_lin_vel",
    "base_ang_vel",
    "lin_vel_command",
    "yaw_rate_command",
    "dof_pos",
    "default_dof_pos",
    "dof_vel",
    "dof_acc",
    "torques",
    "torque_limits",
    "dof_pos_limits_low",
    "dof_pos_limits_high",
    "upper_dof_targets",
    "lower_actions",
    "last_lower_actions",
    "upper_actions",
    "last_upper_actions",
    "feet_velocities",
    "feet_contact_forces",
    "feet_air_time",
    "left_foot_points",
    "right_foot_points",
    "spring_force_norm",
    "dof_pos", // listed twice so the joint arrays are hit more often
];

/// Overwrite one element of floating-point field `FLOAT_FIELDS[which]` (element `pos` modulo its length) with `bad`.
/// Returns the field name and flat element index, or `None` if that field is empty in this snapshot.
pub fn poison(
    s: &mut RewardSnapshot,
    which: usize,
    pos: usize,
    bad: f64,
) -> Option<(&'static str, usize)> {
    fn set(v: &mut [f64], pos: usize, bad: f64) -> Option<usize> {
        if v.is_empty() {
            return None;
        }
        let i = pos % v.len();
        v[i] = bad;
        Some(i)
    }
    let name = FLOAT_FIELDS[which % FLOAT_FIELDS.len()];
    let index = match name {
        "dt" => set(std::slice::from_mut(&mut s.dt), pos, bad),
        "projected_gravity" => set(&mut s.projected_gravity, pos, bad),
        "torso_projected_gravity" => set(&mut s.torso_projected_gravity, pos, bad),
        "feet_projected_gravity" => set(s.feet_projected_gravity.as_flattened_mut(), pos, bad),
        "base_height" => set(std::slice::from_mut(&mut s.base_height), pos, bad),
        "base_height_target" => set(std::slice::from_mut(&mut s.base_height_target), pos, bad),
        "base_lin_vel" => set(&mut s.base_lin_vel, pos, bad),
        "base_ang_vel" => set(&mut s.base_ang_vel, pos, bad),
        "lin_vel_command" => set(&mut s.lin_vel_command, pos, bad),
        "yaw_rate_command" => set(std::slice::from_mut(&mut s.yaw_rate_command), pos, bad),
        "dof_pos" => set(&mut s.dof_pos, pos, bad),
        "default_dof_pos" => set(&mut s.default_dof_pos, pos, bad),
        "dof_vel" => set(&mut s.dof_vel, pos, bad),
        "dof_acc" => set(&mut s.dof_acc, pos, bad),
        "torques" => set(&mut s.torques, pos, bad),
        "torque_limits" => set(&mut s.torque_limits, pos, bad),
        "dof_pos_limits_low" => set(&mut s.dof_pos_limits_low, pos, bad),
        "dof_pos_limits_high" => set(&mut s.dof_pos_limits_high, pos, bad),
        "upper_dof_targets" => set(&mut s.upper_dof_targets, pos, bad),
        "lower_actions" => set(&mut s.lower_actions, pos, bad),
        "last_lower_actions" => set(&mut s.last_lower_actions, pos, bad),
        "upper_actions" => set(&mut s.upper_actions, pos, bad),
        "last_upper_actions" => set(&mut s.last_upper_actions, pos, bad),
        "feet_velocities" => set(s.feet_velocities.as_flattened_mut(), pos, bad),
        "feet_contact_forces" => set(s.feet_contact_forces.as_flattened_mut(), pos, bad),
        "feet_air_time" => set(&mut s.feet_air_time, pos, bad),
        "left_foot_points" => set(s.left_foot_points.as_flattened_mut(), pos, bad),
        "right_foot_points" => set(s.right_foot_points.as_flattened_mut(), pos, bad),
        "spring_force_norm" => set(std::slice::from_mut(&mut s.spring_force_norm), pos, bad),
        _ => unreachable!("every FLOAT_FIELDS entry is matched"),
    }?;
    Some((name, index))
}
