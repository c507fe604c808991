//! Typed indices into a [`Model`](crate::Model). Index 0 is the world (Pinocchio's "universe").

/// Index of a joint. `JointId(0)` is the world placeholder; moving joints are numbered from 1 in the
/// order they were added (parents before children).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]
pub struct JointId(pub usize);

/// Index of a moving body. Body `i` is carried by joint `i`; `BodyId(0)` is the world.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]
pub struct BodyId(pub usize);

/// Index of a frame. `FrameId(0)` is the world frame "universe".
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Default)]
pub struct FrameId(pub usize);

impl JointId {
    /// The world placeholder joint.
    pub const WORLD: JointId = JointId(0);
    /// The body carried by this joint.
    #[inline]
    pub fn body(self) -> BodyId {
        BodyId(self.0)
    }
}

impl BodyId {
    /// The world body.
    pub const WORLD: BodyId = BodyId(0);
    /// The joint that carries this body.
    #[inline]
    pub fn joint(self) -> JointId {
        JointId(self.0)
    }
}

impl FrameId {
    /// The world frame.
    pub const WORLD: FrameId = FrameId(0);
}
