//! Per-joint kinematics shared by the algorithms: joint placement from q, motion subspace products.
//!
//! Every 1-DoF joint has motion subspace `S = [0; axis]` (revolute) or `[axis; 0]` (prismatic) in its
//! own frame; the free flyer has `S = I₆` (body twist). Joint bias accelerations are zero for all of them.

use crate::error::InputError;
use crate::joint::Axis;
use crate::model::{Joint, JointType};
use crate::spatial::{exp3, Force, Motion, SE3};
use nalgebra::{Matrix3, Vector3};

/// `placement · R` where `R` rotates by angle (cos `c`, sin `s`) about `axis`.
#[inline(always)]
pub(crate) fn rotate_about(
    p: &Matrix3<f64>,
    axis: &Axis,
    c: f64,
    s: f64,
    angle: f64,
) -> Matrix3<f64> {
    let (c0, c1, c2) = (
        p.column(0).into_owned(),
        p.column(1).into_owned(),
        p.column(2).into_owned(),
    );
    match axis {
        Axis::X => Matrix3::from_columns(&[c0, c1 * c + c2 * s, c2 * c - c1 * s]),
        Axis::Y => Matrix3::from_columns(&[c0 * c - c2 * s, c1, c0 * s + c2 * c]),
        Axis::Z => Matrix3::from_columns(&[c0 * c + c1 * s, c1 * c - c0 * s, c2]),
        Axis::General(u) => p * exp3(&(u * angle)),
    }
}

/// Rotation matrix of the (not necessarily unit) quaternion `[x, y, z, w]`.
#[inline]
pub(crate) fn quat_to_matrix(q: &[f64], joint: &Joint) -> Result<Matrix3<f64>, InputError> {
    let (x, y, z, w) = (q[0], q[1], q[2], q[3]);
    let n2 = x * x + y * y + z * z + w * w;
    if n2 < 1e-20 {
        return Err(InputError::DegenerateQuaternion {
            joint: joint.name.clone(),
            norm: n2.sqrt(),
        });
    }
    // Scaling by 2 / |q|² normalises on the fly.
    let s = 2.0 / n2;
    let (xs, ys, zs) = (x * s, y * s, z * s);
    let (wx, wy, wz) = (w * xs, w * ys, w * zs);
    let (xx, xy, xz) = (x * xs, x * ys, x * zs);
    let (yy, yz, zz) = (y * ys, y * zs, z * zs);
    Ok(Matrix3::new(
        1.0 - (yy + zz),
        xy - wz,
        xz + wy,
        xy + wz,
        1.0 - (xx + zz),
        yz - wx,
        xz - wy,
        yz + wx,
        1.0 - (xx + yy),
    ))
}

/// `parent_from_body` for joint `j` at its coordinates `qj` (a slice of length `j.nq`).
#[inline]
pub(crate) fn joint_placement(j: &Joint, qj: &[f64]) -> Result<SE3, InputError> {
    let p = &j.placement;
    Ok(match &j.jtype {
        JointType::Revolute(axis) => {
            let (s, c) = crate::fast_math::sin_cos(qj[0]);
            SE3 {
                rotation: rotate_about(&p.rotation, axis, c, s, qj[0]),
                translation: p.translation,
            }
        }
        JointType::Prismatic(axis) => SE3 {
            rotation: p.rotation,
            translation: p.translation + p.rotation * (axis.vector() * qj[0]),
        },
        JointType::FreeFlyer => {
            let r = quat_to_matrix(&qj[3..7], j)?;
            let t = Vector3::new(qj[0], qj[1], qj[2]);
            p.compose(&SE3 {
                rotation: r,
                translation: t,
            })
        }
        JointType::Universe => SE3::identity(),
    })
}

/// The joint twist `S · vj` in the body frame.
#[inline(always)]
pub(crate) fn joint_motion(jt: &JointType, vj: &[f64]) -> Motion {
    match jt {
        JointType::Revolute(axis) => Motion {
            linear: Vector3::zeros(),
            angular: axis_times(axis, vj[0]),
        },
        JointType::Prismatic(axis) => Motion {
            linear: axis_times(axis, vj[0]),
            angular: Vector3::zeros(),
        },
        JointType::FreeFlyer => Motion::from_slice(vj),
        JointType::Universe => Motion::zero(),
    }
}

/// `axis · x` as a vector.
#[inline(always)]
pub(crate) fn axis_times(axis: &Axis, x: f64) -> Vector3<f64> {
    match axis {
        Axis::X => Vector3::new(x, 0.0, 0.0),
        Axis::Y => Vector3::new(0.0, x, 0.0),
        Axis::Z => Vector3::new(0.0, 0.0, x),
        Axis::General(u) => u * x,
    }
}

/// `m += S · x` (body frame).
#[inline(always)]
pub(crate) fn add_joint_motion(jt: &JointType, m: &mut Motion, x: &[f64]) {
    match jt {
        JointType::Revolute(axis) => m.angular += axis_times(axis, x[0]),
        JointType::Prismatic(axis) => m.linear += axis_times(axis, x[0]),
        JointType::FreeFlyer => {
            m.linear += Vector3::new(x[0], x[1], x[2]);
            m.angular += Vector3::new(x[3], x[4], x[5]);
        }
        JointType::Universe => {}
    }
}

/// `out = Sᵀ f` (body frame), `out` of length nv of the joint.
#[inline(always)]
pub(crate) fn joint_force(jt: &JointType, f: &Force, out: &mut [f64]) {
    match jt {
        JointType::Revolute(axis) => out[0] = axis.dot(&f.angular),
        JointType::Prismatic(axis) => out[0] = axis.dot(&f.linear),
        JointType::FreeFlyer => {
            out[..3].copy_from_slice(f.linear.as_slice());
            out[3..6].copy_from_slice(f.angular.as_slice());
        }
        JointType::Universe => {}
    }
}

/// The single motion-subspace column of a 1-DoF joint expressed in the world frame, given
/// `world_from_body`. Returns `None` for the free flyer (six columns: the action matrix).
#[inline(always)]
pub(crate) fn world_axis_motion(jt: &JointType, world_from_body: &SE3) -> Option<Motion> {
    let r = &world_from_body.rotation;
    match jt {
        JointType::Revolute(axis) => {
            let w = axis_column(r, axis);
            Some(Motion {
                linear: world_from_body.translation.cross(&w),
                angular: w,
            })
        }
        JointType::Prismatic(axis) => Some(Motion {
            linear: axis_column(r, axis),
            angular: Vector3::zeros(),
        }),
        _ => None,
    }
}

/// `R · axis`.
#[inline(always)]
pub(crate) fn axis_column(r: &Matrix3<f64>, axis: &Axis) -> Vector3<f64> {
    match axis {
        Axis::X => r.column(0).into_owned(),
        Axis::Y => r.column(1).into_owned(),
        Axis::Z => r.column(2).into_owned(),
        Axis::General(u) => r * u,
    }
}

/// Column `k` (0..6) of the free flyer's motion subspace in the world frame: the action matrix of
/// `world_from_body`.
#[inline(always)]
pub(crate) fn free_flyer_world_column(world_from_body: &SE3, k: usize) -> Motion {
    let r = &world_from_body.rotation;
    if k < 3 {
        Motion {
            linear: r.column(k).into_owned(),
            angular: Vector3::zeros(),
        }
    } else {
        let w = r.column(k - 3).into_owned();
        Motion {
            linear: world_from_body.translation.cross(&w),
            angular: w,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::joint::{JointDynamics, JointKind, JointLimits};

    fn joint(jtype: JointType, placement: SE3) -> Joint {
        Joint {
            name: "j".into(),
            parent: crate::JointId(0),
            kind: JointKind::FreeFlyer,
            jtype,
            idx_q: 0,
            idx_v: 0,
            nq: 1,
            nv: 1,
            placement,
            limits: JointLimits::unlimited(),
            dynamics: JointDynamics::default(),
        }
    }

    #[test]
    fn specialised_axes_match_general() {
        let p = SE3::from_rpy_xyz([0.3, -0.2, 0.7], [0.1, 0.2, 0.3]);
        for (a, u) in [
            (Axis::X, Vector3::x()),
            (Axis::Y, Vector3::y()),
            (Axis::Z, Vector3::z()),
        ] {
            let fast = joint_placement(&joint(JointType::Revolute(a), p), &[0.83]).unwrap();
            let slow =
                joint_placement(&joint(JointType::Revolute(Axis::General(u)), p), &[0.83]).unwrap();
            assert!((fast.rotation - slow.rotation).norm() < 1e-14);
        }
    }

    #[test]
    fn quaternion_matches_nalgebra() {
        let q = nalgebra::UnitQuaternion::from_euler_angles(0.3, -1.1, 2.0);
        let c = q.coords;
        let j = joint(JointType::FreeFlyer, SE3::identity());
        let r = quat_to_matrix(&[c.x * 2.0, c.y * 2.0, c.z * 2.0, c.w * 2.0], &j).unwrap();
        assert!((r - q.to_rotation_matrix().matrix()).norm() < 1e-14);
        assert!(quat_to_matrix(&[0.0; 4], &j).is_err());
    }
}
