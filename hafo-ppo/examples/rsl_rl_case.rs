//! Writes the input of the rsl_rl equivalence check: initial weights of one actor-critic, a rollout batch drawn
//! from them, the mini-batch order and the PPO settings, as JSON.
//!
//! `cargo run --release -p hafo-ppo --example rsl_rl_case -- hafo-ppo/tests/data/rsl_rl_case.json`
//!
//! `hafo-ppo/tests/data/rsl_rl_reference.py` reads it, runs rsl_rl's PPO update in PyTorch and writes
//! `rsl_rl_expected.json`; the `rsl_rl_equivalence` test runs ours on the same input and compares.

use hafo_ppo::loss::gaussian_log_prob;
use hafo_ppo::{ActorCritic, AdamWConfig, MlpActorCritic, NetworkConfig, PpoConfig, Rng};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() > 1 || args.first().is_some_and(|a| a.starts_with('-')) {
        return Err(format!("usage: rsl_rl_case [OUT.json]; got {args:?}").into());
    }
    let out = args
        .first()
        .cloned()
        .unwrap_or_else(|| "hafo-ppo/tests/data/rsl_rl_case.json".into());
    let (n, da, dc, na) = (256usize, 12usize, 16usize, 4usize);
    let hidden = vec![32usize, 32];
    let net = NetworkConfig {
        actor_hidden: hidden.clone(),
        critic_hidden: hidden.clone(),
        init_std: 0.8,
        ..NetworkConfig::default()
    };
    let ppo = PpoConfig::default();
    let mut rng = Rng::new(7);
    let mut policy = MlpActorCritic::new(da, dc, na, &net, ppo.adamw, &mut rng)?;
    // Observations ~ N(0, 1); actions from the initial policy, as a rollout would draw them.
    let mut actor_obs = vec![0.0f32; n * da];
    let mut critic_obs = vec![0.0f32; n * dc];
    rng.fill_normal(&mut actor_obs);
    rng.fill_normal(&mut critic_obs);
    let mut means = vec![0.0f32; n * na];
    policy.actor_forward(&actor_obs, n, &mut means)?;
    let std = policy.action_std().to_vec();
    let mut noise = vec![0.0f32; n * na];
    rng.fill_normal(&mut noise);
    let actions: Vec<f32> = means
        .iter()
        .zip(&noise)
        .enumerate()
        .map(|(i, (&m, &e))| m + std[i % na] * e)
        .collect();
    let mut log_probs = vec![0.0f32; n];
    gaussian_log_prob(&means, &std, &actions, &mut log_probs);
    let mut values = vec![0.0f32; n];
    policy.critic_forward(&critic_obs, n, &mut values)?;
    // Advantages normalised over the batch; returns = values + advantages-like noise.
    let mut advantages = vec![0.0f32; n];
    rng.fill_normal(&mut advantages);
    let mean = advantages.iter().sum::<f32>() / n as f32;
    let var = advantages.iter().map(|a| (a - mean).powi(2)).sum::<f32>() / (n - 1) as f32;
    advantages
        .iter_mut()
        .for_each(|a| *a = (*a - mean) / (var.sqrt() + 1e-8));
    let mut returns = vec![0.0f32; n];
    rng.fill_normal(&mut returns);
    returns.iter_mut().zip(&values).for_each(|(r, v)| *r += v);
    // 3 epochs × 4 mini-batches over one permutation (rsl_rl reuses it in every epoch).
    let mut perm = Vec::new();
    rng.permutation(n, &mut perm);
    let mb = n / 4;
    let minibatches: Vec<Vec<usize>> = (0..3)
        .flat_map(|_| {
            perm.chunks_exact(mb)
                .map(<[usize]>::to_vec)
                .collect::<Vec<_>>()
        })
        .collect();
    let layers = |m: &hafo_ppo::Mlp<f32>| -> Vec<serde_json::Value> {
        (0..m.num_layers())
            .map(|l| {
                let (w, b) = m.layer_ranges(l);
                serde_json::json!({
                    "in": m.sizes()[l], "out": m.sizes()[l + 1],
                    "weight": &m.params()[w], "bias": &m.params()[b],
                })
            })
            .collect()
    };
    let adamw: AdamWConfig = ppo.adamw;
    let case = serde_json::json!({
        "about": "hafo-ppo vs rsl_rl PPO update: one agent, FALCON's optimiser set-up (AdamW per network, grad clip per network)",
        "sizes": {"samples": n, "actor_obs": da, "critic_obs": dc, "actions": na, "hidden": hidden},
        "ppo": {
            "clip_param": ppo.clip_param, "entropy_coef": ppo.entropy_coef, "value_loss_coef": ppo.value_loss_coef,
            "learning_rate": ppo.learning_rate, "desired_kl": ppo.desired_kl, "lr_factor": ppo.lr_factor,
            "min_lr": ppo.min_lr, "max_lr": ppo.max_lr, "max_grad_norm": ppo.max_grad_norm,
            "use_clipped_value_loss": ppo.use_clipped_value_loss,
            "adamw": {"beta1": adamw.beta1, "beta2": adamw.beta2, "eps": adamw.eps, "weight_decay": adamw.weight_decay},
        },
        "actor": layers(&policy.actor),
        "critic": layers(&policy.critic),
        "std": std,
        "batch": {
            "actor_obs": actor_obs, "critic_obs": critic_obs, "actions": actions, "log_probs": log_probs,
            "means": means, "values": values, "advantages": advantages, "returns": returns,
        },
        "minibatches": minibatches,
    });
    std::fs::write(&out, serde_json::to_string(&case)?).map_err(|e| format!("{out}: {e}"))?;
    println!("wrote {out}");
    Ok(())
}
