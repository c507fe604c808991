//! ModelBuilder: frames, fixed-link merging, validation errors.

use hafo_dynamics::*;
use nalgebra::{Matrix3, Vector3};

fn link(m: f64) -> Inertia {
    Inertia::new(
        m,
        Vector3::new(0.0, 0.0, -0.1),
        Matrix3::from_diagonal(&Vector3::new(0.02, 0.03, 0.01)),
    )
}

fn rev(axis: Vector3<f64>) -> JointKind {
    JointKind::Revolute { axis }
}

fn lim() -> JointLimits {
    JointLimits::new(-1.0, 1.0, 10.0, 50.0)
}

#[test]
fn free_flyer_chain_layout_and_frames() {
    let mut b = ModelBuilder::new("m");
    let base = b
        .add_joint(
            BodyId(0),
            "root_joint",
            JointKind::FreeFlyer,
            SE3::identity(),
            JointLimits::unlimited(),
            JointDynamics::default(),
            "pelvis",
            link(5.0),
        )
        .unwrap();
    let l1 = b
        .add_joint(
            base,
            "j1",
            rev(Vector3::x()),
            SE3::from_rpy_xyz([0.0, 0.0, 0.0], [0.0, 0.1, 0.0]),
            lim(),
            JointDynamics::new(0.1, 0.0, 0.01),
            "l1",
            link(1.0),
        )
        .unwrap();
    let fixed = b
        .add_fixed_link(
            l1,
            "j1_fixed",
            SE3::from_rpy_xyz([0.0, 0.0, 0.0], [0.0, 0.0, -0.2]),
            "l1_tip",
            link(0.5),
        )
        .unwrap();
    let hand = b
        .add_frame(
            "hand",
            fixed,
            SE3::from_rpy_xyz([0.0, 0.0, 0.0], [0.05, 0.0, 0.0]),
        )
        .unwrap();
    let l2 = b
        .add_joint(
            fixed,
            "j2",
            rev(Vector3::new(0.0, 2.0, 0.0)),
            SE3::identity(),
            lim(),
            JointDynamics::default(),
            "l2",
            link(1.0),
        )
        .unwrap();
    b.add_collision(
        "foot",
        l2,
        SE3::identity(),
        Geometry::Sphere { radius: 0.02 },
    )
    .unwrap();
    let model = b.build().unwrap();

    assert_eq!((model.nq, model.nv, model.njoints()), (9, 8, 4));
    assert_eq!(
        model.joint_names().collect::<Vec<_>>(),
        ["root_joint", "j1", "j2"]
    );
    assert_eq!(model.idx_q(JointId(2)), 7);
    assert_eq!(model.idx_v(JointId(3)), 7);
    assert!((model.total_mass() - 7.5).abs() < 1e-15);
    // Merged inertia: l1 carries its own 1 kg plus the 0.5 kg tip.
    assert!((model.body_inertia(BodyId(2)).unwrap().mass - 1.5).abs() < 1e-15);
    // j2 hangs off the fixed link: its placement includes the fixed offset.
    assert!(
        (model.joint(JointId(3)).unwrap().placement.translation - Vector3::new(0.0, 0.0, -0.2))
            .norm()
            < 1e-15
    );
    assert_eq!(
        model.joint(JointId(3)).unwrap().jtype,
        JointType::Revolute(Axis::Y)
    );
    // Frames: universe, root_joint, pelvis, j1, l1, j1_fixed, l1_tip, hand, j2, l2.
    let names: Vec<_> = model.frames().iter().map(|f| f.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "universe",
            "root_joint",
            "pelvis",
            "j1",
            "l1",
            "j1_fixed",
            "l1_tip",
            "hand",
            "j2",
            "l2"
        ]
    );
    let h = model.frame(hand).unwrap();
    assert_eq!((h.body, h.kind), (BodyId(2), FrameKind::Op));
    assert!((h.placement.translation - Vector3::new(0.05, 0.0, -0.2)).norm() < 1e-15);
    assert_eq!(
        model
            .frame(model.frame_id("j1_fixed").unwrap())
            .unwrap()
            .kind,
        FrameKind::FixedJoint
    );
    assert_eq!(model.collisions[0].body, BodyId(3));
    assert_eq!(model.dof_parent(6), Some(5));
    assert_eq!(model.dof_parent(0), None);
    assert_eq!(model.armature()[6], 0.01);
    assert_eq!(model.lower_position_limit()[7], -1.0);
    assert_eq!(model.upper_position_limit()[6], 1.0);
}

#[test]
fn fixed_base_root_merges_into_world() {
    let mut b = ModelBuilder::new("fixed");
    let root = b
        .add_fixed_link(BodyId(0), "", SE3::identity(), "pelvis", link(3.0))
        .unwrap();
    b.add_joint(
        root,
        "j",
        rev(Vector3::z()),
        SE3::identity(),
        lim(),
        JointDynamics::default(),
        "l",
        link(1.0),
    )
    .unwrap();
    let m = b.build().unwrap();
    assert_eq!(m.total_mass(), 1.0);
    assert_eq!(m.world_inertia().mass, 3.0);
    assert_eq!(
        m.frame(m.frame_id("pelvis").unwrap()).unwrap().body,
        BodyId(0)
    );
}

fn one_joint(
    kind: JointKind,
    limits: JointLimits,
    dynamics: JointDynamics,
    inertia: Inertia,
) -> Result<Model, ModelError> {
    let mut b = ModelBuilder::new("m");
    b.add_joint(
        BodyId(0),
        "j",
        kind,
        SE3::identity(),
        limits,
        dynamics,
        "l",
        inertia,
    )?;
    b.build()
}

#[test]
fn validation_errors() {
    let d = JointDynamics::default();
    assert!(matches!(
        one_joint(rev(Vector3::zeros()), lim(), d, link(1.0)),
        Err(ModelError::InvalidAxis { .. })
    ));
    assert!(matches!(
        one_joint(rev(Vector3::x()), lim(), d, link(-1.0)),
        Err(ModelError::NegativeMass { mass, .. }) if mass == -1.0
    ));
    let bad = Inertia::new(
        1.0,
        Vector3::zeros(),
        Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, 1.0)),
    );
    assert!(matches!(
        one_joint(rev(Vector3::x()), lim(), d, bad),
        Err(ModelError::InertiaNotPositiveDefinite { .. })
    ));
    let zero_rot = Inertia::point_mass(1.0, Vector3::zeros());
    assert!(matches!(
        one_joint(rev(Vector3::x()), lim(), d, zero_rot),
        Err(ModelError::InertiaNotPositiveDefinite { .. })
    ));
    assert!(matches!(
        one_joint(rev(Vector3::x()), lim(), d, Inertia::zero()),
        Err(ModelError::MasslessSubtree { .. })
    ));
    // A massless body is fine with armature.
    assert!(one_joint(
        rev(Vector3::x()),
        lim(),
        JointDynamics::new(0.0, 0.0, 0.1),
        Inertia::zero()
    )
    .is_ok());
    let nan = Inertia::new(f64::NAN, Vector3::zeros(), Matrix3::identity());
    assert!(matches!(
        one_joint(rev(Vector3::x()), lim(), d, nan),
        Err(ModelError::NonFinite { what: "mass", .. })
    ));
    assert!(matches!(
        one_joint(
            rev(Vector3::x()),
            JointLimits::new(1.0, -1.0, 1.0, 1.0),
            d,
            link(1.0)
        ),
        Err(ModelError::InvalidLimits { .. })
    ));
    assert!(matches!(
        one_joint(
            rev(Vector3::x()),
            lim(),
            JointDynamics::new(-1.0, 0.0, 0.0),
            link(1.0)
        ),
        Err(ModelError::NegativeDynamics {
            what: "damping",
            ..
        })
    ));
}

#[test]
fn name_and_id_errors() {
    let mut b = ModelBuilder::new("m");
    let l = b
        .add_joint(
            BodyId(0),
            "j",
            rev(Vector3::x()),
            SE3::identity(),
            lim(),
            JointDynamics::default(),
            "l",
            link(1.0),
        )
        .unwrap();
    let e = b.add_joint(
        l,
        "j",
        rev(Vector3::x()),
        SE3::identity(),
        lim(),
        JointDynamics::default(),
        "l2",
        link(1.0),
    );
    assert!(matches!(
        e,
        Err(ModelError::DuplicateName { kind: "joint", .. })
    ));
    let e = b.add_joint(
        BodyId(7),
        "k",
        rev(Vector3::x()),
        SE3::identity(),
        lim(),
        JointDynamics::default(),
        "l3",
        link(1.0),
    );
    assert_eq!(e, Err(ModelError::UnknownBody(7)));
    assert_eq!(
        b.add_frame("f", FrameId(99), SE3::identity()),
        Err(ModelError::UnknownFrame(99))
    );
    assert!(matches!(
        b.add_frame("l", l, SE3::identity()),
        Err(ModelError::DuplicateName { kind: "frame", .. })
    ));
    let bad_rot = SE3::new(Matrix3::identity() * 2.0, Vector3::zeros());
    assert!(matches!(
        b.add_frame("f", l, bad_rot),
        Err(ModelError::InvalidRotation { .. })
    ));
    let e = b.add_collision("c", l, SE3::identity(), Geometry::Sphere { radius: -1.0 });
    assert!(matches!(e, Err(ModelError::InvalidGeometry { .. })));
    let e = b.add_fixed_link(l, "fj", SE3::identity(), "l", link(1.0));
    assert!(matches!(e, Err(ModelError::DuplicateName { .. })));
}

#[test]
fn mutators_on_a_copy() {
    let mut m = one_joint(
        rev(Vector3::x()),
        lim(),
        JointDynamics::default(),
        link(1.0),
    )
    .unwrap();
    m.set_armature(JointId(1), 0.2).unwrap();
    assert_eq!(m.armature()[0], 0.2);
    assert!(m.set_damping(JointId(1), -1.0).is_err());
    assert_eq!(
        m.set_armature(JointId(5), 0.1),
        Err(ModelError::UnknownJoint(5))
    );
    m.set_body_inertia(BodyId(1), link(2.0)).unwrap();
    assert_eq!(m.total_mass(), 2.0);
    assert!(m.set_body_inertia(BodyId(0), link(2.0)).is_err());
}
