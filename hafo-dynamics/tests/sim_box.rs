//! Box on a plane against MuJoCo (`tests/data/mujoco_box_slide.json`) and on inclines against Coulomb.

mod sim_support;

use hafo_dynamics::sim::{step, ConeKind, ContactParams, Environment, Plane, SimConfig};
use sim_support::{cube_model, reference, sim_of};

/// Result of one box run.
struct Run {
    final_z: f64,
    travel: f64,
    stop_time: Option<f64>,
}

/// Simulates the MuJoCo case (dt 0.001, 2 s) with our model and the given cone.
fn run_case(case: &serde_json::Value, cone: ConeKind) -> Run {
    let p = &case["parameters"];
    let mu = p["friction_sliding"].as_f64().unwrap();
    let z0 = p["initial_center_pos"][2].as_f64().unwrap();
    let vx0 = p["initial_linvel_world"][0].as_f64().unwrap();
    let dt = p["timestep"].as_f64().unwrap();
    let duration = p["duration"].as_f64().unwrap();
    let config = SimConfig {
        dt,
        contact: ContactParams {
            cone,
            ..ContactParams::default()
        },
        ..SimConfig::default()
    };
    let (sm, mut sd) = sim_of(
        cube_model(0.1, 1.0),
        Environment::flat_ground(mu),
        config,
        mu,
    );
    sd.q[2] = z0;
    sd.v[0] = vx0;
    let steps = (duration / dt).round() as usize;
    let mut vx = Vec::with_capacity(steps + 1);
    vx.push(vx0);
    for _ in 0..steps {
        step(&sm, &mut sd).unwrap();
        vx.push(sd.v[0]);
    }
    Run {
        final_z: sd.q[2],
        travel: sd.q[0],
        stop_time: settle_time(&vx, dt),
    }
}

/// First sample time after which |vx| stays below 1e-3 m/s (robust to zero crossings while rocking).
fn settle_time(vx: &[f64], dt: f64) -> Option<f64> {
    let last_fast = vx.iter().rposition(|v| v.abs() >= 1e-3)?;
    (last_fast + 1 < vx.len()).then(|| (last_fast + 1) as f64 * dt)
}

fn check_case(name: &str, cone: ConeKind) {
    let data = reference("mujoco_box_slide.json");
    let case = data["cases"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == name)
        .unwrap();
    let s = &case["summary"];
    let (z_ref, x_ref) = (
        s["final_pos"][2].as_f64().unwrap(),
        s["x_travel"].as_f64().unwrap(),
    );
    // MuJoCo's settle time from its trajectory (the summary's first crossing can fall between samples).
    let vx_ref: Vec<f64> = case["trajectory"]["linvel_world"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v[0].as_f64().unwrap())
        .collect();
    let t_ref = settle_time(&vx_ref, case["parameters"]["timestep"].as_f64().unwrap()).unwrap();
    let run = run_case(case, cone);
    let t = run.stop_time.expect("the box must stop");
    eprintln!("{name} {cone:?}: z {:.6} (mj {z_ref:.6}) travel {:.5} (mj {x_ref:.5}) stop {t:.3} (mj {t_ref:.3})", run.final_z, run.travel);
    assert!(
        (run.final_z - z_ref).abs() < 1e-3,
        "{name}: resting height {} vs {z_ref}",
        run.final_z
    );
    assert!(
        (run.travel - x_ref).abs() < 0.05 * x_ref,
        "{name}: slide distance {} vs {x_ref}",
        run.travel
    );
    assert!(
        (t - t_ref).abs() < 0.2 * t_ref,
        "{name}: stop time {t} vs {t_ref}"
    );
}

#[test]
fn drop_slide_matches_mujoco() {
    check_case("drop_slide", ConeKind::Pyramidal);
}

#[test]
fn slide_mu1_matches_mujoco() {
    check_case("slide_mu1", ConeKind::Pyramidal);
    check_case("slide_mu1", ConeKind::Elliptic);
}

#[test]
fn slide_mu03_matches_mujoco() {
    check_case("slide_mu03", ConeKind::Pyramidal);
    check_case("slide_mu03", ConeKind::Elliptic);
}

/// A box released at rest on a plane tilted by θ: it sticks when tan θ < μ and slides otherwise.
fn incline_displacement(theta: f64, mu: f64, cone: ConeKind) -> f64 {
    let config = SimConfig {
        dt: 0.002,
        contact: ContactParams {
            cone,
            ..ContactParams::default()
        },
        ..SimConfig::default()
    };
    let (sm, mut sd) = sim_of(
        cube_model(0.1, 1.0),
        Environment {
            planes: vec![Plane::incline_about_y(theta, mu)],
            boxes: vec![],
        },
        config,
        mu,
    );
    // Place the cube resting on the incline: rotate it by θ about y and lift it by its half size along the normal.
    let (s, c) = theta.sin_cos();
    let half = (0.5 * theta).sin_cos();
    sd.q[3] = 0.0;
    sd.q[4] = half.0;
    sd.q[5] = 0.0;
    sd.q[6] = half.1;
    sd.q[0] = 0.1 * s;
    sd.q[2] = 0.1 * c;
    let start = (sd.q[0], sd.q[2]);
    for _ in 0..500 {
        step(&sm, &mut sd).unwrap();
    }
    ((sd.q[0] - start.0).powi(2) + (sd.q[2] - start.1).powi(2)).sqrt()
}

#[test]
fn incline_sticks_below_and_slides_above_friction_angle() {
    let mu = 0.5;
    for cone in [ConeKind::Elliptic, ConeKind::Pyramidal] {
        // tan θ = 0.4 < μ: sticks. A soft contact creeps at v = −R f / b (a few mm/s here, see
        // docs/contact.md), two orders of magnitude below the slide.
        let stick = incline_displacement(0.4f64.atan(), mu, cone);
        // tan θ = 0.6 > μ: slides; in 1 s a rigid Coulomb box moves g (sin θ − μ cos θ) / 2 ≈ 0.38 m.
        let slide = incline_displacement(0.6f64.atan(), mu, cone);
        let theta = 0.6f64.atan();
        let coulomb = 0.5 * 9.81 * (theta.sin() - mu * theta.cos());
        eprintln!("{cone:?}: stick {stick:.2e} m, slide {slide:.4} m (Coulomb {coulomb:.4})");
        assert!(
            stick < 0.025 * coulomb,
            "{cone:?}: creeps {stick} m below the friction angle"
        );
        assert!(
            (slide - coulomb).abs() < 0.1 * coulomb,
            "{cone:?}: slides {slide} m, Coulomb says {coulomb}"
        );
    }
}
