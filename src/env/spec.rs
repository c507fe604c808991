//! The [`EnvSpec`] of [`HafoG1Env`](super::HafoG1Env): observation groups with their feature names, the agents
//! ([`Agents`]) with their action slices, and the episode metrics.

use hafo_ppo::{AgentSpec, EnvSpec, ObsGroupSpec};

use super::config::Agents;
use super::robot::{NUM_JOINTS, NUM_LOWER, NUM_UPPER};
use super::{episode_metric_names, ACTOR_OBS_DIM, CRITIC_OBS_DIM};
use crate::error::HafoError;

/// Feature names of the actor group, and with `critic` of the privileged critic group.
fn feature_names(critic: bool) -> Vec<String> {
    let mut v = Vec::new();
    for a in ["x", "y", "z"] {
        v.push(format!("base_ang_vel_{a}"));
    }
    for a in ["x", "y", "z"] {
        v.push(format!("projected_gravity_{a}"));
    }
    for c in ["cmd_vx", "cmd_vy", "cmd_yaw_rate", "cmd_stand"] {
        v.push(c.into());
    }
    for i in 0..NUM_UPPER {
        v.push(format!("upper_ref_{i}"));
    }
    for i in 0..NUM_JOINTS {
        v.push(format!("dof_pos_{i}"));
    }
    for i in 0..NUM_JOINTS {
        v.push(format!("dof_vel_{i}"));
    }
    for i in 0..NUM_JOINTS {
        v.push(format!("last_action_{i}"));
    }
    if critic {
        for g in [
            "base_lin_vel",
            "spring_force",
            "left_hand_force",
            "right_hand_force",
        ] {
            for a in ["x", "y", "z"] {
                v.push(format!("{g}_{a}"));
            }
        }
    }
    v
}

/// The action name of a joint: its name without the `_joint` suffix.
fn action_name(joint: &str) -> String {
    joint.trim_end_matches("_joint").to_string()
}

/// The names of the 29 whole-body actions of the built-in G1 (`left_hip_pitch`, ...), in the environment's joint
/// order: what a [`Agents::LowerOnly`] policy's 15 actions are padded into.
///
/// # Errors
/// A failure building the robot description.
pub fn joint_action_names() -> Result<Vec<String>, HafoError> {
    let robot = hafo_robots::g1_29dof_with(&hafo_robots::LoadOptions::default())?;
    let mut names = Vec::with_capacity(NUM_JOINTS);
    for group in ["lower", "upper"] {
        names.extend(robot.group(group)?.joints.iter().map(|j| action_name(j)));
    }
    Ok(names)
}

/// The spec of `num_envs` environments whose joints are `joint_names` (the robot layout's order) and whose
/// agents are `agents`.
pub(super) fn env_spec(num_envs: usize, joint_names: &[String], agents: Agents) -> EnvSpec {
    let agent = |name: &str, action_start: usize, action_dim: usize| AgentSpec {
        name: name.into(),
        actor_obs: 0,
        critic_obs: 1,
        action_start,
        action_dim,
    };
    let mut agent_specs = vec![agent("lower_body", 0, NUM_LOWER)];
    if agents == Agents::LowerAndUpper {
        agent_specs.push(agent("upper_body", NUM_LOWER, NUM_UPPER));
    }
    let num_actions = agents.num_actions();
    EnvSpec {
        num_envs,
        obs_groups: vec![
            ObsGroupSpec {
                name: "actor".into(),
                dim: ACTOR_OBS_DIM,
                feature_names: feature_names(false),
            },
            ObsGroupSpec {
                name: "critic".into(),
                dim: CRITIC_OBS_DIM,
                feature_names: feature_names(true),
            },
        ],
        agents: agent_specs,
        num_actions,
        action_names: joint_names
            .iter()
            .take(num_actions)
            .map(|j| action_name(j))
            .collect(),
        episode_metrics: episode_metric_names(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lower_only_has_one_agent_over_the_lower_actions() {
        let names = joint_action_names().unwrap();
        assert_eq!(names.len(), NUM_JOINTS);
        let both = env_spec(3, &names, Agents::LowerAndUpper);
        let lower = env_spec(3, &names, Agents::LowerOnly);
        both.validate().unwrap();
        lower.validate().unwrap();
        assert_eq!(both.agents.len(), 2);
        assert_eq!(both.num_actions, NUM_JOINTS);
        assert_eq!(lower.agents.len(), 1);
        assert_eq!(lower.agents[0].name, "lower_body");
        assert_eq!(
            (lower.agents[0].action_start, lower.agents[0].action_dim),
            (0, NUM_LOWER)
        );
        assert_eq!(lower.num_actions, NUM_LOWER);
        assert_eq!(lower.action_names[..], names[..NUM_LOWER]);
        assert_eq!(lower.action_names[12], "waist_yaw");
        // The observations and the metrics do not change.
        assert_eq!(lower.obs_groups, both.obs_groups);
        assert_eq!(lower.episode_metrics, both.episode_metrics);
    }
}
