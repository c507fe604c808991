//! Generalised advantage estimation with time-out bootstrapping, as pure functions over
//! `[steps][envs]` slices.

/// Adds `γ · V(s_t)` to the reward of every transition that ended by time-out (rsl_rl's
/// bootstrapping: the value stored at that step stands in for the value of the cut-off future).
pub fn bootstrap_time_outs(rewards: &mut [f32], values: &[f32], time_outs: &[bool], gamma: f32) {
    for ((r, &v), &t) in rewards.iter_mut().zip(values).zip(time_outs) {
        if t {
            *r += gamma * v;
        }
    }
}

/// GAE over a rollout of `steps = rewards.len() / num_envs` steps:
/// `δ_t = r_t + γ (1 − d_t) V_{t+1} − V_t`, `A_t = δ_t + γ λ (1 − d_t) A_{t+1}`, `R_t = A_t + V_t`,
/// with `V_T = last_values`. `dones` is true for any episode end (terminal or time-out); the
/// rewards already carry the time-out bootstrap.
#[allow(clippy::too_many_arguments)]
pub fn compute_gae(
    rewards: &[f32],
    values: &[f32],
    dones: &[bool],
    last_values: &[f32],
    gamma: f32,
    lambda: f32,
    advantages: &mut [f32],
    returns: &mut [f32],
) {
    let n = last_values.len();
    let steps = rewards.len() / n.max(1);
    for env in 0..n {
        let mut next_value = last_values[env];
        let mut next_adv = 0.0f32;
        for t in (0..steps).rev() {
            // One backward step of the recursion for this environment.
            let k = t * n + env;
            let not_done = if dones[k] { 0.0 } else { 1.0 };
            let delta = rewards[k] + gamma * not_done * next_value - values[k];
            next_adv = delta + gamma * lambda * not_done * next_adv;
            advantages[k] = next_adv;
            returns[k] = next_adv + values[k];
            next_value = values[k];
        }
    }
}

/// Normalises in place to zero mean and unit (unbiased, n−1) standard deviation:
/// `(A − mean) / (std + eps)`. Returns `(mean, std)`.
pub fn normalize(values: &mut [f32], eps: f64) -> (f64, f64) {
    let n = values.len() as f64;
    let mean = values.iter().map(|&x| x as f64).sum::<f64>() / n;
    let var = values
        .iter()
        .map(|&x| (x as f64 - mean).powi(2))
        .sum::<f64>()
        / (n - 1.0).max(1.0);
    let std = var.sqrt();
    let inv = 1.0 / (std + eps);
    for x in values.iter_mut() {
        *x = ((*x as f64 - mean) * inv) as f32;
    }
    (mean, std)
}
