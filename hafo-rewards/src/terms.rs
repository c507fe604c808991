//! The reward terms as pure functions of a [`RewardInputs`] snapshot.
//!
//! Each function returns the term's *expression* (the paper's "Expression" column) without weight, dt or spring gate;
//! [`RewardModel`](crate::RewardModel) applies those. The functions assume validated inputs (finite values, matching
//! lengths); on unvalidated inputs they never panic but may return NaN.

use crate::config::{StandStillJoints, TermParams};
use crate::inputs::RewardInputs;
use crate::term::RewardTerm;

/// x² + y² of a 3-vector (the horizontal part of a projected gravity or angular velocity).
fn sq_norm_xy(v: &[f64; 3]) -> f64 {
    v[0] * v[0] + v[1] * v[1]
}

/// Σ x².
fn sum_sq(values: &[f64]) -> f64 {
    values.iter().map(|x| x * x).sum()
}

/// Σ (a − b)² over two equally long slices.
fn sum_sq_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

/// The tracking kernel exp(−e²/σ) for a squared error e² ≥ 0 and width σ > 0. Lies in (0, 1] mathematically; in
/// floating point it underflows to exactly 0 once e²/σ exceeds about 745.
#[must_use]
pub fn tracking_kernel(squared_error: f64, sigma: f64) -> f64 {
    (-squared_error / sigma).exp()
}

/// Orientation: ‖g_xy^root‖².
#[must_use]
pub fn orientation(inp: &RewardInputs) -> f64 {
    sq_norm_xy(&inp.projected_gravity)
}

/// Torso Orientation: ‖g_xy^torso‖² (HAFO squares it; FALCON used Σ|g_xy|).
#[must_use]
pub fn torso_orientation(inp: &RewardInputs) -> f64 {
    sq_norm_xy(&inp.torso_projected_gravity)
}

/// Lower-Body Action Rate: ‖a_t^lower − a_{t−1}^lower‖².
#[must_use]
pub fn lower_action_rate(inp: &RewardInputs) -> f64 {
    sum_sq_diff(inp.lower_actions, inp.last_lower_actions)
}

/// Feet Orientation: Σ_feet ‖g_xy^foot‖² (the table's squared norm, summed over the feet).
#[must_use]
pub fn feet_orientation(inp: &RewardInputs) -> f64 {
    inp.feet_projected_gravity.iter().map(sq_norm_xy).sum()
}

/// Termination: 1 if the episode ended this step by a failure, else 0.
#[must_use]
pub fn termination(inp: &RewardInputs) -> f64 {
    if inp.terminated {
        1.0
    } else {
        0.0
    }
}

/// Feet Parallel: Var(D) with D_i = ‖p_i^left − p_i^right‖ over the k matching foot-point pairs.
///
/// With parallel feet side by side every pair is equally far apart and the variance is 0; a toe-in, toe-out or
/// staggered stance makes the distances differ. `unbiased` divides by k − 1 (torch.var's default, as HOMIE), else by
/// k; a single pair gives 0 either way.
#[must_use]
pub fn feet_parallel(inp: &RewardInputs, unbiased: bool) -> f64 {
    let pairs = inp.left_foot_points.iter().zip(inp.right_foot_points);
    let distance = |(l, r): (&[f64; 3], &[f64; 3])| {
        let d = [l[0] - r[0], l[1] - r[1], l[2] - r[2]];
        (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
    };
    let k = inp.left_foot_points.len().min(inp.right_foot_points.len());
    if k < 2 {
        return 0.0;
    }
    // Two passes: the mean, then the squared deviations from it.
    let mean = pairs.clone().map(distance).sum::<f64>() / k as f64;
    let ss: f64 = pairs.map(|p| (distance(p) - mean).powi(2)).sum();
    let denom = if unbiased { k - 1 } else { k };
    ss / denom as f64
}

/// The joints selected for the stand-still penalty, with their defaults.
fn stand_still_slices<'a>(
    inp: &RewardInputs<'a>,
    joints: StandStillJoints,
) -> (&'a [f64], &'a [f64]) {
    let nl = inp
        .n_lower_dofs
        .min(inp.dof_pos.len())
        .min(inp.default_dof_pos.len());
    match joints {
        StandStillJoints::Lower => (&inp.dof_pos[..nl], &inp.default_dof_pos[..nl]),
        StandStillJoints::Upper => (&inp.dof_pos[nl..], &inp.default_dof_pos[nl..]),
    }
}

/// Lower-Body Stand Still (penalty row): ‖q − q^default‖ (Euclidean norm, not squared, as the table writes it) over the
/// selected joints; see [`StandStillJoints`] for why the default is the lower body.
#[must_use]
pub fn lower_stand_still_penalty(inp: &RewardInputs, joints: StandStillJoints) -> f64 {
    let (q, q0) = stand_still_slices(inp, joints);
    sum_sq_diff(q, q0).sqrt()
}

/// Base Height: (h − h_target)².
#[must_use]
pub fn base_height(inp: &RewardInputs) -> f64 {
    (inp.base_height - inp.base_height_target).powi(2)
}

/// Additional Torques: ‖τ‖² over all joints.
#[must_use]
pub fn additional_torques(inp: &RewardInputs) -> f64 {
    sum_sq(inp.torques)
}

/// Additional Dof Vel: ‖q̇‖² over all joints.
#[must_use]
pub fn additional_dof_vel(inp: &RewardInputs) -> f64 {
    sum_sq(inp.dof_vel)
}

/// Additional Dof Acc: ‖q̈‖² over all joints.
#[must_use]
pub fn additional_dof_acc(inp: &RewardInputs) -> f64 {
    sum_sq(inp.dof_acc)
}

/// Additional Action Rate: ‖a_t − a_{t−1}‖² over the whole-body action [a^lower, a^upper].
#[must_use]
pub fn additional_action_rate(inp: &RewardInputs) -> f64 {
    sum_sq_diff(inp.lower_actions, inp.last_lower_actions)
        + sum_sq_diff(inp.upper_actions, inp.last_upper_actions)
}

/// Horizontal Angular Velocity: ‖ω_xy‖² of the root (root frame).
#[must_use]
pub fn horizontal_ang_vel(inp: &RewardInputs) -> f64 {
    sq_norm_xy(&inp.base_ang_vel)
}

/// Linear X Velocity: exp(−(v_x* − v_x)²/σ).
#[must_use]
pub fn track_lin_vel_x(inp: &RewardInputs, sigma: f64) -> f64 {
    tracking_kernel(
        (inp.lin_vel_command[0] - inp.base_lin_vel[0]).powi(2),
        sigma,
    )
}

/// Linear Y Velocity: exp(−(v_y* − v_y)²/σ).
#[must_use]
pub fn track_lin_vel_y(inp: &RewardInputs, sigma: f64) -> f64 {
    tracking_kernel(
        (inp.lin_vel_command[1] - inp.base_lin_vel[1]).powi(2),
        sigma,
    )
}

/// Angular Yaw Velocity: exp(−(ω_z* − ω_z)²/σ).
#[must_use]
pub fn track_ang_vel_yaw(inp: &RewardInputs, sigma: f64) -> f64 {
    tracking_kernel((inp.yaw_rate_command - inp.base_ang_vel[2]).powi(2), sigma)
}

/// Upper-Body Dofs Position: exp(−‖q^upper* − q^upper‖²/σ).
#[must_use]
pub fn upper_dof_pos(inp: &RewardInputs, sigma: f64) -> f64 {
    let nl = inp.n_lower_dofs.min(inp.dof_pos.len());
    tracking_kernel(
        sum_sq_diff(inp.upper_dof_targets, &inp.dof_pos[nl..]),
        sigma,
    )
}

/// Lower-Body Stand Still (task row): exp(−‖q^lower − q^default‖²/σ).
#[must_use]
pub fn lower_stand_still(inp: &RewardInputs, sigma: f64) -> f64 {
    let (q, q0) = stand_still_slices(inp, StandStillJoints::Lower);
    tracking_kernel(sum_sq_diff(q, q0), sigma)
}

/// Alive: 1.
#[must_use]
pub fn alive(_inp: &RewardInputs) -> f64 {
    1.0
}

/// legged_gym dof_pos_limits over the joints `range`: Σ of the distance by which q leaves the soft limits
/// m ± ½·r·s (m the midpoint, r the width of the hard range, s = `soft_factor`).
#[must_use]
pub fn dof_pos_limits(inp: &RewardInputs, range: std::ops::Range<usize>, soft_factor: f64) -> f64 {
    let mut total = 0.0;
    for i in range {
        let (lo, hi) = (inp.dof_pos_limits_low[i], inp.dof_pos_limits_high[i]);
        let (mid, half) = (0.5 * (lo + hi), 0.5 * (hi - lo) * soft_factor);
        let q = inp.dof_pos[i];
        total += (mid - half - q).max(0.0) + (q - (mid + half)).max(0.0);
    }
    total
}

/// legged_gym torque_limits over the joints `range`: Σ max(|τ| − s·τ_max, 0), s = `soft_factor`.
#[must_use]
pub fn torque_limits(inp: &RewardInputs, range: std::ops::Range<usize>, soft_factor: f64) -> f64 {
    range
        .map(|i| (inp.torques[i].abs() - soft_factor * inp.torque_limits[i]).max(0.0))
        .sum()
}

/// legged_gym feet_air_time: Σ_feet (t_air − t_target)·first_contact, paid only when the commanded planar speed
/// ‖c_xy‖ exceeds `command_threshold` (0 otherwise). Positive for steps longer than the target, negative for shorter.
#[must_use]
pub fn feet_air_time(inp: &RewardInputs, target: f64, command_threshold: f64) -> f64 {
    let c = inp.lin_vel_command;
    if (c[0] * c[0] + c[1] * c[1]).sqrt() <= command_threshold {
        return 0.0;
    }
    inp.feet_air_time
        .iter()
        .zip(inp.feet_first_contact)
        .filter(|(_, &first)| first)
        .map(|(t, _)| t - target)
        .sum()
}

/// Feet slip (unitree_rl_gym G1 and FALCON "contact_no_vel"): Σ_feet ‖v_foot‖² over the feet in contact
/// (vertical contact force > `contact_threshold`).
#[must_use]
pub fn feet_slip(inp: &RewardInputs, contact_threshold: f64) -> f64 {
    inp.feet_velocities
        .iter()
        .zip(inp.feet_contact_forces)
        .filter(|(_, f)| f[2] > contact_threshold)
        .map(|(v, _)| v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
        .sum()
}

/// legged_gym feet_contact_forces: Σ_feet max(‖f_foot‖ − f_max, 0).
#[must_use]
pub fn feet_contact_forces(inp: &RewardInputs, max_force: f64) -> f64 {
    inp.feet_contact_forces
        .iter()
        .map(|f| ((f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt() - max_force).max(0.0))
        .sum()
}

/// The expression of any term (ungated, unweighted).
#[must_use]
pub fn expression(term: RewardTerm, inp: &RewardInputs, p: &TermParams) -> f64 {
    let n = inp.dof_pos.len();
    let nl = inp.n_lower_dofs.min(n);
    match term {
        RewardTerm::Orientation => orientation(inp),
        RewardTerm::TorsoOrientation => torso_orientation(inp),
        RewardTerm::LowerActionRate => lower_action_rate(inp),
        RewardTerm::FeetOrientation => feet_orientation(inp),
        RewardTerm::Termination => termination(inp),
        RewardTerm::FeetParallel => feet_parallel(inp, p.feet_parallel_unbiased),
        RewardTerm::LowerStandStillPenalty => {
            lower_stand_still_penalty(inp, p.stand_still_penalty_joints)
        }
        RewardTerm::BaseHeight => base_height(inp),
        RewardTerm::AdditionalTorques => additional_torques(inp),
        RewardTerm::AdditionalDofVel => additional_dof_vel(inp),
        RewardTerm::AdditionalDofAcc => additional_dof_acc(inp),
        RewardTerm::AdditionalActionRate => additional_action_rate(inp),
        RewardTerm::HorizontalAngVel => horizontal_ang_vel(inp),
        RewardTerm::TrackLinVelX => track_lin_vel_x(inp, p.velocity_tracking_sigma),
        RewardTerm::TrackLinVelY => track_lin_vel_y(inp, p.velocity_tracking_sigma),
        RewardTerm::TrackAngVelYaw => track_ang_vel_yaw(inp, p.velocity_tracking_sigma),
        RewardTerm::UpperDofPos => upper_dof_pos(inp, p.upper_dof_sigma),
        RewardTerm::LowerStandStill => lower_stand_still(inp, p.stand_still_sigma),
        RewardTerm::Alive => alive(inp),
        RewardTerm::DofPosLimitsLower => dof_pos_limits(inp, 0..nl, p.soft_dof_pos_limit),
        RewardTerm::DofPosLimitsUpper => dof_pos_limits(inp, nl..n, p.soft_dof_pos_limit),
        RewardTerm::TorqueLimitsLower => torque_limits(inp, 0..nl, p.soft_torque_limit),
        RewardTerm::TorqueLimitsUpper => torque_limits(inp, nl..n, p.soft_torque_limit),
        RewardTerm::FeetAirTime => {
            feet_air_time(inp, p.air_time_target, p.air_time_command_threshold)
        }
        RewardTerm::FeetSlip => feet_slip(inp, p.contact_force_threshold),
        RewardTerm::FeetContactForces => feet_contact_forces(inp, p.max_contact_force),
    }
}

#[cfg(test)]
mod tests {
    //! Every term against a value worked out by hand (written in the comment above each assertion).
    use super::*;
    use crate::inputs::RewardSnapshot;

    const EPS: f64 = 1e-12;

    fn close(a: f64, b: f64) {
        assert!((a - b).abs() <= EPS * (1.0 + b.abs()), "{a} != {b}");
    }

    /// 3 lower joints and 2 upper joints.
    fn snap() -> RewardSnapshot {
        RewardSnapshot::standing(3, 2)
    }

    #[test]
    fn orientation_terms() {
        let mut s = snap();
        s.projected_gravity = [0.3, -0.4, -0.866];
        s.torso_projected_gravity = [0.1, 0.2, -0.97];
        s.feet_projected_gravity = vec![[0.1, 0.0, -0.99], [0.0, -0.2, -0.98]];
        let i = s.as_inputs();
        // 0.09 + 0.16
        close(orientation(&i), 0.25);
        // 0.01 + 0.04
        close(torso_orientation(&i), 0.05);
        // 0.01 + 0.04
        close(feet_orientation(&i), 0.05);
    }

    #[test]
    fn action_rates() {
        let mut s = snap();
        s.lower_actions = vec![1.0, 0.5, -0.5];
        s.last_lower_actions = vec![0.0, 0.5, 0.5];
        s.upper_actions = vec![0.2, 0.0];
        s.last_upper_actions = vec![-0.1, 0.4];
        let i = s.as_inputs();
        // 1 + 0 + 1
        close(lower_action_rate(&i), 2.0);
        // 2 + 0.09 + 0.16
        close(additional_action_rate(&i), 2.25);
    }

    #[test]
    fn termination_indicator() {
        let mut s = snap();
        assert_eq!(termination(&s.as_inputs()), 0.0);
        s.terminated = true;
        assert_eq!(termination(&s.as_inputs()), 1.0);
    }

    #[test]
    fn feet_parallel_variance() {
        let mut s = snap();
        // Heel, ankle, toe of each foot; the toes point inward so D = (0.3, 0.25, 0.2).
        s.left_foot_points = vec![[-0.1, 0.15, 0.0], [0.0, 0.125, 0.0], [0.1, 0.1, 0.0]];
        s.right_foot_points = vec![[-0.1, -0.15, 0.0], [0.0, -0.125, 0.0], [0.1, -0.1, 0.0]];
        let i = s.as_inputs();
        // mean 0.25, deviations ±0.05, 0 → Σ = 0.005; unbiased /2, population /3.
        close(feet_parallel(&i, true), 0.0025);
        close(feet_parallel(&i, false), 0.005 / 3.0);
        // Parallel feet: all distances 0.3 → 0.
        s.left_foot_points = vec![[-0.1, 0.15, 0.0], [0.1, 0.15, 0.0]];
        s.right_foot_points = vec![[-0.1, -0.15, 0.0], [0.1, -0.15, 0.0]];
        close(feet_parallel(&s.as_inputs(), true), 0.0);
        // Distances use all three axes: D = (0.5 [3-4-5], 0.3) → mean 0.4, Σ dev² = 0.02, unbiased /1.
        s.left_foot_points = vec![[0.0, 0.3, 0.4], [0.0, 0.15, 0.0]];
        s.right_foot_points = vec![[0.0, 0.0, 0.0], [0.0, -0.15, 0.0]];
        close(feet_parallel(&s.as_inputs(), true), 0.02);
        // A single pair has no spread.
        s.left_foot_points.truncate(1);
        s.right_foot_points.truncate(1);
        assert_eq!(feet_parallel(&s.as_inputs(), true), 0.0);
    }

    #[test]
    fn stand_still_terms() {
        let mut s = snap();
        s.dof_pos = vec![0.3, 0.1, -0.4, 2.0, 1.0];
        s.default_dof_pos = vec![0.0, 0.1, 0.0, 0.0, 0.0];
        let i = s.as_inputs();
        // Lower: (0.3, 0, −0.4) → norm 0.5.
        close(lower_stand_still_penalty(&i, StandStillJoints::Lower), 0.5);
        // Upper (literal table): (2, 1) → √5.
        close(
            lower_stand_still_penalty(&i, StandStillJoints::Upper),
            5f64.sqrt(),
        );
        // exp(−0.25/0.25) = e^−1.
        close(lower_stand_still(&i, 0.25), (-1.0f64).exp());
    }

    #[test]
    fn base_height_and_angular_velocity() {
        let mut s = snap();
        s.base_height = 0.68;
        s.base_height_target = 0.78;
        s.base_ang_vel = [0.3, 0.4, 5.0];
        let i = s.as_inputs();
        // 0.1²
        close(base_height(&i), 0.01);
        // 0.09 + 0.16 (ω_z ignored)
        close(horizontal_ang_vel(&i), 0.25);
    }

    #[test]
    fn additional_squares() {
        let mut s = snap();
        s.torques = vec![10.0, -20.0, 0.0, 1.0, 2.0];
        s.dof_vel = vec![1.0, 2.0, 3.0, 0.0, -1.0];
        s.dof_acc = vec![100.0, 0.0, 0.0, 0.0, -10.0];
        let i = s.as_inputs();
        // 100 + 400 + 0 + 1 + 4
        close(additional_torques(&i), 505.0);
        // 1 + 4 + 9 + 0 + 1
        close(additional_dof_vel(&i), 15.0);
        // 10000 + 100
        close(additional_dof_acc(&i), 10100.0);
    }

    #[test]
    fn velocity_tracking() {
        let mut s = snap();
        s.lin_vel_command = [1.0, -0.5];
        s.base_lin_vel = [0.5, -0.5, 0.3];
        s.yaw_rate_command = 0.5;
        s.base_ang_vel = [0.0, 0.0, -0.5];
        let i = s.as_inputs();
        // exp(−0.25/0.25)
        close(track_lin_vel_x(&i, 0.25), (-1.0f64).exp());
        // exact tracking → 1
        close(track_lin_vel_y(&i, 0.25), 1.0);
        // exp(−1/0.25) = e^−4
        close(track_ang_vel_yaw(&i, 0.25), (-4.0f64).exp());
    }

    #[test]
    fn upper_tracking() {
        let mut s = snap();
        s.dof_pos = vec![9.0, 9.0, 9.0, 0.2, -0.1];
        s.upper_dof_targets = vec![0.5, 0.3];
        // errors 0.3, 0.4 → 0.25 → exp(−1); lower joints ignored.
        close(upper_dof_pos(&s.as_inputs(), 0.25), (-1.0f64).exp());
        // FALCON's σ = 0.1 → exp(−2.5)
        close(upper_dof_pos(&s.as_inputs(), 0.1), (-2.5f64).exp());
    }

    #[test]
    fn alive_is_one() {
        assert_eq!(alive(&snap().as_inputs()), 1.0);
    }

    #[test]
    fn position_limits() {
        let mut s = snap();
        s.dof_pos_limits_low = vec![-1.0, 0.0, -2.0, -1.0, -1.0];
        s.dof_pos_limits_high = vec![1.0, 2.0, 2.0, 1.0, 1.0];
        // soft 0.9: [−0.9, 0.9], [0.1, 1.9], [−1.8, 1.8], [−0.9, 0.9] ×2
        s.dof_pos = vec![1.0, 0.0, 0.0, -1.2, 0.5];
        let i = s.as_inputs();
        // 0.1 above + 0.1 below + 0
        close(dof_pos_limits(&i, 0..3, 0.9), 0.2);
        // 0.3 below + 0
        close(dof_pos_limits(&i, 3..5, 0.9), 0.3);
    }

    #[test]
    fn torque_limit_excess() {
        let mut s = snap();
        s.torque_limits = vec![100.0, 100.0, 50.0, 10.0, 10.0];
        s.torques = vec![95.0, -80.0, -50.0, 9.5, 8.0];
        let i = s.as_inputs();
        // soft 0.9: 95−90 + 0 + 50−45
        close(torque_limits(&i, 0..3, 0.9), 10.0);
        // 9.5−9 + 0
        close(torque_limits(&i, 3..5, 0.9), 0.5);
    }

    #[test]
    fn air_time() {
        let mut s = snap();
        s.feet_air_time = vec![0.7, 0.3];
        s.feet_first_contact = vec![true, false];
        s.lin_vel_command = [0.5, 0.0];
        // only the first foot touched down: 0.7 − 0.5
        close(feet_air_time(&s.as_inputs(), 0.5, 0.1), 0.2);
        s.feet_first_contact = vec![true, true];
        // 0.2 + (0.3 − 0.5)
        close(feet_air_time(&s.as_inputs(), 0.5, 0.1), 0.0);
        s.feet_first_contact = vec![false, true];
        close(feet_air_time(&s.as_inputs(), 0.5, 0.1), -0.2);
        // commanded speed 0.08 ≤ 0.1: nothing paid
        s.lin_vel_command = [0.0, 0.08];
        assert_eq!(feet_air_time(&s.as_inputs(), 0.5, 0.1), 0.0);
    }

    #[test]
    fn slip_and_contact_forces() {
        let mut s = snap();
        s.feet_velocities = vec![[0.1, 0.2, 0.2], [3.0, 0.0, 0.0]];
        s.feet_contact_forces = vec![[30.0, 0.0, 400.0], [0.0, 0.0, 0.5]];
        let i = s.as_inputs();
        // foot 1 in contact: 0.01 + 0.04 + 0.04; foot 2 (0.5 N ≤ 1 N) is swinging
        close(feet_slip(&i, 1.0), 0.09);
        // ‖(30, 0, 400)‖ = 401.1234..., minus 100; second foot below.
        close(
            feet_contact_forces(&i, 100.0),
            (30.0f64.powi(2) + 160000.0).sqrt() - 100.0,
        );
    }

    #[test]
    fn expression_dispatches_every_term() {
        // In the standing snapshot every penalty is 0, every kernel 1 and alive 1, except that each foot's 170 N
        // exceeds legged_gym's 100 N contact-force threshold by 70 N.
        let s = snap();
        let i = s.as_inputs();
        let p = TermParams::default();
        for term in RewardTerm::ALL {
            let v = expression(term, &i, &p);
            let expected = match term {
                RewardTerm::TrackLinVelX
                | RewardTerm::TrackLinVelY
                | RewardTerm::TrackAngVelYaw
                | RewardTerm::UpperDofPos
                | RewardTerm::LowerStandStill
                | RewardTerm::Alive => 1.0,
                RewardTerm::FeetContactForces => 140.0,
                _ => 0.0,
            };
            assert_eq!(v, expected, "{}", term.name());
        }
    }
}
