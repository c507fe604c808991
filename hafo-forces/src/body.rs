//! Model inputs ([`BodyState`]) and outputs ([`Wrench`]), both in the world frame.

use nalgebra::{UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use crate::error::{finite3, finite_quat, ForceError};

/// Kinematic state of the rigid body a force acts on, all in the world frame.
///
/// `linear_velocity` is the velocity of the body-frame origin (`position`). The project's free-flyer convention stores
/// base velocities in the base frame; [`BodyState::from_local_velocity`] converts them.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct BodyState {
    /// Body-frame origin in the world frame (m).
    pub position: Vector3<f64>,
    /// Rotation `world_from_body`.
    pub orientation: UnitQuaternion<f64>,
    /// Velocity of the body-frame origin, world frame (m/s).
    pub linear_velocity: Vector3<f64>,
    /// Angular velocity, world frame (rad/s).
    pub angular_velocity: Vector3<f64>,
}

impl Default for BodyState {
    fn default() -> Self {
        Self::at_rest(Vector3::zeros())
    }
}

impl BodyState {
    /// A body at `position` with identity orientation and zero velocity.
    #[must_use]
    pub fn at_rest(position: Vector3<f64>) -> Self {
        Self {
            position,
            orientation: UnitQuaternion::identity(),
            linear_velocity: Vector3::zeros(),
            angular_velocity: Vector3::zeros(),
        }
    }

    /// Builds a state from velocities expressed in the body frame (Pinocchio LOCAL, as the project's free-flyer `v`):
    /// both are rotated into the world frame by `orientation`.
    #[must_use]
    pub fn from_local_velocity(
        position: Vector3<f64>,
        orientation: UnitQuaternion<f64>,
        linear_velocity_body: Vector3<f64>,
        angular_velocity_body: Vector3<f64>,
    ) -> Self {
        Self {
            position,
            orientation,
            linear_velocity: orientation * linear_velocity_body,
            angular_velocity: orientation * angular_velocity_body,
        }
    }

    /// Returns an error naming the first non-finite field, if any.
    pub fn validate(&self) -> Result<(), ForceError> {
        finite3("body.position", &self.position)?;
        finite_quat("body.orientation", &self.orientation)?;
        finite3("body.linear_velocity", &self.linear_velocity)?;
        finite3("body.angular_velocity", &self.angular_velocity)
    }

    /// World-frame lever arm `r = R·offset` of a point given in body coordinates.
    #[must_use]
    pub fn lever_arm(&self, offset_body: &Vector3<f64>) -> Vector3<f64> {
        self.orientation * offset_body
    }

    /// World position `x + R·offset` of a point given in body coordinates.
    #[must_use]
    pub fn point(&self, offset_body: &Vector3<f64>) -> Vector3<f64> {
        self.position + self.lever_arm(offset_body)
    }

    /// World velocity `v + ω × (R·offset)` of a point fixed on the body.
    #[must_use]
    pub fn point_velocity(&self, offset_body: &Vector3<f64>) -> Vector3<f64> {
        self.linear_velocity + self.angular_velocity.cross(&self.lever_arm(offset_body))
    }
}

/// A force with a torque, both in the world frame; `torque` is the moment about `point`.
///
/// A pure force applied at `point` has zero `torque`. Simulators usually want the wrench about the body origin or the
/// centre of mass: use [`Wrench::shifted_to`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Wrench {
    /// Force, world frame (N).
    pub force: Vector3<f64>,
    /// Moment about `point`, world frame (N·m).
    pub torque: Vector3<f64>,
    /// Reference point of `torque`, world frame (m).
    pub point: Vector3<f64>,
}

impl Wrench {
    /// No force and no torque, referred to `point`.
    #[must_use]
    pub fn zero(point: Vector3<f64>) -> Self {
        Self {
            force: Vector3::zeros(),
            torque: Vector3::zeros(),
            point,
        }
    }

    /// A pure force applied at `point`.
    #[must_use]
    pub fn force_at(force: Vector3<f64>, point: Vector3<f64>) -> Self {
        Self {
            force,
            torque: Vector3::zeros(),
            point,
        }
    }

    /// The same wrench referred to `new_point`: `τ' = τ + (p − p') × F`, force unchanged.
    #[must_use]
    pub fn shifted_to(&self, new_point: Vector3<f64>) -> Self {
        Self {
            force: self.force,
            torque: self.torque + (self.point - new_point).cross(&self.force),
            point: new_point,
        }
    }

    /// Moment of this wrench about `point` (the torque part of [`Wrench::shifted_to`]).
    #[must_use]
    pub fn torque_about(&self, point: &Vector3<f64>) -> Vector3<f64> {
        self.torque + (self.point - point).cross(&self.force)
    }

    /// Force and torque multiplied by `k` (a curriculum level or an on/off gate), same point.
    #[must_use]
    pub fn scaled(&self, k: f64) -> Self {
        Self {
            force: self.force * k,
            torque: self.torque * k,
            point: self.point,
        }
    }

    /// Sum of `self` and `other`, referred to `self.point`.
    #[must_use]
    pub fn plus(&self, other: &Wrench) -> Self {
        let o = other.shifted_to(self.point);
        Self {
            force: self.force + o.force,
            torque: self.torque + o.torque,
            point: self.point,
        }
    }

    /// `[force; torque]` as a 6-vector (the project's [linear; angular] order), about `self.point`.
    #[must_use]
    pub fn to_array(&self) -> [f64; 6] {
        [
            self.force.x,
            self.force.y,
            self.force.z,
            self.torque.x,
            self.torque.y,
            self.torque.z,
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn point_velocity_adds_omega_cross_r() {
        // Body rotated +90° about z: body x axis points along world y.
        let body = BodyState {
            position: Vector3::new(1.0, 0.0, 0.0),
            orientation: UnitQuaternion::from_axis_angle(&Vector3::z_axis(), FRAC_PI_2),
            linear_velocity: Vector3::new(0.5, 0.0, 0.0),
            angular_velocity: Vector3::new(0.0, 0.0, 2.0),
        };
        let offset = Vector3::new(1.0, 0.0, 0.0);
        // r = (0, 1, 0); ω × r = (0,0,2) × (0,1,0) = (−2, 0, 0).
        assert!((body.point(&offset) - Vector3::new(1.0, 1.0, 0.0)).norm() < 1e-12);
        assert!((body.point_velocity(&offset) - Vector3::new(-1.5, 0.0, 0.0)).norm() < 1e-12);
    }

    #[test]
    fn local_velocity_is_rotated_to_world() {
        let q = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), FRAC_PI_2);
        let b = BodyState::from_local_velocity(Vector3::zeros(), q, Vector3::x(), Vector3::x());
        assert!((b.linear_velocity - Vector3::y()).norm() < 1e-12);
        assert!((b.angular_velocity - Vector3::y()).norm() < 1e-12);
    }

    #[test]
    fn shifting_a_wrench_moves_the_moment() {
        // 10 N along x applied at (0, 0, 1): about the origin the moment is (0,0,1) × (10,0,0) = (0, 10, 0).
        let w = Wrench::force_at(Vector3::new(10.0, 0.0, 0.0), Vector3::new(0.0, 0.0, 1.0));
        let s = w.shifted_to(Vector3::zeros());
        assert_eq!(s.force, w.force);
        assert!((s.torque - Vector3::new(0.0, 10.0, 0.0)).norm() < 1e-12);
        // Shifting back recovers the pure force.
        let back = s.shifted_to(w.point);
        assert!(back.torque.norm() < 1e-12);
        assert!((w.torque_about(&Vector3::zeros()) - s.torque).norm() < 1e-12);
    }

    #[test]
    fn sum_of_opposite_forces_is_a_couple() {
        let a = Wrench::force_at(Vector3::new(0.0, 1.0, 0.0), Vector3::new(1.0, 0.0, 0.0));
        let b = Wrench::force_at(Vector3::new(0.0, -1.0, 0.0), Vector3::new(-1.0, 0.0, 0.0));
        let s = a.plus(&b).shifted_to(Vector3::zeros());
        assert!(s.force.norm() < 1e-12);
        // Two moments of (±1,0,0) × (0,±1,0) = (0,0,1) each.
        assert!((s.torque - Vector3::new(0.0, 0.0, 2.0)).norm() < 1e-12);
        assert_eq!(s.scaled(0.5).torque, Vector3::new(0.0, 0.0, 1.0));
        assert_eq!(s.to_array()[5], 2.0);
    }

    #[test]
    fn validate_names_the_bad_field() {
        let mut b = BodyState::default();
        b.angular_velocity.y = f64::NAN;
        match b.validate() {
            Err(ForceError::NonFinite { quantity, .. }) => {
                assert_eq!(quantity, "body.angular_velocity")
            }
            other => panic!("expected NonFinite, got {other:?}"),
        }
    }
}
