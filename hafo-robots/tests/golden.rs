//! Golden tests: our dynamics on the G1 (free flyer, fixed base) and the H1-2 against Pinocchio's reference
//! outputs, within 1e-9 mixed error, through the built-in descriptions (always) and through the URDFs (when
//! `../shared/robots` is present).

mod common;

use hafo_dynamics::Model;
use hafo_robots::reference::{compare, Reference};
use hafo_robots::{load_urdf_file, LoadOptions};

const TOLERANCE: f64 = 1e-9;

/// Compares and asserts every quantity, printing the report.
fn check(model: &Model, file: &str, what: &str) {
    let reference = Reference::from_file(common::data(file)).unwrap();
    let report = compare(model, &reference).unwrap();
    println!("{what} vs {file}:\n{report}");
    let expected = [
        "rnea",
        "nle",
        "M",
        "aba",
        "com",
        "total_mass",
        "kinetic_energy",
        "potential_energy",
        "q_next",
        "frame_translation",
        "frame_rotation",
        "jacobian",
        "position_limits",
    ];
    for name in expected {
        let q = report.quantity(name).unwrap();
        assert!(q.entries > 0, "{what}: {name} compared nothing");
        assert!(
            q.max_mixed_error <= TOLERANCE,
            "{what} vs {file}: {name} mixed error {} at {}",
            q.max_mixed_error,
            q.worst
        );
    }
    assert!(report.within(TOLERANCE));
}

#[test]
fn g1_builtin_free_flyer_matches_pinocchio() {
    check(
        &hafo_robots::g1_29dof().model,
        "g1_pinocchio.json",
        "built-in G1",
    );
}

#[test]
fn g1_builtin_fixed_base_matches_pinocchio() {
    let g1 = hafo_robots::g1_29dof_with(&LoadOptions::fixed_base()).unwrap();
    check(
        &g1.model,
        "g1_fixed_pinocchio.json",
        "built-in G1 fixed base",
    );
}

#[test]
fn h1_2_builtin_matches_pinocchio_by_joint_name() {
    check(
        &hafo_robots::h1_2().model,
        "h1_2_pinocchio.json",
        "built-in H1-2",
    );
}

#[test]
fn g1_urdf_free_flyer_matches_pinocchio() {
    let Some(path) = common::shared_urdf(common::G1_URDF) else {
        return;
    };
    let model = load_urdf_file(path, &LoadOptions::free_flyer()).unwrap();
    check(&model, "g1_pinocchio.json", "G1 URDF");
}

#[test]
fn g1_urdf_fixed_base_matches_pinocchio() {
    let Some(path) = common::shared_urdf(common::G1_URDF) else {
        return;
    };
    let model = load_urdf_file(path, &LoadOptions::fixed_base()).unwrap();
    check(&model, "g1_fixed_pinocchio.json", "G1 URDF fixed base");
}

#[test]
fn h1_2_urdf_matches_pinocchio_by_joint_name() {
    let Some(path) = common::shared_urdf(common::H1_2_URDF) else {
        return;
    };
    let model = load_urdf_file(path, &LoadOptions::free_flyer()).unwrap();
    check(&model, "h1_2_pinocchio.json", "H1-2 URDF");
}

#[test]
fn h1_2_joint_order_differs_from_pinocchio_and_is_mapped() {
    // Our order is the URDF document order; Pinocchio's puts each hand after its arm.
    let h1 = hafo_robots::h1_2();
    let reference = Reference::from_file(common::data("h1_2_pinocchio.json")).unwrap();
    let ours: Vec<&str> = h1.model.joint_names().collect();
    assert_ne!(
        ours,
        reference
            .joint_names
            .iter()
            .map(String::as_str)
            .collect::<Vec<_>>()
    );
    let map = hafo_robots::reference::IndexMap::new(&h1.model, &reference).unwrap();
    let mut sorted = map.v.clone();
    sorted.sort_unstable();
    assert_eq!(
        sorted,
        (0..h1.model.nv).collect::<Vec<_>>(),
        "the v map is a permutation"
    );
    assert_ne!(map.v, sorted, "and not the identity");
}

#[test]
fn a_wrong_model_is_caught() {
    // The G1 fixed-base model against the free-flyer file: sizes differ, a clear error.
    let fixed = hafo_robots::g1_29dof_with(&LoadOptions::fixed_base()).unwrap();
    let reference = Reference::from_file(common::data("g1_pinocchio.json")).unwrap();
    let e = compare(&fixed.model, &reference).unwrap_err();
    assert!(e.to_string().contains("nq"), "{e}");
    // A perturbed model gives errors far above the tolerance.
    let mut g1 = hafo_robots::g1_29dof();
    let knee = g1.model.body_id("left_knee_link").unwrap();
    let mut inertia = *g1.model.body_inertia(knee).unwrap();
    inertia.mass *= 1.01;
    g1.model.set_body_inertia(knee, inertia).unwrap();
    let report = compare(&g1.model, &reference).unwrap();
    assert!(report.quantity("M").unwrap().max_mixed_error > 1e-4);
    assert!(!report.within(TOLERANCE));
}
