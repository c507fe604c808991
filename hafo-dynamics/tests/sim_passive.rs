//! Contact-free validation: the passive fixed-base G1 against MuJoCo (RK4, dt 0.001) and momentum
//! conservation of the free-floating G1 without gravity.

mod sim_support;

use std::sync::Arc;

use hafo_dynamics::sim::{readout, step, Environment, Integrator, SimConfig, SimData, SimModel};
use hafo_robots::{Base, LoadOptions};
use nalgebra::Vector3;
use sim_support::reference;

#[test]
fn passive_g1_matches_mujoco_rk4() {
    let r = reference("mujoco_g1_passive.json");
    let spec = hafo_robots::g1_29dof_with(&LoadOptions {
        base: Base::Fixed,
        ..LoadOptions::default()
    })
    .unwrap();
    let config = SimConfig {
        dt: 0.001,
        integrator: Integrator::Rk4,
        joint_limits: false,
        ..SimConfig::default()
    };
    let sm =
        Arc::new(SimModel::new(spec.model.clone(), Environment::default(), config, 1.0).unwrap());
    let mut sd = SimData::new(&sm);
    // Map MuJoCo's joint order to ours by name.
    let names: Vec<String> = r["joint_names"]
        .as_array()
        .unwrap()
        .iter()
        .map(|n| n.as_str().unwrap().to_string())
        .collect();
    let idx: Vec<usize> = names
        .iter()
        .map(|n| sm.model.idx_q(sm.model.joint_id(n).unwrap()))
        .collect();
    for (k, &i) in idx.iter().enumerate() {
        sd.q[i] = r["q0"][k].as_f64().unwrap();
    }
    let times: Vec<f64> = r["t"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t.as_f64().unwrap())
        .collect();
    let q_ref = r["q"].as_array().unwrap();
    let e0 = readout::kinetic_energy(&sm, &mut sd).unwrap()
        + readout::potential_energy(&sm, &mut sd).unwrap();
    let (mut max_q_err, mut max_drift) = (0.0f64, 0.0f64);
    for i in 1..=2000 {
        step(&sm, &mut sd).unwrap();
        let e = readout::kinetic_energy(&sm, &mut sd).unwrap()
            + readout::potential_energy(&sm, &mut sd).unwrap();
        max_drift = max_drift.max((e - e0).abs());
        if i % 10 == 0 {
            let s = i / 10;
            assert!((times[s] - i as f64 * 0.001).abs() < 1e-9);
            if times[s] <= 0.5 + 1e-9 {
                for (k, &qi) in idx.iter().enumerate() {
                    max_q_err = max_q_err.max((sd.q[qi] - q_ref[s][k].as_f64().unwrap()).abs());
                }
            }
        }
    }
    let mj_drift = r["energy_drift"]["max_abs_drift_J (every step)"]
        .as_f64()
        .unwrap();
    eprintln!("passive G1: max |q - q_mujoco| up to 0.5 s = {max_q_err:.3e} rad, energy drift {max_drift:.3e} J (MuJoCo {mj_drift:.3e})");
    assert!(max_q_err < 1e-4, "q error {max_q_err}");
    assert!(max_drift <= mj_drift, "energy drift {max_drift} J");
}

#[test]
fn free_floating_momentum_is_conserved() {
    let spec = hafo_robots::g1_29dof();
    let mut model = spec.model.clone();
    model.set_gravity(Vector3::zeros()).unwrap();
    let config = SimConfig {
        dt: 0.001,
        integrator: Integrator::Rk4,
        joint_limits: false,
        ..SimConfig::default()
    };
    let sm = Arc::new(SimModel::new(model, Environment::default(), config, 1.0).unwrap());
    let mut sd = SimData::new(&sm);
    sd.q[2] = 1.0;
    // A deterministic spinning, flailing start.
    for k in 0..sm.model.nv {
        sd.v[k] = 0.5 * (1.3 * k as f64 + 0.4).sin();
    }
    let (p0, l0) = readout::momentum(&sm, &mut sd).unwrap();
    for _ in 0..10_000 {
        step(&sm, &mut sd).unwrap();
    }
    let (p1, l1) = readout::momentum(&sm, &mut sd).unwrap();
    let (dp, dl) = ((p1 - p0).norm() / p0.norm(), (l1 - l0).norm() / l0.norm());
    eprintln!("momentum drift over 10 000 RK4 steps: linear {dp:.2e}, angular {dl:.2e} (relative)");
    assert!(dp < 1e-9 && dl < 1e-9, "linear {dp}, angular {dl}");
}
