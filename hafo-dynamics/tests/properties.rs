//! Property tests on random chains and trees (fixed and free-flyer roots): algorithms checked against
//! each other and against finite differences.

mod common;

use common::*;
use hafo_dynamics::*;
use nalgebra::{DMatrix, DVector, Vector3};
use proptest::prelude::*;

fn config() -> ProptestConfig {
    ProptestConfig {
        cases: 48,
        ..ProptestConfig::default()
    }
}

/// Total energy T + V with the armature's rotor energy (so that it matches ½ vᵀ M v).
fn energy(model: &Model, data: &mut Data, q: &[f64], v: &[f64]) -> f64 {
    let t = kinetic_energy(model, data, q, v).unwrap();
    let rotor: f64 = model
        .armature()
        .iter()
        .zip(v)
        .map(|(a, x)| 0.5 * a * x * x)
        .sum();
    t + rotor + potential_energy(model, data, q).unwrap()
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn aba_inverts_rnea(spec in arb_any_model(), seed in any::<u64>()) {
        let model = spec.build();
        let mut data = Data::new(&model);
        let s = random_state(&model, seed);
        rnea(&model, &mut data, s.q.as_slice(), s.v.as_slice(), s.a.as_slice()).unwrap();
        let tau = data.tau.clone();
        aba(&model, &mut data, s.q.as_slice(), s.v.as_slice(), tau.as_slice()).unwrap();
        prop_assert!(mixed_err(data.ddq.as_slice(), s.a.as_slice()) < 1e-9, "ddq {} a {}", data.ddq, s.a);
        // And the other way round, from a random torque.
        aba(&model, &mut data, s.q.as_slice(), s.v.as_slice(), s.tau.as_slice()).unwrap();
        let ddq = data.ddq.clone();
        rnea(&model, &mut data, s.q.as_slice(), s.v.as_slice(), ddq.as_slice()).unwrap();
        prop_assert!(mixed_err(data.tau.as_slice(), s.tau.as_slice()) < 1e-9);
    }

    #[test]
    fn mass_matrix_is_spd_and_equals_rnea_columns(spec in arb_any_model(), seed in any::<u64>()) {
        let model = spec.build();
        let mut data = Data::new(&model);
        let s = random_state(&model, seed);
        let (q, nv) = (s.q.as_slice(), model.nv);
        crba(&model, &mut data, q).unwrap();
        let m = data.mass_matrix.clone();
        prop_assert!((&m - m.transpose()).amax() < 1e-12);
        let eig = m.clone().symmetric_eigenvalues();
        prop_assert!(eig.min() > 0.0, "eigenvalues {}", eig);
        let zero = vec![0.0; nv];
        generalized_gravity(&model, &mut data, q).unwrap();
        let g = data.gravity_torque.clone();
        rnea(&model, &mut data, q, &zero, &zero).unwrap();
        prop_assert!(mixed_err(data.tau.as_slice(), g.as_slice()) < 1e-12);
        for i in 0..nv {
            let mut e = vec![0.0; nv];
            e[i] = 1.0;
            rnea(&model, &mut data, q, &zero, &e).unwrap();
            let col = &data.tau - &g;
            prop_assert!(mixed_err(col.as_slice(), m.column(i).as_slice()) < 1e-10, "column {}", i);
        }
        // The tree-sparse factor solves M x = b and gives M⁻¹.
        ltdl_factor(&model, &mut data).unwrap();
        ltdl_solve(&model, &mut data, s.tau.as_slice()).unwrap();
        let x = data.solve_buffer.clone();
        prop_assert!(mixed_err((&m * &x).as_slice(), s.tau.as_slice()) < 1e-9);
        mass_matrix_inverse(&model, &mut data).unwrap();
        let id = &m * &data.mass_matrix_inverse;
        prop_assert!((id - DMatrix::identity(nv, nv)).amax() < 1e-8);
        // M⁻¹ straight from q (articulated bodies on unit torques) is the dense inverse of M.
        let dense = m.clone().cholesky().unwrap().inverse();
        mass_matrix_inverse_from_q(&model, &mut data, q).unwrap();
        let inv = data.mass_matrix_inverse.clone();
        let err = (&inv - &dense).amax() / dense.amax();
        prop_assert!(err < 1e-9, "relative error {:e}", err);
        prop_assert!((&inv - inv.transpose()).amax() <= 1e-14 * dense.amax());
        let id = (&m * &inv - DMatrix::identity(nv, nv)).amax();
        prop_assert!(id < 1e-8, "M · M⁻¹ - I = {:e}", id);
    }

    #[test]
    fn kinetic_energy_is_half_vmv(spec in arb_any_model(), seed in any::<u64>()) {
        let model = spec.build();
        let mut data = Data::new(&model);
        let s = random_state(&model, seed);
        crba(&model, &mut data, s.q.as_slice()).unwrap();
        let arm = DVector::from_fn(model.nv, |i, _| model.armature()[i] * s.v[i] * s.v[i] * 0.5);
        let half_vmv = 0.5 * s.v.dot(&(&data.mass_matrix * &s.v)) - arm.sum();
        let t = kinetic_energy(&model, &mut data, s.q.as_slice(), s.v.as_slice()).unwrap();
        prop_assert!((t - half_vmv).abs() < 1e-10 * (1.0 + t.abs()), "T {} vs {}", t, half_vmv);
    }

    #[test]
    fn nle_is_rnea_without_acceleration(spec in arb_any_model(), seed in any::<u64>()) {
        let model = spec.build();
        let mut data = Data::new(&model);
        let s = random_state(&model, seed);
        let zero = vec![0.0; model.nv];
        rnea(&model, &mut data, s.q.as_slice(), s.v.as_slice(), &zero).unwrap();
        let tau = data.tau.clone();
        nonlinear_effects(&model, &mut data, s.q.as_slice(), s.v.as_slice()).unwrap();
        prop_assert!(mixed_err(data.nle.as_slice(), tau.as_slice()) < 1e-13);
    }

    #[test]
    fn power_balance(spec in arb_any_model(), seed in any::<u64>()) {
        // d/dt (T + V) = τ·v along the forward-dynamics flow (no damping), by central differences.
        let model = spec.build();
        let mut data = Data::new(&model);
        let s = random_state(&model, seed);
        aba(&model, &mut data, s.q.as_slice(), s.v.as_slice(), s.tau.as_slice()).unwrap();
        let ddq = data.ddq.clone();
        let h = 1e-5;
        let mut qp = DVector::zeros(model.nq);
        let mut qm = DVector::zeros(model.nq);
        integrate(&model, s.q.as_slice(), (&s.v * h).as_slice(), qp.as_mut_slice()).unwrap();
        integrate(&model, s.q.as_slice(), (&s.v * -h).as_slice(), qm.as_mut_slice()).unwrap();
        let vp = &s.v + &ddq * h;
        let vm = &s.v - &ddq * h;
        let de = (energy(&model, &mut data, qp.as_slice(), vp.as_slice())
            - energy(&model, &mut data, qm.as_slice(), vm.as_slice())) / (2.0 * h);
        let power = s.tau.dot(&s.v);
        let scale = 1.0 + power.abs() + ddq.amax();
        prop_assert!((de - power).abs() < 1e-5 * scale, "dE/dt {} power {}", de, power);
    }

    #[test]
    fn jacobians_are_finite_differences_of_kinematics(spec in arb_any_model(), seed in any::<u64>()) {
        let model = spec.build();
        let mut data = Data::new(&model);
        let s = random_state(&model, seed);
        let q = s.q.as_slice();
        let h = 1e-6;
        let mut qp = DVector::zeros(model.nq);
        let mut qm = DVector::zeros(model.nq);
        integrate(&model, q, (&s.v * h).as_slice(), qp.as_mut_slice()).unwrap();
        integrate(&model, q, (&s.v * -h).as_slice(), qm.as_mut_slice()).unwrap();
        frames_forward_kinematics(&model, &mut data, qp.as_slice()).unwrap();
        let plus = data.world_from_frame.clone();
        frames_forward_kinematics(&model, &mut data, qm.as_slice()).unwrap();
        let minus = data.world_from_frame.clone();
        frames_forward_kinematics(&model, &mut data, q).unwrap();
        let here = data.world_from_frame.clone();
        forward_kinematics_with_velocity(&model, &mut data, q, s.v.as_slice()).unwrap();
        let mut data2 = Data::new(&model);
        compute_joint_jacobians(&model, &mut data2, q).unwrap();
        for f in 1..model.nframes() {
            let fid = FrameId(f);
            // Finite-difference velocity of the frame origin and angular velocity, world axes.
            let dp = (plus[f].translation - minus[f].translation) / (2.0 * h);
            let dw = hafo_dynamics::spatial::log3(&(plus[f].rotation * minus[f].rotation.transpose())) / (2.0 * h);
            frame_jacobian(&model, &mut data, q, fid, ReferenceFrame::LocalWorldAligned).unwrap();
            let jv = &data.frame_jacobian * &s.v;
            let tol = 1e-5 * (1.0 + s.v.amax());
            prop_assert!((Vector3::new(jv[0], jv[1], jv[2]) - dp).amax() < tol, "frame {} linear", f);
            prop_assert!((Vector3::new(jv[3], jv[4], jv[5]) - dw).amax() < tol, "frame {} angular", f);
            // The support-only Jacobian equals the one from all joint Jacobians, in every convention.
            for rf in [ReferenceFrame::Local, ReferenceFrame::World, ReferenceFrame::LocalWorldAligned] {
                frame_jacobian(&model, &mut data, q, fid, rf).unwrap();
                let a = data.frame_jacobian.clone();
                get_frame_jacobian(&model, &mut data2, fid, rf).unwrap();
                prop_assert!((&a - &data2.frame_jacobian).amax() < 1e-12);
                // J v = the frame velocity from forward kinematics.
                let vel = frame_velocity(&model, &data, fid, rf).unwrap();
                prop_assert!(((&a * &s.v) - vel.to_vector()).amax() < 1e-10 * (1.0 + s.v.amax()));
            }
            prop_assert!((here[f].translation - data.world_from_frame[f].translation).amax() < 1e-14);
        }
        // Centre-of-mass Jacobian.
        center_of_mass(&model, &mut data, qp.as_slice()).unwrap();
        let cp = data.com;
        center_of_mass(&model, &mut data, qm.as_slice()).unwrap();
        let cm = data.com;
        jacobian_center_of_mass(&model, &mut data, q).unwrap();
        let jc = &data.com_jacobian * &s.v;
        prop_assert!((Vector3::new(jc[0], jc[1], jc[2]) - (cp - cm) / (2.0 * h)).amax() < 1e-5 * (1.0 + s.v.amax()));
    }

    #[test]
    fn accelerations_are_derivatives_of_velocities(spec in arb_any_model(), seed in any::<u64>()) {
        // The classical acceleration of a body point = d/dt of its world velocity along (q ⊕ t v, v + t a).
        let model = spec.build();
        let mut data = Data::new(&model);
        let s = random_state(&model, seed);
        let h = 1e-6;
        let point = Vector3::new(0.1, -0.2, 0.05);
        let mut qp = DVector::zeros(model.nq);
        let mut qm = DVector::zeros(model.nq);
        integrate(&model, s.q.as_slice(), (&s.v * h).as_slice(), qp.as_mut_slice()).unwrap();
        integrate(&model, s.q.as_slice(), (&s.v * -h).as_slice(), qm.as_mut_slice()).unwrap();
        let (vp, vm) = (&s.v + &s.a * h, &s.v - &s.a * h);
        let nb = model.njoints();
        forward_kinematics_with_velocity(&model, &mut data, qp.as_slice(), vp.as_slice()).unwrap();
        let up: Vec<_> = (1..nb).map(|b| body_point_velocity(&data, BodyId(b), &point).unwrap()).collect();
        forward_kinematics_with_velocity(&model, &mut data, qm.as_slice(), vm.as_slice()).unwrap();
        let um: Vec<_> = (1..nb).map(|b| body_point_velocity(&data, BodyId(b), &point).unwrap()).collect();
        forward_kinematics_with_acceleration(&model, &mut data, s.q.as_slice(), s.v.as_slice(), s.a.as_slice()).unwrap();
        for b in 1..nb {
            let acc = body_point_acceleration(&data, BodyId(b), &point).unwrap();
            let fd = (up[b - 1] - um[b - 1]) / (2.0 * h);
            prop_assert!((acc - fd).amax() < 1e-5 * (1.0 + s.v.amax().powi(2)), "body {} {} vs {}", b, acc, fd);
        }
    }

    #[test]
    fn integrate_difference_round_trip(spec in arb_any_model(), seed in any::<u64>()) {
        let model = spec.build();
        let s = random_state(&model, seed);
        let mut q1 = DVector::zeros(model.nq);
        integrate(&model, s.q.as_slice(), s.v.as_slice(), q1.as_mut_slice()).unwrap();
        let mut d = DVector::zeros(model.nv);
        difference(&model, s.q.as_slice(), q1.as_slice(), d.as_mut_slice()).unwrap();
        // |ω| < π (v entries are in [-1, 1]), so the logarithm recovers v.
        prop_assert!(mixed_err(d.as_slice(), s.v.as_slice()) < 1e-10);
        let mut q0 = DVector::zeros(model.nq);
        neutral_into(&model, q0.as_mut_slice()).unwrap();
        difference(&model, q0.as_slice(), q0.as_slice(), d.as_mut_slice()).unwrap();
        prop_assert!(d.amax() == 0.0);
    }
}

fn arb_se3() -> impl Strategy<Value = SE3> {
    (
        [-3.1f64..3.1, -1.5f64..1.5, -3.1f64..3.1],
        [-2.0f64..2.0, -2.0f64..2.0, -2.0f64..2.0],
    )
        .prop_map(|(rpy, xyz)| SE3::from_rpy_xyz(rpy, xyz))
}

fn arb_vec3(s: f64) -> impl Strategy<Value = Vector3<f64>> {
    [-s..s, -s..s, -s..s].prop_map(Vector3::from)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn se3_identities(m in arb_se3(), n in arb_se3(), l in arb_vec3(3.0), w in arb_vec3(3.0), fl in arb_vec3(10.0), fa in arb_vec3(10.0)) {
        let v = Motion::new(l, w);
        let f = Force::new(fl, fa);
        let close = |a: nalgebra::Vector6<f64>, b: nalgebra::Vector6<f64>| (a - b).amax() < 1e-12 * (1.0 + b.amax());
        prop_assert!(close(m.act_inv(&m.act(&v)).to_vector(), v.to_vector()));
        prop_assert!(close(m.act(&m.act_inv(&v)).to_vector(), v.to_vector()));
        prop_assert!(close(m.act_inv_force(&m.act_force(&f)).to_vector(), f.to_vector()));
        // Power invariance ⟨act m, act f⟩ = ⟨m, f⟩ and duality ⟨act m, f⟩ = ⟨m, act_inv f⟩.
        prop_assert!((m.act(&v).dot(&m.act_force(&f)) - v.dot(&f)).abs() < 1e-11 * (1.0 + v.dot(&f).abs()));
        prop_assert!((m.act(&v).dot(&f) - v.dot(&m.act_inv_force(&f))).abs() < 1e-10);
        // Composition acts as successive actions.
        prop_assert!(close(m.compose(&n).act(&v).to_vector(), m.act(&n.act(&v)).to_vector()));
        // Cross products transform covariantly.
        let u = Motion::new(fa * 0.1, fl * 0.1);
        prop_assert!(close(m.act(&v.cross(&u)).to_vector(), m.act(&v).cross(&m.act(&u)).to_vector()));
        prop_assert!(close(m.act_force(&v.cross_force(&f)).to_vector(), m.act(&v).cross_force(&m.act_force(&f)).to_vector()));
        // ⟨v × u, f⟩ = -⟨u, v ×* f⟩.
        prop_assert!((v.cross(&u).dot(&f) + u.dot(&v.cross_force(&f))).abs() < 1e-10);
        // exp ∘ log = id.
        let back = SE3::exp6(&m.log6());
        prop_assert!((back.rotation - m.rotation).amax() < 1e-12 && (back.translation - m.translation).amax() < 1e-12);
    }

    #[test]
    fn log_of_exp_is_identity(l in arb_vec3(3.0), w in arb_vec3(1.8)) {
        // |ω| < π: 1.8·√3 ≈ 3.1 covers up to nearly π.
        prop_assume!(w.norm() < 3.1);
        let v = Motion::new(l, w);
        let back = SE3::exp6(&v).log6();
        prop_assert!((back.to_vector() - v.to_vector()).amax() < 1e-10);
    }
}
