//! Property tests: kernel ranges, spring gates, finiteness, error reporting, batch consistency.

mod common;

use common::{poison, snapshot};
use hafo_rewards::terms::tracking_kernel;
use hafo_rewards::{
    RewardConfig, RewardError, RewardGroup, RewardModel, RewardOutput, RewardTerm, SpringGate,
};
use proptest::prelude::*;

/// The exponential tracking kernels.
const KERNELS: [RewardTerm; 5] = [
    RewardTerm::TrackLinVelX,
    RewardTerm::TrackLinVelY,
    RewardTerm::TrackAngVelYaw,
    RewardTerm::UpperDofPos,
    RewardTerm::LowerStandStill,
];

fn model() -> RewardModel {
    RewardModel::new(RewardConfig::default()).unwrap()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    /// exp(−e²/σ) ∈ (0, 1] whenever e²/σ is below the double-precision underflow limit, and 1 exactly at e = 0.
    #[test]
    fn kernel_in_unit_interval(e in -1e3..1e3f64, sigma in 1e-3..10.0f64) {
        let k = tracking_kernel(e * e, sigma);
        prop_assert!(k <= 1.0);
        if e * e / sigma < 700.0 {
            prop_assert!(k > 0.0);
        } else {
            prop_assert!(k >= 0.0);
        }
        prop_assert_eq!(tracking_kernel(0.0, sigma), 1.0);
    }

    /// Every tracking term of a model evaluation lies in (0, 1] when its gate is open, and is exactly 0 when closed.
    #[test]
    fn tracking_terms_in_unit_interval(s in snapshot()) {
        let cfg = RewardConfig::default();
        let out = model().evaluate(&s.as_inputs()).unwrap();
        for t in KERNELS {
            let v = out.expressions[t];
            if cfg.term(t).gate.is_open(out.spring_active) {
                prop_assert!(v > 0.0 && v <= 1.0, "{} = {}", t.name(), v);
            } else {
                prop_assert_eq!(v, 0.0);
            }
        }
    }

    /// Every term (expression and scaled value) and both totals are finite for finite inputs.
    #[test]
    fn every_term_finite(s in snapshot(), only_positive in any::<bool>()) {
        let m = RewardModel::new(RewardConfig::default().with_only_positive_rewards(only_positive)).unwrap();
        let out = m.evaluate(&s.as_inputs()).unwrap();
        for (t, v) in out.expressions.iter() {
            prop_assert!(v.is_finite(), "{} expression {}", t.name(), v);
        }
        for (t, v) in out.scaled.iter() {
            prop_assert!(v.is_finite(), "{} scaled {}", t.name(), v);
        }
        prop_assert!(out.lower.is_finite() && out.upper.is_finite());
    }

    /// With the spring off, every I(‖F‖ > 0) term is exactly 0; with it on, every I(‖F‖ = 0) term is exactly 0.
    #[test]
    fn gated_terms_exactly_zero(mut s in snapshot(), force in 1e-9..1e4f64, eps in 0.0..1.0f64) {
        let cfg = RewardConfig::default().with_spring_zero_epsilon(eps);
        let m = RewardModel::new(cfg.clone()).unwrap();
        for (norm, active) in [(0.0, false), (eps * 0.5, false), (eps, false), (eps + force, true)] {
            s.spring_force_norm = norm;
            let out = m.evaluate(&s.as_inputs()).unwrap();
            prop_assert_eq!(out.spring_active, active);
            let closed = if active { SpringGate::SpringInactive } else { SpringGate::SpringActive };
            for t in RewardTerm::ALL {
                if cfg.term(t).gate == closed {
                    // Bitwise +0.0, not merely a tiny value (and not −0.0).
                    prop_assert_eq!(out.scaled[t].to_bits(), 0u64, "{}", t.name());
                    prop_assert_eq!(out.expressions[t].to_bits(), 0u64, "{}", t.name());
                }
            }
        }
    }

    /// A NaN or infinity in any floating-point field is an error naming that field and element, never a value.
    #[test]
    fn non_finite_input_is_an_error(
        mut s in snapshot(),
        which in 0usize..30,
        pos in 0usize..64,
        bad in prop_oneof![Just(f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY)],
    ) {
        if let Some((field, index)) = poison(&mut s, which, pos, bad) {
            match model().evaluate(&s.as_inputs()) {
                Err(RewardError::NonFiniteInput { field: f, index: i, value }) => {
                    prop_assert_eq!(f, field);
                    prop_assert_eq!(i, index);
                    prop_assert!(!value.is_finite());
                }
                other => prop_assert!(false, "poisoned {}[{}] gave {:?}", field, index, other),
            }
        }
    }

    /// The totals are the group sums of the scaled breakdown (no clipping); `Both` terms count twice.
    #[test]
    fn totals_are_group_sums(s in snapshot()) {
        let cfg = RewardConfig::default();
        let out = model().evaluate(&s.as_inputs()).unwrap();
        let (mut lower, mut upper) = (0.0, 0.0);
        for t in RewardTerm::ALL {
            match cfg.term(t).group {
                RewardGroup::Lower => lower += out.scaled[t],
                RewardGroup::Upper => upper += out.scaled[t],
                RewardGroup::Both => { lower += out.scaled[t]; upper += out.scaled[t]; }
            }
        }
        prop_assert!((out.lower - lower).abs() <= 1e-9 * (1.0 + lower.abs()));
        prop_assert!((out.upper - upper).abs() <= 1e-9 * (1.0 + upper.abs()));
        // Scaled = weight · dt · expression, term by term.
        for t in RewardTerm::ALL {
            let expect = cfg.term(t).weight * s.dt * out.expressions[t];
            prop_assert!((out.scaled[t] - expect).abs() <= 1e-12 * (1.0 + expect.abs()));
        }
    }

    /// With only_positive_rewards, each agent's total is ≥ its termination contribution.
    #[test]
    fn only_positive_floor(s in snapshot()) {
        let m = RewardModel::new(RewardConfig::default().with_only_positive_rewards(true)).unwrap();
        let out = m.evaluate(&s.as_inputs()).unwrap();
        let term = out.scaled[RewardTerm::Termination];
        prop_assert!(out.lower >= term - 1e-12);
        prop_assert!(out.upper >= 0.0);
    }

    /// Batched evaluation equals evaluating each environment alone, and is deterministic.
    #[test]
    fn batch_equals_single(snaps in proptest::collection::vec(snapshot(), 1..6)) {
        let m = model();
        let views: Vec<_> = snaps.iter().map(|s| s.as_inputs()).collect();
        let mut a = vec![RewardOutput::default(); snaps.len()];
        let mut b = vec![RewardOutput::default(); snaps.len()];
        m.evaluate_batch(&views, &mut a).unwrap();
        m.evaluate_each(snaps.len(), |i| snaps[i].as_inputs(), &mut b).unwrap();
        for (i, s) in snaps.iter().enumerate() {
            let single = m.evaluate(&s.as_inputs()).unwrap();
            prop_assert_eq!(a[i], single);
            prop_assert_eq!(b[i], single);
        }
    }

    /// Penalty expressions (all but alive, the kernels and feet air time) are never negative.
    #[test]
    fn penalty_expressions_non_negative(s in snapshot()) {
        let out = model().evaluate(&s.as_inputs()).unwrap();
        for (t, v) in out.expressions.iter() {
            if t != RewardTerm::FeetAirTime {
                prop_assert!(v >= 0.0, "{} = {}", t.name(), v);
            }
        }
    }
}
