//! Multi-agent PPO: rollout storage, returns and the mini-batch update, one independent PPO
//! learner per agent (FALCON's dual-agent scheme, each agent an rsl_rl PPO).

use crate::adamw::AdamWConfig;
use crate::env::{AgentSpec, EnvSpec, StepBuffers};
use crate::error::{check_len, PpoError};
use crate::gae::{bootstrap_time_outs, compute_gae, normalize};
use crate::loss::{
    actor_loss, adapt_learning_rate, gaussian_kl, gaussian_log_prob, value_loss, ActorBatch,
    CriticBatch,
};
use crate::normalizer::Normalizer;
use crate::policy::{ActorCritic, MlpActorCritic, NetworkConfig};
use crate::rng::Rng;
use crate::tensors::{Tensor, TensorMap};
use faer::Par;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Learning-rate schedule.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum LrSchedule {
    /// KL-adaptive (rsl_rl/FALCON), checked on every mini-batch.
    #[default]
    Adaptive,
    /// Constant learning rate.
    Fixed,
}

/// PPO hyper-parameters, shared by all agents. Defaults are HAFO's Table C.3 / FALCON's.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct PpoConfig {
    /// Environment steps per environment and iteration.
    pub num_steps_per_env: usize,
    /// Passes over the rollout per update.
    pub num_learning_epochs: usize,
    /// Mini-batches per epoch.
    pub num_mini_batches: usize,
    /// Discount γ.
    pub gamma: f64,
    /// GAE λ.
    pub lam: f64,
    /// Surrogate (and value) clip ε.
    pub clip_param: f64,
    /// Value-loss coefficient.
    pub value_loss_coef: f64,
    /// Clip the value loss around the rollout values.
    pub use_clipped_value_loss: bool,
    /// Entropy bonus coefficient.
    pub entropy_coef: f64,
    /// Per-agent entropy coefficients, in agent order, overriding `entropy_coef` (empty: every agent uses
    /// `entropy_coef`). An agent whose return is dominated by another agent's doing (HAFO's upper body, whose
    /// episodes end when the legs fail) may need a smaller one, or its σ drifts up.
    pub agent_entropy_coefs: Vec<f64>,
    /// Initial learning rate of every network.
    pub learning_rate: f64,
    /// Gradient-norm clip per network.
    pub max_grad_norm: f64,
    /// Learning-rate schedule.
    pub schedule: LrSchedule,
    /// Target KL of the adaptive schedule.
    pub desired_kl: f64,
    /// Factor the adaptive schedule multiplies/divides by.
    pub lr_factor: f64,
    /// Lower learning-rate bound of the adaptive schedule.
    pub min_lr: f64,
    /// Upper learning-rate bound of the adaptive schedule.
    pub max_lr: f64,
    /// Normalise advantages over the whole rollout, per agent.
    pub normalize_advantage: bool,
    /// Epsilon of the advantage normalisation.
    pub advantage_eps: f64,
    /// AdamW hyper-parameters.
    pub adamw: AdamWConfig,
    /// Empirical observation normalisation (per observation group).
    pub obs_normalization: bool,
    /// Epsilon added to σ by the observation normaliser.
    pub obs_normalization_eps: f64,
}

impl Default for PpoConfig {
    fn default() -> Self {
        Self {
            num_steps_per_env: 24,
            num_learning_epochs: 5,
            num_mini_batches: 4,
            gamma: 0.99,
            lam: 0.95,
            clip_param: 0.2,
            value_loss_coef: 1.0,
            use_clipped_value_loss: true,
            entropy_coef: 0.01,
            agent_entropy_coefs: Vec::new(),
            learning_rate: 1e-3,
            max_grad_norm: 1.0,
            schedule: LrSchedule::Adaptive,
            desired_kl: 0.01,
            lr_factor: 1.5,
            min_lr: 1e-5,
            max_lr: 1e-2,
            normalize_advantage: true,
            advantage_eps: 1e-8,
            adamw: AdamWConfig::default(),
            obs_normalization: false,
            obs_normalization_eps: 1e-2,
        }
    }
}

impl PpoConfig {
    /// Checks every field's range.
    pub fn validate(&self) -> Result<(), PpoError> {
        let bad = |field: &'static str, value: f64, reason: &'static str| {
            Err(PpoError::InvalidConfig {
                field,
                value: value.to_string(),
                reason,
            })
        };
        if self.num_steps_per_env == 0 {
            return bad("num_steps_per_env", 0.0, "must be positive");
        }
        if self.num_learning_epochs == 0 {
            return bad("num_learning_epochs", 0.0, "must be positive");
        }
        if self.num_mini_batches == 0 {
            return bad("num_mini_batches", 0.0, "must be positive");
        }
        for (field, v) in [("gamma", self.gamma), ("lam", self.lam)] {
            if !(0.0..=1.0).contains(&v) {
                return bad(field, v, "must be in [0, 1]");
            }
        }
        for (field, v) in [
            ("clip_param", self.clip_param),
            ("learning_rate", self.learning_rate),
            ("max_grad_norm", self.max_grad_norm),
            ("desired_kl", self.desired_kl),
            ("min_lr", self.min_lr),
            ("max_lr", self.max_lr),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return bad(field, v, "must be finite and positive");
            }
        }
        if !(self.lr_factor.is_finite() && self.lr_factor >= 1.0) {
            return bad("lr_factor", self.lr_factor, "must be >= 1");
        }
        for (field, v) in [
            ("value_loss_coef", self.value_loss_coef),
            ("entropy_coef", self.entropy_coef),
        ]
        .into_iter()
        .chain(
            self.agent_entropy_coefs
                .iter()
                .map(|&v| ("agent_entropy_coefs", v)),
        ) {
            if !(v.is_finite() && v >= 0.0) {
                return bad(field, v, "must be finite and non-negative");
            }
        }
        Ok(())
    }
}

/// How the update uses several threads (one level only).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Parallelism {
    /// Agents are processed concurrently, each network's products sequential.
    #[default]
    Agents,
    /// Agents in turn, faer splits each matrix product over the threads.
    Matmul,
}

/// Largest rollout the trainer allocates, in stored values (observations, actions, means and per-sample
/// scalars of every agent; 2^31 f32 values are 8 GiB): larger ones are refused with
/// [`PpoError::InvalidConfig`] instead of aborting on a failed allocation.
pub const MAX_ROLLOUT_ELEMENTS: usize = 1 << 31;

/// Most worker threads [`TrainConfig::threads`] may ask for (more is a typo, and building the pool would spawn
/// them all before failing).
pub const MAX_THREADS: usize = 1024;

/// Complete trainer configuration: PPO, one network config per agent, threading.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct TrainConfig {
    /// PPO hyper-parameters.
    pub ppo: PpoConfig,
    /// One entry per agent of the environment, in the same order.
    pub agents: Vec<NetworkConfig>,
    /// Worker threads (1 = fully sequential).
    pub threads: usize,
    /// Where the threads are used.
    pub parallelism: Parallelism,
}

impl Default for TrainConfig {
    fn default() -> Self {
        Self {
            ppo: PpoConfig::default(),
            agents: vec![NetworkConfig::default()],
            threads: 1,
            parallelism: Parallelism::Agents,
        }
    }
}

/// Rollout data of one agent, `[steps][envs]` (actions and means `[steps][envs][action_dim]`).
#[derive(Clone, Debug, Default)]
struct AgentStorage {
    actions: Vec<f32>,
    rewards: Vec<f32>,
    values: Vec<f32>,
    log_probs: Vec<f32>,
    means: Vec<f32>,
    old_std: Vec<f32>,
    advantages: Vec<f32>,
    returns: Vec<f32>,
}

/// Mini-batch and rollout scratch of one agent.
#[derive(Clone, Debug, Default)]
struct AgentScratch {
    noise: Vec<f32>,
    actions: Vec<f32>,
    old_log_prob: Vec<f32>,
    old_mean: Vec<f32>,
    advantages: Vec<f32>,
    returns: Vec<f32>,
    old_values: Vec<f32>,
    mean: Vec<f32>,
    values: Vec<f32>,
    log_prob: Vec<f32>,
    d_mean: Vec<f32>,
    d_std: Vec<f32>,
    d_values: Vec<f32>,
}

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
    index: usize,
    storage: AgentStorage,
    scratch: AgentScratch,
}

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

    fn check_std(&self) -> Result<(), PpoError> {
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
    fn act(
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

    /// One PPO step on the mini-batch `idx` (rows of the flattened rollout).
    fn update_minibatch(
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

/// N independent PPO learners acting on slices of one joint action.
pub struct MultiAgentPpo {
    /// Hyper-parameters.
    pub config: PpoConfig,
    /// Environment description the trainer was built for.
    pub spec: EnvSpec,
    /// The learners, in the environment's agent order.
    pub agents: Vec<Agent>,
    /// One normaliser per observation group (`None` when normalisation is off).
    pub normalizers: Vec<Option<Normalizer>>,
    obs: Vec<Vec<f32>>,
    dones: Vec<bool>,
    step: usize,
    mb_obs: Vec<Vec<f32>>,
    last_obs: Vec<Vec<f32>>,
    perm: Vec<usize>,
    threads: usize,
    parallelism: Parallelism,
    pool: Option<rayon::ThreadPool>,
}

impl MultiAgentPpo {
    /// Builds the learners with our faer MLP actor-critics.
    pub fn new(spec: &EnvSpec, config: &TrainConfig, rng: &mut Rng) -> Result<Self, PpoError> {
        check_len(
            "TrainConfig.agents (one network config per env agent)",
            spec.agents.len(),
            config.agents.len(),
        )?;
        let mut policies: Vec<Box<dyn ActorCritic>> = Vec::new();
        for (a, net) in spec.agents.iter().zip(&config.agents) {
            let p = MlpActorCritic::new(
                spec.obs_groups[a.actor_obs].dim,
                spec.obs_groups[a.critic_obs].dim,
                a.action_dim,
                net,
                config.ppo.adamw,
                rng,
            )?;
            policies.push(Box::new(p));
        }
        Self::with_policies(spec, config, policies)
    }

    /// Builds the learners around existing policies (any [`ActorCritic`] implementation).
    pub fn with_policies(
        spec: &EnvSpec,
        config: &TrainConfig,
        policies: Vec<Box<dyn ActorCritic>>,
    ) -> Result<Self, PpoError> {
        spec.validate()?;
        config.ppo.validate()?;
        check_len("policies", spec.agents.len(), policies.len())?;
        let (n, t) = (spec.num_envs, config.ppo.num_steps_per_env);
        // The rollout storage: observations of every group and, per agent, actions and means plus six scalars
        // per sample. Sizes that overflow or exceed MAX_ROLLOUT_ELEMENTS are refused before anything is
        // allocated (they would abort the process, not fail).
        let per_sample = spec.obs_groups.iter().map(|g| g.dim).sum::<usize>()
            + spec
                .agents
                .iter()
                .map(|a| 2 * a.action_dim + 6)
                .sum::<usize>();
        let batch = n
            .checked_mul(t)
            .filter(|b| {
                b.checked_mul(per_sample)
                    .is_some_and(|e| e <= MAX_ROLLOUT_ELEMENTS)
            })
            .ok_or_else(|| PpoError::InvalidConfig {
                field: "num_steps_per_env",
                value: format!("{t} (with {n} environments)"),
                reason: "the rollout would exceed MAX_ROLLOUT_ELEMENTS (2^31 values)",
            })?;
        if config.threads > MAX_THREADS {
            return Err(PpoError::InvalidConfig {
                field: "threads",
                value: config.threads.to_string(),
                reason: "more than MAX_THREADS (1024) worker threads",
            });
        }
        if batch < config.ppo.num_mini_batches {
            return Err(PpoError::InvalidConfig {
                field: "num_mini_batches",
                value: config.ppo.num_mini_batches.to_string(),
                reason: "more mini-batches than rollout samples",
            });
        }
        let mb = batch / config.ppo.num_mini_batches;
        let threads = config.threads.max(1);
        let pool = if threads > 1 {
            Some(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .map_err(|e| PpoError::InvalidConfig {
                        field: "threads",
                        value: format!("{threads} ({e})"),
                        reason: "could not build the thread pool",
                    })?,
            )
        } else {
            None
        };
        let mut agents = Vec::new();
        for (index, (a, mut policy)) in spec.agents.iter().zip(policies).enumerate() {
            check_len(
                "policy actor input",
                spec.obs_groups[a.actor_obs].dim,
                policy.actor_obs_dim(),
            )?;
            check_len(
                "policy critic input",
                spec.obs_groups[a.critic_obs].dim,
                policy.critic_obs_dim(),
            )?;
            check_len("policy action dim", a.action_dim, policy.action_dim())?;
            let par = if threads > 1 && config.parallelism == Parallelism::Matmul {
                Par::rayon(threads)
            } else {
                Par::Seq
            };
            policy.set_par(par);
            let ad = a.action_dim;
            let storage = AgentStorage {
                actions: vec![0.0; batch * ad],
                rewards: vec![0.0; batch],
                values: vec![0.0; batch],
                log_probs: vec![0.0; batch],
                means: vec![0.0; batch * ad],
                old_std: vec![0.0; ad],
                advantages: vec![0.0; batch],
                returns: vec![0.0; batch],
            };
            let cap = mb.max(n);
            let scratch = AgentScratch {
                noise: vec![0.0; n * ad],
                actions: vec![0.0; mb * ad],
                old_log_prob: vec![0.0; mb],
                old_mean: vec![0.0; mb * ad],
                advantages: vec![0.0; mb],
                returns: vec![0.0; mb],
                old_values: vec![0.0; mb],
                mean: vec![0.0; mb * ad],
                values: vec![0.0; cap],
                log_prob: vec![0.0; mb],
                d_mean: vec![0.0; mb * ad],
                d_std: vec![0.0; ad],
                d_values: vec![0.0; mb],
            };
            agents.push(Agent {
                spec: a.clone(),
                policy,
                learning_rate: config.ppo.learning_rate,
                index,
                storage,
                scratch,
            });
        }
        let groups = &spec.obs_groups;
        Ok(Self {
            config: config.ppo.clone(),
            spec: spec.clone(),
            agents,
            normalizers: groups
                .iter()
                .map(|g| {
                    config
                        .ppo
                        .obs_normalization
                        .then(|| Normalizer::new(g.dim, config.ppo.obs_normalization_eps))
                })
                .collect(),
            obs: groups.iter().map(|g| vec![0.0; batch * g.dim]).collect(),
            dones: vec![false; batch],
            step: 0,
            mb_obs: groups.iter().map(|g| vec![0.0; mb * g.dim]).collect(),
            last_obs: groups.iter().map(|g| vec![0.0; n * g.dim]).collect(),
            perm: Vec::with_capacity(batch),
            threads,
            parallelism: config.parallelism,
            pool,
        })
    }

    /// Runs `f` on every agent, concurrently when configured so.
    fn for_each_agent<F>(&mut self, f: F) -> Result<Vec<AgentUpdateStats>, PpoError>
    where
        F: Fn(&mut Agent) -> Result<AgentUpdateStats, PpoError> + Sync + Send,
    {
        match (&self.pool, self.parallelism) {
            (Some(pool), Parallelism::Agents) => {
                pool.install(|| self.agents.par_iter_mut().map(&f).collect())
            }
            (Some(pool), Parallelism::Matmul) => {
                pool.install(|| self.agents.iter_mut().map(&f).collect())
            }
            (None, _) => self.agents.iter_mut().map(&f).collect(),
        }
    }

    /// Rollout step index (0..num_steps_per_env) of the next [`MultiAgentPpo::act`].
    pub fn step_index(&self) -> usize {
        self.step
    }

    /// Stores the observations of step `t`, normalising them (and updating the statistics when
    /// normalisation is on), samples every agent's actions and values, and writes the joint
    /// action `[num_envs][num_actions]`.
    pub fn act(
        &mut self,
        obs: &[Vec<f32>],
        joint_actions: &mut [f32],
        rng: &mut Rng,
    ) -> Result<(), PpoError> {
        let (n, t) = (self.spec.num_envs, self.step);
        if t >= self.config.num_steps_per_env {
            return Err(PpoError::InvalidConfig {
                field: "rollout step",
                value: t.to_string(),
                reason: "storage full: call update first",
            });
        }
        check_len(
            "joint action buffer",
            n * self.spec.num_actions,
            joint_actions.len(),
        )?;
        // Observations into storage (normalised if configured).
        for (g, group) in self.spec.obs_groups.iter().enumerate() {
            check_len("observation group", n * group.dim, obs[g].len())?;
            let dst = &mut self.obs[g][t * n * group.dim..(t + 1) * n * group.dim];
            match &mut self.normalizers[g] {
                Some(norm) => {
                    norm.update(&obs[g]);
                    norm.apply(&obs[g], dst);
                }
                None => dst.copy_from_slice(&obs[g]),
            }
        }
        // Exploration noise, drawn in agent order so results do not depend on threading.
        for agent in &mut self.agents {
            rng.fill_normal(&mut agent.scratch.noise);
        }
        let (store, groups) = (&self.obs, &self.spec.obs_groups);
        let view = |g: usize| &store[g][t * n * groups[g].dim..(t + 1) * n * groups[g].dim];
        let f = |agent: &mut Agent| {
            let (ag, cg) = (agent.spec.actor_obs, agent.spec.critic_obs);
            agent
                .act(t, n, view(ag), view(cg))
                .map(|_| AgentUpdateStats::default())
        };
        match (&self.pool, self.parallelism) {
            (Some(pool), Parallelism::Agents) => pool.install(|| {
                self.agents
                    .par_iter_mut()
                    .map(f)
                    .collect::<Result<Vec<_>, _>>()
            })?,
            (Some(pool), Parallelism::Matmul) => {
                pool.install(|| self.agents.iter_mut().map(f).collect::<Result<Vec<_>, _>>())?
            }
            (None, _) => self
                .agents
                .iter_mut()
                .map(f)
                .collect::<Result<Vec<_>, _>>()?,
        };
        // Scatter each agent's slice into the joint action.
        let na = self.spec.num_actions;
        for agent in &self.agents {
            let (start, a) = (agent.spec.action_start, agent.spec.action_dim);
            let src = &agent.storage.actions[t * n * a..(t + 1) * n * a];
            for e in 0..n {
                joint_actions[e * na + start..e * na + start + a]
                    .copy_from_slice(&src[e * a..(e + 1) * a]);
            }
        }
        Ok(())
    }

    /// Records the rewards and dones of the step just taken (bootstrapping time-outs).
    pub fn process_env_step(&mut self, out: &StepBuffers) -> Result<(), PpoError> {
        let (n, t) = (self.spec.num_envs, self.step);
        let gamma = self.config.gamma as f32;
        for (k, agent) in self.agents.iter_mut().enumerate() {
            check_len("agent rewards", n, out.rewards[k].len())?;
            let s = &mut agent.storage;
            let r = &mut s.rewards[t * n..(t + 1) * n];
            r.copy_from_slice(&out.rewards[k]);
            bootstrap_time_outs(r, &s.values[t * n..(t + 1) * n], &out.time_outs, gamma);
            if let Some((i, v)) = r.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                return Err(PpoError::NonFinite {
                    what: format!("agent {k} reward of env {i}"),
                    value: *v as f64,
                });
            }
        }
        self.dones[t * n..(t + 1) * n].copy_from_slice(&out.dones);
        self.step += 1;
        Ok(())
    }

    /// Values of the last observations, GAE per agent and advantage normalisation.
    pub fn compute_returns(&mut self, last_obs: &[Vec<f32>]) -> Result<(), PpoError> {
        let n = self.spec.num_envs;
        for (g, _) in self.spec.obs_groups.iter().enumerate() {
            match &self.normalizers[g] {
                Some(norm) => norm.apply(&last_obs[g], &mut self.last_obs[g]),
                None => self.last_obs[g].copy_from_slice(&last_obs[g]),
            }
        }
        let (gamma, lam) = (self.config.gamma as f32, self.config.lam as f32);
        for agent in &mut self.agents {
            let cg = agent.spec.critic_obs;
            let last_values = &mut agent.scratch.values[..n];
            agent
                .policy
                .critic_forward(&self.last_obs[cg], n, last_values)?;
            let s = &mut agent.storage;
            compute_gae(
                &s.rewards,
                &s.values,
                &self.dones,
                last_values,
                gamma,
                lam,
                &mut s.advantages,
                &mut s.returns,
            );
            if self.config.normalize_advantage {
                normalize(&mut s.advantages, self.config.advantage_eps);
            }
            s.old_std.copy_from_slice(agent.policy.action_std());
        }
        Ok(())
    }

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

    /// Mean actions of every agent, scattered into the joint action (deterministic inference on
    /// raw observations, normalised with the current statistics, which are not updated).
    pub fn act_inference(
        &mut self,
        obs: &[Vec<f32>],
        joint_actions: &mut [f32],
    ) -> Result<(), PpoError> {
        let n = obs
            .first()
            .map(|o| o.len() / self.spec.obs_groups[0].dim.max(1))
            .unwrap_or(0);
        check_len(
            "joint action buffer",
            n * self.spec.num_actions,
            joint_actions.len(),
        )?;
        let na = self.spec.num_actions;
        for agent in &mut self.agents {
            let g = agent.spec.actor_obs;
            let x: Vec<f32> = match &self.normalizers[g] {
                Some(norm) => {
                    let mut v = vec![0.0; obs[g].len()];
                    norm.apply(&obs[g], &mut v);
                    v
                }
                None => obs[g].clone(),
            };
            let (start, a) = (agent.spec.action_start, agent.spec.action_dim);
            let mut mean = vec![0.0; n * a];
            agent.policy.actor_forward(&x, n, &mut mean)?;
            for e in 0..n {
                joint_actions[e * na + start..e * na + start + a]
                    .copy_from_slice(&mean[e * a..(e + 1) * a]);
            }
        }
        Ok(())
    }

    /// Appends every tensor needed to continue training (policies, optimisers, learning rates,
    /// normalisers).
    pub fn save_tensors(&self, out: &mut Vec<Tensor>) {
        for agent in &self.agents {
            let p = &agent.spec.name;
            agent.policy.save_tensors(p, out);
            out.push(Tensor::f64(
                format!("{p}.learning_rate"),
                vec![1],
                vec![agent.learning_rate],
            ));
        }
        for (g, norm) in self.normalizers.iter().enumerate() {
            if let Some(norm) = norm {
                push_normalizer(
                    &format!("obs_norm.{}", self.spec.obs_groups[g].name),
                    norm,
                    out,
                );
            }
        }
    }

    /// Restores what [`MultiAgentPpo::save_tensors`] wrote.
    pub fn load_tensors(&mut self, map: &TensorMap) -> Result<(), PpoError> {
        for agent in &mut self.agents {
            let p = agent.spec.name.clone();
            agent.policy.load_tensors(&p, map)?;
            agent.learning_rate = map.f64(&format!("{p}.learning_rate"), 1)?[0];
        }
        for (g, norm) in self.normalizers.iter_mut().enumerate() {
            if let Some(norm) = norm {
                let prefix = format!("obs_norm.{}", self.spec.obs_groups[g].name);
                let d = norm.mean.len();
                norm.mean
                    .copy_from_slice(map.f64(&format!("{prefix}.mean"), d)?);
                norm.var
                    .copy_from_slice(map.f64(&format!("{prefix}.var"), d)?);
                norm.count = map
                    .i64(&format!("{prefix}.count"))?
                    .first()
                    .copied()
                    .unwrap_or(0)
                    .max(0) as u64;
            }
        }
        Ok(())
    }

    /// Number of worker threads.
    pub fn threads(&self) -> usize {
        self.threads
    }
}

/// Appends a normaliser's statistics as `{prefix}.mean`, `.var`, `.count`.
pub(crate) fn push_normalizer(prefix: &str, norm: &Normalizer, out: &mut Vec<Tensor>) {
    let d = norm.mean.len();
    out.push(Tensor::f64(
        format!("{prefix}.mean"),
        vec![d],
        norm.mean.clone(),
    ));
    out.push(Tensor::f64(
        format!("{prefix}.var"),
        vec![d],
        norm.var.clone(),
    ));
    out.push(Tensor {
        name: format!("{prefix}.count"),
        shape: vec![],
        data: crate::tensors::TensorData::I64(vec![norm.count as i64]),
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn per_agent_entropy_coefficients_are_validated() {
        let ok = PpoConfig {
            agent_entropy_coefs: vec![0.01, 0.0],
            ..PpoConfig::default()
        };
        assert!(ok.validate().is_ok());
        for bad in [f64::NAN, -0.1, f64::INFINITY] {
            let cfg = PpoConfig {
                agent_entropy_coefs: vec![0.01, bad],
                ..PpoConfig::default()
            };
            assert!(cfg.validate().is_err(), "{bad}");
        }
    }
}
