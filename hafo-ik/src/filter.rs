//! Time-continuity helpers for streamed targets: pose smoothing and rate limits.
//!
//! Poses are `nalgebra::Isometry3<f64>` (unit quaternion + translation). All filters take the tick
//! length `dt` explicitly, so they behave the same at any stream rate.

use crate::error::{check_non_negative, check_positive, IkError};
use nalgebra::{Isometry3, Translation3, UnitQuaternion};

/// First-order low-pass on a pose: position by linear interpolation, orientation by slerp, both with
/// the blend `1 - exp(-dt / time_constant)`. A time constant of 0 passes the input through.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseSmoother {
    time_constant: f64,
    state: Option<Isometry3<f64>>,
}

impl PoseSmoother {
    /// A smoother with the given time constant in seconds (`≥ 0`).
    pub fn new(time_constant: f64) -> Result<Self, IkError> {
        check_non_negative("smoothing time constant", time_constant)?;
        Ok(Self {
            time_constant,
            state: None,
        })
    }

    /// The filtered pose (None before the first sample).
    pub fn state(&self) -> Option<&Isometry3<f64>> {
        self.state.as_ref()
    }

    /// Forgets the state; the next sample passes through unchanged.
    pub fn reset(&mut self) {
        self.state = None;
    }

    /// Starts (or restarts) from `pose`: the next sample is blended with it.
    pub fn set_state(&mut self, pose: Isometry3<f64>) {
        self.state = Some(pose);
    }

    /// Feeds one sample taken `dt` seconds after the previous one; returns the filtered pose.
    pub fn update(&mut self, input: &Isometry3<f64>, dt: f64) -> Isometry3<f64> {
        let out = match &self.state {
            None => *input,
            Some(previous) => {
                let blend = if self.time_constant > 0.0 && dt.is_finite() && dt >= 0.0 {
                    1.0 - (-dt / self.time_constant).exp()
                } else {
                    1.0
                };
                interpolate(previous, input, blend)
            }
        };
        self.state = Some(out);
        out
    }
}

/// Limits how fast a pose may move: at most `max_linear_speed` m/s and `max_angular_speed` rad/s.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseRateLimiter {
    max_linear_speed: f64,
    max_angular_speed: f64,
    state: Option<Isometry3<f64>>,
}

impl PoseRateLimiter {
    /// A limiter with the given speeds (`> 0`; `f64::INFINITY` disables a limit).
    pub fn new(max_linear_speed: f64, max_angular_speed: f64) -> Result<Self, IkError> {
        for (what, v) in [
            ("max linear speed", max_linear_speed),
            ("max angular speed", max_angular_speed),
        ] {
            if v.is_nan() || v <= 0.0 {
                return Err(IkError::BadNumber {
                    what,
                    extra: " and > 0",
                    value: v,
                });
            }
        }
        Ok(Self {
            max_linear_speed,
            max_angular_speed,
            state: None,
        })
    }

    /// Forgets the state; the next sample passes through unchanged.
    pub fn reset(&mut self) {
        self.state = None;
    }

    /// Starts (or restarts) from `pose` without limiting.
    pub fn set_state(&mut self, pose: Isometry3<f64>) {
        self.state = Some(pose);
    }

    /// Moves the state toward `input` by at most the allowed distance and angle for `dt` seconds;
    /// returns the new state and whether the limit was active.
    pub fn update(&mut self, input: &Isometry3<f64>, dt: f64) -> (Isometry3<f64>, bool) {
        let Some(previous) = self.state else {
            self.state = Some(*input);
            return (*input, false);
        };
        let dt = if dt.is_finite() { dt.max(0.0) } else { 0.0 };
        // Fraction of the way allowed by each of the two speeds; the smaller wins.
        let distance = (input.translation.vector - previous.translation.vector).norm();
        let angle = previous.rotation.angle_to(&input.rotation);
        let mut fraction: f64 = 1.0;
        if distance > self.max_linear_speed * dt {
            fraction = fraction.min(self.max_linear_speed * dt / distance);
        }
        if angle > self.max_angular_speed * dt {
            fraction = fraction.min(self.max_angular_speed * dt / angle);
        }
        let limited = fraction < 1.0;
        let out = if limited {
            interpolate(&previous, input, fraction)
        } else {
            *input
        };
        self.state = Some(out);
        (out, limited)
    }
}

/// Per-joint rate limit: each value moves at most `max_speed[i] · dt` per update.
#[derive(Debug, Clone, PartialEq)]
pub struct JointRateLimiter {
    max_speed: Vec<f64>,
    state: Option<Vec<f64>>,
}

impl JointRateLimiter {
    /// A limiter with one speed per joint (`> 0`, infinity allowed).
    pub fn new(max_speed: Vec<f64>) -> Result<Self, IkError> {
        for &v in &max_speed {
            if v.is_nan() || v <= 0.0 {
                return Err(IkError::BadNumber {
                    what: "joint rate limit",
                    extra: " and > 0",
                    value: v,
                });
            }
        }
        Ok(Self {
            max_speed,
            state: None,
        })
    }

    /// Starts from `values` without limiting.
    pub fn set_state(&mut self, values: &[f64]) {
        self.state = Some(values.to_vec());
    }

    /// Moves toward `target` within the rate limit; returns the new values.
    pub fn update(&mut self, target: &[f64], dt: f64) -> Result<&[f64], IkError> {
        let n = self.max_speed.len();
        if target.len() != n {
            return Err(IkError::DimensionMismatch {
                what: "joint rate limiter input",
                expected: n,
                got: target.len(),
            });
        }
        check_positive("joint rate limiter dt", dt)?;
        let state = self.state.get_or_insert_with(|| target.to_vec());
        for i in 0..n {
            let step = self.max_speed[i] * dt;
            state[i] += (target[i] - state[i]).clamp(-step, step);
        }
        Ok(state)
    }
}

/// Interpolates from `a` (fraction 0) to `b` (fraction 1): lerp for position, slerp for rotation.
pub fn interpolate(a: &Isometry3<f64>, b: &Isometry3<f64>, fraction: f64) -> Isometry3<f64> {
    let t = fraction.clamp(0.0, 1.0);
    let position = a.translation.vector.lerp(&b.translation.vector, t);
    // Slerp through the shorter arc; for (near-)antipodal rotations slerp is ill-defined, so nlerp.
    let rotation = a
        .rotation
        .try_slerp(&b.rotation, t, 1e-9)
        .unwrap_or_else(|| nlerp(&a.rotation, &b.rotation, t));
    Isometry3::from_parts(Translation3::from(position), rotation)
}

/// Normalised linear quaternion interpolation (fallback of slerp).
fn nlerp(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>, t: f64) -> UnitQuaternion<f64> {
    let (qa, mut qb) = (a.into_inner(), b.into_inner());
    if qa.dot(&qb) < 0.0 {
        qb = -qb;
    }
    let q = qa * (1.0 - t) + qb * t;
    if q.norm() > 1e-12 {
        UnitQuaternion::from_quaternion(q)
    } else {
        *a
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    fn pose(x: f64, angle: f64) -> Isometry3<f64> {
        Isometry3::from_parts(
            Translation3::new(x, 0.0, 0.0),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), angle),
        )
    }

    #[test]
    fn smoother_converges_and_lags() {
        let mut s = PoseSmoother::new(0.1).unwrap();
        s.update(&pose(0.0, 0.0), 0.01);
        let first = s.update(&pose(1.0, 1.0), 0.01);
        let expected = 1.0 - (-0.1f64).exp();
        assert!((first.translation.x - expected).abs() < 1e-12);
        assert!((first.rotation.angle() - expected).abs() < 1e-9);
        for _ in 0..2000 {
            s.update(&pose(1.0, 1.0), 0.01);
        }
        assert!((s.state().unwrap().translation.x - 1.0).abs() < 1e-9);
    }

    #[test]
    fn pose_rate_limiter_bounds_speed() {
        let mut r = PoseRateLimiter::new(0.5, 2.0).unwrap();
        r.update(&pose(0.0, 0.0), 0.02);
        let (out, limited) = r.update(&pose(1.0, 0.0), 0.02);
        assert!(limited);
        assert!((out.translation.x - 0.01).abs() < 1e-12);
        let (out, limited) = r.update(&pose(0.01, 1.0), 0.02);
        assert!(limited);
        assert!((out.rotation.angle() - 0.04).abs() < 1e-9);
        assert!(PoseRateLimiter::new(0.0, 1.0).is_err());
    }

    #[test]
    fn joint_rate_limiter_bounds_each_joint() {
        let mut r = JointRateLimiter::new(vec![1.0, 10.0]).unwrap();
        r.set_state(&[0.0, 0.0]);
        let out = r.update(&[1.0, -1.0], 0.01).unwrap().to_vec();
        assert_eq!(out, vec![0.01, -0.1]);
        assert!(r.update(&[1.0], 0.01).is_err());
    }
}
