//! The training disturbances of the HAFO G1 environment besides the velocity pushes: thrust pulses at the
//! pelvis, the spring's randomised attachment point and start delay, and the evaluation set-up without them.

mod common;

use common::{quiet, started};

use hafo::env::{layout, ForceSetup, HafoEnvConfig, OffsetBox};
use hafo::forces::{
    ActivationConfig, CurriculumConfig, CurriculumRule, RandomThrustConfig, SuspensionRanges,
};
use hafo::ppo::VecEnv;

fn at_level(cfg: &mut HafoEnvConfig, level: f64) {
    cfg.forces.curriculum = CurriculumConfig {
        initial_level: level,
        rule: CurriculumRule::Fixed,
    };
}

/// Pelvis linear velocity (world frame) and angular velocity after `steps` zero-action policy steps.
fn velocities_after(cfg: HafoEnvConfig, steps: usize) -> ([f64; 3], [f64; 3]) {
    let (mut env, mut out) = started(cfg);
    for _ in 0..steps {
        env.step(&[0.0; 29], &mut out).unwrap();
        assert!(!out.dones[0]);
    }
    let (_, v) = env.robot_state(0).unwrap();
    ([v[0], v[1], v[2]], [v[3], v[4], v[5]])
}

/// One 150 N pulse of 0.2 s from the start (30 N·s), scaled by the level.
fn one_pulse(level: f64) -> HafoEnvConfig {
    let mut cfg = quiet(1);
    cfg.forces.thrust_enabled = true;
    cfg.forces.thrust = RandomThrustConfig {
        interval_s: (0.02, 0.02),
        durations_s: vec![0.2],
        magnitude: (150.0, 150.0),
        max_impulse_ns: Some(50.0),
        ..RandomThrustConfig::default()
    };
    at_level(&mut cfg, level);
    cfg
}

#[test]
fn a_thrust_pulse_pushes_the_pelvis_horizontally_by_its_impulse() {
    let (still, _) = velocities_after(quiet(1), 10);
    let (pushed, _) = velocities_after(one_pulse(1.0), 10);
    let dv = [pushed[0] - still[0], pushed[1] - still[1]];
    let horizontal = dv[0].hypot(dv[1]);
    // 30 N·s on a 35 kg robot is 0.86 m/s for the centre of mass; the pelvis of the unactuated-legs robot
    // standing on its feet moves by a part of that, the feet held by friction.
    assert!(
        horizontal > 0.2 && horizontal < 2.0,
        "Δv = {dv:?} (still {still:?}, pushed {pushed:?})"
    );
    // At level 0 the pulse has no strength: the same motion bit for bit.
    let (zero, _) = velocities_after(one_pulse(0.0), 10);
    assert_eq!(zero, still);
}

#[test]
fn the_impulse_cap_weakens_long_pulses() {
    // 250 N for 1 s is cut to 20 N·s (20 N); over the first 0.2 s that is a fifth of the uncut force.
    let run = |cap: Option<f64>| {
        let mut cfg = one_pulse(1.0);
        cfg.forces.thrust.durations_s = vec![1.0];
        cfg.forces.thrust.magnitude = (250.0, 250.0);
        cfg.forces.thrust.max_impulse_ns = cap;
        let (still, _) = velocities_after(quiet(1), 10);
        let (v, _) = velocities_after(cfg, 10);
        (v[0] - still[0]).hypot(v[1] - still[1])
    };
    let (cut, uncut) = (run(Some(20.0)), run(None));
    assert!(cut > 0.0 && cut < 0.4 * uncut, "cut {cut} uncut {uncut}");
}

/// The spring on from the start at full strength, lifting 0.3 m over 1 s; `delay` before it may engage.
fn lifting_spring(delay: f64, offset: OffsetBox) -> HafoEnvConfig {
    let mut cfg = quiet(1);
    cfg.forces.spring_enabled = true;
    cfg.forces.spring_episode_probability = 1.0;
    cfg.forces.activation = ActivationConfig {
        period_s: (10.0, 10.0),
        on_fraction: (1.0, 1.0),
        dropout_probability: 0.0,
    };
    cfg.forces.suspension = SuspensionRanges {
        hold_before_s: (0.0, 0.0),
        height_m: (0.3, 0.3),
        lift_s: (1.0, 1.0),
        hold_s: (5.0, 5.0),
        lower_s: (1.0, 1.0),
        ..SuspensionRanges::default()
    };
    cfg.forces.spring_start_delay_s = (delay, delay);
    cfg.forces.spring_offset = offset;
    at_level(&mut cfg, 1.0);
    cfg
}

#[test]
fn the_spring_waits_for_its_start_delay() {
    let (mut env, mut out) = started(lifting_spring(0.4, OffsetBox::ZERO));
    let mut first_pull = None;
    for step in 1..=40 {
        env.step(&[0.0; 29], &mut out).unwrap();
        let (_, critic) = env.observation(0).unwrap();
        let f: f64 = (0..3)
            .map(|i| f64::from(critic[layout::SPRING_FORCE + i]).powi(2))
            .sum::<f64>()
            .sqrt();
        let t = env.episode_time(0).unwrap();
        if t < 0.4 - 1e-9 {
            assert_eq!(
                f, 0.0,
                "step {step} at {t} s: the spring pulled before its delay"
            );
        } else if f > 0.0 && first_pull.is_none() {
            first_pull = Some(t);
        }
    }
    let t = first_pull.expect("the spring never pulled after its delay");
    assert!(t <= 0.5, "first pull at {t} s");
}

#[test]
fn an_attachment_point_off_the_pelvis_origin_turns_the_robot() {
    // Lifting at a point 0.3 m in front of the pelvis pitches the robot; at the origin it does not turn it
    // (by as much).
    let front = OffsetBox {
        min: [0.3, 0.0, 0.0],
        max: [0.3, 0.0, 0.0],
    };
    let (_, w_centre) = velocities_after(lifting_spring(0.0, OffsetBox::ZERO), 15);
    let (_, w_front) = velocities_after(lifting_spring(0.0, front), 15);
    let d = (w_front[1] - w_centre[1]).abs();
    assert!(
        d > 0.05,
        "pitch rate at the origin {w_centre:?}, 0.3 m in front {w_front:?}"
    );
}

#[test]
fn training_defaults_randomise_and_evaluation_does_not() {
    let train = ForceSetup::default();
    assert!(train.thrust_enabled);
    assert_eq!(train.thrust.max_impulse_ns, Some(50.0));
    assert!(train.spring_offset != OffsetBox::ZERO && train.hand_offset != OffsetBox::ZERO);
    assert!(train.spring_start_delay_s.1 > 0.0);
    let eval = ForceSetup::disabled();
    assert!(!eval.thrust_enabled && !eval.spring_enabled && !eval.hand_loads_enabled);
    assert_eq!(eval.spring_offset, OffsetBox::ZERO);
    assert_eq!(eval.hand_offset, OffsetBox::ZERO);
    assert_eq!(eval.spring_start_delay_s, (0.0, 0.0));
}

/// The error building an environment from `cfg` (which must fail: `why`).
fn error_of(cfg: HafoEnvConfig, why: &str) -> hafo::HafoError {
    match hafo::env::HafoG1Env::new(cfg) {
        Ok(_) => panic!("accepted {why}"),
        Err(e) => e,
    }
}

#[test]
fn bad_disturbance_settings_are_errors_naming_the_field() {
    let mut cfg = quiet(1);
    cfg.forces.spring_offset = OffsetBox {
        min: [0.1, 0.0, 0.0],
        max: [0.0, 0.0, 0.0],
    };
    let e = error_of(cfg, "an inverted box");
    assert!(e.to_string().contains("forces.spring_offset"), "{e}");
    let mut cfg = quiet(1);
    cfg.forces.hand_offset = OffsetBox::symmetric(f64::NAN);
    let e = error_of(cfg, "a NaN box");
    assert!(e.to_string().contains("forces.hand_offset"), "{e}");
    let mut cfg = quiet(1);
    cfg.forces.spring_start_delay_s = (-1.0, 0.0);
    let e = error_of(cfg, "a negative delay");
    assert!(e.to_string().contains("spring_start_delay"), "{e}");
    let mut cfg = quiet(1);
    cfg.forces.thrust.max_impulse_ns = Some(0.0);
    assert!(hafo::env::HafoG1Env::new(cfg).is_err());
}

#[test]
fn thrusts_and_offsets_resume_exactly() {
    // Two copies of a disturbed environment; one is saved and restored into a fresh environment half-way.
    let mut cfg = HafoEnvConfig {
        num_envs: 2,
        ..HafoEnvConfig::default()
    };
    cfg.forces.thrust.interval_s = (0.1, 0.3);
    at_level(&mut cfg, 1.0);
    let (mut a, mut out_a) = started(cfg.clone());
    for _ in 0..20 {
        a.step(&[0.0; 58], &mut out_a).unwrap();
    }
    let saved = a.save_state().unwrap();
    let (mut b, mut out_b) = started(cfg);
    b.load_state(&saved).unwrap();
    for _ in 0..40 {
        a.step(&[0.0; 58], &mut out_a).unwrap();
        b.step(&[0.0; 58], &mut out_b).unwrap();
        assert_eq!(a.robot_state(0).unwrap(), b.robot_state(0).unwrap());
        assert_eq!(a.robot_state(1).unwrap(), b.robot_state(1).unwrap());
    }
}

#[test]
fn configuration_files_without_the_disturbances_mean_none() {
    // A configuration written before these settings existed (as the first shipped policy's): read back, it
    // trains and runs as it did, without thrust pulses, offsets or a start delay.
    let mut old = serde_json::to_value(HafoEnvConfig::default()).unwrap();
    let forces = old["forces"].as_object_mut().unwrap();
    for key in [
        "thrust_enabled",
        "thrust",
        "spring_offset",
        "hand_offset",
        "spring_start_delay_s",
    ] {
        assert!(forces.remove(key).is_some(), "{key}");
    }
    let cfg: HafoEnvConfig = serde_json::from_value(old).unwrap();
    assert!(!cfg.forces.thrust_enabled);
    assert_eq!(cfg.forces.spring_offset, OffsetBox::ZERO);
    assert_eq!(cfg.forces.hand_offset, OffsetBox::ZERO);
    assert_eq!(cfg.forces.spring_start_delay_s, (0.0, 0.0));
    // A configuration written now names them and reads back unchanged.
    let now = HafoEnvConfig::default();
    let back: HafoEnvConfig = serde_json::from_str(&serde_json::to_string(&now).unwrap()).unwrap();
    assert_eq!(back, now);
}
