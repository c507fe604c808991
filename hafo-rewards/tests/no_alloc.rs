//! Evaluation allocates nothing: checked with a counting global allocator (this test binary only).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use hafo_rewards::{AirTimeTracker, RewardConfig, RewardModel, RewardOutput, RewardSnapshot};

/// Counts the allocations made by the current thread, then defers to the system allocator. Per-thread, so the test
/// harness's own threads cannot disturb the count.
struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

/// Allocations made so far by this thread.
fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn batched_evaluation_and_air_time_allocate_nothing() {
    // Set-up (allocates): 64 G1-sized environments, half of them on the spring.
    let model = RewardModel::new(RewardConfig::default().with_only_positive_rewards(true)).unwrap();
    let mut snaps: Vec<RewardSnapshot> =
        (0..64).map(|_| RewardSnapshot::standing(15, 14)).collect();
    for (i, s) in snaps.iter_mut().enumerate() {
        s.spring_force_norm = (i % 2) as f64 * 120.0;
        s.dof_vel[3] = 0.1 * i as f64;
        s.lin_vel_command = [0.5, 0.0];
        s.terminated = i % 7 == 0;
    }
    let views: Vec<_> = snaps.iter().map(|s| s.as_inputs()).collect();
    let mut out = vec![RewardOutput::default(); snaps.len()];
    let mut trackers: Vec<AirTimeTracker> = (0..snaps.len())
        .map(|_| AirTimeTracker::new(2, 1.0))
        .collect();
    let forces = [[0.0, 0.0, 0.0], [0.0, 0.0, 300.0]];

    // Measured: 10 control steps of air-time updates and batched evaluation, both entry points.
    let before = allocations();
    for _ in 0..10 {
        for t in &mut trackers {
            t.update(&forces, 0.02).unwrap();
        }
        model.evaluate_batch(&views, &mut out).unwrap();
        model
            .evaluate_each(snaps.len(), |i| snaps[i].as_inputs(), &mut out)
            .unwrap();
        let single = model.evaluate(&snaps[0].as_inputs()).unwrap();
        assert!(single.lower.is_finite());
    }
    let after = allocations();
    assert_eq!(
        after - before,
        0,
        "evaluation allocated {} times",
        after - before
    );
    // The outputs are real: the terminated environments carry the termination penalty.
    assert!(out[0].lower < 0.0 && out[1].lower > 0.0);
}
