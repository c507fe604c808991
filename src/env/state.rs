//! One environment: its simulation, random streams, commands, reference, forces and reward bookkeeping.

use std::sync::Arc;

use hafo_dynamics::sim::{readout, step, SimData, SimModel};
use hafo_dynamics::BodyId;
use hafo_forces::{
    env_seed, Activation, AnchorSchedule, ArmLimits, BodyState, HandInput, HandLoads, RandomThrust,
    ScheduleSampler, SpringDamper, VelocityPush, Wrench,
};
use hafo_rewards::{AirTimeTracker, RewardOutput, RewardSnapshot, TermValues};
use nalgebra::{Rotation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::reference::ArmReference;
use super::robot::{uniform, NUM_JOINTS, NUM_LOWER, NUM_UPPER};
use super::scenario::Scenario;
use super::{layout as ix, Context, ACTOR_OBS_DIM, CRITIC_OBS_DIM};
use crate::error::HafoError;
use crate::motion::ClipCursor;

use super::OBSERVATION_CLIP as OBS_CLIP;
/// Foot points (foot-body frame) whose left/right distances feed the feet-parallel term: heel, ankle, toe.
const FOOT_POINTS: [[f64; 3]; 3] = [[-0.05, 0.0, -0.03], [0.0, 0.0, 0.0], [0.12, 0.0, -0.03]];

/// The state of one environment.
pub(crate) struct EnvState {
    /// Index in the batch.
    pub index: usize,
    sm: Arc<SimModel>,
    /// Simulation state and buffers.
    pub sd: SimData,
    rng: ChaCha8Rng,
    // Commands.
    command: [f64; 3],
    stand: bool,
    // Reference and actions.
    /// The sinusoid reference (used when no motion library is configured).
    reference: ArmReference,
    /// The episode's clip of the motion library (when one is configured).
    clip: Option<ClipCursor>,
    /// The arm reference at the current time (before the α blend).
    pub ref_raw: [f64; NUM_UPPER],
    ref_alpha: [f64; NUM_UPPER],
    /// The `ref_α` the last targets were built around.
    pub applied_reference: [f64; NUM_UPPER],
    actions: [f64; NUM_JOINTS],
    last_actions: [f64; NUM_JOINTS],
    /// PD targets of the last step.
    pub targets: [f64; NUM_JOINTS],
    delay: bool,
    // Episode clock.
    time: f64,
    /// Policy steps of the current episode (including a random initial offset).
    pub episode_steps: u64,
    /// Policy steps actually simulated this episode.
    pub steps_this_episode: u64,
    // Forces.
    /// Curriculum level of the current episode.
    pub level: f64,
    /// Progressive-imitation level α of the current episode (the curriculum's; unused by the episode ramp).
    pub alpha_level: f64,
    spring: SpringDamper,
    sampler: ScheduleSampler,
    schedule: AnchorSchedule,
    schedule_t: f64,
    activation: Activation,
    /// The activation gate was on at the last policy step.
    spring_gate_on: bool,
    /// This episode has the spring (drawn at reset with `spring_episode_probability`).
    spring_this_episode: bool,
    hands: HandLoads,
    push: VelocityPush,
    /// Training thrust pulses at the pelvis.
    thrust: RandomThrust,
    /// Draws of the disturbances' randomisation (application points, spring delay), a stream of its own so
    /// that the others do not change when it is switched off.
    disturb_rng: ChaCha8Rng,
    /// This episode's spring attachment point in pelvis coordinates (m).
    spring_offset: Vector3<f64>,
    /// This episode's hand-load application points in the rubber-hand frames (m).
    hand_offset: [Vector3<f64>; 2],
    /// This episode's delay before the spring may engage (s).
    spring_delay: f64,
    spring_force: Vector3<f64>,
    hand_forces: [Vector3<f64>; 2],
    /// Policy steps this episode with the spring tension above the on-threshold.
    pub spring_on_steps: u64,
    /// Evaluation forces and command, kept across resets.
    pub scenario: Scenario,
    // Rewards.
    air: AirTimeTracker,
    snap: RewardSnapshot,
    prev_dof_vel: [f64; NUM_JOINTS],
    /// Rewards (lower, upper) of the last step.
    pub last_reward: (f64, f64),
    /// Summed rewards of the current episode.
    pub episode_reward: (f64, f64),
    /// Summed weighted value of every reward term over the current episode.
    pub term_sums: TermValues,
    /// Non-finite action entries replaced by 0 this episode.
    pub non_finite_episode: u64,
    /// ... since the environment was built.
    pub non_finite_total: u64,
    reward_out: RewardOutput,
    // Step outcome.
    /// The last step ended the episode.
    pub done: bool,
    /// ... by its time limit.
    pub time_out: bool,
    /// ... by a simulation or model failure.
    pub failed: bool,
    /// Message of a failure in the last step (taken by the batch for counting).
    pub failure: Option<String>,
    /// Observations after the last step or reset.
    pub obs_actor: Vec<f32>,
    /// Privileged observations.
    pub obs_critic: Vec<f32>,
}

/// Everything of an [`EnvState`] that carries over from one step to the next (for exact resume): the
/// simulation state, every random stream and all episode bookkeeping. Buffers recomputed at every step or
/// observation (kinematics, observations, reward snapshot) are not part of it.
#[derive(Serialize, Deserialize)]
pub(crate) struct EnvSnapshot {
    q: Vec<f64>,
    v: Vec<f64>,
    sim_time: f64,
    pd: [Vec<f64>; 5],
    warm_start: hafo_dynamics::sim::WarmStart,
    rng: ChaCha8Rng,
    command: [f64; 3],
    stand: bool,
    reference: ArmReference,
    /// Absent in states saved before motion libraries existed.
    #[serde(default)]
    clip: Option<ClipCursor>,
    ref_raw: [f64; NUM_UPPER],
    ref_alpha: [f64; NUM_UPPER],
    applied_reference: [f64; NUM_UPPER],
    actions: [f64; NUM_JOINTS],
    last_actions: [f64; NUM_JOINTS],
    targets: [f64; NUM_JOINTS],
    delay: bool,
    time: f64,
    episode_steps: u64,
    steps_this_episode: u64,
    level: f64,
    alpha_level: f64,
    sampler: ScheduleSampler,
    schedule: AnchorSchedule,
    schedule_t: f64,
    activation: Activation,
    spring_gate_on: bool,
    spring_this_episode: bool,
    hands: HandLoads,
    push: VelocityPush,
    /// Absent in states saved before training thrusts existed (the fresh generator is kept).
    #[serde(default)]
    thrust: Option<RandomThrust>,
    #[serde(default)]
    disturb_rng: Option<ChaCha8Rng>,
    #[serde(default)]
    spring_offset: Vector3<f64>,
    #[serde(default)]
    hand_offset: [Vector3<f64>; 2],
    #[serde(default)]
    spring_delay: f64,
    spring_force: Vector3<f64>,
    hand_forces: [Vector3<f64>; 2],
    spring_on_steps: u64,
    scenario: Scenario,
    air: AirTimeTracker,
    prev_dof_vel: [f64; NUM_JOINTS],
    last_reward: (f64, f64),
    episode_reward: (f64, f64),
    term_sums: TermValues,
    non_finite_episode: u64,
    non_finite_total: u64,
    done: bool,
    time_out: bool,
    failed: bool,
}

/// World pose and twist of a frame rigidly attached to `body` at `placement`.
fn frame_state(sd: &SimData, body: BodyId, placement: &hafo_dynamics::SE3) -> BodyState {
    let pose = readout::body_pose(sd, body).compose(placement);
    let p = pose.translation;
    let (_, w) = readout::body_twist(sd, body);
    let v = readout::point_velocity(sd, body, &p).unwrap_or_else(Vector3::zeros);
    BodyState {
        position: p,
        orientation: UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(
            pose.rotation,
        )),
        linear_velocity: v,
        angular_velocity: w,
    }
}

fn clip_obs(x: f64) -> f32 {
    (x as f32).clamp(-OBS_CLIP, OBS_CLIP)
}

impl EnvState {
    /// A new environment (not yet reset).
    pub fn new(
        index: usize,
        sm: Arc<SimModel>,
        cfg: &super::HafoEnvConfig,
        layout: &super::RobotLayout,
    ) -> Result<Self, HafoError> {
        let seed = |k: u64| env_seed(cfg.seed.wrapping_add(k.wrapping_mul(0x9E37_79B9)), index);
        let f = &cfg.forces;
        let sd = SimData::new(&sm);
        let mut snap = RewardSnapshot::standing(NUM_LOWER, NUM_UPPER);
        snap.dt = cfg.policy_dt();
        snap.base_height_target = cfg.base_height_target;
        snap.default_dof_pos = layout.default.clone();
        snap.torque_limits = layout.torque_limit.clone();
        snap.dof_pos_limits_low = layout.lower.clone();
        snap.dof_pos_limits_high = layout.upper.clone();
        snap.left_foot_points = vec![[0.0; 3]; FOOT_POINTS.len()];
        snap.right_foot_points = vec![[0.0; 3]; FOOT_POINTS.len()];
        let mut rng = ChaCha8Rng::seed_from_u64(seed(1));
        let reference = ArmReference::sample(
            &cfg.reference,
            &layout.default[NUM_LOWER..],
            &layout.lower[NUM_LOWER..],
            &layout.upper[NUM_LOWER..],
            &mut rng,
        );
        let mut sampler = ScheduleSampler::new(cfg.forces.suspension, seed(2))?;
        let schedule = sampler.sample(Vector3::new(0.0, 0.0, layout.base_height), 0.0)?;
        Ok(Self {
            index,
            sd,
            sm,
            rng,
            command: [0.0; 3],
            stand: true,
            reference,
            clip: None,
            ref_raw: [0.0; NUM_UPPER],
            ref_alpha: [0.0; NUM_UPPER],
            applied_reference: [0.0; NUM_UPPER],
            actions: [0.0; NUM_JOINTS],
            last_actions: [0.0; NUM_JOINTS],
            targets: [0.0; NUM_JOINTS],
            delay: false,
            time: 0.0,
            episode_steps: 0,
            steps_this_episode: 0,
            level: cfg.forces.curriculum.initial_level,
            alpha_level: cfg.imitation.curriculum.initial_level,
            spring: SpringDamper::new(f.spring)?,
            sampler,
            schedule,
            schedule_t: 0.0,
            activation: Activation::new(f.activation, seed(3))?,
            spring_gate_on: false,
            spring_this_episode: true,
            hands: HandLoads::new(f.hand_loads, 2, seed(4))?,
            push: VelocityPush::new(f.push, seed(5))?,
            thrust: RandomThrust::new(f.thrust.clone(), seed(6))?,
            disturb_rng: ChaCha8Rng::seed_from_u64(seed(7)),
            spring_offset: Vector3::zeros(),
            hand_offset: [Vector3::zeros(); 2],
            spring_delay: 0.0,
            spring_force: Vector3::zeros(),
            hand_forces: [Vector3::zeros(); 2],
            spring_on_steps: 0,
            scenario: Scenario::default(),
            air: AirTimeTracker::new(2, 1.0),
            snap,
            prev_dof_vel: [0.0; NUM_JOINTS],
            last_reward: (0.0, 0.0),
            episode_reward: (0.0, 0.0),
            term_sums: TermValues::default(),
            non_finite_episode: 0,
            non_finite_total: 0,
            reward_out: RewardOutput::default(),
            done: false,
            time_out: false,
            failed: false,
            failure: None,
            obs_actor: vec![0.0; ACTOR_OBS_DIM],
            obs_critic: vec![0.0; CRITIC_OBS_DIM],
        })
    }

    /// (vx, vy, yaw rate, stand flag).
    pub fn command_vector(&self) -> [f64; 4] {
        [
            self.command[0],
            self.command[1],
            self.command[2],
            if self.stand { 1.0 } else { 0.0 },
        ]
    }

    /// Draws a new command: stand with probability p (all zero), else uniform velocities with small planar
    /// commands zeroed.
    fn sample_command(&mut self, ctx: &Context) {
        if let Some(fixed) = self.scenario.command {
            self.command = fixed;
            self.stand = fixed == [0.0; 3];
            return;
        }
        let c = &ctx.cfg.commands;
        self.stand = self.rng.random_bool(c.stand_probability);
        let vx = uniform(&mut self.rng, c.lin_vel_x);
        let vy = uniform(&mut self.rng, c.lin_vel_y);
        let wz = uniform(&mut self.rng, c.yaw_rate);
        self.command = if self.stand {
            [0.0; 3]
        } else if vx.hypot(vy) < c.small_command_threshold {
            [0.0, 0.0, wz]
        } else {
            [vx, vy, wz]
        };
    }

    /// Installs an evaluation scenario; a fixed command takes effect at once.
    pub fn set_scenario(&mut self, scenario: Scenario) {
        self.scenario = scenario;
        if let Some(fixed) = scenario.command {
            self.command = fixed;
            self.stand = fixed == [0.0; 3];
        }
    }

    /// Episode time (s).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// The episode's clip of the motion library, if one is configured.
    pub fn clip(&self) -> Option<ClipCursor> {
        self.clip
    }

    /// The state that carries over between steps (see [`EnvSnapshot`]).
    pub fn snapshot(&self) -> EnvSnapshot {
        let pd = &self.sd.pd;
        EnvSnapshot {
            q: self.sd.q.as_slice().to_vec(),
            v: self.sd.v.as_slice().to_vec(),
            sim_time: self.sd.time,
            pd: [
                pd.kp.clone(),
                pd.kd.clone(),
                pd.q_target.clone(),
                pd.v_target.clone(),
                pd.tau_ff.clone(),
            ],
            warm_start: self.sd.warm_start(),
            rng: self.rng.clone(),
            command: self.command,
            stand: self.stand,
            reference: self.reference.clone(),
            clip: self.clip,
            ref_raw: self.ref_raw,
            ref_alpha: self.ref_alpha,
            applied_reference: self.applied_reference,
            actions: self.actions,
            last_actions: self.last_actions,
            targets: self.targets,
            delay: self.delay,
            time: self.time,
            episode_steps: self.episode_steps,
            steps_this_episode: self.steps_this_episode,
            level: self.level,
            alpha_level: self.alpha_level,
            sampler: self.sampler.clone(),
            schedule: self.schedule.clone(),
            schedule_t: self.schedule_t,
            activation: self.activation.clone(),
            spring_gate_on: self.spring_gate_on,
            spring_this_episode: self.spring_this_episode,
            hands: self.hands.clone(),
            push: self.push.clone(),
            thrust: Some(self.thrust.clone()),
            disturb_rng: Some(self.disturb_rng.clone()),
            spring_offset: self.spring_offset,
            hand_offset: self.hand_offset,
            spring_delay: self.spring_delay,
            spring_force: self.spring_force,
            hand_forces: self.hand_forces,
            spring_on_steps: self.spring_on_steps,
            scenario: self.scenario,
            air: self.air.clone(),
            prev_dof_vel: self.prev_dof_vel,
            last_reward: self.last_reward,
            episode_reward: self.episode_reward,
            term_sums: self.term_sums,
            non_finite_episode: self.non_finite_episode,
            non_finite_total: self.non_finite_total,
            done: self.done,
            time_out: self.time_out,
            failed: self.failed,
        }
    }

    /// Restores a [`EnvState::snapshot`] and recomputes kinematics and observations.
    ///
    /// # Errors
    /// A snapshot whose vector sizes do not fit this environment's robot.
    pub fn restore(&mut self, s: EnvSnapshot, ctx: &Context) -> Result<(), HafoError> {
        let (nq, nv, na) = (self.sd.q.len(), self.sd.v.len(), self.sd.pd.kp.len());
        let sizes_ok = s.q.len() == nq && s.v.len() == nv && s.pd.iter().all(|p| p.len() == na);
        if !sizes_ok {
            return Err(HafoError::BadLength {
                what: "saved environment state (q, v or PD vectors)",
                got: s.q.len(),
                expected: nq,
            });
        }
        if let Some(c) = &s.clip {
            if !ctx.motions.is_some_and(|lib| lib.contains(c)) {
                return Err(HafoError::InvalidConfig {
                    field: "saved environment state",
                    value: format!("{c:?}"),
                    reason: "not a clip of the configured motion library",
                });
            }
        }
        self.sd.q.as_mut_slice().copy_from_slice(&s.q);
        self.sd.v.as_mut_slice().copy_from_slice(&s.v);
        self.sd.time = s.sim_time;
        let [kp, kd, qt, vt, ff] = s.pd;
        self.sd.pd.kp = kp;
        self.sd.pd.kd = kd;
        self.sd.pd.q_target = qt;
        self.sd.pd.v_target = vt;
        self.sd.pd.tau_ff = ff;
        self.sd.set_warm_start(&s.warm_start);
        self.rng = s.rng;
        self.command = s.command;
        self.stand = s.stand;
        self.reference = s.reference;
        self.clip = s.clip;
        self.ref_raw = s.ref_raw;
        self.ref_alpha = s.ref_alpha;
        self.applied_reference = s.applied_reference;
        self.actions = s.actions;
        self.last_actions = s.last_actions;
        self.targets = s.targets;
        self.delay = s.delay;
        self.time = s.time;
        self.episode_steps = s.episode_steps;
        self.steps_this_episode = s.steps_this_episode;
        self.level = s.level;
        self.alpha_level = s.alpha_level;
        self.sampler = s.sampler;
        self.schedule = s.schedule;
        self.schedule_t = s.schedule_t;
        self.activation = s.activation;
        self.spring_gate_on = s.spring_gate_on;
        self.spring_this_episode = s.spring_this_episode;
        self.hands = s.hands;
        self.push = s.push;
        if let Some(t) = s.thrust {
            self.thrust = t;
        }
        if let Some(r) = s.disturb_rng {
            self.disturb_rng = r;
        }
        self.spring_offset = s.spring_offset;
        self.hand_offset = s.hand_offset;
        self.spring_delay = s.spring_delay;
        self.spring_force = s.spring_force;
        self.hand_forces = s.hand_forces;
        self.spring_on_steps = s.spring_on_steps;
        self.scenario = s.scenario;
        self.air = s.air;
        self.prev_dof_vel = s.prev_dof_vel;
        self.last_reward = s.last_reward;
        self.episode_reward = s.episode_reward;
        self.term_sums = s.term_sums;
        self.non_finite_episode = s.non_finite_episode;
        self.non_finite_total = s.non_finite_total;
        self.done = s.done;
        self.time_out = s.time_out;
        self.failed = s.failed;
        self.failure = None;
        self.sd.clear_external_wrenches();
        self.observe(ctx);
        Ok(())
    }

    /// The arm reference at episode time `t` into `q` (and its velocity into `v`): the default arm pose with
    /// [`ReferenceConfig::hold_default_pose`](super::ReferenceConfig::hold_default_pose), else the episode's clip
    /// when a motion library is configured, else the sinusoids.
    fn reference_at(
        &self,
        ctx: &Context,
        t: f64,
        q: &mut [f64; NUM_UPPER],
        v: Option<&mut [f64; NUM_UPPER]>,
    ) {
        if ctx.cfg.reference.hold_default_pose {
            q.copy_from_slice(&ctx.layout.default[NUM_LOWER..]);
            if let Some(v) = v {
                v.fill(0.0);
            }
            return;
        }
        match (&self.clip, ctx.motions) {
            (Some(c), Some(lib)) => {
                lib.position(c, t, q);
                if let Some(v) = v {
                    lib.velocity(c, t, v);
                }
            }
            _ => {
                self.reference.position(t, q);
                if let Some(v) = v {
                    self.reference.velocity(t, v);
                }
            }
        }
    }

    /// Progressive-imitation gain α at the current episode time.
    fn alpha(&self, ctx: &Context) -> f64 {
        let im = &ctx.cfg.imitation;
        match im.mode {
            super::ImitationMode::Curriculum => self.alpha_level,
            super::ImitationMode::EpisodeRamp if im.ramp_s <= 0.0 => 1.0,
            super::ImitationMode::EpisodeRamp => {
                (im.initial_alpha + (1.0 - im.initial_alpha) * self.time / im.ramp_s).min(1.0)
            }
        }
    }

    /// Starts a new episode at force level `level` and imitation level `alpha`.
    pub fn reset(&mut self, ctx: &Context, level: f64, alpha: f64, random_length: bool) {
        let (cfg, lay) = (ctx.cfg, ctx.layout);
        let max = cfg.max_episode_steps();
        // Domain randomisation drawn per episode: PD gain scales and the control delay.
        let (kp_s, kd_s) = if cfg.randomization.enabled {
            (
                uniform(&mut self.rng, cfg.randomization.gain_scale),
                uniform(&mut self.rng, cfg.randomization.gain_scale),
            )
        } else {
            (1.0, 1.0)
        };
        self.delay =
            cfg.randomization.enabled && self.rng.random_bool(cfg.randomization.delay_probability);
        for i in 0..NUM_JOINTS {
            let a = lay.actuator[i];
            self.sd.pd.kp[a] = lay.kp[i] * kp_s;
            self.sd.pd.kd[a] = lay.kd[i] * kd_s;
            self.sd.pd.v_target[a] = 0.0;
            self.sd.pd.tau_ff[a] = 0.0;
        }
        // A new arm reference (a clip and start of the motion library, else new sinusoids), then the robot:
        // lower joints default × U(scale), arms on the reference.
        match ctx.motions {
            Some(lib) => {
                self.clip = Some(lib.sample(
                    &mut self.rng,
                    cfg.episode_length_s,
                    cfg.reference.static_probability,
                ));
            }
            None => {
                self.reference = ArmReference::sample(
                    &cfg.reference,
                    &lay.default[NUM_LOWER..],
                    &lay.lower[NUM_LOWER..],
                    &lay.upper[NUM_LOWER..],
                    &mut self.rng,
                );
            }
        }
        let (mut ref_q, mut ref_v) = ([0.0; NUM_UPPER], [0.0; NUM_UPPER]);
        self.reference_at(ctx, 0.0, &mut ref_q, Some(&mut ref_v));
        self.ref_raw = ref_q;
        let q = &mut self.sd.q;
        let v = &mut self.sd.v;
        q.fill(0.0);
        v.fill(0.0);
        q[2] = lay.base_height;
        q[6] = 1.0;
        for i in 0..NUM_JOINTS {
            let qi = if i < NUM_LOWER {
                lay.default[i] * uniform(&mut self.rng, cfg.reset.lower_dof_scale)
            } else {
                v[lay.idx_v[i]] = ref_v[i - NUM_LOWER];
                self.ref_raw[i - NUM_LOWER]
            };
            q[lay.idx_q[i]] = qi.clamp(lay.lower[i], lay.upper[i]);
        }
        let r = cfg.reset.root_velocity;
        for k in 0..6 {
            v[k] = uniform(&mut self.rng, (-r, r));
        }
        self.sd.time = 0.0;
        self.sd.clear_external_wrenches();
        // Commands, clocks, actions.
        self.sample_command(ctx);
        self.time = 0.0;
        self.episode_steps = if random_length {
            self.rng.random_range(0..max)
        } else {
            0
        };
        self.steps_this_episode = 0;
        self.actions = [0.0; NUM_JOINTS];
        self.last_actions = [0.0; NUM_JOINTS];
        // Forces at the new level; the suspension starts at the pelvis.
        self.level = level;
        self.alpha_level = alpha;
        self.spring_gate_on = false;
        let p = cfg.forces.spring_episode_probability;
        self.spring_this_episode = p >= 1.0 || (p > 0.0 && self.rng.random_bool(p));
        self.hands.reset();
        self.activation.reset();
        self.push.reset();
        self.thrust.reset();
        // Where the spring and the hand loads act, and when the spring may first engage, are drawn from a
        // stream of their own.
        let fs = &cfg.forces;
        self.spring_offset = fs.spring_offset.sample(&mut self.disturb_rng);
        self.hand_offset = [
            fs.hand_offset.sample(&mut self.disturb_rng),
            fs.hand_offset.sample(&mut self.disturb_rng),
        ];
        self.spring_delay = uniform(&mut self.disturb_rng, fs.spring_start_delay_s);
        let start = Vector3::new(0.0, 0.0, lay.base_height) + self.spring_offset;
        if let Ok(s) = self.sampler.sample(start, level) {
            self.schedule = s;
        }
        self.schedule_t = 0.0;
        self.spring_force = Vector3::zeros();
        self.hand_forces = [Vector3::zeros(); 2];
        self.spring_on_steps = 0;
        // Reward bookkeeping.
        self.air.reset();
        for i in 0..NUM_JOINTS {
            self.prev_dof_vel[i] = self.sd.v[lay.idx_v[i]];
        }
        self.episode_reward = (0.0, 0.0);
        self.term_sums = TermValues::default();
        self.non_finite_episode = 0;
    }

    /// Computes the forces of this policy step and writes them into the simulation (spring and hand loads as
    /// external wrenches held over the substeps; a push as an instantaneous change of the base twist).
    fn apply_forces(&mut self, ctx: &Context, dt: f64) -> Result<(), hafo_forces::ForceError> {
        let (f, lay) = (&ctx.cfg.forces, ctx.layout);
        self.sd.clear_external_wrenches();
        let imu = readout::imu(&self.sm, &self.sd);
        let pelvis = frame_state(&self.sd, lay.pelvis, &hafo_dynamics::SE3::identity());
        // Pelvis spring-damper on its suspension schedule, gated on/off, attached at this episode's point. A
        // finished schedule, and every re-engagement of the gate, draws a new schedule whose anchor starts at
        // the current attachment point, so a robot that moved while the spring was off is never yanked back to
        // an old anchor. Before the episode's start delay the gate stays off.
        self.spring_force = Vector3::zeros();
        let mut pelvis_wrench = Wrench::zero(pelvis.position);
        if f.spring_enabled && self.spring_this_episode {
            let attach = frame_state(
                &self.sd,
                lay.pelvis,
                &hafo_dynamics::SE3::from_translation(self.spring_offset),
            );
            let gate = self.activation.step(dt)?;
            let gain = if self.time < self.spring_delay {
                0.0
            } else {
                gate
            };
            let engaged = gain > 0.0 && !self.spring_gate_on;
            self.spring_gate_on = gain > 0.0;
            if engaged || self.schedule_t > self.schedule.total_duration() {
                self.schedule = self.sampler.sample(attach.position, self.level)?;
                self.schedule_t = 0.0;
            }
            let target = self.schedule.at(self.schedule_t)?;
            self.schedule_t += dt;
            let out = self.spring.evaluate(&attach, &target)?;
            let strength = if f.spring_scales_with_level {
                self.level
            } else {
                1.0
            };
            let w = out.wrench.scaled(gain * strength);
            self.spring_force = w.force;
            if w.force.norm() > ctx.rewards.config().spring_zero_epsilon {
                self.spring_on_steps += 1;
            }
            if w.force.norm() > 0.0 {
                pelvis_wrench = w.shifted_to(pelvis.position);
            }
        }
        // Training thrust pulses and an evaluation thrust add to the spring on the pelvis.
        if f.thrust_enabled {
            let w = self.thrust.step(dt, self.level, &pelvis)?;
            pelvis_wrench = pelvis_wrench.plus(&w);
        }
        if let Some(thrust) = &self.scenario.thrust {
            pelvis_wrench.force += Vector3::from(thrust.at(self.time));
        }
        if pelvis_wrench.force.norm() > 0.0 || pelvis_wrench.torque.norm() > 0.0 {
            let _ = self.sd.set_external_wrench(
                lay.pelvis,
                pelvis_wrench.force,
                pelvis_wrench.torque,
                pelvis_wrench.point,
            );
        }
        // Hand loads bounded by each arm's Jacobian and torque limits, plus the evaluation hand forces.
        self.hand_forces = [Vector3::zeros(); 2];
        let scenario_hands = self.scenario.hand_forces != [[0.0; 3]; 2];
        if f.hand_loads_enabled || scenario_hands {
            let states: [BodyState; 2] = std::array::from_fn(|side| {
                let at = hafo_dynamics::SE3::from_translation(self.hand_offset[side]);
                frame_state(
                    &self.sd,
                    lay.hand_body[side],
                    &lay.hand_placement[side].compose(&at),
                )
            });
            let scenario_forces = self.scenario.hand_forces_at(self.time);
            let mut hand_wrench: [Wrench; 2] = std::array::from_fn(|side| {
                Wrench::force_at(Vector3::from(scenario_forces[side]), states[side].position)
            });
            if f.hand_loads_enabled {
                let mut jac = [[0.0; 21]; 2];
                for side in 0..2 {
                    let p = states[side].position;
                    for (j, &k) in lay.arm_dofs[side].iter().enumerate() {
                        let col = self.sd.data.joint_jacobians.column(k);
                        let lin = Vector3::new(col[0], col[1], col[2]);
                        let ang = Vector3::new(col[3], col[4], col[5]);
                        let vp = lin + ang.cross(&p);
                        for r in 0..3 {
                            jac[side][r * 7 + j] = vp[r];
                        }
                    }
                }
                let inputs = [
                    HandInput {
                        body: states[0],
                        arm: Some(ArmLimits::row_major(&jac[0], &lay.arm_effort[0])),
                    },
                    HandInput {
                        body: states[1],
                        arm: Some(ArmLimits::row_major(&jac[1], &lay.arm_effort[1])),
                    },
                ];
                let walk = if self.stand {
                    None
                } else {
                    Some(imu.orientation * Vector3::new(self.command[0], self.command[1], 0.0))
                };
                let wr = self.hands.step(dt, self.level, walk, &inputs)?;
                for side in 0..2 {
                    hand_wrench[side] = hand_wrench[side].plus(&wr[side]);
                }
            }
            for side in 0..2 {
                let w = &hand_wrench[side];
                self.hand_forces[side] = w.force;
                if w.force.norm() > 0.0 || w.torque.norm() > 0.0 {
                    let _ = self.sd.set_external_wrench(
                        lay.hand_body[side],
                        w.force,
                        w.torque,
                        w.point,
                    );
                }
            }
        }
        // Velocity pushes change the base twist (world Δ rotated into the base frame).
        if f.push_enabled {
            if let Some(dv) = self.push.step(dt, self.level, &pelvis)? {
                let dl = imu.orientation.inverse_transform_vector(&dv.linear);
                let da = imu.orientation.inverse_transform_vector(&dv.angular);
                for k in 0..3 {
                    self.sd.v[k] += dl[k];
                    self.sd.v[3 + k] += da[k];
                }
            }
        }
        Ok(())
    }

    /// One policy step: targets from the actions, forces, `decimation` physics steps, termination and rewards.
    /// Failures are recorded in `failure`/`failed`, never returned.
    pub fn policy_step(&mut self, ctx: &Context, actions: &[f32]) {
        let (cfg, lay) = (ctx.cfg, ctx.layout);
        let dt = cfg.policy_dt();
        self.failed = false;
        self.failure = None;
        // Clip the actions (a non-finite action becomes 0 and is counted); a delayed environment acts on the
        // previous ones.
        self.last_actions = self.actions;
        for (a, &x) in self.actions.iter_mut().zip(actions) {
            let x = f64::from(x);
            *a = if x.is_finite() {
                x.clamp(-cfg.action_clip, cfg.action_clip)
            } else {
                self.non_finite_episode += 1;
                self.non_finite_total += 1;
                0.0
            };
        }
        let applied = if self.delay {
            self.last_actions
        } else {
            self.actions
        };
        // PD targets: lower = default + s·a; upper = ref_α + clamp(s·a, ±Δ).
        let delta = cfg.upper_residual_limit;
        self.applied_reference = self.ref_alpha;
        for i in 0..NUM_JOINTS {
            let off = cfg.action_scale * applied[i];
            self.targets[i] = if i < NUM_LOWER {
                lay.default[i] + off
            } else {
                self.ref_alpha[i - NUM_LOWER] + off.clamp(-delta, delta)
            };
            self.sd.pd.q_target[lay.actuator[i]] = self.targets[i];
        }
        // Forces (kinematics are current from the last observation).
        if let Err(e) = self.apply_forces(ctx, dt) {
            self.fail(format!("env {}: force model: {e}", self.index));
            return;
        }
        // Physics.
        for _ in 0..cfg.decimation {
            if let Err(e) = step(&self.sm, &mut self.sd) {
                self.fail(e.to_string());
                return;
            }
        }
        self.time += dt;
        self.episode_steps += 1;
        self.steps_this_episode += 1;
        readout::refresh(&self.sm, &mut self.sd);
        // Terminations and the time-out.
        let imu = readout::imu(&self.sm, &self.sd);
        let g = imu.projected_gravity;
        let t = &cfg.termination;
        let fell = g.x.abs() > t.max_gravity_xy
            || g.y.abs() > t.max_gravity_xy
            || self.sd.q[2] < t.min_base_height;
        self.time_out = self.episode_steps >= cfg.max_episode_steps();
        self.done = fell || self.time_out;
        let terminated = fell && !self.time_out;
        // Rewards.
        match self.rewards(ctx, &imu, terminated) {
            Ok(r) => {
                self.last_reward = r;
                self.episode_reward.0 += r.0;
                self.episode_reward.1 += r.1;
            }
            Err(e) => {
                self.fail(format!("env {}: rewards: {e}", self.index));
                return;
            }
        }
        // Commands are resampled on schedule.
        let every = ((cfg.commands.resample_s / dt).round() as u64).max(1);
        if !self.done && self.steps_this_episode.is_multiple_of(every) {
            self.sample_command(ctx);
        }
    }

    /// Ends the episode as a failure with zero reward.
    fn fail(&mut self, msg: String) {
        self.failure = Some(msg);
        self.failed = true;
        self.done = true;
        self.time_out = false;
        self.last_reward = (0.0, 0.0);
    }

    /// Fills the reward snapshot and evaluates both agents' rewards.
    fn rewards(
        &mut self,
        ctx: &Context,
        imu: &readout::Imu,
        terminated: bool,
    ) -> Result<(f64, f64), hafo_rewards::RewardError> {
        let (cfg, lay) = (ctx.cfg, ctx.layout);
        let dt = cfg.policy_dt();
        let sd = &self.sd;
        let s = &mut self.snap;
        let down = Vector3::new(0.0, 0.0, -1.0);
        let arr = |v: Vector3<f64>| [v.x, v.y, v.z];
        s.projected_gravity = arr(imu.projected_gravity);
        let torso = readout::body_pose(sd, lay.torso);
        s.torso_projected_gravity = arr(torso.rotation.transpose() * down);
        s.base_height = sd.q[2];
        s.base_lin_vel = arr(imu.linear_velocity);
        s.base_ang_vel = arr(imu.angular_velocity);
        s.lin_vel_command = [self.command[0], self.command[1]];
        s.yaw_rate_command = self.command[2];
        for i in 0..NUM_JOINTS {
            let (iq, iv) = (lay.idx_q[i], lay.idx_v[i]);
            s.dof_pos[i] = sd.q[iq];
            s.dof_vel[i] = sd.v[iv];
            s.dof_acc[i] = (sd.v[iv] - self.prev_dof_vel[i]) / dt;
            s.torques[i] = sd.tau_actuator[iv];
            self.prev_dof_vel[i] = sd.v[iv];
        }
        s.upper_dof_targets.copy_from_slice(&self.applied_reference);
        s.lower_actions.copy_from_slice(&self.actions[..NUM_LOWER]);
        s.last_lower_actions
            .copy_from_slice(&self.last_actions[..NUM_LOWER]);
        s.upper_actions.copy_from_slice(&self.actions[NUM_LOWER..]);
        s.last_upper_actions
            .copy_from_slice(&self.last_actions[NUM_LOWER..]);
        // Feet: orientation, velocity, contact force, points.
        let mut forces = [[0.0; 3]; 2];
        for (side, &foot) in lay.feet.iter().enumerate() {
            let pose = readout::body_pose(sd, foot);
            s.feet_projected_gravity[side] = arr(pose.rotation.transpose() * down);
            s.feet_velocities[side] = arr(readout::body_twist(sd, foot).0);
            forces[side] = arr(readout::contact_force(sd, &[foot]));
            let pts = if side == 0 {
                &mut s.left_foot_points
            } else {
                &mut s.right_foot_points
            };
            for (p, local) in pts.iter_mut().zip(FOOT_POINTS) {
                *p = arr(pose.rotation * Vector3::from(local) + pose.translation);
            }
        }
        s.feet_contact_forces.copy_from_slice(&forces);
        self.air.update(&forces, dt)?;
        s.feet_air_time.copy_from_slice(self.air.air_time());
        s.feet_first_contact
            .copy_from_slice(self.air.first_contact());
        s.spring_force_norm = self.spring_force.norm();
        s.terminated = terminated;
        let out = &mut self.reward_out;
        ctx.rewards
            .evaluate_scaled_into(&s.as_inputs(), Some(ctx.term_factors), out)?;
        for (sum, v) in self.term_sums.0.iter_mut().zip(out.scaled.0) {
            *sum += v;
        }
        Ok((out.lower, out.upper))
    }

    /// Recomputes kinematics, the upper reference at the current time and both observation vectors.
    pub fn observe(&mut self, ctx: &Context) {
        let (cfg, lay) = (ctx.cfg, ctx.layout);
        readout::refresh(&self.sm, &mut self.sd);
        // ref_α = q₀ + α (q_ref − q₀) with q₀ the measured arm; a held default pose is the target itself.
        let mut ref_q = [0.0; NUM_UPPER];
        self.reference_at(ctx, self.time, &mut ref_q, None);
        self.ref_raw = ref_q;
        let alpha = if cfg.reference.hold_default_pose {
            1.0
        } else {
            self.alpha(ctx)
        };
        for k in 0..NUM_UPPER {
            let q0 = self.sd.q[lay.idx_q[NUM_LOWER + k]];
            self.ref_alpha[k] = q0 + alpha * (self.ref_raw[k] - q0);
        }
        let imu = readout::imu(&self.sm, &self.sd);
        let sc = &cfg.obs_scales;
        let cmd = self.command_vector();
        let o = &mut self.obs_actor;
        for k in 0..3 {
            o[ix::ANG_VEL + k] = clip_obs(imu.angular_velocity[k] * sc.ang_vel);
            o[ix::GRAVITY + k] = clip_obs(imu.projected_gravity[k]);
        }
        for (k, c) in cmd.iter().enumerate() {
            o[ix::COMMANDS + k] = clip_obs(*c);
        }
        for k in 0..NUM_UPPER {
            o[ix::UPPER_REF + k] = clip_obs(self.ref_alpha[k]);
        }
        for i in 0..NUM_JOINTS {
            o[ix::DOF_POS + i] = clip_obs(self.sd.q[lay.idx_q[i]] - lay.default[i]);
            o[ix::DOF_VEL + i] = clip_obs(self.sd.v[lay.idx_v[i]] * sc.dof_vel);
            o[ix::ACTIONS + i] = clip_obs(self.actions[i]);
        }
        // Critic: the actor terms plus privileged base velocity and forces in the base frame.
        let c = &mut self.obs_critic;
        c[..ACTOR_OBS_DIM].copy_from_slice(o);
        let base = |v: &Vector3<f64>| imu.orientation.inverse_transform_vector(v);
        let blocks = [
            (ix::LIN_VEL, imu.linear_velocity * sc.lin_vel),
            (ix::SPRING_FORCE, base(&self.spring_force) * sc.force),
            (ix::LEFT_HAND_FORCE, base(&self.hand_forces[0]) * sc.force),
            (ix::RIGHT_HAND_FORCE, base(&self.hand_forces[1]) * sc.force),
        ];
        for (at, v) in blocks {
            for k in 0..3 {
                c[at + k] = clip_obs(v[k]);
            }
        }
    }
}
