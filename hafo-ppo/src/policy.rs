//! The actor-critic interface PPO trains, and its implementation with faer MLPs.
//!
//! The trainer only needs network outputs and the ability to back-propagate given gradients of
//! the loss with respect to those outputs, so any framework (an autograd library, a GPU backend)
//! can implement [`ActorCritic`]: forward the batch, keep what backward needs, accept
//! `dL/dμ`, `dL/dσ`, `dL/dV`, clip the gradient norm and take an optimiser step.

use crate::adamw::{clip_grad_norm, AdamW, AdamWConfig};
use crate::error::{check_len, PpoError};
use crate::mlp::{Activation, Init, Mlp};
use crate::rng::Rng;
use crate::tensors::{Tensor, TensorData, TensorMap};
use serde::{Deserialize, Serialize};

/// A diagonal-Gaussian actor with a state-independent learned std, and a value critic.
pub trait ActorCritic: Send {
    /// Actor input width.
    fn actor_obs_dim(&self) -> usize;
    /// Critic input width.
    fn critic_obs_dim(&self) -> usize;
    /// Action width.
    fn action_dim(&self) -> usize;
    /// Current per-action standard deviation σ (the parameter itself, not its log).
    fn action_std(&self) -> &[f32];
    /// Action means `[batch][action_dim]` for `obs` `[batch][actor_obs_dim]`; keeps what
    /// [`ActorCritic::actor_backward`] needs.
    fn actor_forward(
        &mut self,
        obs: &[f32],
        batch: usize,
        mean: &mut [f32],
    ) -> Result<(), PpoError>;
    /// Back-propagates `dL/dμ` (`[batch][action_dim]`, batch of the last actor forward) and
    /// `dL/dσ` (`[action_dim]`) into the actor's gradients (overwriting them).
    fn actor_backward(&mut self, d_mean: &[f32], d_std: &[f32]) -> Result<(), PpoError>;
    /// Values `[batch]` of `obs` `[batch][critic_obs_dim]`; keeps what backward needs.
    fn critic_forward(
        &mut self,
        obs: &[f32],
        batch: usize,
        values: &mut [f32],
    ) -> Result<(), PpoError>;
    /// Back-propagates `dL/dV` (`[batch]`) into the critic's gradients (overwriting them).
    fn critic_backward(&mut self, d_values: &[f32]) -> Result<(), PpoError>;
    /// Clips the actor's gradient norm to `max_grad_norm` and takes one optimiser step with
    /// learning rate `lr`. Returns the norm before clipping.
    fn step_actor(&mut self, lr: f64, max_grad_norm: f64) -> f64;
    /// Same for the critic.
    fn step_critic(&mut self, lr: f64, max_grad_norm: f64) -> f64;
    /// Appends every trainable and optimiser tensor, names prefixed by `prefix`.
    fn save_tensors(&self, prefix: &str, out: &mut Vec<Tensor>);
    /// Restores what [`ActorCritic::save_tensors`] wrote.
    fn load_tensors(&mut self, prefix: &str, map: &TensorMap) -> Result<(), PpoError>;
    /// Appends the inference-only actor tensors and returns a JSON description of how to
    /// evaluate them (the export format of `docs/ppo.md`).
    fn export_actor(&self, prefix: &str, out: &mut Vec<Tensor>) -> serde_json::Value;
    /// How many threads the networks' matrix products may use (1: sequential). The trainer calls it once,
    /// with `TrainConfig::threads` under `Parallelism::Matmul` and 1 otherwise; the default ignores it.
    fn set_matmul_threads(&mut self, _threads: usize) {}
    /// Replaces the upper bound on σ (`None`: no bound) and applies it at once; a schedule calls it between
    /// iterations (`Runner::learn_adjusting`). Returns `false` (the default) when the policy has no such
    /// bound, in which case nothing changed.
    fn set_max_std(&mut self, _max_std: Option<f32>) -> bool {
        false
    }
    /// The gradients the last backward passes left (what [`ActorCritic::step_actor`] and
    /// [`ActorCritic::step_critic`] will apply), for adding the gradients of several blocks of a mini-batch
    /// (reduction blocks, data-parallel training). `None` (the default): unsupported, and the trainer then
    /// refuses more than one reduction block.
    fn gradients_mut(&mut self) -> Option<GradientsMut<'_>> {
        None
    }
}

/// Mutable views of an [`ActorCritic`]'s gradients ([`ActorCritic::gradients_mut`]).
#[derive(Debug)]
pub struct GradientsMut<'a> {
    /// The actor network's parameter gradients (without σ).
    pub actor: &'a mut [f32],
    /// The gradient of σ, `[action_dim]`.
    pub std: &'a mut [f32],
    /// The critic network's parameter gradients.
    pub critic: &'a mut [f32],
}

/// Network shape and initialisation of one agent.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct NetworkConfig {
    /// Actor hidden widths.
    pub actor_hidden: Vec<usize>,
    /// Critic hidden widths.
    pub critic_hidden: Vec<usize>,
    /// Hidden activation.
    pub activation: Activation,
    /// Initial σ for every action of this agent (FALCON: 0.8 lower body, 0.6 upper body).
    pub init_std: f32,
    /// Upper bound on every σ of this agent, applied after each optimiser step (and to σ read from a
    /// checkpoint). `None` (the default, rsl_rl's behaviour): σ is free. Must be at least `init_std`.
    pub max_std: Option<f32>,
    /// Weight initialisation of the actor.
    pub actor_init: Init,
    /// Weight initialisation of the critic.
    pub critic_init: Init,
    /// Rows per block of the networks' blocked forward and backward passes (docs/ppo.md item 5);
    /// changes speed and the rounding of gradient sums only.
    pub block_rows: usize,
}

impl Default for NetworkConfig {
    fn default() -> Self {
        Self {
            actor_hidden: vec![512, 256, 128],
            critic_hidden: vec![512, 256, 128],
            activation: Activation::Elu,
            init_std: 1.0,
            max_std: None,
            actor_init: Init::TorchDefault,
            critic_init: Init::TorchDefault,
            block_rows: crate::mlp::DEFAULT_BLOCK_ROWS,
        }
    }
}

/// Our [`ActorCritic`]: two faer MLPs, a std vector, two AdamW optimisers.
#[derive(Clone, Debug)]
pub struct MlpActorCritic {
    /// Actor network (obs → μ).
    pub actor: Mlp<f32>,
    /// Critic network (critic obs → V).
    pub critic: Mlp<f32>,
    /// Learned σ per action.
    pub std: Vec<f32>,
    /// Gradient of σ.
    pub std_grad: Vec<f32>,
    /// Actor optimiser over `[actor params..., std...]`.
    pub actor_opt: AdamW<f32>,
    /// Critic optimiser.
    pub critic_opt: AdamW<f32>,
    /// Upper bound on σ ([`NetworkConfig::max_std`]).
    pub max_std: Option<f32>,
}

impl MlpActorCritic {
    /// Builds the networks with `config`, drawing initial weights from `rng`.
    pub fn new(
        actor_obs: usize,
        critic_obs: usize,
        actions: usize,
        config: &NetworkConfig,
        adamw: AdamWConfig,
        rng: &mut Rng,
    ) -> Result<Self, PpoError> {
        if !(config.init_std.is_finite() && config.init_std > 0.0) {
            return Err(PpoError::InvalidConfig {
                field: "init_std",
                value: config.init_std.to_string(),
                reason: "must be finite and positive",
            });
        }
        if let Some(m) = config.max_std {
            if !(m.is_finite() && m >= config.init_std) {
                return Err(PpoError::InvalidConfig {
                    field: "max_std",
                    value: m.to_string(),
                    reason: "must be finite and at least init_std",
                });
            }
        }
        if config.block_rows == 0 {
            return Err(PpoError::InvalidConfig {
                field: "block_rows",
                value: config.block_rows.to_string(),
                reason: "must be positive",
            });
        }
        let sizes = |input: usize, hidden: &[usize], out: usize| {
            let mut s = vec![input];
            s.extend_from_slice(hidden);
            s.push(out);
            s
        };
        let mut actor = Mlp::new(
            &sizes(actor_obs, &config.actor_hidden, actions),
            config.activation,
            config.actor_init,
            rng,
        )?;
        let mut critic = Mlp::new(
            &sizes(critic_obs, &config.critic_hidden, 1),
            config.activation,
            config.critic_init,
            rng,
        )?;
        actor.set_block_rows(config.block_rows);
        critic.set_block_rows(config.block_rows);
        let actor_opt = AdamW::new(actor.params().len() + actions, adamw);
        let critic_opt = AdamW::new(critic.params().len(), adamw);
        Ok(Self {
            actor,
            critic,
            std: vec![config.init_std; actions],
            std_grad: vec![0.0; actions],
            actor_opt,
            critic_opt,
            max_std: config.max_std,
        })
    }

    /// Applies [`NetworkConfig::max_std`] to σ.
    fn bound_std(&mut self) {
        if let Some(m) = self.max_std {
            for s in &mut self.std {
                *s = s.min(m);
            }
        }
    }
}

fn layer_tensors(prefix: &str, mlp: &Mlp<f32>, out: &mut Vec<Tensor>) -> Vec<serde_json::Value> {
    let mut names = Vec::new();
    for l in 0..mlp.num_layers() {
        let (w, b) = mlp.layer_ranges(l);
        let (n_in, n_out) = (mlp.sizes()[l], mlp.sizes()[l + 1]);
        let wn = format!("{prefix}.{l}.weight");
        let bn = format!("{prefix}.{l}.bias");
        out.push(Tensor::f32(
            wn.clone(),
            vec![n_out, n_in],
            mlp.params()[w].to_vec(),
        ));
        out.push(Tensor::f32(
            bn.clone(),
            vec![n_out],
            mlp.params()[b].to_vec(),
        ));
        names.push(serde_json::json!({"weight": wn, "bias": bn}));
    }
    names
}

fn load_layers(prefix: &str, mlp: &mut Mlp<f32>, map: &TensorMap) -> Result<(), PpoError> {
    for l in 0..mlp.num_layers() {
        let (w, b) = mlp.layer_ranges(l);
        let wv = map.f32(&format!("{prefix}.{l}.weight"), w.len())?.to_vec();
        let bv = map.f32(&format!("{prefix}.{l}.bias"), b.len())?.to_vec();
        mlp.params_mut()[w].copy_from_slice(&wv);
        mlp.params_mut()[b].copy_from_slice(&bv);
    }
    Ok(())
}

fn save_adam(prefix: &str, opt: &AdamW<f32>, out: &mut Vec<Tensor>) {
    out.push(Tensor::f32(
        format!("{prefix}.exp_avg"),
        vec![opt.m.len()],
        opt.m.clone(),
    ));
    out.push(Tensor::f32(
        format!("{prefix}.exp_avg_sq"),
        vec![opt.v.len()],
        opt.v.clone(),
    ));
    out.push(Tensor {
        name: format!("{prefix}.step"),
        shape: vec![],
        data: TensorData::I64(vec![opt.step as i64]),
    });
}

fn load_adam(prefix: &str, opt: &mut AdamW<f32>, map: &TensorMap) -> Result<(), PpoError> {
    let n = opt.m.len();
    opt.m
        .copy_from_slice(map.f32(&format!("{prefix}.exp_avg"), n)?);
    opt.v
        .copy_from_slice(map.f32(&format!("{prefix}.exp_avg_sq"), n)?);
    let step = map.i64(&format!("{prefix}.step"))?;
    opt.step = step.first().copied().unwrap_or(0).max(0) as u64;
    Ok(())
}

impl ActorCritic for MlpActorCritic {
    fn actor_obs_dim(&self) -> usize {
        self.actor.input_dim()
    }
    fn critic_obs_dim(&self) -> usize {
        self.critic.input_dim()
    }
    fn action_dim(&self) -> usize {
        self.std.len()
    }
    fn action_std(&self) -> &[f32] {
        &self.std
    }
    fn actor_forward(
        &mut self,
        obs: &[f32],
        batch: usize,
        mean: &mut [f32],
    ) -> Result<(), PpoError> {
        check_len("actor mean buffer", batch * self.std.len(), mean.len())?;
        mean.copy_from_slice(self.actor.forward(obs, batch)?);
        Ok(())
    }
    fn actor_backward(&mut self, d_mean: &[f32], d_std: &[f32]) -> Result<(), PpoError> {
        check_len("std gradient", self.std.len(), d_std.len())?;
        self.std_grad.copy_from_slice(d_std);
        self.actor.backward(d_mean)
    }
    fn critic_forward(
        &mut self,
        obs: &[f32],
        batch: usize,
        values: &mut [f32],
    ) -> Result<(), PpoError> {
        check_len("value buffer", batch, values.len())?;
        values.copy_from_slice(self.critic.forward(obs, batch)?);
        Ok(())
    }
    fn critic_backward(&mut self, d_values: &[f32]) -> Result<(), PpoError> {
        self.critic.backward(d_values)
    }
    fn step_actor(&mut self, lr: f64, max_grad_norm: f64) -> f64 {
        let (params, grads) = self.actor.params_and_grads_mut();
        let norm = clip_grad_norm(&mut [&mut *grads, &mut self.std_grad], max_grad_norm);
        self.actor_opt.begin_step();
        let n = params.len();
        self.actor_opt.update(0, params, grads, lr);
        self.actor_opt.update(n, &mut self.std, &self.std_grad, lr);
        self.bound_std();
        norm
    }
    fn step_critic(&mut self, lr: f64, max_grad_norm: f64) -> f64 {
        let (params, grads) = self.critic.params_and_grads_mut();
        let norm = clip_grad_norm(&mut [&mut *grads], max_grad_norm);
        self.critic_opt.begin_step();
        self.critic_opt.update(0, params, grads, lr);
        norm
    }
    fn save_tensors(&self, prefix: &str, out: &mut Vec<Tensor>) {
        layer_tensors(&format!("{prefix}.actor"), &self.actor, out);
        out.push(Tensor::f32(
            format!("{prefix}.std"),
            vec![self.std.len()],
            self.std.clone(),
        ));
        layer_tensors(&format!("{prefix}.critic"), &self.critic, out);
        save_adam(&format!("{prefix}.actor_optimizer"), &self.actor_opt, out);
        save_adam(&format!("{prefix}.critic_optimizer"), &self.critic_opt, out);
    }
    fn load_tensors(&mut self, prefix: &str, map: &TensorMap) -> Result<(), PpoError> {
        load_layers(&format!("{prefix}.actor"), &mut self.actor, map)?;
        let n = self.std.len();
        self.std
            .copy_from_slice(map.f32(&format!("{prefix}.std"), n)?);
        self.bound_std();
        load_layers(&format!("{prefix}.critic"), &mut self.critic, map)?;
        load_adam(
            &format!("{prefix}.actor_optimizer"),
            &mut self.actor_opt,
            map,
        )?;
        load_adam(
            &format!("{prefix}.critic_optimizer"),
            &mut self.critic_opt,
            map,
        )
    }
    fn export_actor(&self, prefix: &str, out: &mut Vec<Tensor>) -> serde_json::Value {
        let layers = layer_tensors(&format!("{prefix}.actor"), &self.actor, out);
        out.push(Tensor::f32(
            format!("{prefix}.std"),
            vec![self.std.len()],
            self.std.clone(),
        ));
        serde_json::json!({
            "type": "mlp",
            "sizes": self.actor.sizes(),
            "activation": self.actor.activation(),
            "output_activation": "identity",
            "layers": layers,
            "std": format!("{prefix}.std"),
        })
    }
    fn set_max_std(&mut self, max_std: Option<f32>) -> bool {
        self.max_std = max_std;
        self.bound_std();
        true
    }
    fn set_matmul_threads(&mut self, threads: usize) {
        let par = if threads > 1 {
            faer::Par::rayon(threads)
        } else {
            faer::Par::Seq
        };
        self.actor.set_par(par);
        self.critic.set_par(par);
    }
    fn gradients_mut(&mut self) -> Option<GradientsMut<'_>> {
        Some(GradientsMut {
            actor: self.actor.params_and_grads_mut().1,
            std: &mut self.std_grad,
            critic: self.critic.params_and_grads_mut().1,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn net(init_std: f32, max_std: Option<f32>) -> NetworkConfig {
        NetworkConfig {
            actor_hidden: vec![8],
            critic_hidden: vec![8],
            init_std,
            max_std,
            ..NetworkConfig::default()
        }
    }

    /// A σ bound below the initial σ is refused by name.
    #[test]
    fn max_std_below_init_is_refused() {
        let e = MlpActorCritic::new(
            3,
            3,
            2,
            &net(0.5, Some(0.4)),
            AdamWConfig::default(),
            &mut Rng::new(1),
        )
        .unwrap_err();
        assert!(e.to_string().contains("max_std"), "{e}");
        let e = MlpActorCritic::new(
            3,
            3,
            2,
            &net(0.5, Some(f32::NAN)),
            AdamWConfig::default(),
            &mut Rng::new(1),
        )
        .unwrap_err();
        assert!(e.to_string().contains("max_std"), "{e}");
    }

    /// Optimiser steps that push σ up stop at the bound; without one σ passes it; steps that push σ down are
    /// not affected by it.
    #[test]
    fn max_std_holds_sigma_after_steps() {
        let run = |max_std: Option<f32>, sign: f32| {
            let mut p = MlpActorCritic::new(
                3,
                3,
                2,
                &net(0.4, max_std),
                AdamWConfig::default(),
                &mut Rng::new(7),
            )
            .unwrap();
            for _ in 0..50 {
                // A loss gradient that asks for a larger (sign −1) or smaller (sign +1) σ.
                p.std_grad.fill(sign);
                p.step_actor(1e-2, 1e9);
            }
            p.std.clone()
        };
        assert!(run(Some(0.45), -1.0).iter().all(|&s| s == 0.45));
        assert!(run(None, -1.0).iter().all(|&s| s > 0.6));
        let down = run(Some(0.45), 1.0);
        assert_eq!(down, run(None, 1.0));
        assert!(down.iter().all(|&s| s < 0.4));
    }

    /// A bound set between steps applies at once and holds after; lifting it lets σ grow again.
    #[test]
    fn set_max_std_applies_at_once() {
        let mut p = MlpActorCritic::new(
            3,
            3,
            2,
            &net(0.8, None),
            AdamWConfig::default(),
            &mut Rng::new(2),
        )
        .unwrap();
        assert!(p.set_max_std(Some(0.3)));
        assert_eq!(p.std, vec![0.3, 0.3]);
        p.std_grad.fill(-1.0);
        p.step_actor(1e-2, 1e9);
        assert_eq!(p.std, vec![0.3, 0.3]);
        assert!(p.set_max_std(None));
        p.step_actor(1e-2, 1e9);
        assert!(p.std.iter().all(|&s| s > 0.3));
    }

    /// σ read from a checkpoint saved without a bound is bounded on load.
    #[test]
    fn max_std_bounds_loaded_sigma() {
        let mut free = MlpActorCritic::new(
            3,
            3,
            2,
            &net(0.9, None),
            AdamWConfig::default(),
            &mut Rng::new(3),
        )
        .unwrap();
        free.std = vec![0.9, 0.3];
        let mut tensors = Vec::new();
        free.save_tensors("a", &mut tensors);
        let map = TensorMap {
            tensors: tensors.into_iter().map(|t| (t.name.clone(), t)).collect(),
            ..TensorMap::default()
        };
        let mut bounded = MlpActorCritic::new(
            3,
            3,
            2,
            &net(0.4, Some(0.5)),
            AdamWConfig::default(),
            &mut Rng::new(3),
        )
        .unwrap();
        bounded.load_tensors("a", &map).unwrap();
        assert_eq!(bounded.std, vec![0.5, 0.3]);
    }
}
