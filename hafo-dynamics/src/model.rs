//! The immutable kinematic/inertial description of a robot ([`Model`]) and its parts.

use crate::error::ModelError;
use crate::geometry::CollisionGeometry;
use crate::ids::{BodyId, FrameId, JointId};
use crate::joint::{Axis, JointDynamics, JointKind, JointLimits};
use crate::spatial::{Inertia, SE3};
use nalgebra::{DVector, Vector3};

/// The joint type used by the algorithms: the [`JointKind`] with its axis classified.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum JointType {
    /// The world placeholder (index 0).
    Universe,
    /// Revolute or continuous joint about an axis of the joint frame.
    Revolute(Axis),
    /// Prismatic joint along an axis of the joint frame.
    Prismatic(Axis),
    /// Free flyer (nq 7, nv 6).
    FreeFlyer,
}

/// The shape of a placement, so that composing with it skips the work an identity part needs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum PlacementShape {
    /// The identity.
    Identity,
    /// A pure translation.
    Translation,
    /// A rotation and a translation.
    General,
}

impl PlacementShape {
    /// Classifies a placement (exact comparisons: only literal identities are special).
    pub(crate) fn of(p: &SE3) -> Self {
        if p.rotation != nalgebra::Matrix3::identity() {
            PlacementShape::General
        } else if p.translation != Vector3::zeros() {
            PlacementShape::Translation
        } else {
            PlacementShape::Identity
        }
    }
}

/// One joint of a [`Model`] (index 0 is the world placeholder "universe").
#[derive(Clone, Debug, PartialEq)]
pub struct Joint {
    /// Joint name.
    pub name: String,
    /// Parent joint (the joint carrying the parent body). The world placeholder is its own parent.
    pub parent: JointId,
    /// Kind as given to the builder (axis normalised).
    pub kind: JointKind,
    /// Classified type used by the algorithms.
    pub jtype: JointType,
    /// Offset of this joint's coordinates in `q`.
    pub idx_q: usize,
    /// Offset of this joint's coordinates in `v`.
    pub idx_v: usize,
    /// Number of configuration coordinates.
    pub nq: usize,
    /// Number of velocity coordinates.
    pub nv: usize,
    /// Placement of the joint frame in the parent body frame at q = neutral (`parent_from_joint`).
    pub placement: SE3,
    /// Limits.
    pub limits: JointLimits,
    /// Passive dynamics.
    pub dynamics: JointDynamics,
}

/// A body carried by a joint (body `i` is carried by joint `i`; body 0 is the world).
#[derive(Clone, Debug, PartialEq)]
pub struct Body {
    /// Body (link) name.
    pub name: String,
    /// Spatial inertia in the body frame, including the merged fixed links.
    pub inertia: Inertia,
}

/// What a [`Frame`] stands for (Pinocchio's frame types).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameKind {
    /// The frame of a moving joint (coincides with its body frame).
    Joint,
    /// The frame of a fixed joint that was merged away.
    FixedJoint,
    /// The frame of a link (moving or merged).
    Body,
    /// A user operational frame.
    Op,
}

/// A named frame rigidly attached to a moving body (or to the world).
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// Frame name (unique).
    pub name: String,
    /// What it stands for.
    pub kind: FrameKind,
    /// The moving body it is attached to (its parent joint is `body.joint()`).
    pub body: BodyId,
    /// Placement in that body's frame (`body_from_frame`).
    pub placement: SE3,
    /// The frame it was attached to when built (the world frame for top-level frames).
    pub parent_frame: FrameId,
}

/// Where to attach something: to a moving body, or to a frame (e.g. a merged fixed link's body frame).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameOrBody {
    /// A moving body (or the world, `BodyId(0)`).
    Body(BodyId),
    /// A frame.
    Frame(FrameId),
}

impl From<BodyId> for FrameOrBody {
    fn from(b: BodyId) -> Self {
        FrameOrBody::Body(b)
    }
}

impl From<FrameId> for FrameOrBody {
    fn from(f: FrameId) -> Self {
        FrameOrBody::Frame(f)
    }
}

/// An immutable robot model: joints (parents before children), bodies, frames and collision
/// geometry. Built by [`ModelBuilder`](crate::ModelBuilder); `Send + Sync + Clone`.
///
/// The algorithms never change it. Domain randomisation edits a clone through the `set_*` methods.
#[derive(Clone, Debug)]
pub struct Model {
    /// Model name.
    pub name: String,
    /// Dimension of the configuration vector q (do not change).
    pub nq: usize,
    /// Dimension of the velocity vector v (do not change).
    pub nv: usize,
    /// Gravity acceleration in the world frame (m/s²), default (0, 0, -9.81).
    pub gravity: Vector3<f64>,
    /// Collision geometry, each on the moving body it ends on after fixed-joint merging.
    pub collisions: Vec<CollisionGeometry>,
    pub(crate) joints: Vec<Joint>,
    pub(crate) bodies: Vec<Body>,
    pub(crate) frames: Vec<Frame>,
    pub(crate) world_inertia: Inertia,
    pub(crate) total_mass: f64,
    /// Per velocity index: the velocity index of its parent dof in the tree, `usize::MAX` for none.
    pub(crate) dof_parent: Vec<usize>,
    /// Per velocity index: the joint that owns it.
    pub(crate) dof_joint: Vec<usize>,
    /// Per joint: number of velocity coordinates in its subtree (itself included).
    pub(crate) nv_subtree: Vec<usize>,
    /// Per joint: the moving joints from the root to it (itself included), root first.
    pub(crate) supports: Vec<Vec<usize>>,
    /// Per joint: its placement rotation is exactly the identity (the joint rotation then acts alone).
    pub(crate) placement_rotation_free: Vec<bool>,
    /// Per frame: how its placement in its body is shaped (for cheap frame placements).
    pub(crate) frame_shape: Vec<PlacementShape>,
    /// Per dof `k`: the dofs of its support, `k` first then its ancestors up to the root
    /// (`dof_chain[dof_chain_start[k]..dof_chain_start[k + 1]]`).
    pub(crate) dof_chain: Vec<usize>,
    /// Offsets into `dof_chain`, length nv + 1.
    pub(crate) dof_chain_start: Vec<usize>,
    /// Every subtree's dofs are contiguous (`k..k + subtree size`), as in a depth-first joint order.
    pub(crate) contiguous_subtrees: bool,
    /// Per dof `k`: the number of dofs in the subtree of `k` (itself included).
    pub(crate) dof_subtree: Vec<usize>,
    pub(crate) lower_position_limit: DVector<f64>,
    pub(crate) upper_position_limit: DVector<f64>,
    pub(crate) velocity_limit: DVector<f64>,
    pub(crate) effort_limit: DVector<f64>,
    pub(crate) armature: DVector<f64>,
    pub(crate) damping: DVector<f64>,
    pub(crate) friction: DVector<f64>,
}

impl Model {
    /// Number of joints, the world placeholder included (so moving joints are `1..njoints()`).
    #[inline]
    pub fn njoints(&self) -> usize {
        self.joints.len()
    }

    /// Number of frames (the world frame included).
    #[inline]
    pub fn nframes(&self) -> usize {
        self.frames.len()
    }

    /// All joints, index 0 being the world placeholder.
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }

    /// One joint.
    pub fn joint(&self, j: JointId) -> Option<&Joint> {
        self.joints.get(j.0)
    }

    /// All bodies, index 0 being the world.
    pub fn bodies(&self) -> &[Body] {
        &self.bodies
    }

    /// All frames, index 0 being the world frame "universe".
    pub fn frames(&self) -> &[Frame] {
        &self.frames
    }

    /// One frame.
    pub fn frame(&self, f: FrameId) -> Option<&Frame> {
        self.frames.get(f.0)
    }

    /// The inertia merged into the world by fixed links attached to it (not part of any dynamics).
    pub fn world_inertia(&self) -> &Inertia {
        &self.world_inertia
    }

    /// The id of the joint with this name.
    pub fn joint_id(&self, name: &str) -> Option<JointId> {
        self.joints.iter().position(|j| j.name == name).map(JointId)
    }

    /// The id of the frame with this name.
    pub fn frame_id(&self, name: &str) -> Option<FrameId> {
        self.frames.iter().position(|f| f.name == name).map(FrameId)
    }

    /// The id of the moving body with this name (merged links are frames, see [`Model::frame_id`]).
    pub fn body_id(&self, name: &str) -> Option<BodyId> {
        self.bodies.iter().position(|b| b.name == name).map(BodyId)
    }

    /// Names of the moving joints in model order (the world placeholder excluded).
    pub fn joint_names(&self) -> impl Iterator<Item = &str> {
        self.joints[1..].iter().map(|j| j.name.as_str())
    }

    /// Offset of a joint's coordinates in q (0 for an unknown id).
    pub fn idx_q(&self, j: JointId) -> usize {
        self.joints.get(j.0).map_or(0, |j| j.idx_q)
    }

    /// Offset of a joint's coordinates in v (0 for an unknown id).
    pub fn idx_v(&self, j: JointId) -> usize {
        self.joints.get(j.0).map_or(0, |j| j.idx_v)
    }

    /// Parent joint of a joint.
    pub fn parent(&self, j: JointId) -> JointId {
        self.joints[j.0].parent
    }

    /// Indices of the joints from the world to `j` (world excluded, `j` included), root first.
    pub fn support(&self, j: JointId) -> &[usize] {
        self.supports.get(j.0).map_or(&[], |s| s.as_slice())
    }

    /// Number of velocity coordinates in the subtree of joint `j` (itself included).
    pub fn nv_subtree(&self, j: JointId) -> usize {
        self.nv_subtree.get(j.0).copied().unwrap_or(0)
    }

    /// Total mass of the moving bodies (kg); links fixed to the world do not count.
    pub fn total_mass(&self) -> f64 {
        self.total_mass
    }

    /// Inertia of a body, in its frame (merged fixed links included).
    pub fn body_inertia(&self, b: BodyId) -> Option<&Inertia> {
        self.bodies.get(b.0).map(|b| &b.inertia)
    }

    /// Lower position bounds, length nq (±inf when unlimited; quaternion entries ±1).
    pub fn lower_position_limit(&self) -> &DVector<f64> {
        &self.lower_position_limit
    }

    /// Upper position bounds, length nq.
    pub fn upper_position_limit(&self) -> &DVector<f64> {
        &self.upper_position_limit
    }

    /// Velocity limits, length nv.
    pub fn velocity_limit(&self) -> &DVector<f64> {
        &self.velocity_limit
    }

    /// Effort limits, length nv.
    pub fn effort_limit(&self) -> &DVector<f64> {
        &self.effort_limit
    }

    /// Armature per velocity coordinate, length nv (added to the mass-matrix diagonal).
    pub fn armature(&self) -> &DVector<f64> {
        &self.armature
    }

    /// Viscous damping per velocity coordinate, length nv.
    pub fn damping(&self) -> &DVector<f64> {
        &self.damping
    }

    /// Coulomb friction per velocity coordinate, length nv.
    pub fn friction(&self) -> &DVector<f64> {
        &self.friction
    }

    /// Per velocity index: the parent velocity index in the tree (`None` at a root).
    pub fn dof_parent(&self, i: usize) -> Option<usize> {
        self.dof_parent.get(i).copied().filter(|&p| p != usize::MAX)
    }

    /// Per velocity index: the joint that owns it.
    pub fn dof_joint(&self, i: usize) -> Option<JointId> {
        self.dof_joint.get(i).map(|&j| JointId(j))
    }

    /// Replaces the inertia of a moving body (for domain randomisation on a copy).
    pub fn set_body_inertia(&mut self, b: BodyId, inertia: Inertia) -> Result<(), ModelError> {
        if b.0 == 0 || b.0 >= self.bodies.len() {
            return Err(ModelError::UnknownBody(b.0));
        }
        let name = self.bodies[b.0].name.clone();
        crate::builder::check_inertia(&name, &inertia)?;
        crate::builder::check_inertia_pd(&name, &inertia)?;
        self.bodies[b.0].inertia = inertia;
        self.total_mass = self.bodies[1..].iter().map(|b| b.inertia.mass).sum();
        Ok(())
    }

    fn dyn_joint(
        &mut self,
        j: JointId,
        what: &'static str,
        value: f64,
    ) -> Result<&mut Joint, ModelError> {
        if j.0 == 0 || j.0 >= self.joints.len() {
            return Err(ModelError::UnknownJoint(j.0));
        }
        let joint = &mut self.joints[j.0];
        if !value.is_finite() {
            return Err(ModelError::NonFinite {
                name: joint.name.clone(),
                what,
                value,
            });
        }
        if value < 0.0 {
            return Err(ModelError::NegativeDynamics {
                joint: joint.name.clone(),
                what,
                value,
            });
        }
        Ok(joint)
    }

    /// Sets a joint's armature (kg·m² or kg, `>= 0`).
    pub fn set_armature(&mut self, j: JointId, armature: f64) -> Result<(), ModelError> {
        let joint = self.dyn_joint(j, "armature", armature)?;
        joint.dynamics.armature = armature;
        let (iv, nv) = (joint.idx_v, joint.nv);
        self.armature.rows_mut(iv, nv).fill(armature);
        Ok(())
    }

    /// Sets a joint's viscous damping (`>= 0`).
    pub fn set_damping(&mut self, j: JointId, damping: f64) -> Result<(), ModelError> {
        let joint = self.dyn_joint(j, "damping", damping)?;
        joint.dynamics.damping = damping;
        let (iv, nv) = (joint.idx_v, joint.nv);
        self.damping.rows_mut(iv, nv).fill(damping);
        Ok(())
    }

    /// Sets a joint's Coulomb friction (`>= 0`).
    pub fn set_friction(&mut self, j: JointId, friction: f64) -> Result<(), ModelError> {
        let joint = self.dyn_joint(j, "friction", friction)?;
        joint.dynamics.friction = friction;
        let (iv, nv) = (joint.idx_v, joint.nv);
        self.friction.rows_mut(iv, nv).fill(friction);
        Ok(())
    }

    /// Sets a joint's effort limit (`>= 0`, may be infinite).
    pub fn set_effort_limit(&mut self, j: JointId, effort: f64) -> Result<(), ModelError> {
        if j.0 == 0 || j.0 >= self.joints.len() {
            return Err(ModelError::UnknownJoint(j.0));
        }
        let joint = &mut self.joints[j.0];
        if effort.is_nan() || effort < 0.0 {
            return Err(ModelError::InvalidLimits {
                joint: joint.name.clone(),
                what: "effort limit",
                value: effort,
            });
        }
        joint.limits.effort = effort;
        let (iv, nv) = (joint.idx_v, joint.nv);
        self.effort_limit.rows_mut(iv, nv).fill(effort);
        Ok(())
    }

    /// Sets the gravity vector (finite).
    pub fn set_gravity(&mut self, g: Vector3<f64>) -> Result<(), ModelError> {
        if let Some(&value) = g.iter().find(|x| !x.is_finite()) {
            return Err(ModelError::NonFinite {
                name: self.name.clone(),
                what: "gravity",
                value,
            });
        }
        self.gravity = g;
        Ok(())
    }
}
