//! No allocation per step: a counting global allocator over 100 warm steps of a G1 standing on its feet,
//! for one environment and for a rayon batch; plus bitwise determinism across thread counts.

mod sim_support;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Arc;

use hafo_dynamics::sim::{step, Batch, SimConfig};
use sim_support::g1_sim;

struct Counting;

static ALLOCS: AtomicUsize = AtomicUsize::new(0);
static GLOBAL_ON: AtomicBool = AtomicBool::new(false);

thread_local! {
    static THREAD_ON: Cell<bool> = const { Cell::new(false) };
}

fn counting_here() -> bool {
    GLOBAL_ON.load(Ordering::Relaxed) || THREAD_ON.with(|c| c.get())
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        if counting_here() {
            ALLOCS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        if counting_here() {
            ALLOCS.fetch_add(1, Ordering::Relaxed);
        }
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// One test so that no other test of this binary allocates while the global counter is on.
#[test]
fn no_allocation_per_step_and_deterministic_batches() {
    // Single environment, counted on this thread only.
    let (sm, mut sd, _) = g1_sim(
        10.0,
        SimConfig {
            dt: 0.005,
            ..SimConfig::default()
        },
    );
    for _ in 0..100 {
        step(&sm, &mut sd).unwrap();
    }
    assert!(
        sd.contacts.len() >= 4,
        "the G1 must stand on its feet ({} contacts)",
        sd.contacts.len()
    );
    THREAD_ON.with(|c| c.set(true));
    let before = ALLOCS.load(Ordering::Relaxed);
    for _ in 0..100 {
        step(&sm, &mut sd).unwrap();
    }
    let single = ALLOCS.load(Ordering::Relaxed) - before;
    THREAD_ON.with(|c| c.set(false));
    assert_eq!(single, 0, "allocations in 100 warm steps");
    // The same, counted process-wide (what the batch check below sees besides the steps).
    GLOBAL_ON.store(true, Ordering::SeqCst);
    let before = ALLOCS.load(Ordering::SeqCst);
    for _ in 0..100 {
        step(&sm, &mut sd).unwrap();
    }
    let noise = ALLOCS.load(Ordering::SeqCst) - before;
    GLOBAL_ON.store(false, Ordering::SeqCst);
    eprintln!("process-wide allocations during 100 single-environment steps: {noise}");

    // Batches on 1 and 2 threads from the same perturbed starts: bitwise equal, and allocation-free.
    let mut finals = Vec::new();
    for threads in [1, 2] {
        let mut batch = Batch::new(Arc::clone(&sm), 4, threads).unwrap();
        for (i, env) in batch.envs.iter_mut().enumerate() {
            env.q.copy_from(&sd.q);
            env.v.copy_from(&sd.v);
            env.v[0] += 0.05 * i as f64;
        }
        for _ in 0..100 {
            assert_eq!(batch.step(), 0);
        }
        // Counted process-wide (rayon's workers are other threads); three rounds of 100 steps, each one
        // entry into the pool (an entry may allocate a block of rayon's injector queue once in 63).
        let mut counts = [0; 3];
        for c in &mut counts {
            GLOBAL_ON.store(true, Ordering::SeqCst);
            let before = ALLOCS.load(Ordering::SeqCst);
            assert_eq!(batch.step_n(100), 0);
            *c = ALLOCS.load(Ordering::SeqCst) - before;
            GLOBAL_ON.store(false, Ordering::SeqCst);
        }
        eprintln!("{threads} threads: allocations per 100 batch steps {counts:?}");
        assert_eq!(
            counts.iter().min(),
            Some(&0),
            "allocations in 100 warm batch steps on {threads} threads"
        );
        finals.push(batch.envs.iter().map(|e| e.q.clone()).collect::<Vec<_>>());
    }
    for (a, b) in finals[0].iter().zip(&finals[1]) {
        assert!(
            a.iter()
                .zip(b.iter())
                .all(|(x, y)| x.to_bits() == y.to_bits()),
            "1 and 2 threads differ"
        );
    }
}
