//! The one error type of this crate.

use hafo_dynamics::{InputError, ModelError};

/// Which end of a joint a link name was given for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LinkRole {
    /// The `<parent link=".."/>` of a joint.
    Parent,
    /// The `<child link=".."/>` of a joint.
    Child,
}

impl std::fmt::Display for LinkRole {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            LinkRole::Parent => "parent",
            LinkRole::Child => "child",
        })
    }
}

/// Everything that can go wrong while reading a robot description, building its model or comparing it with a
/// reference file. Every variant names the offending element and value.
#[derive(Debug, thiserror::Error)]
pub enum RobotError {
    /// A file could not be read.
    #[error("cannot read `{path}`: {message}")]
    Io {
        /// The path as given.
        path: String,
        /// The operating system's message.
        message: String,
    },
    /// The text is not well-formed XML or not a URDF document urdf-rs understands (this includes a joint `type`
    /// that is not one of URDF's seven names).
    #[error("malformed URDF: {message}")]
    Parse {
        /// urdf-rs's message (it names the element or value it stopped at).
        message: String,
    },
    /// The description has no link at all.
    #[error("the robot `{robot}` has no links")]
    NoLinks {
        /// Robot name.
        robot: String,
    },
    /// Two links share a name.
    #[error("duplicate link name `{name}`")]
    DuplicateLink {
        /// The repeated name.
        name: String,
    },
    /// Two joints share a name.
    #[error("duplicate joint name `{name}`")]
    DuplicateJoint {
        /// The repeated name.
        name: String,
    },
    /// A joint names a parent or child link that does not exist.
    #[error("joint `{joint}` names {role} link `{link}`, which does not exist")]
    MissingLink {
        /// The joint.
        joint: String,
        /// Parent or child.
        role: LinkRole,
        /// The missing link's name.
        link: String,
    },
    /// A link is the child of more than one joint (a closed kinematic loop).
    #[error("link `{link}` is the child of several joints ({}): closed loops are not supported", joints.join(", "))]
    SeveralParents {
        /// The link.
        link: String,
        /// Every joint that names it as child, in document order.
        joints: Vec<String>,
    },
    /// The joints form a cycle (following parents never reaches a root).
    #[error("kinematic cycle through links {}", links.join(" -> "))]
    Cycle {
        /// The links of the cycle, each the parent of the next one.
        links: Vec<String>,
    },
    /// More than one link is nobody's child.
    #[error("several root links ({}): a robot must be a single tree", roots.join(", "))]
    SeveralRoots {
        /// Every root link, in document order.
        roots: Vec<String>,
    },
    /// A URDF joint type this crate does not model (`floating` and `planar`, which Pinocchio supports, and
    /// `spherical`, which urdfdom refuses too).
    #[error("joint `{joint}` has type `{kind}`, which is not supported (supported: revolute, continuous, prismatic, fixed; a free-flyer root is added by LoadOptions: a `floating` joint from the root link can be removed from the file and replaced by LoadOptions::free_flyer())")]
    UnsupportedJointType {
        /// The joint.
        joint: String,
        /// Its URDF type (`floating`, `planar` or `spherical`).
        kind: String,
    },
    /// A number is NaN or infinite where a finite value is needed.
    #[error("{element} is not finite: {value}")]
    NonFinite {
        /// Which element and attribute, e.g. ``joint `knee` origin xyz[2]``.
        element: String,
        /// The value read.
        value: f64,
    },
    /// A link has a negative mass.
    #[error("link `{link}` has negative mass {mass}")]
    NegativeMass {
        /// The link.
        link: String,
        /// The mass read (kg).
        mass: f64,
    },
    /// A moving body with mass has a rotational inertia that is not positive definite: its own link's inertia
    /// has a negative principal moment beyond [`crate::InertiaTolerance`], or the body (with the fixed links
    /// merged into it) is a point mass heavier than [`crate::LoadOptions::near_massless_mass`].
    #[error("link `{link}` (a moving body of mass {mass} kg) has a rotational inertia that is not positive definite (smallest eigenvalue {min_eigenvalue}); see docs/reliability.md for what is tolerated")]
    InertiaNotPositiveDefinite {
        /// The link (the one carried by the moving joint).
        link: String,
        /// Its mass (kg): the link's own, or the merged body's.
        mass: f64,
        /// The smallest eigenvalue of that rotational inertia at the centre of mass (kg m^2).
        min_eigenvalue: f64,
    },
    /// A moving joint's axis has zero length.
    #[error("joint `{joint}` has a zero axis {axis:?}")]
    ZeroAxis {
        /// The joint.
        joint: String,
        /// The axis read.
        axis: [f64; 3],
    },
    /// A value is finite but out of its allowed range (negative radius, lower limit above the upper one, ...).
    #[error("{element} = {value} is invalid: {reason}")]
    InvalidValue {
        /// Which element and attribute.
        element: String,
        /// The value read.
        value: f64,
        /// What is expected.
        reason: &'static str,
    },
    /// A name asked for (joint, frame, group) is not in the model.
    #[error("no {what} named `{name}`")]
    UnknownName {
        /// What kind of thing: "joint", "frame", "joint group".
        what: &'static str,
        /// The name asked for.
        name: String,
    },
    /// A reference file is unreadable, malformed or does not fit the model.
    #[error("reference file: {message}")]
    Reference {
        /// What is wrong, naming the field or joint.
        message: String,
    },
    /// A simulation set-up cannot be written as MuJoCo MJCF ([`crate::mjcf::to_mjcf`]).
    #[error("MJCF export: {what}: {reason}")]
    Mjcf {
        /// The element, e.g. ``shape `left_ankle_roll_link_0` `` or `option timestep`.
        what: String,
        /// Why it cannot be written.
        reason: String,
    },
    /// hafo-dynamics rejected the model or a computation.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// hafo-dynamics rejected an algorithm input (while comparing with a reference file).
    #[error(transparent)]
    Input(#[from] InputError),
}
