//! Training presets for `train_g1`: the paper's set-up (Table C.3) and the set-up that learns fastest per
//! wall-clock second on a CPU. Each preset is a complete environment + trainer configuration; command-line flags
//! override single fields.
//!
//! ```
//! use hafo::presets::Preset;
//! let paper = Preset::Paper.configs(4096, 1);
//! assert_eq!(paper.train.agents[0].actor_hidden, vec![512, 256, 128]);
//! assert_eq!(paper.train.ppo.learning_rate, 1e-3);
//! let cpu = Preset::Cpu.configs(Preset::Cpu.default_envs(), 1);
//! assert!(cpu.train.agents[0].actor_hidden[0] < 512);
//! ```

use hafo_ppo::{NetworkConfig, PpoConfig, PpoError, Runner, TrainConfig};
use serde::{Deserialize, Serialize};

use crate::env::{HafoEnvConfig, HafoG1Env};

/// Lowers one agent's σ bound once the force curriculum is near its top: exploration stays free while the
/// policy learns to withstand the forces, then the agent trains on with little noise (`train_g1
/// --anneal-std LEVEL,SIGMA`). A function of the curriculum's mean level only (over every environment of
/// every rank), so a resumed run and a data-parallel run make the same choice as an uninterrupted one.
///
/// ```
/// use hafo::presets::StdAnneal;
/// let a = StdAnneal { agent: 0, from_level: 0.95, max_std: 0.3 };
/// assert_eq!(a.bound(0.5, None), None);
/// assert_eq!(a.bound(0.97, None), Some(0.3));
/// assert_eq!(a.bound(0.97, Some(0.2)), Some(0.2));
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct StdAnneal {
    /// The agent (0: lower body).
    pub agent: usize,
    /// Mean force level from which the lower bound holds.
    pub from_level: f64,
    /// σ bound from that level on.
    pub max_std: f32,
}

impl StdAnneal {
    /// The σ bound at curriculum mean level `mean_level`, given the configured one (`base`): the tighter of
    /// the two from `from_level` on, `base` below it.
    #[must_use]
    pub fn bound(&self, mean_level: f64, base: Option<f32>) -> Option<f32> {
        if mean_level >= self.from_level {
            Some(base.map_or(self.max_std, |b| b.min(self.max_std)))
        } else {
            base
        }
    }

    /// Sets the agent's bound in `runner` from its environments' curriculum (a collective in a data-parallel
    /// run: the mean level over every rank).
    ///
    /// # Errors
    /// An agent index out of range, a policy without a σ bound ([`hafo_ppo::ActorCritic::set_max_std`]),
    /// or a failed exchange between ranks.
    pub fn apply(&self, runner: &mut Runner<HafoG1Env>) -> Result<(), PpoError> {
        let local = runner.env.curriculum().mean_level();
        let comm = runner.ppo.communicator().clone();
        let level = if comm.size() == 1 {
            local
        } else {
            let all = hafo_ppo::dist::all_gather_f64(&*comm, &[local])?;
            all.iter().sum::<f64>() / all.len() as f64
        };
        let base = runner
            .train_config
            .agents
            .get(self.agent)
            .ok_or(PpoError::InvalidConfig {
                field: "anneal_std.agent",
                value: self.agent.to_string(),
                reason: "no such agent",
            })?
            .max_std;
        let bound = self.bound(level, base);
        let agent = &mut runner.ppo.agents[self.agent];
        if agent.policy.set_max_std(bound) {
            Ok(())
        } else {
            Err(PpoError::InvalidConfig {
                field: "anneal_std",
                value: format!("agent {}", self.agent),
                reason: "this agent's policy has no σ bound to set",
            })
        }
    }
}

/// A named training set-up.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Preset {
    /// The paper's Table C.3 exactly: MLP [512, 256, 128] for all four networks, 24 steps per environment,
    /// 5 epochs × 4 mini-batches, lr 1e-3 adaptive (desired KL 0.01), clip 0.2, γ 0.99, λ 0.95, value
    /// coefficient 1, entropy 0.01, AdamW weight decay 0.01, gradient clip 1; FALCON's 4096 environments and
    /// initial σ 0.8 / 0.6.
    Paper,
    /// Meant to learn fastest per wall-clock second on a 2-core CPU (docs/reproducing.md lists every deviation
    /// from [`Preset::Paper`] with what was measured): networks [256, 128, 64], 1024 environments, observation
    /// normalisation, force-level and α steps of +0.05 / −0.05 per episode, a penalty-curriculum horizon scaled to
    /// the environment count, the ω_xy penalty among the scaled terms, initial σ 0.5 / 0.6, upper-body entropy
    /// 0.001, contact tolerance 1e-3 and a reset twist of ±0.1.
    Cpu,
}

/// The configurations a preset stands for.
#[derive(Clone, Debug, PartialEq)]
pub struct PresetConfigs {
    /// Environment.
    pub env: HafoEnvConfig,
    /// Trainer (PPO and one network per agent: lower body, upper body).
    pub train: TrainConfig,
    /// A σ bound the trainer applies from a force level on ([`StdAnneal`]), if any.
    pub anneal_std: Option<StdAnneal>,
}

impl Preset {
    /// Parses `paper` or `cpu`.
    ///
    /// # Errors
    /// Any other name, with the accepted ones in the message.
    pub fn parse(name: &str) -> Result<Self, String> {
        match name {
            "paper" => Ok(Self::Paper),
            "cpu" => Ok(Self::Cpu),
            other => Err(format!("unknown preset {other:?} (use paper or cpu)")),
        }
    }

    /// The preset's name.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Self::Paper => "paper",
            Self::Cpu => "cpu",
        }
    }

    /// Number of environments the preset trains with.
    #[must_use]
    pub fn default_envs(self) -> usize {
        match self {
            Self::Paper => 4096,
            Self::Cpu => 1024,
        }
    }

    /// The environment and trainer configurations for `num_envs` environments and `threads` worker threads.
    #[must_use]
    pub fn configs(self, num_envs: usize, threads: usize) -> PresetConfigs {
        let mut env = HafoEnvConfig {
            num_envs,
            threads,
            random_initial_episode_length: true,
            ..HafoEnvConfig::default()
        };
        if self == Self::Cpu {
            // A CPU run sees ~20x fewer episodes per environment than FALCON's GPU runs: the force level and α
            // climb +0.05 per long episode and fall −0.05 per short one, so a level settles where about one
            // episode in two is long (FALCON's force rule, +0.02/−0.02, settles there too, 2.5x slower; its α
            // rule's +0.05/−0.01 at one in six); the penalty scale's running length averages over as many episodes
            // per environment as FALCON's (10 000 of 4096 environments) and moves 3x faster per call.
            let rule = hafo_forces::CurriculumRule::Threshold {
                raise_above: 210.0,
                lower_below: 200.0,
                raise_step: 0.05,
                lower_step: 0.05,
            };
            env.forces.curriculum.rule = rule;
            env.imitation.curriculum.rule = rule;
            let pc = &mut env.penalty_curriculum;
            pc.ema_horizon = (pc.ema_horizon * num_envs as f64 / 4096.0).max(1.0);
            pc.up_rate = 3e-4;
            pc.down_rate = 3e-4;
            // FALCON raises the penalties while the running length is above 210 steps (42 % of the 10 s
            // limit) and lowers them only below 40. On the CPU hour that kept raising them to the full weights
            // while 70-80 % of the episodes ended in a fall (length 450 → 240 in the last 20 minutes); here
            // they rise only above 400 steps and fall back below 300.
            pc.raise_above = 400.0;
            pc.lower_below = 300.0;
            // The paper's ω_xy weight (−1.0) is 20x FALCON's (−0.05); unscaled it was the largest term of the
            // lower body's return while the robot still fell (−12 per second), so it joins the scaled terms.
            pc.terms.push(hafo_rewards::RewardTerm::HorizontalAngVel);
            // Stop the contact sweeps at a force change of 1e-3 of the largest force (0.3 N standing) instead
            // of 1e-4: 86 % of the solves then converge (49 % before) and the env steps 28 % faster.
            env.solver.tol = 1e-3;
            // FALCON resets the root with a twist of U(−0.5, 0.5) in all six components. After an hour on the
            // CPU the policy fell in 56 % of force-free episodes from that reset (0 % from a still one), every
            // one of them within 1.5 s, and these falls held the length-driven curricula near one long episode
            // in two; the horizontal velocity alone (±0.5 m/s) made 47 % fall. The CPU run starts at ±0.1.
            env.reset.root_velocity = 0.1;
        }
        let (hidden, ppo) = match self {
            Self::Paper => (vec![512, 256, 128], PpoConfig::default()),
            Self::Cpu => (
                vec![256, 128, 64],
                PpoConfig {
                    obs_normalization: true,
                    // The upper body's σ grew 0.6 -> 0.9 in 300 iterations with the paper's 0.01 (its return
                    // is an exp of the tracking error, flat at small σ); 0.001 holds it. The lower body keeps
                    // 0.01: its σ rises 0.52 -> 0.73 while the force level climbs, but with 0.001 (σ 0.5 ->
                    // 0.18) the hour ended with more falls under the same forces (docs/reproducing.md,
                    // finding 21).
                    agent_entropy_coefs: vec![0.01, 0.001],
                    ..PpoConfig::default()
                },
            ),
        };
        let net = NetworkConfig {
            actor_hidden: hidden.clone(),
            critic_hidden: hidden,
            ..NetworkConfig::default()
        };
        // FALCON's initial action σ per agent: 0.8 for the lower body, 0.6 for the upper body. On the CPU the
        // lower body starts at 0.5: with 0.8 it spent its first 150 iterations bringing σ down to 0.45
        // while every episode fell at about 1 s. Its σ stays free: held at or below 0.4 it made a policy
        // that fell more under the training forces (docs/reproducing.md, finding 23).
        let lower = NetworkConfig {
            init_std: if self == Self::Cpu { 0.5 } else { 0.8 },
            ..net.clone()
        };
        let upper = NetworkConfig {
            init_std: 0.6,
            ..net
        };
        PresetConfigs {
            env,
            train: TrainConfig {
                ppo,
                agents: vec![lower, upper],
                threads,
                ..TrainConfig::default()
            },
            // None by default: `--anneal-std 0.95,0.25` lifted the training length for a while but let the
            // penalty curriculum rise to the full weights, and the policy then fell more under 30 N hand
            // loads (docs/reproducing.md, finding 24).
            anneal_std: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The paper preset is Table C.3 line by line.
    #[test]
    fn paper_is_table_c3() {
        let c = Preset::Paper.configs(4096, 2);
        let p = &c.train.ppo;
        assert_eq!(p.clip_param, 0.2);
        assert_eq!(p.gamma, 0.99);
        assert_eq!(p.lam, 0.95);
        assert_eq!(p.value_loss_coef, 1.0);
        assert_eq!(p.entropy_coef, 0.01);
        assert_eq!(p.learning_rate, 1e-3);
        assert_eq!(p.adamw.weight_decay, 0.01);
        assert_eq!(p.max_grad_norm, 1.0);
        assert_eq!(p.desired_kl, 0.01);
        assert_eq!(p.num_steps_per_env, 24);
        assert_eq!((p.num_learning_epochs, p.num_mini_batches), (5, 4));
        for a in &c.train.agents {
            assert_eq!(a.actor_hidden, vec![512, 256, 128]);
            assert_eq!(a.critic_hidden, vec![512, 256, 128]);
        }
        assert_eq!(c.env.num_envs, 4096);
        assert_eq!(Preset::parse("paper"), Ok(Preset::Paper));
        assert!(Preset::parse("gpu").is_err());
    }
}
