//! Per-environment force curriculum: a level `s ∈ [0, 1]` per environment that scales force magnitudes, updated at
//! episode end.

use serde::{Deserialize, Serialize};

use crate::error::{config_at_least, config_probability, finite, ForceError};

/// How a finished episode's metric changes the level.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum CurriculumRule {
    /// `s += raise_step` if `metric > raise_above`; `s −= lower_step` if `metric < lower_below`; else unchanged.
    /// FALCON: metric = episode length in policy steps, 210 / 200, ±0.02.
    Threshold {
        /// Raise when the metric is strictly above this.
        raise_above: f64,
        /// Lower when the metric is strictly below this.
        lower_below: f64,
        /// Increment (>= 0).
        raise_step: f64,
        /// Decrement (>= 0).
        lower_step: f64,
    },
    /// The level never changes (evaluation at fixed levels, e.g. FALCON's 0, 0.5, 1).
    Fixed,
}

impl Default for CurriculumRule {
    fn default() -> Self {
        Self::Threshold {
            raise_above: 210.0,
            lower_below: 200.0,
            raise_step: 0.02,
            lower_step: 0.02,
        }
    }
}

/// Curriculum configuration; defaults are FALCON's (start 0.1, the threshold rule above).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct CurriculumConfig {
    /// Level every environment starts at, in [0, 1].
    pub initial_level: f64,
    /// Update rule.
    pub rule: CurriculumRule,
}

impl Default for CurriculumConfig {
    fn default() -> Self {
        Self {
            initial_level: 0.1,
            rule: CurriculumRule::default(),
        }
    }
}

/// Levels for a batch of environments. Serialisable (to checkpoint training); deserialisation re-validates the
/// configuration and every level.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "CurriculumState")]
pub struct ForceCurriculum {
    config: CurriculumConfig,
    levels: Vec<f64>,
}

/// Unchecked serialised form of a [`ForceCurriculum`].
#[derive(Deserialize)]
struct CurriculumState {
    config: CurriculumConfig,
    levels: Vec<f64>,
}

impl TryFrom<CurriculumState> for ForceCurriculum {
    type Error = ForceError;
    fn try_from(state: CurriculumState) -> Result<Self, ForceError> {
        let mut c = ForceCurriculum::new(state.config, 0)?;
        for &l in &state.levels {
            config_probability("curriculum.levels", l)?;
        }
        c.levels = state.levels;
        Ok(c)
    }
}

impl ForceCurriculum {
    /// `n_envs` environments at the initial level.
    pub fn new(config: CurriculumConfig, n_envs: usize) -> Result<Self, ForceError> {
        config_probability("curriculum.initial_level", config.initial_level)?;
        if let CurriculumRule::Threshold {
            raise_above,
            lower_below,
            raise_step,
            lower_step,
        } = config.rule
        {
            finite("curriculum.raise_above", raise_above)?;
            finite("curriculum.lower_below", lower_below)?;
            config_at_least("curriculum.raise_step", raise_step, 0.0)?;
            config_at_least("curriculum.lower_step", lower_step, 0.0)?;
        }
        Ok(Self {
            config,
            levels: vec![config.initial_level; n_envs],
        })
    }

    /// The configuration.
    #[must_use]
    pub fn config(&self) -> &CurriculumConfig {
        &self.config
    }

    /// All levels, one per environment.
    #[must_use]
    pub fn levels(&self) -> &[f64] {
        &self.levels
    }

    /// Level of environment `env`.
    pub fn level(&self, env: usize) -> Result<f64, ForceError> {
        self.levels.get(env).copied().ok_or(ForceError::Dimension {
            quantity: "curriculum.env",
            expected: self.levels.len(),
            got: env,
        })
    }

    /// Sets environment `env`'s level (clamped into [0, 1]).
    pub fn set_level(&mut self, env: usize, value: f64) -> Result<(), ForceError> {
        let v = finite("curriculum.level", value)?.clamp(0.0, 1.0);
        let n = self.levels.len();
        let slot = self.levels.get_mut(env).ok_or(ForceError::Dimension {
            quantity: "curriculum.env",
            expected: n,
            got: env,
        })?;
        *slot = v;
        Ok(())
    }

    /// Applies the rule to environment `env` whose episode just ended with `metric` (FALCON: its length in policy
    /// steps); returns the new level.
    pub fn on_episode_end(&mut self, env: usize, metric: f64) -> Result<f64, ForceError> {
        let m = finite("curriculum.metric", metric)?;
        let s = self.level(env)?;
        let new = match self.config.rule {
            CurriculumRule::Threshold {
                raise_above,
                lower_below,
                raise_step,
                lower_step,
            } => {
                // Raise first, as FALCON does; thresholds with raise_above < lower_below apply both.
                let mut v = s;
                if m > raise_above {
                    v += raise_step;
                }
                if m < lower_below {
                    v -= lower_step;
                }
                v.clamp(0.0, 1.0)
            }
            CurriculumRule::Fixed => s,
        };
        self.levels[env] = new;
        Ok(new)
    }

    /// Batched [`ForceCurriculum::on_episode_end`] over the environments that reset this step. All inputs are checked
    /// before any level changes.
    pub fn on_episodes_end(&mut self, envs: &[usize], metrics: &[f64]) -> Result<(), ForceError> {
        if envs.len() != metrics.len() {
            return Err(ForceError::Dimension {
                quantity: "curriculum.metrics",
                expected: envs.len(),
                got: metrics.len(),
            });
        }
        crate::error::finite_slice("curriculum.metric", metrics)?;
        for &e in envs {
            self.level(e)?;
        }
        for (&e, &m) in envs.iter().zip(metrics) {
            self.on_episode_end(e, m)?;
        }
        Ok(())
    }

    /// Mean level over environments (0 for an empty batch), for logging.
    #[must_use]
    pub fn mean_level(&self) -> f64 {
        if self.levels.is_empty() {
            0.0
        } else {
            self.levels.iter().sum::<f64>() / self.levels.len() as f64
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn falcon_rule_hand_computed() {
        let mut c = ForceCurriculum::new(CurriculumConfig::default(), 3).unwrap();
        assert_eq!(c.levels(), &[0.1, 0.1, 0.1]);
        c.on_episodes_end(&[0, 1, 2], &[250.0, 205.0, 150.0])
            .unwrap();
        assert!((c.level(0).unwrap() - 0.12).abs() < 1e-12);
        assert_eq!(c.level(1).unwrap(), 0.1);
        assert!((c.level(2).unwrap() - 0.08).abs() < 1e-12);
        // Boundaries are strict: 210 and 200 change nothing.
        c.on_episode_end(1, 210.0).unwrap();
        c.on_episode_end(1, 200.0).unwrap();
        assert_eq!(c.level(1).unwrap(), 0.1);
        // Clamping at both ends.
        for _ in 0..100 {
            c.on_episode_end(0, 1000.0).unwrap();
            c.on_episode_end(2, 0.0).unwrap();
        }
        assert_eq!(c.level(0).unwrap(), 1.0);
        assert_eq!(c.level(2).unwrap(), 0.0);
        assert!((c.mean_level() - 1.1 / 3.0).abs() < 1e-12);
    }

    #[test]
    fn fixed_rule_and_errors() {
        let mut c = ForceCurriculum::new(
            CurriculumConfig {
                initial_level: 0.5,
                rule: CurriculumRule::Fixed,
            },
            2,
        )
        .unwrap();
        assert_eq!(c.on_episode_end(1, 1e9).unwrap(), 0.5);
        assert!(c.on_episode_end(2, 1.0).is_err());
        assert!(c.on_episode_end(0, f64::NAN).is_err());
        // A bad batch changes nothing.
        assert!(c.on_episodes_end(&[0, 5], &[1.0, 1.0]).is_err());
        // A checkpoint with an out-of-range level is rejected.
        let json = serde_json::to_string(&c).unwrap().replace("0.5", "1.5");
        assert!(serde_json::from_str::<ForceCurriculum>(&json).is_err());
        c.set_level(0, 7.0).unwrap();
        assert_eq!(c.level(0).unwrap(), 1.0);
        assert!(ForceCurriculum::new(
            CurriculumConfig {
                initial_level: 1.5,
                ..Default::default()
            },
            1
        )
        .is_err());
    }
}
