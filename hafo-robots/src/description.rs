//! A robot description: the links, joints and collision shapes of a URDF, as plain data.
//!
//! Both the URDF loader and the built-in robots produce a [`RobotDescription`]; one function
//! ([`RobotDescription::build_model`], in `assemble.rs`) turns it into a `hafo_dynamics::Model`. The
//! description keeps the numbers exactly as written (axes not normalised, inertias as given in the
//! inertial frame); [`RobotDescription::validate`] checks it and finds the order to build it in.

use std::collections::HashMap;

use crate::error::{LinkRole, RobotError};

/// A placement as URDF writes it: translation `xyz` (m) and fixed-axis roll-pitch-yaw `rpy` (rad),
/// `R = Rz(yaw) Ry(pitch) Rx(roll)`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Origin {
    /// Translation (m).
    pub xyz: [f64; 3],
    /// Roll, pitch, yaw (rad).
    pub rpy: [f64; 3],
}

/// A link's `<inertial>`: mass, the inertial frame's origin in the link frame, and the rotational inertia
/// about the centre of mass expressed in the inertial frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct InertialDescription {
    /// Placement of the inertial frame in the link frame (its origin is the centre of mass).
    pub origin: Origin,
    /// Mass (kg). Zero for a link without `<inertial>`.
    pub mass: f64,
    /// `[ixx, ixy, ixz, iyy, iyz, izz]` (kg m^2) in the inertial frame.
    pub inertia: [f64; 6],
}

/// A collision shape, with URDF's sizes (full lengths, not half lengths).
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// Sphere of `radius` (m).
    Sphere {
        /// Radius (m).
        radius: f64,
    },
    /// Box with edge lengths `size` (m), centred on its origin.
    Box {
        /// Edge lengths along x, y, z (m).
        size: [f64; 3],
    },
    /// Cylinder along the local z axis, centred on its origin.
    Cylinder {
        /// Radius (m).
        radius: f64,
        /// Full length (m).
        length: f64,
    },
    /// Capsule along the local z axis: a cylinder of `length` capped by two hemispheres of `radius`.
    Capsule {
        /// Radius (m).
        radius: f64,
        /// Length of the cylindrical part between the two hemisphere centres (m).
        length: f64,
    },
    /// A mesh file, by name as written in the URDF, with its scale (1 1 1 when absent).
    Mesh {
        /// File name as written.
        filename: String,
        /// Scale along x, y, z.
        scale: [f64; 3],
    },
}

/// One `<collision>` of a link.
#[derive(Debug, Clone, PartialEq)]
pub struct CollisionDescription {
    /// Placement of the shape in the link frame.
    pub origin: Origin,
    /// The shape.
    pub shape: Shape,
}

/// One `<link>`.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkDescription {
    /// Link name.
    pub name: String,
    /// Mass properties (all zero when the URDF has no `<inertial>`).
    pub inertial: InertialDescription,
    /// Collision shapes in document order.
    pub collisions: Vec<CollisionDescription>,
}

/// The joint types this crate models.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointType {
    /// Rigid attachment: merged into the parent body, frames kept.
    Fixed,
    /// Rotation about `axis` within `[lower, upper]`.
    Revolute,
    /// Unbounded rotation about `axis` (one coordinate, the angle).
    Continuous,
    /// Translation along `axis` within `[lower, upper]`.
    Prismatic,
}

/// A joint's `<limit>`; zero where the URDF leaves an attribute out (URDF 1.0 defaults), infinite where
/// URDF 1.2 means "no limit".
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LimitDescription {
    /// Lower position limit (rad or m).
    pub lower: f64,
    /// Upper position limit (rad or m).
    pub upper: f64,
    /// Effort limit (N m or N).
    pub effort: f64,
    /// Velocity limit (rad/s or m/s).
    pub velocity: f64,
}

/// A joint's `<mimic>` tag. Kept for information only: the model treats mimic joints as independent.
#[derive(Debug, Clone, PartialEq)]
pub struct MimicDescription {
    /// The joint it follows.
    pub joint: String,
    /// `q = multiplier * q_joint + offset`.
    pub multiplier: f64,
    /// See `multiplier`.
    pub offset: f64,
}

/// One `<joint>`.
#[derive(Debug, Clone, PartialEq)]
pub struct JointDescription {
    /// Joint name.
    pub name: String,
    /// Its type.
    pub joint_type: JointType,
    /// Parent link name.
    pub parent: String,
    /// Child link name.
    pub child: String,
    /// Placement of the joint frame (= child link frame) in the parent link frame.
    pub origin: Origin,
    /// Axis in the joint frame, as written (normalised when the model is built). `[1, 0, 0]` for fixed joints.
    pub axis: [f64; 3],
    /// Limits (all zero for fixed joints).
    pub limit: LimitDescription,
    /// `<dynamics damping>` (N m s/rad), 0 when absent.
    pub damping: f64,
    /// `<dynamics friction>` (N m), 0 when absent.
    pub friction: f64,
    /// `<mimic>`, if any (ignored by the model).
    pub mimic: Option<MimicDescription>,
}

/// A whole robot: links and joints in document order.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotDescription {
    /// The `<robot name>`.
    pub name: String,
    /// Links in document order.
    pub links: Vec<LinkDescription>,
    /// Joints in document order.
    pub joints: Vec<JointDescription>,
}

/// The tree structure found by [`RobotDescription::validate`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Topology {
    /// Index (into `links`) of the root link.
    pub root: usize,
    /// Indices (into `joints`) in build order: document order, except that a joint whose parent link is not
    /// placed yet is deferred until it is (every parent before its children).
    pub joint_order: Vec<usize>,
    /// For each link, the index of the joint whose child it is (`None` for the root).
    pub parent_joint: Vec<Option<usize>>,
}

/// Returns an error if `value` is NaN or infinite.
pub(crate) fn check_finite(value: f64, element: impl FnOnce() -> String) -> Result<(), RobotError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(RobotError::NonFinite {
            element: element(),
            value,
        })
    }
}

/// Checks every entry of an array with [`check_finite`], naming the entry's index.
fn check_finite_array(values: &[f64], element: impl Fn() -> String) -> Result<(), RobotError> {
    for (i, &v) in values.iter().enumerate() {
        check_finite(v, || format!("{}[{i}]", element()))?;
    }
    Ok(())
}

/// Checks that a size is finite and strictly positive.
fn check_positive(value: f64, element: impl Fn() -> String) -> Result<(), RobotError> {
    check_finite(value, &element)?;
    if value > 0.0 {
        Ok(())
    } else {
        Err(RobotError::InvalidValue {
            element: element(),
            value,
            reason: "must be positive",
        })
    }
}

impl RobotDescription {
    /// Checks the numbers (finite, masses non-negative, sizes positive, limits ordered, non-zero axes) and the
    /// structure (unique names, existing links, one parent per link, one root, no cycle), and returns the
    /// build order.
    pub fn validate(&self) -> Result<Topology, RobotError> {
        self.validate_numbers()?;
        self.topology()
    }

    /// The numeric checks of [`Self::validate`].
    fn validate_numbers(&self) -> Result<(), RobotError> {
        // Links: mass properties and collision shapes.
        for link in &self.links {
            let n = &link.name;
            let inertial = &link.inertial;
            check_finite(inertial.mass, || format!("link `{n}` inertial mass"))?;
            check_finite_array(&inertial.origin.xyz, || {
                format!("link `{n}` inertial origin xyz")
            })?;
            check_finite_array(&inertial.origin.rpy, || {
                format!("link `{n}` inertial origin rpy")
            })?;
            check_finite_array(&inertial.inertia, || {
                format!("link `{n}` inertia [ixx ixy ixz iyy iyz izz]")
            })?;
            if inertial.mass < 0.0 {
                return Err(RobotError::NegativeMass {
                    link: n.clone(),
                    mass: inertial.mass,
                });
            }
            for (i, c) in link.collisions.iter().enumerate() {
                let what = || format!("link `{n}` collision {i}");
                check_finite_array(&c.origin.xyz, || format!("{} origin xyz", what()))?;
                check_finite_array(&c.origin.rpy, || format!("{} origin rpy", what()))?;
                match &c.shape {
                    Shape::Sphere { radius } => {
                        check_positive(*radius, || format!("{} sphere radius", what()))?
                    }
                    Shape::Box { size } => {
                        for (k, s) in size.iter().enumerate() {
                            check_positive(*s, || format!("{} box size[{k}]", what()))?;
                        }
                    }
                    Shape::Cylinder { radius, length } => {
                        check_positive(*radius, || format!("{} cylinder radius", what()))?;
                        check_positive(*length, || format!("{} cylinder length", what()))?;
                    }
                    Shape::Capsule { radius, length } => {
                        check_positive(*radius, || format!("{} capsule radius", what()))?;
                        check_finite(*length, || format!("{} capsule length", what()))?;
                        if *length < 0.0 {
                            return Err(RobotError::InvalidValue {
                                element: format!("{} capsule length", what()),
                                value: *length,
                                reason: "must not be negative",
                            });
                        }
                    }
                    Shape::Mesh { scale, .. } => {
                        check_finite_array(scale, || format!("{} mesh scale", what()))?
                    }
                }
            }
        }
        // Joints: placement, axis, limits, dynamics.
        for joint in &self.joints {
            let n = &joint.name;
            check_finite_array(&joint.origin.xyz, || format!("joint `{n}` origin xyz"))?;
            check_finite_array(&joint.origin.rpy, || format!("joint `{n}` origin rpy"))?;
            if joint.joint_type == JointType::Fixed {
                continue;
            }
            check_finite_array(&joint.axis, || format!("joint `{n}` axis xyz"))?;
            if joint.axis.iter().all(|a| *a == 0.0) {
                return Err(RobotError::ZeroAxis {
                    joint: n.clone(),
                    axis: joint.axis,
                });
            }
            let lim = &joint.limit;
            for (attr, v) in [("lower", lim.lower), ("upper", lim.upper)] {
                if v.is_nan() {
                    return Err(RobotError::NonFinite {
                        element: format!("joint `{n}` limit {attr}"),
                        value: v,
                    });
                }
            }
            if joint.joint_type != JointType::Continuous && lim.lower > lim.upper {
                return Err(RobotError::InvalidValue {
                    element: format!("joint `{n}` limit lower (upper = {})", lim.upper),
                    value: lim.lower,
                    reason: "the lower limit must not exceed the upper limit",
                });
            }
            for (attr, v) in [
                ("effort", lim.effort),
                ("velocity", lim.velocity),
                ("dynamics damping", joint.damping),
                ("dynamics friction", joint.friction),
            ] {
                if v.is_nan() {
                    return Err(RobotError::NonFinite {
                        element: format!("joint `{n}` {attr}"),
                        value: v,
                    });
                }
                if v < 0.0 {
                    return Err(RobotError::InvalidValue {
                        element: format!("joint `{n}` {attr}"),
                        value: v,
                        reason: "must not be negative",
                    });
                }
            }
            for (attr, v) in [
                ("dynamics damping", joint.damping),
                ("dynamics friction", joint.friction),
            ] {
                check_finite(v, || format!("joint `{n}` {attr}"))?;
            }
        }
        Ok(())
    }

    /// The structural checks of [`Self::validate`], and the build order.
    fn topology(&self) -> Result<Topology, RobotError> {
        if self.links.is_empty() {
            return Err(RobotError::NoLinks {
                robot: self.name.clone(),
            });
        }
        // Unique names.
        let mut link_index: HashMap<&str, usize> = HashMap::with_capacity(self.links.len());
        for (i, link) in self.links.iter().enumerate() {
            if link_index.insert(link.name.as_str(), i).is_some() {
                return Err(RobotError::DuplicateLink {
                    name: link.name.clone(),
                });
            }
        }
        let mut joint_names: HashMap<&str, usize> = HashMap::with_capacity(self.joints.len());
        for (i, joint) in self.joints.iter().enumerate() {
            if joint_names.insert(joint.name.as_str(), i).is_some() {
                return Err(RobotError::DuplicateJoint {
                    name: joint.name.clone(),
                });
            }
        }
        // Resolve link names; every link has at most one parent joint.
        let mut parent_joint: Vec<Option<usize>> = vec![None; self.links.len()];
        let mut ends = Vec::with_capacity(self.joints.len());
        for (j, joint) in self.joints.iter().enumerate() {
            let find = |name: &str, role| {
                link_index
                    .get(name)
                    .copied()
                    .ok_or_else(|| RobotError::MissingLink {
                        joint: joint.name.clone(),
                        role,
                        link: name.to_owned(),
                    })
            };
            let parent = find(&joint.parent, LinkRole::Parent)?;
            let child = find(&joint.child, LinkRole::Child)?;
            if let Some(first) = parent_joint[child] {
                let joints = self
                    .joints
                    .iter()
                    .filter(|o| o.child == joint.child)
                    .map(|o| o.name.clone())
                    .collect();
                debug_assert!(first < j);
                return Err(RobotError::SeveralParents {
                    link: joint.child.clone(),
                    joints,
                });
            }
            parent_joint[child] = Some(j);
            ends.push((parent, child));
        }
        // Exactly one root; none at all means every link sits on a cycle.
        let roots: Vec<usize> = (0..self.links.len())
            .filter(|&l| parent_joint[l].is_none())
            .collect();
        if roots.is_empty() {
            return Err(self.cycle_from(0, &parent_joint, &ends));
        }
        if roots.len() > 1 {
            return Err(RobotError::SeveralRoots {
                roots: roots.iter().map(|&l| self.links[l].name.clone()).collect(),
            });
        }
        let root = roots[0];
        // Document order; a joint whose parent link is not placed yet is deferred, and built right after the
        // joint that places its parent.
        let mut placed = vec![false; self.links.len()];
        placed[root] = true;
        let mut deferred = vec![false; self.joints.len()];
        let mut joint_order = Vec::with_capacity(self.joints.len());
        for j in 0..self.joints.len() {
            if placed[ends[j].0] {
                place_with_deferred(j, &ends, &mut placed, &mut deferred, &mut joint_order);
            } else {
                deferred[j] = true;
            }
        }
        if let Some(j) = deferred.iter().position(|&d| d) {
            // Never placed: the joint hangs off a cycle that does not reach the root.
            return Err(self.cycle_from(ends[j].0, &parent_joint, &ends));
        }
        Ok(Topology {
            root,
            joint_order,
            parent_joint,
        })
    }

    /// Follows parent joints up from `start` until a link repeats, and reports that loop.
    fn cycle_from(
        &self,
        start: usize,
        parent_joint: &[Option<usize>],
        ends: &[(usize, usize)],
    ) -> RobotError {
        let mut seen = vec![usize::MAX; self.links.len()];
        let mut path = Vec::new();
        let mut link = start;
        while seen[link] == usize::MAX {
            seen[link] = path.len();
            path.push(link);
            match parent_joint[link] {
                Some(j) => link = ends[j].0,
                // Unreachable when called on a cycle; report the chain walked so far.
                None => break,
            }
        }
        // `link` is the first repeated link: the loop starts where it was first seen.
        let from = seen[link];
        // The walk went child -> parent; report parent -> child.
        let mut links: Vec<String> = path[from..]
            .iter()
            .rev()
            .map(|&l| self.links[l].name.clone())
            .collect();
        if let Some(first) = links.first().cloned() {
            links.push(first);
        }
        RobotError::Cycle { links }
    }

    /// The link with this name.
    pub fn link(&self, name: &str) -> Option<&LinkDescription> {
        self.links.iter().find(|l| l.name == name)
    }

    /// The joint with this name.
    pub fn joint(&self, name: &str) -> Option<&JointDescription> {
        self.joints.iter().find(|j| j.name == name)
    }

    /// Names of the moving (non-fixed) joints in document order.
    pub fn moving_joint_names(&self) -> impl Iterator<Item = &str> {
        self.joints
            .iter()
            .filter(|j| j.joint_type != JointType::Fixed)
            .map(|j| j.name.as_str())
    }

    /// Sum of all link masses (kg).
    pub fn total_mass(&self) -> f64 {
        self.links.iter().map(|l| l.inertial.mass).sum()
    }
}

/// Appends joint `j` to the build order, then (depth first, in document order) every deferred joint that
/// hangs from the link it placed.
fn place_with_deferred(
    j: usize,
    ends: &[(usize, usize)],
    placed: &mut [bool],
    deferred: &mut [bool],
    order: &mut Vec<usize>,
) {
    order.push(j);
    let child = ends[j].1;
    placed[child] = true;
    for k in 0..ends.len() {
        if deferred[k] && ends[k].0 == child {
            deferred[k] = false;
            place_with_deferred(k, ends, placed, deferred, order);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn link(name: &str) -> LinkDescription {
        LinkDescription {
            name: name.into(),
            inertial: InertialDescription {
                origin: Origin::default(),
                mass: 1.0,
                inertia: [1.0, 0.0, 0.0, 1.0, 0.0, 1.0],
            },
            collisions: vec![],
        }
    }

    fn joint(name: &str, parent: &str, child: &str) -> JointDescription {
        JointDescription {
            name: name.into(),
            joint_type: JointType::Revolute,
            parent: parent.into(),
            child: child.into(),
            origin: Origin::default(),
            axis: [0.0, 0.0, 1.0],
            limit: LimitDescription {
                lower: -1.0,
                upper: 1.0,
                effort: 1.0,
                velocity: 1.0,
            },
            damping: 0.0,
            friction: 0.0,
            mimic: None,
        }
    }

    fn robot(links: &[&str], joints: &[(&str, &str, &str)]) -> RobotDescription {
        RobotDescription {
            name: "t".into(),
            links: links.iter().map(|n| link(n)).collect(),
            joints: joints.iter().map(|(n, p, c)| joint(n, p, c)).collect(),
        }
    }

    #[test]
    fn deferred_joint_is_built_right_after_its_parent() {
        // j3 (c -> d) and j2 (b -> c) come before j1 (a -> b); j4 (a -> e) comes last.
        let r = robot(
            &["a", "b", "c", "d", "e"],
            &[
                ("j3", "c", "d"),
                ("j2", "b", "c"),
                ("j1", "a", "b"),
                ("j4", "a", "e"),
            ],
        );
        let t = r.validate().unwrap();
        assert_eq!(t.root, 0);
        assert_eq!(t.joint_order, vec![2, 1, 0, 3]);
        assert_eq!(
            t.parent_joint,
            vec![None, Some(2), Some(1), Some(0), Some(3)]
        );
    }

    #[test]
    fn document_order_kept_when_already_topological() {
        let r = robot(
            &["a", "b", "c", "d"],
            &[("j1", "a", "b"), ("j2", "a", "c"), ("j3", "b", "d")],
        );
        assert_eq!(r.validate().unwrap().joint_order, vec![0, 1, 2]);
    }

    #[test]
    fn cycle_off_the_tree_is_named() {
        let r = robot(
            &["a", "b", "c", "d"],
            &[("j1", "a", "b"), ("j2", "c", "d"), ("j3", "d", "c")],
        );
        match r.validate() {
            Err(RobotError::Cycle { links }) => {
                assert!(links.contains(&"c".to_string()) && links.contains(&"d".to_string()));
                assert!(!links.contains(&"a".to_string()));
            }
            other => panic!("expected a cycle, got {other:?}"),
        }
    }

    #[test]
    fn cycle_without_root_is_named() {
        let r = robot(&["a", "b"], &[("j1", "a", "b"), ("j2", "b", "a")]);
        let e = r.validate().unwrap_err();
        assert!(matches!(e, RobotError::Cycle { .. }), "{e:?}");
        let msg = e.to_string();
        assert!(msg.contains('a') && msg.contains('b'), "{msg}");
    }

    #[test]
    fn non_finite_and_negative_values_are_named() {
        let mut r = robot(&["a", "b"], &[("j1", "a", "b")]);
        r.joints[0].limit.effort = -3.0;
        let e = r.validate().unwrap_err();
        assert!(e.to_string().contains("`j1` effort"), "{e}");
        r.joints[0].limit.effort = 1.0;
        r.joints[0].damping = f64::INFINITY;
        let e = r.validate().unwrap_err();
        assert!(matches!(e, RobotError::NonFinite { .. }), "{e:?}");
        assert!(e.to_string().contains("damping"), "{e}");
    }
}
