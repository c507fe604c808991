//! Cost of reward evaluation: one G1-sized environment, and a 4096-environment batch (the training batch size).

use criterion::{criterion_group, criterion_main, BatchSize, Criterion, Throughput};
use hafo_rewards::{RewardConfig, RewardModel, RewardOutput, RewardSnapshot};

/// `n` G1-sized snapshots (15 lower + 14 upper joints, 2 feet, 3 foot-point pairs), half of them on the spring.
fn snapshots(n: usize) -> Vec<RewardSnapshot> {
    (0..n)
        .map(|i| {
            let mut s = RewardSnapshot::standing(15, 14);
            let x = i as f64 * 1e-3;
            s.spring_force_norm = if i % 2 == 0 { 0.0 } else { 150.0 };
            s.lin_vel_command = [0.5, 0.1];
            s.base_lin_vel = [0.4 + x, 0.0, 0.01];
            for (j, q) in s.dof_pos.iter_mut().enumerate() {
                *q = 0.01 * j as f64 + x;
            }
            s.left_foot_points = vec![[-0.05, 0.12, 0.0], [0.0, 0.12, 0.0], [0.12, 0.11, 0.0]];
            s.right_foot_points = vec![[-0.05, -0.12, 0.0], [0.0, -0.12, 0.0], [0.12, -0.13, 0.0]];
            s
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let model = RewardModel::new(RewardConfig::default()).unwrap();

    // One environment.
    let one = snapshots(2);
    c.bench_function("evaluate_one_g1", |b| {
        let inputs = one[1].as_inputs();
        b.iter(|| model.evaluate(std::hint::black_box(&inputs)).unwrap())
    });

    // A training-size batch into a reused output buffer.
    let n = 4096;
    let many = snapshots(n);
    let mut out = vec![RewardOutput::default(); n];
    let mut group = c.benchmark_group("evaluate_batch");
    group.throughput(Throughput::Elements(n as u64));
    group.sample_size(30);
    group.bench_function("g1_4096_envs", |b| {
        b.iter_batched_ref(
            || (),
            |_| {
                model
                    .evaluate_each(n, |i| many[i].as_inputs(), &mut out)
                    .unwrap()
            },
            BatchSize::SmallInput,
        )
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
