//! Rollout storage of one agent: its rollout data, `[steps][envs]` (sample `t·envs + e` is environment
//! `e` at step `t`), and its mini-batch and rollout scratch.

/// Rollout data of one agent, `[steps][envs]` (actions and means `[steps][envs][action_dim]`).
#[derive(Clone, Debug, Default)]
pub(super) struct AgentStorage {
    pub(super) actions: Vec<f32>,
    pub(super) rewards: Vec<f32>,
    pub(super) values: Vec<f32>,
    pub(super) log_probs: Vec<f32>,
    pub(super) means: Vec<f32>,
    pub(super) old_std: Vec<f32>,
    pub(super) advantages: Vec<f32>,
    pub(super) returns: Vec<f32>,
}

/// Mini-batch and rollout scratch of one agent.
#[derive(Clone, Debug, Default)]
pub(super) struct AgentScratch {
    pub(super) noise: Vec<f32>,
    pub(super) actions: Vec<f32>,
    pub(super) old_log_prob: Vec<f32>,
    pub(super) old_mean: Vec<f32>,
    pub(super) advantages: Vec<f32>,
    pub(super) returns: Vec<f32>,
    pub(super) old_values: Vec<f32>,
    pub(super) mean: Vec<f32>,
    pub(super) values: Vec<f32>,
    pub(super) log_prob: Vec<f32>,
    pub(super) d_mean: Vec<f32>,
    pub(super) d_std: Vec<f32>,
    pub(super) d_values: Vec<f32>,
}
