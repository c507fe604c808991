//! The G1 against MuJoCo's behaviour (the MuJoCo fall times quoted in `docs/contact.md`): it falls with the comparison
//! gains and stands with kp × 10, kd × √10.

mod sim_support;

use hafo_dynamics::sim::{step, ConeKind, ContactParams, SimConfig};
use sim_support::g1_sim;

/// Runs for `seconds`; returns (first time pelvis z < 0.5, pelvis z at each whole second, final z).
fn run(scale: f64, dt: f64, seconds: f64, cone: ConeKind) -> (Option<f64>, Vec<f64>, f64) {
    let config = SimConfig {
        dt,
        contact: ContactParams {
            cone,
            ..ContactParams::default()
        },
        ..SimConfig::default()
    };
    let (sm, mut sd, _) = g1_sim(scale, config);
    let steps = (seconds / dt).round() as usize;
    let per_second = (1.0 / dt).round() as usize;
    let mut fell = None;
    let mut heights = Vec::new();
    for i in 1..=steps {
        step(&sm, &mut sd).unwrap();
        if fell.is_none() && sd.q[2] < 0.5 {
            fell = Some(i as f64 * dt);
        }
        if i % per_second == 0 {
            heights.push(sd.q[2]);
        }
    }
    (fell, heights, sd.q[2])
}

#[test]
fn g1_falls_like_mujoco_at_5ms() {
    for cone in [ConeKind::Pyramidal, ConeKind::Elliptic] {
        let (fell, _, _) = run(1.0, 0.005, 2.0, cone);
        let t = fell.expect("the G1 must fall with the comparison gains");
        eprintln!("dt 0.005 {cone:?}: fell at {t:.3} s (MuJoCo 1.07 s)");
        assert!((t - 1.07).abs() <= 0.15, "{cone:?}: fell at {t}");
    }
}

#[test]
fn g1_falls_like_mujoco_at_2ms() {
    for cone in [ConeKind::Pyramidal, ConeKind::Elliptic] {
        let (fell, _, _) = run(1.0, 0.002, 2.0, cone);
        let t = fell.expect("the G1 must fall with the comparison gains");
        eprintln!("dt 0.002 {cone:?}: fell at {t:.3} s (MuJoCo 1.10 s)");
        assert!((t - 1.10).abs() <= 0.15, "{cone:?}: fell at {t}");
    }
}

#[test]
fn g1_stands_with_stiff_gains_for_40_s() {
    let (fell, heights, z) = run(10.0, 0.002, 40.0, ConeKind::Elliptic);
    eprintln!("stand: heights {heights:?}");
    assert!(fell.is_none());
    assert!(
        (heights[9] - 0.782).abs() < 0.01,
        "pelvis z at 10 s: {}",
        heights[9]
    );
    assert!((z - 0.782).abs() < 0.01, "pelvis z at 40 s: {z}");
}
