//! SO(3) helpers: skew matrices, exponential and logarithm maps.

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

/// The skew-symmetric matrix `[w]×` with `[w]× x = w × x`.
#[inline]
pub fn skew(w: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -w.z, w.y, w.z, 0.0, -w.x, -w.y, w.x, 0.0)
}

/// Exponential map of SO(3): the rotation by angle `|w|` about `w / |w|` (Rodrigues' formula).
pub fn exp3(w: &Vector3<f64>) -> Matrix3<f64> {
    let theta2 = w.norm_squared();
    let theta = theta2.sqrt();
    // Taylor expansions below 1e-4 rad keep full precision for tiny rotations.
    let (a, b) = if theta < 1e-4 {
        (1.0 - theta2 / 6.0, 0.5 - theta2 / 24.0)
    } else {
        (theta.sin() / theta, (1.0 - theta.cos()) / theta2)
    };
    let k = skew(w);
    Matrix3::identity() + k * a + k * k * b
}

/// Logarithm map of SO(3): the rotation vector `w` (angle in `[0, π]`) with `exp3(w) = r`.
///
/// Robust over the whole range, including angles near π (goes through a quaternion with `w >= 0`).
/// The input must be a rotation matrix (orthonormal, determinant 1).
pub fn log3(r: &Matrix3<f64>) -> Vector3<f64> {
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*r));
    let (mut w, mut v) = (q.w, q.imag());
    // Choose the hemisphere w >= 0 so the angle lies in [0, π].
    if w < 0.0 {
        w = -w;
        v = -v;
    }
    let s = v.norm();
    if s < 1e-8 {
        // sin(θ/2) ≈ θ/2: the rotation vector is 2 v (to second order).
        return v * (2.0 / w.max(1e-300)) * (1.0 - s * s / (3.0 * w * w));
    }
    let angle = 2.0 * s.atan2(w);
    v * (angle / s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exp_log_round_trip() {
        for w in [
            Vector3::new(0.3, -0.2, 0.9),
            Vector3::new(1e-9, 0.0, -2e-9),
            Vector3::new(0.0, 3.1, 0.0),
            Vector3::new(0.0, 0.0, 0.0),
        ] {
            let r = exp3(&w);
            assert!((r.transpose() * r - Matrix3::identity()).norm() < 1e-14);
            assert!((log3(&r) - w).norm() < 1e-12, "w {w:?} got {:?}", log3(&r));
        }
    }

    #[test]
    fn exp3_matches_nalgebra() {
        let w = Vector3::new(-0.7, 0.4, 1.3);
        let r = Rotation3::from_scaled_axis(w);
        assert!((exp3(&w) - r.matrix()).norm() < 1e-14);
    }

    #[test]
    fn skew_is_cross() {
        let a = Vector3::new(1.0, 2.0, 3.0);
        let b = Vector3::new(-0.5, 0.25, 4.0);
        assert!((skew(&a) * b - a.cross(&b)).norm() < 1e-15);
    }
}
