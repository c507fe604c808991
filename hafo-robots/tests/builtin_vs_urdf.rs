//! The built-in tables give exactly the model the URDFs give: same description, and every inertia,
//! placement, limit, frame and collision shape within 1e-12 (skipped with a message when `../shared/robots`
//! is absent).

mod common;

use hafo_dynamics::{Model, SE3};
use hafo_robots::{parse_urdf_file, LoadOptions, RobotDescription};

const TOL: f64 = 1e-12;

fn close(a: f64, b: f64, what: &str) {
    let same_infinity = a == b;
    assert!(same_infinity || (a - b).abs() <= TOL, "{what}: {a} vs {b}");
}

fn close_se3(a: &SE3, b: &SE3, what: &str) {
    for k in 0..9 {
        close(a.rotation[k], b.rotation[k], what);
    }
    for k in 0..3 {
        close(a.translation[k], b.translation[k], what);
    }
}

/// Compares every number of two models.
fn assert_same_model(ours: &Model, urdf: &Model) {
    assert_eq!((ours.nq, ours.nv), (urdf.nq, urdf.nv));
    close(ours.total_mass(), urdf.total_mass(), "total mass");
    assert_eq!(ours.joints().len(), urdf.joints().len());
    for (a, b) in ours.joints().iter().zip(urdf.joints()) {
        let w = &a.name;
        assert_eq!(a.name, b.name);
        assert_eq!(a.parent, b.parent, "{w} parent");
        assert_eq!(a.kind, b.kind, "{w} kind");
        assert_eq!((a.idx_q, a.idx_v), (b.idx_q, b.idx_v), "{w} indices");
        close_se3(&a.placement, &b.placement, w);
        close(a.limits.lower, b.limits.lower, w);
        close(a.limits.upper, b.limits.upper, w);
        close(a.limits.velocity, b.limits.velocity, w);
        close(a.limits.effort, b.limits.effort, w);
        assert_eq!(a.dynamics, b.dynamics, "{w} dynamics");
    }
    for (a, b) in ours.bodies().iter().zip(urdf.bodies()) {
        let w = &a.name;
        assert_eq!(a.name, b.name);
        close(a.inertia.mass, b.inertia.mass, w);
        for k in 0..3 {
            close(a.inertia.com[k], b.inertia.com[k], w);
        }
        for k in 0..9 {
            close(
                a.inertia.rotational_inertia_at_com[k],
                b.inertia.rotational_inertia_at_com[k],
                w,
            );
        }
    }
    assert_eq!(ours.frames().len(), urdf.frames().len());
    for (a, b) in ours.frames().iter().zip(urdf.frames()) {
        assert_eq!(
            (&a.name, a.kind, a.body, a.parent_frame),
            (&b.name, b.kind, b.body, b.parent_frame)
        );
        close_se3(&a.placement, &b.placement, &a.name);
    }
    assert_eq!(ours.collisions.len(), urdf.collisions.len());
    for (a, b) in ours.collisions.iter().zip(&urdf.collisions) {
        assert_eq!(
            (&a.name, a.body, &a.geometry),
            (&b.name, b.body, &b.geometry)
        );
        close_se3(&a.body_from_geom, &b.body_from_geom, &a.name);
    }
}

fn check(builtin: RobotDescription, urdf: &str, build: impl Fn(&LoadOptions) -> Model) {
    let Some(path) = common::shared_urdf(urdf) else {
        return;
    };
    let from_urdf = parse_urdf_file(&path).unwrap();
    // The tables hold exactly the URDF's numbers.
    assert_eq!(builtin, from_urdf);
    for options in [LoadOptions::free_flyer(), LoadOptions::fixed_base()] {
        assert_same_model(&build(&options), &from_urdf.build_model(&options).unwrap());
    }
}

#[test]
fn g1_table_equals_g1_urdf() {
    check(hafo_robots::g1_29dof_description(), common::G1_URDF, |o| {
        hafo_robots::g1_29dof_with(o).unwrap().model
    });
}

#[test]
fn h1_2_table_equals_h1_2_urdf() {
    check(hafo_robots::h1_2_description(), common::H1_2_URDF, |o| {
        hafo_robots::h1_2_with(o).unwrap().model
    });
}
