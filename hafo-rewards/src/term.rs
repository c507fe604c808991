//! The closed set of reward terms, their agent groups and spring gates, and a per-term value array.

use std::ops::{Index, IndexMut};

use serde::{Deserialize, Serialize};

/// Every reward term this crate computes: the 18 rows of the HAFO paper's Table B.2 followed by the standard legged_gym
/// terms the paper inherits.
///
/// The enum is closed so a breakdown is a fixed-size array ([`TermValues`]) indexed by the term; [`RewardTerm::ALL`]
/// lists the terms in that order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RewardTerm {
    /// Table B.2 "Orientation": ‖g_xy^root‖².
    Orientation,
    /// Table B.2 "Torso Orientation": ‖g_xy^torso‖².
    TorsoOrientation,
    /// Table B.2 "Lower-Body Action Rate": ‖a_t^lower − a_{t−1}^lower‖².
    LowerActionRate,
    /// Table B.2 "Feet Orientation": Σ_feet ‖g_xy^foot‖².
    FeetOrientation,
    /// Table B.2 "Termination": I_termination (a failure reset, not a time-out).
    Termination,
    /// Table B.2 "Feet Parallel": Var(D), D the distances between corresponding left/right foot points.
    FeetParallel,
    /// Table B.2 first "Lower-Body Stand Still" (regularisation row): ‖q^lower − q^default‖ · I(‖F_spring‖ > 0).
    LowerStandStillPenalty,
    /// Table B.2 "Base Height": (h − h_target)² · I(‖F_spring‖ = 0).
    BaseHeight,
    /// Table B.2 "Additional Torques": ‖τ‖² · I(‖F_spring‖ > 0).
    AdditionalTorques,
    /// Table B.2 "Additional Dof Vel": ‖q̇‖² · I(‖F_spring‖ > 0).
    AdditionalDofVel,
    /// Table B.2 "Additional Dof Acc": ‖q̈‖² · I(‖F_spring‖ > 0).
    AdditionalDofAcc,
    /// Table B.2 "Additional Action Rate": ‖a_t − a_{t−1}‖² (both agents' actions) · I(‖F_spring‖ > 0).
    AdditionalActionRate,
    /// Table B.2 "Horizontal Angular Velocity": ‖ω_xy‖² · I(‖F_spring‖ = 0).
    HorizontalAngVel,
    /// Table B.2 "Linear X Velocity": exp(−(v_x* − v_x)²/σ) · I(‖F_spring‖ = 0).
    TrackLinVelX,
    /// Table B.2 "Linear Y Velocity": exp(−(v_y* − v_y)²/σ) · I(‖F_spring‖ = 0).
    TrackLinVelY,
    /// Table B.2 "Angular Yaw Velocity": exp(−(ω_z* − ω_z)²/σ) · I(‖F_spring‖ = 0).
    TrackAngVelYaw,
    /// Table B.2 "Upper-Body Dofs Position": exp(−‖q^upper* − q^upper‖²/σ).
    UpperDofPos,
    /// Table B.2 second "Lower-Body Stand Still" (task row): exp(−‖q^lower − q^default‖²/σ) · I(‖F_spring‖ > 0).
    LowerStandStill,
    /// legged_gym/unitree "alive": 1 every step.
    Alive,
    /// legged_gym "dof_pos_limits" over the lower agent's joints: Σ distance outside the soft position limits.
    DofPosLimitsLower,
    /// legged_gym "dof_pos_limits" over the upper agent's joints.
    DofPosLimitsUpper,
    /// legged_gym "torque_limits" over the lower agent's joints: Σ max(|τ| − s·τ_max, 0).
    TorqueLimitsLower,
    /// legged_gym "torque_limits" over the upper agent's joints.
    TorqueLimitsUpper,
    /// legged_gym "feet_air_time": Σ_feet (t_air − t_target)·first_contact, when ‖c_xy‖ > threshold.
    FeetAirTime,
    /// Feet slip (unitree G1 / FALCON "contact_no_vel"): Σ_feet ‖v_foot‖² · contact.
    FeetSlip,
    /// legged_gym "feet_contact_forces": Σ_feet max(‖f_foot‖ − f_max, 0).
    FeetContactForces,
}

/// Number of reward terms.
pub const NUM_TERMS: usize = 26;

impl RewardTerm {
    /// All terms, in breakdown order (`ALL[t.index()] == t`).
    pub const ALL: [RewardTerm; NUM_TERMS] = [
        RewardTerm::Orientation,
        RewardTerm::TorsoOrientation,
        RewardTerm::LowerActionRate,
        RewardTerm::FeetOrientation,
        RewardTerm::Termination,
        RewardTerm::FeetParallel,
        RewardTerm::LowerStandStillPenalty,
        RewardTerm::BaseHeight,
        RewardTerm::AdditionalTorques,
        RewardTerm::AdditionalDofVel,
        RewardTerm::AdditionalDofAcc,
        RewardTerm::AdditionalActionRate,
        RewardTerm::HorizontalAngVel,
        RewardTerm::TrackLinVelX,
        RewardTerm::TrackLinVelY,
        RewardTerm::TrackAngVelYaw,
        RewardTerm::UpperDofPos,
        RewardTerm::LowerStandStill,
        RewardTerm::Alive,
        RewardTerm::DofPosLimitsLower,
        RewardTerm::DofPosLimitsUpper,
        RewardTerm::TorqueLimitsLower,
        RewardTerm::TorqueLimitsUpper,
        RewardTerm::FeetAirTime,
        RewardTerm::FeetSlip,
        RewardTerm::FeetContactForces,
    ];

    /// Position of the term in [`RewardTerm::ALL`] and in every [`TermValues`].
    #[must_use]
    pub const fn index(self) -> usize {
        self as usize
    }

    /// Stable snake_case name, used in logs and as the serde key of the term's configuration.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            RewardTerm::Orientation => "orientation",
            RewardTerm::TorsoOrientation => "torso_orientation",
            RewardTerm::LowerActionRate => "lower_action_rate",
            RewardTerm::FeetOrientation => "feet_orientation",
            RewardTerm::Termination => "termination",
            RewardTerm::FeetParallel => "feet_parallel",
            RewardTerm::LowerStandStillPenalty => "lower_stand_still_penalty",
            RewardTerm::BaseHeight => "base_height",
            RewardTerm::AdditionalTorques => "additional_torques",
            RewardTerm::AdditionalDofVel => "additional_dof_vel",
            RewardTerm::AdditionalDofAcc => "additional_dof_acc",
            RewardTerm::AdditionalActionRate => "additional_action_rate",
            RewardTerm::HorizontalAngVel => "horizontal_ang_vel",
            RewardTerm::TrackLinVelX => "track_lin_vel_x",
            RewardTerm::TrackLinVelY => "track_lin_vel_y",
            RewardTerm::TrackAngVelYaw => "track_ang_vel_yaw",
            RewardTerm::UpperDofPos => "upper_dof_pos",
            RewardTerm::LowerStandStill => "lower_stand_still",
            RewardTerm::Alive => "alive",
            RewardTerm::DofPosLimitsLower => "dof_pos_limits_lower",
            RewardTerm::DofPosLimitsUpper => "dof_pos_limits_upper",
            RewardTerm::TorqueLimitsLower => "torque_limits_lower",
            RewardTerm::TorqueLimitsUpper => "torque_limits_upper",
            RewardTerm::FeetAirTime => "feet_air_time",
            RewardTerm::FeetSlip => "feet_slip",
            RewardTerm::FeetContactForces => "feet_contact_forces",
        }
    }

    /// Whether the term is a row of the HAFO paper's Table B.2 (otherwise it is an inherited legged_gym term).
    #[must_use]
    pub const fn is_paper_term(self) -> bool {
        self.index() < RewardTerm::Alive.index()
    }
}

/// The agent whose reward a term is added to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RewardGroup {
    /// The lower-body (legs + waist) agent.
    Lower,
    /// The upper-body (arms) agent.
    Upper,
    /// Added, with the same value, to both agents' totals (a shared term).
    Both,
}

impl RewardGroup {
    /// Whether the term counts toward the lower agent's total.
    #[must_use]
    pub const fn includes_lower(self) -> bool {
        matches!(self, RewardGroup::Lower | RewardGroup::Both)
    }

    /// Whether the term counts toward the upper agent's total.
    #[must_use]
    pub const fn includes_upper(self) -> bool {
        matches!(self, RewardGroup::Upper | RewardGroup::Both)
    }
}

/// The spring indicator gate of a term: Table B.2's "× I(‖F_spring‖) > 0" and "× I(‖F_spring‖) = 0".
///
/// The spring counts as active when ‖F_spring‖ > ε and inactive when ‖F_spring‖ ≤ ε, with ε the configured
/// [`RewardConfig::spring_zero_epsilon`](crate::RewardConfig::spring_zero_epsilon) (default 0: exactly zero). The two
/// gates are complementary: for every input exactly one of them is open.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SpringGate {
    /// Always evaluated.
    Always,
    /// Evaluated only while the spring pulls (‖F_spring‖ > ε); exactly 0 otherwise.
    SpringActive,
    /// Evaluated only while the spring is slack or absent (‖F_spring‖ ≤ ε); exactly 0 otherwise.
    SpringInactive,
}

impl SpringGate {
    /// Whether a term with this gate is evaluated, given whether the spring is active.
    #[must_use]
    pub const fn is_open(self, spring_active: bool) -> bool {
        match self {
            SpringGate::Always => true,
            SpringGate::SpringActive => spring_active,
            SpringGate::SpringInactive => !spring_active,
        }
    }
}

/// One `f64` per reward term, indexed by [`RewardTerm`] (a breakdown for logging).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TermValues(pub [f64; NUM_TERMS]);

impl Default for TermValues {
    fn default() -> Self {
        TermValues([0.0; NUM_TERMS])
    }
}

impl TermValues {
    /// Iterator over `(term, value)` pairs in [`RewardTerm::ALL`] order.
    pub fn iter(&self) -> impl Iterator<Item = (RewardTerm, f64)> + '_ {
        RewardTerm::ALL.iter().map(move |&t| (t, self.0[t.index()]))
    }
}

impl Index<RewardTerm> for TermValues {
    type Output = f64;
    fn index(&self, term: RewardTerm) -> &f64 {
        &self.0[term.index()]
    }
}

impl IndexMut<RewardTerm> for TermValues {
    fn index_mut(&mut self, term: RewardTerm) -> &mut f64 {
        &mut self.0[term.index()]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn all_is_in_index_order_and_names_are_unique() {
        for (i, t) in RewardTerm::ALL.iter().enumerate() {
            assert_eq!(t.index(), i);
        }
        let mut names: Vec<&str> = RewardTerm::ALL.iter().map(|t| t.name()).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), NUM_TERMS);
    }

    #[test]
    fn eighteen_paper_terms() {
        let n = RewardTerm::ALL.iter().filter(|t| t.is_paper_term()).count();
        assert_eq!(n, 18);
    }

    #[test]
    fn gates_are_complementary() {
        for active in [false, true] {
            assert!(SpringGate::Always.is_open(active));
            assert_ne!(
                SpringGate::SpringActive.is_open(active),
                SpringGate::SpringInactive.is_open(active)
            );
        }
        assert!(SpringGate::SpringActive.is_open(true));
        assert!(SpringGate::SpringInactive.is_open(false));
    }

    #[test]
    fn groups() {
        assert!(RewardGroup::Lower.includes_lower() && !RewardGroup::Lower.includes_upper());
        assert!(RewardGroup::Upper.includes_upper() && !RewardGroup::Upper.includes_lower());
        assert!(RewardGroup::Both.includes_upper() && RewardGroup::Both.includes_lower());
    }

    #[test]
    fn term_values_index_by_term() {
        let mut v = TermValues::default();
        v[RewardTerm::FeetSlip] = 2.5;
        assert_eq!(v.0[RewardTerm::FeetSlip.index()], 2.5);
        assert_eq!(v.iter().filter(|(_, x)| *x != 0.0).count(), 1);
    }
}
