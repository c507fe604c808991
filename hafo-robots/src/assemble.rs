//! [`RobotDescription`] → `hafo_dynamics::Model` through `ModelBuilder`, and the options of that step.

use hafo_dynamics::{
    BodyId, FrameOrBody, Geometry, Inertia, JointDynamics, JointKind, JointLimits, Model,
    ModelBuilder, SE3,
};
use nalgebra::{Matrix3, Vector3};

use crate::description::{
    InertialDescription, JointDescription, JointType, Origin, RobotDescription, Shape,
};
use crate::error::{LinkRole, RobotError};

/// How the root link is attached to the world.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Base {
    /// A six-DoF free-flyer joint (Pinocchio's `JointModelFreeFlyer`): nq += 7, nv += 6.
    #[default]
    FreeFlyer,
    /// The root link is welded to the world at the origin; its mass merges into the world.
    Fixed,
}

/// Options of the URDF/description → model step.
#[derive(Debug, Clone, PartialEq)]
pub struct LoadOptions {
    /// Free flyer (default) or fixed base.
    pub base: Base,
    /// Name of the free-flyer joint (default `root_joint`, as Pinocchio names it).
    pub root_joint_name: String,
}

impl Default for LoadOptions {
    fn default() -> Self {
        Self {
            base: Base::FreeFlyer,
            root_joint_name: "root_joint".to_owned(),
        }
    }
}

impl LoadOptions {
    /// Free-flyer root named `root_joint` (the default).
    pub fn free_flyer() -> Self {
        Self::default()
    }

    /// Root link fixed at the world origin.
    pub fn fixed_base() -> Self {
        Self::default().with_base(Base::Fixed)
    }

    /// Sets the base.
    ///
    /// ```
    /// use hafo_robots::{Base, LoadOptions};
    /// let o = LoadOptions::default().with_base(Base::Fixed);
    /// assert_eq!(o.base, Base::Fixed);
    /// ```
    #[must_use]
    pub fn with_base(mut self, base: Base) -> Self {
        self.base = base;
        self
    }

    /// Sets the free-flyer joint's name.
    ///
    /// ```
    /// use hafo_robots::LoadOptions;
    /// let o = LoadOptions::default().with_root_joint_name("base");
    /// assert_eq!(o.root_joint_name, "base");
    /// ```
    #[must_use]
    pub fn with_root_joint_name(mut self, name: impl Into<String>) -> Self {
        self.root_joint_name = name.into();
        self
    }
}

/// The name given to the `index`-th collision shape of `link` (Pinocchio's convention: `<link>_<index>`).
pub fn collision_name(link: &str, index: usize) -> String {
    format!("{link}_{index}")
}

/// An origin as a transform `parent_from_child`.
pub(crate) fn se3(origin: &Origin) -> SE3 {
    SE3::from_rpy_xyz(origin.rpy, origin.xyz)
}

/// A link's spatial inertia in the link frame: centre of mass at the inertial origin, rotational inertia
/// rotated from the inertial frame into the link frame (`R I Rᵀ`).
pub(crate) fn link_inertia(inertial: &InertialDescription) -> Inertia {
    let [ixx, ixy, ixz, iyy, iyz, izz] = inertial.inertia;
    let in_inertial_frame = Matrix3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz);
    let link_from_inertial = se3(&inertial.origin);
    let r = link_from_inertial.rotation;
    Inertia::new(
        inertial.mass,
        link_from_inertial.translation,
        r * in_inertial_frame * r.transpose(),
    )
}

/// Rejects a moving body with mass whose rotational inertia is not positive definite.
fn check_moving_inertia(link: &str, inertia: &Inertia) -> Result<(), RobotError> {
    if inertia.mass <= 0.0 {
        return Ok(());
    }
    let i = inertia.rotational_inertia_at_com;
    let sym = (i + i.transpose()) * 0.5;
    let min_eigenvalue = sym.symmetric_eigenvalues().min();
    if min_eigenvalue > 0.0 {
        Ok(())
    } else {
        Err(RobotError::InertiaNotPositiveDefinite {
            link: link.to_owned(),
            mass: inertia.mass,
            min_eigenvalue,
        })
    }
}

/// A description shape as a model geometry (URDF full sizes → half sizes).
fn geometry(shape: &Shape) -> Geometry {
    match shape {
        Shape::Sphere { radius } => Geometry::Sphere { radius: *radius },
        Shape::Box { size } => Geometry::Box {
            half_extents: Vector3::from(*size) * 0.5,
        },
        Shape::Cylinder { radius, length } => Geometry::Cylinder {
            radius: *radius,
            half_length: 0.5 * length,
        },
        Shape::Capsule { radius, length } => Geometry::Capsule {
            radius: *radius,
            half_length: 0.5 * length,
        },
        Shape::Mesh { filename, scale } => Geometry::Mesh {
            filename: filename.clone(),
            scale: Vector3::from(*scale),
        },
    }
}

/// The error for a joint end that is not placed (cannot happen after `validate`, reported rather than
/// panicking).
fn missing(joint: &JointDescription, role: LinkRole, link: &str) -> RobotError {
    RobotError::MissingLink {
        joint: joint.name.clone(),
        role,
        link: link.to_owned(),
    }
}

impl RobotDescription {
    /// Validates the description and builds the model: links in parent-before-child document order, fixed
    /// links merged into their moving parent with their frames kept, collision shapes named
    /// `<link>_<index>`, the root attached as `options` says.
    pub fn build_model(&self, options: &LoadOptions) -> Result<Model, RobotError> {
        let topology = self.validate()?;
        let mut builder = ModelBuilder::new(self.name.clone());
        // Where each link ended up: a moving body, or the body frame of a merged fixed link.
        let mut places: Vec<Option<FrameOrBody>> = vec![None; self.links.len()];

        // The root link.
        let root = &self.links[topology.root];
        let root_inertia = link_inertia(&root.inertial);
        let root_place = match options.base {
            Base::FreeFlyer => {
                check_moving_inertia(&root.name, &root_inertia)?;
                let body = builder.add_joint(
                    BodyId(0),
                    &options.root_joint_name,
                    JointKind::FreeFlyer,
                    SE3::identity(),
                    JointLimits::unlimited(),
                    JointDynamics::default(),
                    &root.name,
                    root_inertia,
                )?;
                FrameOrBody::Body(body)
            }
            // Pinocchio keeps no joint frame for a fixed root: only the link's body frame.
            Base::Fixed => FrameOrBody::Frame(builder.add_fixed_link(
                FrameOrBody::Body(BodyId(0)),
                "",
                SE3::identity(),
                &root.name,
                root_inertia,
            )?),
        };
        places[topology.root] = Some(root_place);

        // Joints, parents before children.
        let link_index = |name: &str| self.links.iter().position(|l| l.name == name);
        for &j in &topology.joint_order {
            let joint = &self.joints[j];
            let parent_place = link_index(&joint.parent)
                .and_then(|p| places[p])
                .ok_or_else(|| missing(joint, LinkRole::Parent, &joint.parent))?;
            let child = link_index(&joint.child)
                .ok_or_else(|| missing(joint, LinkRole::Child, &joint.child))?;
            let child_link = &self.links[child];
            let inertia = link_inertia(&child_link.inertial);
            let parent_from_child = se3(&joint.origin);
            let place = match joint.joint_type {
                JointType::Fixed => FrameOrBody::Frame(builder.add_fixed_link(
                    parent_place,
                    &joint.name,
                    parent_from_child,
                    &child_link.name,
                    inertia,
                )?),
                moving => {
                    check_moving_inertia(&child_link.name, &inertia)?;
                    let axis = Vector3::from(joint.axis);
                    let norm = axis.norm();
                    if norm == 0.0 || !norm.is_finite() {
                        return Err(RobotError::ZeroAxis {
                            joint: joint.name.clone(),
                            axis: joint.axis,
                        });
                    }
                    let axis = axis / norm;
                    let lim = &joint.limit;
                    let (kind, limits) = match moving {
                        JointType::Revolute => (
                            JointKind::Revolute { axis },
                            JointLimits::new(lim.lower, lim.upper, lim.velocity, lim.effort),
                        ),
                        JointType::Prismatic => (
                            JointKind::Prismatic { axis },
                            JointLimits::new(lim.lower, lim.upper, lim.velocity, lim.effort),
                        ),
                        _ => (
                            JointKind::Continuous { axis },
                            JointLimits::new(
                                f64::NEG_INFINITY,
                                f64::INFINITY,
                                lim.velocity,
                                lim.effort,
                            ),
                        ),
                    };
                    let body = builder.add_joint(
                        parent_place,
                        &joint.name,
                        kind,
                        parent_from_child,
                        limits,
                        JointDynamics::new(joint.damping, joint.friction, 0.0),
                        &child_link.name,
                        inertia,
                    )?;
                    FrameOrBody::Body(body)
                }
            };
            places[child] = Some(place);
        }

        // Collision shapes, link by link in document order.
        for (l, link) in self.links.iter().enumerate() {
            // validate() guarantees a single tree, so every link is placed.
            let handle = places[l].ok_or_else(|| RobotError::SeveralRoots {
                roots: vec![self.links[topology.root].name.clone(), link.name.clone()],
            })?;
            for (i, c) in link.collisions.iter().enumerate() {
                builder.add_collision(
                    &collision_name(&link.name, i),
                    handle,
                    se3(&c.origin),
                    geometry(&c.shape),
                )?;
            }
        }
        Ok(builder.build()?)
    }
}
