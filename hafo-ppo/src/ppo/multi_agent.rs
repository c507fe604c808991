//! The trainer ([`MultiAgentPpo`]): N independent PPO learners acting on slices of one joint action —
//! building them, the rollout (observations in, joint actions out, rewards and dones recorded), the
//! returns, and inference. The update is in `update`, checkpoints in `checkpoint`.

use crate::dist::{tree_reduce_f64, tree_sum_f64, Communicator, SingleProcess, Topology};
use crate::env::{EnvSpec, StepBuffers};
use crate::error::{check_len, PpoError};
use crate::gae::{bootstrap_time_outs, compute_gae, normalize};
use crate::normalizer::{BatchMoments, Normalizer};
use crate::policy::{ActorCritic, MlpActorCritic};
use crate::rng::Rng;
use rayon::prelude::*;
use std::sync::Arc;

use super::agent::{Agent, AgentUpdateStats};
use super::config::{Parallelism, PpoConfig, TrainConfig, MAX_ROLLOUT_ELEMENTS, MAX_THREADS};
use super::storage::{AgentScratch, AgentStorage};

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
    pub(super) obs: Vec<Vec<f32>>,
    pub(super) dones: Vec<bool>,
    pub(super) step: usize,
    pub(super) mb_obs: Vec<Vec<f32>>,
    pub(super) last_obs: Vec<Vec<f32>>,
    pub(super) perm: Vec<usize>,
    pub(super) threads: usize,
    pub(super) parallelism: Parallelism,
    pub(super) pool: Option<rayon::ThreadPool>,
    /// The processes training together (one, unless data-parallel).
    pub(super) comm: Arc<dyn Communicator>,
    /// Where this process's environments sit among all processes', and the reduction blocks.
    pub(super) topology: Topology,
    /// Per local reduction block: this mini-batch's rows of the block (local sample indices).
    pub(super) block_rows: Vec<Vec<usize>>,
    /// Length of every agent's actor and critic gradients together (what a reduction block contributes).
    pub(super) grad_len: usize,
}

impl MultiAgentPpo {
    /// Builds the learners with our faer MLP actor-critics (one process).
    pub fn new(spec: &EnvSpec, config: &TrainConfig, rng: &mut Rng) -> Result<Self, PpoError> {
        Self::new_distributed(spec, config, rng, Arc::new(SingleProcess))
    }

    /// Builds the learners of one rank of a data-parallel run: `spec` describes this rank's environments (the
    /// same number on every rank), global indices `rank·num_envs ..`. Every rank must use the same `config` and a
    /// generator seeded alike (checked: the ranks exchange their configurations and initial weights, and all of
    /// them return [`PpoError::Comm`] if any differs).
    pub fn new_distributed(
        spec: &EnvSpec,
        config: &TrainConfig,
        rng: &mut Rng,
        comm: Arc<dyn Communicator>,
    ) -> Result<Self, PpoError> {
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
        let ppo = Self::with_policies_in(spec, config, policies, comm)?;
        ppo.check_ranks_agree()?;
        Ok(ppo)
    }

    /// Builds the learners around existing policies (any [`ActorCritic`] implementation, one per agent of
    /// `spec`, in its order), in one process. `config.agents` is then not used to build networks.
    pub fn with_policies(
        spec: &EnvSpec,
        config: &TrainConfig,
        policies: Vec<Box<dyn ActorCritic>>,
    ) -> Result<Self, PpoError> {
        Self::with_policies_in(spec, config, policies, Arc::new(SingleProcess))
    }

    /// As [`MultiAgentPpo::with_policies`], for one rank of a data-parallel run (see
    /// [`MultiAgentPpo::new_distributed`]; every rank must start from the same weights, which is checked).
    pub fn with_policies_distributed(
        spec: &EnvSpec,
        config: &TrainConfig,
        policies: Vec<Box<dyn ActorCritic>>,
        comm: Arc<dyn Communicator>,
    ) -> Result<Self, PpoError> {
        let ppo = Self::with_policies_in(spec, config, policies, comm)?;
        ppo.check_ranks_agree()?;
        Ok(ppo)
    }

    /// The processes this trainer runs on, and where its environments sit among theirs.
    pub fn topology(&self) -> Topology {
        self.topology
    }

    /// The communicator shared by the processes of this run.
    pub fn communicator(&self) -> &Arc<dyn Communicator> {
        &self.comm
    }

    /// All ranks exchange their environment description, configuration and initial weights; any difference
    /// from rank 0's is an error on every rank.
    fn check_ranks_agree(&self) -> Result<(), PpoError> {
        if self.topology.size == 1 {
            return Ok(());
        }
        let mut tensors = Vec::new();
        self.save_tensors(&mut tensors);
        let bytes = crate::tensors::to_safetensors_bytes(&tensors, &Default::default())?;
        // FNV-1a of the weights and optimiser state.
        let mut hash = 0xcbf2_9ce4_8422_2325u64;
        for &b in &bytes {
            hash = (hash ^ b as u64).wrapping_mul(0x0100_0000_01b3);
        }
        let text = format!(
            "{}\n{}\nweights {hash:016x}",
            serde_json::to_string(&self.spec).unwrap_or_default(),
            serde_json::to_string(&self.config).unwrap_or_default(),
        );
        let all = self.comm.all_gather(text.as_bytes())?;
        if let Some(r) = all.iter().position(|t| *t != all[0]) {
            return Err(PpoError::Comm(format!(
                "rank {r}'s environment description, PPO configuration or initial weights differ from rank 0's \
                 (every rank must run the same configuration and seed, with the same number of environments)"
            )));
        }
        Ok(())
    }

    fn with_policies_in(
        spec: &EnvSpec,
        config: &TrainConfig,
        policies: Vec<Box<dyn ActorCritic>>,
        comm: Arc<dyn Communicator>,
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
        // Rows of one mini-batch this process may hold: a mini-batch of the global rollout (every rank's
        // samples), at most all of this process's samples.
        let ranks = comm.size().max(1);
        let mb = (batch.saturating_mul(ranks) / config.ppo.num_mini_batches).min(batch);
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
            policy.set_matmul_threads(if config.parallelism == Parallelism::Matmul {
                threads
            } else {
                1
            });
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
        let topology = Topology::new(
            comm.rank(),
            comm.size(),
            n,
            config.env_block,
            comm.data_parallel(),
        )?;
        if !topology.single_block() {
            if let Some(a) = agents
                .iter_mut()
                .position(|a| a.policy.gradients_mut().is_none())
            {
                return Err(PpoError::InvalidConfig {
                    field: "env_block",
                    value: format!("{} (agent {a})", config.env_block),
                    reason: "several reduction blocks or processes need the policy's gradients (ActorCritic::gradients_mut)",
                });
            }
        }
        let grad_len: usize = agents
            .iter_mut()
            .filter_map(|a| {
                a.policy
                    .gradients_mut()
                    .map(|g| g.actor.len() + g.critic.len())
            })
            .sum();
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
            comm,
            topology,
            block_rows: vec![Vec::new(); topology.local_blocks()],
            grad_len,
        })
    }

    /// Runs `f` on every agent, concurrently when configured so.
    pub(super) fn for_each_agent<R, F>(&mut self, f: F) -> Result<Vec<R>, PpoError>
    where
        R: Send,
        F: Fn(&mut Agent) -> Result<R, PpoError> + Sync + Send,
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
    /// action `[num_envs][num_actions]`. The exploration noise is drawn from `rng`, agent by agent, as one buffer
    /// `[global environments][action_dim]` per agent; a data-parallel rank takes its environments' rows of it
    /// ([`Rng::fill_normal_part`]), so the noise does not depend on threads or on the split over processes.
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
        check_len("observation groups", self.spec.obs_groups.len(), obs.len())?;
        // Observations into storage (normalised if configured).
        for (g, group) in self.spec.obs_groups.iter().enumerate() {
            check_len("observation group", n * group.dim, obs[g].len())?;
            if let Some(norm) = &mut self.normalizers[g] {
                update_normalizer(norm, &obs[g], &self.topology, &*self.comm)?;
            }
            let dst = &mut self.obs[g][t * n * group.dim..(t + 1) * n * group.dim];
            match &self.normalizers[g] {
                Some(norm) => norm.apply(&obs[g], dst),
                None => dst.copy_from_slice(&obs[g]),
            }
        }
        // Exploration noise, drawn in agent order so results do not depend on threading; this process's rows of
        // every agent's buffer over all environments.
        let (first, global) = (self.topology.first_env(), self.topology.global_envs());
        for agent in &mut self.agents {
            let a = agent.spec.action_dim;
            rng.fill_normal_part(global * a, first * a, &mut agent.scratch.noise);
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
                if self.topology.single_block() {
                    normalize(&mut s.advantages, self.config.advantage_eps);
                } else {
                    normalize_blocked(
                        &mut s.advantages,
                        &self.topology,
                        &*self.comm,
                        self.config.advantage_eps,
                    )?;
                }
            }
            s.old_std.copy_from_slice(agent.policy.action_std());
        }
        Ok(())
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

    /// Number of worker threads.
    pub fn threads(&self) -> usize {
        self.threads
    }
}

/// Merges the statistics of one step's observations `x` (`[envs][dim]`, this rank's) into `norm`. One block:
/// [`Normalizer::update`]. Several: each block's count, means and variances ([`Normalizer::moments`]) are
/// combined pairwise along the reduction tree ([`BatchMoments::combine`]) and the result merged once, so the
/// statistics are those of the whole step's batch however the blocks are split over ranks.
fn update_normalizer(
    norm: &mut Normalizer,
    x: &[f32],
    topo: &Topology,
    comm: &dyn Communicator,
) -> Result<(), PpoError> {
    if topo.single_block() {
        norm.update(x);
        return Ok(());
    }
    let d = norm.mean.len();
    let rows = topo.block * d;
    let mut local = Vec::with_capacity(topo.local_blocks() * (1 + 2 * d));
    for block in x.chunks_exact(rows) {
        norm.moments(block).push_row(&mut local);
    }
    let combine = |a: Vec<f64>, b: Vec<f64>| {
        let mut out = Vec::with_capacity(a.len());
        BatchMoments::from_row(&a)
            .combine(&BatchMoments::from_row(&b))
            .push_row(&mut out);
        out
    };
    let total = tree_reduce_f64(comm, &topo.tree(), &local, 1 + 2 * d, &combine)?;
    norm.merge(&BatchMoments::from_row(&total));
    Ok(())
}

/// [`normalize`] of a rollout `[steps][envs]` cut into reduction blocks: the mean and the variance are sums over
/// the blocks (each over its steps and environments, step-major) added along the reduction tree.
fn normalize_blocked(
    values: &mut [f32],
    topo: &Topology,
    comm: &dyn Communicator,
    eps: f64,
) -> Result<(), PpoError> {
    let (envs, k) = (topo.local_envs, topo.block);
    let steps = values.len() / envs.max(1);
    let n = (steps * topo.global_envs()) as f64;
    let block_sum = |values: &[f32], b: usize, f: &dyn Fn(f32) -> f64| {
        (0..steps)
            .flat_map(|t| values[t * envs + b * k..t * envs + (b + 1) * k].iter())
            .map(|&x| f(x))
            .sum::<f64>()
    };
    let tree = topo.tree();
    let local: Vec<f64> = (0..topo.local_blocks())
        .map(|b| block_sum(values, b, &|x| x as f64))
        .collect();
    let mean = tree_sum_f64(comm, &tree, &local, 1)?[0] / n;
    let local: Vec<f64> = (0..topo.local_blocks())
        .map(|b| block_sum(values, b, &|x| (x as f64 - mean).powi(2)))
        .collect();
    let var = tree_sum_f64(comm, &tree, &local, 1)?[0] / (n - 1.0).max(1.0);
    let inv = 1.0 / (var.sqrt() + eps);
    for x in values.iter_mut() {
        *x = ((*x as f64 - mean) * inv) as f32;
    }
    Ok(())
}
