//! Pushes (legged_gym-style velocity impulses) and thrusts (force pulses from 8 horizontal directions), with the
//! paper's thrust-test ramp protocol.

use std::f64::consts::FRAC_PI_4;

use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};

use crate::body::{BodyState, Wrench};
use crate::error::{
    config_at_least, config_finite3, config_positive, config_range, finite, level, time_step,
    ForceError,
};
use crate::rng::{uniform, uniform_pair, ForceRng};

/// Velocity-push configuration. Defaults: FALCON's DR values (interval U(5, 16) s, up to 1.0 m/s), replace mode.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct VelocityPushConfig {
    /// Range of the time between pushes (s); equal ends give legged_gym's fixed interval.
    pub interval_s: (f64, f64),
    /// Maximum horizontal speed `v_max` (m/s); each of v_x, v_y is drawn from `U(−v_max, v_max)·level`.
    pub max_linear_xy: f64,
    /// Maximum angular speed per axis (rad/s), drawn like the linear part; 0 disables it.
    pub max_angular: f64,
    /// `true`: the drawn velocity replaces the current horizontal velocity (legged_gym); `false`: it is added.
    pub replace: bool,
}

impl Default for VelocityPushConfig {
    fn default() -> Self {
        Self {
            interval_s: (5.0, 16.0),
            max_linear_xy: 1.0,
            max_angular: 0.0,
            replace: true,
        }
    }
}

/// A velocity change to apply to the pushed body, world frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct VelocityChange {
    /// Δv of the body origin (m/s); `z` is always 0.
    pub linear: Vector3<f64>,
    /// Δω (rad/s).
    pub angular: Vector3<f64>,
}

/// Random velocity impulses: at random intervals the horizontal velocity is set to (or incremented by) a uniform draw.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct VelocityPush {
    config: VelocityPushConfig,
    rng: ForceRng,
    until_push: f64,
}

impl VelocityPush {
    /// A seeded push generator; the first push comes after one drawn interval.
    pub fn new(config: VelocityPushConfig, seed: u64) -> Result<Self, ForceError> {
        config_range("push.interval_s", config.interval_s, 0.0)?;
        config_positive("push.interval_s", config.interval_s.0)?;
        config_at_least("push.max_linear_xy", config.max_linear_xy, 0.0)?;
        config_at_least("push.max_angular", config.max_angular, 0.0)?;
        let mut rng = ForceRng::seed_from_u64(seed);
        let until_push = uniform_pair(&mut rng, config.interval_s);
        Ok(Self {
            config,
            rng,
            until_push,
        })
    }

    /// Restarts the interval timer (call at episode reset).
    pub fn reset(&mut self) {
        self.until_push = uniform_pair(&mut self.rng, self.config.interval_s);
    }

    /// Seconds until the next push.
    #[must_use]
    pub fn time_to_next(&self) -> f64 {
        self.until_push
    }

    /// Advances by `dt`; returns the velocity change when a push falls in this step.
    pub fn step(
        &mut self,
        dt: f64,
        level_value: f64,
        body: &BodyState,
    ) -> Result<Option<VelocityChange>, ForceError> {
        let dt = time_step(dt)?;
        let s = level(level_value)?;
        body.validate()?;
        self.until_push -= dt;
        if self.until_push > 0.0 {
            return Ok(None);
        }
        self.until_push += uniform_pair(&mut self.rng, self.config.interval_s);
        // Draw the new horizontal velocity (and optional angular kick).
        let c = self.config;
        let vx = uniform(&mut self.rng, -c.max_linear_xy, c.max_linear_xy) * s;
        let vy = uniform(&mut self.rng, -c.max_linear_xy, c.max_linear_xy) * s;
        let angular =
            Vector3::from_fn(|_, _| uniform(&mut self.rng, -c.max_angular, c.max_angular) * s);
        let target = Vector3::new(vx, vy, 0.0);
        let linear = if c.replace {
            target - Vector3::new(body.linear_velocity.x, body.linear_velocity.y, 0.0)
        } else {
            target
        };
        Ok(Some(VelocityChange { linear, angular }))
    }
}

/// One of the 8 horizontal directions, `k · 45°` from +x towards +y (0 = +x forward, 2 = +y left, 4 = −x, 6 = −y).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(try_from = "u8", into = "u8")]
pub struct Direction8(u8);

impl Direction8 {
    /// All 8 directions in order.
    pub const ALL: [Direction8; 8] = [
        Direction8(0),
        Direction8(1),
        Direction8(2),
        Direction8(3),
        Direction8(4),
        Direction8(5),
        Direction8(6),
        Direction8(7),
    ];

    /// Direction `k`, for `k < 8`.
    pub fn new(k: u8) -> Result<Self, ForceError> {
        if k < 8 {
            Ok(Self(k))
        } else {
            Err(ForceError::InvalidConfig {
                field: "direction",
                value: f64::from(k),
                reason: "direction index must be 0..=7",
            })
        }
    }

    /// The index `k`.
    #[must_use]
    pub fn index(self) -> u8 {
        self.0
    }

    /// Angle `k·π/4` (rad).
    #[must_use]
    pub fn angle(self) -> f64 {
        f64::from(self.0) * FRAC_PI_4
    }

    /// Unit vector `(cos θ, sin θ, 0)` in the chosen frame.
    #[must_use]
    pub fn unit(self) -> Vector3<f64> {
        let a = self.angle();
        Vector3::new(a.cos(), a.sin(), 0.0)
    }
}

impl TryFrom<u8> for Direction8 {
    type Error = ForceError;
    fn try_from(k: u8) -> Result<Self, ForceError> {
        Self::new(k)
    }
}

impl From<Direction8> for u8 {
    fn from(d: Direction8) -> u8 {
        d.0
    }
}

/// Frame in which a thrust direction is expressed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ThrustFrame {
    /// World axes.
    World,
    /// The body's heading frame (world z, x = horizontal projection of the body x axis): "longitudinal" = 0/4,
    /// "lateral" = 2/6 (default).
    #[default]
    Heading,
}

/// Time profile of a thrust.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum ThrustProfile {
    /// On from the start time onwards.
    Constant,
    /// On for `duration` seconds (paper: 0.2 s and 1 s).
    Pulse {
        /// Pulse length (s).
        duration: f64,
    },
}

/// A horizontal force pulse `F(t) = M û` while `start <= t < start + duration` (or forever if constant).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Thrust {
    /// Magnitude `M` (N).
    pub magnitude: f64,
    /// Direction.
    pub direction: Direction8,
    /// Frame of the direction.
    pub frame: ThrustFrame,
    /// Profile.
    pub profile: ThrustProfile,
    /// Onset time (s).
    pub start_time: f64,
    /// Application point in body coordinates (m).
    pub offset: Vector3<f64>,
}

impl Thrust {
    /// Checks the numbers.
    pub fn validate(&self) -> Result<(), ForceError> {
        config_at_least("thrust.magnitude", self.magnitude, 0.0)?;
        crate::error::finite("thrust.start_time", self.start_time)?;
        config_finite3("thrust.offset", &self.offset)?;
        if let ThrustProfile::Pulse { duration } = self.profile {
            config_at_least("thrust.duration", duration, 0.0)?;
        }
        Ok(())
    }

    /// `true` while the thrust acts at time `t`.
    #[must_use]
    pub fn is_on(&self, t: f64) -> bool {
        match self.profile {
            ThrustProfile::Constant => t >= self.start_time,
            ThrustProfile::Pulse { duration } => {
                t >= self.start_time && t < self.start_time + duration
            }
        }
    }

    /// World-frame force direction for `body`.
    #[must_use]
    pub fn world_direction(&self, body: &BodyState) -> Vector3<f64> {
        let u = self.direction.unit();
        match self.frame {
            ThrustFrame::World => u,
            ThrustFrame::Heading => {
                // Yaw of the body x axis; a vertical x axis has no heading and falls back to world axes.
                let x = body.orientation * Vector3::x();
                let h = x.x.hypot(x.y);
                if h < 1e-9 {
                    return u;
                }
                let (c, s) = (x.x / h, x.y / h);
                Vector3::new(c * u.x - s * u.y, s * u.x + c * u.y, 0.0)
            }
        }
    }

    /// The wrench at time `t` (zero force, at the same point, when off). The thrust's own fields are validated too,
    /// since they are public.
    pub fn wrench(&self, t: f64, body: &BodyState) -> Result<Wrench, ForceError> {
        finite("t", t)?;
        self.validate()?;
        body.validate()?;
        let point = body.point(&self.offset);
        if !self.is_on(t) {
            return Ok(Wrench::zero(point));
        }
        Ok(Wrench::force_at(
            self.world_direction(body) * self.magnitude,
            point,
        ))
    }
}

/// Random-thrust configuration for training. Defaults: one pulse every U(4, 8) s, length 0.2 s or 1 s (the paper's
/// test pulses), up to 250 N (the paper's Fig. 3 thrust), at the body origin. HAFO does not publish its training
/// thrust distribution: these are our choice.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct RandomThrustConfig {
    /// Range of the time between pulse onsets (s).
    pub interval_s: (f64, f64),
    /// Pulse lengths to choose from uniformly (s).
    pub durations_s: Vec<f64>,
    /// Magnitude range (N), scaled by the curriculum level.
    pub magnitude: (f64, f64),
    /// Frame of the directions.
    pub frame: ThrustFrame,
    /// Application offset range in body coordinates (m): each component uniform between the two corners.
    pub offset_min: Vector3<f64>,
    /// See `offset_min`.
    pub offset_max: Vector3<f64>,
    /// Largest impulse of one pulse (N·s): a drawn magnitude is cut to `max_impulse_ns / duration`, so a long
    /// pulse is not as strong as a short one (`None`: no cut). The paper's Fig. 3e-f thrust, 250 N for 0.2 s,
    /// is 50 N·s.
    pub max_impulse_ns: Option<f64>,
}

impl Default for RandomThrustConfig {
    fn default() -> Self {
        Self {
            interval_s: (4.0, 8.0),
            durations_s: vec![0.2, 1.0],
            magnitude: (0.0, 250.0),
            frame: ThrustFrame::Heading,
            offset_min: Vector3::zeros(),
            offset_max: Vector3::zeros(),
            max_impulse_ns: None,
        }
    }
}

/// Random force pulses from random directions of the 8, at random intervals.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RandomThrust {
    config: RandomThrustConfig,
    rng: ForceRng,
    time: f64,
    current: Thrust,
    next_onset: f64,
}

impl RandomThrust {
    /// A seeded generator; the first pulse starts after one drawn interval.
    pub fn new(config: RandomThrustConfig, seed: u64) -> Result<Self, ForceError> {
        config_range("random_thrust.interval_s", config.interval_s, 0.0)?;
        config_positive("random_thrust.interval_s", config.interval_s.0)?;
        if config.durations_s.is_empty() {
            return Err(ForceError::Dimension {
                quantity: "random_thrust.durations_s",
                expected: 1,
                got: 0,
            });
        }
        for d in &config.durations_s {
            config_at_least("random_thrust.durations_s", *d, 0.0)?;
        }
        config_range("random_thrust.magnitude", config.magnitude, 0.0)?;
        config_finite3("random_thrust.offset_min", &config.offset_min)?;
        config_finite3("random_thrust.offset_max", &config.offset_max)?;
        if let Some(j) = config.max_impulse_ns {
            config_positive("random_thrust.max_impulse_ns", j)?;
        }
        let mut s = Self {
            current: Thrust {
                magnitude: 0.0,
                direction: Direction8(0),
                frame: config.frame,
                profile: ThrustProfile::Pulse { duration: 0.0 },
                start_time: 0.0,
                offset: Vector3::zeros(),
            },
            config,
            rng: ForceRng::seed_from_u64(seed),
            time: 0.0,
            next_onset: 0.0,
        };
        s.reset();
        Ok(s)
    }

    /// Restarts the clock and schedules the first pulse (call at episode reset).
    pub fn reset(&mut self) {
        self.time = 0.0;
        self.current.profile = ThrustProfile::Pulse { duration: 0.0 };
        self.next_onset = uniform_pair(&mut self.rng, self.config.interval_s);
    }

    /// The pulse currently scheduled or acting.
    #[must_use]
    pub fn current(&self) -> &Thrust {
        &self.current
    }

    /// Advances by `dt` and returns the wrench acting during the step that ends at the new time.
    pub fn step(
        &mut self,
        dt: f64,
        level_value: f64,
        body: &BodyState,
    ) -> Result<Wrench, ForceError> {
        let dt = time_step(dt)?;
        let s = level(level_value)?;
        body.validate()?;
        self.time += dt;
        // Start a new pulse when its onset time has come.
        if self.time >= self.next_onset {
            let c = &self.config;
            let k = self.rng.random_range(0..8u8);
            let d = c.durations_s[self.rng.random_range(0..c.durations_s.len())];
            let offset =
                Vector3::from_fn(|i, _| uniform(&mut self.rng, c.offset_min[i], c.offset_max[i]));
            let mut magnitude = uniform_pair(&mut self.rng, c.magnitude);
            if let Some(j) = c.max_impulse_ns {
                if d > 0.0 {
                    magnitude = magnitude.min(j / d);
                }
            }
            self.current = Thrust {
                magnitude: magnitude * s,
                direction: Direction8(k),
                frame: c.frame,
                profile: ThrustProfile::Pulse { duration: d },
                start_time: self.next_onset,
                offset,
            };
            self.next_onset += uniform_pair(&mut self.rng, self.config.interval_s).max(d);
        }
        self.current.wrench(self.time, body)
    }
}

/// The thrust-test protocol: for each direction, magnitudes `start, start + step, …, ≤ max` are tried in turn until
/// the user's trial reports a failure.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ThrustRampConfig {
    /// First magnitude (N).
    pub start: f64,
    /// Increment (N), > 0.
    pub step: f64,
    /// Last magnitude tried (N).
    pub max: f64,
    /// Profile of every trial thrust (paper: constant, or 1 s / 0.2 s pulses).
    pub profile: ThrustProfile,
    /// Frame of the directions.
    pub frame: ThrustFrame,
    /// Onset time of the thrust within a trial (s).
    pub start_time: f64,
    /// Application point in body coordinates (m).
    pub offset: Vector3<f64>,
}

impl Default for ThrustRampConfig {
    /// 10 N to 1000 N in 10 N steps, 1 s pulses in the heading frame, onset at 1 s, at the body origin.
    fn default() -> Self {
        Self {
            start: 10.0,
            step: 10.0,
            max: 1000.0,
            profile: ThrustProfile::Pulse { duration: 1.0 },
            frame: ThrustFrame::Heading,
            start_time: 1.0,
            offset: Vector3::zeros(),
        }
    }
}

/// Outcome of the ramp in one direction.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RampResult {
    /// Direction tested.
    pub direction: Direction8,
    /// Largest magnitude survived (N); 0 if the first trial failed.
    pub tolerated: f64,
    /// Magnitude of the first failing trial, `None` if every trial up to `max` survived.
    pub failed_at: Option<f64>,
    /// Number of trials run.
    pub trials: usize,
}

/// Runs the thrust-test ramp against a trial closure.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThrustRamp {
    config: ThrustRampConfig,
}

impl ThrustRamp {
    /// Validates the protocol (at most 10⁶ trials per direction).
    pub fn new(config: ThrustRampConfig) -> Result<Self, ForceError> {
        config_at_least("ramp.start", config.start, 0.0)?;
        config_positive("ramp.step", config.step)?;
        config_at_least("ramp.max", config.max, config.start)?;
        finite("ramp.start_time", config.start_time)?;
        if (config.max - config.start) / config.step > 1e6 {
            return Err(ForceError::InvalidConfig {
                field: "ramp.step",
                value: config.step,
                reason: "more than 10^6 trials per direction",
            });
        }
        let probe = Thrust {
            magnitude: config.start,
            direction: Direction8(0),
            frame: config.frame,
            profile: config.profile,
            start_time: config.start_time,
            offset: config.offset,
        };
        probe.validate()?;
        Ok(Self { config })
    }

    /// Ramps the magnitude in one direction. `trial` runs one episode under the given thrust and returns `true` when
    /// the robot failed (fell).
    pub fn run_direction<F: FnMut(&Thrust) -> bool>(
        &self,
        direction: Direction8,
        mut trial: F,
    ) -> RampResult {
        let c = self.config;
        let mut result = RampResult {
            direction,
            tolerated: 0.0,
            failed_at: None,
            trials: 0,
        };
        // Magnitudes are computed as start + i·step to avoid accumulating rounding.
        let n = ((c.max - c.start) / c.step + 1e-9).floor() as usize;
        for i in 0..=n {
            let thrust = Thrust {
                magnitude: c.start + c.step * i as f64,
                direction,
                frame: c.frame,
                profile: c.profile,
                start_time: c.start_time,
                offset: c.offset,
            };
            result.trials += 1;
            if trial(&thrust) {
                result.failed_at = Some(thrust.magnitude);
                break;
            }
            result.tolerated = thrust.magnitude;
        }
        result
    }

    /// Runs all 8 directions in order.
    pub fn run_all<F: FnMut(&Thrust) -> bool>(&self, mut trial: F) -> [RampResult; 8] {
        Direction8::ALL.map(|d| self.run_direction(d, &mut trial))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::UnitQuaternion;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn push_replaces_horizontal_velocity() {
        let cfg = VelocityPushConfig {
            interval_s: (1.0, 1.0),
            max_linear_xy: 1.5,
            ..Default::default()
        };
        let mut p = VelocityPush::new(cfg, 3).unwrap();
        let body = BodyState {
            linear_velocity: Vector3::new(0.4, -0.2, 0.3),
            ..Default::default()
        };
        let mut pushes = Vec::new();
        // 5 s at 0.02 s per step: pushes at 1, 2, 3, 4, 5 s.
        for _ in 0..250 {
            if let Some(dv) = p.step(0.02, 1.0, &body).unwrap() {
                pushes.push(dv);
            }
        }
        assert_eq!(pushes.len(), 5);
        for dv in pushes {
            let new_v = body.linear_velocity + dv.linear;
            assert!(new_v.x.abs() <= 1.5 && new_v.y.abs() <= 1.5);
            // Vertical velocity untouched.
            assert_eq!(dv.linear.z, 0.0);
            assert_eq!(new_v.z, 0.3);
            assert_eq!(dv.angular, Vector3::zeros());
        }
        // Level 0 with replace mode stops the body horizontally.
        let mut p = VelocityPush::new(cfg, 3).unwrap();
        let dv = (0..50)
            .find_map(|_| p.step(0.02, 0.0, &body).unwrap())
            .unwrap();
        assert_eq!(dv.linear, Vector3::new(-0.4, 0.2, 0.0));
    }

    #[test]
    fn directions_and_heading_frame() {
        let d2 = Direction8::new(2).unwrap();
        assert!((d2.unit() - Vector3::y()).norm() < 1e-12);
        let d1 = Direction8::new(1).unwrap();
        assert!((d1.unit() - Vector3::new(0.5f64.sqrt(), 0.5f64.sqrt(), 0.0)).norm() < 1e-12);
        assert!(Direction8::new(8).is_err());
        // Robot yawed +90°: its forward (direction 0) is world +y, its left (2) is world −x.
        let body = BodyState {
            orientation: UnitQuaternion::from_axis_angle(&Vector3::z_axis(), FRAC_PI_2),
            ..Default::default()
        };
        let t = Thrust {
            magnitude: 250.0,
            direction: Direction8::new(0).unwrap(),
            frame: ThrustFrame::Heading,
            profile: ThrustProfile::Pulse { duration: 0.2 },
            start_time: 1.0,
            offset: Vector3::new(0.0, 0.0, 0.1),
        };
        assert!((t.world_direction(&body) - Vector3::y()).norm() < 1e-12);
        let left = Thrust { direction: d2, ..t };
        assert!((left.world_direction(&body) + Vector3::x()).norm() < 1e-12);
        // Pulse timing: off before 1 s, on in [1, 1.2), off after.
        assert_eq!(t.wrench(0.99, &body).unwrap().force, Vector3::zeros());
        let on = t.wrench(1.1, &body).unwrap();
        assert!((on.force - Vector3::new(0.0, 250.0, 0.0)).norm() < 1e-9);
        assert_eq!(on.point, Vector3::new(0.0, 0.0, 0.1));
        assert_eq!(t.wrench(1.2, &body).unwrap().force, Vector3::zeros());
        let nan = Thrust {
            magnitude: f64::NAN,
            ..t
        };
        assert!(nan.wrench(1.1, &body).is_err());
        let world = Thrust {
            frame: ThrustFrame::World,
            profile: ThrustProfile::Constant,
            ..t
        };
        assert!(
            (world.wrench(50.0, &body).unwrap().force - Vector3::new(250.0, 0.0, 0.0)).norm()
                < 1e-9
        );
    }

    #[test]
    fn random_thrust_pulses_have_chosen_lengths() {
        let cfg = RandomThrustConfig {
            interval_s: (2.0, 2.0),
            durations_s: vec![0.2],
            magnitude: (100.0, 100.0),
            ..Default::default()
        };
        let mut r = RandomThrust::new(cfg, 1).unwrap();
        let body = BodyState::default();
        // 0.01 s steps over 10 s: onsets at 2, 4, 6, 8, 10 s, each 0.2 s = 20 steps at 50 N (level 0.5).
        let mut on_steps = 0;
        for _ in 0..1000 {
            let w = r.step(0.01, 0.5, &body).unwrap();
            let m = w.force.norm();
            assert!(m == 0.0 || (m - 50.0).abs() < 1e-9, "{m}");
            if m > 0.0 {
                on_steps += 1;
            }
        }
        assert!((70..=110).contains(&on_steps), "{on_steps}");
    }

    #[test]
    fn ramp_finds_threshold() {
        let ramp = ThrustRamp::new(ThrustRampConfig {
            start: 50.0,
            step: 25.0,
            max: 400.0,
            ..Default::default()
        })
        .unwrap();
        // The "robot" falls when the magnitude reaches 200 N, or 100 N in direction 2.
        let results = ramp.run_all(|t| {
            t.magnitude
                >= if t.direction.index() == 2 {
                    100.0
                } else {
                    200.0
                }
        });
        assert_eq!(results[0].tolerated, 175.0);
        assert_eq!(results[0].failed_at, Some(200.0));
        assert_eq!(results[0].trials, 7);
        assert_eq!(results[2].tolerated, 75.0);
        // Never failing runs to max.
        let all = ramp.run_direction(Direction8::new(5).unwrap(), |_| false);
        assert_eq!(
            (all.tolerated, all.failed_at, all.trials),
            (400.0, None, 15)
        );
        // Failing at once tolerates nothing.
        let none = ramp.run_direction(Direction8::new(5).unwrap(), |_| true);
        assert_eq!(
            (none.tolerated, none.failed_at, none.trials),
            (0.0, Some(50.0), 1)
        );
        assert!(ThrustRamp::new(ThrustRampConfig {
            step: 0.0,
            ..Default::default()
        })
        .is_err());
    }
}
