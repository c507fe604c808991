//! Piecewise schedule of the spring/rope anchor `x_des(t)`: hold, move (lift or lower), release.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use rand::SeedableRng;

use crate::error::{config_at_least, config_finite3, config_range, finite, level, ForceError};
use crate::rng::{uniform_pair, ForceRng};

/// Time profile of a move phase, `s(τ)` for normalised time `τ ∈ [0, 1]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MoveProfile {
    /// Constant velocity: `s = τ`, `ds/dτ = 1`.
    Linear,
    /// Cubic smoothstep: `s = 3τ² − 2τ³`, zero velocity at both ends (default).
    #[default]
    Smooth,
}

impl MoveProfile {
    /// `(s, ds/dτ)` at normalised time `tau ∈ [0, 1]`.
    fn eval(self, tau: f64) -> (f64, f64) {
        match self {
            Self::Linear => (tau, 1.0),
            Self::Smooth => (tau * tau * (3.0 - 2.0 * tau), 6.0 * tau * (1.0 - tau)),
        }
    }
}

/// One phase of an [`AnchorSchedule`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Phase {
    /// Keep the anchor where it is, force active.
    Hold {
        /// Phase length (s).
        duration: f64,
    },
    /// Move the anchor by `displacement` over `duration` (lift: `+h·ẑ`, lower: `−h·ẑ`), force active.
    Move {
        /// Total displacement of the anchor (m), world frame.
        displacement: Vector3<f64>,
        /// Phase length (s); 0 makes the move a jump.
        duration: f64,
        /// Time profile.
        #[serde(default)]
        profile: MoveProfile,
    },
    /// The force is switched off (anchor released); the anchor stays where it is.
    Release {
        /// Phase length (s).
        duration: f64,
    },
}

impl Phase {
    /// A vertical lift by `height` over `duration` with the smooth profile.
    #[must_use]
    pub fn lift(height: f64, duration: f64) -> Self {
        Self::Move {
            displacement: Vector3::new(0.0, 0.0, height),
            duration,
            profile: MoveProfile::Smooth,
        }
    }

    /// A vertical lowering by `height` over `duration` with the smooth profile.
    #[must_use]
    pub fn lower(height: f64, duration: f64) -> Self {
        Self::lift(-height, duration)
    }

    /// Phase length (s).
    #[must_use]
    pub fn duration(&self) -> f64 {
        match *self {
            Self::Hold { duration } | Self::Move { duration, .. } | Self::Release { duration } => {
                duration
            }
        }
    }
}

/// Desired anchor state at one instant: `x_des`, `ẋ_des` and whether the force is engaged.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AnchorTarget {
    /// `x_des`, world frame (m).
    pub position: Vector3<f64>,
    /// `ẋ_des`, world frame (m/s).
    pub velocity: Vector3<f64>,
    /// `false` during a release phase: models return a zero wrench.
    pub active: bool,
}

impl AnchorTarget {
    /// A fixed, engaged anchor at `position`.
    #[must_use]
    pub fn fixed(position: Vector3<f64>) -> Self {
        Self {
            position,
            velocity: Vector3::zeros(),
            active: true,
        }
    }

    /// Returns an error naming the first non-finite field, if any.
    pub fn validate(&self) -> Result<(), ForceError> {
        crate::error::finite3("anchor.position", &self.position)?;
        crate::error::finite3("anchor.velocity", &self.velocity)
    }
}

/// Piecewise anchor schedule: starts at `start` and runs `phases` in order. After the last phase the final state
/// (position, and active unless the last phase is a release) persists; before `t = 0` the state at `t = 0` holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AnchorSchedule {
    /// Anchor position at `t = 0`, world frame (m).
    pub start: Vector3<f64>,
    /// Phases in order.
    pub phases: Vec<Phase>,
}

impl Default for AnchorSchedule {
    /// A 1 m-high anchor held forever (no phases).
    fn default() -> Self {
        Self {
            start: Vector3::new(0.0, 0.0, 1.0),
            phases: Vec::new(),
        }
    }
}

impl AnchorSchedule {
    /// Builds and validates a schedule.
    pub fn new(start: Vector3<f64>, phases: Vec<Phase>) -> Result<Self, ForceError> {
        let s = Self { start, phases };
        s.validate()?;
        Ok(s)
    }

    /// The suspension protocol: hold `hold_before`, lift by `height` over `lift_time`, hold `hold_time`, lower by
    /// `height` over `lower_time`, then release.
    pub fn suspension(
        start: Vector3<f64>,
        hold_before: f64,
        height: f64,
        lift_time: f64,
        hold_time: f64,
        lower_time: f64,
    ) -> Result<Self, ForceError> {
        Self::new(
            start,
            vec![
                Phase::Hold {
                    duration: hold_before,
                },
                Phase::lift(height, lift_time),
                Phase::Hold {
                    duration: hold_time,
                },
                Phase::lower(height, lower_time),
                Phase::Release { duration: 0.0 },
            ],
        )
    }

    /// Checks every number is finite and every duration is >= 0.
    pub fn validate(&self) -> Result<(), ForceError> {
        config_finite3("schedule.start", &self.start)?;
        for p in &self.phases {
            config_at_least("schedule.phase.duration", p.duration(), 0.0)?;
            if let Phase::Move { displacement, .. } = p {
                config_finite3("schedule.phase.displacement", displacement)?;
            }
        }
        Ok(())
    }

    /// Sum of the phase durations (s).
    #[must_use]
    pub fn total_duration(&self) -> f64 {
        self.phases.iter().map(Phase::duration).sum()
    }

    /// `x_des(t)`, `ẋ_des(t)` and the engaged flag at time `t` (s).
    /// The phases are validated on every call (their fields are public), so a hand-built schedule with a NaN gives an
    /// error, not a NaN target.
    pub fn at(&self, t: f64) -> Result<AnchorTarget, ForceError> {
        let t = finite("t", t)?.max(0.0);
        self.validate()?;
        let mut origin = self.start;
        let mut t0 = 0.0;
        let mut active = true;
        // Walk the phases, accumulating completed displacements.
        for phase in &self.phases {
            let d = phase.duration();
            let inside = t < t0 + d;
            match *phase {
                Phase::Hold { .. } => active = true,
                Phase::Release { .. } => active = false,
                Phase::Move {
                    displacement,
                    duration,
                    profile,
                } => {
                    active = true;
                    if inside {
                        // Interpolate along the move with the chosen profile.
                        let (s, ds) = profile.eval((t - t0) / duration);
                        return Ok(AnchorTarget {
                            position: origin + displacement * s,
                            velocity: displacement * (ds / duration),
                            active,
                        });
                    }
                    origin += displacement;
                }
            }
            if inside {
                break;
            }
            t0 += d;
        }
        Ok(AnchorTarget {
            position: origin,
            velocity: Vector3::zeros(),
            active,
        })
    }
}

/// Ranges for drawing a randomised suspension schedule per episode (hold, lift by `h`, hold, lower by `h`, release),
/// so lifting, hanging and setting-down vary in timing and tension. HAFO does not publish its schedule: the defaults
/// are our choice. With the default spring (k = 200 N/m) a lift by `h` adds up to `200·h` N, so heights above
/// ≈ 1.72 m carry the whole 35 kg G1.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SuspensionRanges {
    /// Offset of the anchor's start from the given start point (m), e.g. zero to start at the attachment point.
    pub start_offset: Vector3<f64>,
    /// Initial hold (s).
    pub hold_before_s: (f64, f64),
    /// Lift height `h` (m), scaled by the curriculum level.
    pub height_m: (f64, f64),
    /// Lift duration (s).
    pub lift_s: (f64, f64),
    /// Hold at the top (s).
    pub hold_s: (f64, f64),
    /// Lowering duration (s).
    pub lower_s: (f64, f64),
}

impl Default for SuspensionRanges {
    fn default() -> Self {
        Self {
            start_offset: Vector3::zeros(),
            hold_before_s: (0.0, 2.0),
            height_m: (0.0, 2.0),
            lift_s: (1.0, 3.0),
            hold_s: (1.0, 5.0),
            lower_s: (1.0, 3.0),
        }
    }
}

/// Seeded sampler of [`AnchorSchedule::suspension`] schedules from [`SuspensionRanges`].
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ScheduleSampler {
    ranges: SuspensionRanges,
    rng: ForceRng,
}

impl ScheduleSampler {
    /// Validates the ranges (all finite, non-negative, min <= max).
    pub fn new(ranges: SuspensionRanges, seed: u64) -> Result<Self, ForceError> {
        config_finite3("suspension.start_offset", &ranges.start_offset)?;
        config_range("suspension.hold_before_s", ranges.hold_before_s, 0.0)?;
        config_range("suspension.height_m", ranges.height_m, 0.0)?;
        config_range("suspension.lift_s", ranges.lift_s, 0.0)?;
        config_range("suspension.hold_s", ranges.hold_s, 0.0)?;
        config_range("suspension.lower_s", ranges.lower_s, 0.0)?;
        Ok(Self {
            ranges,
            rng: ForceRng::seed_from_u64(seed),
        })
    }

    /// Draws a schedule starting at `start + start_offset`, with the height scaled by `level ∈ [0, 1]`.
    pub fn sample(
        &mut self,
        start: Vector3<f64>,
        level_value: f64,
    ) -> Result<AnchorSchedule, ForceError> {
        crate::error::finite3("suspension.start", &start)?;
        let s = level(level_value)?;
        let r = self.ranges;
        let hold_before = uniform_pair(&mut self.rng, r.hold_before_s);
        let height = uniform_pair(&mut self.rng, r.height_m) * s;
        let lift = uniform_pair(&mut self.rng, r.lift_s);
        let hold = uniform_pair(&mut self.rng, r.hold_s);
        let lower = uniform_pair(&mut self.rng, r.lower_s);
        AnchorSchedule::suspension(
            start + r.start_offset,
            hold_before,
            height,
            lift,
            hold,
            lower,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn protocol() -> AnchorSchedule {
        // hold 1 s, lift 0.5 m over 2 s, hold 3 s, lower over 2 s, release.
        AnchorSchedule::suspension(Vector3::new(0.0, 0.0, 1.0), 1.0, 0.5, 2.0, 3.0, 2.0).unwrap()
    }

    #[test]
    fn suspension_protocol_values() {
        let s = protocol();
        assert_eq!(s.total_duration(), 8.0);
        let a = s.at(0.5).unwrap();
        assert_eq!(a.position, Vector3::new(0.0, 0.0, 1.0));
        assert!(a.active);
        // Mid-lift (τ = 0.5): s = 0.5, ds/dτ = 1.5 → ż = 0.5·1.5/2 = 0.375 m/s.
        let m = s.at(2.0).unwrap();
        assert!((m.position.z - 1.25).abs() < 1e-12);
        assert!((m.velocity.z - 0.375).abs() < 1e-12);
        // Quarter-lift (τ = 0.25): s = 3/16 − 2/64 = 0.15625.
        assert!((s.at(1.5).unwrap().position.z - (1.0 + 0.5 * 0.15625)).abs() < 1e-12);
        // Holding at the top.
        let h = s.at(4.0).unwrap();
        assert!((h.position.z - 1.5).abs() < 1e-12 && h.velocity.norm() == 0.0 && h.active);
        // Mid-lower: going down.
        let l = s.at(7.0).unwrap();
        assert!((l.position.z - 1.25).abs() < 1e-12 && (l.velocity.z + 0.375).abs() < 1e-12);
        // Released at the start height.
        let r = s.at(100.0).unwrap();
        assert!(!r.active && (r.position.z - 1.0).abs() < 1e-12);
        // Before t = 0 the initial state holds.
        assert_eq!(s.at(-3.0).unwrap(), s.at(0.0).unwrap());
    }

    #[test]
    fn linear_move_and_jump() {
        let s = AnchorSchedule::new(
            Vector3::zeros(),
            vec![
                Phase::Move {
                    displacement: Vector3::new(2.0, 0.0, 0.0),
                    duration: 4.0,
                    profile: MoveProfile::Linear,
                },
                Phase::Move {
                    displacement: Vector3::new(0.0, 1.0, 0.0),
                    duration: 0.0,
                    profile: MoveProfile::Linear,
                },
            ],
        )
        .unwrap();
        let a = s.at(1.0).unwrap();
        assert!((a.position.x - 0.5).abs() < 1e-12 && (a.velocity.x - 0.5).abs() < 1e-12);
        let b = s.at(4.0).unwrap();
        assert_eq!(b.position, Vector3::new(2.0, 1.0, 0.0));
        assert_eq!(b.velocity, Vector3::zeros());
        assert!(b.active);
    }

    #[test]
    fn bad_inputs_are_errors() {
        assert!(matches!(
            protocol().at(f64::NAN),
            Err(ForceError::NonFinite { quantity: "t", .. })
        ));
        // A hand-built schedule with a NaN displacement is caught at evaluation.
        let mut hand_built = protocol();
        hand_built.phases[1] = Phase::lift(f64::NAN, 1.0);
        assert!(hand_built.at(0.5).is_err());
        let bad = AnchorSchedule::new(Vector3::zeros(), vec![Phase::Hold { duration: -1.0 }]);
        assert!(matches!(bad, Err(ForceError::InvalidConfig { .. })));
    }

    #[test]
    fn sampler_draws_within_ranges() {
        let ranges = SuspensionRanges {
            height_m: (1.0, 2.0),
            ..Default::default()
        };
        let mut a = ScheduleSampler::new(ranges, 3).unwrap();
        let mut b = ScheduleSampler::new(ranges, 3).unwrap();
        for _ in 0..50 {
            let s = a.sample(Vector3::new(0.0, 0.0, 0.7), 0.5).unwrap();
            assert_eq!(s, b.sample(Vector3::new(0.0, 0.0, 0.7), 0.5).unwrap());
            // Phase 1 is the lift: height in [0.5, 1.0] after the 0.5 level.
            match s.phases[1] {
                Phase::Move {
                    displacement,
                    duration,
                    ..
                } => {
                    assert!(
                        (0.5..=1.0).contains(&displacement.z) && (1.0..=3.0).contains(&duration)
                    );
                }
                other => panic!("expected a lift, got {other:?}"),
            }
            assert!(!s.at(1e3).unwrap().active);
        }
        assert!(a.sample(Vector3::zeros(), 2.0).is_err());
    }

    #[test]
    fn serde_roundtrip() {
        let s = protocol();
        let json = serde_json::to_string(&s).unwrap();
        assert!(json.contains("\"kind\":\"move\""));
        let back: AnchorSchedule = serde_json::from_str(&json).unwrap();
        assert_eq!(back, s);
    }
}
