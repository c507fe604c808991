//! One PPO learner ([`Agent`]): its policy, learning rate, rollout storage and scratch, and how it
//! samples actions during a rollout; the statistics an update reports ([`AgentUpdateStats`]) and an
//! offline batch it can learn on ([`RolloutBatch`]).

use crate::env::AgentSpec;
use crate::error::PpoError;
use crate::loss::gaussian_log_prob;
use crate::policy::ActorCritic;

use super::storage::{AgentScratch, AgentStorage};

/// Statistics of one agent's update, averaged over all mini-batch steps.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct AgentUpdateStats {
    /// Mean value loss (before the coefficient).
    pub value_loss: f64,
    /// Mean clipped surrogate loss.
    pub surrogate_loss: f64,
    /// Mean policy entropy.
    pub entropy: f64,
    /// Mean KL between rollout and current policy (0 with the fixed schedule).
    pub kl: f64,
    /// Mean fraction of clipped ratios.
    pub clip_fraction: f64,
    /// Mean actor gradient norm before clipping.
    pub actor_grad_norm: f64,
    /// Mean critic gradient norm before clipping.
    pub critic_grad_norm: f64,
    /// Learning rate after the update.
    pub learning_rate: f64,
    /// Mean action σ after the update.
    pub mean_std: f64,
}

/// One agent's rollout, flattened over samples, for running an update outside [`crate::Runner`] (a check
/// against a reference implementation, offline data). Per-sample rows: `actor_obs` `[n][actor dim]`,
/// `critic_obs` `[n][critic dim]`, `actions` and `means` (the rollout policy's means) `[n][action dim]`;
/// `log_probs`, `values`, `advantages` (already normalised if wanted) and `returns` `[n]`; `old_std` is the
/// rollout policy's σ.
#[derive(Clone, Copy, Debug)]
pub struct RolloutBatch<'a> {
    /// Actor observations (already normalised if the trainer normalises).
    pub actor_obs: &'a [f32],
    /// Critic observations.
    pub critic_obs: &'a [f32],
    /// Sampled actions.
    pub actions: &'a [f32],
    /// Log-probabilities of the actions under the rollout policy.
    pub log_probs: &'a [f32],
    /// Rollout policy means.
    pub means: &'a [f32],
    /// Rollout policy σ per action.
    pub old_std: &'a [f32],
    /// Critic values at collection.
    pub values: &'a [f32],
    /// Advantages.
    pub advantages: &'a [f32],
    /// Value targets.
    pub returns: &'a [f32],
}

/// One PPO learner: its policy, learning rate and rollout data.
pub struct Agent {
    /// The agent's slot in the environment.
    pub spec: AgentSpec,
    /// Actor and critic (with their optimisers).
    pub policy: Box<dyn ActorCritic>,
    /// Current learning rate (actor and critic share it).
    pub learning_rate: f64,
    pub(super) index: usize,
    pub(super) storage: AgentStorage,
    pub(super) scratch: AgentScratch,
}

impl Agent {
    pub(super) fn check_std(&self) -> Result<(), PpoError> {
        for (i, &s) in self.policy.action_std().iter().enumerate() {
            if !(s.is_finite() && s > 0.0) {
                return Err(PpoError::NonPositiveStd {
                    agent: self.index,
                    index: i,
                    value: s,
                });
            }
        }
        Ok(())
    }

    /// Samples actions for rollout step `t` from normalised observations of `n` envs.
    pub(super) fn act(
        &mut self,
        t: usize,
        n: usize,
        actor_obs: &[f32],
        critic_obs: &[f32],
    ) -> Result<(), PpoError> {
        self.check_std()?;
        let a = self.spec.action_dim;
        let s = &mut self.storage;
        let mean = &mut s.means[t * n * a..(t + 1) * n * a];
        self.policy.actor_forward(actor_obs, n, mean)?;
        // a = μ + σ ε with the pre-drawn standard normals ε.
        let std = self.policy.action_std();
        let actions = &mut s.actions[t * n * a..(t + 1) * n * a];
        for ((act, &mu), (k, &eps)) in actions
            .iter_mut()
            .zip(mean.iter())
            .zip(self.scratch.noise.iter().enumerate())
        {
            *act = mu + std[k % a] * eps;
        }
        gaussian_log_prob(mean, std, actions, &mut s.log_probs[t * n..(t + 1) * n]);
        self.policy
            .critic_forward(critic_obs, n, &mut s.values[t * n..(t + 1) * n])
    }
}
