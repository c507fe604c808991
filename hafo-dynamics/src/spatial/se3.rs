//! Rigid transforms SE(3).

use super::so3::{exp3, log3, skew};
use super::{Force, Motion};
use nalgebra::{Isometry3, Matrix3, Matrix6, Rotation3, Translation3, UnitQuaternion, Vector3};
use std::ops::Mul;

/// A rigid transform `a_from_b`: `p_a = rotation · p_b + translation`.
///
/// `rotation` maps `b` axes to `a` axes and `translation` is the position of `b`'s origin in `a`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SE3 {
    /// Rotation matrix `R_a_from_b` (orthonormal, determinant 1).
    pub rotation: Matrix3<f64>,
    /// Position of frame `b`'s origin expressed in frame `a` (m).
    pub translation: Vector3<f64>,
}

impl Default for SE3 {
    fn default() -> Self {
        Self::identity()
    }
}

impl SE3 {
    /// The identity transform.
    #[inline]
    pub fn identity() -> Self {
        Self {
            rotation: Matrix3::identity(),
            translation: Vector3::zeros(),
        }
    }

    /// A transform from a rotation matrix and a translation (the rotation is not checked).
    #[inline]
    pub fn new(rotation: Matrix3<f64>, translation: Vector3<f64>) -> Self {
        Self {
            rotation,
            translation,
        }
    }

    /// A pure translation.
    #[inline]
    pub fn from_translation(translation: Vector3<f64>) -> Self {
        Self {
            rotation: Matrix3::identity(),
            translation,
        }
    }

    /// A pure rotation.
    #[inline]
    pub fn from_rotation(rotation: Matrix3<f64>) -> Self {
        Self {
            rotation,
            translation: Vector3::zeros(),
        }
    }

    /// From a unit quaternion and a translation.
    pub fn from_quaternion(q: &UnitQuaternion<f64>, translation: Vector3<f64>) -> Self {
        Self {
            rotation: *q.to_rotation_matrix().matrix(),
            translation,
        }
    }

    /// A URDF `<origin rpy xyz>`: fixed-axis roll-pitch-yaw, `R = Rz(yaw) Ry(pitch) Rx(roll)`.
    pub fn from_rpy_xyz(rpy: [f64; 3], xyz: [f64; 3]) -> Self {
        let (sr, cr) = rpy[0].sin_cos();
        let (sp, cp) = rpy[1].sin_cos();
        let (sy, cy) = rpy[2].sin_cos();
        let rotation = Matrix3::new(
            cy * cp,
            cy * sp * sr - sy * cr,
            cy * sp * cr + sy * sr,
            sy * cp,
            sy * sp * sr + cy * cr,
            sy * sp * cr - cy * sr,
            -sp,
            cp * sr,
            cp * cr,
        );
        Self {
            rotation,
            translation: Vector3::new(xyz[0], xyz[1], xyz[2]),
        }
    }

    /// The rotation as a unit quaternion.
    pub fn quaternion(&self) -> UnitQuaternion<f64> {
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(self.rotation))
    }

    /// As an nalgebra isometry (the type parry3d uses).
    pub fn to_isometry(&self) -> Isometry3<f64> {
        Isometry3::from_parts(Translation3::from(self.translation), self.quaternion())
    }

    /// From an nalgebra isometry.
    pub fn from_isometry(iso: &Isometry3<f64>) -> Self {
        Self::from_quaternion(&iso.rotation, iso.translation.vector)
    }

    /// Composition `self · other`: with `self = a_from_b` and `other = b_from_c`, returns `a_from_c`.
    #[inline]
    pub fn compose(&self, other: &SE3) -> SE3 {
        let r = &self.rotation;
        // Column-by-column products keep the 3×3 product fully unrolled.
        let c0 = r * other.rotation.column(0);
        let c1 = r * other.rotation.column(1);
        let c2 = r * other.rotation.column(2);
        SE3 {
            rotation: Matrix3::from_columns(&[c0, c1, c2]),
            translation: r * other.translation + self.translation,
        }
    }

    /// `self⁻¹ · other`: with `self = a_from_b` and `other = a_from_c`, returns `b_from_c`.
    #[inline]
    pub fn inverse_compose(&self, other: &SE3) -> SE3 {
        let rt = self.rotation.transpose();
        SE3 {
            rotation: rt * other.rotation,
            translation: rt * (other.translation - self.translation),
        }
    }

    /// The inverse transform (`b_from_a` for `self = a_from_b`).
    #[inline]
    pub fn inverse(&self) -> SE3 {
        let rt = self.rotation.transpose();
        SE3 {
            rotation: rt,
            translation: -(rt * self.translation),
        }
    }

    /// Maps a point of `b` into `a`.
    #[inline]
    pub fn transform_point(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rotation * p + self.translation
    }

    /// Maps a point of `a` into `b`.
    #[inline]
    pub fn inverse_transform_point(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rotation.tr_mul(&(p - self.translation))
    }

    /// Expresses in `a` a motion given in `b`.
    #[inline]
    pub fn act(&self, m: &Motion) -> Motion {
        let angular = self.rotation * m.angular;
        Motion {
            linear: self.rotation * m.linear + self.translation.cross(&angular),
            angular,
        }
    }

    /// Expresses in `b` a motion given in `a` (inverse of [`SE3::act`]).
    #[inline]
    pub fn act_inv(&self, m: &Motion) -> Motion {
        Motion {
            linear: self
                .rotation
                .tr_mul(&(m.linear - self.translation.cross(&m.angular))),
            angular: self.rotation.tr_mul(&m.angular),
        }
    }

    /// Expresses in `a` a force given in `b`.
    #[inline]
    pub fn act_force(&self, f: &Force) -> Force {
        let linear = self.rotation * f.linear;
        Force {
            linear,
            angular: self.rotation * f.angular + self.translation.cross(&linear),
        }
    }

    /// Expresses in `b` a force given in `a` (inverse of [`SE3::act_force`]).
    #[inline]
    pub fn act_inv_force(&self, f: &Force) -> Force {
        Force {
            linear: self.rotation.tr_mul(&f.linear),
            angular: self
                .rotation
                .tr_mul(&(f.angular - self.translation.cross(&f.linear))),
        }
    }

    /// The 6×6 motion transform (adjoint) `X` with `act(m) = X m` in `[linear; angular]` order.
    pub fn action_matrix(&self) -> Matrix6<f64> {
        let mut x = Matrix6::zeros();
        let tr = skew(&self.translation) * self.rotation;
        x.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.rotation);
        x.fixed_view_mut::<3, 3>(0, 3).copy_from(&tr);
        x.fixed_view_mut::<3, 3>(3, 3).copy_from(&self.rotation);
        x
    }

    /// Exponential map of SE(3): the transform reached after moving with the constant body twist `m`
    /// for unit time (`exp6([v; ω])`).
    pub fn exp6(m: &Motion) -> SE3 {
        let w = &m.angular;
        let theta2 = w.norm_squared();
        let theta = theta2.sqrt();
        // V = I + (1 - cos θ)/θ² [ω] + (θ - sin θ)/θ³ [ω]², with series for small θ.
        let (b, c) = if theta < 1e-4 {
            (0.5 - theta2 / 24.0, 1.0 / 6.0 - theta2 / 120.0)
        } else {
            (
                (1.0 - theta.cos()) / theta2,
                (theta - theta.sin()) / (theta2 * theta),
            )
        };
        let k = skew(w);
        let kv = k * m.linear;
        let translation = m.linear + kv * b + k * kv * c;
        SE3 {
            rotation: exp3(w),
            translation,
        }
    }

    /// Logarithm map of SE(3): the twist `m` with `exp6(m) = self`, angular part of norm in `[0, π]`.
    pub fn log6(&self) -> Motion {
        let w = log3(&self.rotation);
        let theta2 = w.norm_squared();
        let theta = theta2.sqrt();
        // V⁻¹ = I - ½[ω] + γ [ω]², γ = (1 - θ sin θ / (2 (1 - cos θ))) / θ², series for small θ.
        let gamma = if theta < 1e-4 {
            1.0 / 12.0 + theta2 / 720.0
        } else {
            (1.0 - theta * theta.sin() / (2.0 * (1.0 - theta.cos()))) / theta2
        };
        let k = skew(&w);
        let kt = k * self.translation;
        let linear = self.translation - kt * 0.5 + k * kt * gamma;
        Motion { linear, angular: w }
    }

    /// True when every entry is finite.
    pub fn is_finite(&self) -> bool {
        self.rotation
            .iter()
            .chain(self.translation.iter())
            .all(|x| x.is_finite())
    }

    /// True when the rotation is orthonormal with determinant 1 within `tol`.
    pub fn is_rotation_valid(&self, tol: f64) -> bool {
        (self.rotation.transpose() * self.rotation - Matrix3::identity()).amax() <= tol
            && (self.rotation.determinant() - 1.0).abs() <= tol
    }
}

impl Mul for SE3 {
    type Output = SE3;
    #[inline]
    fn mul(self, o: SE3) -> SE3 {
        self.compose(&o)
    }
}

impl Mul<&SE3> for &SE3 {
    type Output = SE3;
    #[inline]
    fn mul(self, o: &SE3) -> SE3 {
        self.compose(o)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> SE3 {
        SE3::from_rpy_xyz([0.3, -0.5, 1.2], [0.1, -0.4, 0.7])
    }

    #[test]
    fn rpy_matches_nalgebra_euler() {
        let m = sample();
        let r = Rotation3::from_euler_angles(0.3, -0.5, 1.2);
        assert!((m.rotation - r.matrix()).norm() < 1e-14);
        assert!(m.is_rotation_valid(1e-12));
    }

    #[test]
    fn inverse_and_compose() {
        let m = sample();
        let id = m.compose(&m.inverse());
        assert!((id.rotation - Matrix3::identity()).norm() < 1e-14);
        assert!(id.translation.norm() < 1e-14);
        let n = SE3::from_rpy_xyz([-1.0, 0.2, 0.1], [1.0, 2.0, 3.0]);
        let a = m.inverse_compose(&n);
        let b = m.inverse().compose(&n);
        assert!(
            (a.rotation - b.rotation).norm() < 1e-14
                && (a.translation - b.translation).norm() < 1e-14
        );
    }

    #[test]
    fn act_matches_action_matrix_and_round_trips() {
        let m = sample();
        let v = Motion::new(Vector3::new(0.2, 1.0, -0.3), Vector3::new(-0.7, 0.5, 0.9));
        let x = m.action_matrix();
        assert!((m.act(&v).to_vector() - x * v.to_vector()).norm() < 1e-14);
        assert!((m.act_inv(&m.act(&v)).to_vector() - v.to_vector()).norm() < 1e-14);
        let f = Force::new(Vector3::new(3.0, -1.0, 0.5), Vector3::new(0.1, 0.2, -0.4));
        assert!((m.act_inv_force(&m.act_force(&f)).to_vector() - f.to_vector()).norm() < 1e-14);
        // Power is frame invariant.
        assert!((m.act(&v).dot(&m.act_force(&f)) - v.dot(&f)).abs() < 1e-13);
    }

    #[test]
    fn exp6_log6_round_trip() {
        let m = sample();
        let l = m.log6();
        let back = SE3::exp6(&l);
        assert!((back.rotation - m.rotation).norm() < 1e-13);
        assert!((back.translation - m.translation).norm() < 1e-13);
        let tiny = Motion::new(
            Vector3::new(1e-3, 2e-3, -1e-3),
            Vector3::new(1e-7, -2e-7, 5e-8),
        );
        let l2 = SE3::exp6(&tiny).log6();
        assert!((l2.to_vector() - tiny.to_vector()).norm() < 1e-16 * 10.0);
    }

    #[test]
    fn exp6_of_pure_translation() {
        let m = SE3::exp6(&Motion::new(Vector3::new(1.0, 2.0, 3.0), Vector3::zeros()));
        assert_eq!(m.rotation, Matrix3::identity());
        assert!((m.translation - Vector3::new(1.0, 2.0, 3.0)).norm() < 1e-15);
    }

    #[test]
    fn isometry_round_trip() {
        let m = sample();
        let back = SE3::from_isometry(&m.to_isometry());
        assert!((back.rotation - m.rotation).norm() < 1e-14);
        assert!((back.translation - m.translation).norm() < 1e-15);
    }
}
