//! Operator-to-robot calibration: scaling, axis alignment and reference offsets.
//!
//! An operator wrist pose `T_op` is given in an operator frame (a head-set or chest frame). The robot
//! target is a hand pose in the robot's reference frame (the torso). A calibration is captured once
//! with the operator in a reference posture that corresponds to a known robot hand pose (usually the
//! hands in the robot's default pose):
//!
//! ```text
//! p_target = p_robot_ref + s · A (p_op − p_op_ref)
//! R_target = (A · R_op · R_op_refᵀ · Aᵀ) · R_robot_ref
//! ```
//!
//! where `A` rotates operator axes into robot axes (identity when the operator frame is already
//! x forward, y left, z up) and `s` scales operator motion to the robot's arm length. The orientation
//! map applies the operator's rotation since calibration, re-expressed in robot axes, to the robot's
//! reference hand orientation, so the calibration posture maps exactly onto the robot reference.

use crate::error::{check_positive, IkError};
use nalgebra::{Isometry3, Rotation3, Translation3, UnitQuaternion, Vector3};

/// Calibration of one hand (see the module docs for the map).
#[derive(Debug, Clone, PartialEq)]
pub struct HandCalibration {
    /// Operator wrist pose captured in the reference posture (operator frame).
    pub operator_reference: Isometry3<f64>,
    /// Robot hand pose that the reference posture maps to (robot reference frame).
    pub robot_reference: Isometry3<f64>,
}

/// Calibration of both hands plus the shared scale and axis alignment.
#[derive(Debug, Clone, PartialEq)]
pub struct Calibration {
    /// Motion scale `s` (robot arm length / operator arm length), `> 0`.
    pub scale: f64,
    /// Rotation `A` from operator axes to robot axes.
    pub alignment: UnitQuaternion<f64>,
    /// Left hand.
    pub left: HandCalibration,
    /// Right hand.
    pub right: HandCalibration,
}

/// Which hand.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
pub enum Hand {
    /// The left hand.
    Left,
    /// The right hand.
    Right,
}

impl Hand {
    /// Both hands, left first.
    pub const BOTH: [Hand; 2] = [Hand::Left, Hand::Right];

    /// Index 0 for left, 1 for right.
    pub fn index(self) -> usize {
        match self {
            Hand::Left => 0,
            Hand::Right => 1,
        }
    }
}

impl Calibration {
    /// A calibration from the operator's reference posture and the robot's reference hand poses.
    pub fn new(
        scale: f64,
        alignment: UnitQuaternion<f64>,
        operator_reference: [Isometry3<f64>; 2],
        robot_reference: [Isometry3<f64>; 2],
    ) -> Result<Self, IkError> {
        check_positive("calibration scale", scale)?;
        for pose in operator_reference.iter().chain(&robot_reference) {
            check_pose("calibration reference pose", pose)?;
        }
        Ok(Self {
            scale,
            alignment,
            left: HandCalibration {
                operator_reference: operator_reference[0],
                robot_reference: robot_reference[0],
            },
            right: HandCalibration {
                operator_reference: operator_reference[1],
                robot_reference: robot_reference[1],
            },
        })
    }

    /// The identity map onto the robot reference poses: operator poses are taken as robot poses
    /// relative to `robot_reference` (scale 1, aligned axes, operator reference = robot reference).
    pub fn identity(robot_reference: [Isometry3<f64>; 2]) -> Result<Self, IkError> {
        Self::new(
            1.0,
            UnitQuaternion::identity(),
            robot_reference,
            robot_reference,
        )
    }

    /// Scale from arm lengths: `robot_arm_length / operator_arm_length` (both `> 0`, metres).
    pub fn scale_from_arm_lengths(
        robot_arm_length: f64,
        operator_arm_length: f64,
    ) -> Result<f64, IkError> {
        check_positive("robot arm length", robot_arm_length)?;
        check_positive("operator arm length", operator_arm_length)?;
        Ok(robot_arm_length / operator_arm_length)
    }

    /// The calibration of one hand.
    pub fn hand(&self, hand: Hand) -> &HandCalibration {
        match hand {
            Hand::Left => &self.left,
            Hand::Right => &self.right,
        }
    }

    /// Replaces the operator reference posture (re-calibration of offsets, e.g. on a button press).
    pub fn recapture(&mut self, operator_reference: [Isometry3<f64>; 2]) -> Result<(), IkError> {
        for pose in &operator_reference {
            check_pose("calibration reference pose", pose)?;
        }
        self.left.operator_reference = operator_reference[0];
        self.right.operator_reference = operator_reference[1];
        Ok(())
    }

    /// Maps an operator wrist pose (operator frame) to the robot hand target (robot reference frame).
    pub fn map(&self, hand: Hand, operator_pose: &Isometry3<f64>) -> Isometry3<f64> {
        let c = self.hand(hand);
        let a = self.alignment;
        // Position: scaled, aligned displacement from the operator reference.
        let displacement =
            operator_pose.translation.vector - c.operator_reference.translation.vector;
        let position = c.robot_reference.translation.vector + self.scale * (a * displacement);
        // Orientation: the operator's rotation since calibration, in robot axes, applied to the robot reference.
        let delta = operator_pose.rotation * c.operator_reference.rotation.inverse();
        let rotation = a * delta * a.inverse() * c.robot_reference.rotation;
        Isometry3::from_parts(Translation3::from(position), rotation)
    }
}

/// Checks a pose for finite entries (nalgebra keeps quaternions unit, but NaN survives).
pub(crate) fn check_pose(what: &'static str, pose: &Isometry3<f64>) -> Result<(), IkError> {
    let q = pose.rotation.coords;
    for v in pose.translation.vector.iter().chain(q.iter()) {
        if !v.is_finite() {
            return Err(IkError::BadNumber {
                what,
                extra: "",
                value: *v,
            });
        }
    }
    Ok(())
}

/// A pose from a position and a scalar-last quaternion `[qx, qy, qz, qw]`; the quaternion is
/// normalised and must have a norm within `[0.5, 2]` (a tolerant check against garbage input).
pub fn pose_from_xyz_quat(
    position: [f64; 3],
    quat_xyzw: [f64; 4],
) -> Result<Isometry3<f64>, IkError> {
    for v in position.iter().chain(&quat_xyzw) {
        if !v.is_finite() {
            return Err(IkError::BadNumber {
                what: "pose component",
                extra: "",
                value: *v,
            });
        }
    }
    let [x, y, z, w] = quat_xyzw;
    let q = nalgebra::Quaternion::new(w, x, y, z);
    let norm = q.norm();
    if !(0.5..=2.0).contains(&norm) {
        return Err(IkError::BadNumber {
            what: "quaternion norm",
            extra: " and within [0.5, 2]",
            value: norm,
        });
    }
    Ok(Isometry3::from_parts(
        Translation3::new(position[0], position[1], position[2]),
        UnitQuaternion::from_quaternion(q),
    ))
}

/// A rotation matrix as a unit quaternion (helper for callers holding matrices).
pub fn quaternion_from_matrix(rotation: &nalgebra::Matrix3<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*rotation))
}

/// Position error (metres) and orientation error (radians) between two poses.
pub fn pose_error(a: &Isometry3<f64>, b: &Isometry3<f64>) -> (f64, f64) {
    let position: Vector3<f64> = a.translation.vector - b.translation.vector;
    (position.norm(), a.rotation.angle_to(&b.rotation))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pose(p: [f64; 3], axis: Vector3<f64>, angle: f64) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::new(p[0], p[1], p[2]),
            UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(axis), angle),
        )
    }

    #[test]
    fn reference_posture_maps_to_robot_reference() {
        let op = [
            pose([0.3, 0.2, -0.3], Vector3::x(), 0.3),
            pose([0.3, -0.2, -0.3], Vector3::y(), -0.2),
        ];
        let robot = [
            pose([0.25, 0.2, 0.1], Vector3::z(), 0.1),
            pose([0.25, -0.2, 0.1], Vector3::z(), -0.1),
        ];
        let align = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.7);
        let c = Calibration::new(0.8, align, op, robot).unwrap();
        for hand in Hand::BOTH {
            let (dp, dr) = pose_error(&c.map(hand, &op[hand.index()]), &robot[hand.index()]);
            assert!(dp < 1e-12 && dr < 1e-7, "{hand:?}: {dp} {dr}");
        }
    }

    #[test]
    fn displacement_is_scaled_and_aligned() {
        let op = [Isometry3::identity(); 2];
        let robot = [pose([0.2, 0.2, 0.0], Vector3::x(), 0.0); 2];
        // Operator axes: x right, y up, z back (a head-set convention) -> robot x forward, y left, z up.
        let m = nalgebra::Matrix3::new(0.0, 0.0, -1.0, -1.0, 0.0, 0.0, 0.0, 1.0, 0.0);
        let align = quaternion_from_matrix(&m);
        let c = Calibration::new(0.5, align, op, robot).unwrap();
        // Operator moves 0.1 m forward (−z in its frame): robot hand moves 0.05 m along +x.
        let moved = Isometry3::translation(0.0, 0.0, -0.1);
        let target = c.map(Hand::Left, &moved);
        assert!((target.translation.vector - Vector3::new(0.25, 0.2, 0.0)).norm() < 1e-12);
        // Operator turns about its up axis (y): robot hand turns about z by the same angle.
        let turned = pose([0.0; 3], Vector3::y(), 0.4);
        let r = c.map(Hand::Left, &turned).rotation;
        let expected = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.4);
        assert!(r.angle_to(&expected) < 1e-9);
    }

    #[test]
    fn bad_input_is_an_error() {
        assert!(Calibration::new(
            0.0,
            UnitQuaternion::identity(),
            [Isometry3::identity(); 2],
            [Isometry3::identity(); 2]
        )
        .is_err());
        assert!(pose_from_xyz_quat([0.0, f64::NAN, 0.0], [0.0, 0.0, 0.0, 1.0]).is_err());
        assert!(pose_from_xyz_quat([0.0; 3], [0.0; 4]).is_err());
        let p = pose_from_xyz_quat([1.0, 2.0, 3.0], [0.0, 0.0, 0.0, 1.1]).unwrap();
        assert!((p.rotation.norm() - 1.0).abs() < 1e-12);
    }
}
