//! Hand-computed answers: GAE with a terminal and a time-out, clipping, the KL rule, AdamW.

use hafo_ppo::adamw::{AdamW, AdamWConfig};
use hafo_ppo::gae::{bootstrap_time_outs, compute_gae, normalize};
use hafo_ppo::loss::{
    actor_loss, adapt_learning_rate, gaussian_log_prob, value_loss, ActorBatch, CriticBatch,
};

fn close(a: f32, b: f64) -> bool {
    (a as f64 - b).abs() < 1e-5
}

/// Two environments, three steps, γ = 0.9, λ = 0.8. Environment 0 reaches a terminal state at
/// step 2; environment 1 times out at step 1 and starts a new episode at step 2, which the last
/// value (5) bootstraps.
#[test]
fn gae_three_steps_with_terminal_and_time_out() {
    // [steps][envs]
    let mut rewards = [1.0f32, 1.0, 2.0, 1.0, 3.0, 1.0];
    let values = [0.5f32, 2.0, 1.0, 3.0, 1.5, 4.0];
    let dones = [false, false, false, true, true, false];
    let time_outs = [false, false, false, true, false, false];
    let last = [4.0f32, 5.0];
    bootstrap_time_outs(&mut rewards, &values, &time_outs, 0.9);
    // The time-out reward becomes 1 + 0.9 · V = 1 + 0.9 · 3 = 3.7.
    assert!(close(rewards[3], 3.7));
    let (mut adv, mut ret) = ([0.0f32; 6], [0.0f32; 6]);
    compute_gae(
        &rewards, &values, &dones, &last, 0.9, 0.8, &mut adv, &mut ret,
    );
    // Environment 0: δ2 = 3 − 1.5 = 1.5 (terminal), δ1 = 2 + 0.9·1.5 − 1 = 2.35,
    // A1 = 2.35 + 0.72·1.5 = 3.43, δ0 = 1 + 0.9·1 − 0.5 = 1.4, A0 = 1.4 + 0.72·3.43 = 3.8696.
    let want_adv0 = [3.8696, 3.43, 1.5];
    // Environment 1: δ2 = 1 + 0.9·5 − 4 = 1.5, δ1 = 3.7 − 3 = 0.7 (episode end),
    // δ0 = 1 + 0.9·3 − 2 = 1.7, A0 = 1.7 + 0.72·0.7 = 2.204.
    let want_adv1 = [2.204, 0.7, 1.5];
    for t in 0..3 {
        assert!(
            close(adv[t * 2], want_adv0[t]),
            "env 0 t {t}: {}",
            adv[t * 2]
        );
        assert!(
            close(adv[t * 2 + 1], want_adv1[t]),
            "env 1 t {t}: {}",
            adv[t * 2 + 1]
        );
        assert!(close(ret[t * 2], want_adv0[t] + values[t * 2] as f64));
        assert!(close(
            ret[t * 2 + 1],
            want_adv1[t] + values[t * 2 + 1] as f64
        ));
    }
    // Normalisation uses the unbiased standard deviation.
    let mut x = [1.0f32, 2.0, 3.0];
    let (m, s) = normalize(&mut x, 1e-8);
    assert_eq!((m, s), (2.0, 1.0));
    assert!(close(x[0], -1.0 / (1.0 + 1e-8)) && close(x[2], 1.0 / (1.0 + 1e-8)));
}

/// One-sample surrogate with a chosen ratio: which arm the max picks, and its gradient.
fn surrogate(ratio: f64, adv: f64) -> (f64, f64, f64) {
    let (mean, std, action) = ([0.2f64], [0.5f64], [0.7f64]);
    let mut lp = [0.0];
    gaussian_log_prob(&mean, &std, &action, &mut lp);
    let old = [lp[0] - ratio.ln()];
    let (mut dm, mut ds, mut scratch) = ([0.0], [0.0], [0.0]);
    let l = actor_loss(
        &mean,
        &std,
        ActorBatch {
            actions: &action,
            old_log_prob: &old,
            advantages: &[adv],
        },
        0.2,
        0.0,
        &mut scratch,
        &mut dm,
        &mut ds,
    );
    (l.surrogate, dm[0], l.clip_fraction)
}

#[test]
fn surrogate_clipping() {
    // A > 0, ratio 1.5: max(−1.5, −1.2) = −1.2, the clipped arm, no gradient.
    let (s, g, f) = surrogate(1.5, 1.0);
    assert!((s + 1.2).abs() < 1e-12 && g == 0.0 && f == 1.0);
    // A < 0, ratio 1.5: max(1.5, 1.2) = 1.5, unclipped, gradient −A·r·dlogp/dμ = 1.5·(0.5/0.25).
    let (s, g, _) = surrogate(1.5, -1.0);
    assert!(
        (s - 1.5).abs() < 1e-12 && (g - 3.0).abs() < 1e-12,
        "{s} {g}"
    );
    // A > 0, ratio 0.5: max(−0.5, −0.8) = −0.5, unclipped, gradient −0.5·2.
    let (s, g, f) = surrogate(0.5, 1.0);
    assert!(
        (s + 0.5).abs() < 1e-12 && (g + 1.0).abs() < 1e-12 && f == 1.0,
        "{s} {g}"
    );
    // Inside the trust region both arms agree: gradient −A·r·2 = −2.2 at r = 1.1.
    let (s, g, f) = surrogate(1.1, 1.0);
    assert!((s + 1.1).abs() < 1e-12 && (g + 2.2).abs() < 1e-12 && f == 0.0);
}

#[test]
fn value_loss_clipping() {
    let mut d = [0.0f64];
    // V_old 0, V 1, R 0.5, ε 0.2: (0.5)² = 0.25 > (0.2 − 0.5)² = 0.09, unclipped gradient 2·0.5.
    let l = value_loss(
        &[1.0],
        CriticBatch {
            old_values: &[0.0],
            returns: &[0.5],
        },
        Some(0.2),
        1.0,
        &mut d,
    );
    assert!((l - 0.25).abs() < 1e-12 && (d[0] - 1.0).abs() < 1e-12);
    // V 0.3, R 2: (1.7)² = 2.89 < (0.2 − 2)² = 3.24, the clipped arm wins, no gradient.
    let l = value_loss(
        &[0.3],
        CriticBatch {
            old_values: &[0.0],
            returns: &[2.0],
        },
        Some(0.2),
        1.0,
        &mut d,
    );
    assert!((l - 3.24).abs() < 1e-12 && d[0] == 0.0);
}

#[test]
fn kl_rule_up_and_down() {
    let f = |lr, kl| adapt_learning_rate(lr, kl, 0.01, 1.5, 1e-5, 1e-2);
    assert!(
        (f(1e-3, 0.03) - 1e-3 / 1.5).abs() < 1e-15,
        "above 2× desired: divide"
    );
    assert!(
        (f(1e-3, 0.001) - 1.5e-3).abs() < 1e-15,
        "below ½× desired: multiply"
    );
    assert_eq!(f(1e-3, 0.01), 1e-3, "in band: keep");
    assert_eq!(f(1e-3, 0.0), 1e-3, "zero KL: keep");
    assert_eq!(f(1.2e-5, 0.5), 1e-5, "floor");
    assert_eq!(f(9e-3, 0.0001), 1e-2, "cap");
}

#[test]
fn adamw_matches_hand_computed_steps() {
    let cfg = AdamWConfig {
        beta1: 0.9,
        beta2: 0.999,
        eps: 1e-8,
        weight_decay: 0.01,
    };
    let mut opt = AdamW::<f64>::new(1, cfg);
    let mut p = [1.0f64];
    // Step 1, g = 0.5, lr 0.1: decay to 0.999; m = 0.05, v = 0.00025; m̂ = 0.5, v̂ = 0.25;
    // p = 0.999 − 0.1 · 0.5 / (0.5 + 1e-8) = 0.899000002.
    opt.begin_step();
    opt.update(0, &mut p, &[0.5], 0.1);
    assert!((p[0] - 0.899_000_002).abs() < 1e-12, "{}", p[0]);
    // Step 2, g = −0.25: decay ×0.999; m = 0.02, v = 0.00031225; m̂ = 0.02/0.19, v̂ = 0.00031225/0.001999.
    opt.begin_step();
    opt.update(0, &mut p, &[-0.25], 0.1);
    let mhat = 0.02 / 0.19;
    let vhat: f64 = 0.00031225 / 0.001999;
    let want = 0.899_000_002 * 0.999 - 0.1 * mhat / (vhat.sqrt() + 1e-8);
    assert!((p[0] - want).abs() < 1e-12, "{} vs {want}", p[0]);
}
