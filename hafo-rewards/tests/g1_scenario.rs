//! A G1-sized snapshot (15 lower + 14 upper joints, two feet) with many terms active at once, on and off the spring,
//! against totals worked out by hand, and a JSON configuration as the glue would load it.

use hafo_rewards::{
    RewardConfig, RewardGroup, RewardModel, RewardSnapshot, RewardTerm, SpringGate, TermConfig,
};

fn close(a: f64, b: f64) {
    assert!((a - b).abs() <= 1e-12 * (1.0 + b.abs()), "{a} != {b}");
}

/// The snapshot; each deviation is annotated with the term it drives and that term's unweighted value.
fn scenario() -> RewardSnapshot {
    let mut s = RewardSnapshot::standing(15, 14);
    s.projected_gravity = [0.1, 0.0, -0.995]; // orientation 0.01
    s.torso_projected_gravity = [0.0, 0.2, -0.98]; // torso orientation 0.04
    s.lower_actions[0] = 0.5; // lower action rate 0.25
    s.upper_actions[3] = 0.1; // (with the above) additional action rate 0.26
    s.feet_projected_gravity = vec![[0.1, 0.0, -0.995], [0.0, 0.1, -0.995]]; // feet orientation 0.02
    s.left_foot_points = vec![[-0.1, 0.15, 0.0], [0.0, 0.125, 0.0], [0.1, 0.1, 0.0]];
    s.right_foot_points = vec![[-0.1, -0.15, 0.0], [0.0, -0.125, 0.0], [0.1, -0.1, 0.0]]; // D = (.3,.25,.2): var 0.0025
    s.base_height = 0.74; // base height 0.0016
    s.base_ang_vel = [0.2, 0.1, 0.5]; // ω_xy² 0.05; yaw tracked exactly (1)
    s.lin_vel_command = [0.5, 0.0];
    s.yaw_rate_command = 0.5;
    s.base_lin_vel = [0.5, 0.25, 0.0]; // x kernel 1, y kernel exp(−0.25)
    s.upper_dof_targets[0] = 0.5; // upper tracking exp(−1)
    s.dof_pos[2] = 0.3;
    s.dof_pos[3] = 0.4; // stand-still: ‖Δq^lower‖ = 0.5, kernel exp(−1)
    s.torques[0] = 95.0; // torque limit (lower) 5; additional torques 9025
    s.dof_vel[5] = 2.0; // additional dof vel 4
    s.dof_acc[1] = 100.0; // additional dof acc 1e4
    s.feet_air_time = vec![0.6, 0.0];
    s.feet_first_contact = vec![true, false]; // air time 0.1
    s.feet_velocities = vec![[0.1, 0.0, 0.0], [0.0, 0.0, 0.0]];
    s.feet_contact_forces = vec![[0.0, 0.0, 200.0], [0.0, 0.0, 200.0]]; // slip 0.01
    s
}

/// Weighted ungated terms common to both cases (lower group), before dt.
fn common_lower() -> f64 {
    -4.0 * 0.01 - 7.0 * 0.04 - 0.2 * 0.25 - 4.0 * 0.02 - 2.0 * 0.0025 + 0.15 - 0.1 * 5.0 + 4.0 * 0.1
        - 0.2 * 0.01
}

#[test]
fn spring_off() {
    let m = RewardModel::new(RewardConfig::default()).unwrap();
    let out = m.evaluate(&scenario().as_inputs()).unwrap();
    assert!(!out.spring_active);
    let gated = -10.0 * 0.0016 - 1.0 * 0.05 + 2.0 + 2.0 * (-0.25f64).exp() + 6.0;
    close(out.lower, 0.02 * (common_lower() + gated));
    close(out.upper, 0.02 * 4.0 * (-1.0f64).exp());
    close(out.expressions[RewardTerm::FeetParallel], 0.0025);
}

#[test]
fn spring_on() {
    let m = RewardModel::new(RewardConfig::default()).unwrap();
    let mut s = scenario();
    s.spring_force_norm = 200.0;
    let out = m.evaluate(&s.as_inputs()).unwrap();
    assert!(out.spring_active);
    let gated = -2.2 * 0.5 + 3.0 * (-1.0f64).exp()
        - 1e-4 * 9025.0
        - 0.008 * 4.0
        - 0.000011 * 1e4
        - 0.01 * 0.26;
    close(out.lower, 0.02 * (common_lower() + gated));
    close(out.upper, 0.02 * 4.0 * (-1.0f64).exp());
    // The literal-table reading of the penalty compares the (here untouched) arm joints instead.
    let mut cfg = RewardConfig::default();
    cfg.params.stand_still_penalty_joints = hafo_rewards::StandStillJoints::Upper;
    let literal = RewardModel::new(cfg)
        .unwrap()
        .evaluate(&s.as_inputs())
        .unwrap();
    assert_eq!(literal.expressions[RewardTerm::LowerStandStillPenalty], 0.0);
    close(literal.lower - out.lower, 0.02 * 2.2 * 0.5);
}

#[test]
fn failure_step() {
    let m = RewardModel::new(RewardConfig::default()).unwrap();
    let mut s = scenario();
    let base = m.evaluate(&s.as_inputs()).unwrap();
    s.terminated = true;
    let out = m.evaluate(&s.as_inputs()).unwrap();
    close(out.lower - base.lower, -350.0 * 0.02);
    close(out.upper, base.upper);
}

#[test]
fn json_config_as_the_glue_loads_it() {
    // Partial file: FALCON-like termination, additional terms shared by both agents, clipping on.
    let text = r#"{
        "only_positive_rewards": true,
        "spring_zero_epsilon": 1e-6,
        "termination": { "weight": -250.0, "group": "lower", "gate": "always" },
        "additional_torques": { "weight": -0.0001, "group": "both", "gate": "spring_active" },
        "params": { "upper_dof_sigma": 0.1 }
    }"#;
    let cfg: RewardConfig = serde_json::from_str(text).unwrap();
    assert_eq!(
        cfg.additional_torques,
        TermConfig::new(-0.0001, RewardGroup::Both).with_gate(SpringGate::SpringActive)
    );
    assert_eq!(cfg.params.velocity_tracking_sigma, 0.25); // default kept
    let m = RewardModel::new(cfg).unwrap();
    let mut s = scenario();
    s.spring_force_norm = 200.0;
    let out = m.evaluate(&s.as_inputs()).unwrap();
    // Upper: its tracking with σ = 0.1 plus the shared torque penalty; clipped at 0 (it is negative here).
    let upper_raw = 0.02 * (4.0 * (-2.5f64).exp() - 1e-4 * 9025.0);
    assert!(upper_raw < 0.0);
    assert_eq!(out.upper, 0.0);
}
