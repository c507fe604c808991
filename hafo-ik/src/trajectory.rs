//! A built-in operator stream: both hands tracing a figure-eight.

use crate::stream::HandPoseSample;
use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

/// Both wrists trace a lemniscate of Gerono in the frontal (y-z) plane around their centre poses,
/// mirrored left/right, while the wrist rolls and pitches gently.
///
/// Offset of the left hand at time t (ω = 2π / period): `y = a sin ωt`, `z = (a/2) sin 2ωt`,
/// `x = (a/4) cos ωt`; the right hand mirrors `y`. Orientation: roll `r sin ωt` then pitch
/// `(r/2) sin 2ωt` applied on the centre orientation (operator-frame axes).
#[derive(Debug, Clone, PartialEq)]
pub struct FigureEight {
    /// Centre poses (left, right), operator frame.
    pub centres: [Isometry3<f64>; 2],
    /// Amplitude `a` (m).
    pub amplitude: f64,
    /// Rotation amplitude `r` (rad).
    pub rotation_amplitude: f64,
    /// Period (s).
    pub period: f64,
}

impl FigureEight {
    /// A figure-eight around `centres` with a 0.08 m amplitude, 0.25 rad rotation amplitude, 4 s period.
    pub fn new(centres: [Isometry3<f64>; 2]) -> Self {
        Self {
            centres,
            amplitude: 0.08,
            rotation_amplitude: 0.25,
            period: 4.0,
        }
    }

    /// The sample at time `t` (s).
    pub fn sample(&self, t: f64) -> HandPoseSample {
        let w = std::f64::consts::TAU / self.period;
        let (s1, c1) = (w * t).sin_cos();
        let s2 = (2.0 * w * t).sin();
        let a = self.amplitude;
        let r = self.rotation_amplitude;
        let pose = |centre: &Isometry3<f64>, mirror: f64| {
            let offset = Vector3::new(0.25 * a * c1, mirror * a * s1, 0.5 * a * s2);
            let turn = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), mirror * r * s1)
                * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), 0.5 * r * s2);
            Isometry3::from_parts(
                Translation3::from(centre.translation.vector + offset),
                turn * centre.rotation,
            )
        };
        HandPoseSample {
            time: t,
            left: pose(&self.centres[0], 1.0),
            right: pose(&self.centres[1], -1.0),
        }
    }

    /// `count` samples spaced `dt` seconds apart, starting at t = 0.
    pub fn samples(&self, count: usize, dt: f64) -> Vec<HandPoseSample> {
        (0..count).map(|k| self.sample(k as f64 * dt)).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn starts_near_centre_and_is_periodic_and_smooth() {
        let centre = Isometry3::translation(0.3, 0.2, 0.1);
        let fig = FigureEight::new([centre, centre]);
        let s0 = fig.sample(0.0);
        assert!((s0.left.translation.vector - Vector3::new(0.32, 0.2, 0.1)).norm() < 1e-12);
        let sp = fig.sample(fig.period);
        assert!((sp.right.translation.vector - s0.right.translation.vector).norm() < 1e-12);
        // Speed bound: |d offset/dt| ≤ ω a (1/4 + 1 + 1) for the position.
        let dt = 0.001;
        let bound = std::f64::consts::TAU / fig.period * fig.amplitude * 2.25 * dt;
        for k in 0..4000 {
            let (a, b) = (fig.sample(k as f64 * dt), fig.sample((k + 1) as f64 * dt));
            assert!((a.left.translation.vector - b.left.translation.vector).norm() <= bound);
        }
        assert!(s0.left.rotation.angle() < 1e-12);
    }
}
