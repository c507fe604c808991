//! Reusable proptest strategies: random kinematic chains and trees (fixed or free-flyer root, random
//! axes, revolute/continuous/prismatic joints, fixed links and frames), and seeded random states.
#![allow(dead_code)]

use hafo_dynamics::*;
use nalgebra::{DVector, Matrix3, Rotation3, Vector3};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// One moving joint of a random model.
#[derive(Clone, Debug)]
pub struct JointSpec {
    /// Which earlier body is the parent (ignored for chains).
    pub parent: prop::sample::Index,
    /// 0..3 revolute about x, y, z; 3 revolute about a random axis; 4 continuous; 5 prismatic.
    pub kind: u8,
    pub axis: [f64; 3],
    pub rpy: [f64; 3],
    pub xyz: [f64; 3],
    pub mass: f64,
    pub com: [f64; 3],
    pub moments: [f64; 3],
    pub inertia_rpy: [f64; 3],
    pub armature: f64,
    /// A fixed link (mass, offset) merged into this body, with an operational frame on it.
    pub fixed_child: Option<(f64, [f64; 3])>,
}

/// A random model description.
#[derive(Clone, Debug)]
pub struct ModelSpec {
    pub free_flyer: bool,
    pub chain: bool,
    pub joints: Vec<JointSpec>,
}

fn arr3(lo: f64, hi: f64) -> impl Strategy<Value = [f64; 3]> {
    [lo..hi, lo..hi, lo..hi]
}

/// A random joint.
pub fn arb_joint() -> impl Strategy<Value = JointSpec> {
    (
        any::<prop::sample::Index>(),
        0u8..6,
        arr3(-1.0, 1.0),
        arr3(-3.1, 3.1),
        arr3(-0.4, 0.4),
        0.2f64..3.0,
        arr3(-0.2, 0.2),
        arr3(0.01, 0.3),
        arr3(-3.1, 3.1),
        prop_oneof![Just(0.0), 0.0f64..0.05],
        proptest::option::of((0.1f64..1.0, arr3(-0.3, 0.3))),
    )
        .prop_map(
            |(
                parent,
                kind,
                axis,
                rpy,
                xyz,
                mass,
                com,
                moments,
                inertia_rpy,
                armature,
                fixed_child,
            )| JointSpec {
                parent,
                kind,
                axis,
                rpy,
                xyz,
                mass,
                com,
                moments,
                inertia_rpy,
                armature,
                fixed_child,
            },
        )
}

/// A random model with `n` moving joints below the root (chains or trees, optional free flyer).
pub fn arb_model(
    n: std::ops::RangeInclusive<usize>,
    free_flyer: bool,
    chain: bool,
) -> impl Strategy<Value = ModelSpec> {
    prop::collection::vec(arb_joint(), n).prop_map(move |joints| ModelSpec {
        free_flyer,
        chain,
        joints,
    })
}

/// Any model: chain or tree, fixed or free-flyer root, 1..=8 joints.
pub fn arb_any_model() -> impl Strategy<Value = ModelSpec> {
    (
        any::<bool>(),
        any::<bool>(),
        prop::collection::vec(arb_joint(), 1..=8),
    )
        .prop_map(|(free_flyer, chain, joints)| ModelSpec {
            free_flyer,
            chain,
            joints,
        })
}

fn inertia(mass: f64, com: [f64; 3], moments: [f64; 3], rpy: [f64; 3]) -> Inertia {
    let r = Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]).into_inner();
    let i = r * Matrix3::from_diagonal(&Vector3::from(moments)) * r.transpose();
    Inertia::new(mass, Vector3::from(com), (i + i.transpose()) * 0.5)
}

impl ModelSpec {
    /// Builds the model (always valid by construction).
    pub fn build(&self) -> Model {
        let mut b = ModelBuilder::new("random");
        let mut bodies = vec![BodyId(0)];
        if self.free_flyer {
            let base = b
                .add_joint(
                    BodyId(0),
                    "root_joint",
                    JointKind::FreeFlyer,
                    SE3::identity(),
                    JointLimits::unlimited(),
                    JointDynamics::default(),
                    "base",
                    inertia(4.0, [0.05, -0.02, 0.1], [0.2, 0.3, 0.25], [0.3, 0.1, -0.4]),
                )
                .unwrap();
            bodies = vec![base];
        }
        for (k, js) in self.joints.iter().enumerate() {
            let parent = if self.chain {
                *bodies.last().unwrap()
            } else {
                bodies[js.parent.index(bodies.len())]
            };
            let mut axis = Vector3::from(js.axis);
            if axis.norm() < 0.1 {
                axis += Vector3::new(0.3, -0.2, 0.5);
            }
            let kind = match js.kind {
                0 => JointKind::Revolute { axis: Vector3::x() },
                1 => JointKind::Revolute { axis: Vector3::y() },
                2 => JointKind::Revolute { axis: Vector3::z() },
                3 => JointKind::Revolute { axis },
                4 => JointKind::Continuous { axis },
                _ => JointKind::Prismatic { axis },
            };
            let limits = JointLimits::new(-2.0, 2.0, 20.0, 100.0);
            let body = b
                .add_joint(
                    parent,
                    &format!("j{k}"),
                    kind,
                    SE3::from_rpy_xyz(js.rpy, js.xyz),
                    limits,
                    JointDynamics::new(0.0, 0.0, js.armature),
                    &format!("b{k}"),
                    inertia(js.mass, js.com, js.moments, js.inertia_rpy),
                )
                .unwrap();
            if let Some((m, off)) = js.fixed_child {
                let f = b
                    .add_fixed_link(
                        body,
                        &format!("fj{k}"),
                        SE3::from_rpy_xyz([0.2, -0.1, 0.3], off),
                        &format!("fb{k}"),
                        inertia(m, [0.01, 0.0, -0.02], [0.01, 0.02, 0.015], [0.0, 0.5, 0.0]),
                    )
                    .unwrap();
                b.add_frame(
                    &format!("op{k}"),
                    f,
                    SE3::from_rpy_xyz([0.0, 0.4, 0.0], [0.0, 0.05, 0.1]),
                )
                .unwrap();
            }
            bodies.push(body);
        }
        b.build().unwrap()
    }
}

/// A seeded random state: q within limits, v, a ~ U(-1, 1), tau ~ U(-5, 5).
pub struct State {
    pub q: DVector<f64>,
    pub v: DVector<f64>,
    pub a: DVector<f64>,
    pub tau: DVector<f64>,
}

pub fn random_state(model: &Model, seed: u64) -> State {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut q = DVector::zeros(model.nq);
    random_configuration(model, &mut rng, q.as_mut_slice()).unwrap();
    let mut r = |s: f64| DVector::from_fn(model.nv, |_, _| s * (2.0 * rng.random::<f64>() - 1.0));
    let v = r(1.0);
    let a = r(1.0);
    let tau = r(5.0);
    State { q, v, a, tau }
}

/// max |a - b| / (1 + |b|) over entries.
pub fn mixed_err(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs() / (1.0 + y.abs()))
        .fold(0.0, f64::max)
}
