//! The joints the IK moves ([`JointSet`]): 1-DoF joints of a model with their position and velocity
//! limits, and the copies between a full model configuration and the IK variables.

use crate::error::IkError;
use hafo_dynamics::Model;

/// The joints the IK moves: 1-DoF joints of a model, with their limits.
#[derive(Debug, Clone, PartialEq)]
pub struct JointSet {
    /// Joint names, in IK variable order.
    pub names: Vec<String>,
    /// Index of each joint's coordinate in the model's `q`.
    pub idx_q: Vec<usize>,
    /// Index of each joint's coordinate in the model's `v`.
    pub idx_v: Vec<usize>,
    /// Model joint index of each joint.
    pub joints: Vec<usize>,
    /// Lower position limits (may be `-inf`).
    pub lower: Vec<f64>,
    /// Upper position limits (may be `+inf`).
    pub upper: Vec<f64>,
    /// Velocity limits (`> 0`, may be `+inf`).
    pub velocity: Vec<f64>,
}

impl JointSet {
    /// The joints named `names` of `model` (each 1-DoF: revolute, continuous or prismatic).
    pub fn new<S: AsRef<str>>(model: &Model, names: &[S]) -> Result<Self, IkError> {
        if names.is_empty() {
            return Err(IkError::EmptyJointSet);
        }
        let mut set = JointSet {
            names: Vec::new(),
            idx_q: Vec::new(),
            idx_v: Vec::new(),
            joints: Vec::new(),
            lower: Vec::new(),
            upper: Vec::new(),
            velocity: Vec::new(),
        };
        for name in names {
            let name = name.as_ref();
            let id = model
                .joint_id(name)
                .ok_or_else(|| IkError::UnknownJoint(name.to_string()))?;
            let joint = model
                .joint(id)
                .ok_or_else(|| IkError::UnknownJoint(name.to_string()))?;
            if joint.nq != 1 || joint.nv != 1 {
                return Err(IkError::UnsupportedJoint {
                    name: name.to_string(),
                    nq: joint.nq,
                    nv: joint.nv,
                });
            }
            if set.joints.contains(&id.0) {
                return Err(IkError::DuplicateJoint(name.to_string()));
            }
            let l = &joint.limits;
            if l.lower.is_nan()
                || l.upper.is_nan()
                || l.lower > l.upper
                || l.velocity.is_nan()
                || l.velocity <= 0.0
            {
                return Err(IkError::BadLimits {
                    name: name.to_string(),
                    lower: l.lower,
                    upper: l.upper,
                    velocity: l.velocity,
                });
            }
            set.names.push(name.to_string());
            set.idx_q.push(joint.idx_q);
            set.idx_v.push(joint.idx_v);
            set.joints.push(id.0);
            set.lower.push(l.lower);
            set.upper.push(l.upper);
            set.velocity.push(l.velocity);
        }
        Ok(set)
    }

    /// Number of IK variables.
    pub fn len(&self) -> usize {
        self.names.len()
    }

    /// Always false (a joint set is never empty).
    pub fn is_empty(&self) -> bool {
        self.names.is_empty()
    }

    /// Copies the IK joints' values out of a full model configuration.
    pub fn gather(&self, q: &[f64], out: &mut [f64]) {
        for (o, &i) in out.iter_mut().zip(&self.idx_q) {
            *o = q[i];
        }
    }

    /// Writes the IK joints' values into a full model configuration.
    pub fn scatter(&self, values: &[f64], q: &mut [f64]) {
        for (v, &i) in values.iter().zip(&self.idx_q) {
            q[i] = *v;
        }
    }
}
