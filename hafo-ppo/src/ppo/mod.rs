//! Multi-agent PPO: rollout storage, returns and the mini-batch update, one independent PPO
//! learner per agent (FALCON's dual-agent scheme, each agent an rsl_rl PPO).
//!
//! One job per file: `config` ([`PpoConfig`], [`TrainConfig`]), `storage` (one agent's rollout buffers
//! and scratch), `agent` ([`Agent`]: one learner and its rollout sampling), `multi_agent`
//! ([`MultiAgentPpo`]: building the learners, the rollout, returns, inference), `update` (the PPO update)
//! and `checkpoint` (saving and restoring the training state).

mod agent;
mod checkpoint;
mod config;
mod multi_agent;
mod storage;
mod update;

pub use agent::{Agent, AgentUpdateStats, RolloutBatch};
pub use config::{
    LrSchedule, Parallelism, PpoConfig, TrainConfig, MAX_ROLLOUT_ELEMENTS, MAX_THREADS,
};
pub use multi_agent::MultiAgentPpo;
