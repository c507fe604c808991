//! The environment interface: a batch of `num_envs` environments stepped together.
//!
//! Observations come in named groups (for example `actor` and `critic`, the latter with
//! privileged terms); each agent reads one group for its actor and one for its critic (groups may
//! be shared between agents, as HAFO's two actors share one observation). The joint action is
//! `[num_envs][num_actions]`, and each agent owns a contiguous slice of it. Rewards are per agent;
//! dones are shared; time-outs are flagged separately so that the trainer can bootstrap them.
//! All buffers are flat `f32`/`bool` slices that the environment overwrites in place.

use serde::{Deserialize, Serialize};

/// One observation group.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObsGroupSpec {
    /// Group name (e.g. `actor`, `critic`).
    pub name: String,
    /// Features per environment.
    pub dim: usize,
    /// Optional feature names (empty, or `dim` names), written into the exported layout.
    #[serde(default)]
    pub feature_names: Vec<String>,
}

impl ObsGroupSpec {
    /// A group of `dim` unnamed features.
    ///
    /// ```
    /// use hafo_ppo::ObsGroupSpec;
    /// let g = ObsGroupSpec::new("actor", 3).with_feature_names(["x", "y", "z"]);
    /// assert_eq!((g.dim, g.feature_names[2].as_str()), (3, "z"));
    /// // Naming the features of a group gives its width; a count that disagrees is refused where the spec
    /// // is checked (EnvSpec::validate).
    /// let named = ObsGroupSpec::named("critic", ["vx", "vy"]);
    /// assert_eq!(named.dim, 2);
    /// let spec = hafo_ppo::EnvSpec::builder(8)
    ///     .group(ObsGroupSpec::new("obs", 3).with_feature_names(["x", "y"]))
    ///     .agent("a", "obs", "obs", 1)
    ///     .build();
    /// assert!(spec.unwrap_err().to_string().contains("feature_names"));
    /// ```
    #[must_use]
    pub fn new(name: impl Into<String>, dim: usize) -> Self {
        Self {
            name: name.into(),
            dim,
            feature_names: Vec::new(),
        }
    }

    /// A group with one name per feature (its width is their count).
    #[must_use]
    pub fn named<S: Into<String>>(
        name: impl Into<String>,
        features: impl IntoIterator<Item = S>,
    ) -> Self {
        let feature_names: Vec<String> = features.into_iter().map(Into::into).collect();
        Self {
            name: name.into(),
            dim: feature_names.len(),
            feature_names,
        }
    }

    /// The group with these feature names (written into the exported layout; `dim` stays as it is, so
    /// [`EnvSpec::validate`] refuses a count that differs).
    #[must_use]
    pub fn with_feature_names<S: Into<String>>(
        mut self,
        features: impl IntoIterator<Item = S>,
    ) -> Self {
        self.feature_names = features.into_iter().map(Into::into).collect();
        self
    }
}

/// One agent: which observation groups it reads and which action slice it writes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AgentSpec {
    /// Agent name (e.g. `lower_body`).
    pub name: String,
    /// Index of the actor's observation group.
    pub actor_obs: usize,
    /// Index of the critic's observation group.
    pub critic_obs: usize,
    /// First action index of this agent in the joint action.
    pub action_start: usize,
    /// Number of actions of this agent.
    pub action_dim: usize,
}

/// Static description of a [`VecEnv`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EnvSpec {
    /// Number of parallel environments.
    pub num_envs: usize,
    /// Observation groups.
    pub obs_groups: Vec<ObsGroupSpec>,
    /// Agents; their action slices must tile `0..num_actions` without overlap.
    pub agents: Vec<AgentSpec>,
    /// Width of the joint action.
    pub num_actions: usize,
    /// Optional action names (empty, or `num_actions` names).
    #[serde(default)]
    pub action_names: Vec<String>,
    /// Names of per-episode metrics the environment reports (see [`StepBuffers::metric_sums`]).
    #[serde(default)]
    pub episode_metrics: Vec<String>,
}

impl EnvSpec {
    /// Checks group indices and that the agents' action slices tile the joint action.
    pub fn validate(&self) -> Result<(), crate::PpoError> {
        let bad = |field: &'static str, value: String, reason: &'static str| {
            Err(crate::PpoError::InvalidConfig {
                field,
                value,
                reason,
            })
        };
        if self.num_envs == 0 {
            return bad("num_envs", "0".into(), "need at least one environment");
        }
        if self.agents.is_empty() {
            return bad("agents", "[]".into(), "need at least one agent");
        }
        for g in &self.obs_groups {
            if !g.feature_names.is_empty() && g.feature_names.len() != g.dim {
                return bad(
                    "obs group feature_names",
                    format!(
                        "group {:?}: {} names for dim {}",
                        g.name,
                        g.feature_names.len(),
                        g.dim
                    ),
                    "give no feature names or exactly one per feature",
                );
            }
        }
        let mut covered = vec![false; self.num_actions];
        for a in &self.agents {
            if a.actor_obs >= self.obs_groups.len() || a.critic_obs >= self.obs_groups.len() {
                return bad(
                    "agent obs group",
                    format!("{a:?}"),
                    "group index out of range",
                );
            }
            if a.action_dim == 0 || a.action_start + a.action_dim > self.num_actions {
                return bad(
                    "agent action slice",
                    format!("{a:?}"),
                    "slice empty or beyond num_actions",
                );
            }
            for c in &mut covered[a.action_start..a.action_start + a.action_dim] {
                if *c {
                    return bad(
                        "agent action slice",
                        format!("{a:?}"),
                        "overlaps another agent",
                    );
                }
                *c = true;
            }
        }
        if covered.iter().any(|c| !c) {
            return bad(
                "agents",
                format!("{:?}", self.agents),
                "action slices do not cover the joint action",
            );
        }
        Ok(())
    }
}

impl EnvSpec {
    /// A builder for a spec of `num_envs` environments: groups and agents by name, each agent's action slice
    /// placed after the previous one's.
    ///
    /// ```
    /// use hafo_ppo::EnvSpec;
    /// let spec = EnvSpec::builder(64)
    ///     .obs_group("actor", 111)
    ///     .obs_group("critic", 123)
    ///     .agent("lower_body", "actor", "critic", 15)
    ///     .agent("upper_body", "actor", "critic", 14)
    ///     .episode_metric("episode_length")
    ///     .build()
    ///     .unwrap();
    /// assert_eq!(spec.num_actions, 29);
    /// assert_eq!((spec.agents[1].action_start, spec.agents[1].critic_obs), (15, 1));
    /// assert!(EnvSpec::builder(4).obs_group("obs", 3).agent("a", "obs", "nope", 1).build().is_err());
    /// ```
    #[must_use]
    pub fn builder(num_envs: usize) -> EnvSpecBuilder {
        EnvSpecBuilder {
            spec: EnvSpec {
                num_envs,
                obs_groups: Vec::new(),
                agents: Vec::new(),
                num_actions: 0,
                action_names: Vec::new(),
                episode_metrics: Vec::new(),
            },
            agent_groups: Vec::new(),
            unnamed_actions: false,
        }
    }
}

/// Builds an [`EnvSpec`] (see [`EnvSpec::builder`]); [`EnvSpecBuilder::build`] resolves the group names and
/// validates the whole spec.
#[derive(Clone, Debug)]
pub struct EnvSpecBuilder {
    spec: EnvSpec,
    /// `(actor group, critic group)` names of each agent, resolved by `build`.
    agent_groups: Vec<(String, String)>,
    /// Some agent came without action names: then the spec has none.
    unnamed_actions: bool,
}

impl EnvSpecBuilder {
    /// Adds an observation group of `dim` features.
    #[must_use]
    pub fn obs_group(self, name: impl Into<String>, dim: usize) -> Self {
        self.group(ObsGroupSpec::new(name, dim))
    }

    /// Adds an observation group built on its own ([`ObsGroupSpec::new`], [`ObsGroupSpec::named`]).
    #[must_use]
    pub fn group(mut self, group: ObsGroupSpec) -> Self {
        self.spec.obs_groups.push(group);
        self
    }

    /// Adds an observation group with a name per feature (its dim is their count).
    #[must_use]
    pub fn obs_group_with_features(self, name: impl Into<String>, features: Vec<String>) -> Self {
        self.group(ObsGroupSpec::named(name, features))
    }

    /// Adds an agent that reads `actor_group` and `critic_group` and owns the next `action_dim` actions.
    #[must_use]
    pub fn agent(
        mut self,
        name: impl Into<String>,
        actor_group: &str,
        critic_group: &str,
        action_dim: usize,
    ) -> Self {
        self.unnamed_actions = true;
        self.push_agent(name.into(), actor_group, critic_group, action_dim);
        self
    }

    /// Like [`EnvSpecBuilder::agent`], with a name per action (its action count is their count). The spec
    /// keeps action names only when every agent gives them.
    #[must_use]
    pub fn agent_with_actions(
        mut self,
        name: impl Into<String>,
        actor_group: &str,
        critic_group: &str,
        actions: Vec<String>,
    ) -> Self {
        self.push_agent(name.into(), actor_group, critic_group, actions.len());
        self.spec.action_names.extend(actions);
        self
    }

    fn push_agent(&mut self, name: String, actor: &str, critic: &str, action_dim: usize) {
        self.spec.agents.push(AgentSpec {
            name,
            actor_obs: usize::MAX,
            critic_obs: usize::MAX,
            action_start: self.spec.num_actions,
            action_dim,
        });
        self.agent_groups
            .push((actor.to_string(), critic.to_string()));
        self.spec.num_actions += action_dim;
    }

    /// Adds a per-episode metric name (see [`StepBuffers::metric_sums`]).
    #[must_use]
    pub fn episode_metric(mut self, name: impl Into<String>) -> Self {
        self.spec.episode_metrics.push(name.into());
        self
    }

    /// The spec.
    ///
    /// # Errors
    /// [`crate::PpoError::InvalidConfig`] for an agent naming a group that does not exist, or whatever
    /// [`EnvSpec::validate`] refuses (no environments, no agents, an empty action slice).
    pub fn build(mut self) -> Result<EnvSpec, crate::PpoError> {
        let find = |name: &str| self.spec.obs_groups.iter().position(|g| g.name == name);
        for (agent, (actor, critic)) in self.spec.agents.iter_mut().zip(&self.agent_groups) {
            for (slot, group) in [
                (&mut agent.actor_obs, actor),
                (&mut agent.critic_obs, critic),
            ] {
                *slot = find(group).ok_or_else(|| crate::PpoError::InvalidConfig {
                    field: "agent obs group",
                    value: format!("{} reads {group:?}", agent.name),
                    reason: "no observation group of that name",
                })?;
            }
        }
        if self.unnamed_actions {
            self.spec.action_names.clear();
        }
        self.spec.validate()?;
        Ok(self.spec)
    }
}

/// Buffers an environment writes on reset and step (allocated once by the trainer).
#[derive(Clone, Debug, PartialEq)]
pub struct StepBuffers {
    /// Per group, `[num_envs][dim]`: the observation after the step (for environments that just
    /// ended, the first observation of their new episode).
    pub obs: Vec<Vec<f32>>,
    /// Per agent, `[num_envs]`: reward of the transition.
    pub rewards: Vec<Vec<f32>>,
    /// `[num_envs]`: the episode ended (terminal state or time-out).
    pub dones: Vec<bool>,
    /// `[num_envs]`: the episode ended because of its time limit (implies `dones`).
    pub time_outs: Vec<bool>,
    /// Per episode metric: sum over episodes ended since the trainer last cleared it.
    pub metric_sums: Vec<f64>,
    /// Per episode metric: number of values added to the sum.
    pub metric_counts: Vec<u64>,
}

impl StepBuffers {
    /// Zeroed buffers for `spec`.
    pub fn new(spec: &EnvSpec) -> Self {
        let n = spec.num_envs;
        Self {
            obs: spec
                .obs_groups
                .iter()
                .map(|g| vec![0.0; n * g.dim])
                .collect(),
            rewards: spec.agents.iter().map(|_| vec![0.0; n]).collect(),
            dones: vec![false; n],
            time_outs: vec![false; n],
            metric_sums: vec![0.0; spec.episode_metrics.len()],
            metric_counts: vec![0; spec.episode_metrics.len()],
        }
    }

    /// Clears the episode-metric accumulators.
    pub fn clear_metrics(&mut self) {
        self.metric_sums.fill(0.0);
        self.metric_counts.fill(0);
    }
}

/// A batch of environments stepped together. Implement this to train on your own simulator.
pub trait VecEnv {
    /// The environment's error type.
    type Error: std::error::Error + Send + Sync + 'static;

    /// Static description (sizes, groups, agents).
    fn spec(&self) -> &EnvSpec;

    /// Resets every environment and writes the first observations into `out.obs`.
    fn reset(&mut self, out: &mut StepBuffers) -> Result<(), Self::Error>;

    /// Applies the joint action `[num_envs][num_actions]`, advances every environment one policy
    /// step, resets those that ended, and writes observations, rewards, dones, time-outs and the
    /// metrics of ended episodes into `out`.
    fn step(&mut self, actions: &[f32], out: &mut StepBuffers) -> Result<(), Self::Error>;

    /// Serialises the complete environment state (including its random generator) for exact
    /// resume, or `None` if unsupported (resume then resets the environments).
    fn save_state(&self) -> Option<Vec<u8>> {
        None
    }

    /// Restores a state written by [`VecEnv::save_state`]. Returns `Ok(false)` if unsupported.
    fn load_state(&mut self, _state: &[u8]) -> Result<bool, Self::Error> {
        Ok(false)
    }

    /// Global index of this batch's first environment: in data-parallel training rank `r` of a run with `E`
    /// environments per rank steps environments `r·E .. (r+1)·E`, and everything random about an environment
    /// (its seeds) must come from its global index. [`crate::Runner::with_communicator`] checks it. Default 0
    /// (one process).
    fn first_env_index(&self) -> usize {
        0
    }

    /// `[num_envs][episode metrics]`: the metrics of the episode each environment ended at the last
    /// [`VecEnv::step`] (read where `dones[e]`), or `None` (the default) for an environment that only adds them
    /// to [`StepBuffers::metric_sums`]. The runner logs `metric_sums / metric_counts` in a plain single process;
    /// with several reduction blocks (data-parallel training) it adds these values block by block instead, so
    /// that the logged means do not depend on how the environments are split over processes (without them, the
    /// `env/*` columns are every rank's `metric_sums` added in rank order).
    fn episode_metric_values(&self) -> Option<&[f64]> {
        None
    }
}
