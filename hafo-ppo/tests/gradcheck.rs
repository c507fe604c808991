//! Back-propagation of every layer type and of the PPO losses against central finite
//! differences, in f64.

// Parameter indices drive the perturbation loops.
#![allow(clippy::needless_range_loop)]

use hafo_ppo::loss::{actor_loss, value_loss, ActorBatch, CriticBatch};
use hafo_ppo::{Activation, Init, Mlp, Rng};

/// Relative error with an absolute floor.
fn rel_err(a: f64, b: f64) -> f64 {
    (a - b).abs() / (a.abs().max(b.abs()).max(1e-6))
}

/// `L = Σ w_k y_k` over the network output for random weights `w`: checks dL/dθ for every θ.
/// The passes walk the batch of 5 in blocks of `block_rows` rows.
fn check_mlp(sizes: &[usize], act: Activation, init: Init, seed: u64, block_rows: usize) {
    let mut rng = Rng::new(seed);
    let mut mlp = Mlp::<f64>::new(sizes, act, init, &mut rng).unwrap();
    mlp.set_block_rows(block_rows);
    let batch = 5;
    let x: Vec<f64> = (0..batch * sizes[0]).map(|_| rng.normal_pair().0).collect();
    let out_dim = *sizes.last().unwrap();
    let w: Vec<f64> = (0..batch * out_dim).map(|_| rng.normal_pair().0).collect();
    let loss = |m: &mut Mlp<f64>| -> f64 {
        m.forward(&x, batch)
            .unwrap()
            .iter()
            .zip(&w)
            .map(|(y, w)| y * w)
            .sum()
    };
    loss(&mut mlp);
    mlp.backward(&w).unwrap();
    let grads = mlp.grads().to_vec();
    let h = 1e-6;
    let mut worst = 0.0f64;
    for i in 0..grads.len() {
        let p0 = mlp.params()[i];
        mlp.params_mut()[i] = p0 + h;
        let lp = loss(&mut mlp);
        mlp.params_mut()[i] = p0 - h;
        let lm = loss(&mut mlp);
        mlp.params_mut()[i] = p0;
        let fd = (lp - lm) / (2.0 * h);
        worst = worst.max(rel_err(fd, grads[i]));
    }
    assert!(
        worst < 1e-6,
        "{sizes:?} {act:?}: worst relative gradient error {worst}"
    );
}

#[test]
fn linear_layer_gradients() {
    check_mlp(&[4, 3], Activation::Elu, Init::TorchDefault, 1, 512);
    check_mlp(&[4, 3], Activation::Elu, Init::TorchDefault, 1, 2);
}

#[test]
fn hidden_layer_gradients_for_every_activation() {
    for (k, act) in [
        Activation::Elu,
        Activation::Tanh,
        Activation::Relu,
        Activation::Identity,
    ]
    .into_iter()
    .enumerate()
    {
        // One block, blocks of 2 + 2 + 1 rows, and one row per block.
        for block_rows in [512, 2, 1] {
            check_mlp(
                &[3, 6, 2],
                act,
                Init::TorchDefault,
                10 + k as u64,
                block_rows,
            );
            check_mlp(
                &[5, 7, 4, 3],
                act,
                Init::Orthogonal {
                    hidden_gain: 2f64.sqrt(),
                    output_gain: 1.0,
                },
                20 + k as u64,
                block_rows,
            );
        }
    }
}

#[test]
fn block_size_changes_only_rounding() {
    let mut rng = Rng::new(77);
    let sizes = [6, 9, 5, 3];
    let base = Mlp::<f64>::new(&sizes, Activation::Elu, Init::TorchDefault, &mut rng).unwrap();
    let batch = 11;
    let x: Vec<f64> = (0..batch * 6).map(|_| rng.normal_pair().0).collect();
    let d: Vec<f64> = (0..batch * 3).map(|_| rng.normal_pair().0).collect();
    let run = |rows: usize| {
        let mut m = base.clone();
        m.set_block_rows(rows);
        let y = m.forward(&x, batch).unwrap().to_vec();
        m.backward(&d).unwrap();
        (y, m.grads().to_vec())
    };
    let (y_ref, g_ref) = run(batch);
    for rows in [1, 3, 4, 10] {
        let (y, g) = run(rows);
        // Products may take other kernels for other block shapes, and the gradients are sums
        // in another order: equal up to rounding.
        for (a, b) in y.iter().zip(&y_ref) {
            assert!(
                (a - b).abs() <= 1e-12 * (1.0 + b.abs()),
                "{rows}: {a} vs {b}"
            );
        }
        for (a, b) in g.iter().zip(&g_ref) {
            assert!(
                (a - b).abs() <= 1e-12 * (1.0 + b.abs()),
                "{rows}: {a} vs {b}"
            );
        }
    }
}

/// A mini-batch where some ratios are clipped and some are not (the old log-probabilities are
/// shifted by ±0.5 and ±0.05 around the current ones).
struct Case {
    mean: Vec<f64>,
    std: Vec<f64>,
    actions: Vec<f64>,
    old_log_prob: Vec<f64>,
    adv: Vec<f64>,
}

fn case(seed: u64, batch: usize, dim: usize) -> Case {
    let mut rng = Rng::new(seed);
    let mut normal = || rng.normal_pair().0;
    let mean: Vec<f64> = (0..batch * dim).map(|_| normal()).collect();
    let std: Vec<f64> = (0..dim).map(|j| 0.5 + 0.2 * j as f64).collect();
    let actions: Vec<f64> = mean
        .iter()
        .enumerate()
        .map(|(k, m)| m + std[k % dim] * normal())
        .collect();
    let mut lp = vec![0.0; batch];
    hafo_ppo::loss::gaussian_log_prob(&mean, &std, &actions, &mut lp);
    let shifts = [0.5, -0.5, 0.05, -0.05];
    let old_log_prob = lp
        .iter()
        .enumerate()
        .map(|(i, l)| l + shifts[i % 4])
        .collect();
    let adv = (0..batch).map(|_| normal()).collect();
    Case {
        mean,
        std,
        actions,
        old_log_prob,
        adv,
    }
}

#[test]
fn actor_loss_gradients_match_finite_differences() {
    let (batch, dim) = (12, 3);
    let c = case(3, batch, dim);
    let eval = |mean: &[f64], std: &[f64], dm: &mut [f64], ds: &mut [f64]| {
        let mut lp = vec![0.0; batch];
        actor_loss(
            mean,
            std,
            ActorBatch {
                actions: &c.actions,
                old_log_prob: &c.old_log_prob,
                advantages: &c.adv,
            },
            0.2,
            0.01,
            &mut lp,
            dm,
            ds,
        )
    };
    let (mut dm, mut ds) = (vec![0.0; batch * dim], vec![0.0; dim]);
    let base = eval(&c.mean, &c.std, &mut dm, &mut ds);
    assert!(
        base.clip_fraction > 0.0 && base.clip_fraction < 1.0,
        "the case must mix clipped and unclipped samples"
    );
    let h = 1e-7;
    let (mut sm, mut ss) = (vec![0.0; batch * dim], vec![0.0; dim]);
    for k in 0..batch * dim {
        let (mut mp, mut mm) = (c.mean.clone(), c.mean.clone());
        mp[k] += h;
        mm[k] -= h;
        let fd = (eval(&mp, &c.std, &mut sm, &mut ss).loss
            - eval(&mm, &c.std, &mut sm, &mut ss).loss)
            / (2.0 * h);
        assert!(
            rel_err(fd, dm[k]) < 1e-5 || (fd - dm[k]).abs() < 1e-9,
            "d mean[{k}]: fd {fd} analytic {}",
            dm[k]
        );
    }
    for j in 0..dim {
        let (mut sp, mut sn) = (c.std.clone(), c.std.clone());
        sp[j] += h;
        sn[j] -= h;
        let fd = (eval(&c.mean, &sp, &mut sm, &mut ss).loss
            - eval(&c.mean, &sn, &mut sm, &mut ss).loss)
            / (2.0 * h);
        assert!(
            rel_err(fd, ds[j]) < 1e-5,
            "d std[{j}]: fd {fd} analytic {}",
            ds[j]
        );
    }
}

#[test]
fn value_loss_gradients_match_finite_differences() {
    let values = [0.3, -1.0, 2.0, 0.9, -0.1, 0.45];
    let old = [0.0, -0.5, 1.5, 1.0, 0.2, 0.5];
    let returns = [1.0, -2.0, 1.0, 0.0, 0.5, 0.4];
    for clip in [Some(0.2), None] {
        let mut d = [0.0; 6];
        value_loss(
            &values,
            CriticBatch {
                old_values: &old,
                returns: &returns,
            },
            clip,
            1.5,
            &mut d,
        );
        let h = 1e-7;
        let mut scratch = [0.0; 6];
        for i in 0..6 {
            let (mut vp, mut vm) = (values, values);
            vp[i] += h;
            vm[i] -= h;
            let lp = 1.5
                * value_loss(
                    &vp,
                    CriticBatch {
                        old_values: &old,
                        returns: &returns,
                    },
                    clip,
                    1.5,
                    &mut scratch,
                );
            let lm = 1.5
                * value_loss(
                    &vm,
                    CriticBatch {
                        old_values: &old,
                        returns: &returns,
                    },
                    clip,
                    1.5,
                    &mut scratch,
                );
            let fd = (lp - lm) / (2.0 * h);
            assert!(
                (fd - d[i]).abs() < 1e-6,
                "{clip:?} d value[{i}]: fd {fd} analytic {}",
                d[i]
            );
        }
    }
}

/// The whole actor path: network parameters → mean → clipped surrogate + entropy.
#[test]
fn ppo_actor_loss_through_the_network_matches_finite_differences() {
    let (batch, obs_dim, dim) = (10, 4, 2);
    let mut rng = Rng::new(11);
    let mut mlp = Mlp::<f64>::new(
        &[obs_dim, 8, dim],
        Activation::Elu,
        Init::TorchDefault,
        &mut rng,
    )
    .unwrap();
    let obs: Vec<f64> = (0..batch * obs_dim).map(|_| rng.normal_pair().0).collect();
    let mean0 = mlp.forward(&obs, batch).unwrap().to_vec();
    let std = vec![0.7, 0.4];
    let mut c = case(12, batch, dim);
    // Re-centre the case on the network's mean so that the clipping pattern is realistic.
    c.actions = mean0
        .iter()
        .zip(&c.actions)
        .zip(&c.mean)
        .map(|((m0, a), m)| m0 + (a - m))
        .collect();
    let mut lp = vec![0.0; batch];
    hafo_ppo::loss::gaussian_log_prob(&mean0, &std, &c.actions, &mut lp);
    let shifts = [0.5, -0.5, 0.05, -0.05];
    c.old_log_prob = lp
        .iter()
        .enumerate()
        .map(|(i, l)| l + shifts[i % 4])
        .collect();
    let loss = |m: &mut Mlp<f64>, dm: &mut [f64]| -> f64 {
        let mean = m.forward(&obs, batch).unwrap().to_vec();
        let mut lp = vec![0.0; batch];
        let mut ds = vec![0.0; dim];
        actor_loss(
            &mean,
            &std,
            ActorBatch {
                actions: &c.actions,
                old_log_prob: &c.old_log_prob,
                advantages: &c.adv,
            },
            0.2,
            0.01,
            &mut lp,
            dm,
            &mut ds,
        )
        .loss
    };
    let mut dm = vec![0.0; batch * dim];
    loss(&mut mlp, &mut dm);
    mlp.backward(&dm).unwrap();
    let grads = mlp.grads().to_vec();
    let h = 1e-6;
    let mut scratch = vec![0.0; batch * dim];
    for i in 0..grads.len() {
        let p0 = mlp.params()[i];
        mlp.params_mut()[i] = p0 + h;
        let lp = loss(&mut mlp, &mut scratch);
        mlp.params_mut()[i] = p0 - h;
        let lm = loss(&mut mlp, &mut scratch);
        mlp.params_mut()[i] = p0;
        let fd = (lp - lm) / (2.0 * h);
        assert!(
            rel_err(fd, grads[i]) < 1e-5 || (fd - grads[i]).abs() < 1e-9,
            "param {i}: fd {fd} analytic {}",
            grads[i]
        );
    }
}

/// The f32 network used in training agrees with the f64 one to f32 precision.
#[test]
fn f32_network_matches_f64_network() {
    let sizes = [6, 32, 16, 3];
    let mut r64 = Rng::new(4);
    let mut m64 = Mlp::<f64>::new(&sizes, Activation::Elu, Init::TorchDefault, &mut r64).unwrap();
    let mut r32 = Rng::new(4);
    let mut m32 = Mlp::<f32>::new(&sizes, Activation::Elu, Init::TorchDefault, &mut r32).unwrap();
    let batch = 9;
    let x64: Vec<f64> = (0..batch * 6)
        .map(|i| ((i * 37 % 11) as f64 - 5.0) * 0.3)
        .collect();
    let x32: Vec<f32> = x64.iter().map(|&v| v as f32).collect();
    let y64 = m64.forward(&x64, batch).unwrap().to_vec();
    let y32 = m32.forward(&x32, batch).unwrap().to_vec();
    let d64 = vec![1.0f64; batch * 3];
    let d32 = vec![1.0f32; batch * 3];
    m64.backward(&d64).unwrap();
    m32.backward(&d32).unwrap();
    for (a, b) in y64.iter().zip(&y32) {
        assert!((a - *b as f64).abs() < 1e-5, "{a} {b}");
    }
    for (a, b) in m64.grads().iter().zip(m32.grads()) {
        assert!((a - *b as f64).abs() < 1e-4 * (1.0 + a.abs()), "{a} {b}");
    }
}
