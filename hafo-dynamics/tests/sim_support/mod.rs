//! Shared helpers of the simulation tests: small models and the MuJoCo reference files.
#![allow(dead_code)]

use std::sync::Arc;

use hafo_dynamics::sim::{ConeKind, ContactParams, Environment, SimConfig, SimData, SimModel};
use hafo_dynamics::{
    BodyId, FrameOrBody, Geometry, Inertia, JointDynamics, JointKind, JointLimits, ModelBuilder,
    SE3,
};
use nalgebra::Vector3;

/// Reads a JSON file of `tests/data`.
pub fn reference(name: &str) -> serde_json::Value {
    let path = format!("{}/tests/data/{name}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    serde_json::from_str(&text).unwrap()
}

/// A free-floating cube of side `2·half` and mass `mass` with a box collision shape.
pub fn cube_model(half: f64, mass: f64) -> hafo_dynamics::Model {
    let mut b = ModelBuilder::new("cube");
    let body = b
        .add_joint(
            BodyId(0),
            "root",
            JointKind::FreeFlyer,
            SE3::identity(),
            JointLimits::unlimited(),
            JointDynamics::default(),
            "cube",
            Inertia::solid_box(mass, Vector3::repeat(2.0 * half)),
        )
        .unwrap();
    b.add_collision(
        "cube_geom",
        FrameOrBody::Body(body),
        SE3::identity(),
        Geometry::Box {
            half_extents: Vector3::repeat(half),
        },
    )
    .unwrap();
    b.build().unwrap()
}

/// A simulation of `model` in `env` with settings `config` and shape friction `mu`.
pub fn sim_of(
    model: hafo_dynamics::Model,
    env: Environment,
    config: SimConfig,
    mu: f64,
) -> (Arc<SimModel>, SimData) {
    let sm = Arc::new(SimModel::new(model, env, config, mu).unwrap());
    let sd = SimData::new(&sm);
    (sm, sd)
}

/// The built-in G1 set up as in the MuJoCo comparison: free flyer, pelvis at z 0.8 m in the default pose,
/// at rest, comparison gains with kp × `scale` and kd × √`scale`, no armature, foot spheres plus our
/// primitive shapes, flat ground with μ = 1.
pub fn g1_sim(scale: f64, config: SimConfig) -> (Arc<SimModel>, SimData, hafo_robots::RobotSpec) {
    let spec = hafo_robots::g1_29dof();
    let mut model = spec.model.clone();
    for j in &spec.joints {
        model.set_armature(j.id, 0.0).unwrap();
    }
    let mut sm = SimModel::new(model, Environment::flat_ground(1.0), config, 1.0).unwrap();
    for s in hafo_dynamics::sim::shapes::g1_extra_shapes(&sm.model, 1.0) {
        sm = sm.with_shape(s).unwrap();
    }
    for j in &spec.joints {
        let g = j.comparison_gains;
        sm.set_gains(&j.name, g.kp * scale, g.kd * scale.sqrt())
            .unwrap();
        sm.set_default_target(&j.name, j.default_position).unwrap();
    }
    let sm = Arc::new(sm);
    let mut sd = SimData::new(&sm);
    sd.q[2] = 0.8;
    for j in &spec.joints {
        sd.q[j.idx_q] = j.default_position;
    }
    (sm, sd, spec)
}

/// Default settings with time step `dt` and friction cone `cone`.
pub fn config_with(dt: f64, cone: ConeKind) -> SimConfig {
    SimConfig {
        dt,
        contact: ContactParams {
            cone,
            ..ContactParams::default()
        },
        ..SimConfig::default()
    }
}
