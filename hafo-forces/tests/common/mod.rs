//! Reusable proptest strategies for hafo-forces' property tests.
#![allow(dead_code)]

use hafo_forces::BodyState;
use nalgebra::{UnitQuaternion, Vector3};
use proptest::prelude::*;

/// A vector with components in `[-r, r]`.
pub fn vec3(r: f64) -> impl Strategy<Value = Vector3<f64>> {
    (-r..=r, -r..=r, -r..=r).prop_map(|(x, y, z)| Vector3::new(x, y, z))
}

/// A vector with components in `[lo, hi]`.
pub fn vec3_in(lo: f64, hi: f64) -> impl Strategy<Value = Vector3<f64>> {
    (lo..=hi, lo..=hi, lo..=hi).prop_map(|(x, y, z)| Vector3::new(x, y, z))
}

/// Any rotation, from a scaled axis.
pub fn rotation() -> impl Strategy<Value = UnitQuaternion<f64>> {
    vec3(3.0).prop_map(UnitQuaternion::from_scaled_axis)
}

/// A body state with bounded position and velocities.
pub fn body_state() -> impl Strategy<Value = BodyState> {
    (vec3(3.0), rotation(), vec3(5.0), vec3(5.0)).prop_map(|(position, orientation, v, w)| {
        BodyState {
            position,
            orientation,
            linear_velocity: v,
            angular_velocity: w,
        }
    })
}

/// A body state at rest (zero velocities).
pub fn body_at_rest() -> impl Strategy<Value = BodyState> {
    (vec3(3.0), rotation()).prop_map(|(position, orientation)| BodyState {
        orientation,
        ..BodyState::at_rest(position)
    })
}

/// A non-finite value.
pub fn non_finite() -> impl Strategy<Value = f64> {
    prop_oneof![Just(f64::NAN), Just(f64::INFINITY), Just(f64::NEG_INFINITY)]
}

/// `body` with one of its 13 numbers replaced by `bad`.
pub fn corrupt(mut body: BodyState, field: usize, bad: f64) -> BodyState {
    match field {
        0..=2 => body.position[field] = bad,
        3..=5 => body.linear_velocity[field - 3] = bad,
        6..=8 => body.angular_velocity[field - 6] = bad,
        _ => {
            let mut q = *body.orientation.quaternion();
            q.coords[field - 9] = bad;
            body.orientation = UnitQuaternion::new_unchecked(q);
        }
    }
    body
}
