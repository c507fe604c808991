//! Error paths of the step: non-finite inputs and degenerate states name the environment, the body and
//! the quantity, leave the state as it was, and batches report the failing environment.

mod sim_support;

use std::sync::Arc;

use hafo_dynamics::sim::{step, Batch, SimConfig, StepError};
use hafo_dynamics::BodyId;
use nalgebra::Vector3;
use sim_support::g1_sim;

/// A change that makes one input non-finite.
type Spoil<'a> = dyn Fn(&mut hafo_dynamics::sim::SimData) + 'a;

#[test]
fn non_finite_inputs_name_body_and_quantity() {
    let (sm, sd0, spec) = g1_sim(10.0, SimConfig::default());
    let knee = spec
        .joints
        .iter()
        .find(|j| j.name == "left_knee_joint")
        .unwrap();
    let knee_body = sm.model.bodies()[knee.id.0].name.clone();
    let iv = sm.model.idx_v(knee.id);
    let a = sm.actuator_index("left_knee_joint").unwrap();
    let cases: [(&str, Box<Spoil<'_>>, usize); 4] = [
        ("v", Box::new(move |sd| sd.v[iv] = f64::NAN), iv),
        ("q", Box::new(|sd| sd.q[0] = f64::INFINITY), 0),
        ("pd command", Box::new(move |sd| sd.pd.kp[a] = f64::NAN), a),
        (
            "external wrench",
            Box::new(move |sd| {
                sd.set_external_wrench(
                    BodyId(knee.id.0),
                    Vector3::new(f64::NAN, 0.0, 0.0),
                    Vector3::zeros(),
                    Vector3::zeros(),
                )
                .unwrap()
            }),
            knee.id.0,
        ),
    ];
    for (what, spoil, index) in &cases {
        let mut sd = sd0.clone();
        spoil(&mut sd);
        let (q, v) = (sd.q.clone(), sd.v.clone());
        let err = step(&sm, &mut sd).unwrap_err();
        match &err {
            StepError::NonFinite {
                env,
                body,
                quantity,
                index: i,
                ..
            } => {
                assert_eq!(*env, 0);
                assert_eq!(quantity, what);
                assert_eq!(i, index, "{err}");
                let expected = if *what == "q" {
                    "pelvis"
                } else {
                    knee_body.as_str()
                };
                assert_eq!(body, expected, "{err}");
            }
            other => panic!("{what}: unexpected {other}"),
        }
        // Rejected before anything changed.
        assert!(q
            .iter()
            .zip(sd.q.iter())
            .all(|(a, b)| a == b || (a.is_nan() && b.is_nan())));
        assert!(v
            .iter()
            .zip(sd.v.iter())
            .all(|(a, b)| a == b || (a.is_nan() && b.is_nan())));
        eprintln!("{err}");
    }
}

#[test]
fn degenerate_quaternion_is_an_error_naming_the_base() {
    let (sm, mut sd, _) = g1_sim(10.0, SimConfig::default());
    sd.q[3] = 0.0;
    sd.q[4] = 0.0;
    sd.q[5] = 0.0;
    sd.q[6] = 0.0;
    let err = step(&sm, &mut sd).unwrap_err();
    eprintln!("{err}");
    match err {
        StepError::Degenerate {
            env, body, value, ..
        } => {
            assert_eq!(env, 0);
            assert_eq!(body, "pelvis");
            assert_eq!(value, 0.0);
        }
        other => panic!("unexpected {other}"),
    }
}

#[test]
fn batch_reports_the_failing_environment() {
    let (sm, sd, _) = g1_sim(10.0, SimConfig::default());
    let mut batch = Batch::new(Arc::clone(&sm), 3, 2).unwrap();
    for env in &mut batch.envs {
        env.q.copy_from(&sd.q);
    }
    batch.envs[2].v[7] = f64::NAN;
    assert_eq!(batch.step(), 1);
    assert!(batch.errors[0].is_none() && batch.errors[1].is_none());
    match &batch.errors[2] {
        Some(StepError::NonFinite { env, quantity, .. }) => {
            assert_eq!(*env, 2);
            assert_eq!(*quantity, "v");
        }
        other => panic!("unexpected {other:?}"),
    }
}
