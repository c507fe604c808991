//! The PPO update: per mini-batch, the KL check and learning-rate rule, the clipped surrogate and value
//! losses, back-propagation, gradient clipping and the optimiser steps ([`Agent::update_on_batch`]); over
//! the rollout, the epochs of mini-batches every agent learns on ([`MultiAgentPpo::update`]).

use crate::error::{check_len, PpoError};
use crate::loss::{
    actor_loss, adapt_learning_rate, gaussian_kl, value_loss, ActorBatch, CriticBatch,
};
use crate::rng::Rng;

use super::agent::{Agent, AgentUpdateStats, RolloutBatch};
use super::config::{LrSchedule, PpoConfig};
use super::multi_agent::MultiAgentPpo;

impl Agent {
    /// Runs this agent's PPO steps on `batch`, one per entry of `minibatches` (sample indices into the batch),
    /// in order, exactly as [`MultiAgentPpo::update`] does on a rollout: the KL check and learning-rate rule,
    /// the clipped surrogate and value losses, gradient clipping and the AdamW steps. Returns the statistics of
    /// every step (with the learning rate after it).
    ///
    /// # Errors
    /// Lengths that do not fit the agent's networks, an index outside the batch, or a non-finite loss.
    pub fn update_on_batch(
        &mut self,
        cfg: &PpoConfig,
        batch: &RolloutBatch,
        minibatches: &[Vec<usize>],
    ) -> Result<Vec<AgentUpdateStats>, PpoError> {
        let a = self.spec.action_dim;
        let (da, dc) = (self.policy.actor_obs_dim(), self.policy.critic_obs_dim());
        let n = batch.log_probs.len();
        check_len("batch actor_obs", n * da, batch.actor_obs.len())?;
        check_len("batch critic_obs", n * dc, batch.critic_obs.len())?;
        check_len("batch actions", n * a, batch.actions.len())?;
        check_len("batch means", n * a, batch.means.len())?;
        check_len("batch old_std", a, batch.old_std.len())?;
        for (what, v) in [
            ("batch values", batch.values),
            ("batch advantages", batch.advantages),
            ("batch returns", batch.returns),
        ] {
            check_len(what, n, v.len())?;
        }
        if let Some(&i) = minibatches.iter().flatten().find(|&&i| i >= n) {
            return Err(PpoError::InvalidConfig {
                field: "minibatch index",
                value: i.to_string(),
                reason: "outside the batch",
            });
        }
        // The batch takes the place of the rollout storage for these steps; the storage comes back after.
        let rollout = std::mem::take(&mut self.storage);
        let s = &mut self.storage;
        s.actions = batch.actions.to_vec();
        s.log_probs = batch.log_probs.to_vec();
        s.means = batch.means.to_vec();
        s.old_std = batch.old_std.to_vec();
        s.values = batch.values.to_vec();
        s.advantages = batch.advantages.to_vec();
        s.returns = batch.returns.to_vec();
        let largest = minibatches.iter().map(Vec::len).max().unwrap_or(0);
        let m = &mut self.scratch;
        for (buf, width) in [
            (&mut m.actions, a),
            (&mut m.old_mean, a),
            (&mut m.mean, a),
            (&mut m.d_mean, a),
            (&mut m.old_log_prob, 1),
            (&mut m.advantages, 1),
            (&mut m.returns, 1),
            (&mut m.old_values, 1),
            (&mut m.values, 1),
            (&mut m.log_prob, 1),
            (&mut m.d_values, 1),
        ] {
            if buf.len() < largest * width {
                buf.resize(largest * width, 0.0);
            }
        }
        let mut stats = Vec::with_capacity(minibatches.len());
        let (mut ao, mut co) = (Vec::new(), Vec::new());
        for idx in minibatches {
            ao.clear();
            co.clear();
            for &i in idx {
                ao.extend_from_slice(&batch.actor_obs[i * da..(i + 1) * da]);
                co.extend_from_slice(&batch.critic_obs[i * dc..(i + 1) * dc]);
            }
            let step = self.update_minibatch(cfg, &ao, &co, idx);
            let mut st = match step {
                Ok(st) => st,
                Err(e) => {
                    self.storage = rollout;
                    return Err(e);
                }
            };
            st.learning_rate = self.learning_rate;
            let std = self.policy.action_std();
            st.mean_std = std.iter().map(|&x| x as f64).sum::<f64>() / std.len().max(1) as f64;
            stats.push(st);
        }
        self.storage = rollout;
        Ok(stats)
    }

    /// One PPO step on the mini-batch `idx` (rows of the flattened rollout).
    pub(super) fn update_minibatch(
        &mut self,
        cfg: &PpoConfig,
        actor_obs: &[f32],
        critic_obs: &[f32],
        idx: &[usize],
    ) -> Result<AgentUpdateStats, PpoError> {
        let (a, b) = (self.spec.action_dim, idx.len());
        let (s, m) = (&self.storage, &mut self.scratch);
        // Gather this agent's rollout rows.
        for (r, &i) in idx.iter().enumerate() {
            m.actions[r * a..(r + 1) * a].copy_from_slice(&s.actions[i * a..(i + 1) * a]);
            m.old_mean[r * a..(r + 1) * a].copy_from_slice(&s.means[i * a..(i + 1) * a]);
            m.old_log_prob[r] = s.log_probs[i];
            m.advantages[r] = s.advantages[i];
            m.returns[r] = s.returns[i];
            m.old_values[r] = s.values[i];
        }
        // Actor forward, then the KL check that may change the learning rate of this step.
        self.policy
            .actor_forward(actor_obs, b, &mut m.mean[..b * a])?;
        let mut stats = AgentUpdateStats::default();
        if cfg.schedule == LrSchedule::Adaptive {
            let kl = gaussian_kl(
                &m.old_mean[..b * a],
                &s.old_std,
                &m.mean[..b * a],
                self.policy.action_std(),
            );
            self.learning_rate = adapt_learning_rate(
                self.learning_rate,
                kl,
                cfg.desired_kl,
                cfg.lr_factor,
                cfg.min_lr,
                cfg.max_lr,
            );
            stats.kl = kl;
        }
        // Actor loss and back-propagation.
        let al = actor_loss(
            &m.mean[..b * a],
            self.policy.action_std(),
            ActorBatch {
                actions: &m.actions[..b * a],
                old_log_prob: &m.old_log_prob[..b],
                advantages: &m.advantages[..b],
            },
            cfg.clip_param,
            cfg.agent_entropy_coefs
                .get(self.index)
                .copied()
                .unwrap_or(cfg.entropy_coef),
            &mut m.log_prob[..b],
            &mut m.d_mean[..b * a],
            &mut m.d_std,
        );
        if !al.loss.is_finite() {
            return Err(PpoError::NonFinite {
                what: format!("agent {} actor loss", self.index),
                value: al.loss,
            });
        }
        self.policy.actor_backward(&m.d_mean[..b * a], &m.d_std)?;
        // Critic loss and back-propagation.
        self.policy
            .critic_forward(critic_obs, b, &mut m.values[..b])?;
        let clip = cfg.use_clipped_value_loss.then_some(cfg.clip_param);
        let vl = value_loss(
            &m.values[..b],
            CriticBatch {
                old_values: &m.old_values[..b],
                returns: &m.returns[..b],
            },
            clip,
            cfg.value_loss_coef,
            &mut m.d_values[..b],
        );
        if !vl.is_finite() {
            return Err(PpoError::NonFinite {
                what: format!("agent {} value loss", self.index),
                value: vl,
            });
        }
        self.policy.critic_backward(&m.d_values[..b])?;
        // Clip each network's gradient and step both optimisers with the (new) learning rate.
        stats.actor_grad_norm = self
            .policy
            .step_actor(self.learning_rate, cfg.max_grad_norm);
        stats.critic_grad_norm = self
            .policy
            .step_critic(self.learning_rate, cfg.max_grad_norm);
        stats.value_loss = vl;
        stats.surrogate_loss = al.surrogate;
        stats.entropy = al.entropy;
        stats.clip_fraction = al.clip_fraction;
        Ok(stats)
    }
}

impl MultiAgentPpo {
    /// The PPO update: `num_learning_epochs` passes over one random permutation of the rollout
    /// cut into `num_mini_batches` mini-batches; every agent learns on every mini-batch.
    pub fn update(&mut self, rng: &mut Rng) -> Result<Vec<AgentUpdateStats>, PpoError> {
        let batch = self.spec.num_envs * self.config.num_steps_per_env;
        if self.step != self.config.num_steps_per_env {
            return Err(PpoError::InvalidConfig {
                field: "rollout step",
                value: self.step.to_string(),
                reason: "rollout incomplete",
            });
        }
        let mb = batch / self.config.num_mini_batches;
        let mut perm = std::mem::take(&mut self.perm);
        rng.permutation(batch, &mut perm);
        let mut totals = vec![AgentUpdateStats::default(); self.agents.len()];
        let updates = (self.config.num_learning_epochs * self.config.num_mini_batches) as f64;
        let used: Vec<bool> = (0..self.spec.obs_groups.len())
            .map(|g| {
                self.spec
                    .agents
                    .iter()
                    .any(|a| a.actor_obs == g || a.critic_obs == g)
            })
            .collect();
        for _epoch in 0..self.config.num_learning_epochs {
            for chunk in perm.chunks_exact(mb).take(self.config.num_mini_batches) {
                // Gather the observation rows of this mini-batch once per group.
                for (g, group) in self.spec.obs_groups.iter().enumerate() {
                    if !used[g] {
                        continue;
                    }
                    let d = group.dim;
                    let (src, dst) = (&self.obs[g], &mut self.mb_obs[g]);
                    for (r, &i) in chunk.iter().enumerate() {
                        dst[r * d..(r + 1) * d].copy_from_slice(&src[i * d..(i + 1) * d]);
                    }
                }
                let mb_obs = std::mem::take(&mut self.mb_obs);
                let cfg = self.config.clone();
                let result = self.for_each_agent(|agent| {
                    let (ag, cg) = (agent.spec.actor_obs, agent.spec.critic_obs);
                    agent.update_minibatch(&cfg, &mb_obs[ag], &mb_obs[cg], chunk)
                });
                self.mb_obs = mb_obs;
                for (tot, s) in totals.iter_mut().zip(result?) {
                    tot.value_loss += s.value_loss / updates;
                    tot.surrogate_loss += s.surrogate_loss / updates;
                    tot.entropy += s.entropy / updates;
                    tot.kl += s.kl / updates;
                    tot.clip_fraction += s.clip_fraction / updates;
                    tot.actor_grad_norm += s.actor_grad_norm / updates;
                    tot.critic_grad_norm += s.critic_grad_norm / updates;
                }
            }
        }
        self.perm = perm;
        for (tot, agent) in totals.iter_mut().zip(&self.agents) {
            tot.learning_rate = agent.learning_rate;
            let std = agent.policy.action_std();
            tot.mean_std = std.iter().map(|&s| s as f64).sum::<f64>() / std.len() as f64;
        }
        self.step = 0;
        Ok(totals)
    }
}
