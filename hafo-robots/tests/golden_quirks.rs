//! The Pinocchio comparison on synthetic robots that carry public URDFs' quirks: a fixed-base arm whose URDF
//! root is a `world` link (the case that used to panic), continuous joints (Pinocchio's `(cos θ, sin θ)`),
//! a Gazebo-style quadruped root, a CAD inertia with a negative principal moment; a hand-derived continuous
//! pendulum; and mismatched or malformed references, which are typed errors, never panics.
//!
//! The reference files are made by `tests/data/make_quirk_references.py` (Pinocchio 4.1); each holds the URDF
//! text it was made from (`urdf`), which the tests write to a temporary file and load.

mod common;

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};

use hafo_dynamics::Model;
use hafo_robots::reference::{compare, ComparisonReport, IndexMap, Placement, Reference, Sample};
use hafo_robots::{load_urdf_file_with_report, LoadOptions, LoadReport, RobotError, Tolerated};
use proptest::prelude::*;

const TOLERANCE: f64 = 1e-9;

/// Writes `text` to a new file of the tests' temporary folder (under `target/`; one file per call, since
/// tests running in parallel load the same robots), loads it with the report, and removes it.
fn load_written(
    name: &str,
    text: &str,
    options: &LoadOptions,
) -> Result<(Model, LoadReport), RobotError> {
    static CALLS: AtomicUsize = AtomicUsize::new(0);
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("hafo-robots-golden-quirks");
    std::fs::create_dir_all(&dir).unwrap();
    let n = CALLS.fetch_add(1, Ordering::Relaxed);
    let path = dir.join(format!("{name}-{}-{n}.urdf", std::process::id()));
    std::fs::write(&path, text).unwrap();
    let loaded = load_urdf_file_with_report(&path, options);
    std::fs::remove_file(&path).unwrap();
    loaded
}

/// A quirk reference file, and its URDF text.
fn quirk_reference(file: &str) -> (Reference, String) {
    let text = std::fs::read_to_string(common::data(file)).unwrap();
    let value: serde_json::Value = serde_json::from_str(&text).unwrap();
    let urdf = value["urdf"].as_str().unwrap().to_owned();
    (Reference::from_json(&text).unwrap(), urdf)
}

/// Loads a quirk reference's URDF (written to a file) with the base the file says.
fn load_quirk(file: &str) -> (Model, LoadReport, Reference) {
    let (reference, urdf) = quirk_reference(file);
    let options = if reference.free_flyer {
        LoadOptions::free_flyer()
    } else {
        LoadOptions::fixed_base()
    };
    let (model, report) = load_written(file.trim_end_matches(".json"), &urdf, &options).unwrap();
    (model, report, reference)
}

/// Every quantity compared something and is within `tolerance`.
fn assert_within(report: &ComparisonReport, tolerance: f64, what: &str) {
    println!("{what}:\n{report}");
    for q in &report.quantities {
        assert!(q.entries > 0, "{what}: {} compared nothing", q.name);
        assert!(
            q.max_mixed_error <= tolerance,
            "{what}: {} mixed error {:e} at {}",
            q.name,
            q.max_mixed_error,
            q.worst
        );
    }
}

/// How many report entries of each kind.
fn count(report: &LoadReport, kind: &str) -> usize {
    report.of_kind(kind).count()
}

#[test]
fn arm_on_a_world_link_matches_pinocchio() {
    // Fixed base whose URDF root is `world` (UR-style): this comparison used to panic ("Matrix index out of
    // bounds": the world placeholder was taken for a free flyer). Two continuous joints: nq 8 in the file, 6 here.
    let (model, report, reference) = load_quirk("quirk_arm_on_world_pinocchio.json");
    assert_eq!((reference.nq, reference.nv), (8, 6));
    assert_eq!((model.nq, model.nv), (6, 6));
    let map = IndexMap::new(&model, &reference).unwrap();
    let continuous: Vec<&str> = map.cos_sin.iter().map(|c| c.joint.as_str()).collect();
    assert_eq!(continuous, ["elbow_joint", "tool_spin"]);
    assert_within(
        &compare(&model, &reference).unwrap(),
        TOLERANCE,
        "arm on world",
    );
    // What was tolerated: the file's visual/material/transmission/gazebo/safety elements, a collision mesh
    // without filename, two mirrored meshes and a flat one, a mimic joint; no inertia was touched.
    println!("{report}");
    assert_eq!(count(&report, "mirrored_mesh"), 2);
    assert_eq!(count(&report, "flat_mesh_dropped"), 1);
    assert_eq!(count(&report, "dropped_collision"), 1);
    assert_eq!(count(&report, "mimic_independent"), 1);
    for element in [
        "material",
        "visual",
        "transmission",
        "gazebo",
        "safety_controller",
    ] {
        assert!(
            report.iter().any(|t| matches!(t,
                Tolerated::SkippedElements { element: e, .. } if e == element)),
            "{element}"
        );
    }
    assert!(report.iter().all(|t| !t.kind().contains("inertia")));
}

#[test]
fn gazebo_style_quadruped_matches_pinocchio() {
    // Free flyer on a 1e-6 kg zero-inertia `base` welded to the trunk, continuous wheels, a near-massless
    // (positive-definite) universal-joint cross, a battery <inertial> without <inertia> and a lidar without
    // <mass>, left-over xacro, <ros2_control>, <sensor> in links.
    let (model, report, reference) = load_quirk("quirk_quadruped_pinocchio.json");
    assert_eq!((reference.nq, model.nq), (17, 15));
    assert_within(
        &compare(&model, &reference).unwrap(),
        TOLERANCE,
        "quadruped",
    );
    println!("{report}");
    assert_eq!(count(&report, "incomplete_inertial"), 2);
    assert_eq!(count(&report, "mirrored_mesh"), 1);
    assert!(report.iter().any(|t| matches!(t,
        Tolerated::UnknownElements { element, count: 2, .. } if element == "sensor")));
    assert!(report.iter().any(|t| matches!(t,
        Tolerated::UnknownElements { element, .. } if element.ends_with("}property"))));
    assert!(
        count(&report, "near_massless_regularised") == 0
            && count(&report, "inertia_projected") == 0
    );
}

#[test]
fn cad_inertia_matches_pinocchio_on_the_projected_inertia() {
    // The projected reference is Pinocchio on the URDF with link1's inertia replaced (in numpy) by the
    // projection the docs describe: the model must match it exactly.
    let (model, report, _) = load_quirk("quirk_cad_inertia_pinocchio.json");
    assert_eq!(
        report.iter().map(Tolerated::kind).collect::<Vec<_>>(),
        ["inertia_projected", "singular_inertia_regularised"]
    );
    let (projected, _) = quirk_reference("quirk_cad_inertia_projected_pinocchio.json");
    assert_within(
        &compare(&model, &projected).unwrap(),
        TOLERANCE,
        "CAD inertia vs the projected file",
    );
    // Against Pinocchio on the file as written, the difference is the projection's (3.5e-8 kg m^2): visible,
    // small, and confined to what that inertia reaches.
    let (raw, _) = quirk_reference("quirk_cad_inertia_pinocchio.json");
    let c = compare(&model, &raw).unwrap();
    println!("CAD inertia vs the file as written:\n{c}");
    let m = c.quantity("M").unwrap();
    assert!(m.max_abs_error > 1e-9 && m.max_abs_error <= 3.6e-8, "{m:?}");
    assert!(c.max_mixed_error() <= 1e-5);
    for exact in [
        "com",
        "total_mass",
        "potential_energy",
        "frame_translation",
        "jacobian",
    ] {
        assert!(
            c.quantity(exact).unwrap().max_mixed_error <= TOLERANCE,
            "{exact}"
        );
    }
}

/// A hand-derived continuous pendulum on a `world` root: mass `M`, centre of mass `L` below the axis, `IYY`
/// about it, hinge at height `H` about y. In Pinocchio's layout q = (cos θ, sin θ).
const H: f64 = 1.0;
const L: f64 = 0.5;
const M: f64 = 2.0;
const IYY: f64 = 0.03;
const G: f64 = 9.81;

const PENDULUM: &str = r#"<robot name="pendulum">
  <link name="world"/>
  <joint name="mount" type="fixed"><parent link="world"/><child link="base"/><origin xyz="0 0 1"/></joint>
  <link name="base"/>
  <joint name="hinge" type="continuous"><parent link="base"/><child link="arm"/><axis xyz="0 1 0"/>
    <limit effort="20" velocity="10"/></joint>
  <link name="arm"><inertial><origin xyz="0 0 -0.5"/><mass value="2"/>
    <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.01"/></inertial></link>
</robot>"#;

/// The pendulum's reference sample at angle `t`, rate `v`, acceleration `a`, torque `tau`.
fn pendulum_sample(t: f64, v: f64, a: f64, tau: f64) -> Sample {
    let inertia = IYY + M * L * L;
    let gravity = M * G * L * t.sin();
    let (c, s) = (t.cos(), t.sin());
    let next = t + 0.01 * v;
    Sample {
        q: vec![c, s],
        v: vec![v],
        a: vec![a],
        tau: vec![tau],
        rnea: vec![inertia * a + gravity],
        nle: vec![gravity],
        mass_matrix: vec![vec![inertia]],
        aba: vec![(tau - gravity) / inertia],
        com: [-L * s, 0.0, H - L * c],
        total_mass: M,
        kinetic_energy: 0.5 * inertia * v * v,
        potential_energy: M * G * (H - L * c),
        q_next: vec![next.cos(), next.sin()],
        frame_placements: BTreeMap::from([(
            "arm".to_owned(),
            Placement {
                translation: [0.0, 0.0, H],
                rotation: [[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]],
            },
        )]),
        jacobians: BTreeMap::from([(
            "arm".to_owned(),
            vec![
                vec![0.0],
                vec![0.0],
                vec![0.0],
                vec![0.0],
                vec![1.0],
                vec![0.0],
            ],
        )]),
    }
}

fn pendulum_reference() -> Reference {
    Reference {
        description: "hand-derived continuous pendulum".into(),
        free_flyer: false,
        nq: 2,
        nv: 1,
        joint_names: vec!["hinge".into()],
        joint_idx_q: vec![0],
        joint_idx_v: vec![0],
        lower_position_limit: vec![-1.01, -1.01],
        upper_position_limit: vec![1.01, 1.01],
        total_mass: M,
        gravity: [0.0, 0.0, -G],
        frames: vec!["arm".into()],
        missing_frames: vec![],
        jacobian_frames: vec!["arm".into()],
        samples: vec![
            pendulum_sample(0.3, 0.7, 0.2, 1.0),
            pendulum_sample(2.5, -1.1, 1.5, -3.0),
            pendulum_sample(-1.2, 2.0, -0.4, 0.5),
            pendulum_sample(3.1, 4.0, 0.0, 0.0),
        ],
    }
}

fn pendulum_model() -> Model {
    let (model, report) = load_written("pendulum", PENDULUM, &LoadOptions::fixed_base()).unwrap();
    assert!(report.is_empty(), "{report}");
    model
}

#[test]
fn hand_derived_continuous_pendulum_matches() {
    let model = pendulum_model();
    let reference = pendulum_reference();
    let report = compare(&model, &reference).unwrap();
    // Position limits: the pendulum's only joint is continuous, whose (cos, sin) limits are not compared.
    let limits = report.quantity("position_limits").unwrap();
    assert_eq!(limits.entries, 0);
    for q in report
        .quantities
        .iter()
        .filter(|q| q.name != "position_limits")
    {
        assert!(q.entries > 0, "{}", q.name);
        assert!(
            q.max_mixed_error <= 1e-12,
            "{} {:e} at {}",
            q.name,
            q.max_mixed_error,
            q.worst
        );
    }
    // The angle read from (cos, sin), and back.
    let map = IndexMap::new(&model, &reference).unwrap();
    let q = map.q_to_ours(&[2.5f64.cos(), 2.5f64.sin()]);
    assert!((q[0] - 2.5).abs() < 1e-15);
    let back = map.q_to_reference(&[-3.0]);
    assert!((back[0] - (-3.0f64).cos()).abs() < 1e-15 && (back[1] - (-3.0f64).sin()).abs() < 1e-15);
}

#[test]
fn mismatched_references_are_typed_errors() {
    let is_reference_error = |e: &RobotError, fragment: &str| matches!(e, RobotError::Reference { message } if message.contains(fragment));
    let model = pendulum_model();
    // A revolute joint where the file has a continuous one.
    let revolute = PENDULUM.replace(
        r#"type="continuous"><parent link="base"/><child link="arm"/><axis xyz="0 1 0"/>
    <limit effort="20" velocity="10"/>"#,
        r#"type="revolute"><parent link="base"/><child link="arm"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="20" velocity="10"/>"#,
    );
    let (revolute, _) =
        load_written("pendulum_revolute", &revolute, &LoadOptions::fixed_base()).unwrap();
    let e = compare(&revolute, &pendulum_reference()).unwrap_err();
    assert!(is_reference_error(&e, "nq"), "{e}");
    // A (cos, sin) pair that is not a rotation.
    let mut bad = pendulum_reference();
    bad.samples[1].q = vec![0.5, 0.5];
    let e = compare(&model, &bad).unwrap_err();
    assert!(
        is_reference_error(&e, "hinge") && is_reference_error(&e, "norm"),
        "{e}"
    );
    // A joint of the file that the model does not have, an offset out of range, a missing frame.
    let mut bad = pendulum_reference();
    bad.joint_names[0] = "ghost".into();
    assert!(is_reference_error(
        &compare(&model, &bad).unwrap_err(),
        "ghost"
    ));
    let mut bad = pendulum_reference();
    bad.joint_idx_q[0] = 5;
    assert!(matches!(
        compare(&model, &bad),
        Err(RobotError::Reference { .. })
    ));
    let mut bad = pendulum_reference();
    bad.frames.push("nowhere".into());
    assert!(is_reference_error(
        &compare(&model, &bad).unwrap_err(),
        "nowhere"
    ));
    // Inconsistent sizes in a hand-made reference (the fields are public): checked, not indexed blindly.
    let mut bad = pendulum_reference();
    bad.samples[2].q.pop();
    assert!(is_reference_error(
        &compare(&model, &bad).unwrap_err(),
        "sample 2"
    ));
    let mut bad = pendulum_reference();
    bad.lower_position_limit.clear();
    assert!(is_reference_error(
        &compare(&model, &bad).unwrap_err(),
        "lower_position_limit"
    ));
    // Fixed-base models against a free-flyer file and the other way round.
    let (quadruped, _, quadruped_reference) = load_quirk("quirk_quadruped_pinocchio.json");
    assert!(is_reference_error(
        &compare(&model, &quadruped_reference).unwrap_err(),
        "nq"
    ));
    assert!(is_reference_error(
        &compare(&quadruped, &pendulum_reference()).unwrap_err(),
        "nq"
    ));
    let g1_fixed = hafo_robots::g1_29dof_with(&LoadOptions::fixed_base())
        .unwrap()
        .model;
    let (_, _, arm_reference) = load_quirk("quirk_arm_on_world_pinocchio.json");
    assert!(compare(&g1_fixed, &arm_reference).is_err());
}

/// One random corruption of a reference.
fn corrupt(reference: &mut Reference, what: u8, k: usize, value: usize) {
    let n = reference.joint_names.len();
    if n == 0 {
        return;
    }
    match what % 8 {
        0 => reference.joint_idx_q[k % n] = value,
        1 => reference.joint_idx_v[k % n] = value,
        2 => reference.nq = value,
        3 => reference.nv = value,
        4 => {
            reference.joint_names.remove(k % n);
            reference.joint_idx_q.remove(k % n);
            reference.joint_idx_v.remove(k % n);
        }
        5 => reference.joint_names.swap(k % n, value % n),
        6 => {
            let s = k % reference.samples.len();
            reference.samples[s].v.truncate(value);
        }
        _ => {
            let s = k % reference.samples.len();
            let mass = &mut reference.samples[s].mass_matrix;
            let rows = mass.len();
            if rows > 0 {
                mass[value % rows].push(1.0);
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// Whatever is wrong with a reference, comparing returns a value or a typed error; it never panics.
    #[test]
    fn corrupted_references_never_panic(
        edits in proptest::collection::vec((any::<u8>(), 0usize..64, 0usize..12), 1..4),
    ) {
        let (model, _, mut reference) = load_quirk("quirk_arm_on_world_pinocchio.json");
        for (what, k, value) in edits {
            corrupt(&mut reference, what, k, value);
        }
        match compare(&model, &reference) {
            Ok(report) => prop_assert_eq!(report.quantities.len(), 13),
            Err(e) => prop_assert!(matches!(e, RobotError::Reference { .. }), "{:?}", e),
        }
    }
}
