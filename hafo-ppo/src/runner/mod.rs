//! The training loop: rollouts, updates, logging, checkpoints, resume and policy export.
//!
//! In data-parallel training ([`Runner::with_communicator`]) every rank runs the same loop on its own
//! environments; the episode bookkeeping and the update combine all ranks' numbers in a fixed order, so every rank
//! computes the same metrics and weights. Rank 0 alone prints, writes `metrics.csv`, TensorBoard scalars,
//! checkpoints (holding every rank's environments) and the export.

mod checkpoint;
mod episodes;

use crate::dist::{Communicator, SingleProcess};
use crate::env::{StepBuffers, VecEnv};
use crate::error::PpoError;
pub use crate::export::{evaluate_export, export_policy_tensors, CompiledPolicy};
use crate::policy::ActorCritic;
use crate::ppo::{AgentUpdateStats, MultiAgentPpo, TrainConfig};
use crate::rng::Rng;
use crate::tensors::{write_atomic, write_safetensors};
use episodes::{EpisodeTracker, RolloutTally};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

/// Runner settings (everything besides the learning algorithm).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct RunnerConfig {
    /// Seed of the trainer's random generator (weights, noise, permutations).
    pub seed: u64,
    /// Directory for `metrics.csv`, checkpoints and exports (`None`: nothing written).
    pub log_dir: Option<PathBuf>,
    /// Write `checkpoint_<iteration>.safetensors` every this many iterations (0: only at the end).
    pub save_interval: usize,
    /// Print a progress line every this many iterations (0: silent).
    pub print_interval: usize,
    /// Episodes kept for the running mean return and length (rsl_rl keeps 100).
    pub episode_window: usize,
    /// Labels of the run (HAFO records its training variant as `variant`): written as top-level string
    /// fields of the exported `policy.json` (beside the format's own keys, [`RESERVED_EXPORT_KEYS`], which
    /// they may not name) and into every checkpoint. [`Runner::load_checkpoint`] refuses a checkpoint whose
    /// labels differ from these ([`PpoError::CheckpointMismatch`]); a checkpoint without labels (written
    /// before they existed) loads.
    pub labels: BTreeMap<String, String>,
}

/// Top-level keys of the exported `policy.json` that [`RunnerConfig::labels`] may not use.
pub const RESERVED_EXPORT_KEYS: [&str; 7] = [
    "format",
    "weights",
    "observation_groups",
    "num_actions",
    "action_names",
    "agents",
    "action",
];

impl Default for RunnerConfig {
    fn default() -> Self {
        Self {
            seed: 1,
            log_dir: None,
            save_interval: 100,
            print_interval: 1,
            episode_window: 100,
            labels: BTreeMap::new(),
        }
    }
}

/// Per-agent part of [`IterationMetrics`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct AgentMetrics {
    /// Mean undiscounted episode return over the episode window.
    pub mean_episode_return: f64,
    /// Mean per-step reward of this iteration's rollout.
    pub mean_step_reward: f64,
    /// Update statistics.
    pub update: AgentUpdateStats,
}

/// What one iteration logs (one CSV row).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct IterationMetrics {
    /// Iteration index (0-based).
    pub iteration: usize,
    /// Environment steps so far (all environments).
    pub total_steps: u64,
    /// Mean episode length over the episode window.
    pub mean_episode_length: f64,
    /// Episodes completed during this iteration.
    pub episodes: u64,
    /// Per agent.
    pub agents: Vec<AgentMetrics>,
    /// Mean of each environment episode metric over the episodes ended this iteration (NaN if none).
    pub env_metrics: Vec<f64>,
    /// Seconds spent collecting the rollout.
    pub collection_time: f64,
    /// Seconds spent in the update.
    pub learning_time: f64,
    /// Environment steps per second over the iteration.
    pub steps_per_second: f64,
}

impl IterationMetrics {
    /// The same numbers without the wall-clock fields (for determinism comparisons).
    pub fn without_timing(&self) -> Self {
        Self {
            collection_time: 0.0,
            learning_time: 0.0,
            steps_per_second: 0.0,
            ..self.clone()
        }
    }
}

/// Trains the agents of a [`VecEnv`] with [`MultiAgentPpo`].
pub struct Runner<E: VecEnv> {
    /// The environment batch.
    pub env: E,
    /// The learners.
    pub ppo: MultiAgentPpo,
    /// Trainer configuration (kept for checkpoints).
    pub train_config: TrainConfig,
    /// Runner configuration.
    pub config: RunnerConfig,
    rng: Rng,
    iteration: usize,
    total_steps: u64,
    buffers: StepBuffers,
    actions: Vec<f32>,
    tracker: EpisodeTracker,
    csv: Option<std::fs::File>,
    /// TensorBoard scalars beside the CSV (opened with it, if `TrainConfig::tensorboard`).
    tensorboard: Option<crate::tensorboard::EventWriter>,
    /// A checkpoint was loaded: the log may hold rows this run is about to write again.
    resumed: bool,
}

fn env_err<E: std::error::Error + Send + Sync + 'static>(e: E) -> PpoError {
    PpoError::Env(Box::new(e))
}

impl<E: VecEnv> Runner<E> {
    /// Builds the learners for `env` and resets it.
    pub fn new(env: E, train_config: TrainConfig, config: RunnerConfig) -> Result<Self, PpoError> {
        Self::with_communicator(env, train_config, config, Arc::new(SingleProcess))
    }

    /// As [`Runner::new`], for one rank of a data-parallel run: `env` holds this rank's environments (the same
    /// number on every rank), whose first global index must be `rank · num_envs` ([`VecEnv::first_env_index`]).
    /// Every rank must use the same configurations (checked). Collective: every rank calls it.
    pub fn with_communicator(
        env: E,
        train_config: TrainConfig,
        config: RunnerConfig,
        comm: Arc<dyn Communicator>,
    ) -> Result<Self, PpoError> {
        Self::build(env, train_config, config, comm, |spec, tc, rng, comm| {
            MultiAgentPpo::new_distributed(spec, tc, rng, comm)
        })
    }

    /// As [`Runner::new`], training the given policies (any [`ActorCritic`] implementation: another
    /// framework's networks, a different architecture), one per agent of the environment in its order.
    /// `train_config.agents` is kept for the checkpoint's record but not used to build networks. Checkpoints,
    /// resume and the export go through the trait ([`ActorCritic::save_tensors`], `load_tensors`,
    /// `export_actor`).
    ///
    /// # Errors
    /// As [`Runner::new`], and [`PpoError`] when a policy's input or action widths do not match its agent.
    pub fn with_policies(
        env: E,
        train_config: TrainConfig,
        config: RunnerConfig,
        policies: Vec<Box<dyn ActorCritic>>,
    ) -> Result<Self, PpoError> {
        Self::build(
            env,
            train_config,
            config,
            Arc::new(SingleProcess),
            |spec, tc, _, comm| MultiAgentPpo::with_policies_distributed(spec, tc, policies, comm),
        )
    }

    /// The checks and the set-up every constructor shares; `learners` builds the trainer (given the spec, the
    /// configuration, the runner's generator and the communicator).
    fn build(
        mut env: E,
        train_config: TrainConfig,
        config: RunnerConfig,
        comm: Arc<dyn Communicator>,
        learners: impl FnOnce(
            &crate::env::EnvSpec,
            &TrainConfig,
            &mut Rng,
            Arc<dyn Communicator>,
        ) -> Result<MultiAgentPpo, PpoError>,
    ) -> Result<Self, PpoError> {
        if let Some(k) = config
            .labels
            .keys()
            .find(|k| RESERVED_EXPORT_KEYS.contains(&k.as_str()))
        {
            return Err(PpoError::InvalidConfig {
                field: "RunnerConfig.labels",
                value: k.clone(),
                reason: "a key of the policy export's own layout (RESERVED_EXPORT_KEYS)",
            });
        }
        let spec = env.spec().clone();
        // Every rank's first global index (a collective, so that every rank fails alike).
        let firsts = if comm.size() == 1 {
            vec![env.first_env_index() as f64]
        } else {
            crate::dist::all_gather_f64(&*comm, &[env.first_env_index() as f64])?
        };
        for (r, &first) in firsts.iter().enumerate() {
            let expected = r * spec.num_envs;
            if first != expected as f64 {
                return Err(PpoError::Comm(format!(
                    "rank {r}'s environments start at global index {first}, expected {expected} (rank × \
                     environments per rank): build each rank's environments with their global offset \
                     (VecEnv::first_env_index), so that their seeds differ"
                )));
            }
        }
        let mut rng = Rng::new(config.seed);
        let ppo = learners(&spec, &train_config, &mut rng, comm)?;
        let mut buffers = StepBuffers::new(&spec);
        env.reset(&mut buffers).map_err(env_err)?;
        let n = spec.num_envs;
        Ok(Self {
            env,
            ppo,
            train_config,
            config,
            rng,
            iteration: 0,
            total_steps: 0,
            buffers,
            actions: vec![0.0; n * spec.num_actions],
            tracker: EpisodeTracker::new(spec.agents.len(), n),
            csv: None,
            tensorboard: None,
            resumed: false,
        })
    }

    /// Iterations completed so far.
    pub fn iteration(&self) -> usize {
        self.iteration
    }

    /// This process's rank (0 when alone).
    pub fn rank(&self) -> usize {
        self.ppo.topology().rank
    }

    /// One iteration: rollout of `num_steps_per_env` steps, returns, update. Collective in data-parallel runs.
    pub fn iterate(&mut self) -> Result<IterationMetrics, PpoError> {
        let spec = self.ppo.spec.clone();
        let topo = self.ppo.topology();
        let steps = self.ppo.config.num_steps_per_env;
        let global = topo.global_envs();
        let start = Instant::now();
        self.buffers.clear_metrics();
        let mut tally = RolloutTally::new(
            spec.agents.len(),
            spec.episode_metrics.len(),
            &topo,
            self.config.episode_window,
        );
        // Rollout.
        for step in 0..steps {
            self.ppo
                .act(&self.buffers.obs, &mut self.actions, &mut self.rng)?;
            self.env
                .step(&self.actions, &mut self.buffers)
                .map_err(env_err)?;
            self.ppo.process_env_step(&self.buffers)?;
            // Episode bookkeeping for the logged returns, lengths and metrics.
            tally.record(
                &mut self.tracker,
                &self.buffers,
                self.env.episode_metric_values(),
                step,
            );
        }
        self.ppo.compute_returns(&self.buffers.obs)?;
        let totals = tally.combine(
            &**self.ppo.communicator(),
            &mut self.tracker,
            &self.buffers.metric_sums,
            &self.buffers.metric_counts,
        )?;
        let collection_time = start.elapsed().as_secs_f64();
        // Update.
        let learn_start = Instant::now();
        let stats = self.ppo.update(&mut self.rng)?;
        let learning_time = learn_start.elapsed().as_secs_f64();
        let transitions = global * steps;
        self.total_steps += transitions as u64;
        let mean = |v: &std::collections::VecDeque<f64>| {
            if v.is_empty() {
                f64::NAN
            } else {
                v.iter().sum::<f64>() / v.len() as f64
            }
        };
        let t = &self.tracker;
        let metrics = IterationMetrics {
            iteration: self.iteration,
            total_steps: self.total_steps,
            mean_episode_length: if t.window_lengths.is_empty() {
                f64::NAN
            } else {
                t.window_lengths.iter().sum::<u64>() as f64 / t.window_lengths.len() as f64
            },
            episodes: totals.episodes,
            agents: stats
                .into_iter()
                .enumerate()
                .map(|(k, update)| AgentMetrics {
                    mean_episode_return: mean(&t.window_returns[k]),
                    mean_step_reward: totals.reward_sums[k] / transitions as f64,
                    update,
                })
                .collect(),
            env_metrics: totals.metric_means,
            collection_time,
            learning_time,
            steps_per_second: transitions as f64 / (collection_time + learning_time).max(1e-12),
        };
        self.iteration += 1;
        Ok(metrics)
    }

    /// `go_on` of every rank: `true` only if all say so (a collective; one rank's stop stops all).
    fn all_go_on(&self, go_on: bool) -> Result<bool, PpoError> {
        let comm = self.ppo.communicator();
        if comm.size() == 1 {
            return Ok(go_on);
        }
        Ok(comm
            .all_gather(&[u8::from(go_on)])?
            .iter()
            .all(|v| v.first() == Some(&1)))
    }

    /// Runs `iterations` more iterations with logging and checkpoints; returns every row.
    pub fn learn(&mut self, iterations: usize) -> Result<Vec<IterationMetrics>, PpoError> {
        self.learn_with(iterations, |_| true)
    }

    /// As [`Runner::learn`], calling `keep_going` after every iteration (logged and checkpointed by then); a
    /// `false` stops the run early (a wall-clock budget, a signal; in a data-parallel run, a `false` on any rank
    /// stops every rank after the same iteration). Either way the final checkpoint and the policy export are
    /// written.
    pub fn learn_with(
        &mut self,
        iterations: usize,
        keep_going: impl FnMut(&IterationMetrics) -> bool,
    ) -> Result<Vec<IterationMetrics>, PpoError> {
        self.learn_adjusting(iterations, |_| Ok(()), keep_going)
    }

    /// As [`Runner::learn_with`], calling `adjust` before every iteration with the runner itself, for
    /// schedules that change the trainer between iterations (e.g. [`ActorCritic::set_max_std`] from the
    /// environment's state). For exact resume an adjustment must be a function of what a checkpoint restores
    /// (the environment's state, the iteration, the weights); in a data-parallel run it must be the same on
    /// every rank.
    ///
    /// # Errors
    /// Whatever `adjust` returns stops the run with that error (no final checkpoint), and the errors of
    /// [`Runner::learn_with`].
    pub fn learn_adjusting(
        &mut self,
        iterations: usize,
        mut adjust: impl FnMut(&mut Self) -> Result<(), PpoError>,
        mut keep_going: impl FnMut(&IterationMetrics) -> bool,
    ) -> Result<Vec<IterationMetrics>, PpoError> {
        let end = self.iteration.saturating_add(iterations);
        let mut rows = Vec::with_capacity(iterations.min(4096));
        while self.iteration < end {
            adjust(self)?;
            let m = self.iterate()?;
            self.log(&m, end)?;
            let it = self.iteration;
            let go_on = self.all_go_on(keep_going(&m))?;
            if let Some(dir) = self.config.log_dir.clone() {
                if self.config.save_interval > 0
                    && it.is_multiple_of(self.config.save_interval)
                    && it != end
                    && go_on
                {
                    self.save_checkpoint(&dir.join(format!("checkpoint_{it}.safetensors")))?;
                }
            }
            rows.push(m);
            if !go_on {
                break;
            }
        }
        if let Some(dir) = self.config.log_dir.clone() {
            self.save_checkpoint(&dir.join(format!("checkpoint_{}.safetensors", self.iteration)))?;
            if self.rank() == 0 {
                self.export_policy(&dir.join("policy.safetensors"), &dir.join("policy.json"))?;
            }
        }
        Ok(rows)
    }

    /// CSV column names.
    pub fn csv_header(&self) -> String {
        let mut cols: Vec<String> = [
            "iteration",
            "total_steps",
            "mean_episode_length",
            "episodes",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        for a in &self.ppo.spec.agents {
            for f in AGENT_FIELDS {
                cols.push(format!("{}/{f}", a.name));
            }
        }
        for m in &self.ppo.spec.episode_metrics {
            cols.push(format!("env/{m}"));
        }
        cols.extend(
            ["collection_time", "learning_time", "steps_per_second"]
                .iter()
                .map(|s| s.to_string()),
        );
        cols.join(",")
    }

    fn log(&mut self, m: &IterationMetrics, end: usize) -> Result<(), PpoError> {
        if self.rank() != 0 {
            return Ok(());
        }
        // Progress line.
        if self.config.print_interval > 0
            && (m.iteration.is_multiple_of(self.config.print_interval) || m.iteration + 1 == end)
        {
            let of = if end == usize::MAX {
                String::new()
            } else {
                format!("/{end}")
            };
            let mut line = format!(
                "[{:>5}{of}] steps {:>10} len {:>7.1}",
                m.iteration + 1,
                m.total_steps,
                m.mean_episode_length
            );
            for (a, am) in self.ppo.spec.agents.iter().zip(&m.agents) {
                line += &format!(
                    " | {} ret {:.3} vloss {:.4} surr {:.4} kl {:.4} lr {:.1e} std {:.3}",
                    a.name,
                    am.mean_episode_return,
                    am.update.value_loss,
                    am.update.surrogate_loss,
                    am.update.kl,
                    am.update.learning_rate,
                    am.update.mean_std
                );
            }
            line += &format!(
                " | {:.0} steps/s (collect {:.2}s learn {:.2}s)",
                m.steps_per_second, m.collection_time, m.learning_time
            );
            println!("{line}");
        }
        // CSV row.
        let Some(dir) = self.config.log_dir.clone() else {
            return Ok(());
        };
        if self.csv.is_none() {
            let path = dir.join("metrics.csv");
            std::fs::create_dir_all(&dir).map_err(|e| PpoError::io(&dir, e))?;
            let mut fresh = !path.exists();
            if !fresh && self.resumed {
                self.trim_csv(&path, m.iteration)?;
            } else if !fresh {
                // A new run in a folder with another run's log: keep that log beside the new one.
                let old = dir.join("metrics.previous.csv");
                std::fs::rename(&path, &old).map_err(|e| PpoError::io(&old, e))?;
                eprintln!(
                    "{}: a new run starts here; the previous log is now {}",
                    path.display(),
                    old.display()
                );
                fresh = true;
            }
            let mut f = std::fs::OpenOptions::new()
                .create(true)
                .append(true)
                .open(&path)
                .map_err(|e| PpoError::io(&path, e))?;
            if fresh {
                let header = format!("{}\n", self.csv_header());
                f.write_all(header.as_bytes())
                    .map_err(|e| PpoError::io(&path, e))?;
            }
            self.csv = Some(f);
        }
        let mut row = vec![
            m.iteration.to_string(),
            m.total_steps.to_string(),
            m.mean_episode_length.to_string(),
            m.episodes.to_string(),
        ];
        for am in &m.agents {
            let u = &am.update;
            row.extend(
                [
                    am.mean_episode_return,
                    am.mean_step_reward,
                    u.value_loss,
                    u.surrogate_loss,
                    u.entropy,
                    u.kl,
                    u.clip_fraction,
                    u.actor_grad_norm,
                    u.critic_grad_norm,
                    u.learning_rate,
                    u.mean_std,
                ]
                .iter()
                .map(|v| v.to_string()),
            );
        }
        row.extend(m.env_metrics.iter().map(|v| v.to_string()));
        row.extend(
            [m.collection_time, m.learning_time, m.steps_per_second]
                .iter()
                .map(|v| v.to_string()),
        );
        if let Some(f) = &mut self.csv {
            // One write per row, so that a process killed between rows leaves whole lines.
            let mut line = row.join(",");
            line.push('\n');
            f.write_all(line.as_bytes())
                .map_err(|e| PpoError::io(dir.join("metrics.csv"), e))?;
        }
        self.log_tensorboard(&dir, m, &row)
    }

    /// The CSV row as TensorBoard scalars: one per column, tagged with the column name, the cell's value as
    /// `f32`, at step = iteration.
    fn log_tensorboard(
        &mut self,
        dir: &Path,
        m: &IterationMetrics,
        row: &[String],
    ) -> Result<(), PpoError> {
        if !self.train_config.tensorboard {
            return Ok(());
        }
        if self.tensorboard.is_none() {
            self.tensorboard = Some(crate::tensorboard::EventWriter::create(dir)?);
        }
        let header = self.csv_header();
        let scalars: Vec<(&str, f32)> = header
            .split(',')
            .zip(row)
            .map(|(tag, cell)| (tag, cell.parse::<f32>().unwrap_or(f32::NAN)))
            .collect();
        if let Some(w) = &mut self.tensorboard {
            w.add_scalars(m.iteration as i64, crate::tensorboard::now(), &scalars)?;
        }
        Ok(())
    }

    /// Before a resumed run appends to an existing `metrics.csv`: keeps the header and the complete rows of the
    /// iterations before `first` (the rows a resumed run would otherwise write twice: those logged after the
    /// checkpoint it resumed from, by a run that was stopped or killed), drops the rest (and a line cut short by
    /// a kill), and rewrites the file atomically. A file whose header is not this run's is refused.
    fn trim_csv(&self, path: &Path, first: usize) -> Result<(), PpoError> {
        let text = std::fs::read_to_string(path).map_err(|e| PpoError::io(path, e))?;
        let header = self.csv_header();
        let columns = header.split(',').count();
        let mut lines = text.split_inclusive('\n');
        match lines.next() {
            // Empty, or the header cut short: start it again.
            None => return write_atomic(path, format!("{header}\n").as_bytes()),
            Some(h) if !h.ends_with('\n') && header.starts_with(h) => {
                return write_atomic(path, format!("{header}\n").as_bytes())
            }
            Some(h) if h.trim_end_matches('\n') == header => {}
            Some(_) => {
                return Err(PpoError::Format {
                    path: path.display().to_string(),
                    reason: "its header is not this run's columns (another run's log?)".into(),
                })
            }
        }
        let mut kept = format!("{header}\n");
        let mut dropped = 0usize;
        for line in lines {
            let complete = line.ends_with('\n') && line.split(',').count() == columns;
            let before = line
                .split(',')
                .next()
                .and_then(|i| i.parse::<usize>().ok())
                .is_some_and(|i| i < first);
            if complete && before {
                kept.push_str(line);
            } else {
                dropped += 1;
            }
        }
        if dropped > 0 {
            eprintln!(
                "{}: dropped {dropped} row(s) from iteration {first} on (logged after the checkpoint this run \
                 continues from, or cut short)",
                path.display()
            );
            write_atomic(path, kept.as_bytes())?;
        }
        Ok(())
    }

    /// Writes the inference policy: every actor's weights and std, and normaliser statistics, as
    /// safetensors, plus a JSON layout of observations, actions and networks (docs/ppo.md).
    pub fn export_policy(&self, weights: &Path, layout: &Path) -> Result<(), PpoError> {
        let (tensors, mut json) = export_policy_tensors(&self.ppo, weights)?;
        if let Some(obj) = json.as_object_mut() {
            for (k, v) in &self.config.labels {
                obj.insert(k.clone(), serde_json::Value::String(v.clone()));
            }
        }
        write_safetensors(
            weights,
            &tensors,
            &BTreeMap::from([("format".to_string(), "hafo-ppo policy v1".to_string())]),
        )?;
        let text = serde_json::to_string_pretty(&json).map_err(json_err)?;
        write_atomic(layout, text.as_bytes())
    }
}

/// Per-agent CSV columns, in order.
pub const AGENT_FIELDS: [&str; 11] = [
    "mean_episode_return",
    "mean_step_reward",
    "value_loss",
    "surrogate_loss",
    "entropy",
    "kl",
    "clip_fraction",
    "actor_grad_norm",
    "critic_grad_norm",
    "learning_rate",
    "mean_std",
];

pub(super) fn json_err(e: serde_json::Error) -> PpoError {
    PpoError::Format {
        path: "<json>".into(),
        reason: e.to_string(),
    }
}
