//! End-to-end scenarios against tiny hand-written simulations: rope/spring suspension of a point-mass "robot",
//! the thrust-test ramp, hand-load statistics, and the curriculum over a batch.

use hafo_forces::*;
use nalgebra::{UnitQuaternion, Vector3};

const MASS: f64 = 35.1; // G1 29-DoF URDF mass (kg)
const G: f64 = 9.81;
const DT: f64 = 0.001;

/// One semi-implicit Euler step of a point mass on a penalty ground at z = 0 with an external force.
fn step_point_mass(body: &mut BodyState, external: Vector3<f64>) {
    let z = body.position.z;
    let ground = if z < 0.0 {
        (-1e5 * z - 2e3 * body.linear_velocity.z).max(0.0)
    } else {
        0.0
    };
    let a = external / MASS + Vector3::new(0.0, 0.0, ground / MASS - G);
    body.linear_velocity += a * DT;
    body.position += body.linear_velocity * DT;
}

/// Lift, hold and set down a point mass with a spring-damper; returns (z, |F|) samples every step.
fn suspend(stiffness: f64, damping: f64) -> Vec<(f64, f64)> {
    let schedule = AnchorSchedule::suspension(Vector3::zeros(), 0.5, 0.5, 2.0, 4.0, 2.0).unwrap();
    let spring = SpringDamper::new(SpringDamperConfig {
        stiffness: Vector3::repeat(stiffness),
        damping: Vector3::repeat(damping),
        ..Default::default()
    })
    .unwrap();
    // Start resting on the ground (penalty depth m g / 1e5).
    let mut body = BodyState::at_rest(Vector3::new(0.0, 0.0, -MASS * G / 1e5));
    let mut out = Vec::new();
    for i in 0..11_000 {
        let t = i as f64 * DT;
        let f = spring.evaluate(&body, &schedule.at(t).unwrap()).unwrap();
        step_point_mass(&mut body, f.wrench.force);
        out.push((body.position.z, f.magnitude()));
    }
    out
}

#[test]
fn spring_damper_lifts_holds_and_sets_down() {
    let (k, c) = (2000.0, 400.0);
    let trace = suspend(k, c);
    // End of the hold (t = 6.4 s): hanging at x_des − m g / k with |F| = m g.
    let (z, f) = trace[6400];
    assert!((z - (0.5 - MASS * G / k)).abs() < 2e-3, "z = {z}");
    assert!((f - MASS * G).abs() < 2.0, "F = {f}");
    // After the release (t > 8.5 s): back on the ground, no force.
    let (z, f) = trace[10_999];
    assert!(z.abs() < 1e-2 && f == 0.0, "z = {z}, F = {f}");
}

#[test]
fn damping_removes_suspension_oscillation() {
    // Paper Fig. 2: a stiffness-only spring oscillates during the hold, the spring-damper does not.
    let peak_to_peak = |trace: &[(f64, f64)]| {
        let hold = &trace[3500..6400];
        let (lo, hi) = hold.iter().fold((f64::MAX, f64::MIN), |(lo, hi), (z, _)| {
            (lo.min(*z), hi.max(*z))
        });
        hi - lo
    };
    let stiff = peak_to_peak(&suspend(2000.0, 0.0));
    let damped = peak_to_peak(&suspend(2000.0, 400.0));
    assert!(stiff > 0.05, "stiffness-only swing {stiff}");
    assert!(damped < 0.1 * stiff, "damped {damped} vs {stiff}");
}

#[test]
fn rope_goes_taut_lifts_and_goes_slack() {
    // Rope of rest length 0.3 m from an anchor 0.25 m above the mass: slack at first, then lifted by 0.8 m.
    let schedule =
        AnchorSchedule::suspension(Vector3::new(0.0, 0.0, 0.25), 0.5, 0.8, 2.0, 4.0, 2.0).unwrap();
    let rope = Rope::new(RopeConfig {
        stiffness: 3000.0,
        damping: 500.0,
        rest_length: 0.3,
        ..Default::default()
    })
    .unwrap();
    let mut body = BodyState::at_rest(Vector3::new(0.0, 0.0, -MASS * G / 1e5));
    let mut taut_steps = 0;
    for i in 0..11_000 {
        let t = i as f64 * DT;
        let anchor = schedule.at(t).unwrap();
        let r = rope.evaluate(&body, &anchor).unwrap();
        // Never pushes, at any instant.
        assert!(r.wrench.force.dot(&(anchor.position - r.wrench.point)) >= 0.0);
        if i < 400 {
            assert!(!r.taut, "slack at the start");
        }
        if i == 6400 {
            // Hanging: tension = m g, stretch = m g / k.
            assert!((r.tension - MASS * G).abs() < 2.0, "T = {}", r.tension);
            assert!((body.position.z - (1.05 - 0.3 - MASS * G / 3000.0)).abs() < 2e-3);
        }
        taut_steps += usize::from(r.taut);
        step_point_mass(&mut body, r.wrench.force);
    }
    assert!(taut_steps > 5000);
    assert!(body.position.z.abs() < 1e-2);
}

/// A toy standing robot: a 35 kg mass held at the origin by a horizontal spring-damper (ankle/hip strategy stand-in),
/// "falls" when displaced by more than 0.15 m within 4 s.
fn toy_trial(thrust: &Thrust, yaw: f64) -> bool {
    let (k, c) = (3000.0, 300.0);
    let mut body = BodyState {
        orientation: UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw),
        ..BodyState::at_rest(Vector3::zeros())
    };
    for i in 0..4000 {
        let t = i as f64 * DT;
        let f = thrust.wrench(t, &body).unwrap().force;
        let a = (f - body.position * k - body.linear_velocity * c) / MASS;
        body.linear_velocity += a * DT;
        body.position += body.linear_velocity * DT;
        if body.position.norm() > 0.15 {
            return true;
        }
    }
    false
}

#[test]
fn thrust_ramp_against_toy_robot() {
    let base = ThrustRampConfig {
        start: 10.0,
        step: 10.0,
        max: 2000.0,
        start_time: 0.2,
        ..Default::default()
    };
    let constant = ThrustRamp::new(ThrustRampConfig {
        profile: ThrustProfile::Constant,
        ..base
    })
    .unwrap();
    // Constant force: the peak of a step response with ζ = c / (2√(k m)) is (F/k)(1 + exp(−ζπ/√(1−ζ²))).
    let zeta: f64 = 300.0 / (2.0 * (3000.0 * MASS).sqrt());
    let overshoot = 1.0 + (-zeta * std::f64::consts::PI / (1.0 - zeta * zeta).sqrt()).exp();
    let threshold = 0.15 * 3000.0 / overshoot;
    let results = constant.run_all(|t| toy_trial(t, 0.7));
    for r in &results {
        // The model is isotropic, so every direction gives the same answer, bracketing the analytic threshold.
        assert_eq!(r.tolerated, results[0].tolerated);
        assert!(
            r.tolerated < threshold && r.failed_at.unwrap() >= threshold - 10.0,
            "{r:?} vs {threshold}"
        );
    }
    // A 0.2 s pulse is tolerated at a larger magnitude than a constant push, a 1 s pulse in between or equal.
    let short = ThrustRamp::new(ThrustRampConfig {
        profile: ThrustProfile::Pulse { duration: 0.2 },
        ..base
    })
    .unwrap()
    .run_direction(Direction8::new(2).unwrap(), |t| toy_trial(t, 0.0));
    let long = ThrustRamp::new(base)
        .unwrap()
        .run_direction(Direction8::new(2).unwrap(), |t| toy_trial(t, 0.0));
    assert!(short.tolerated > long.tolerated && long.tolerated >= results[2].tolerated);
}

#[test]
fn hand_load_statistics_match_falcon() {
    // Resample every step: the zeroing rate per axis is 0.25 and forces fill the bounds.
    let config = HandLoadConfig {
        resample_interval_s: 0.01,
        jitter: 0.0,
        ..Default::default()
    };
    let mut loads = HandLoads::new(config, 2, 42).unwrap();
    let hands = [HandInput {
        body: BodyState::default(),
        arm: None,
    }; 2];
    let n = 4000;
    let mut zeros = 0usize;
    let mut min_z = 0.0f64;
    for _ in 0..n {
        for w in loads.step(0.01, 1.0, None, &hands).unwrap() {
            zeros += w.force.iter().filter(|x| **x == 0.0).count();
            min_z = min_z.min(w.force.z);
        }
    }
    let rate = zeros as f64 / (n * 2 * 3) as f64;
    assert!((rate - 0.25).abs() < 0.02, "zero rate {rate}");
    assert!(min_z < -40.0, "strongest downward force {min_z}");
}

#[test]
fn curriculum_over_a_batch() {
    // 8 envs: the first 4 survive 300 steps, the rest 100; after 50 episodes each, they sit at 1.0 and 0.0.
    let mut c = ForceCurriculum::new(CurriculumConfig::default(), 8).unwrap();
    let envs: Vec<usize> = (0..8).collect();
    let lengths: Vec<f64> = (0..8).map(|i| if i < 4 { 300.0 } else { 100.0 }).collect();
    for _ in 0..50 {
        c.on_episodes_end(&envs, &lengths).unwrap();
    }
    assert_eq!(c.levels(), &[1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0]);
    // Per-env seeds for the matching generators differ.
    let seeds: Vec<u64> = envs.iter().map(|&e| env_seed(1, e)).collect();
    assert!(seeds.windows(2).all(|w| w[0] != w[1]));
}
