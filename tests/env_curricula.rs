//! The training curricula of the HAFO G1 environment (progressive imitation α, reward penalty scale, force level),
//! the per-term reward breakdown, and the spring anchor on re-engagement.

mod common;

use common::{quiet, started};

use hafo::env::{
    episode_metric_names, layout, HafoEnvConfig, ImitationConfig, NUM_LOWER, NUM_UPPER,
};
use hafo::forces::{ActivationConfig, CurriculumConfig, CurriculumRule, SuspensionRanges};
use hafo::ppo::VecEnv;
use hafo::rewards::PenaltyCurriculumConfig;

fn metric_index(name: &str) -> usize {
    episode_metric_names()
        .iter()
        .position(|n| n == name)
        .unwrap_or_else(|| panic!("no metric {name}"))
}

/// A short-episode configuration in which every episode times out after 5 policy steps.
fn short_episodes(n: usize) -> HafoEnvConfig {
    let mut cfg = quiet(n);
    cfg.episode_length_s = 0.1;
    cfg
}

#[test]
fn alpha_rises_per_environment_with_long_episodes_and_blends_the_reference() {
    let mut cfg = short_episodes(2);
    // Episodes of 5 steps count as long: α += 0.05 at each end.
    cfg.imitation = ImitationConfig {
        curriculum: CurriculumConfig {
            initial_level: 0.0,
            rule: CurriculumRule::Threshold {
                raise_above: 3.0,
                lower_below: 0.0,
                raise_step: 0.05,
                lower_step: 0.01,
            },
        },
        ..ImitationConfig::default()
    };
    let (mut env, mut out) = started(cfg);
    let a = metric_index("alpha");
    for episode in 1..=3 {
        for _ in 0..5 {
            env.step(&[0.0; 2 * 29], &mut out).unwrap();
        }
        // The metric reports the ended episode's α; the curriculum holds the next one.
        assert_eq!(out.metric_counts[a], 2 * episode as u64);
        let levels = env.imitation_curriculum().levels();
        for l in levels {
            assert!((l - 0.05 * episode as f64).abs() < 1e-12, "{l}");
        }
    }
    // ref_α = q₀ + α (q_ref − q₀) with the measured arm q₀, in the observation.
    let alpha = env.imitation_curriculum().levels()[0];
    let (q, _) = env.robot_state(0).unwrap();
    let q = q.to_vec();
    let lay = env.layout().clone();
    let q_ref = env.upper_reference(0).unwrap().to_vec();
    let (obs, _) = env.observation(0).unwrap();
    for k in 0..NUM_UPPER {
        let q0 = q[lay.idx_q[NUM_LOWER + k]];
        let want = q0 + alpha * (q_ref[k] - q0);
        let got = f64::from(obs[layout::UPPER_REF + k]);
        assert!((got - want).abs() < 1e-5, "joint {k}: {got} vs {want}");
    }
}

#[test]
fn short_episodes_lower_alpha_and_never_below_zero() {
    let mut cfg = short_episodes(1);
    cfg.imitation = ImitationConfig::default();
    cfg.imitation.curriculum.initial_level = 0.015; // FALCON's rule: −0.01 below 200 steps
    let (mut env, mut out) = started(cfg);
    for _ in 0..5 {
        env.step(&[0.0; 29], &mut out).unwrap();
    }
    assert!((env.imitation_curriculum().levels()[0] - 0.005).abs() < 1e-12);
    for _ in 0..5 {
        env.step(&[0.0; 29], &mut out).unwrap();
    }
    assert_eq!(env.imitation_curriculum().levels()[0], 0.0);
}

#[test]
fn penalty_scale_moves_with_episode_length_and_scales_the_listed_terms() {
    let mut cfg = short_episodes(4);
    cfg.penalty_curriculum = PenaltyCurriculumConfig {
        ema_horizon: 1.0,
        down_rate: 0.5,
        ..PenaltyCurriculumConfig::default()
    };
    let (mut env, mut out) = started(cfg.clone());
    assert_eq!(env.penalty_curriculum().scale(), 0.1);
    for _ in 0..5 {
        env.step(&[0.3; 4 * 29], &mut out).unwrap();
    }
    // 5-step episodes are below 40: the scale halved once; the metric saw the scale the episodes ran with.
    assert!((env.penalty_curriculum().scale() - 0.05).abs() < 1e-12);
    let p = metric_index("penalty_scale");
    assert!((out.metric_sums[p] / out.metric_counts[p] as f64 - 0.1).abs() < 1e-12);
    // A listed penalty (the lower action rate) enters at scale × weight, so the same step costs less than at
    // full weight.
    let mut full = cfg.clone();
    full.penalty_curriculum = PenaltyCurriculumConfig::disabled();
    let (mut env_full, mut out_full) = started(full);
    for _ in 0..5 {
        env_full.step(&[0.3; 4 * 29], &mut out_full).unwrap();
    }
    // Both batches are in the same state now (rewards never feed back into the dynamics): the first step of
    // the new episodes, with the same action jump from the zero reset action.
    env.step(&[0.3; 4 * 29], &mut out).unwrap();
    env_full.step(&[0.3; 4 * 29], &mut out_full).unwrap();
    assert_eq!(
        env.robot_state(0).unwrap().0,
        env_full.robot_state(0).unwrap().0
    );
    let (lo, _) = env.last_rewards(0).unwrap();
    let (lo_full, _) = env_full.last_rewards(0).unwrap();
    assert!(
        lo > lo_full,
        "scaled penalties cost less: {lo} vs {lo_full}"
    );
}

#[test]
fn term_breakdown_adds_up_to_the_episode_rewards() {
    let (mut env, mut out) = started(short_episodes(3));
    let names = episode_metric_names();
    for k in 0..5 {
        let a: Vec<f32> = (0..3 * 29)
            .map(|i| ((i + k) % 7) as f32 / 7.0 - 0.5)
            .collect();
        env.step(&a, &mut out).unwrap();
    }
    let seconds = 5.0 * 0.02;
    let mean = |i: usize| out.metric_sums[i] / out.metric_counts[i] as f64;
    let terms: f64 = names
        .iter()
        .enumerate()
        .filter(|(_, n)| n.starts_with("rew/"))
        .map(|(i, _)| mean(i) * seconds)
        .sum();
    let total =
        mean(metric_index("episode_reward_lower")) + mean(metric_index("episode_reward_upper"));
    assert!(
        (terms - total).abs() < 1e-9 * (1.0 + total.abs()),
        "{terms} vs {total}"
    );
}

#[test]
fn re_engaged_spring_starts_above_the_current_pelvis() {
    let mut cfg = quiet(1);
    cfg.forces.spring_enabled = true;
    cfg.forces.spring_episode_probability = 1.0;
    // Gate: on for 0.1 s, off for 0.1 s, no drop-outs; a lift of 0.2 m over 1 s from the start of each schedule.
    cfg.forces.activation = ActivationConfig {
        period_s: (0.2, 0.2),
        on_fraction: (0.5, 0.5),
        dropout_probability: 0.0,
    };
    cfg.forces.suspension = SuspensionRanges {
        hold_before_s: (0.0, 0.0),
        height_m: (0.2, 0.2),
        lift_s: (1.0, 1.0),
        hold_s: (5.0, 5.0),
        lower_s: (1.0, 1.0),
        ..SuspensionRanges::default()
    };
    cfg.forces.curriculum = CurriculumConfig {
        initial_level: 1.0,
        rule: CurriculumRule::Fixed,
    };
    cfg.episode_length_s = 5.0;
    let k = cfg.forces.spring.stiffness.x;
    let c = cfg.forces.spring.damping.x;
    let lift = 0.2;
    let (mut env, mut out) = started(cfg);
    // 50 Hz: the gate is on in policy steps 1-4 of every 10 and off in steps 5-9; the robot is moved in the
    // middle of each off phase. 0.6 s: three cycles, before the unactuated robot has fallen far.
    let mut strongest = 0.0f64;
    for step in 1..=30 {
        let v_before = env.robot_state(0).unwrap().1.to_vec();
        env.step(&[0.0; 29], &mut out).unwrap();
        assert!(!out.dones[0]);
        let (_, critic) = env.observation(0).unwrap();
        let f: f64 = (0..3)
            .map(|i| f64::from(critic[layout::SPRING_FORCE + i]) * 10.0)
            .map(|x| x * x)
            .sum::<f64>()
            .sqrt();
        let speed = (v_before[0].powi(2) + v_before[1].powi(2) + v_before[2].powi(2)).sqrt();
        // The force of this step came from the state before it: never more than the configured lift plus the
        // pelvis's sinking within one on-phase (< 0.1 m), and the damper on the pelvis's and the anchor's speed.
        assert!(
            f <= k * (lift + 0.1) + c * (speed + lift / 1.0) + 1.0,
            "step {step}: spring force {f} N"
        );
        strongest = strongest.max(f);
        if (6..=8).contains(&(step % 10)) {
            // While the spring is off, the robot "walks" 1 m away.
            assert_eq!(f, 0.0, "step {step}: the gate should be off");
            let (q, v) = env.robot_state(0).unwrap();
            let (mut q, v) = (q.to_vec(), v.to_vec());
            q[0] += 1.0;
            env.set_robot_state(0, &q, &v).unwrap();
        }
    }
    assert!(strongest > 5.0, "the spring never pulled ({strongest} N)");
}

#[test]
fn spring_strength_follows_the_force_level() {
    let force_at = |level: f64, scales: bool| force_with(level, scales, 1.0);
    let full = force_at(1.0, true);
    assert!(full > 20.0, "{full}");
    let half = force_at(0.5, true);
    assert!((half / full - 0.5).abs() < 1e-5, "{half} vs {full}");
    assert!((force_at(0.5, false) - full).abs() < 1e-4 * full);
    // Episodes without the spring (probability 0) feel nothing.
    assert_eq!(force_with(1.0, false, 0.0), 0.0);
}

/// The spring force after one step of a robot moving sideways at 0.5 m/s, at force level `level`.
fn force_with(level: f64, scales: bool, probability: f64) -> f64 {
    {
        let mut cfg = quiet(1);
        cfg.forces.spring_enabled = true;
        cfg.forces.spring_episode_probability = probability;
        cfg.forces.spring_scales_with_level = scales;
        cfg.forces.activation = ActivationConfig {
            period_s: (10.0, 10.0),
            on_fraction: (1.0, 1.0),
            dropout_probability: 0.0,
        };
        cfg.forces.suspension = SuspensionRanges {
            hold_before_s: (5.0, 5.0),
            height_m: (0.0, 0.0),
            ..SuspensionRanges::default()
        };
        cfg.forces.curriculum = CurriculumConfig {
            initial_level: level,
            rule: CurriculumRule::Fixed,
        };
        let (mut env, mut out) = started(cfg);
        // The pelvis moving at 0.5 m/s sideways: the damper pulls back.
        let (q, v) = env.robot_state(0).unwrap();
        let (q, mut v) = (q.to_vec(), v.to_vec());
        v[1] = 0.5;
        env.set_robot_state(0, &q, &v).unwrap();
        env.step(&[0.0; 29], &mut out).unwrap();
        let (_, critic) = env.observation(0).unwrap();
        (0..3)
            .map(|i| f64::from(critic[layout::SPRING_FORCE + i]) * 10.0)
            .map(|x| x * x)
            .sum::<f64>()
            .sqrt()
    }
}

#[test]
fn non_finite_actions_are_counted_or_refused() {
    let mut cfg = short_episodes(2);
    let (mut env, mut out) = started(cfg.clone());
    let mut a = vec![0.0f32; 2 * 29];
    a[29 + 3] = f32::NAN;
    a[29 + 4] = f32::INFINITY;
    env.step(&a, &mut out).unwrap();
    assert_eq!(env.non_finite_action_counts(), vec![0, 2]);
    for _ in 0..4 {
        env.step(&[0.0; 2 * 29], &mut out).unwrap();
    }
    // Both episodes ended: the metric averages 0 and 2.
    let k = metric_index("non_finite_actions");
    assert_eq!(out.metric_counts[k], 2);
    assert_eq!(out.metric_sums[k], 2.0);
    // With the error policy the step is refused and nothing moves.
    cfg.non_finite_actions = hafo::env::NonFiniteActions::Error;
    let (mut env, mut out) = started(cfg);
    let before = env.robot_state(1).unwrap().0.to_vec();
    let err = env.step(&a, &mut out).unwrap_err();
    assert!(matches!(
        err,
        hafo::HafoError::NonFiniteAction {
            env: 1,
            index: 3,
            ..
        }
    ));
    assert_eq!(env.robot_state(1).unwrap().0, before.as_slice());
    assert_eq!(env.episode_time(1).unwrap(), 0.0);
}
