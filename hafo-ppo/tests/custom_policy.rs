//! `Runner::with_policies`: the runner trains any `ActorCritic`, not only the MLPs it builds itself.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;

use hafo_ppo::envs::{PointMassConfig, PointMassEnv};
use hafo_ppo::tensors::{Tensor, TensorMap};
use hafo_ppo::{
    ActorCritic, AdamWConfig, IterationMetrics, MlpActorCritic, NetworkConfig, PpoConfig, PpoError,
    Rng, Runner, RunnerConfig, TrainConfig,
};

/// Another project's policy, as far as the trainer can tell: it owns an MLP actor-critic, forwards every call
/// to it and counts the actor's forward passes.
struct Counting {
    inner: MlpActorCritic,
    forwards: Arc<AtomicUsize>,
}

impl ActorCritic for Counting {
    fn actor_obs_dim(&self) -> usize {
        self.inner.actor_obs_dim()
    }
    fn critic_obs_dim(&self) -> usize {
        self.inner.critic_obs_dim()
    }
    fn action_dim(&self) -> usize {
        self.inner.action_dim()
    }
    fn action_std(&self) -> &[f32] {
        self.inner.action_std()
    }
    fn actor_forward(
        &mut self,
        obs: &[f32],
        batch: usize,
        mean: &mut [f32],
    ) -> Result<(), PpoError> {
        self.forwards.fetch_add(1, Ordering::Relaxed);
        self.inner.actor_forward(obs, batch, mean)
    }
    fn actor_backward(&mut self, d_mean: &[f32], d_std: &[f32]) -> Result<(), PpoError> {
        self.inner.actor_backward(d_mean, d_std)
    }
    fn critic_forward(
        &mut self,
        obs: &[f32],
        batch: usize,
        values: &mut [f32],
    ) -> Result<(), PpoError> {
        self.inner.critic_forward(obs, batch, values)
    }
    fn critic_backward(&mut self, d_values: &[f32]) -> Result<(), PpoError> {
        self.inner.critic_backward(d_values)
    }
    fn step_actor(&mut self, lr: f64, max_grad_norm: f64) -> f64 {
        self.inner.step_actor(lr, max_grad_norm)
    }
    fn step_critic(&mut self, lr: f64, max_grad_norm: f64) -> f64 {
        self.inner.step_critic(lr, max_grad_norm)
    }
    fn save_tensors(&self, prefix: &str, out: &mut Vec<Tensor>) {
        self.inner.save_tensors(prefix, out);
    }
    fn load_tensors(&mut self, prefix: &str, map: &TensorMap) -> Result<(), PpoError> {
        self.inner.load_tensors(prefix, map)
    }
    fn export_actor(&self, prefix: &str, out: &mut Vec<Tensor>) -> serde_json::Value {
        self.inner.export_actor(prefix, out)
    }
}

fn net() -> NetworkConfig {
    NetworkConfig {
        actor_hidden: vec![64, 64],
        critic_hidden: vec![64, 64],
        init_std: 1.0,
        ..NetworkConfig::default()
    }
}

fn train_config() -> TrainConfig {
    TrainConfig {
        ppo: PpoConfig {
            num_steps_per_env: 24,
            ..PpoConfig::default()
        },
        agents: vec![net()],
        threads: 1,
        ..TrainConfig::default()
    }
}

fn env() -> PointMassEnv {
    PointMassEnv::new(PointMassConfig {
        num_envs: 128,
        seed: 5,
        ..PointMassConfig::default()
    })
}

fn quiet() -> RunnerConfig {
    RunnerConfig {
        seed: 3,
        print_interval: 0,
        ..RunnerConfig::default()
    }
}

/// A counting policy for the point mass (observation 4, critic observation 8, action 2), from `seed`.
fn counting(seed: u64, actions: usize) -> (Box<dyn ActorCritic>, Arc<AtomicUsize>) {
    let forwards = Arc::new(AtomicUsize::new(0));
    let inner = MlpActorCritic::new(
        4,
        8,
        actions,
        &net(),
        AdamWConfig::default(),
        &mut Rng::new(seed),
    )
    .unwrap();
    let p = Counting {
        inner,
        forwards: Arc::clone(&forwards),
    };
    (Box::new(p), forwards)
}

/// The runner trains a policy it did not build: the point mass is solved as with its own networks
/// (tests/learning.rs's threshold) and every action came from the plugged-in policy.
#[test]
fn runner_trains_a_custom_actor_critic() {
    let (policy, forwards) = counting(11, 2);
    let mut runner = Runner::with_policies(env(), train_config(), quiet(), vec![policy]).unwrap();
    runner.learn(120).unwrap();
    // Rollout forwards (24 per iteration) plus the update's mini-batch forwards.
    assert!(
        forwards.load(Ordering::Relaxed) >= 120 * 24,
        "{}",
        forwards.load(Ordering::Relaxed)
    );
    let cfg = PointMassConfig {
        num_envs: 256,
        ..runner.env.config().clone()
    };
    let ppo = &mut runner.ppo;
    let ret = PointMassEnv::evaluate(&cfg, 999, |obs, actions| {
        let critic = vec![0.0; obs.len() * 2];
        ppo.act_inference(&[obs.to_vec(), critic], actions)
            .expect("inference");
    });
    assert!(
        ret > -1.6,
        "final mean return {ret} below the point mass's solved threshold -1.6"
    );
}

/// A policy whose widths do not fit its agent is refused with an error, not a panic.
#[test]
fn a_policy_of_the_wrong_width_is_refused() {
    let (policy, _) = counting(1, 3);
    let e = Runner::with_policies(env(), train_config(), quiet(), vec![policy])
        .err()
        .expect("an action width of 3 for an agent of 2 must be refused");
    assert!(e.to_string().contains("action"), "{e}");
    let e = Runner::with_policies(env(), train_config(), quiet(), Vec::new())
        .err()
        .expect("no policy for the one agent must be refused");
    assert!(e.to_string().contains("policies"), "{e}");
}

/// Checkpoints go through the trait: stopping, loading the checkpoint into freshly built custom policies (other
/// initial weights) and going on gives the uninterrupted run's metrics.
#[test]
fn custom_policies_resume_exactly() {
    let dir = std::env::temp_dir().join(format!("hafo_ppo_custom_policy_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let rows = |m: Vec<IterationMetrics>| {
        m.iter()
            .map(IterationMetrics::without_timing)
            .collect::<Vec<_>>()
    };
    let mut full =
        Runner::with_policies(env(), train_config(), quiet(), vec![counting(11, 2).0]).unwrap();
    let expected = rows(full.learn(6).unwrap());
    let mut first =
        Runner::with_policies(env(), train_config(), quiet(), vec![counting(11, 2).0]).unwrap();
    let mut got = rows(first.learn(3).unwrap());
    let ckpt = dir.join("ckpt.safetensors");
    first.save_checkpoint(&ckpt).unwrap();
    drop(first);
    let mut second =
        Runner::with_policies(env(), train_config(), quiet(), vec![counting(99, 2).0]).unwrap();
    second.load_checkpoint(&ckpt).unwrap();
    got.extend(rows(second.learn(3).unwrap()));
    assert_eq!(got, expected);
    let _ = std::fs::remove_dir_all(&dir);
}

/// `learn_adjusting` calls its adjustment before every iteration, with the runner: a σ bound it sets shows in
/// the next iteration's metrics, and the run equals one that sets the same bound by hand between iterations.
#[test]
fn learn_adjusting_adjusts_before_every_iteration() {
    let schedule = |iteration: usize| if iteration >= 2 { Some(0.5) } else { None };
    let mut calls = 0;
    let mut adjusted = Runner::new(env(), train_config(), quiet()).unwrap();
    let rows = adjusted
        .learn_adjusting(
            4,
            |r| {
                calls += 1;
                let it = r.iteration();
                assert!(r.ppo.agents[0].policy.set_max_std(schedule(it)));
                Ok(())
            },
            |_| true,
        )
        .unwrap();
    assert_eq!(calls, 4);
    assert!(
        rows[0].agents[0].update.mean_std > 0.9,
        "{}",
        rows[0].agents[0].update.mean_std
    );
    assert!(rows[2..].iter().all(|m| m.agents[0].update.mean_std <= 0.5));
    let mut by_hand = Runner::new(env(), train_config(), quiet()).unwrap();
    let mut expected = Vec::new();
    for it in 0..4 {
        assert!(by_hand.ppo.agents[0].policy.set_max_std(schedule(it)));
        expected.push(by_hand.iterate().unwrap().without_timing());
    }
    let got: Vec<_> = rows.iter().map(IterationMetrics::without_timing).collect();
    assert_eq!(got, expected);
    // An adjustment's error stops the run with it.
    let e = adjusted
        .learn_adjusting(
            2,
            |_| {
                Err(PpoError::InvalidConfig {
                    field: "test",
                    value: String::new(),
                    reason: "stop",
                })
            },
            |_| true,
        )
        .unwrap_err();
    assert!(e.to_string().contains("stop"), "{e}");
}
