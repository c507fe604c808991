//! A built-in robot standing (or falling) under PD control on flat ground from its default pose: the set-up
//! of `examples/g1_stand.rs`, of the MuJoCo comparison (`docs/contact.md`, `docs/sim2sim.md`) and of
//! `examples/export_mjcf.rs`, in one place so that the example, the MJCF export and the fall-time test step
//! the same system.
//!
//! ```
//! use hafo::stand::{initial_state, run, sim_model, StandSetup};
//! let g1 = hafo::robots::g1_29dof();
//! let sim = std::sync::Arc::new(sim_model(&g1, &StandSetup::default()).unwrap());
//! let mut sd = initial_state(&g1, &sim);
//! assert_eq!(sd.q[2], 0.8);
//! let report = run(&sim, &mut sd, 0.1, None).unwrap();
//! assert_eq!(report.fell_at_s, None);
//! ```

use std::time::{Duration, Instant};

use hafo_dynamics::sim::shapes::g1_extra_shapes;
use hafo_dynamics::sim::{
    step, ConeKind, Environment, SimBuildError, SimConfig, SimData, SimModel, StepError,
};
use hafo_dynamics::ModelError;
use hafo_robots::{GainSet, RobotSpec};
use nalgebra::Vector3;

/// Pelvis height below which the robot counts as fallen (m).
pub const FALL_HEIGHT: f64 = 0.5;

/// How the robot is set up.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StandSetup {
    /// Time step (s).
    pub dt: f64,
    /// Gain set (default: the MuJoCo-comparison gains).
    pub gains: GainSet,
    /// kp × `gains_scale`, kd × √`gains_scale`.
    pub gains_scale: f64,
    /// Armature of every joint (kg m²; 0, the default, as the MJCF of the robot files).
    pub armature: f64,
    /// Friction coefficient of the ground and of the robot's shapes.
    pub friction: f64,
    /// Friction cone (default: the simulator's default, elliptic).
    pub cone: ConeKind,
}

impl Default for StandSetup {
    fn default() -> Self {
        Self {
            dt: 0.005,
            gains: GainSet::MujocoComparison,
            gains_scale: 1.0,
            armature: 0.0,
            friction: 1.0,
            cone: SimConfig::default().contact.cone,
        }
    }
}

/// A horizontal world force on the pelvis origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Push {
    /// Magnitude (N).
    pub newtons: f64,
    /// Direction (degrees; 0 = +x, 90 = +y).
    pub direction_deg: f64,
    /// Start time (s).
    pub start_s: f64,
    /// Duration (s).
    pub seconds: f64,
}

/// What a run measured.
#[derive(Debug, Clone, PartialEq)]
pub struct StandReport {
    /// First time the pelvis was below [`FALL_HEIGHT`] (s), `None` if it never was.
    pub fell_at_s: Option<f64>,
    /// Pelvis height at the end (m).
    pub final_pelvis_z: f64,
    /// Pelvis height at every whole second: `(t, z)`.
    pub pelvis_z_each_second: Vec<(f64, f64)>,
    /// Wall time of the stepping alone, per step (µs).
    pub us_per_step: f64,
}

/// Errors of the set-up and of the run.
#[derive(Debug, thiserror::Error)]
pub enum StandError {
    /// A model edit (armature) was rejected.
    #[error("model: {0}")]
    Model(#[from] ModelError),
    /// The simulation could not be built.
    #[error("simulation: {0}")]
    Build(#[from] SimBuildError),
    /// A step failed.
    #[error("step {step}: {error}")]
    Step {
        /// The step number (from 1).
        step: usize,
        /// The failure.
        error: StepError,
    },
    /// The robot has no body named `pelvis` (the fall is measured on it).
    #[error("the robot has no `pelvis` body")]
    NoPelvis,
}

/// The simulation of `spec` on flat ground as our examples run it: the model with every joint's armature set,
/// the description's primitive collision shapes (the G1's foot spheres and shoulder cylinders; meshes are
/// skipped), for the G1 also our primitive shapes of the other links ([`g1_extra_shapes`]), and every joint
/// under PD with the chosen gains towards its default position.
///
/// # Errors
/// A bad armature, time step, friction or gain.
pub fn sim_model(spec: &RobotSpec, setup: &StandSetup) -> Result<SimModel, StandError> {
    let mut model = spec.model.clone();
    for j in &spec.joints {
        model.set_armature(j.id, setup.armature)?;
    }
    let mut config = SimConfig {
        dt: setup.dt,
        ..SimConfig::default()
    };
    config.contact.cone = setup.cone;
    let mu = setup.friction;
    let mut sm = SimModel::new(model, Environment::flat_ground(mu), config, mu)?;
    if spec.name == "g1_29dof" {
        for s in g1_extra_shapes(&sm.model, mu) {
            sm = sm.with_shape(s)?;
        }
    }
    let scale = setup.gains_scale;
    for j in &spec.joints {
        let g = j.gains(setup.gains);
        sm.set_gains(&j.name, g.kp * scale, g.kd * scale.sqrt())?;
        sm.set_default_target(&j.name, j.default_position)?;
    }
    Ok(sm)
}

/// The start: pelvis at the spec's default height (G1: 0.8 m), upright, at rest, joints at their default
/// positions.
pub fn initial_state(spec: &RobotSpec, sm: &SimModel) -> SimData {
    let mut sd = SimData::new(sm);
    let q = spec.default_configuration();
    sd.q.copy_from(&q);
    sd
}

/// Steps `sd` for `seconds` (with an optional push) and reports when the pelvis fell below [`FALL_HEIGHT`].
///
/// # Errors
/// A robot without a `pelvis` body, or a failed step.
pub fn run(
    sm: &SimModel,
    sd: &mut SimData,
    seconds: f64,
    push: Option<Push>,
) -> Result<StandReport, StandError> {
    let pelvis = sm.model.body_id("pelvis").ok_or(StandError::NoPelvis)?;
    let dt = sm.config.dt;
    let steps = (seconds / dt).round() as usize;
    let per_second = (1.0 / dt).round().max(1.0) as usize;
    let mut report = StandReport {
        fell_at_s: None,
        final_pelvis_z: sd.q[2],
        pelvis_z_each_second: Vec::new(),
        us_per_step: 0.0,
    };
    let mut stepping = Duration::ZERO;
    for i in 1..=steps {
        // External push on the pelvis origin (the step reads it; set per step).
        if let Some(p) = push {
            let t = (i - 1) as f64 * dt;
            let force = if p.newtons != 0.0 && t >= p.start_s && t < p.start_s + p.seconds {
                let dir = p.direction_deg.to_radians();
                Vector3::new(dir.cos(), dir.sin(), 0.0) * p.newtons
            } else {
                Vector3::zeros()
            };
            let point = Vector3::new(sd.q[0], sd.q[1], sd.q[2]);
            sd.set_external_wrench(pelvis, force, Vector3::zeros(), point)?;
        }
        let start = Instant::now();
        step(sm, sd).map_err(|error| StandError::Step { step: i, error })?;
        stepping += start.elapsed();
        if report.fell_at_s.is_none() && sd.q[2] < FALL_HEIGHT {
            report.fell_at_s = Some(i as f64 * dt);
        }
        if i % per_second == 0 {
            report.pelvis_z_each_second.push((i as f64 * dt, sd.q[2]));
        }
    }
    report.final_pelvis_z = sd.q[2];
    report.us_per_step = stepping.as_secs_f64() * 1e6 / steps.max(1) as f64;
    Ok(report)
}
