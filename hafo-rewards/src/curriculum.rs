//! FALCON's reward penalty curriculum: one global scale `p ∈ [min, max]` on a chosen set of penalty terms, driven by
//! an exponential moving average of the episode length.
//!
//! Early in training a humanoid falls within a second; with every penalty at full weight each step alive costs more
//! than the termination penalty, and the agent learns to fall sooner. The curriculum starts the listed penalties at
//! `p₀` (FALCON: 0.1) and moves `p` multiplicatively with the running episode length:
//!
//! * at every call with `n` finished episodes of mean length `ℓ`: `L ← L·(1 − w) + ℓ·w` with `w = min(n / horizon, 1)`
//!   (FALCON: horizon 10 000 episodes);
//! * then `p ← p·(1 − down_rate)` if `L < lower_below`, `p ← p·(1 + up_rate)` if `L > raise_above`
//!   (FALCON: 40 and 210 policy steps, both rates 1e-4), clipped to `[min_scale, max_scale]`.
//!
//! [`PenaltyCurriculum::multipliers`] turns the state into per-term factors for
//! [`RewardModel::evaluate_scaled_into`](crate::RewardModel::evaluate_scaled_into).
//!
//! ```
//! use hafo_rewards::{PenaltyCurriculum, PenaltyCurriculumConfig, RewardTerm};
//!
//! let mut c = PenaltyCurriculum::new(PenaltyCurriculumConfig::default())?;
//! assert_eq!(c.scale(), 0.1);
//! // Long episodes raise the scale (slowly: 1e-4 per call once the running length passed 210 steps).
//! for _ in 0..20_000 {
//!     c.on_episodes_end(&[500.0; 64])?;
//! }
//! assert!(c.scale() > 0.6 && c.scale() <= 1.0);
//! let m = c.multipliers();
//! assert_eq!(m[RewardTerm::AdditionalTorques], c.scale()); // a listed penalty
//! assert_eq!(m[RewardTerm::Termination], 1.0); // never scaled
//! # Ok::<(), hafo_rewards::RewardError>(())
//! ```

use serde::{Deserialize, Serialize};

use crate::error::RewardError;
use crate::term::{RewardTerm, TermValues};

/// Configuration of the [`PenaltyCurriculum`]. Defaults are FALCON's rule and its term list mapped onto ours (every
/// torque, velocity, acceleration, action-rate and limit penalty of both agents).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PenaltyCurriculumConfig {
    /// Off: every multiplier is 1 and the scale never moves.
    pub enabled: bool,
    /// Scale at the start of training (FALCON's command line: 0.1).
    pub initial_scale: f64,
    /// Lower bound of the scale.
    pub min_scale: f64,
    /// Upper bound of the scale.
    pub max_scale: f64,
    /// Shrink the scale while the running episode length is below this (policy steps; FALCON 40).
    pub lower_below: f64,
    /// Grow the scale while the running episode length is above this (policy steps; FALCON 210).
    pub raise_above: f64,
    /// Relative decrease per call (FALCON 1e-4).
    pub down_rate: f64,
    /// Relative increase per call (FALCON 1e-4).
    pub up_rate: f64,
    /// Episodes over which the running length averages (FALCON 10 000).
    pub ema_horizon: f64,
    /// The terms the scale multiplies; the others keep their weights.
    pub terms: Vec<RewardTerm>,
}

impl PenaltyCurriculumConfig {
    /// FALCON's list, mapped onto this crate's terms.
    #[must_use]
    pub fn falcon_terms() -> Vec<RewardTerm> {
        use RewardTerm as T;
        vec![
            T::LowerActionRate,
            T::AdditionalTorques,
            T::AdditionalDofVel,
            T::AdditionalDofAcc,
            T::AdditionalActionRate,
            T::DofPosLimitsLower,
            T::DofPosLimitsUpper,
            T::TorqueLimitsLower,
            T::TorqueLimitsUpper,
        ]
    }

    /// The configuration with the curriculum switched off (every weight as configured).
    #[must_use]
    pub fn disabled() -> Self {
        Self {
            enabled: false,
            ..Self::default()
        }
    }

    /// Checks every field.
    ///
    /// # Errors
    /// [`RewardError::InvalidConfig`] naming the first bad field.
    pub fn validate(&self) -> Result<(), RewardError> {
        let bad = |field, value, reason| {
            Err(RewardError::InvalidConfig {
                field,
                value,
                reason,
            })
        };
        for (field, v) in [
            ("penalty_curriculum.min_scale", self.min_scale),
            ("penalty_curriculum.max_scale", self.max_scale),
            ("penalty_curriculum.initial_scale", self.initial_scale),
            ("penalty_curriculum.down_rate", self.down_rate),
            ("penalty_curriculum.up_rate", self.up_rate),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(field, v, "must be finite and >= 0");
            }
        }
        if self.min_scale > self.max_scale {
            return bad(
                "penalty_curriculum.min_scale",
                self.min_scale,
                "must not exceed max_scale",
            );
        }
        if !(self.min_scale..=self.max_scale).contains(&self.initial_scale) {
            return bad(
                "penalty_curriculum.initial_scale",
                self.initial_scale,
                "must lie in [min_scale, max_scale]",
            );
        }
        if self.down_rate >= 1.0 {
            return bad(
                "penalty_curriculum.down_rate",
                self.down_rate,
                "must be < 1",
            );
        }
        for (field, v) in [
            ("penalty_curriculum.lower_below", self.lower_below),
            ("penalty_curriculum.raise_above", self.raise_above),
        ] {
            if !v.is_finite() {
                return bad(field, v, "must be finite");
            }
        }
        if !(self.ema_horizon.is_finite() && self.ema_horizon >= 1.0) {
            return bad(
                "penalty_curriculum.ema_horizon",
                self.ema_horizon,
                "must be finite and >= 1",
            );
        }
        Ok(())
    }
}

impl Default for PenaltyCurriculumConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            initial_scale: 0.1,
            min_scale: 0.0,
            max_scale: 1.0,
            lower_below: 40.0,
            raise_above: 210.0,
            down_rate: 1e-4,
            up_rate: 1e-4,
            ema_horizon: 10_000.0,
            terms: Self::falcon_terms(),
        }
    }
}

/// The curriculum's state: the scale and the running episode length. Serialisable, so a checkpoint carries it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PenaltyCurriculum {
    config: PenaltyCurriculumConfig,
    scale: f64,
    running_length: f64,
}

impl PenaltyCurriculum {
    /// A curriculum at its initial scale (1 when disabled), running length 0.
    ///
    /// # Errors
    /// An invalid configuration.
    pub fn new(config: PenaltyCurriculumConfig) -> Result<Self, RewardError> {
        config.validate()?;
        let scale = if config.enabled {
            config.initial_scale
        } else {
            1.0
        };
        Ok(Self {
            config,
            scale,
            running_length: 0.0,
        })
    }

    /// The configuration.
    #[must_use]
    pub fn config(&self) -> &PenaltyCurriculumConfig {
        &self.config
    }

    /// The current scale `p` (1 when disabled).
    #[must_use]
    pub fn scale(&self) -> f64 {
        self.scale
    }

    /// The running (EMA) episode length in policy steps.
    #[must_use]
    pub fn running_length(&self) -> f64 {
        self.running_length
    }

    /// Updates the running length with the episodes that just ended (their lengths in policy steps) and moves the
    /// scale by the rule. A call with no episode changes nothing.
    ///
    /// # Errors
    /// [`RewardError::InvalidInput`] for a negative or non-finite length (nothing changes then).
    pub fn on_episodes_end(&mut self, lengths: &[f64]) -> Result<(), RewardError> {
        if let Some((index, &value)) = lengths
            .iter()
            .enumerate()
            .find(|(_, l)| !(l.is_finite() && **l >= 0.0))
        {
            return Err(RewardError::InvalidInput {
                field: "episode_lengths",
                index,
                value,
                reason: "episode lengths must be finite and >= 0",
            });
        }
        if lengths.is_empty() || !self.config.enabled {
            return Ok(());
        }
        let c = &self.config;
        let n = lengths.len() as f64;
        let mean = lengths.iter().sum::<f64>() / n;
        let w = (n / c.ema_horizon).min(1.0);
        self.running_length = self.running_length * (1.0 - w) + mean * w;
        if self.running_length < c.lower_below {
            self.scale *= 1.0 - c.down_rate;
        } else if self.running_length > c.raise_above {
            self.scale *= 1.0 + c.up_rate;
        }
        self.scale = self.scale.clamp(c.min_scale, c.max_scale);
        Ok(())
    }

    /// Per-term factors: the scale on the listed terms, 1 on all others (all 1 when disabled).
    #[must_use]
    pub fn multipliers(&self) -> TermValues {
        let mut m = TermValues([1.0; crate::term::NUM_TERMS]);
        if self.config.enabled {
            for &t in &self.config.terms {
                m[t] = self.scale;
            }
        }
        m
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn falcon_rule_by_hand() {
        let mut c = PenaltyCurriculum::new(PenaltyCurriculumConfig::default()).unwrap();
        // 100 episodes of 20 steps: L = 20·0.01 = 0.2 < 40 → p·(1 − 1e-4).
        c.on_episodes_end(&[20.0; 100]).unwrap();
        assert!((c.running_length() - 0.2).abs() < 1e-12);
        assert!((c.scale() - 0.1 * (1.0 - 1e-4)).abs() < 1e-15);
        // Between the thresholds the scale holds.
        let mut c = PenaltyCurriculum::new(PenaltyCurriculumConfig {
            ema_horizon: 1.0,
            ..PenaltyCurriculumConfig::default()
        })
        .unwrap();
        c.on_episodes_end(&[100.0]).unwrap();
        assert_eq!(c.scale(), 0.1);
        c.on_episodes_end(&[300.0]).unwrap();
        assert!((c.scale() - 0.1 * (1.0 + 1e-4)).abs() < 1e-15);
        // Empty calls change nothing.
        let before = c.clone();
        c.on_episodes_end(&[]).unwrap();
        assert_eq!(c, before);
    }

    #[test]
    fn disabled_is_identity() {
        let mut c = PenaltyCurriculum::new(PenaltyCurriculumConfig::disabled()).unwrap();
        c.on_episodes_end(&[1.0; 10]).unwrap();
        assert_eq!(c.scale(), 1.0);
        assert!(c.multipliers().0.iter().all(|&m| m == 1.0));
    }

    #[test]
    fn bad_input_and_config() {
        let mut c = PenaltyCurriculum::new(PenaltyCurriculumConfig::default()).unwrap();
        let before = c.clone();
        assert!(c.on_episodes_end(&[10.0, f64::NAN]).is_err());
        assert!(c.on_episodes_end(&[-1.0]).is_err());
        assert_eq!(c, before);
        for cfg in [
            PenaltyCurriculumConfig {
                initial_scale: 2.0,
                ..Default::default()
            },
            PenaltyCurriculumConfig {
                min_scale: 0.5,
                max_scale: 0.4,
                ..Default::default()
            },
            PenaltyCurriculumConfig {
                down_rate: 1.0,
                ..Default::default()
            },
            PenaltyCurriculumConfig {
                ema_horizon: 0.0,
                ..Default::default()
            },
            PenaltyCurriculumConfig {
                raise_above: f64::INFINITY,
                ..Default::default()
            },
        ] {
            assert!(matches!(
                PenaltyCurriculum::new(cfg),
                Err(RewardError::InvalidConfig { .. })
            ));
        }
    }

    #[test]
    fn serde_round_trip() {
        let mut c = PenaltyCurriculum::new(PenaltyCurriculumConfig::default()).unwrap();
        c.on_episodes_end(&[300.0; 7]).unwrap();
        let text = serde_json::to_string(&c).unwrap();
        let back: PenaltyCurriculum = serde_json::from_str(&text).unwrap();
        assert_eq!(back, c);
    }

    proptest! {
        /// The scale stays in its bounds, the running length between the smallest and largest length seen (and 0),
        /// and short episodes never raise the scale while long ones never lower it.
        #[test]
        fn bounded_and_monotone(lengths in proptest::collection::vec(0.0f64..1000.0, 1..200),
                                horizon in 1.0f64..100.0, rate in 0.0f64..0.5) {
            let cfg = PenaltyCurriculumConfig { ema_horizon: horizon, up_rate: rate, down_rate: rate,
                                                ..Default::default() };
            let mut c = PenaltyCurriculum::new(cfg).unwrap();
            let hi = lengths.iter().cloned().fold(0.0, f64::max);
            for &l in &lengths {
                let (p, _) = (c.scale(), c.running_length());
                c.on_episodes_end(&[l]).unwrap();
                prop_assert!((0.0..=1.0).contains(&c.scale()));
                prop_assert!(c.running_length() >= 0.0 && c.running_length() <= hi + 1e-9);
                if c.running_length() < 40.0 { prop_assert!(c.scale() <= p); }
                if c.running_length() > 210.0 { prop_assert!(c.scale() >= p); }
            }
        }
    }
}
