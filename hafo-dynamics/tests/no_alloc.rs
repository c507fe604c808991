//! The algorithms allocate nothing: a counting global allocator sees no allocation on this thread
//! while every algorithm runs on a free-flyer tree.

mod common;

use common::*;
use hafo_dynamics::*;
use proptest::strategy::{Strategy, ValueTree};
use proptest::test_runner::TestRunner;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

thread_local! {
    static COUNT: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = COUNT.try_with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let _ = COUNT.try_with(|c| c.set(c.get() + 1));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> usize {
    COUNT.with(|c| c.get())
}

#[test]
fn algorithms_do_not_allocate() {
    let mut runner = TestRunner::deterministic();
    let spec = arb_model(12..=12, true, false)
        .new_tree(&mut runner)
        .unwrap()
        .current();
    let model = spec.build();
    let mut data = Data::new(&model);
    let s = random_state(&model, 3);
    let (q, v, a, tau) = (
        s.q.as_slice(),
        s.v.as_slice(),
        s.a.as_slice(),
        s.tau.as_slice(),
    );
    let mut qn = vec![0.0; model.nq];
    let mut dv = vec![0.0; model.nv];
    let mut b = vec![1.0; model.nv];
    let fext = vec![Force::zero(); model.njoints()];
    let frame = FrameId(model.nframes() - 1);
    let before = allocations();
    forward_kinematics(&model, &mut data, q).unwrap();
    forward_kinematics_with_velocity(&model, &mut data, q, v).unwrap();
    forward_kinematics_with_acceleration(&model, &mut data, q, v, a).unwrap();
    frames_forward_kinematics(&model, &mut data, q).unwrap();
    rnea(&model, &mut data, q, v, a).unwrap();
    rnea_with_external_forces(&model, &mut data, q, v, a, &fext).unwrap();
    nonlinear_effects(&model, &mut data, q, v).unwrap();
    generalized_gravity(&model, &mut data, q).unwrap();
    crba(&model, &mut data, q).unwrap();
    ltdl_factor(&model, &mut data).unwrap();
    ltdl_solve(&model, &mut data, tau).unwrap();
    ltdl_solve_in_place(&model, &data, &mut b).unwrap();
    mass_matrix_inverse(&model, &mut data).unwrap();
    mass_matrix_inverse_from_q(&model, &mut data, q).unwrap();
    aba(&model, &mut data, q, v, tau).unwrap();
    aba_with_external_forces(&model, &mut data, q, v, tau, &fext).unwrap();
    for rf in [
        ReferenceFrame::Local,
        ReferenceFrame::World,
        ReferenceFrame::LocalWorldAligned,
    ] {
        frame_jacobian(&model, &mut data, q, frame, rf).unwrap();
        get_frame_jacobian(&model, &mut data, frame, rf).unwrap();
    }
    compute_joint_jacobians(&model, &mut data, q).unwrap();
    center_of_mass(&model, &mut data, q).unwrap();
    jacobian_center_of_mass(&model, &mut data, q).unwrap();
    kinetic_energy(&model, &mut data, q, v).unwrap();
    potential_energy(&model, &mut data, q).unwrap();
    integrate(&model, q, v, &mut qn).unwrap();
    difference(&model, q, &qn, &mut dv).unwrap();
    normalize(&model, &mut qn).unwrap();
    forward_kinematics_with_acceleration(&model, &mut data, q, v, a).unwrap();
    frame_velocity(&model, &data, frame, ReferenceFrame::Local).unwrap();
    frame_classical_acceleration(&model, &data, frame, ReferenceFrame::LocalWorldAligned).unwrap();
    body_point_acceleration(&data, BodyId(3), &nalgebra::Vector3::new(0.1, 0.0, 0.0)).unwrap();
    let after = allocations();
    assert_eq!(
        after - before,
        0,
        "{} allocations in the algorithms",
        after - before
    );
    // The counter works: a Vec allocates.
    let v: Vec<u8> = Vec::with_capacity(16);
    assert!(allocations() > after);
    drop(v);
}
