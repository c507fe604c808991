//! Our PPO update against rsl_rl's, computed by PyTorch on the same batch, initial weights and mini-batch order.
//!
//! `tests/data/rsl_rl_case.json` comes from `cargo run --release -p hafo-ppo --example rsl_rl_case`;
//! `tests/data/rsl_rl_expected.json` from `python tests/data/rsl_rl_reference.py` (torch) on that case. Both are
//! committed so the check runs without PyTorch. Every mini-batch step must give the same KL, learning rate,
//! losses, entropy, clip fraction and gradient norms, and the updated policy the same means, values and σ, to 1e-4.

use hafo_ppo::{
    AgentSpec, EnvSpec, MlpActorCritic, NetworkConfig, ObsGroupSpec, PpoConfig, Rng, RolloutBatch,
    TrainConfig,
};
use serde_json::Value;

fn read(name: &str) -> Value {
    let path = format!("{}/tests/data/{name}", env!("CARGO_MANIFEST_DIR"));
    serde_json::from_str(&std::fs::read_to_string(&path).expect(&path)).expect(&path)
}

fn floats(v: &Value) -> Vec<f32> {
    v.as_array()
        .expect("array")
        .iter()
        .map(|x| x.as_f64().expect("number") as f32)
        .collect()
}

fn close(what: &str, ours: f64, theirs: f64) {
    let tol = 1e-4 * (1.0 + theirs.abs());
    assert!(
        (ours - theirs).abs() <= tol,
        "{what}: ours {ours} vs rsl_rl {theirs}"
    );
}

fn set_layers(mlp: &mut hafo_ppo::Mlp<f32>, layers: &Value) {
    for (l, layer) in layers.as_array().unwrap().iter().enumerate() {
        let (w, b) = mlp.layer_ranges(l);
        mlp.params_mut()[w].copy_from_slice(&floats(&layer["weight"]));
        mlp.params_mut()[b].copy_from_slice(&floats(&layer["bias"]));
    }
}

#[test]
fn one_update_equals_rsl_rl_in_pytorch() {
    let case = read("rsl_rl_case.json");
    let expected = read("rsl_rl_expected.json");
    let sz = &case["sizes"];
    let u = |k: &str| sz[k].as_u64().unwrap() as usize;
    let (n, da, dc, na) = (u("samples"), u("actor_obs"), u("critic_obs"), u("actions"));
    let hidden: Vec<usize> = sz["hidden"]
        .as_array()
        .unwrap()
        .iter()
        .map(|h| h.as_u64().unwrap() as usize)
        .collect();
    let p = &case["ppo"];
    let f = |k: &str| p[k].as_f64().unwrap();
    let mut ppo = PpoConfig {
        clip_param: f("clip_param"),
        entropy_coef: f("entropy_coef"),
        value_loss_coef: f("value_loss_coef"),
        learning_rate: f("learning_rate"),
        desired_kl: f("desired_kl"),
        lr_factor: f("lr_factor"),
        min_lr: f("min_lr"),
        max_lr: f("max_lr"),
        max_grad_norm: f("max_grad_norm"),
        use_clipped_value_loss: p["use_clipped_value_loss"].as_bool().unwrap(),
        num_steps_per_env: 1,
        num_mini_batches: 4,
        ..PpoConfig::default()
    };
    ppo.adamw.weight_decay = p["adamw"]["weight_decay"].as_f64().unwrap();
    ppo.adamw.eps = p["adamw"]["eps"].as_f64().unwrap();
    let net = NetworkConfig {
        actor_hidden: hidden.clone(),
        critic_hidden: hidden,
        ..NetworkConfig::default()
    };
    let mut policy = MlpActorCritic::new(da, dc, na, &net, ppo.adamw, &mut Rng::new(0)).unwrap();
    set_layers(&mut policy.actor, &case["actor"]);
    set_layers(&mut policy.critic, &case["critic"]);
    policy.std.copy_from_slice(&floats(&case["std"]));
    let spec = EnvSpec {
        num_envs: n,
        obs_groups: vec![
            ObsGroupSpec {
                name: "actor".into(),
                dim: da,
                feature_names: vec![],
            },
            ObsGroupSpec {
                name: "critic".into(),
                dim: dc,
                feature_names: vec![],
            },
        ],
        agents: vec![AgentSpec {
            name: "agent".into(),
            actor_obs: 0,
            critic_obs: 1,
            action_start: 0,
            action_dim: na,
        }],
        num_actions: na,
        action_names: (0..na).map(|i| format!("a{i}")).collect(),
        episode_metrics: vec![],
    };
    let train = TrainConfig {
        ppo: ppo.clone(),
        agents: vec![net],
        ..TrainConfig::default()
    };
    let mut trainer =
        hafo_ppo::MultiAgentPpo::with_policies(&spec, &train, vec![Box::new(policy)]).unwrap();
    let b = &case["batch"];
    let (ao, co, act, lp, mu, v, adv, ret) = (
        floats(&b["actor_obs"]),
        floats(&b["critic_obs"]),
        floats(&b["actions"]),
        floats(&b["log_probs"]),
        floats(&b["means"]),
        floats(&b["values"]),
        floats(&b["advantages"]),
        floats(&b["returns"]),
    );
    let old_std = floats(&case["std"]);
    let batch = RolloutBatch {
        actor_obs: &ao,
        critic_obs: &co,
        actions: &act,
        log_probs: &lp,
        means: &mu,
        old_std: &old_std,
        values: &v,
        advantages: &adv,
        returns: &ret,
    };
    let minibatches: Vec<Vec<usize>> = case["minibatches"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| {
            m.as_array()
                .unwrap()
                .iter()
                .map(|i| i.as_u64().unwrap() as usize)
                .collect()
        })
        .collect();
    let agent = &mut trainer.agents[0];
    let stats = agent.update_on_batch(&ppo, &batch, &minibatches).unwrap();
    let theirs = expected["steps"].as_array().unwrap();
    assert_eq!(stats.len(), theirs.len());
    let mut lr_moves = 0;
    for (k, (s, t)) in stats.iter().zip(theirs).enumerate() {
        let g = |key: &str| t[key].as_f64().unwrap();
        close(&format!("step {k} kl"), s.kl, g("kl"));
        close(
            &format!("step {k} learning rate"),
            s.learning_rate,
            g("learning_rate"),
        );
        close(
            &format!("step {k} surrogate"),
            s.surrogate_loss,
            g("surrogate_loss"),
        );
        close(
            &format!("step {k} value loss"),
            s.value_loss,
            g("value_loss"),
        );
        close(&format!("step {k} entropy"), s.entropy, g("entropy"));
        close(
            &format!("step {k} clip fraction"),
            s.clip_fraction,
            g("clip_fraction"),
        );
        close(
            &format!("step {k} actor grad norm"),
            s.actor_grad_norm,
            g("actor_grad_norm"),
        );
        close(
            &format!("step {k} critic grad norm"),
            s.critic_grad_norm,
            g("critic_grad_norm"),
        );
        if k > 0
            && (g("learning_rate") - theirs[k - 1]["learning_rate"].as_f64().unwrap()).abs() > 0.0
        {
            lr_moves += 1;
        }
    }
    // The case exercises the adaptive rule, not only constant-rate steps.
    assert!(
        lr_moves > 0,
        "the learning rate never moved in the reference"
    );
    let mut means = vec![0.0f32; n * na];
    agent.policy.actor_forward(&ao, n, &mut means).unwrap();
    let mut values = vec![0.0f32; n];
    agent.policy.critic_forward(&co, n, &mut values).unwrap();
    for (i, (a, b)) in means.iter().zip(floats(&expected["means"])).enumerate() {
        close(&format!("mean {i}"), f64::from(*a), f64::from(b));
    }
    for (i, (a, b)) in values.iter().zip(floats(&expected["values"])).enumerate() {
        close(&format!("value {i}"), f64::from(*a), f64::from(b));
    }
    for (i, (a, b)) in agent
        .policy
        .action_std()
        .iter()
        .zip(floats(&expected["std"]))
        .enumerate()
    {
        close(&format!("std {i}"), f64::from(*a), f64::from(b));
    }
}
