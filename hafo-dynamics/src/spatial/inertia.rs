//! Rigid-body spatial inertia.

use super::so3::skew;
use super::{Force, Motion, SE3};
use nalgebra::{Matrix3, Matrix6, Vector3};

/// The spatial inertia of a rigid body, expressed in some frame `b`: mass, centre of mass in `b`, and the
/// rotational inertia about the centre of mass in `b`'s axes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inertia {
    /// Mass (kg), `>= 0`.
    pub mass: f64,
    /// Centre of mass in frame `b` (m).
    pub com: Vector3<f64>,
    /// Rotational inertia about the centre of mass, in `b`'s axes (kg·m²), symmetric.
    pub rotational_inertia_at_com: Matrix3<f64>,
}

impl Default for Inertia {
    fn default() -> Self {
        Self::zero()
    }
}

impl Inertia {
    /// An inertia from mass, centre of mass and rotational inertia about the centre of mass.
    #[inline]
    pub fn new(mass: f64, com: Vector3<f64>, rotational_inertia_at_com: Matrix3<f64>) -> Self {
        Self {
            mass,
            com,
            rotational_inertia_at_com,
        }
    }

    /// The inertia of nothing (zero mass).
    #[inline]
    pub fn zero() -> Self {
        Self {
            mass: 0.0,
            com: Vector3::zeros(),
            rotational_inertia_at_com: Matrix3::zeros(),
        }
    }

    /// A point mass at `com`.
    pub fn point_mass(mass: f64, com: Vector3<f64>) -> Self {
        Self {
            mass,
            com,
            rotational_inertia_at_com: Matrix3::zeros(),
        }
    }

    /// A solid box of full side lengths `size`, centred at the frame origin.
    pub fn solid_box(mass: f64, size: Vector3<f64>) -> Self {
        let (x2, y2, z2) = (size.x * size.x, size.y * size.y, size.z * size.z);
        let d = Vector3::new(y2 + z2, x2 + z2, x2 + y2) * (mass / 12.0);
        Self {
            mass,
            com: Vector3::zeros(),
            rotational_inertia_at_com: Matrix3::from_diagonal(&d),
        }
    }

    /// A solid sphere centred at the frame origin.
    pub fn solid_sphere(mass: f64, radius: f64) -> Self {
        let i = 0.4 * mass * radius * radius;
        Self {
            mass,
            com: Vector3::zeros(),
            rotational_inertia_at_com: Matrix3::from_diagonal_element(i),
        }
    }

    /// Expresses in frame `a` an inertia given in frame `b` (`a_from_b` is the transform).
    #[inline]
    pub fn transformed(&self, a_from_b: &SE3) -> Inertia {
        let r = &a_from_b.rotation;
        Inertia {
            mass: self.mass,
            com: r * self.com + a_from_b.translation,
            rotational_inertia_at_com: r * self.rotational_inertia_at_com * r.transpose(),
        }
    }

    /// Expresses in frame `b` an inertia given in frame `a` (inverse of [`Inertia::transformed`]).
    #[inline]
    pub fn transformed_inv(&self, a_from_b: &SE3) -> Inertia {
        let r = &a_from_b.rotation;
        Inertia {
            mass: self.mass,
            com: r.tr_mul(&(self.com - a_from_b.translation)),
            rotational_inertia_at_com: r.transpose() * self.rotational_inertia_at_com * r,
        }
    }

    /// The inertia of the union of two bodies given in the same frame.
    pub fn add(&self, other: &Inertia) -> Inertia {
        let mass = self.mass + other.mass;
        if mass <= 0.0 {
            return Inertia {
                mass: 0.0,
                com: Vector3::zeros(),
                rotational_inertia_at_com: self.rotational_inertia_at_com
                    + other.rotational_inertia_at_com,
            };
        }
        let com = (self.com * self.mass + other.com * other.mass) / mass;
        // Parallel-axis theorem: shift each rotational inertia from its own com to the common com.
        let shift = |m: f64, d: Vector3<f64>| {
            let s = skew(&d);
            -(s * s) * m
        };
        let rotational_inertia_at_com = self.rotational_inertia_at_com
            + other.rotational_inertia_at_com
            + shift(self.mass, self.com - com)
            + shift(other.mass, other.com - com);
        Inertia {
            mass,
            com,
            rotational_inertia_at_com,
        }
    }

    /// The rotational inertia about the frame origin: `I_c + m [c]×ᵀ [c]×`.
    pub fn rotational_inertia_at_origin(&self) -> Matrix3<f64> {
        let s = skew(&self.com);
        self.rotational_inertia_at_com - s * s * self.mass
    }

    /// The momentum `I v` of the body moving with twist `v` (same frame).
    #[inline]
    pub fn mul_motion(&self, v: &Motion) -> Force {
        let linear = (v.linear - self.com.cross(&v.angular)) * self.mass;
        let angular = self.rotational_inertia_at_com * v.angular + self.com.cross(&linear);
        Force { linear, angular }
    }

    /// The kinetic energy `½ vᵀ I v`.
    #[inline]
    pub fn kinetic_energy(&self, v: &Motion) -> f64 {
        0.5 * v.dot(&self.mul_motion(v))
    }

    /// The 6×6 matrix in `[linear; angular]` order:
    /// `[[m I, -m [c]×], [m [c]×, I_c - m [c]×²]]`.
    pub fn matrix(&self) -> Matrix6<f64> {
        let mut out = Matrix6::zeros();
        let s = skew(&self.com) * self.mass;
        out.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&Matrix3::from_diagonal_element(self.mass));
        out.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-s));
        out.fixed_view_mut::<3, 3>(3, 0).copy_from(&s);
        out.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&self.rotational_inertia_at_origin());
        out
    }

    /// True when every entry is finite.
    pub fn is_finite(&self) -> bool {
        self.mass.is_finite()
            && self.com.iter().all(|x| x.is_finite())
            && self.rotational_inertia_at_com.iter().all(|x| x.is_finite())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn body() -> Inertia {
        Inertia::new(
            2.5,
            Vector3::new(0.1, -0.2, 0.05),
            Matrix3::new(0.3, 0.01, -0.02, 0.01, 0.2, 0.03, -0.02, 0.03, 0.25),
        )
    }

    #[test]
    fn mul_motion_matches_matrix() {
        let i = body();
        let v = Motion::new(Vector3::new(0.3, -1.0, 0.2), Vector3::new(0.5, 0.1, -0.8));
        assert!((i.mul_motion(&v).to_vector() - i.matrix() * v.to_vector()).norm() < 1e-14);
    }

    #[test]
    fn transformed_matches_congruence() {
        let i = body();
        let m = SE3::from_rpy_xyz([0.4, 0.2, -1.0], [0.3, 0.1, -0.2]);
        // I_a = X⁻ᵀ I_b X⁻¹ where X is the motion transform a_from_b.
        let xinv = m.inverse().action_matrix();
        let expected = xinv.transpose() * i.matrix() * xinv;
        assert!((i.transformed(&m).matrix() - expected).norm() < 1e-13);
        let back = i.transformed(&m).transformed_inv(&m);
        assert!((back.matrix() - i.matrix()).norm() < 1e-13);
    }

    #[test]
    fn add_is_matrix_sum() {
        let a = body();
        let b = Inertia::solid_box(1.0, Vector3::new(0.1, 0.2, 0.3))
            .transformed(&SE3::from_rpy_xyz([0.1, 0.0, 0.3], [0.5, 0.0, 0.2]));
        assert!((a.add(&b).matrix() - (a.matrix() + b.matrix())).norm() < 1e-13);
        let z = Inertia::zero().add(&Inertia::zero());
        assert_eq!(z.mass, 0.0);
    }
}

/// A spatial inertia stored about the frame origin: mass, first moment `h = m c` and rotational
/// inertia about the origin. Sums of such inertias (composite bodies) are plain sums, which is what
/// CRBA and ABA need in the world frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OriginInertia {
    /// Mass (kg).
    pub mass: f64,
    /// First moment of mass `m c` (kg·m).
    pub first_moment: Vector3<f64>,
    /// Rotational inertia about the frame origin (kg·m²).
    pub rotational: Matrix3<f64>,
}

impl Default for OriginInertia {
    fn default() -> Self {
        Self {
            mass: 0.0,
            first_moment: Vector3::zeros(),
            rotational: Matrix3::zeros(),
        }
    }
}

impl OriginInertia {
    /// Expresses in frame `a` the body inertia `i` given in frame `b`.
    #[inline]
    pub fn from_inertia(i: &Inertia, a_from_b: &SE3) -> Self {
        crate::simd::origin_inertia(i, a_from_b)
    }

    /// The momentum `I v`.
    #[inline]
    pub fn mul_motion(&self, v: &Motion) -> Force {
        Force {
            linear: v.linear * self.mass - self.first_moment.cross(&v.angular),
            angular: self.rotational * v.angular + self.first_moment.cross(&v.linear),
        }
    }

    /// `self += other` (same frame).
    #[inline]
    pub fn add_assign(&mut self, other: &OriginInertia) {
        self.mass += other.mass;
        self.first_moment += other.first_moment;
        self.rotational += other.rotational;
    }

    /// The 6×6 matrix in `[linear; angular]` order.
    #[inline]
    pub fn matrix(&self) -> Matrix6<f64> {
        let mut out = Matrix6::zeros();
        let s = skew(&self.first_moment);
        out.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&Matrix3::from_diagonal_element(self.mass));
        out.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-s));
        out.fixed_view_mut::<3, 3>(3, 0).copy_from(&s);
        out.fixed_view_mut::<3, 3>(3, 3).copy_from(&self.rotational);
        out
    }
}

#[cfg(test)]
mod origin_tests {
    use super::*;

    #[test]
    fn both_origin_inertia_forms_agree() {
        let i = Inertia::new(
            0.7,
            Vector3::new(-0.03, 0.01, 0.2),
            Matrix3::new(0.01, 0.001, 0.0, 0.001, 0.02, -0.002, 0.0, -0.002, 0.015),
        );
        let x = SE3::from_rpy_xyz([-1.1, 0.2, 0.4], [0.6, 0.0, -0.3]);
        let a = crate::simd::origin_inertia_plain(&i, &x);
        let b = OriginInertia::from_inertia(&i, &x);
        assert!((a.matrix() - b.matrix()).amax() < 1e-15);
        assert!((b.matrix() - i.transformed(&x).matrix()).amax() < 1e-14);
    }

    #[test]
    fn origin_inertia_matches_transformed() {
        let i = Inertia::new(
            1.7,
            Vector3::new(0.1, 0.3, -0.2),
            Matrix3::new(0.2, 0.01, 0.0, 0.01, 0.3, -0.02, 0.0, -0.02, 0.1),
        );
        let m = SE3::from_rpy_xyz([0.5, -0.3, 0.8], [1.0, -0.5, 0.25]);
        let o = OriginInertia::from_inertia(&i, &m);
        assert!((o.matrix() - i.transformed(&m).matrix()).norm() < 1e-13);
        let v = Motion::new(Vector3::new(0.1, 0.2, 0.3), Vector3::new(-0.3, 0.5, 0.7));
        assert!((o.mul_motion(&v).to_vector() - o.matrix() * v.to_vector()).norm() < 1e-13);
    }
}
