//! Random arm reference trajectories: sums of sinusoids per joint, inside the joint limits by construction.
//!
//! This replaces HAFO's motion-capture arm data (AMASS-style clips), which is not available offline.

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::config::ReferenceConfig;

/// One joint's trajectory `c + Σₖ Aₖ sin(2π fₖ t + φₖ)`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct JointWave {
    centre: f64,
    /// (amplitude, angular frequency 2πf, phase) per sinusoid.
    terms: Vec<(f64, f64, f64)>,
}

/// The arm reference of one environment for one episode.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ArmReference {
    joints: Vec<JointWave>,
}

impl ArmReference {
    /// Draws a trajectory for joints with the given defaults and limits (same length).
    pub fn sample(
        cfg: &ReferenceConfig,
        default: &[f64],
        lower: &[f64],
        upper: &[f64],
        rng: &mut ChaCha8Rng,
    ) -> Self {
        let fixed = rng.random_bool(cfg.static_probability);
        let joints = default
            .iter()
            .zip(lower.iter().zip(upper))
            .map(|(&d, (&lo, &hi))| {
                // Shrunk limits and a centre between the default pose and a uniform draw.
                let m = cfg.limit_margin * (hi - lo);
                let (lo, hi) = (lo + m, hi - m);
                let d = d.clamp(lo, hi);
                let u = lo + (hi - lo) * rng.random::<f64>();
                let centre = d + cfg.centre_spread * (u - d);
                // Amplitudes share the distance to the nearer limit.
                let room = (centre - lo).min(hi - centre).max(0.0) * cfg.amplitude_fraction;
                let n = cfg.sinusoids.max(1);
                let terms = (0..cfg.sinusoids)
                    .map(|_| {
                        let a = room * rng.random::<f64>() / n as f64;
                        let f = cfg.frequency_hz.0
                            + (cfg.frequency_hz.1 - cfg.frequency_hz.0) * rng.random::<f64>();
                        let phase = std::f64::consts::TAU * rng.random::<f64>();
                        let a = if fixed { 0.0 } else { a };
                        (a, std::f64::consts::TAU * f, phase)
                    })
                    .collect();
                JointWave { centre, terms }
            })
            .collect();
        Self { joints }
    }

    /// Number of joints.
    #[must_use]
    pub fn len(&self) -> usize {
        self.joints.len()
    }

    /// True when there is no joint.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.joints.is_empty()
    }

    /// Reference positions at time `t` into `out`.
    pub fn position(&self, t: f64, out: &mut [f64]) {
        for (o, j) in out.iter_mut().zip(&self.joints) {
            *o = j.centre
                + j.terms
                    .iter()
                    .map(|&(a, w, p)| a * (w * t + p).sin())
                    .sum::<f64>();
        }
    }

    /// Reference velocities at time `t` into `out`.
    pub fn velocity(&self, t: f64, out: &mut [f64]) {
        for (o, j) in out.iter_mut().zip(&self.joints) {
            *o = j
                .terms
                .iter()
                .map(|&(a, w, p)| a * w * (w * t + p).cos())
                .sum::<f64>();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn stays_within_shrunk_limits_and_is_smooth() {
        let cfg = ReferenceConfig {
            static_probability: 0.0,
            amplitude_fraction: 1.0,
            ..ReferenceConfig::default()
        };
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let lo = [-1.0, -0.5, 0.0];
        let hi = [1.0, 2.0, 0.3];
        let r = ArmReference::sample(&cfg, &[0.0, 0.0, 0.1], &lo, &hi, &mut rng);
        let mut q = [0.0; 3];
        let mut prev = [f64::NAN; 3];
        for k in 0..2000 {
            r.position(k as f64 * 0.02, &mut q);
            for j in 0..3 {
                let m = cfg.limit_margin * (hi[j] - lo[j]);
                assert!(q[j] >= lo[j] + m - 1e-12 && q[j] <= hi[j] - m + 1e-12);
                if k > 0 {
                    // |dq| ≤ Σ A·ω·dt with ω ≤ 2π·0.5.
                    assert!((q[j] - prev[j]).abs() < 0.1);
                }
            }
            prev = q;
        }
    }

    #[test]
    fn velocity_is_the_derivative_of_position() {
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let cfg = ReferenceConfig {
            static_probability: 0.0,
            ..ReferenceConfig::default()
        };
        let r = ArmReference::sample(&cfg, &[0.2], &[-2.0], &[2.0], &mut rng);
        let (mut a, mut b, mut v) = ([0.0], [0.0], [0.0]);
        let h = 1e-6;
        r.position(1.3 - h, &mut a);
        r.position(1.3 + h, &mut b);
        r.velocity(1.3, &mut v);
        assert!(((b[0] - a[0]) / (2.0 * h) - v[0]).abs() < 1e-6);
    }

    #[test]
    fn static_reference_holds_still() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let cfg = ReferenceConfig {
            static_probability: 1.0,
            ..ReferenceConfig::default()
        };
        let r = ArmReference::sample(&cfg, &[0.0, 0.1], &[-1.0, -1.0], &[1.0, 1.0], &mut rng);
        let (mut a, mut b) = ([0.0; 2], [0.0; 2]);
        r.position(0.0, &mut a);
        r.position(7.0, &mut b);
        assert_eq!(a, b);
    }
}
