//! [`RobotSpec`]: a built model plus everything a controller needs to know about the robot (joint groups,
//! standing pose, PD gains, limits, named frames).

use hafo_dynamics::{FrameId, JointId, Model};
use nalgebra::DVector;

use crate::assemble::{Base, LoadOptions};
use crate::description::RobotDescription;
use crate::error::RobotError;

/// Proportional and derivative gains of a joint position controller: `tau = kp (q* - q) + kd (qd* - qd)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PdGains {
    /// Stiffness (N m/rad).
    pub kp: f64,
    /// Damping (N m s/rad).
    pub kd: f64,
}

impl PdGains {
    /// Gains from their two values.
    pub const fn new(kp: f64, kd: f64) -> Self {
        Self { kp, kd }
    }
}

/// Which of a robot's two gain sets to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GainSet {
    /// The gains of the RL training set-up (G1: FALCON's; H1-2: unitree_rl_gym's where published).
    Rl,
    /// The gains of the MuJoCo comparison runs (`docs/contact.md`).
    MujocoComparison,
}

/// One actuated (moving, non-base) joint of a [`RobotSpec`], in model order.
#[derive(Debug, Clone, PartialEq)]
pub struct ActuatedJoint {
    /// Joint name (as in the URDF).
    pub name: String,
    /// Its id in the model.
    pub id: JointId,
    /// Index of its coordinate in q.
    pub idx_q: usize,
    /// Index of its coordinate in v.
    pub idx_v: usize,
    /// Position in the default standing pose (rad).
    pub default_position: f64,
    /// Position limits (rad).
    pub lower: f64,
    /// See `lower`.
    pub upper: f64,
    /// Effort limit from the description (N m). Training set-ups often scale it (FALCON uses 0.8-0.9 of it).
    pub effort_limit: f64,
    /// Velocity limit from the description (rad/s).
    pub velocity_limit: f64,
    /// RL gains.
    pub rl_gains: PdGains,
    /// MuJoCo-comparison gains.
    pub comparison_gains: PdGains,
}

impl ActuatedJoint {
    /// The gains of one set.
    pub fn gains(&self, set: GainSet) -> PdGains {
        match set {
            GainSet::Rl => self.rl_gains,
            GainSet::MujocoComparison => self.comparison_gains,
        }
    }
}

/// A named group of joints (an agent's action space, for instance), in the group's own order.
#[derive(Debug, Clone, PartialEq)]
pub struct JointGroup {
    /// Group name (`lower`, `upper`, `hands`).
    pub name: String,
    /// Joint names in the group's order.
    pub joints: Vec<String>,
}

/// A frame looked up by name.
#[derive(Debug, Clone, PartialEq)]
pub struct NamedFrame {
    /// Frame name (a link or joint name of the description).
    pub name: String,
    /// Its id in the model.
    pub id: FrameId,
}

/// The frames every controller asks for.
#[derive(Debug, Clone, PartialEq)]
pub struct KeyFrames {
    /// The pelvis (root link) frame.
    pub pelvis: NamedFrame,
    /// The torso link frame.
    pub torso: NamedFrame,
    /// The left hand (G1: `left_rubber_hand`; H1-2: `L_hand_base_link`).
    pub left_hand: NamedFrame,
    /// The right hand.
    pub right_hand: NamedFrame,
    /// The left foot (`left_ankle_roll_link`).
    pub left_foot: NamedFrame,
    /// The right foot (`right_ankle_roll_link`).
    pub right_foot: NamedFrame,
}

/// Per-robot facts that are not in the URDF, keyed by joint name (used to assemble a [`RobotSpec`]).
pub(crate) struct JointFacts {
    /// Default standing position (rad).
    pub default_position: f64,
    /// RL gains.
    pub rl: PdGains,
    /// MuJoCo-comparison gains.
    pub comparison: PdGains,
}

/// A robot ready to simulate and control: the model and the facts around it.
#[derive(Debug, Clone)]
pub struct RobotSpec {
    /// The robot's name (`g1_29dof`, `h1_2`).
    pub name: String,
    /// The built model.
    pub model: Model,
    /// The description it was built from.
    pub description: RobotDescription,
    /// Free-flyer or fixed base.
    pub base: Base,
    /// Pelvis height of the default standing configuration (m, free-flyer only).
    pub default_base_height: f64,
    /// Every moving joint except the base, in model order.
    pub joints: Vec<ActuatedJoint>,
    /// Named joint groups.
    pub groups: Vec<JointGroup>,
    /// Named frames.
    pub frames: KeyFrames,
    /// Names (in `model.collisions`) of the contact spheres under the left foot (empty when the feet are meshes).
    pub left_foot_spheres: Vec<String>,
    /// Same for the right foot.
    pub right_foot_spheres: Vec<String>,
}

impl RobotSpec {
    /// Assembles a spec; `facts` gives the per-joint facts, `groups` the joint groups.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn assemble(
        name: &str,
        description: RobotDescription,
        options: &LoadOptions,
        default_base_height: f64,
        facts: impl Fn(&str) -> JointFacts,
        groups: Vec<JointGroup>,
        frame_names: [&str; 6],
        foot_links: [&str; 2],
    ) -> Result<RobotSpec, RobotError> {
        let model = description.build_model(options)?;
        // Actuated joints in model order.
        let mut joints = Vec::new();
        for joint_desc in &description.joints {
            if joint_desc.joint_type == crate::description::JointType::Fixed {
                continue;
            }
            let id = model
                .joint_id(&joint_desc.name)
                .ok_or_else(|| RobotError::UnknownName {
                    what: "joint",
                    name: joint_desc.name.clone(),
                })?;
            let f = facts(&joint_desc.name);
            joints.push(ActuatedJoint {
                name: joint_desc.name.clone(),
                id,
                idx_q: model.idx_q(id),
                idx_v: model.idx_v(id),
                default_position: f.default_position,
                lower: joint_desc.limit.lower,
                upper: joint_desc.limit.upper,
                effort_limit: joint_desc.limit.effort,
                velocity_limit: joint_desc.limit.velocity,
                rl_gains: f.rl,
                comparison_gains: f.comparison,
            });
        }
        joints.sort_by_key(|j| j.idx_v);
        // Groups must name existing joints.
        for g in &groups {
            for j in &g.joints {
                if !joints.iter().any(|a| &a.name == j) {
                    return Err(RobotError::UnknownName {
                        what: "joint",
                        name: j.clone(),
                    });
                }
            }
        }
        let frame = |name: &str| -> Result<NamedFrame, RobotError> {
            let id = model
                .frame_id(name)
                .ok_or_else(|| RobotError::UnknownName {
                    what: "frame",
                    name: name.to_owned(),
                })?;
            Ok(NamedFrame {
                name: name.to_owned(),
                id,
            })
        };
        let frames = KeyFrames {
            pelvis: frame(frame_names[0])?,
            torso: frame(frame_names[1])?,
            left_hand: frame(frame_names[2])?,
            right_hand: frame(frame_names[3])?,
            left_foot: frame(frame_names[4])?,
            right_foot: frame(frame_names[5])?,
        };
        // Foot contact spheres: the sphere collisions of the foot links.
        let spheres = |link: &str| -> Vec<String> {
            description
                .link(link)
                .map(|l| {
                    l.collisions
                        .iter()
                        .enumerate()
                        .filter(|(_, c)| {
                            matches!(c.shape, crate::description::Shape::Sphere { .. })
                        })
                        .map(|(i, _)| crate::assemble::collision_name(link, i))
                        .collect()
                })
                .unwrap_or_default()
        };
        let left_foot_spheres = spheres(foot_links[0]);
        let right_foot_spheres = spheres(foot_links[1]);
        Ok(RobotSpec {
            name: name.to_owned(),
            model,
            description,
            base: options.base,
            default_base_height,
            joints,
            groups,
            frames,
            left_foot_spheres,
            right_foot_spheres,
        })
    }

    /// The group with this name.
    pub fn group(&self, name: &str) -> Result<&JointGroup, RobotError> {
        self.groups
            .iter()
            .find(|g| g.name == name)
            .ok_or_else(|| RobotError::UnknownName {
                what: "joint group",
                name: name.to_owned(),
            })
    }

    /// The actuated joint with this name.
    pub fn joint(&self, name: &str) -> Result<&ActuatedJoint, RobotError> {
        self.joints
            .iter()
            .find(|j| j.name == name)
            .ok_or_else(|| RobotError::UnknownName {
                what: "joint",
                name: name.to_owned(),
            })
    }

    /// The v indices of a group's joints, in the group's order.
    pub fn group_v_indices(&self, name: &str) -> Result<Vec<usize>, RobotError> {
        let group = self.group(name)?;
        group
            .joints
            .iter()
            .map(|j| self.joint(j).map(|a| a.idx_v))
            .collect()
    }

    /// The default standing configuration: free-flyer base at `(0, 0, default_base_height)`, upright
    /// (identity quaternion), joints at their default positions.
    pub fn default_configuration(&self) -> DVector<f64> {
        let mut q = DVector::zeros(self.model.nq);
        if self.base == Base::FreeFlyer {
            q[2] = self.default_base_height;
            q[6] = 1.0;
        }
        for j in &self.joints {
            q[j.idx_q] = j.default_position;
        }
        q
    }

    /// The default joint positions in model order (one per actuated joint).
    pub fn default_joint_positions(&self) -> Vec<f64> {
        self.joints.iter().map(|j| j.default_position).collect()
    }

    /// The gains of one set, per actuated joint in model order.
    pub fn gains(&self, set: GainSet) -> Vec<PdGains> {
        self.joints.iter().map(|j| j.gains(set)).collect()
    }

    /// The effort limits per actuated joint in model order (N m).
    pub fn effort_limits(&self) -> Vec<f64> {
        self.joints.iter().map(|j| j.effort_limit).collect()
    }
}
