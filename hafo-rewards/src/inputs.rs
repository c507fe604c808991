//! The per-environment snapshot the terms are computed from, its validation, and an owned version of it.

use serde::{Deserialize, Serialize};

use crate::error::RewardError;

/// Everything the reward terms read for one environment at one control step, borrowed from the caller's buffers.
///
/// Conventions: SI units, radians. Base-frame quantities are expressed in the root (pelvis) frame, as legged_gym's
/// `base_lin_vel`, `base_ang_vel` and `projected_gravity` are. Joint arrays are whole-body, in the robot's DOF order
/// with the lower agent's joints first: `dof_pos[..n_lower_dofs]` is q^lower and `dof_pos[n_lower_dofs..]` is q^upper
/// (FALCON's G1 order: 12 leg + 3 waist joints, then 14 arm joints).
///
/// Call [`RewardInputs::validate`] (the model does it on every evaluation) to get a [`RewardError`] naming the field of
/// any NaN/infinite value or inconsistent length.
#[derive(Debug, Clone, Copy)]
pub struct RewardInputs<'a> {
    /// Control (policy) time step in seconds; every term is scaled by `weight · dt`. Must be > 0.
    pub dt: f64,
    /// Gravity direction (unit vector) in the root frame, g^root. Only x, y are read.
    pub projected_gravity: [f64; 3],
    /// Gravity direction in the torso frame, g^torso.
    pub torso_projected_gravity: [f64; 3],
    /// Gravity direction in each foot's frame, g^foot, one per foot.
    pub feet_projected_gravity: &'a [[f64; 3]],
    /// Measured base (pelvis) height above the ground, h.
    pub base_height: f64,
    /// Target base height, h_target (the height command, or the fixed nominal height).
    pub base_height_target: f64,
    /// Root linear velocity in the root frame (v_x, v_y, v_z).
    pub base_lin_vel: [f64; 3],
    /// Root angular velocity in the root frame (ω_x, ω_y, ω_z).
    pub base_ang_vel: [f64; 3],
    /// Commanded planar velocity (v_x*, v_y*) in the root frame.
    pub lin_vel_command: [f64; 2],
    /// Commanded yaw rate ω_z*.
    pub yaw_rate_command: f64,
    /// Number of leading joints that belong to the lower agent (≤ `dof_pos.len()`).
    pub n_lower_dofs: usize,
    /// Joint positions q (n joints).
    pub dof_pos: &'a [f64],
    /// Default (nominal standing) joint positions q^default (n).
    pub default_dof_pos: &'a [f64],
    /// Joint velocities q̇ (n).
    pub dof_vel: &'a [f64],
    /// Joint accelerations q̈ (n), e.g. the finite difference (q̇_t − q̇_{t−1})/dt as legged_gym computes it.
    pub dof_acc: &'a [f64],
    /// Applied joint torques τ (n).
    pub torques: &'a [f64],
    /// Joint torque limits τ_max ≥ 0 (n).
    pub torque_limits: &'a [f64],
    /// Hard lower joint position limits (n).
    pub dof_pos_limits_low: &'a [f64],
    /// Hard upper joint position limits (n), each ≥ the lower limit.
    pub dof_pos_limits_high: &'a [f64],
    /// Upper-body joint targets q^upper* (n − n_lower), the reference the upper agent tracks.
    pub upper_dof_targets: &'a [f64],
    /// Lower agent's action a_t^lower.
    pub lower_actions: &'a [f64],
    /// Lower agent's previous action a_{t−1}^lower (same length).
    pub last_lower_actions: &'a [f64],
    /// Upper agent's action a_t^upper.
    pub upper_actions: &'a [f64],
    /// Upper agent's previous action a_{t−1}^upper (same length).
    pub last_upper_actions: &'a [f64],
    /// Linear velocity of each foot (world frame), one per foot.
    pub feet_velocities: &'a [[f64; 3]],
    /// Contact force on each foot (world frame; z is vertical), one per foot.
    pub feet_contact_forces: &'a [[f64; 3]],
    /// Air time of each foot, counted up to and including this step (legged_gym's `feet_air_time` before it is zeroed);
    /// see [`AirTimeTracker`](crate::AirTimeTracker). Must be ≥ 0.
    pub feet_air_time: &'a [f64],
    /// Whether each foot touched down this step (legged_gym's `first_contact`).
    pub feet_first_contact: &'a [bool],
    /// Points on the left foot whose distances to the matching right-foot points form D for Feet Parallel (any common
    /// frame; HOMIE uses three foot bodies per side). At least one pair.
    pub left_foot_points: &'a [[f64; 3]],
    /// The matching points on the right foot (same length and order as `left_foot_points`).
    pub right_foot_points: &'a [[f64; 3]],
    /// Magnitude of the virtual spring force ‖F_spring‖ ≥ 0 (0 when no spring is attached).
    pub spring_force_norm: f64,
    /// Whether the episode ended this step by a failure (not by a time-out), legged_gym's `reset_buf & !time_out_buf`.
    pub terminated: bool,
}

/// Report the first non-finite element of a slice.
fn check_finite(field: &'static str, values: &[f64]) -> Result<(), RewardError> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(RewardError::NonFiniteInput {
            field,
            index,
            value: values[index],
        }),
        None => Ok(()),
    }
}

/// Report the first non-finite element of a slice of 3-vectors (index = 3·item + axis).
fn check_finite3(field: &'static str, values: &[[f64; 3]]) -> Result<(), RewardError> {
    check_finite(field, values.as_flattened())
}

/// Report a length mismatch.
fn check_len(field: &'static str, found: usize, expected: usize) -> Result<(), RewardError> {
    if found == expected {
        Ok(())
    } else {
        Err(RewardError::LengthMismatch {
            field,
            expected,
            found,
        })
    }
}

impl RewardInputs<'_> {
    /// Number of joints n.
    #[must_use]
    pub fn n_dofs(&self) -> usize {
        self.dof_pos.len()
    }

    /// Check that every value is finite, lengths agree, and values lie in their domains. The error names the first
    /// offending field (and element index) and carries its value.
    pub fn validate(&self) -> Result<(), RewardError> {
        // Scalars and fixed-size vectors.
        check_finite("dt", &[self.dt])?;
        if self.dt <= 0.0 {
            return Err(RewardError::InvalidInput {
                field: "dt",
                index: 0,
                value: self.dt,
                reason: "must be > 0",
            });
        }
        check_finite("projected_gravity", &self.projected_gravity)?;
        check_finite("torso_projected_gravity", &self.torso_projected_gravity)?;
        check_finite("base_height", &[self.base_height])?;
        check_finite("base_height_target", &[self.base_height_target])?;
        check_finite("base_lin_vel", &self.base_lin_vel)?;
        check_finite("base_ang_vel", &self.base_ang_vel)?;
        check_finite("lin_vel_command", &self.lin_vel_command)?;
        check_finite("yaw_rate_command", &[self.yaw_rate_command])?;
        check_finite("spring_force_norm", &[self.spring_force_norm])?;
        if self.spring_force_norm < 0.0 {
            return Err(RewardError::InvalidInput {
                field: "spring_force_norm",
                index: 0,
                value: self.spring_force_norm,
                reason: "a magnitude must be >= 0",
            });
        }

        // Joint arrays: all of length n, the split within range.
        let n = self.dof_pos.len();
        if self.n_lower_dofs > n {
            return Err(RewardError::LengthMismatch {
                field: "n_lower_dofs",
                expected: n,
                found: self.n_lower_dofs,
            });
        }
        let joint_fields: [(&'static str, &[f64]); 8] = [
            ("dof_pos", self.dof_pos),
            ("default_dof_pos", self.default_dof_pos),
            ("dof_vel", self.dof_vel),
            ("dof_acc", self.dof_acc),
            ("torques", self.torques),
            ("torque_limits", self.torque_limits),
            ("dof_pos_limits_low", self.dof_pos_limits_low),
            ("dof_pos_limits_high", self.dof_pos_limits_high),
        ];
        for (field, values) in joint_fields {
            check_len(field, values.len(), n)?;
            check_finite(field, values)?;
        }
        check_len(
            "upper_dof_targets",
            self.upper_dof_targets.len(),
            n - self.n_lower_dofs,
        )?;
        check_finite("upper_dof_targets", self.upper_dof_targets)?;
        if let Some(i) = self.torque_limits.iter().position(|&t| t < 0.0) {
            return Err(RewardError::InvalidInput {
                field: "torque_limits",
                index: i,
                value: self.torque_limits[i],
                reason: "a torque limit must be >= 0",
            });
        }
        if let Some(i) = (0..n).find(|&i| self.dof_pos_limits_high[i] < self.dof_pos_limits_low[i])
        {
            return Err(RewardError::InvalidInput {
                field: "dof_pos_limits_high",
                index: i,
                value: self.dof_pos_limits_high[i],
                reason: "upper position limit below the lower limit",
            });
        }

        // Actions: current and previous of the same length per agent.
        check_finite("lower_actions", self.lower_actions)?;
        check_len(
            "last_lower_actions",
            self.last_lower_actions.len(),
            self.lower_actions.len(),
        )?;
        check_finite("last_lower_actions", self.last_lower_actions)?;
        check_finite("upper_actions", self.upper_actions)?;
        check_len(
            "last_upper_actions",
            self.last_upper_actions.len(),
            self.upper_actions.len(),
        )?;
        check_finite("last_upper_actions", self.last_upper_actions)?;

        // Per-foot arrays: one entry per foot.
        let n_feet = self.feet_projected_gravity.len();
        check_finite3("feet_projected_gravity", self.feet_projected_gravity)?;
        check_len("feet_velocities", self.feet_velocities.len(), n_feet)?;
        check_finite3("feet_velocities", self.feet_velocities)?;
        check_len(
            "feet_contact_forces",
            self.feet_contact_forces.len(),
            n_feet,
        )?;
        check_finite3("feet_contact_forces", self.feet_contact_forces)?;
        check_len("feet_air_time", self.feet_air_time.len(), n_feet)?;
        check_finite("feet_air_time", self.feet_air_time)?;
        if let Some(i) = self.feet_air_time.iter().position(|&t| t < 0.0) {
            return Err(RewardError::InvalidInput {
                field: "feet_air_time",
                index: i,
                value: self.feet_air_time[i],
                reason: "an air time must be >= 0",
            });
        }
        check_len("feet_first_contact", self.feet_first_contact.len(), n_feet)?;

        // Foot point pairs for Feet Parallel.
        if self.left_foot_points.is_empty() {
            return Err(RewardError::LengthMismatch {
                field: "left_foot_points",
                expected: 1,
                found: 0,
            });
        }
        check_finite3("left_foot_points", self.left_foot_points)?;
        check_len(
            "right_foot_points",
            self.right_foot_points.len(),
            self.left_foot_points.len(),
        )?;
        check_finite3("right_foot_points", self.right_foot_points)?;
        Ok(())
    }
}

/// An owned [`RewardInputs`]: convenient for tests, examples, logging and replay (it is serde-serialisable). Borrow it
/// with [`RewardSnapshot::as_inputs`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[allow(missing_docs)] // Every field mirrors the RewardInputs field of the same name.
pub struct RewardSnapshot {
    pub dt: f64,
    pub projected_gravity: [f64; 3],
    pub torso_projected_gravity: [f64; 3],
    pub feet_projected_gravity: Vec<[f64; 3]>,
    pub base_height: f64,
    pub base_height_target: f64,
    pub base_lin_vel: [f64; 3],
    pub base_ang_vel: [f64; 3],
    pub lin_vel_command: [f64; 2],
    pub yaw_rate_command: f64,
    pub n_lower_dofs: usize,
    pub dof_pos: Vec<f64>,
    pub default_dof_pos: Vec<f64>,
    pub dof_vel: Vec<f64>,
    pub dof_acc: Vec<f64>,
    pub torques: Vec<f64>,
    pub torque_limits: Vec<f64>,
    pub dof_pos_limits_low: Vec<f64>,
    pub dof_pos_limits_high: Vec<f64>,
    pub upper_dof_targets: Vec<f64>,
    pub lower_actions: Vec<f64>,
    pub last_lower_actions: Vec<f64>,
    pub upper_actions: Vec<f64>,
    pub last_upper_actions: Vec<f64>,
    pub feet_velocities: Vec<[f64; 3]>,
    pub feet_contact_forces: Vec<[f64; 3]>,
    pub feet_air_time: Vec<f64>,
    pub feet_first_contact: Vec<bool>,
    pub left_foot_points: Vec<[f64; 3]>,
    pub right_foot_points: Vec<[f64; 3]>,
    pub spring_force_norm: f64,
    pub terminated: bool,
}

impl RewardSnapshot {
    /// A robot at rest in its default pose: `n_lower` lower and `n_upper` upper joints (all at 0, limits ±π, torque
    /// limits 100 N·m), two flat feet 0.2 m apart with one foot point each side, upright, zero commands, base at its
    /// target height 0.78 m, 170 N on each foot, no spring force, dt 0.02 s. Every Table B.2 penalty is 0 and every
    /// tracking kernel 1 in this state.
    ///
    /// ```
    /// use hafo_rewards::RewardSnapshot;
    /// let s = RewardSnapshot::standing(15, 14);
    /// assert_eq!(s.dof_pos.len(), 29);
    /// assert!(s.as_inputs().validate().is_ok());
    /// ```
    #[must_use]
    pub fn standing(n_lower: usize, n_upper: usize) -> Self {
        let n = n_lower + n_upper;
        let up = [0.0, 0.0, -1.0];
        RewardSnapshot {
            dt: 0.02,
            projected_gravity: up,
            torso_projected_gravity: up,
            feet_projected_gravity: vec![up; 2],
            base_height: 0.78,
            base_height_target: 0.78,
            n_lower_dofs: n_lower,
            dof_pos: vec![0.0; n],
            default_dof_pos: vec![0.0; n],
            dof_vel: vec![0.0; n],
            dof_acc: vec![0.0; n],
            torques: vec![0.0; n],
            torque_limits: vec![100.0; n],
            dof_pos_limits_low: vec![-std::f64::consts::PI; n],
            dof_pos_limits_high: vec![std::f64::consts::PI; n],
            upper_dof_targets: vec![0.0; n_upper],
            lower_actions: vec![0.0; n_lower],
            last_lower_actions: vec![0.0; n_lower],
            upper_actions: vec![0.0; n_upper],
            last_upper_actions: vec![0.0; n_upper],
            feet_velocities: vec![[0.0; 3]; 2],
            feet_contact_forces: vec![[0.0, 0.0, 170.0]; 2],
            feet_air_time: vec![0.0; 2],
            feet_first_contact: vec![false; 2],
            left_foot_points: vec![[0.0, 0.1, 0.0]],
            right_foot_points: vec![[0.0, -0.1, 0.0]],
            ..RewardSnapshot::default()
        }
    }

    /// Borrow the snapshot as the [`RewardInputs`] the model evaluates.
    #[must_use]
    pub fn as_inputs(&self) -> RewardInputs<'_> {
        RewardInputs {
            dt: self.dt,
            projected_gravity: self.projected_gravity,
            torso_projected_gravity: self.torso_projected_gravity,
            feet_projected_gravity: &self.feet_projected_gravity,
            base_height: self.base_height,
            base_height_target: self.base_height_target,
            base_lin_vel: self.base_lin_vel,
            base_ang_vel: self.base_ang_vel,
            lin_vel_command: self.lin_vel_command,
            yaw_rate_command: self.yaw_rate_command,
            n_lower_dofs: self.n_lower_dofs,
            dof_pos: &self.dof_pos,
            default_dof_pos: &self.default_dof_pos,
            dof_vel: &self.dof_vel,
            dof_acc: &self.dof_acc,
            torques: &self.torques,
            torque_limits: &self.torque_limits,
            dof_pos_limits_low: &self.dof_pos_limits_low,
            dof_pos_limits_high: &self.dof_pos_limits_high,
            upper_dof_targets: &self.upper_dof_targets,
            lower_actions: &self.lower_actions,
            last_lower_actions: &self.last_lower_actions,
            upper_actions: &self.upper_actions,
            last_upper_actions: &self.last_upper_actions,
            feet_velocities: &self.feet_velocities,
            feet_contact_forces: &self.feet_contact_forces,
            feet_air_time: &self.feet_air_time,
            feet_first_contact: &self.feet_first_contact,
            left_foot_points: &self.left_foot_points,
            right_foot_points: &self.right_foot_points,
            spring_force_norm: self.spring_force_norm,
            terminated: self.terminated,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn standing_snapshot_is_valid() {
        assert_eq!(
            RewardSnapshot::standing(15, 14).as_inputs().validate(),
            Ok(())
        );
    }

    #[test]
    fn nan_is_reported_with_field_and_index() {
        let mut s = RewardSnapshot::standing(3, 2);
        s.dof_vel[4] = f64::NAN;
        match s.as_inputs().validate() {
            Err(RewardError::NonFiniteInput {
                field,
                index,
                value,
            }) => {
                assert_eq!((field, index), ("dof_vel", 4));
                assert!(value.is_nan());
            }
            other => panic!("unexpected {other:?}"),
        }
        let mut s = RewardSnapshot::standing(3, 2);
        s.feet_velocities[1][2] = f64::INFINITY;
        assert_eq!(
            s.as_inputs().validate(),
            Err(RewardError::NonFiniteInput {
                field: "feet_velocities",
                index: 5,
                value: f64::INFINITY
            })
        );
        let mut s = RewardSnapshot::standing(3, 2);
        s.spring_force_norm = f64::NEG_INFINITY;
        assert!(matches!(
            s.as_inputs().validate(),
            Err(RewardError::NonFiniteInput {
                field: "spring_force_norm",
                ..
            })
        ));
    }

    #[test]
    fn lengths_and_domains_are_checked() {
        let mut s = RewardSnapshot::standing(3, 2);
        s.torques.pop();
        assert_eq!(
            s.as_inputs().validate(),
            Err(RewardError::LengthMismatch {
                field: "torques",
                expected: 5,
                found: 4
            })
        );
        let mut s = RewardSnapshot::standing(3, 2);
        s.upper_dof_targets.push(0.0);
        assert!(matches!(
            s.as_inputs().validate(),
            Err(RewardError::LengthMismatch {
                field: "upper_dof_targets",
                ..
            })
        ));
        let mut s = RewardSnapshot::standing(3, 2);
        s.dt = 0.0;
        assert!(matches!(
            s.as_inputs().validate(),
            Err(RewardError::InvalidInput { field: "dt", .. })
        ));
        let mut s = RewardSnapshot::standing(3, 2);
        s.spring_force_norm = -1.0;
        assert!(matches!(
            s.as_inputs().validate(),
            Err(RewardError::InvalidInput {
                field: "spring_force_norm",
                ..
            })
        ));
        let mut s = RewardSnapshot::standing(3, 2);
        s.dof_pos_limits_high[1] = -4.0;
        assert!(matches!(
            s.as_inputs().validate(),
            Err(RewardError::InvalidInput {
                field: "dof_pos_limits_high",
                index: 1,
                ..
            })
        ));
        let mut s = RewardSnapshot::standing(3, 2);
        s.left_foot_points.clear();
        s.right_foot_points.clear();
        assert!(matches!(
            s.as_inputs().validate(),
            Err(RewardError::LengthMismatch {
                field: "left_foot_points",
                ..
            })
        ));
        let mut s = RewardSnapshot::standing(3, 2);
        s.n_lower_dofs = 6;
        assert!(matches!(
            s.as_inputs().validate(),
            Err(RewardError::LengthMismatch {
                field: "n_lower_dofs",
                ..
            })
        ));
        let mut s = RewardSnapshot::standing(3, 2);
        s.feet_first_contact.push(true);
        assert!(matches!(
            s.as_inputs().validate(),
            Err(RewardError::LengthMismatch {
                field: "feet_first_contact",
                ..
            })
        ));
    }

    #[test]
    fn snapshot_json_round_trip() {
        let s = RewardSnapshot::standing(2, 1);
        let text = serde_json::to_string(&s).unwrap();
        let back: RewardSnapshot = serde_json::from_str(&text).unwrap();
        assert_eq!(s, back);
    }
}
