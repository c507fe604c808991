//! Serde configurations: documented defaults, partial overrides, round trips.

use hafo_forces::*;
use nalgebra::Vector3;

#[test]
fn empty_json_gives_documented_defaults() {
    let spring: SpringDamperConfig = serde_json::from_str("{}").unwrap();
    assert_eq!(spring.stiffness, Vector3::repeat(200.0));
    assert_eq!(spring.damping, Vector3::repeat(100.0));
    let hand: HandLoadConfig = serde_json::from_str("{}").unwrap();
    assert_eq!(hand.bounds.min, Vector3::new(-40.0, -40.0, -50.0));
    assert_eq!(hand.bounds.max, Vector3::new(40.0, 40.0, 5.0));
    assert_eq!(
        (
            hand.zero_probability,
            hand.torque_scale,
            hand.jacobian_regularisation
        ),
        (0.25, 0.9, 0.01)
    );
    assert_eq!(hand.half_period_s, (3.0, 5.0));
    assert_eq!(hand.resample_interval_s, 10.0);
    let curriculum: CurriculumConfig = serde_json::from_str("{}").unwrap();
    assert_eq!(curriculum.initial_level, 0.1);
    assert_eq!(
        curriculum.rule,
        CurriculumRule::Threshold {
            raise_above: 210.0,
            lower_below: 200.0,
            raise_step: 0.02,
            lower_step: 0.02
        }
    );
    let push: VelocityPushConfig = serde_json::from_str("{}").unwrap();
    assert_eq!((push.interval_s, push.max_linear_xy), ((5.0, 16.0), 1.0));
    let thrust: RandomThrustConfig = serde_json::from_str("{}").unwrap();
    assert_eq!(thrust.durations_s, vec![0.2, 1.0]);
    let payload: PayloadConfig = serde_json::from_str("{}").unwrap();
    assert_eq!(payload.mass_range, (1.0, 1.0));
}

#[test]
fn partial_overrides_and_tagged_enums() {
    let hand: HandLoadConfig = serde_json::from_str(
        r#"{"zero_probability": 0.0, "axis_weights": {"kind": "fixed", "weights": [0, 0, 1]}, "phase_mode": "constant"}"#,
    )
    .unwrap();
    assert_eq!(hand.zero_probability, 0.0);
    assert_eq!(
        hand.axis_weights,
        AxisWeights::Fixed {
            weights: Vector3::new(0.0, 0.0, 1.0)
        }
    );
    assert_eq!(hand.phase_mode, PhaseMode::Constant);
    assert_eq!(hand.jitter, 1.0);
    let ramp: ThrustRampConfig = serde_json::from_str(
        r#"{"profile": {"kind": "pulse", "duration": 0.2}, "frame": "world"}"#,
    )
    .unwrap();
    assert_eq!(ramp.profile, ThrustProfile::Pulse { duration: 0.2 });
    assert_eq!(ramp.frame, ThrustFrame::World);
    let rule: CurriculumConfig =
        serde_json::from_str(r#"{"rule": {"kind": "fixed"}, "initial_level": 0.5}"#).unwrap();
    assert_eq!(rule.rule, CurriculumRule::Fixed);
    // A direction index of 8 is rejected at parse time.
    assert!(serde_json::from_str::<Direction8>("8").is_err());
    assert_eq!(serde_json::from_str::<Direction8>("3").unwrap().index(), 3);
}

#[test]
fn round_trips() {
    let a = ActivationConfig::default();
    let json = serde_json::to_string(&a).unwrap();
    assert_eq!(serde_json::from_str::<ActivationConfig>(&json).unwrap(), a);
    let p = PointSamplerConfig::default();
    let json = serde_json::to_string(&p).unwrap();
    assert_eq!(
        serde_json::from_str::<PointSamplerConfig>(&json).unwrap(),
        p
    );
    let r = RopeConfig {
        max_tension: Some(500.0),
        ..Default::default()
    };
    let json = serde_json::to_string(&r).unwrap();
    assert_eq!(serde_json::from_str::<RopeConfig>(&json).unwrap(), r);
    let c = ForceCurriculum::new(CurriculumConfig::default(), 3).unwrap();
    let json = serde_json::to_string(&c).unwrap();
    assert_eq!(serde_json::from_str::<ForceCurriculum>(&json).unwrap(), c);
}
