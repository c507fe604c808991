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

use hafo_ppo::{NetworkConfig, PpoConfig, TrainConfig};
use serde::{Deserialize, Serialize};

use crate::env::HafoEnvConfig;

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
    /// normalisation, α steps of +0.05 / −0.05 per episode, a force level that rises +0.05 after an episode of at
    /// least 450 steps and falls −0.25 after a shorter one, a penalty curriculum that rises above 475 steps with
    /// its horizon scaled to the environment count, the ω_xy penalty among the scaled terms, initial σ 0.5 / 0.6, upper-body entropy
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
            // A CPU run sees ~20x fewer episodes per environment than FALCON's GPU runs, so both levels move in
            // steps of 0.05. A threshold rule `+u` per long episode, `−d` per short one settles where a fraction
            // u / (u + d) of the episodes are short. α rises +0.05 after an episode longer than 210 steps and
            // falls −0.05 after one shorter than 200 (one in two short). The force level rises +0.05 only after
            // an episode of at least 90 % of the limit (450 steps) and falls −0.25 after a shorter one, so it
            // settles where one episode in six is shorter than 450 steps: FALCON's ±0.02 at 210 / 200 (and
            // ±0.05 here before) settled at one in two and held the training episodes at 300-340 steps.
            env.imitation.curriculum.rule = hafo_forces::CurriculumRule::Threshold {
                raise_above: 210.0,
                lower_below: 200.0,
                raise_step: 0.05,
                lower_step: 0.05,
            };
            env.forces.curriculum.rule = hafo_forces::CurriculumRule::Threshold {
                raise_above: 449.5,
                lower_below: 449.5,
                raise_step: 0.05,
                lower_step: 0.25,
            };
            // The penalty scale's running length averages over as many episodes per environment as FALCON's
            // (10 000 of 4096 environments) and moves 3x faster per call.
            let pc = &mut env.penalty_curriculum;
            pc.ema_horizon = (pc.ema_horizon * num_envs as f64 / 4096.0).max(1.0);
            pc.up_rate = 3e-4;
            pc.down_rate = 3e-4;
            // FALCON raises the penalties while the running length is above 210 steps (42 % of the 10 s
            // limit) and lowers them only below 40. On the CPU hour that kept raising them to the full weights
            // while 70-80 % of the episodes ended in a fall (length 450 → 240 in the last 20 minutes). Here
            // they rise only above 475 steps, past where the force rule holds the length, so the forces
            // come first and the penalties once the force level stops rising; they fall back below 300.
            pc.raise_above = 475.0;
            pc.lower_below = 300.0;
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
                    // is an exp of the tracking error, flat at small σ); 0.001 holds it.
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
        // while every episode fell at about 1 s.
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
