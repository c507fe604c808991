//! [`RobotDescription`] → `hafo_dynamics::Model` through `ModelBuilder`, and the options of that step.

use hafo_dynamics::{
    BodyId, FrameOrBody, Geometry, Inertia, JointDynamics, JointKind, JointLimits, Model,
    ModelBuilder, SE3,
};
use nalgebra::{Matrix3, Vector3};

use crate::description::{
    InertialDescription, JointDescription, JointType, Origin, RobotDescription, Shape, Topology,
};
use crate::error::{LinkRole, RobotError};
use crate::inertia::{check_body, principal, tolerate_link_inertia, BodyCheck, InertiaTolerance};
use crate::report::{LoadReport, Tolerated};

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
    /// How far a link's rotational inertia may be from a physical one and still be projected onto it
    /// (default [`InertiaTolerance::default`]; [`InertiaTolerance::strict`] refuses every violation).
    pub inertia_tolerance: InertiaTolerance,
    /// A moving body (with the fixed links merged into it) of at most this mass (kg) and a singular rotational
    /// inertia is regularised to a 1 mm sphere of its mass instead of being refused (default 1e-3 kg; 0
    /// disables it). Heavier singular bodies are refused when they are point masses.
    pub near_massless_mass: f64,
}

impl Default for LoadOptions {
    fn default() -> Self {
        Self {
            base: Base::FreeFlyer,
            root_joint_name: "root_joint".to_owned(),
            inertia_tolerance: InertiaTolerance::default(),
            near_massless_mass: 1e-3,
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

    /// Sets the inertia tolerance.
    ///
    /// ```
    /// use hafo_robots::{InertiaTolerance, LoadOptions};
    /// let o = LoadOptions::default().with_inertia_tolerance(InertiaTolerance::strict());
    /// assert_eq!(o.inertia_tolerance.absolute, 0.0);
    /// ```
    #[must_use]
    pub fn with_inertia_tolerance(mut self, tolerance: InertiaTolerance) -> Self {
        self.inertia_tolerance = tolerance;
        self
    }

    /// Sets the near-massless mass (kg).
    ///
    /// ```
    /// use hafo_robots::LoadOptions;
    /// let o = LoadOptions::default().with_near_massless_mass(0.0);
    /// assert_eq!(o.near_massless_mass, 0.0);
    /// ```
    #[must_use]
    pub fn with_near_massless_mass(mut self, mass: f64) -> Self {
        self.near_massless_mass = mass;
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

/// Rejects a moving link with mass whose own rotational inertia is indefinite (a negative principal moment
/// beyond rounding, left so by the tolerance). A singular one is decided on the merged body
/// ([`check_body`]).
fn check_moving_inertia(link: &str, inertia: &Inertia) -> Result<(), RobotError> {
    if inertia.mass <= 0.0 {
        return Ok(());
    }
    let (moments, _) = principal(&inertia.rotational_inertia_at_com);
    let scale = moments[0].abs().max(moments[2].abs());
    if moments[0] >= -1e-13 * scale {
        Ok(())
    } else {
        Err(RobotError::InertiaNotPositiveDefinite {
            link: link.to_owned(),
            mass: inertia.mass,
            min_eigenvalue: moments[0],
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

/// Where each link's mass ends up: the link carried by the moving joint (or free-flyer root) it merges into and
/// its placement there (`None` for links welded to the world), in build order.
fn bodies_of_links(
    description: &RobotDescription,
    topology: &Topology,
    base: Base,
) -> Vec<Option<(usize, SE3)>> {
    let mut body_of: Vec<Option<(usize, SE3)>> = vec![None; description.links.len()];
    if base == Base::FreeFlyer {
        body_of[topology.root] = Some((topology.root, SE3::identity()));
    }
    let link_index = |name: &str| description.links.iter().position(|l| l.name == name);
    for &j in &topology.joint_order {
        let joint = &description.joints[j];
        let (Some(parent), Some(child)) = (link_index(&joint.parent), link_index(&joint.child))
        else {
            continue;
        };
        body_of[child] = if joint.joint_type == JointType::Fixed {
            body_of[parent]
                .map(|(b, body_from_parent)| (b, body_from_parent.compose(&se3(&joint.origin))))
        } else {
            Some((child, SE3::identity()))
        };
    }
    body_of
}

impl RobotDescription {
    /// Validates the description and builds the model: links in parent-before-child document order, fixed
    /// links merged into their moving parent with their frames kept, collision shapes named
    /// `<link>_<index>`, the root attached as `options` says. What was tolerated on the way is dropped; use
    /// [`Self::build_model_with_report`] to see it.
    pub fn build_model(&self, options: &LoadOptions) -> Result<Model, RobotError> {
        self.build_model_with_report(options)
            .map(|(model, _)| model)
    }

    /// [`Self::build_model`], and the [`LoadReport`] of what was tolerated: link inertias projected within
    /// `options.inertia_tolerance`, singular moving bodies regularised, mirrored and flat collision meshes.
    ///
    /// Errors come in the order of the model build (parents first): a link's own inertia, then the merged
    /// moving bodies, then hafo-dynamics' final checks.
    pub fn build_model_with_report(
        &self,
        options: &LoadOptions,
    ) -> Result<(Model, LoadReport), RobotError> {
        let topology = self.validate()?;
        let mut report = LoadReport::new();
        // Link inertias in the link frames, projected within tolerance.
        let mut inertias: Vec<Inertia> = self
            .links
            .iter()
            .map(|l| {
                tolerate_link_inertia(
                    &l.name,
                    link_inertia(&l.inertial),
                    &options.inertia_tolerance,
                    &mut report,
                )
            })
            .collect();
        // First pass: every per-link check, in build order.
        let (mut builder, mut shapes) = self.assemble(&topology, &inertias, options)?;
        // The merged moving bodies: singular ones are regularised or refused.
        let body_of = bodies_of_links(self, &topology, options.base);
        let mut merged: Vec<Option<Inertia>> = vec![None; self.links.len()];
        for (l, place) in body_of.iter().enumerate() {
            if let Some((b, _)) = place {
                if *b == l {
                    merged[l] = Some(inertias[l]);
                }
            }
        }
        let merge_order =
            std::iter::once(topology.root).chain(topology.joint_order.iter().filter_map(|&j| {
                self.links
                    .iter()
                    .position(|l| l.name == self.joints[j].child)
            }));
        let order: Vec<usize> = merge_order.collect();
        for &l in &order {
            if let Some((b, body_from_link)) = body_of[l] {
                if b != l {
                    if let Some(m) = merged[b].as_mut() {
                        *m = m.add(&inertias[l].transformed(&body_from_link));
                    }
                }
            }
        }
        let mut raised = false;
        for &b in &order {
            let Some(body) = merged[b] else { continue };
            match check_body(&self.links[b].name, &body, options.near_massless_mass) {
                BodyCheck::Fine => {}
                BodyCheck::Raise { delta, item } => {
                    inertias[b].rotational_inertia_at_com += delta;
                    report.push(item);
                    raised = true;
                }
                BodyCheck::Refuse { min_eigenvalue } => {
                    return Err(RobotError::InertiaNotPositiveDefinite {
                        link: self.links[b].name.clone(),
                        mass: body.mass,
                        min_eigenvalue,
                    })
                }
            }
        }
        // Second pass with the regularised inertias.
        if raised {
            (builder, shapes) = self.assemble(&topology, &inertias, options)?;
        }
        report.extend(shapes);
        Ok((builder.build()?, report))
    }

    /// Adds the root, the joints (parents before children) and the collision shapes to a builder, with the
    /// given link inertias; returns it unbuilt, with the report of the collision meshes.
    fn assemble(
        &self,
        topology: &Topology,
        inertias: &[Inertia],
        options: &LoadOptions,
    ) -> Result<(ModelBuilder, LoadReport), RobotError> {
        let mut builder = ModelBuilder::new(self.name.clone());
        // Where each link ended up: a moving body, or the body frame of a merged fixed link.
        let mut places: Vec<Option<FrameOrBody>> = vec![None; self.links.len()];

        // The root link.
        let root = &self.links[topology.root];
        let root_inertia = inertias[topology.root];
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
            let inertia = inertias[child];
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

        // Collision shapes, link by link in document order. A mesh with a zero scale factor is flat (no
        // volume): not added; a negative factor mirrors it (kept as written).
        let mut report = LoadReport::new();
        for (l, link) in self.links.iter().enumerate() {
            // validate() guarantees a single tree, so every link is placed.
            let handle = places[l].ok_or_else(|| RobotError::SeveralRoots {
                roots: vec![self.links[topology.root].name.clone(), link.name.clone()],
            })?;
            for (i, c) in link.collisions.iter().enumerate() {
                if let Shape::Mesh { scale, .. } = &c.shape {
                    if scale.contains(&0.0) {
                        report.push(Tolerated::FlatMeshDropped {
                            link: link.name.clone(),
                            index: i,
                            scale: *scale,
                        });
                        continue;
                    }
                    if scale.iter().any(|s| *s < 0.0) {
                        report.push(Tolerated::MirroredMesh {
                            link: link.name.clone(),
                            index: i,
                            scale: *scale,
                        });
                    }
                }
                builder.add_collision(
                    &collision_name(&link.name, i),
                    handle,
                    se3(&c.origin),
                    geometry(&c.shape),
                )?;
            }
        }
        Ok((builder, report))
    }
}
