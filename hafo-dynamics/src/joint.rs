//! Joint kinds, limits and passive dynamics.

use nalgebra::Vector3;

/// The kind of a moving joint. Fixed joints are not joints of the built model: they are merged at build
/// time ([`ModelBuilder::add_fixed_link`](crate::ModelBuilder::add_fixed_link)).
#[derive(Clone, Debug, PartialEq)]
pub enum JointKind {
    /// Rotation about `axis` (joint frame, normalised by the builder); nq = nv = 1, bounded by the limits.
    Revolute {
        /// Rotation axis in the joint frame.
        axis: Vector3<f64>,
    },
    /// Unbounded rotation about `axis`; nq = nv = 1 (an angle, NOT Pinocchio's (cos, sin) pair).
    Continuous {
        /// Rotation axis in the joint frame.
        axis: Vector3<f64>,
    },
    /// Translation along `axis` (joint frame); nq = nv = 1.
    Prismatic {
        /// Translation axis in the joint frame.
        axis: Vector3<f64>,
    },
    /// Six-DoF floating base: q = [x y z, qx qy qz qw] (nq 7), v = [linear; angular] body twist (nv 6).
    FreeFlyer,
}

impl JointKind {
    /// Number of configuration coordinates.
    pub fn nq(&self) -> usize {
        match self {
            JointKind::FreeFlyer => 7,
            _ => 1,
        }
    }

    /// Number of velocity coordinates.
    pub fn nv(&self) -> usize {
        match self {
            JointKind::FreeFlyer => 6,
            _ => 1,
        }
    }

    /// A short name of the kind, for messages.
    pub fn name(&self) -> &'static str {
        match self {
            JointKind::Revolute { .. } => "revolute",
            JointKind::Continuous { .. } => "continuous",
            JointKind::Prismatic { .. } => "prismatic",
            JointKind::FreeFlyer => "free_flyer",
        }
    }
}

/// A unit axis, specialised when it is a coordinate axis (most URDF axes are) so that the algorithms
/// skip the multiplications by zero.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Axis {
    /// +x.
    X,
    /// +y.
    Y,
    /// +z.
    Z,
    /// Any other unit vector.
    General(Vector3<f64>),
}

impl Axis {
    /// Classifies a non-zero axis (normalised first). Returns `None` for a zero or non-finite axis.
    pub fn from_vector(v: &Vector3<f64>) -> Option<Axis> {
        let n = v.norm();
        if !n.is_finite() || n < 1e-12 {
            return None;
        }
        let u = v / n;
        Some(if u == Vector3::x() {
            Axis::X
        } else if u == Vector3::y() {
            Axis::Y
        } else if u == Vector3::z() {
            Axis::Z
        } else {
            Axis::General(u)
        })
    }

    /// The unit vector.
    #[inline]
    pub fn vector(&self) -> Vector3<f64> {
        match self {
            Axis::X => Vector3::x(),
            Axis::Y => Vector3::y(),
            Axis::Z => Vector3::z(),
            Axis::General(u) => *u,
        }
    }

    /// `axis · w`.
    #[inline]
    pub fn dot(&self, w: &Vector3<f64>) -> f64 {
        match self {
            Axis::X => w.x,
            Axis::Y => w.y,
            Axis::Z => w.z,
            Axis::General(u) => u.dot(w),
        }
    }
}

/// Position, velocity and effort limits of a joint. Infinite values mean "unlimited".
///
/// For a free flyer, `lower`/`upper` bound each translation coordinate and `velocity`/`effort` each of
/// the six velocity coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointLimits {
    /// Lower position bound (rad or m).
    pub lower: f64,
    /// Upper position bound (rad or m).
    pub upper: f64,
    /// Maximum absolute velocity (rad/s or m/s).
    pub velocity: f64,
    /// Maximum absolute effort (N·m or N).
    pub effort: f64,
}

impl JointLimits {
    /// Limits from their four values.
    pub fn new(lower: f64, upper: f64, velocity: f64, effort: f64) -> Self {
        Self {
            lower,
            upper,
            velocity,
            effort,
        }
    }

    /// No limit at all.
    pub fn unlimited() -> Self {
        Self {
            lower: f64::NEG_INFINITY,
            upper: f64::INFINITY,
            velocity: f64::INFINITY,
            effort: f64::INFINITY,
        }
    }
}

impl Default for JointLimits {
    fn default() -> Self {
        Self::unlimited()
    }
}

/// Passive joint dynamics (all default to 0).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct JointDynamics {
    /// Viscous damping (N·m·s/rad or N·s/m), `>= 0`. Used by the time stepping, not by RNEA/ABA.
    pub damping: f64,
    /// Coulomb (dry) friction (N·m or N), `>= 0`. Used by the time stepping, not by RNEA/ABA.
    pub friction: f64,
    /// Rotor inertia reflected to the joint (kg·m² or kg), `>= 0`: added to the mass-matrix diagonal by
    /// CRBA and ABA (for a free flyer, to each of its six diagonal entries).
    pub armature: f64,
}

impl JointDynamics {
    /// Passive dynamics from their three values.
    pub fn new(damping: f64, friction: f64, armature: f64) -> Self {
        Self {
            damping,
            friction,
            armature,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axis_classification() {
        assert_eq!(
            Axis::from_vector(&Vector3::new(0.0, 2.0, 0.0)),
            Some(Axis::Y)
        );
        assert_eq!(
            Axis::from_vector(&Vector3::new(0.0, 0.0, 1.0)),
            Some(Axis::Z)
        );
        assert!(matches!(
            Axis::from_vector(&Vector3::new(0.0, -1.0, 0.0)),
            Some(Axis::General(_))
        ));
        assert_eq!(Axis::from_vector(&Vector3::zeros()), None);
        assert_eq!(Axis::from_vector(&Vector3::new(f64::NAN, 0.0, 0.0)), None);
        let w = Vector3::new(0.1, 0.2, 0.3);
        for a in [
            Axis::X,
            Axis::Y,
            Axis::Z,
            Axis::General(Vector3::new(0.6, 0.0, 0.8)),
        ] {
            assert!((a.dot(&w) - a.vector().dot(&w)).abs() < 1e-15);
        }
    }
}
