//! [`LoadReport`]: what the URDF loader tolerated in a file, and what it did about it.
//!
//! Loading never silently changes a number: every inertia it projects or regularises, every element it skips,
//! every collision shape it drops or mirrors is one [`Tolerated`] entry of the report returned by
//! [`load_urdf_str_with_report`](crate::load_urdf_str_with_report) and its siblings. The rules are listed in
//! `docs/reliability.md` ("What the URDF loader tolerates, and what it refuses").

use std::fmt;

/// One quirk of a robot description that was tolerated, with what was done about it.
#[derive(Debug, Clone, PartialEq)]
pub enum Tolerated {
    /// Elements that are valid URDF but play no part in the model, skipped (one entry per element name and
    /// parent element, with the number of occurrences).
    SkippedElements {
        /// Element name, e.g. `visual`, `transmission`, `gazebo`.
        element: String,
        /// The name of the element they sit in (`robot`, `link`, `joint`, ...).
        parent: String,
        /// How many were skipped.
        count: usize,
        /// Why the model does not need them.
        reason: &'static str,
    },
    /// Elements that are not part of URDF (or carry a namespace, e.g. left-over xacro), skipped.
    UnknownElements {
        /// Element name (with its namespace in braces when it has one).
        element: String,
        /// The name of the element they sit in (`robot`, `link`, `joint`, ...).
        parent: String,
        /// How many were skipped.
        count: usize,
    },
    /// A `<collision>` that cannot be read (no geometry, an unknown geometry, a mesh without `filename`) was
    /// dropped. urdfdom logs the same problem and drops the rest of the link's collisions with it.
    DroppedCollision {
        /// The link.
        link: String,
        /// Index of the `<collision>` among the link's collisions, as written.
        index: usize,
        /// What is wrong with it.
        reason: String,
    },
    /// An `<inertial>` without `<mass>`, without `<inertia>` or with `<inertia>` attributes missing, read as
    /// urdfdom reads it (missing mass: massless link; missing inertia entries: zero rotational inertia).
    IncompleteInertial {
        /// The link.
        link: String,
        /// What is missing, e.g. `<inertia> attribute ixy`.
        missing: String,
        /// What the loader used instead.
        used: &'static str,
    },
    /// A rotational inertia that is not positive semi-definite, by no more than the tolerance, replaced by the
    /// nearest physical one (Frobenius norm, principal axes kept; see
    /// [`InertiaTolerance`](crate::InertiaTolerance)).
    InertiaProjected {
        /// The link.
        link: String,
        /// Principal moments as written (kg m², ascending).
        principal_moments: [f64; 3],
        /// Principal moments after the projection (same axes, same order).
        projected: [f64; 3],
        /// Whether the triangle inequality was enforced too (it is when its violation is within tolerance).
        triangle_enforced: bool,
        /// Frobenius norm of the change (kg m²).
        change: f64,
    },
    /// A positive-definite rotational inertia whose principal moments break the triangle inequality
    /// (`λ_max > λ_1 + λ_2`), kept as written: it is physically impossible but numerically harmless, and
    /// Pinocchio uses it as written.
    TriangleInequalityKept {
        /// The link.
        link: String,
        /// Principal moments (kg m², ascending).
        principal_moments: [f64; 3],
        /// `λ_max - λ_1 - λ_2` (kg m²).
        excess: f64,
    },
    /// A triangle-inequality violation within tolerance, projected because
    /// [`InertiaTolerance::project_triangle`](crate::InertiaTolerance::project_triangle) is set.
    TriangleInequalityProjected {
        /// The link.
        link: String,
        /// Principal moments as written (kg m², ascending).
        principal_moments: [f64; 3],
        /// After the projection.
        projected: [f64; 3],
        /// Frobenius norm of the change (kg m²).
        change: f64,
    },
    /// A moving body (after fixed links are merged into it) of mass at most the near-massless mass and a
    /// singular rotational inertia: its smallest principal moments were raised to those of a solid sphere of
    /// its mass and 1 mm radius, so that the model can be simulated. Pinocchio keeps such a body as written.
    NearMasslessRegularised {
        /// The moving body (the link carried by the joint).
        body: String,
        /// Its mass (kg).
        mass: f64,
        /// Smallest principal moment before (kg m²).
        min_moment: f64,
        /// Smallest principal moment after (kg m²).
        raised_to: f64,
    },
    /// A massive moving body with a singular but non-zero rotational inertia (a thin rod: one principal
    /// moment zero): its smallest principal moment was raised to 1e-9 of its largest.
    SingularInertiaRegularised {
        /// The moving body.
        body: String,
        /// Its mass (kg).
        mass: f64,
        /// Smallest principal moment before (kg m²).
        min_moment: f64,
        /// After (kg m²).
        raised_to: f64,
    },
    /// A collision mesh with a negative scale factor: kept, mirrored along that axis (the scale is stored as
    /// written; a convex hull built from the scaled vertices is the mirror image).
    MirroredMesh {
        /// The link.
        link: String,
        /// Index of the collision shape in the link.
        index: usize,
        /// The scale as written.
        scale: [f64; 3],
    },
    /// A collision mesh with a zero scale factor (flattened to a plane: no volume to collide with) was not
    /// added to the model.
    FlatMeshDropped {
        /// The link.
        link: String,
        /// Index of the collision shape in the link.
        index: usize,
        /// The scale as written.
        scale: [f64; 3],
    },
    /// A joint with `<mimic>`: kept as an independent degree of freedom (Pinocchio's default, `mimic=False`).
    MimicIndependent {
        /// The mimic joint.
        joint: String,
        /// The joint it names.
        mimicked: String,
        /// Whether that joint exists among the moving joints.
        mimicked_exists: bool,
    },
}

impl Tolerated {
    /// A short name of the kind of quirk (`inertia_projected`, `skipped_elements`, ...), for counting.
    pub fn kind(&self) -> &'static str {
        match self {
            Tolerated::SkippedElements { .. } => "skipped_elements",
            Tolerated::UnknownElements { .. } => "unknown_elements",
            Tolerated::DroppedCollision { .. } => "dropped_collision",
            Tolerated::IncompleteInertial { .. } => "incomplete_inertial",
            Tolerated::InertiaProjected { .. } => "inertia_projected",
            Tolerated::TriangleInequalityKept { .. } => "triangle_inequality_kept",
            Tolerated::TriangleInequalityProjected { .. } => "triangle_inequality_projected",
            Tolerated::NearMasslessRegularised { .. } => "near_massless_regularised",
            Tolerated::SingularInertiaRegularised { .. } => "singular_inertia_regularised",
            Tolerated::MirroredMesh { .. } => "mirrored_mesh",
            Tolerated::FlatMeshDropped { .. } => "flat_mesh_dropped",
            Tolerated::MimicIndependent { .. } => "mimic_independent",
        }
    }

    /// Whether the entry makes the model's dynamics differ from what Pinocchio computes on the same file: an
    /// inertia projected or regularised. Skipped elements, dropped or mirrored collision shapes, incomplete
    /// `<inertial>`s (read as urdfdom reads them) and mimic joints (Pinocchio's default) do not.
    pub fn changes_dynamics(&self) -> bool {
        matches!(
            self,
            Tolerated::InertiaProjected { .. }
                | Tolerated::TriangleInequalityProjected { .. }
                | Tolerated::NearMasslessRegularised { .. }
                | Tolerated::SingularInertiaRegularised { .. }
        )
    }
}

/// Prints principal moments compactly.
struct Moments<'a>(&'a [f64; 3]);

impl fmt::Display for Moments<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "[{:.4e}, {:.4e}, {:.4e}]",
            self.0[0], self.0[1], self.0[2]
        )
    }
}

impl fmt::Display for Tolerated {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Tolerated::SkippedElements {
                element,
                parent,
                count,
                reason,
            } => write!(f, "skipped {count} <{element}> in <{parent}>: {reason}"),
            Tolerated::UnknownElements {
                element,
                parent,
                count,
            } => write!(
                f,
                "skipped {count} unknown element(s) <{element}> in <{parent}> (not URDF)"
            ),
            Tolerated::DroppedCollision {
                link,
                index,
                reason,
            } => write!(f, "link `{link}`: collision {index} dropped: {reason}"),
            Tolerated::IncompleteInertial {
                link,
                missing,
                used,
            } => write!(
                f,
                "link `{link}`: <inertial> without {missing}; read as urdfdom does: {used}"
            ),
            Tolerated::InertiaProjected {
                link,
                principal_moments,
                projected,
                triangle_enforced,
                change,
            } => write!(
                f,
                "link `{link}`: rotational inertia not positive semi-definite (principal moments {}), projected to \
                 the nearest {} one {} (change {change:.3e} kg m^2)",
                Moments(principal_moments),
                if *triangle_enforced {
                    "physical (PSD, triangle inequality)"
                } else {
                    "PSD"
                },
                Moments(projected)
            ),
            Tolerated::TriangleInequalityKept {
                link,
                principal_moments,
                excess,
            } => write!(
                f,
                "link `{link}`: principal moments {} break the triangle inequality by {excess:.3e} kg m^2; kept as \
                 written",
                Moments(principal_moments)
            ),
            Tolerated::TriangleInequalityProjected {
                link,
                principal_moments,
                projected,
                change,
            } => write!(
                f,
                "link `{link}`: principal moments {} break the triangle inequality; projected to {} (change \
                 {change:.3e} kg m^2)",
                Moments(principal_moments),
                Moments(projected)
            ),
            Tolerated::NearMasslessRegularised {
                body,
                mass,
                min_moment,
                raised_to,
            } => write!(
                f,
                "body `{body}`: near-massless ({mass:.3e} kg) with a singular rotational inertia (smallest principal \
                 moment {min_moment:.3e}); raised to {raised_to:.3e} kg m^2 (a 1 mm sphere)"
            ),
            Tolerated::SingularInertiaRegularised {
                body,
                mass,
                min_moment,
                raised_to,
            } => write!(
                f,
                "body `{body}` ({mass} kg): singular rotational inertia (smallest principal moment {min_moment:.3e}); \
                 raised to {raised_to:.3e} kg m^2 (1e-9 of the largest)"
            ),
            Tolerated::MirroredMesh { link, index, scale } => write!(
                f,
                "link `{link}`: collision mesh {index} has scale {scale:?}: mirrored"
            ),
            Tolerated::FlatMeshDropped { link, index, scale } => write!(
                f,
                "link `{link}`: collision mesh {index} has scale {scale:?} (flat): not added to the model"
            ),
            Tolerated::MimicIndependent {
                joint,
                mimicked,
                mimicked_exists,
            } => {
                write!(
                    f,
                    "joint `{joint}` mimics `{mimicked}`: kept as an independent degree of freedom"
                )?;
                if !mimicked_exists {
                    write!(f, " (`{mimicked}` is not a moving joint of this robot)")?;
                }
                Ok(())
            }
        }
    }
}

/// Everything the loader tolerated while reading and building one robot, in the order it was met (parsing
/// first, then building). Empty for a clean file.
///
/// ```
/// let urdf = r#"<robot name="r">
///   <link name="base"><inertial><mass value="1"/>
///     <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
///     <visual><geometry><box size="0.1 0.1 0.1"/></geometry>
///       <material name="grey"><texture/></material></visual>
///   </link>
///   <gazebo reference="base"><material>Gazebo/Grey</material></gazebo>
/// </robot>"#;
/// let (model, report) =
///     hafo_robots::load_urdf_str_with_report(urdf, &hafo_robots::LoadOptions::default()).unwrap();
/// assert_eq!(model.nv, 6);
/// assert_eq!(report.len(), 2); // the <visual> and the <gazebo> element, skipped
/// assert!(!report.changes_dynamics());
/// println!("{report}");
/// ```
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LoadReport {
    /// The tolerated quirks.
    pub items: Vec<Tolerated>,
}

impl LoadReport {
    /// An empty report.
    pub fn new() -> Self {
        Self::default()
    }

    /// Whether nothing was tolerated.
    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }

    /// Number of entries.
    pub fn len(&self) -> usize {
        self.items.len()
    }

    /// The entries.
    pub fn iter(&self) -> std::slice::Iter<'_, Tolerated> {
        self.items.iter()
    }

    /// Appends an entry.
    pub fn push(&mut self, item: Tolerated) {
        self.items.push(item);
    }

    /// Appends every entry of `other`.
    pub fn extend(&mut self, other: LoadReport) {
        self.items.extend(other.items);
    }

    /// Whether any entry makes the dynamics differ from Pinocchio's on the same file (see
    /// [`Tolerated::changes_dynamics`]): a comparison with a Pinocchio reference then shows that difference.
    pub fn changes_dynamics(&self) -> bool {
        self.items.iter().any(Tolerated::changes_dynamics)
    }

    /// The entries of one kind (see [`Tolerated::kind`]).
    pub fn of_kind<'a>(&'a self, kind: &'a str) -> impl Iterator<Item = &'a Tolerated> + 'a {
        self.items.iter().filter(move |t| t.kind() == kind)
    }

    /// Counts an element skipped in an element named `parent`, merging it into the entry for the same element
    /// and parent names (skipped and unknown elements are reported once per name and parent name).
    pub(crate) fn count_skipped(
        &mut self,
        element: &str,
        parent: &str,
        reason: Option<&'static str>,
    ) {
        for item in &mut self.items {
            match (item, reason) {
                (
                    Tolerated::SkippedElements {
                        element: e,
                        parent: p,
                        count,
                        ..
                    },
                    Some(_),
                )
                | (
                    Tolerated::UnknownElements {
                        element: e,
                        parent: p,
                        count,
                    },
                    None,
                ) if e == element && p == parent => {
                    *count += 1;
                    return;
                }
                _ => {}
            }
        }
        self.items.push(match reason {
            Some(reason) => Tolerated::SkippedElements {
                element: element.to_owned(),
                parent: parent.to_owned(),
                count: 1,
                reason,
            },
            None => Tolerated::UnknownElements {
                element: element.to_owned(),
                parent: parent.to_owned(),
                count: 1,
            },
        });
    }
}

impl fmt::Display for LoadReport {
    /// One line per entry.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for item in &self.items {
            writeln!(f, "{item}")?;
        }
        Ok(())
    }
}

impl<'a> IntoIterator for &'a LoadReport {
    type Item = &'a Tolerated;
    type IntoIter = std::slice::Iter<'a, Tolerated>;
    fn into_iter(self) -> Self::IntoIter {
        self.items.iter()
    }
}
