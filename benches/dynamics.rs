//! Rigid-body algorithm benchmarks on the Unitree G1 29-DoF with a free-flyer root (nq 36, nv 35), on
//! seeded random states (the Pinocchio anchors in `docs/benchmarks.md` use the same robot).
//!
//! `cargo bench --bench dynamics -- --warm-up-time 1 --measurement-time 3`

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use hafo_dynamics::*;
use nalgebra::DVector;

/// SplitMix64: a tiny seeded generator, so the bench needs no extra dependency.
struct SplitMix(u64);

impl SplitMix {
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

struct States {
    q: Vec<DVector<f64>>,
    v: Vec<DVector<f64>>,
    a: Vec<DVector<f64>>,
    tau: Vec<DVector<f64>>,
}

/// 64 seeded random states: base position in [-1, 1]³, random unit quaternion, joints uniform within
/// their limits, v, a ~ U(-1, 1), tau ~ U(-5, 5).
fn states(model: &Model) -> States {
    let mut rng = SplitMix(7);
    let mut s = States {
        q: vec![],
        v: vec![],
        a: vec![],
        tau: vec![],
    };
    let (lo, hi) = (model.lower_position_limit(), model.upper_position_limit());
    for _ in 0..64 {
        let mut q = DVector::from_fn(model.nq, |i, _| {
            let (a, b) = if lo[i].is_finite() && hi[i].is_finite() {
                (lo[i], hi[i])
            } else {
                (-1.0, 1.0)
            };
            a + (b - a) * rng.uniform()
        });
        normalize(model, q.as_mut_slice()).expect("non-zero quaternion");
        s.q.push(q);
        let mut r =
            |scale: f64| DVector::from_fn(model.nv, |_, _| scale * (2.0 * rng.uniform() - 1.0));
        s.v.push(r(1.0));
        s.a.push(r(1.0));
        s.tau.push(r(5.0));
    }
    s
}

fn bench(c: &mut Criterion) {
    let model = hafo_robots::g1_29dof().model;
    let mut data = Data::new(&model);
    let s = states(&model);
    let frame = model
        .frame_id("left_wrist_yaw_link")
        .expect("G1 has left_wrist_yaw_link");
    let n = s.q.len();
    let mut k = 0usize;
    let mut next = || {
        k = (k + 1) % n;
        k
    };
    let mut g = c.benchmark_group("g1");
    g.bench_function("forward_kinematics", |b| {
        b.iter(|| {
            let i = next();
            forward_kinematics(&model, &mut data, black_box(s.q[i].as_slice())).unwrap()
        })
    });
    g.bench_function("forward_kinematics_q_v_a", |b| {
        b.iter(|| {
            let i = next();
            forward_kinematics_with_acceleration(
                &model,
                &mut data,
                s.q[i].as_slice(),
                s.v[i].as_slice(),
                s.a[i].as_slice(),
            )
            .unwrap()
        })
    });
    g.bench_function("frames_forward_kinematics", |b| {
        b.iter(|| {
            let i = next();
            frames_forward_kinematics(&model, &mut data, s.q[i].as_slice()).unwrap()
        })
    });
    g.bench_function("rnea", |b| {
        b.iter(|| {
            let i = next();
            rnea(
                &model,
                &mut data,
                s.q[i].as_slice(),
                s.v[i].as_slice(),
                s.a[i].as_slice(),
            )
            .unwrap()
        })
    });
    g.bench_function("nonlinear_effects", |b| {
        b.iter(|| {
            let i = next();
            nonlinear_effects(&model, &mut data, s.q[i].as_slice(), s.v[i].as_slice()).unwrap()
        })
    });
    g.bench_function("crba", |b| {
        b.iter(|| {
            let i = next();
            crba(&model, &mut data, s.q[i].as_slice()).unwrap()
        })
    });
    g.bench_function("aba", |b| {
        b.iter(|| {
            let i = next();
            aba(
                &model,
                &mut data,
                s.q[i].as_slice(),
                s.v[i].as_slice(),
                s.tau[i].as_slice(),
            )
            .unwrap()
        })
    });
    g.bench_function("frame_jacobian", |b| {
        b.iter(|| {
            let i = next();
            frame_jacobian(
                &model,
                &mut data,
                s.q[i].as_slice(),
                frame,
                ReferenceFrame::LocalWorldAligned,
            )
            .unwrap()
        })
    });
    g.bench_function("center_of_mass", |b| {
        b.iter(|| {
            let i = next();
            center_of_mass(&model, &mut data, s.q[i].as_slice()).unwrap()
        })
    });
    // M⁻¹: factorise the mass matrix of the state, then solve / invert with the factor.
    crba(&model, &mut data, s.q[0].as_slice()).unwrap();
    g.bench_function("ltdl_factor", |b| {
        b.iter(|| ltdl_factor(&model, &mut data).unwrap())
    });
    g.bench_function("ltdl_solve", |b| {
        b.iter(|| {
            let i = next();
            ltdl_solve(&model, &mut data, s.tau[i].as_slice()).unwrap()
        })
    });
    g.bench_function("crba_factor_inverse", |b| {
        b.iter(|| {
            let i = next();
            crba(&model, &mut data, s.q[i].as_slice()).unwrap();
            ltdl_factor(&model, &mut data).unwrap();
            mass_matrix_inverse(&model, &mut data).unwrap()
        })
    });
    g.bench_function("minverse", |b| {
        b.iter(|| {
            let i = next();
            mass_matrix_inverse_from_q(&model, &mut data, black_box(s.q[i].as_slice())).unwrap()
        })
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
