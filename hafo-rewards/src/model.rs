//! Evaluation: gates, weights, dt scaling, per-agent totals and the per-term breakdown; single and batched.

use serde::{Deserialize, Serialize};

use crate::config::RewardConfig;
use crate::error::RewardError;
use crate::inputs::RewardInputs;
use crate::term::{RewardGroup, RewardTerm, TermValues};
use crate::terms::expression;

/// The rewards of one environment at one step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct RewardOutput {
    /// The lower agent's reward r^l: Σ of the scaled terms of its group (clipped at 0 before the termination term if
    /// `only_positive_rewards`).
    pub lower: f64,
    /// The upper agent's reward r^u, likewise.
    pub upper: f64,
    /// Whether the spring counted as active (‖F_spring‖ > ε) at this step.
    pub spring_active: bool,
    /// Each term's expression times its spring indicator (the value of the paper's "Expression" column), unweighted.
    pub expressions: TermValues,
    /// Each term's contribution `weight · dt · expression · indicator` (before any only-positive clipping), for logging.
    pub scaled: TermValues,
}

impl RewardOutput {
    /// The total of one agent ([`RewardGroup::Both`] gives the sum of the two agents' totals).
    #[must_use]
    pub fn total(&self, group: RewardGroup) -> f64 {
        match group {
            RewardGroup::Lower => self.lower,
            RewardGroup::Upper => self.upper,
            RewardGroup::Both => self.lower + self.upper,
        }
    }
}

/// A validated reward configuration, ready to evaluate snapshots. Immutable, `Send + Sync`, cheap to share.
#[derive(Debug, Clone, PartialEq)]
pub struct RewardModel {
    config: RewardConfig,
}

impl RewardModel {
    /// Validate the configuration and build the model.
    pub fn new(config: RewardConfig) -> Result<Self, RewardError> {
        config.validate()?;
        Ok(RewardModel { config })
    }

    /// The configuration the model was built from.
    #[must_use]
    pub fn config(&self) -> &RewardConfig {
        &self.config
    }

    /// Evaluate one snapshot.
    pub fn evaluate(&self, inputs: &RewardInputs) -> Result<RewardOutput, RewardError> {
        let mut out = RewardOutput::default();
        self.evaluate_into(inputs, &mut out)?;
        Ok(out)
    }

    /// Evaluate one snapshot into a caller-provided output (no allocation). On error `out` holds partial values.
    pub fn evaluate_into(
        &self,
        inputs: &RewardInputs,
        out: &mut RewardOutput,
    ) -> Result<(), RewardError> {
        self.evaluate_scaled_into(inputs, None, out)
    }

    /// [`RewardModel::evaluate_into`] with a per-term factor on the weights (a penalty curriculum's
    /// [`PenaltyCurriculum::multipliers`](crate::PenaltyCurriculum::multipliers)); `None` is all ones. A term
    /// contributes `factor · weight · dt · value`; `scaled` in the output holds that product.
    ///
    /// # Errors
    /// As [`RewardModel::evaluate_into`], and [`RewardError::InvalidInput`] for a negative or non-finite factor.
    pub fn evaluate_scaled_into(
        &self,
        inputs: &RewardInputs,
        factors: Option<&TermValues>,
        out: &mut RewardOutput,
    ) -> Result<(), RewardError> {
        inputs.validate()?;
        if let Some(f) = factors {
            if let Some((index, &value)) =
                f.0.iter()
                    .enumerate()
                    .find(|(_, v)| !(v.is_finite() && **v >= 0.0))
            {
                return Err(RewardError::InvalidInput {
                    field: "term_factors",
                    index,
                    value,
                    reason: "factors must be finite and >= 0",
                });
            }
        }
        let cfg = &self.config;
        // Spring indicator: active iff ‖F_spring‖ > ε.
        let spring_active = inputs.spring_force_norm > cfg.spring_zero_epsilon;
        out.spring_active = spring_active;
        // Each term: gated expression, then weight · dt.
        let (mut lower, mut upper) = (0.0, 0.0);
        for term in RewardTerm::ALL {
            let tc = cfg.term(term);
            let (expr, scaled) = if tc.gate.is_open(spring_active) {
                let e = expression(term, inputs, &cfg.params);
                let factor = factors.map_or(1.0, |f| f[term]);
                let s = factor * tc.weight * inputs.dt * e;
                if !e.is_finite() {
                    return Err(RewardError::NonFiniteTerm { term, value: e });
                }
                if !s.is_finite() {
                    return Err(RewardError::NonFiniteTerm { term, value: s });
                }
                (e, s)
            } else {
                (0.0, 0.0)
            };
            out.expressions[term] = expr;
            out.scaled[term] = scaled;
            if term != RewardTerm::Termination {
                if tc.group.includes_lower() {
                    lower += scaled;
                }
                if tc.group.includes_upper() {
                    upper += scaled;
                }
            }
        }
        // legged_gym order: optional clip of the non-termination total, then the termination term.
        if cfg.only_positive_rewards {
            lower = lower.max(0.0);
            upper = upper.max(0.0);
        }
        let term_group = cfg.termination.group;
        let term_value = out.scaled[RewardTerm::Termination];
        if term_group.includes_lower() {
            lower += term_value;
        }
        if term_group.includes_upper() {
            upper += term_value;
        }
        // Sums of finite terms can still overflow.
        for (value, term) in [
            (lower, RewardTerm::Termination),
            (upper, RewardTerm::Termination),
        ] {
            if !value.is_finite() {
                return Err(RewardError::NonFiniteTerm { term, value });
            }
        }
        out.lower = lower;
        out.upper = upper;
        Ok(())
    }

    /// Evaluate a batch of snapshots into caller-provided outputs, one per environment (no allocation on success).
    /// Stops at the first failing environment and reports its index.
    pub fn evaluate_batch(
        &self,
        inputs: &[RewardInputs],
        out: &mut [RewardOutput],
    ) -> Result<(), RewardError> {
        self.evaluate_each(inputs.len(), |i| inputs[i], out)
    }

    /// Evaluate `n` environments whose snapshots are produced on demand by `view(i)` (e.g. slices into the caller's
    /// structure-of-arrays state), so no vector of snapshots has to be built. `out.len()` must be `n`.
    pub fn evaluate_each<'a, F>(
        &self,
        n: usize,
        mut view: F,
        out: &mut [RewardOutput],
    ) -> Result<(), RewardError>
    where
        F: FnMut(usize) -> RewardInputs<'a>,
    {
        if out.len() != n {
            return Err(RewardError::OutputLength {
                expected: n,
                found: out.len(),
            });
        }
        for (env, slot) in out.iter_mut().enumerate() {
            let inputs = view(env);
            self.evaluate_into(&inputs, slot)
                .map_err(|e| RewardError::InEnv {
                    env,
                    source: Box::new(e),
                })?;
        }
        Ok(())
    }
}

/// Per-term sums over an episode, for logging as legged_gym's `episode_sums` (scaled values, before clipping).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct EpisodeSums {
    /// Σ over the episode's steps of each term's scaled contribution.
    pub scaled: TermValues,
    /// Σ of the lower agent's rewards.
    pub lower: f64,
    /// Σ of the upper agent's rewards.
    pub upper: f64,
    /// Number of steps accumulated.
    pub steps: u64,
}

impl EpisodeSums {
    /// Add one step's output.
    pub fn add(&mut self, out: &RewardOutput) {
        for (s, v) in self.scaled.0.iter_mut().zip(out.scaled.0) {
            *s += v;
        }
        self.lower += out.lower;
        self.upper += out.upper;
        self.steps += 1;
    }

    /// Return the sums and reset to zero (call at episode end).
    pub fn take(&mut self) -> EpisodeSums {
        std::mem::take(self)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::TermConfig;
    use crate::inputs::RewardSnapshot;
    use crate::term::SpringGate;

    fn close(a: f64, b: f64) {
        assert!((a - b).abs() <= 1e-12 * (1.0 + b.abs()), "{a} != {b}");
    }

    fn model() -> RewardModel {
        RewardModel::new(RewardConfig::default()).unwrap()
    }

    #[test]
    fn standing_without_spring_hand_computed_totals() {
        let s = RewardSnapshot::standing(3, 2);
        let out = model().evaluate(&s.as_inputs()).unwrap();
        assert!(!out.spring_active);
        // Lower: dt·(2 + 2 + 6 [tracking] + 0.15 [alive]) + contact forces 0 weight = 0.02·10.15.
        close(out.lower, 0.02 * 10.15);
        // Upper: dt·4 [upper dof tracking].
        close(out.upper, 0.02 * 4.0);
        close(out.scaled[RewardTerm::TrackAngVelYaw], 0.12);
        // Spring-active terms are exactly zero.
        assert_eq!(out.scaled[RewardTerm::LowerStandStill], 0.0);
        assert_eq!(out.expressions[RewardTerm::LowerStandStill], 0.0);
    }

    #[test]
    fn standing_with_spring_switches_gates() {
        let mut s = RewardSnapshot::standing(3, 2);
        s.spring_force_norm = 300.0;
        s.base_height = 0.68; // base height is gated off, so this costs nothing
        let out = model().evaluate(&s.as_inputs()).unwrap();
        assert!(out.spring_active);
        for t in [
            RewardTerm::BaseHeight,
            RewardTerm::HorizontalAngVel,
            RewardTerm::TrackLinVelX,
            RewardTerm::TrackLinVelY,
            RewardTerm::TrackAngVelYaw,
        ] {
            assert_eq!(out.scaled[t], 0.0, "{}", t.name());
        }
        // Lower: dt·(3 [stand still task] + 0.15 [alive]).
        close(out.lower, 0.02 * 3.15);
        close(out.upper, 0.02 * 4.0);
    }

    #[test]
    fn termination_and_only_positive_clipping() {
        let mut s = RewardSnapshot::standing(3, 2);
        s.terminated = true;
        s.projected_gravity = [1.0, 0.0, 0.0]; // orientation 1 → −4
        let cfg = RewardConfig::default();
        let out = RewardModel::new(cfg.clone())
            .unwrap()
            .evaluate(&s.as_inputs())
            .unwrap();
        // Lower: dt·(10.15 − 4 − 350).
        close(out.lower, 0.02 * (10.15 - 4.0 - 350.0));
        close(out.scaled[RewardTerm::Termination], -7.0);
        // With clipping, the non-termination part 6.15·dt stays positive; termination is added after the clip.
        let clipped = RewardModel::new(cfg.clone().with_only_positive_rewards(true))
            .unwrap()
            .evaluate(&s.as_inputs())
            .unwrap();
        close(clipped.lower, out.lower);
        // Now make the non-termination part negative: clipped to 0, then −7.
        s.projected_gravity = [0.0, 3.0, 0.0]; // orientation 9 → −36
        let clipped = RewardModel::new(cfg.with_only_positive_rewards(true))
            .unwrap()
            .evaluate(&s.as_inputs())
            .unwrap();
        close(clipped.lower, -7.0);
        // The breakdown is not clipped.
        close(clipped.scaled[RewardTerm::Orientation], -36.0 * 0.02);
    }

    #[test]
    fn groups_are_configurable() {
        let mut s = RewardSnapshot::standing(3, 2);
        s.terminated = true;
        let cfg = RewardConfig::default()
            .with_term(
                RewardTerm::Termination,
                TermConfig::new(-100.0, RewardGroup::Both),
            )
            .with_term(RewardTerm::Alive, TermConfig::new(1.0, RewardGroup::Upper));
        let out = RewardModel::new(cfg)
            .unwrap()
            .evaluate(&s.as_inputs())
            .unwrap();
        close(out.lower, 0.02 * (10.0 - 100.0));
        close(out.upper, 0.02 * (4.0 + 1.0 - 100.0));
        close(out.total(RewardGroup::Both), out.lower + out.upper);
    }

    #[test]
    fn factors_scale_single_terms_and_bad_factors_are_errors() {
        let mut s = RewardSnapshot::standing(3, 2);
        s.lower_actions[0] = 1.0; // lower action rate 1 → −0.2 · 0.02
        let m = model();
        let plain = m.evaluate(&s.as_inputs()).unwrap();
        let mut f = TermValues([1.0; crate::term::NUM_TERMS]);
        f[RewardTerm::LowerActionRate] = 0.25;
        let mut out = RewardOutput::default();
        m.evaluate_scaled_into(&s.as_inputs(), Some(&f), &mut out)
            .unwrap();
        close(
            out.scaled[RewardTerm::LowerActionRate],
            0.25 * plain.scaled[RewardTerm::LowerActionRate],
        );
        close(
            out.scaled[RewardTerm::TrackLinVelX],
            plain.scaled[RewardTerm::TrackLinVelX],
        );
        close(
            out.lower,
            plain.lower - 0.75 * plain.scaled[RewardTerm::LowerActionRate],
        );
        // All-ones factors are the plain evaluation.
        m.evaluate_scaled_into(
            &s.as_inputs(),
            Some(&TermValues([1.0; crate::term::NUM_TERMS])),
            &mut out,
        )
        .unwrap();
        assert_eq!(out, plain);
        f[RewardTerm::Orientation] = f64::NAN;
        assert!(matches!(
            m.evaluate_scaled_into(&s.as_inputs(), Some(&f), &mut out),
            Err(RewardError::InvalidInput {
                field: "term_factors",
                ..
            })
        ));
        f[RewardTerm::Orientation] = -1.0;
        assert!(m
            .evaluate_scaled_into(&s.as_inputs(), Some(&f), &mut out)
            .is_err());
    }

    #[test]
    fn epsilon_threshold() {
        let mut s = RewardSnapshot::standing(3, 2);
        s.spring_force_norm = 1e-9;
        assert!(model().evaluate(&s.as_inputs()).unwrap().spring_active);
        let m = RewardModel::new(RewardConfig::default().with_spring_zero_epsilon(1e-6)).unwrap();
        assert!(!m.evaluate(&s.as_inputs()).unwrap().spring_active);
        s.spring_force_norm = 1e-6; // ≤ ε counts as zero
        assert!(!m.evaluate(&s.as_inputs()).unwrap().spring_active);
    }

    #[test]
    fn overflow_is_an_error() {
        let mut s = RewardSnapshot::standing(3, 2);
        s.torques[0] = 1e200;
        s.spring_force_norm = 1.0;
        assert_eq!(
            model().evaluate(&s.as_inputs()),
            Err(RewardError::NonFiniteTerm {
                term: RewardTerm::AdditionalTorques,
                value: f64::INFINITY
            })
        );
    }

    #[test]
    fn batch_matches_single_and_reports_env() {
        let m = model();
        let mut snaps: Vec<RewardSnapshot> =
            (0..4).map(|_| RewardSnapshot::standing(3, 2)).collect();
        for (i, s) in snaps.iter_mut().enumerate() {
            s.base_lin_vel[0] = 0.1 * i as f64;
            s.spring_force_norm = if i % 2 == 0 { 0.0 } else { 50.0 };
        }
        let views: Vec<RewardInputs> = snaps.iter().map(|s| s.as_inputs()).collect();
        let mut out = vec![RewardOutput::default(); 4];
        m.evaluate_batch(&views, &mut out).unwrap();
        for (s, o) in snaps.iter().zip(&out) {
            assert_eq!(*o, m.evaluate(&s.as_inputs()).unwrap());
        }
        let mut short = vec![RewardOutput::default(); 3];
        assert_eq!(
            m.evaluate_batch(&views, &mut short),
            Err(RewardError::OutputLength {
                expected: 4,
                found: 3
            })
        );
        snaps[2].dof_pos[1] = f64::NAN;
        let views: Vec<RewardInputs> = snaps.iter().map(|s| s.as_inputs()).collect();
        match m.evaluate_batch(&views, &mut out) {
            Err(RewardError::InEnv { env, source }) => {
                assert_eq!(env, 2);
                assert!(matches!(
                    *source,
                    RewardError::NonFiniteInput {
                        field: "dof_pos",
                        index: 1,
                        ..
                    }
                ));
            }
            other => panic!("unexpected {other:?}"),
        }
    }

    #[test]
    fn bad_config_is_rejected() {
        let cfg = RewardConfig::default().with_term(
            RewardTerm::FeetSlip,
            TermConfig::new(f64::INFINITY, RewardGroup::Lower).with_gate(SpringGate::Always),
        );
        assert!(matches!(
            RewardModel::new(cfg),
            Err(RewardError::InvalidConfig {
                field: "feet_slip",
                ..
            })
        ));
    }

    #[test]
    fn episode_sums_accumulate_and_reset() {
        let s = RewardSnapshot::standing(3, 2);
        let out = model().evaluate(&s.as_inputs()).unwrap();
        let mut sums = EpisodeSums::default();
        sums.add(&out);
        sums.add(&out);
        close(sums.lower, 2.0 * out.lower);
        close(sums.scaled[RewardTerm::UpperDofPos], 2.0 * 0.08);
        let taken = sums.take();
        assert_eq!(taken.steps, 2);
        assert_eq!(sums, EpisodeSums::default());
    }
}
