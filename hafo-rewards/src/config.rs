//! Serde configuration: per-term weight, agent group and spring gate, plus the terms' shape parameters.
//!
//! `RewardConfig::default()` is the HAFO paper's Table B.2 for the 18 paper terms; the inherited legged_gym terms take
//! FALCON's or unitree_rl_gym's values (the paper gives none). `docs/rewards.md` tabulates the sources.

use serde::{Deserialize, Serialize};

use crate::error::RewardError;
use crate::term::{RewardGroup, RewardTerm, SpringGate};

/// Weight, agent group and spring gate of one term. The term contributes `weight · dt · value` to its group's total.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TermConfig {
    /// Weight (the paper's "Weight" column). Multiplied by the control dt at evaluation, as legged_gym does.
    pub weight: f64,
    /// Agent(s) whose total the term is added to.
    pub group: RewardGroup,
    /// Spring-indicator gate.
    pub gate: SpringGate,
}

impl TermConfig {
    /// A term with the given weight and group, ungated.
    #[must_use]
    pub const fn new(weight: f64, group: RewardGroup) -> Self {
        TermConfig {
            weight,
            group,
            gate: SpringGate::Always,
        }
    }

    /// The same term with a spring gate.
    ///
    /// ```
    /// use hafo_rewards::{RewardGroup, SpringGate, TermConfig};
    /// let t = TermConfig::new(-10.0, RewardGroup::Lower).with_gate(SpringGate::SpringInactive);
    /// assert_eq!(t.gate, SpringGate::SpringInactive);
    /// ```
    #[must_use]
    pub const fn with_gate(mut self, gate: SpringGate) -> Self {
        self.gate = gate;
        self
    }

    /// The same term with another weight.
    ///
    /// ```
    /// use hafo_rewards::{RewardGroup, TermConfig};
    /// assert_eq!(TermConfig::new(1.0, RewardGroup::Upper).with_weight(0.0).weight, 0.0);
    /// ```
    #[must_use]
    pub const fn with_weight(mut self, weight: f64) -> Self {
        self.weight = weight;
        self
    }

    /// The same term in another group.
    ///
    /// ```
    /// use hafo_rewards::{RewardGroup, TermConfig};
    /// let t = TermConfig::new(-0.01, RewardGroup::Lower).with_group(RewardGroup::Both);
    /// assert_eq!(t.group, RewardGroup::Both);
    /// ```
    #[must_use]
    pub const fn with_group(mut self, group: RewardGroup) -> Self {
        self.group = group;
        self
    }
}

/// Which joints the "Lower-Body Stand Still" penalty compares with their defaults.
///
/// Table B.2 writes `‖q_t^upper − q_t^default‖` for the penalty row named *Lower-Body* Stand Still, while the task row
/// of the same name uses `q_t^lower`. We read `upper` as a typo (see `docs/rewards.md`) and default to
/// [`StandStillJoints::Lower`]; [`StandStillJoints::Upper`] reproduces the literal table.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StandStillJoints {
    /// The lower agent's joints (default).
    Lower,
    /// The upper agent's joints (the table's literal superscript).
    Upper,
}

/// Shape parameters of the terms (kernel widths, soft limits, thresholds).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TermParams {
    /// σ of the three velocity-tracking kernels exp(−e²/σ) (Table B.2: 0.25, legged_gym's tracking_sigma).
    pub velocity_tracking_sigma: f64,
    /// σ of the upper-body joint tracking kernel (Table B.2: 0.25; FALCON uses 0.1).
    pub upper_dof_sigma: f64,
    /// σ of the lower-body stand-still task kernel (Table B.2: 0.25).
    pub stand_still_sigma: f64,
    /// Joints of the lower-body stand-still penalty (see [`StandStillJoints`]).
    pub stand_still_penalty_joints: StandStillJoints,
    /// Use the unbiased (n − 1) variance for Feet Parallel, as torch.var does by default in HOMIE; with one point
    /// pair the population variance (0) is used instead. `false` selects the population (n) variance.
    pub feet_parallel_unbiased: bool,
    /// legged_gym `soft_dof_pos_limit`: the soft range is the hard range shrunk about its midpoint by this factor
    /// (FALCON: 0.95).
    pub soft_dof_pos_limit: f64,
    /// legged_gym `soft_torque_limit`: torques above this fraction of the limit are penalised (FALCON: 0.9).
    pub soft_torque_limit: f64,
    /// Target air time of legged_gym's feet_air_time (0.5 s).
    pub air_time_target: f64,
    /// feet_air_time is only paid when ‖c_xy‖ exceeds this commanded planar speed (legged_gym: 0.1 m/s).
    pub air_time_command_threshold: f64,
    /// A foot is in contact when its vertical contact force exceeds this (legged_gym: 1 N). Used by feet slip.
    pub contact_force_threshold: f64,
    /// Contact-force magnitude above which feet_contact_forces penalises (legged_gym `max_contact_force`: 100 N).
    pub max_contact_force: f64,
}

impl Default for TermParams {
    fn default() -> Self {
        TermParams {
            velocity_tracking_sigma: 0.25,
            upper_dof_sigma: 0.25,
            stand_still_sigma: 0.25,
            stand_still_penalty_joints: StandStillJoints::Lower,
            feet_parallel_unbiased: true,
            soft_dof_pos_limit: 0.95,
            soft_torque_limit: 0.9,
            air_time_target: 0.5,
            air_time_command_threshold: 0.1,
            contact_force_threshold: 1.0,
            max_contact_force: 100.0,
        }
    }
}

/// The full reward configuration. Missing fields in a serialised config take their defaults; unknown fields (a
/// misspelt term name) are an error rather than silently ignored.
///
/// ```
/// use hafo_rewards::{RewardConfig, RewardTerm};
/// let cfg: RewardConfig =
///     serde_json::from_str(r#"{ "only_positive_rewards": true, "termination": { "weight": -250.0, "group": "lower", "gate": "always" } }"#)
///         .unwrap();
/// assert!(cfg.only_positive_rewards);
/// assert_eq!(cfg.term(RewardTerm::Termination).weight, -250.0);
/// assert_eq!(cfg.term(RewardTerm::Orientation).weight, -4.0); // default kept
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RewardConfig {
    /// The spring counts as active when ‖F_spring‖ > this, inactive when ‖F_spring‖ ≤ this. Default 0.0: Table B.2's
    /// "= 0" is taken as exactly zero, so any pull at all switches the gated terms.
    pub spring_zero_epsilon: f64,
    /// legged_gym's `only_positive_rewards`: clip each agent's total of the non-termination terms at 0 before adding
    /// the termination term. FALCON (and HAFO, following it) sets it to false, the default here.
    pub only_positive_rewards: bool,
    /// Shape parameters of the terms.
    pub params: TermParams,
    /// Table B.2 Orientation.
    pub orientation: TermConfig,
    /// Table B.2 Torso Orientation.
    pub torso_orientation: TermConfig,
    /// Table B.2 Lower-Body Action Rate.
    pub lower_action_rate: TermConfig,
    /// Table B.2 Feet Orientation.
    pub feet_orientation: TermConfig,
    /// Table B.2 Termination.
    pub termination: TermConfig,
    /// Table B.2 Feet Parallel.
    pub feet_parallel: TermConfig,
    /// Table B.2 Lower-Body Stand Still (regularisation row, the penalty).
    pub lower_stand_still_penalty: TermConfig,
    /// Table B.2 Base Height.
    pub base_height: TermConfig,
    /// Table B.2 Additional Torques.
    pub additional_torques: TermConfig,
    /// Table B.2 Additional Dof Vel.
    pub additional_dof_vel: TermConfig,
    /// Table B.2 Additional Dof Acc.
    pub additional_dof_acc: TermConfig,
    /// Table B.2 Additional Action Rate.
    pub additional_action_rate: TermConfig,
    /// Table B.2 Horizontal Angular Velocity.
    pub horizontal_ang_vel: TermConfig,
    /// Table B.2 Linear X Velocity.
    pub track_lin_vel_x: TermConfig,
    /// Table B.2 Linear Y Velocity.
    pub track_lin_vel_y: TermConfig,
    /// Table B.2 Angular Yaw Velocity.
    pub track_ang_vel_yaw: TermConfig,
    /// Table B.2 Upper-Body Dofs Position.
    pub upper_dof_pos: TermConfig,
    /// Table B.2 Lower-Body Stand Still (task row).
    pub lower_stand_still: TermConfig,
    /// legged_gym alive.
    pub alive: TermConfig,
    /// legged_gym dof_pos_limits, lower joints.
    pub dof_pos_limits_lower: TermConfig,
    /// legged_gym dof_pos_limits, upper joints.
    pub dof_pos_limits_upper: TermConfig,
    /// legged_gym torque_limits, lower joints.
    pub torque_limits_lower: TermConfig,
    /// legged_gym torque_limits, upper joints.
    pub torque_limits_upper: TermConfig,
    /// legged_gym feet_air_time.
    pub feet_air_time: TermConfig,
    /// Feet slip (contact_no_vel).
    pub feet_slip: TermConfig,
    /// legged_gym feet_contact_forces.
    pub feet_contact_forces: TermConfig,
}

impl Default for RewardConfig {
    fn default() -> Self {
        use RewardGroup::{Lower, Upper};
        use SpringGate::{SpringActive as On, SpringInactive as Off};
        let t = TermConfig::new;
        RewardConfig {
            spring_zero_epsilon: 0.0,
            only_positive_rewards: false,
            params: TermParams::default(),
            // Table B.2, regularisation rows.
            orientation: t(-4.0, Lower),
            torso_orientation: t(-7.0, Lower),
            lower_action_rate: t(-0.2, Lower),
            feet_orientation: t(-4.0, Lower),
            termination: t(-350.0, Lower),
            feet_parallel: t(-2.0, Lower),
            lower_stand_still_penalty: t(-2.2, Lower).with_gate(On),
            base_height: t(-10.0, Lower).with_gate(Off),
            additional_torques: t(-0.0001, Lower).with_gate(On),
            additional_dof_vel: t(-0.008, Lower).with_gate(On),
            additional_dof_acc: t(-0.000011, Lower).with_gate(On),
            additional_action_rate: t(-0.01, Lower).with_gate(On),
            horizontal_ang_vel: t(-1.0, Lower).with_gate(Off),
            // Table B.2, task rows.
            track_lin_vel_x: t(2.0, Lower).with_gate(Off),
            track_lin_vel_y: t(2.0, Lower).with_gate(Off),
            track_ang_vel_yaw: t(6.0, Lower).with_gate(Off),
            upper_dof_pos: t(4.0, Upper),
            lower_stand_still: t(3.0, Lower).with_gate(On),
            // Inherited legged_gym terms (weights from unitree_rl_gym G1 / FALCON / legged_gym).
            alive: t(0.15, Lower),
            dof_pos_limits_lower: t(-5.0, Lower),
            dof_pos_limits_upper: t(-5.0, Upper),
            torque_limits_lower: t(-0.1, Lower),
            torque_limits_upper: t(-0.1, Upper),
            feet_air_time: t(4.0, Lower),
            feet_slip: t(-0.2, Lower),
            feet_contact_forces: t(0.0, Lower),
        }
    }
}

impl RewardConfig {
    /// The configuration of one term.
    #[must_use]
    pub fn term(&self, term: RewardTerm) -> &TermConfig {
        match term {
            RewardTerm::Orientation => &self.orientation,
            RewardTerm::TorsoOrientation => &self.torso_orientation,
            RewardTerm::LowerActionRate => &self.lower_action_rate,
            RewardTerm::FeetOrientation => &self.feet_orientation,
            RewardTerm::Termination => &self.termination,
            RewardTerm::FeetParallel => &self.feet_parallel,
            RewardTerm::LowerStandStillPenalty => &self.lower_stand_still_penalty,
            RewardTerm::BaseHeight => &self.base_height,
            RewardTerm::AdditionalTorques => &self.additional_torques,
            RewardTerm::AdditionalDofVel => &self.additional_dof_vel,
            RewardTerm::AdditionalDofAcc => &self.additional_dof_acc,
            RewardTerm::AdditionalActionRate => &self.additional_action_rate,
            RewardTerm::HorizontalAngVel => &self.horizontal_ang_vel,
            RewardTerm::TrackLinVelX => &self.track_lin_vel_x,
            RewardTerm::TrackLinVelY => &self.track_lin_vel_y,
            RewardTerm::TrackAngVelYaw => &self.track_ang_vel_yaw,
            RewardTerm::UpperDofPos => &self.upper_dof_pos,
            RewardTerm::LowerStandStill => &self.lower_stand_still,
            RewardTerm::Alive => &self.alive,
            RewardTerm::DofPosLimitsLower => &self.dof_pos_limits_lower,
            RewardTerm::DofPosLimitsUpper => &self.dof_pos_limits_upper,
            RewardTerm::TorqueLimitsLower => &self.torque_limits_lower,
            RewardTerm::TorqueLimitsUpper => &self.torque_limits_upper,
            RewardTerm::FeetAirTime => &self.feet_air_time,
            RewardTerm::FeetSlip => &self.feet_slip,
            RewardTerm::FeetContactForces => &self.feet_contact_forces,
        }
    }

    /// Mutable access to the configuration of one term.
    pub fn term_mut(&mut self, term: RewardTerm) -> &mut TermConfig {
        match term {
            RewardTerm::Orientation => &mut self.orientation,
            RewardTerm::TorsoOrientation => &mut self.torso_orientation,
            RewardTerm::LowerActionRate => &mut self.lower_action_rate,
            RewardTerm::FeetOrientation => &mut self.feet_orientation,
            RewardTerm::Termination => &mut self.termination,
            RewardTerm::FeetParallel => &mut self.feet_parallel,
            RewardTerm::LowerStandStillPenalty => &mut self.lower_stand_still_penalty,
            RewardTerm::BaseHeight => &mut self.base_height,
            RewardTerm::AdditionalTorques => &mut self.additional_torques,
            RewardTerm::AdditionalDofVel => &mut self.additional_dof_vel,
            RewardTerm::AdditionalDofAcc => &mut self.additional_dof_acc,
            RewardTerm::AdditionalActionRate => &mut self.additional_action_rate,
            RewardTerm::HorizontalAngVel => &mut self.horizontal_ang_vel,
            RewardTerm::TrackLinVelX => &mut self.track_lin_vel_x,
            RewardTerm::TrackLinVelY => &mut self.track_lin_vel_y,
            RewardTerm::TrackAngVelYaw => &mut self.track_ang_vel_yaw,
            RewardTerm::UpperDofPos => &mut self.upper_dof_pos,
            RewardTerm::LowerStandStill => &mut self.lower_stand_still,
            RewardTerm::Alive => &mut self.alive,
            RewardTerm::DofPosLimitsLower => &mut self.dof_pos_limits_lower,
            RewardTerm::DofPosLimitsUpper => &mut self.dof_pos_limits_upper,
            RewardTerm::TorqueLimitsLower => &mut self.torque_limits_lower,
            RewardTerm::TorqueLimitsUpper => &mut self.torque_limits_upper,
            RewardTerm::FeetAirTime => &mut self.feet_air_time,
            RewardTerm::FeetSlip => &mut self.feet_slip,
            RewardTerm::FeetContactForces => &mut self.feet_contact_forces,
        }
    }

    /// Builder: replace one term's configuration.
    ///
    /// ```
    /// use hafo_rewards::{RewardConfig, RewardGroup, RewardTerm, TermConfig};
    /// let cfg = RewardConfig::default()
    ///     .with_term(RewardTerm::Alive, TermConfig::new(0.0, RewardGroup::Lower));
    /// assert_eq!(cfg.term(RewardTerm::Alive).weight, 0.0);
    /// ```
    #[must_use]
    pub fn with_term(mut self, term: RewardTerm, config: TermConfig) -> Self {
        *self.term_mut(term) = config;
        self
    }

    /// Builder: set legged_gym's `only_positive_rewards` flag.
    ///
    /// ```
    /// use hafo_rewards::RewardConfig;
    /// assert!(RewardConfig::default().with_only_positive_rewards(true).only_positive_rewards);
    /// ```
    #[must_use]
    pub fn with_only_positive_rewards(mut self, on: bool) -> Self {
        self.only_positive_rewards = on;
        self
    }

    /// Builder: set the spring threshold ε below or at which ‖F_spring‖ counts as zero.
    ///
    /// ```
    /// use hafo_rewards::RewardConfig;
    /// assert_eq!(RewardConfig::default().with_spring_zero_epsilon(1e-6).spring_zero_epsilon, 1e-6);
    /// ```
    #[must_use]
    pub fn with_spring_zero_epsilon(mut self, epsilon: f64) -> Self {
        self.spring_zero_epsilon = epsilon;
        self
    }

    /// Builder: replace the shape parameters.
    ///
    /// ```
    /// use hafo_rewards::{RewardConfig, TermParams};
    /// let p = TermParams { upper_dof_sigma: 0.1, ..TermParams::default() };
    /// assert_eq!(RewardConfig::default().with_params(p).params.upper_dof_sigma, 0.1);
    /// ```
    #[must_use]
    pub fn with_params(mut self, params: TermParams) -> Self {
        self.params = params;
        self
    }

    /// Check every value: weights finite, kernel widths positive, soft-limit factors in (0, 1], thresholds finite and
    /// non-negative.
    pub fn validate(&self) -> Result<(), RewardError> {
        let bad = |field, value, reason| {
            Err(RewardError::InvalidConfig {
                field,
                value,
                reason,
            })
        };
        // Per-term weights.
        for term in RewardTerm::ALL {
            let w = self.term(term).weight;
            if !w.is_finite() {
                return bad(term.name(), w, "weight must be finite");
            }
        }
        // Spring threshold.
        let eps = self.spring_zero_epsilon;
        if !(eps.is_finite() && eps >= 0.0) {
            return bad("spring_zero_epsilon", eps, "must be finite and >= 0");
        }
        // Kernel widths.
        let p = &self.params;
        for (field, v) in [
            ("params.velocity_tracking_sigma", p.velocity_tracking_sigma),
            ("params.upper_dof_sigma", p.upper_dof_sigma),
            ("params.stand_still_sigma", p.stand_still_sigma),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return bad(field, v, "kernel width must be finite and > 0");
            }
        }
        // Soft-limit factors.
        for (field, v) in [
            ("params.soft_dof_pos_limit", p.soft_dof_pos_limit),
            ("params.soft_torque_limit", p.soft_torque_limit),
        ] {
            if !(v.is_finite() && v > 0.0 && v <= 1.0) {
                return bad(field, v, "soft-limit factor must be in (0, 1]");
            }
        }
        // Thresholds.
        for (field, v) in [
            ("params.air_time_target", p.air_time_target),
            (
                "params.air_time_command_threshold",
                p.air_time_command_threshold,
            ),
            ("params.contact_force_threshold", p.contact_force_threshold),
            ("params.max_contact_force", p.max_contact_force),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(field, v, "threshold must be finite and >= 0");
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_table_b2() {
        let c = RewardConfig::default();
        let expect: [(RewardTerm, f64, SpringGate); 18] = [
            (RewardTerm::Orientation, -4.0, SpringGate::Always),
            (RewardTerm::TorsoOrientation, -7.0, SpringGate::Always),
            (RewardTerm::LowerActionRate, -0.2, SpringGate::Always),
            (RewardTerm::FeetOrientation, -4.0, SpringGate::Always),
            (RewardTerm::Termination, -350.0, SpringGate::Always),
            (RewardTerm::FeetParallel, -2.0, SpringGate::Always),
            (
                RewardTerm::LowerStandStillPenalty,
                -2.2,
                SpringGate::SpringActive,
            ),
            (RewardTerm::BaseHeight, -10.0, SpringGate::SpringInactive),
            (
                RewardTerm::AdditionalTorques,
                -0.0001,
                SpringGate::SpringActive,
            ),
            (
                RewardTerm::AdditionalDofVel,
                -0.008,
                SpringGate::SpringActive,
            ),
            (
                RewardTerm::AdditionalDofAcc,
                -0.000011,
                SpringGate::SpringActive,
            ),
            (
                RewardTerm::AdditionalActionRate,
                -0.01,
                SpringGate::SpringActive,
            ),
            (
                RewardTerm::HorizontalAngVel,
                -1.0,
                SpringGate::SpringInactive,
            ),
            (RewardTerm::TrackLinVelX, 2.0, SpringGate::SpringInactive),
            (RewardTerm::TrackLinVelY, 2.0, SpringGate::SpringInactive),
            (RewardTerm::TrackAngVelYaw, 6.0, SpringGate::SpringInactive),
            (RewardTerm::UpperDofPos, 4.0, SpringGate::Always),
            (RewardTerm::LowerStandStill, 3.0, SpringGate::SpringActive),
        ];
        for (term, w, gate) in expect {
            assert_eq!(c.term(term).weight, w, "{}", term.name());
            assert_eq!(c.term(term).gate, gate, "{}", term.name());
        }
        assert_eq!(c.termination.group, RewardGroup::Lower);
        assert_eq!(c.upper_dof_pos.group, RewardGroup::Upper);
        assert_eq!(c.spring_zero_epsilon, 0.0);
        assert!(!c.only_positive_rewards);
        assert!(c.validate().is_ok());
    }

    #[test]
    fn json_round_trip() {
        let c = RewardConfig::default().with_only_positive_rewards(true);
        let s = serde_json::to_string(&c).unwrap();
        let back: RewardConfig = serde_json::from_str(&s).unwrap();
        assert_eq!(c, back);
    }

    #[test]
    fn misspelt_fields_are_rejected() {
        let err = serde_json::from_str::<RewardConfig>(
            r#"{ "termnation": { "weight": 1.0, "group": "lower", "gate": "always" } }"#,
        )
        .unwrap_err();
        assert!(err.to_string().contains("termnation"));
        assert!(serde_json::from_str::<RewardConfig>(r#"{ "params": { "sigma": 0.3 } }"#).is_err());
        // A term config must name all three fields.
        assert!(serde_json::from_str::<RewardConfig>(r#"{ "alive": { "weight": 1.0 } }"#).is_err());
    }

    #[test]
    fn validate_names_bad_fields() {
        let c = RewardConfig::default().with_term(
            RewardTerm::BaseHeight,
            TermConfig::new(f64::NAN, RewardGroup::Lower),
        );
        match c.validate() {
            Err(RewardError::InvalidConfig { field, .. }) => assert_eq!(field, "base_height"),
            other => panic!("unexpected {other:?}"),
        }
        let c = RewardConfig::default().with_params(TermParams {
            upper_dof_sigma: 0.0,
            ..TermParams::default()
        });
        match c.validate() {
            Err(RewardError::InvalidConfig { field, value, .. }) => {
                assert_eq!(field, "params.upper_dof_sigma");
                assert_eq!(value, 0.0);
            }
            other => panic!("unexpected {other:?}"),
        }
        let c = RewardConfig::default().with_spring_zero_epsilon(-1.0);
        assert!(matches!(
            c.validate(),
            Err(RewardError::InvalidConfig {
                field: "spring_zero_epsilon",
                ..
            })
        ));
    }
}
