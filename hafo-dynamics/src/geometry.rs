//! Collision geometry attached to bodies (stored in the model; used by the contact code).

use crate::ids::BodyId;
use crate::spatial::SE3;
use nalgebra::Vector3;

/// A collision shape in its own frame.
#[derive(Clone, Debug, PartialEq)]
pub enum Geometry {
    /// A sphere centred at the origin.
    Sphere {
        /// Radius (m), > 0.
        radius: f64,
    },
    /// A box centred at the origin.
    Box {
        /// Half side lengths (m), each > 0.
        half_extents: Vector3<f64>,
    },
    /// A capsule along the local z axis, centred at the origin.
    Capsule {
        /// Radius (m), > 0.
        radius: f64,
        /// Half length of the segment between the cap centres (m), >= 0.
        half_length: f64,
    },
    /// A cylinder along the local z axis, centred at the origin.
    Cylinder {
        /// Radius (m), > 0.
        radius: f64,
        /// Half height (m), > 0.
        half_length: f64,
    },
    /// A mesh file (not loaded here), scaled per axis.
    Mesh {
        /// File name as written in the robot description.
        filename: String,
        /// Per-axis scale, each finite and non-zero; a negative factor mirrors the mesh along that axis
        /// (URDF files mirror left/right parts this way; hulls are built from the scaled vertices).
        scale: Vector3<f64>,
    },
}

impl Geometry {
    /// Checks the dimensions; returns a description of the first problem.
    pub(crate) fn check(&self) -> Result<(), String> {
        let pos = |what: &str, x: f64| {
            if x.is_finite() && x > 0.0 {
                Ok(())
            } else {
                Err(format!("{what} must be finite and > 0, got {x}"))
            }
        };
        match self {
            Geometry::Sphere { radius } => pos("radius", *radius),
            Geometry::Box { half_extents } => {
                half_extents.iter().try_for_each(|&h| pos("half extent", h))
            }
            Geometry::Capsule {
                radius,
                half_length,
            } => {
                pos("radius", *radius)?;
                if half_length.is_finite() && *half_length >= 0.0 {
                    Ok(())
                } else {
                    Err(format!(
                        "half_length must be finite and >= 0, got {half_length}"
                    ))
                }
            }
            Geometry::Cylinder {
                radius,
                half_length,
            } => {
                pos("radius", *radius)?;
                pos("half_length", *half_length)
            }
            Geometry::Mesh { scale, .. } => scale.iter().try_for_each(|&s| {
                if s.is_finite() && s != 0.0 {
                    Ok(())
                } else {
                    Err(format!("scale must be finite and non-zero, got {s}"))
                }
            }),
        }
    }
}

/// A named collision shape fixed on a moving body (or on the world, `body == BodyId(0)`).
#[derive(Clone, Debug, PartialEq)]
pub struct CollisionGeometry {
    /// Name (unique among collision geometries).
    pub name: String,
    /// The moving body it ends on after fixed-joint merging.
    pub body: BodyId,
    /// Placement of the shape in the body frame.
    pub body_from_geom: SE3,
    /// The shape.
    pub geometry: Geometry,
}
