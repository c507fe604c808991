//! Evaluation protocols of the HAFO paper's simulation experiments, run on [`HafoG1Env`] with any
//! [`Controller`] (an exported policy, or the zero-residual baseline).
//!
//! Every protocol runs one episode per environment, all in parallel, with the training force models off
//! (only the protocol's [`Scenario`] forces act), no domain randomisation, and never-standing random
//! velocity commands `vx, vy, yaw rate ~ U(−r, r)` with r = 0.5 (the paper's evaluation ranges), held for
//! the episode (small planar commands zeroed as in training). The arms follow the full reference from the
//! first step (α = 1) and never hold a static pose. Metrics are averaged over the policy steps after `settle_s`
//! (by default 2 s, while the robot settles from its reset) and up to the end of the episode or the fall, then
//! over episodes as mean ± standard deviation.
//!
//! * **Table 1** ([`hand_loads`]): a constant force of magnitude F on each rubber hand (F = 10, 30, 50 N),
//!   straight down or in a random lower-hemisphere direction per episode: upper-body tracking error
//!   `E_upper` (rad) and velocity tracking error `E_vel` (m/s), and the fraction of episodes that fell (the
//!   paper's "/" is a failed task).
//! * **Table 2** ([`suspension`]): the pelvis spring-damper always on, following the suspension schedule at
//!   full curriculum level (lift, hold, lower): action smoothness `Δa` and `E_upper`.
//! * **Figure 4** ([`thrust_tolerance`]): a pelvis thrust from each of 8 horizontal directions, sustained or
//!   for 1 s, of increasing magnitude: the largest magnitude survived in each direction (every smaller one
//!   survived too).
//!
//! [`run_episodes_traced`], [`hand_loads_traced`] and [`suspension_traced`] also record one episode step by step
//! ([`EpisodeTrace`]: pelvis height, spring and hand forces, tracking errors) without changing the results; the
//! report ([`crate::report`]) draws them.
//!
//! Metric definitions (the paper gives formulas without vector norms; these are our readings):
//! `E_upper` = mean over the 14 arm joints of `|q_ref − q|`; `E_vel` = Euclidean norm of the error of
//! (vx, vy, yaw rate) with the velocities measured in the base frame (as commanded); `Δa` = mean over the
//! 29 joints of `|a_t − a_{t−1}|` in policy action units.
//!
//! ```no_run
//! use hafo::eval::{hand_loads, EvalConfig, ExportedPolicy, HandForceDirection};
//!
//! let mut policy = ExportedPolicy::load("runs/train_g1/policy.json".as_ref())?;
//! let cfg = EvalConfig { num_envs: 16, ..EvalConfig::default() };
//! for (newtons, r) in hand_loads(&mut policy, &cfg, &[10.0, 30.0, 50.0], HandForceDirection::Down)? {
//!     println!("{newtons} N: E_upper {:.3} E_vel {:.3} fell {:.2}", r.e_upper.mean, r.e_vel.mean, r.fall_fraction);
//! }
//! # Ok::<(), hafo::HafoError>(())
//! ```

use hafo_ppo::{StepBuffers, VecEnv};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::env::config::bad;
use crate::env::{HafoEnvConfig, HafoG1Env, Scenario, Thrust, NUM_JOINTS, NUM_LOWER, NUM_UPPER};
use crate::error::HafoError;

mod controller;
pub use controller::{Controller, ExportedPolicy, ZeroActions};

/// Settings shared by the protocols.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EvalConfig {
    /// Episodes per case, run as parallel environments.
    pub num_envs: usize,
    /// Episode length (s).
    pub seconds: f64,
    /// Metrics start after this episode time (s).
    pub settle_s: f64,
    /// Table 1: seconds over which the hand loads rise from zero to their magnitude at the start of each
    /// episode (0: a step at the reset). The paper does not say how its loads come on; the default ramps them
    /// over the settling time, so they are complete when the metrics start.
    pub hand_ramp_s: f64,
    /// Command range r: vx, vy, yaw rate ~ U(−r, r).
    pub command_range: f64,
    /// Progressive-imitation level α the arm reference is blended with (1: the full reference, as the paper
    /// evaluates; lower values show how a policy trained to a lower α fares).
    pub alpha: f64,
    /// Seed of the environments and of the protocol's draws.
    pub seed: u64,
    /// Physics threads (0 = rayon's default).
    pub threads: usize,
    /// The environment to evaluate in (its forces, randomisation, commands and episode length are
    /// overridden by the protocol).
    pub env: HafoEnvConfig,
}

impl Default for EvalConfig {
    fn default() -> Self {
        Self {
            num_envs: 16,
            seconds: 10.0,
            settle_s: 2.0,
            hand_ramp_s: 2.0,
            alpha: 1.0,
            command_range: 0.5,
            seed: 1,
            threads: 0,
            env: HafoEnvConfig::default(),
        }
    }
}

impl EvalConfig {
    /// Checks the protocol settings.
    ///
    /// # Errors
    /// [`HafoError::InvalidConfig`] naming the field.
    pub fn validate(&self) -> Result<(), HafoError> {
        if self.num_envs == 0 {
            return Err(bad("eval.num_envs", 0.0, "need at least one episode"));
        }
        if !(self.seconds.is_finite() && self.seconds > 0.0) {
            return Err(bad("eval.seconds", self.seconds, "must be finite and > 0"));
        }
        if !(self.settle_s.is_finite() && self.settle_s >= 0.0 && self.settle_s < self.seconds) {
            return Err(bad(
                "eval.settle_s",
                self.settle_s,
                "must be finite, >= 0 and below eval.seconds",
            ));
        }
        if !(self.hand_ramp_s.is_finite() && self.hand_ramp_s >= 0.0) {
            return Err(bad(
                "eval.hand_ramp_s",
                self.hand_ramp_s,
                "must be finite and >= 0",
            ));
        }
        if !(0.0..=1.0).contains(&self.alpha) {
            return Err(bad("eval.alpha", self.alpha, "must be in [0, 1]"));
        }
        if !(self.command_range.is_finite() && self.command_range >= 0.0) {
            return Err(bad(
                "eval.command_range",
                self.command_range,
                "must be finite and >= 0",
            ));
        }
        Ok(())
    }

    /// The environment configuration a protocol runs: training forces off, no randomisation, episodes
    /// longer than the evaluation (no time-out inside it), α = 1 and no static arm poses, `n` environments.
    /// Whatever variant `env` was trained as, the protocol's environment takes the 29 joint actions
    /// ([`Controller`]s pad a lower-only policy's) and plays the moving arm reference (an Upper-Fix policy
    /// trained on the held default pose meets it here).
    #[must_use]
    pub fn env_config(&self, n: usize) -> HafoEnvConfig {
        let mut cfg = self.env.clone();
        cfg.num_envs = n;
        cfg.seed = self.seed;
        cfg.threads = self.threads;
        cfg.episode_length_s = self.seconds + 10.0 * cfg.policy_dt();
        cfg.random_initial_episode_length = false;
        cfg.forces = crate::env::ForceSetup::disabled();
        cfg.randomization.enabled = false;
        // The full arm reference from the first step, and a moving one in every episode.
        cfg.imitation = crate::env::ImitationConfig::full();
        cfg.imitation.curriculum.initial_level = self.alpha;
        cfg.reference.static_probability = 0.0;
        cfg.reference.hold_default_pose = false;
        cfg.agents = crate::env::Agents::LowerAndUpper;
        cfg
    }
}

/// Mean and (population) standard deviation of a set of values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MeanStd {
    /// Mean.
    pub mean: f64,
    /// Standard deviation.
    pub std: f64,
    /// Number of values.
    pub count: usize,
}

impl MeanStd {
    /// Statistics of `values` (NaN mean and std for an empty set).
    #[must_use]
    pub fn of(values: &[f64]) -> Self {
        let n = values.len();
        if n == 0 {
            return Self {
                mean: f64::NAN,
                std: f64::NAN,
                count: 0,
            };
        }
        let mean = values.iter().sum::<f64>() / n as f64;
        let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n as f64;
        Self {
            mean,
            std: var.sqrt(),
            count: n,
        }
    }
}

/// What one episode measured (means over its measured policy steps).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct EpisodeStats {
    /// Mean arm tracking error (rad).
    pub e_upper: f64,
    /// Mean velocity tracking error (m/s, rad/s mixed as in the paper).
    pub e_vel: f64,
    /// Mean action change per step.
    pub action_rate: f64,
    /// Episode time of the fall, if it fell.
    pub fell_at_s: Option<f64>,
    /// Policy steps that entered the means.
    pub measured_steps: usize,
}

/// One environment's episode, policy step by policy step (after each step, up to the fall): what the report's
/// trace figure draws.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct EpisodeTrace {
    /// The environment recorded.
    pub env: usize,
    /// Episode time after the step (s).
    pub time_s: Vec<f64>,
    /// Pelvis (base) height above the ground plane (m).
    pub pelvis_height_m: Vec<f64>,
    /// Magnitude of the pelvis spring-damper force (N; read from the privileged observation, so each component
    /// is clipped at the observation clip / force scale, 1000 N by default).
    pub spring_force_n: Vec<f64>,
    /// Magnitude of the force on the left hand (N, as the spring force).
    pub left_hand_force_n: Vec<f64>,
    /// Magnitude of the force on the right hand (N).
    pub right_hand_force_n: Vec<f64>,
    /// Arm tracking error `|q_ref − q|` averaged over the 14 arm joints (rad): `E_upper` of this step.
    pub e_upper_rad: Vec<f64>,
    /// Velocity tracking error of this step (`E_vel`).
    pub e_vel: Vec<f64>,
    /// Episode time of the fall, if it fell (the trace ends there).
    pub fell_at_s: Option<f64>,
}

impl EpisodeTrace {
    /// Appends environment `i`'s current state.
    fn record(&mut self, env: &HafoG1Env, i: usize, idx_q: &[usize]) -> Result<(), HafoError> {
        let (q, v) = env.robot_state(i)?;
        let mut q_arm = [0.0; NUM_UPPER];
        for k in 0..NUM_UPPER {
            q_arm[k] = q[idx_q[NUM_LOWER + k]];
        }
        let (_, critic) = env.observation(i)?;
        let scale = env.config().obs_scales.force;
        let norm = |at: usize| {
            (0..3)
                .map(|k| f64::from(critic[at + k]).powi(2))
                .sum::<f64>()
                .sqrt()
                / scale
        };
        let c = env.command(i)?;
        self.time_s.push(env.episode_time(i)?);
        self.pelvis_height_m.push(q[2]);
        self.spring_force_n
            .push(norm(crate::env::layout::SPRING_FORCE));
        self.left_hand_force_n
            .push(norm(crate::env::layout::LEFT_HAND_FORCE));
        self.right_hand_force_n
            .push(norm(crate::env::layout::RIGHT_HAND_FORCE));
        self.e_upper_rad
            .push(upper_error(env.upper_reference(i)?, &q_arm));
        self.e_vel
            .push(velocity_error([c[0], c[1], c[2]], [v[0], v[1], v[5]]));
        Ok(())
    }

    /// Number of recorded steps.
    #[must_use]
    pub fn len(&self) -> usize {
        self.time_s.len()
    }

    /// Whether nothing was recorded.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.time_s.is_empty()
    }
}

/// Summary of a protocol case.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CaseResult {
    /// `E_upper` over episodes (rad).
    pub e_upper: MeanStd,
    /// `E_vel` over episodes.
    pub e_vel: MeanStd,
    /// `Δa` over episodes.
    pub action_rate: MeanStd,
    /// Fraction of episodes that fell.
    pub fall_fraction: f64,
    /// Fall times of the episodes that fell (s).
    pub fall_time: MeanStd,
    /// The episodes.
    pub episodes: Vec<EpisodeStats>,
}

impl CaseResult {
    /// Summarises episodes.
    #[must_use]
    pub fn of(episodes: Vec<EpisodeStats>) -> Self {
        let measured: Vec<&EpisodeStats> =
            episodes.iter().filter(|e| e.measured_steps > 0).collect();
        let pick = |f: fn(&EpisodeStats) -> f64| {
            MeanStd::of(&measured.iter().map(|e| f(e)).collect::<Vec<_>>())
        };
        let falls: Vec<f64> = episodes.iter().filter_map(|e| e.fell_at_s).collect();
        let fell = falls.len();
        Self {
            fall_time: MeanStd::of(&falls),
            e_upper: pick(|e| e.e_upper),
            e_vel: pick(|e| e.e_vel),
            action_rate: pick(|e| e.action_rate),
            fall_fraction: fell as f64 / episodes.len().max(1) as f64,
            episodes,
        }
    }
}

/// Mean over the arm joints of `|q_ref − q|`.
#[must_use]
pub fn upper_error(reference: &[f64], q: &[f64]) -> f64 {
    let n = reference.len().min(q.len()).max(1);
    reference
        .iter()
        .zip(q)
        .map(|(r, x)| (r - x).abs())
        .sum::<f64>()
        / n as f64
}

/// Norm of the (vx, vy, yaw rate) tracking error.
#[must_use]
pub fn velocity_error(command: [f64; 3], measured: [f64; 3]) -> f64 {
    (0..3)
        .map(|k| (command[k] - measured[k]).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// Mean over joints of `|a − a_prev|`.
#[must_use]
pub fn action_rate(actions: &[f32], previous: &[f32]) -> f64 {
    let n = actions.len().min(previous.len()).max(1);
    actions
        .iter()
        .zip(previous)
        .map(|(a, b)| f64::from((a - b).abs()))
        .sum::<f64>()
        / n as f64
}

/// Runs one episode per scenario (one environment each, in parallel) and measures it. `setup` may edit the
/// environment configuration the protocol builds (e.g. to turn the spring on).
///
/// # Errors
/// Invalid configuration or scenarios, a controller failure.
pub fn run_episodes(
    controller: &mut dyn Controller,
    cfg: &EvalConfig,
    scenarios: &[Scenario],
    setup: impl FnOnce(&mut HafoEnvConfig),
) -> Result<Vec<EpisodeStats>, HafoError> {
    run_episodes_recording(controller, cfg, scenarios, setup, None)
}

/// As [`run_episodes`], also recording environment `trace_env`'s episode step by step ([`EpisodeTrace`]). The
/// recording only reads the simulation: the statistics are those of [`run_episodes`].
///
/// # Errors
/// As [`run_episodes`]; [`HafoError::BadEnvIndex`] if `trace_env` is not below `scenarios.len()`.
pub fn run_episodes_traced(
    controller: &mut dyn Controller,
    cfg: &EvalConfig,
    scenarios: &[Scenario],
    setup: impl FnOnce(&mut HafoEnvConfig),
    trace_env: usize,
) -> Result<(Vec<EpisodeStats>, EpisodeTrace), HafoError> {
    if trace_env >= scenarios.len() {
        return Err(HafoError::BadEnvIndex {
            index: trace_env,
            num_envs: scenarios.len(),
        });
    }
    let mut trace = EpisodeTrace {
        env: trace_env,
        ..EpisodeTrace::default()
    };
    let stats = run_episodes_recording(controller, cfg, scenarios, setup, Some(&mut trace))?;
    Ok((stats, trace))
}

/// The loop of [`run_episodes`], with an optional recording of one environment.
fn run_episodes_recording(
    controller: &mut dyn Controller,
    cfg: &EvalConfig,
    scenarios: &[Scenario],
    setup: impl FnOnce(&mut HafoEnvConfig),
    mut trace: Option<&mut EpisodeTrace>,
) -> Result<Vec<EpisodeStats>, HafoError> {
    cfg.validate()?;
    let n = scenarios.len();
    if n == 0 {
        return Ok(Vec::new());
    }
    let mut env_cfg = cfg.env_config(n);
    setup(&mut env_cfg);
    let mut env = HafoG1Env::new(env_cfg)?;
    let spec = env.spec().clone();
    let mut out = StepBuffers::new(&spec);
    env.reset(&mut out)?;
    for (i, s) in scenarios.iter().enumerate() {
        env.set_scenario(i, *s)?;
    }
    let idx_q = env.layout().idx_q.clone();
    let dt = env.config().policy_dt();
    let steps = (cfg.seconds / dt).round() as usize;
    let mut actions = vec![0.0f32; n * NUM_JOINTS];
    let mut previous = vec![0.0f32; n * NUM_JOINTS];
    let mut sums = vec![[0.0f64; 3]; n];
    let mut counts = vec![0usize; n];
    let mut fell_at: Vec<Option<f64>> = vec![None; n];
    let mut q_arm = [0.0; NUM_UPPER];
    for _ in 0..steps {
        previous.copy_from_slice(&actions);
        controller.act(&out.obs[0], &out.obs[1], &mut actions)?;
        if let Some(x) = actions.iter().find(|x| !x.is_finite()) {
            return Err(HafoError::Policy {
                path: "controller".into(),
                reason: format!("non-finite action {x}"),
            });
        }
        let t_before: Vec<f64> = (0..n)
            .map(|i| env.episode_time(i))
            .collect::<Result<_, _>>()?;
        env.step(&actions, &mut out)?;
        if let Some(tr) = trace.as_deref_mut() {
            let i = tr.env;
            if fell_at[i].is_none() {
                if out.dones[i] && !out.time_outs[i] {
                    tr.fell_at_s = Some(t_before[i] + dt);
                } else {
                    tr.record(&env, i, &idx_q)?;
                }
            }
        }
        for i in 0..n {
            if fell_at[i].is_some() {
                continue;
            }
            // A finished episode that is not a time-out is a fall (or a simulation failure).
            if out.dones[i] && !out.time_outs[i] {
                fell_at[i] = Some(t_before[i] + dt);
                continue;
            }
            let t = env.episode_time(i)?;
            if t <= cfg.settle_s {
                continue;
            }
            let (q, v) = env.robot_state(i)?;
            for k in 0..NUM_UPPER {
                q_arm[k] = q[idx_q[NUM_LOWER + k]];
            }
            let c = env.command(i)?;
            // Base-frame linear velocity (v[0..3], Pinocchio LOCAL) and yaw rate about the base z axis.
            let measured = [v[0], v[1], v[5]];
            sums[i][0] += upper_error(env.upper_reference(i)?, &q_arm);
            sums[i][1] += velocity_error([c[0], c[1], c[2]], measured);
            sums[i][2] += action_rate(
                &actions[i * NUM_JOINTS..(i + 1) * NUM_JOINTS],
                &previous[i * NUM_JOINTS..(i + 1) * NUM_JOINTS],
            );
            counts[i] += 1;
        }
    }
    Ok((0..n)
        .map(|i| {
            let c = counts[i].max(1) as f64;
            EpisodeStats {
                e_upper: sums[i][0] / c,
                e_vel: sums[i][1] / c,
                action_rate: sums[i][2] / c,
                fell_at_s: fell_at[i],
                measured_steps: counts[i],
            }
        })
        .collect())
}

/// Random commands (vx, vy, yaw rate) ~ U(−r, r)³, one per environment, seeded; planar commands below the
/// training threshold are zeroed as in training (the policy never saw them).
fn commands(cfg: &EvalConfig, n: usize, stream: u64) -> Vec<[f64; 3]> {
    let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed ^ stream);
    let r = cfg.command_range;
    let small = cfg.env.commands.small_command_threshold;
    (0..n)
        .map(|_| {
            if r > 0.0 {
                let c = [
                    rng.random_range(-r..=r),
                    rng.random_range(-r..=r),
                    rng.random_range(-r..=r),
                ];
                if c[0].hypot(c[1]) < small {
                    [0.0, 0.0, c[2]]
                } else {
                    c
                }
            } else {
                [0.0; 3]
            }
        })
        .collect()
}

/// Direction of the Table 1 hand forces.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum HandForceDirection {
    /// Straight down (a carried load).
    Down,
    /// A uniformly random direction in the lower hemisphere, per hand and episode.
    Random,
}

/// Table 1: for each magnitude, `cfg.num_envs` episodes with that force on each hand.
///
/// # Errors
/// See [`run_episodes`]; a negative or non-finite magnitude.
pub fn hand_loads(
    controller: &mut dyn Controller,
    cfg: &EvalConfig,
    magnitudes: &[f64],
    direction: HandForceDirection,
) -> Result<Vec<(f64, CaseResult)>, HafoError> {
    Ok(
        hand_loads_recording(controller, cfg, magnitudes, direction, None)?
            .into_iter()
            .map(|(f, r, _)| (f, r))
            .collect(),
    )
}

/// [`hand_loads`], also recording environment `trace_env`'s episode of every magnitude
/// ([`run_episodes_traced`]); the results are those of [`hand_loads`].
///
/// # Errors
/// See [`hand_loads`]; [`HafoError::BadEnvIndex`] if `trace_env` is not below `cfg.num_envs`.
pub fn hand_loads_traced(
    controller: &mut dyn Controller,
    cfg: &EvalConfig,
    magnitudes: &[f64],
    direction: HandForceDirection,
    trace_env: usize,
) -> Result<Vec<(f64, CaseResult, EpisodeTrace)>, HafoError> {
    Ok(
        hand_loads_recording(controller, cfg, magnitudes, direction, Some(trace_env))?
            .into_iter()
            .map(|(f, r, t)| (f, r, t.unwrap_or_default()))
            .collect(),
    )
}

fn hand_loads_recording(
    controller: &mut dyn Controller,
    cfg: &EvalConfig,
    magnitudes: &[f64],
    direction: HandForceDirection,
    trace_env: Option<usize>,
) -> Result<Vec<(f64, CaseResult, Option<EpisodeTrace>)>, HafoError> {
    let mut rng = ChaCha8Rng::seed_from_u64(cfg.seed ^ 0x7AB1);
    let cmds = commands(cfg, cfg.num_envs, 0xC0DE);
    let mut results = Vec::new();
    for &f in magnitudes {
        if !(f.is_finite() && f >= 0.0) {
            return Err(HafoError::InvalidConfig {
                field: "hand load magnitude",
                value: f.to_string(),
                reason: "must be finite and >= 0",
            });
        }
        let scenarios: Vec<Scenario> = cmds
            .iter()
            .map(|c| {
                let mut dir = || match direction {
                    HandForceDirection::Down => [0.0, 0.0, -1.0],
                    HandForceDirection::Random => lower_hemisphere(&mut rng),
                };
                let (l, r) = (dir(), dir());
                Scenario {
                    hand_forces: [l.map(|x| x * f), r.map(|x| x * f)],
                    hand_ramp_s: cfg.hand_ramp_s,
                    thrust: None,
                    command: Some(*c),
                }
            })
            .collect();
        let (eps, trace) = match trace_env {
            Some(k) => {
                let (eps, t) = run_episodes_traced(controller, cfg, &scenarios, |_| {}, k)?;
                (eps, Some(t))
            }
            None => (run_episodes(controller, cfg, &scenarios, |_| {})?, None),
        };
        results.push((f, CaseResult::of(eps), trace));
    }
    Ok(results)
}

/// A unit vector uniform on the lower hemisphere (z ≤ 0).
fn lower_hemisphere(rng: &mut ChaCha8Rng) -> [f64; 3] {
    let z: f64 = -rng.random_range(0.0..=1.0);
    let phi: f64 = rng.random_range(0.0..std::f64::consts::TAU);
    let s = (1.0 - z * z).max(0.0).sqrt();
    [s * phi.cos(), s * phi.sin(), z]
}

/// Table 2's lift beyond the spring's stretch at the robot's weight (m): drawn per episode, uniform (ours; the
/// paper gives no heights). See [`suspension_lift_m`].
pub const SUSPENSION_CLEARANCE_M: (f64, f64) = (0.2, 0.5);

/// Table 2's lift height range (m) for a robot of `mass_kg` on a spring of vertical stiffness `stiffness_z`
/// (N/m): the stretch `m g / K_z` at which the spring carries the robot's weight plus
/// [`SUSPENSION_CLEARANCE_M`], so that every episode's pelvis is lifted 0.2–0.5 m beyond the point where the
/// feet unload (the training range U(0, 2) m suspends only the ≈ 14 % of episodes drawn above 1.64 m).
///
/// # Errors
/// [`HafoError::InvalidConfig`] if the stiffness or the mass is not positive and finite.
pub fn suspension_lift_m(mass_kg: f64, stiffness_z: f64) -> Result<(f64, f64), HafoError> {
    if !(stiffness_z.is_finite() && stiffness_z > 0.0 && mass_kg.is_finite() && mass_kg > 0.0) {
        return Err(HafoError::InvalidConfig {
            field: "forces.spring.stiffness",
            value: format!("{stiffness_z} N/m for {mass_kg} kg"),
            reason: "Table 2 needs a vertical stiffness that can lift the robot",
        });
    }
    let stretch = mass_kg * 9.81 / stiffness_z;
    Ok((
        stretch + SUSPENSION_CLEARANCE_M.0,
        stretch + SUSPENSION_CLEARANCE_M.1,
    ))
}

/// Table 2: `cfg.num_envs` episodes with the pelvis spring-damper always on (no drop-outs), following the
/// configured suspension schedule at curriculum level 1 with the lift height drawn from
/// [`suspension_lift_m`], so every episode is suspended (its other durations as configured).
///
/// # Errors
/// See [`run_episodes`].
pub fn suspension(
    controller: &mut dyn Controller,
    cfg: &EvalConfig,
) -> Result<CaseResult, HafoError> {
    Ok(suspension_recording(controller, cfg, None)?.0)
}

/// [`suspension`], also recording environment `trace_env`'s episode ([`run_episodes_traced`]); the result is
/// that of [`suspension`].
///
/// # Errors
/// See [`suspension`]; [`HafoError::BadEnvIndex`] if `trace_env` is not below `cfg.num_envs`.
pub fn suspension_traced(
    controller: &mut dyn Controller,
    cfg: &EvalConfig,
    trace_env: usize,
) -> Result<(CaseResult, EpisodeTrace), HafoError> {
    let (r, t) = suspension_recording(controller, cfg, Some(trace_env))?;
    Ok((r, t.unwrap_or_default()))
}

fn suspension_recording(
    controller: &mut dyn Controller,
    cfg: &EvalConfig,
    trace_env: Option<usize>,
) -> Result<(CaseResult, Option<EpisodeTrace>), HafoError> {
    let scenarios: Vec<Scenario> = commands(cfg, cfg.num_envs, 0x5A5)
        .into_iter()
        .map(|c| Scenario {
            command: Some(c),
            ..Scenario::default()
        })
        .collect();
    let base = cfg.env.forces.clone();
    let mass = hafo_robots::g1_29dof_with(&hafo_robots::LoadOptions::default())?
        .model
        .total_mass();
    let lift = suspension_lift_m(mass, base.spring.stiffness.z)?;
    let setup = |e: &mut HafoEnvConfig| {
        e.forces.spring_enabled = true;
        e.forces.spring_episode_probability = 1.0;
        e.forces.spring = base.spring;
        e.forces.suspension = base.suspension;
        e.forces.suspension.height_m = lift;
        e.forces.activation.on_fraction = (1.0, 1.0);
        e.forces.activation.dropout_probability = 0.0;
        e.forces.curriculum.initial_level = 1.0;
    };
    Ok(match trace_env {
        Some(k) => {
            let (eps, t) = run_episodes_traced(controller, cfg, &scenarios, setup, k)?;
            (CaseResult::of(eps), Some(t))
        }
        None => (
            CaseResult::of(run_episodes(controller, cfg, &scenarios, setup)?),
            None,
        ),
    })
}

/// How a Figure 4 thrust is applied.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum ThrustMode {
    /// From `settle_s` to the end of the episode.
    Sustained,
    /// For this many seconds from `settle_s` (the paper: 1 s).
    Transient(f64),
}

/// The largest thrust survived in one direction.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DirectionResult {
    /// Direction in the horizontal plane (degrees from world +x towards +y; the robot starts facing +x).
    pub direction_deg: f64,
    /// The largest magnitude that, with every smaller one tried, did not make the robot fall (0 if the
    /// smallest already did).
    pub max_survived_n: f64,
    /// Whether each tried magnitude was survived.
    pub survived: Vec<bool>,
    /// Episodes that fell before the thrust started (the controller cannot stand; the magnitudes mean
    /// nothing then).
    pub fell_before_thrust: usize,
}

/// The largest magnitude of an increasing list whose prefix was all survived.
#[must_use]
pub fn largest_survived(magnitudes: &[f64], survived: &[bool]) -> f64 {
    magnitudes
        .iter()
        .zip(survived)
        .take_while(|(_, &ok)| ok)
        .last()
        .map_or(0.0, |(m, _)| *m)
}

/// Figure 4: thrusts of each magnitude (increasing) from `directions` equally spaced horizontal
/// directions, one standing-command episode each (`cfg.num_envs` is not used). Survival = no fall before
/// the end of the episode.
///
/// # Errors
/// See [`run_episodes`]; magnitudes not positive, finite and increasing.
pub fn thrust_tolerance(
    controller: &mut dyn Controller,
    cfg: &EvalConfig,
    directions: usize,
    magnitudes: &[f64],
    mode: ThrustMode,
) -> Result<Vec<DirectionResult>, HafoError> {
    if magnitudes.is_empty()
        || magnitudes.iter().any(|m| !(m.is_finite() && *m > 0.0))
        || magnitudes.windows(2).any(|w| w[1] <= w[0])
    {
        return Err(HafoError::InvalidConfig {
            field: "thrust magnitudes",
            value: format!("{magnitudes:?}"),
            reason: "must be positive, finite and increasing",
        });
    }
    let duration = match mode {
        ThrustMode::Sustained => f64::INFINITY,
        ThrustMode::Transient(d) => d,
    };
    let mut scenarios = Vec::new();
    for d in 0..directions {
        let angle = std::f64::consts::TAU * d as f64 / directions as f64;
        for &m in magnitudes {
            scenarios.push(Scenario {
                hand_forces: [[0.0; 3]; 2],
                thrust: Some(Thrust {
                    force: [m * angle.cos(), m * angle.sin(), 0.0],
                    start_s: cfg.settle_s,
                    duration_s: duration,
                }),
                command: Some([0.0; 3]),
                ..Scenario::default()
            });
        }
    }
    let eps = run_episodes(controller, cfg, &scenarios, |_| {})?;
    Ok((0..directions)
        .map(|d| {
            let cases = &eps[d * magnitudes.len()..(d + 1) * magnitudes.len()];
            let survived: Vec<bool> = cases.iter().map(|e| e.fell_at_s.is_none()).collect();
            DirectionResult {
                direction_deg: 360.0 * d as f64 / directions as f64,
                max_survived_n: largest_survived(magnitudes, &survived),
                survived,
                fell_before_thrust: cases
                    .iter()
                    .filter(|e| e.fell_at_s.is_some_and(|t| t <= cfg.settle_s))
                    .count(),
            }
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table2_lift_clears_the_weight() {
        let (lo, hi) = suspension_lift_m(33.341_142_02, 200.0).unwrap();
        // 327 N of weight stretch a 200 N/m spring by 1.635 m; 0.2–0.5 m more lifts the robot.
        assert!(
            (lo - 1.835_383).abs() < 1e-6 && (hi - 2.135_383).abs() < 1e-6,
            "{lo} {hi}"
        );
        assert!(suspension_lift_m(33.0, 0.0).is_err());
        assert!(suspension_lift_m(f64::NAN, 200.0).is_err());
    }

    #[test]
    fn metric_formulas() {
        assert!((upper_error(&[1.0, -1.0], &[0.5, -2.0]) - 0.75).abs() < 1e-15);
        assert!((velocity_error([0.5, 0.0, 0.0], [0.2, 0.4, 0.0]) - 0.5).abs() < 1e-15);
        assert!((action_rate(&[1.0, 0.0, -1.0], &[0.0, 0.0, 1.0]) - 1.0).abs() < 1e-7);
        let s = MeanStd::of(&[1.0, 3.0]);
        assert_eq!((s.mean, s.std, s.count), (2.0, 1.0, 2));
        assert!(MeanStd::of(&[]).mean.is_nan());
    }

    #[test]
    fn survival_prefix() {
        let m = [50.0, 100.0, 150.0, 200.0];
        assert_eq!(largest_survived(&m, &[true, true, false, true]), 100.0);
        assert_eq!(largest_survived(&m, &[false, true, true, true]), 0.0);
        assert_eq!(largest_survived(&m, &[true; 4]), 200.0);
    }

    #[test]
    fn case_summary_counts_falls() {
        let e = |fell: Option<f64>, x: f64| EpisodeStats {
            e_upper: x,
            e_vel: x,
            action_rate: x,
            fell_at_s: fell,
            measured_steps: 10,
        };
        let r = CaseResult::of(vec![e(None, 1.0), e(Some(3.0), 3.0)]);
        assert_eq!(r.fall_fraction, 0.5);
        assert_eq!(r.e_upper.mean, 2.0);
    }

    #[test]
    fn hemisphere_directions_are_unit_and_downward() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for _ in 0..100 {
            let d = lower_hemisphere(&mut rng);
            let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            assert!((n - 1.0).abs() < 1e-12 && d[2] <= 0.0);
        }
    }

    #[test]
    fn rejects_bad_settings() {
        let cfg = EvalConfig {
            settle_s: 20.0,
            ..EvalConfig::default()
        };
        assert!(matches!(
            cfg.validate(),
            Err(HafoError::InvalidConfig {
                field: "eval.settle_s",
                ..
            })
        ));
        let cfg = EvalConfig::default();
        assert!(thrust_tolerance(
            &mut ZeroActions,
            &cfg,
            8,
            &[100.0, 50.0],
            ThrustMode::Sustained
        )
        .is_err());
    }
}
