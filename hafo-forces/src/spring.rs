//! The virtual spring-damper of HAFO (paper Eq. 4) and its tension-only rope variant.

use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

use crate::body::{BodyState, Wrench};
use crate::error::{config_at_least, config_finite3, config_positive, ForceError};
use crate::schedule::AnchorTarget;

/// Spring-damper configuration. Defaults: Unitree's ElasticBand (k = 200 N/m, c = 100 N·s/m per axis), attached at
/// the body origin, no force cap. HAFO does not publish its gains.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SpringDamperConfig {
    /// Per-axis stiffness `K_p` (N/m), world axes; each >= 0.
    pub stiffness: Vector3<f64>,
    /// Per-axis damping `K_d` (N·s/m), world axes; each >= 0.
    pub damping: Vector3<f64>,
    /// Attachment point in body coordinates (m).
    pub attach_offset: Vector3<f64>,
    /// If set, the total force is scaled down to at most this magnitude (N).
    pub max_force: Option<f64>,
}

impl Default for SpringDamperConfig {
    fn default() -> Self {
        Self {
            stiffness: Vector3::repeat(200.0),
            damping: Vector3::repeat(100.0),
            attach_offset: Vector3::zeros(),
            max_force: None,
        }
    }
}

/// Result of a spring-damper or rope evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SpringOutput {
    /// Total force at the attachment point (torque about that point is zero).
    pub wrench: Wrench,
    /// Stiffness part of the force (N), after any cap.
    pub spring_force: Vector3<f64>,
    /// Damping part of the force (N), after any cap.
    pub damper_force: Vector3<f64>,
}

impl SpringOutput {
    /// `‖F‖`, the magnitude the rewards' spring indicator `I(‖F_spring‖)` looks at.
    #[must_use]
    pub fn magnitude(&self) -> f64 {
        self.wrench.force.norm()
    }

    fn zero(point: Vector3<f64>) -> Self {
        Self {
            wrench: Wrench::zero(point),
            spring_force: Vector3::zeros(),
            damper_force: Vector3::zeros(),
        }
    }
}

/// Scales `parts` together so their sum has norm at most `cap`.
fn cap_parts(a: Vector3<f64>, b: Vector3<f64>, cap: Option<f64>) -> (Vector3<f64>, Vector3<f64>) {
    match cap {
        Some(c) if (a + b).norm() > c => {
            let k = c / (a + b).norm();
            (a * k, b * k)
        }
        _ => (a, b),
    }
}

/// Virtual spring-damper `F = K_p (x_des − x) + K_d (ẋ_des − ẋ)` at a body point (paper Eq. 4, the force side of
/// `m ẍ = F + f_ext`). `x` is the attachment point, `ẋ = v + ω × r` its velocity.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SpringDamper {
    config: SpringDamperConfig,
}

impl SpringDamper {
    /// Validates the configuration.
    pub fn new(config: SpringDamperConfig) -> Result<Self, ForceError> {
        for k in config.stiffness.iter() {
            config_at_least("spring.stiffness", *k, 0.0)?;
        }
        for c in config.damping.iter() {
            config_at_least("spring.damping", *c, 0.0)?;
        }
        config_finite3("spring.attach_offset", &config.attach_offset)?;
        if let Some(m) = config.max_force {
            config_positive("spring.max_force", m)?;
        }
        Ok(Self { config })
    }

    /// The configuration.
    #[must_use]
    pub fn config(&self) -> &SpringDamperConfig {
        &self.config
    }

    /// Force on `body` towards the anchor `target`, at the configured attachment offset; zero when released.
    pub fn evaluate(
        &self,
        body: &BodyState,
        target: &AnchorTarget,
    ) -> Result<SpringOutput, ForceError> {
        self.evaluate_at(body, &self.config.attach_offset, target)
    }

    /// As [`SpringDamper::evaluate`] with the attachment point `offset` (body coordinates) given per call, e.g. drawn
    /// by a [`crate::PointSampler`] at each episode.
    pub fn evaluate_at(
        &self,
        body: &BodyState,
        offset: &Vector3<f64>,
        target: &AnchorTarget,
    ) -> Result<SpringOutput, ForceError> {
        body.validate()?;
        target.validate()?;
        crate::error::finite3("attach_offset", offset)?;
        let c = &self.config;
        let point = body.point(offset);
        if !target.active {
            return Ok(SpringOutput::zero(point));
        }
        // Stiffness and damping terms, per world axis.
        let velocity = body.point_velocity(offset);
        let spring = c.stiffness.component_mul(&(target.position - point));
        let damper = c.damping.component_mul(&(target.velocity - velocity));
        let (spring, damper) = cap_parts(spring, damper, c.max_force);
        Ok(SpringOutput {
            wrench: Wrench::force_at(spring + damper, point),
            spring_force: spring,
            damper_force: damper,
        })
    }
}

/// Rope configuration. Defaults: ElasticBand stiffness and damping (200 N/m, 100 N·s/m), rest length 0, body origin,
/// no tension cap.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct RopeConfig {
    /// Axial stiffness `k` (N/m), >= 0.
    pub stiffness: f64,
    /// Axial damping `c` (N·s/m), >= 0.
    pub damping: f64,
    /// Rest length `L₀` (m), >= 0.
    pub rest_length: f64,
    /// Attachment point in body coordinates (m).
    pub attach_offset: Vector3<f64>,
    /// If set, the tension is capped at this value (N).
    pub max_tension: Option<f64>,
}

impl Default for RopeConfig {
    fn default() -> Self {
        Self {
            stiffness: 200.0,
            damping: 100.0,
            rest_length: 0.0,
            attach_offset: Vector3::zeros(),
            max_tension: None,
        }
    }
}

/// Result of a rope evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RopeOutput {
    /// Force at the attachment point (along the rope, towards the anchor).
    pub wrench: Wrench,
    /// Tension `T >= 0` (N).
    pub tension: f64,
    /// `L − L₀` (m); negative when slack.
    pub stretch: f64,
    /// `true` when the rope is stretched beyond its rest length (and the anchor is engaged).
    pub taut: bool,
}

/// Tension-only rope: with `d = anchor − x`, `L = ‖d‖`, `u = d/L`,
/// `T = max(0, k (L − L₀) + c L̇)` if `L > L₀` else 0, `L̇ = u·(ẋ_anchor − ẋ)`, `F = T u`. It never pushes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rope {
    config: RopeConfig,
}

impl Rope {
    /// Validates the configuration.
    pub fn new(config: RopeConfig) -> Result<Self, ForceError> {
        config_at_least("rope.stiffness", config.stiffness, 0.0)?;
        config_at_least("rope.damping", config.damping, 0.0)?;
        config_at_least("rope.rest_length", config.rest_length, 0.0)?;
        config_finite3("rope.attach_offset", &config.attach_offset)?;
        if let Some(m) = config.max_tension {
            config_positive("rope.max_tension", m)?;
        }
        Ok(Self { config })
    }

    /// The configuration.
    #[must_use]
    pub fn config(&self) -> &RopeConfig {
        &self.config
    }

    /// Force of the rope tied between `anchor` and the configured attachment point on `body`.
    pub fn evaluate(
        &self,
        body: &BodyState,
        anchor: &AnchorTarget,
    ) -> Result<RopeOutput, ForceError> {
        self.evaluate_at(body, &self.config.attach_offset, anchor)
    }

    /// As [`Rope::evaluate`] with the attachment point `offset` (body coordinates) given per call.
    pub fn evaluate_at(
        &self,
        body: &BodyState,
        offset: &Vector3<f64>,
        anchor: &AnchorTarget,
    ) -> Result<RopeOutput, ForceError> {
        body.validate()?;
        anchor.validate()?;
        crate::error::finite3("attach_offset", offset)?;
        let c = &self.config;
        let point = body.point(offset);
        let d = anchor.position - point;
        let length = d.norm();
        let stretch = length - c.rest_length;
        let slack = RopeOutput {
            wrench: Wrench::zero(point),
            tension: 0.0,
            stretch,
            taut: false,
        };
        // Slack, released, or degenerate (zero-length rope has no direction).
        if !anchor.active || stretch <= 0.0 || length == 0.0 {
            return Ok(slack);
        }
        // Taut: spring plus damping on the rate of lengthening, clipped at zero (a rope cannot push).
        let u = d / length;
        let rate = u.dot(&(anchor.velocity - body.point_velocity(offset)));
        let mut tension = (c.stiffness * stretch + c.damping * rate).max(0.0);
        if let Some(m) = c.max_tension {
            tension = tension.min(m);
        }
        Ok(RopeOutput {
            wrench: Wrench::force_at(u * tension, point),
            tension,
            stretch,
            taut: true,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spring(k: f64, c: f64) -> SpringDamper {
        SpringDamper::new(SpringDamperConfig {
            stiffness: Vector3::repeat(k),
            damping: Vector3::repeat(c),
            ..Default::default()
        })
        .unwrap()
    }

    #[test]
    fn spring_damper_hand_computed() {
        // x = (0,0,0.8), x_des = (0,0,1.0), ẋ = (0.1,0,−0.2), ẋ_des = 0; k = 200, c = 100.
        // F = 200·(0,0,0.2) + 100·(−0.1,0,0.2) = (−10, 0, 60).
        let mut body = BodyState::at_rest(Vector3::new(0.0, 0.0, 0.8));
        body.linear_velocity = Vector3::new(0.1, 0.0, -0.2);
        let out = spring(200.0, 100.0)
            .evaluate(&body, &AnchorTarget::fixed(Vector3::new(0.0, 0.0, 1.0)))
            .unwrap();
        assert!((out.wrench.force - Vector3::new(-10.0, 0.0, 60.0)).norm() < 1e-12);
        assert!((out.spring_force - Vector3::new(0.0, 0.0, 40.0)).norm() < 1e-12);
        assert!((out.damper_force - Vector3::new(-10.0, 0.0, 20.0)).norm() < 1e-12);
        assert!((out.magnitude() - 3700f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn spring_uses_point_velocity_and_offset() {
        // Offset (0.1,0,0), ω = (0,0,1): point at (0.1,0,0) moves with (0,0.1,0). Anchor at (0.1,0,0), k = 0, c = 10.
        let body = BodyState {
            angular_velocity: Vector3::new(0.0, 0.0, 1.0),
            ..Default::default()
        };
        let s = SpringDamper::new(SpringDamperConfig {
            stiffness: Vector3::zeros(),
            damping: Vector3::repeat(10.0),
            attach_offset: Vector3::new(0.1, 0.0, 0.0),
            max_force: None,
        })
        .unwrap();
        let out = s
            .evaluate(&body, &AnchorTarget::fixed(Vector3::new(0.1, 0.0, 0.0)))
            .unwrap();
        assert!((out.wrench.force - Vector3::new(0.0, -1.0, 0.0)).norm() < 1e-12);
        assert!((out.wrench.point - Vector3::new(0.1, 0.0, 0.0)).norm() < 1e-12);
    }

    #[test]
    fn per_call_offset_matches_configured_offset() {
        let offset = Vector3::new(0.05, -0.1, 0.2);
        let body = BodyState {
            angular_velocity: Vector3::new(0.3, -1.0, 2.0),
            linear_velocity: Vector3::new(0.1, 0.2, -0.3),
            ..Default::default()
        };
        let target = AnchorTarget::fixed(Vector3::new(0.0, 0.0, 1.5));
        let configured = SpringDamper::new(SpringDamperConfig {
            attach_offset: offset,
            ..Default::default()
        })
        .unwrap();
        let plain = SpringDamper::new(SpringDamperConfig::default()).unwrap();
        assert_eq!(
            configured.evaluate(&body, &target).unwrap(),
            plain.evaluate_at(&body, &offset, &target).unwrap()
        );
        let rope_cfg = RopeConfig {
            attach_offset: offset,
            ..Default::default()
        };
        assert_eq!(
            Rope::new(rope_cfg)
                .unwrap()
                .evaluate(&body, &target)
                .unwrap(),
            Rope::new(RopeConfig::default())
                .unwrap()
                .evaluate_at(&body, &offset, &target)
                .unwrap()
        );
        assert!(plain
            .evaluate_at(&body, &Vector3::new(f64::NAN, 0.0, 0.0), &target)
            .is_err());
    }

    #[test]
    fn spring_cap_and_release() {
        let s = SpringDamper::new(SpringDamperConfig {
            max_force: Some(50.0),
            ..Default::default()
        })
        .unwrap();
        let body = BodyState::default();
        // Uncapped: 200·1 = 200 N up; capped to 50 N.
        let out = s
            .evaluate(&body, &AnchorTarget::fixed(Vector3::new(0.0, 0.0, 1.0)))
            .unwrap();
        assert!((out.wrench.force - Vector3::new(0.0, 0.0, 50.0)).norm() < 1e-12);
        let mut released = AnchorTarget::fixed(Vector3::new(0.0, 0.0, 1.0));
        released.active = false;
        assert_eq!(s.evaluate(&body, &released).unwrap().magnitude(), 0.0);
    }

    #[test]
    fn spring_rejects_bad_input() {
        assert!(SpringDamper::new(SpringDamperConfig {
            stiffness: Vector3::new(1.0, -1.0, 1.0),
            ..Default::default()
        })
        .is_err());
        let mut target = AnchorTarget::fixed(Vector3::zeros());
        target.velocity.x = f64::INFINITY;
        let err = spring(1.0, 1.0)
            .evaluate(&BodyState::default(), &target)
            .unwrap_err();
        assert_eq!(
            err,
            ForceError::NonFinite {
                quantity: "anchor.velocity",
                value: f64::INFINITY
            }
        );
    }

    fn rope() -> Rope {
        Rope::new(RopeConfig {
            stiffness: 1000.0,
            damping: 50.0,
            rest_length: 1.0,
            ..Default::default()
        })
        .unwrap()
    }

    #[test]
    fn rope_taut_hand_computed() {
        // Anchor (0,0,2), body at origin moving down at 0.1 m/s: L = 2, stretch 1, L̇ = ẑ·(0 − (0,0,−0.1)) = 0.1.
        // T = 1000·1 + 50·0.1 = 1005 N straight up.
        let mut body = BodyState::default();
        body.linear_velocity.z = -0.1;
        let out = rope()
            .evaluate(&body, &AnchorTarget::fixed(Vector3::new(0.0, 0.0, 2.0)))
            .unwrap();
        assert!(out.taut);
        assert!((out.tension - 1005.0).abs() < 1e-9);
        assert!((out.wrench.force - Vector3::new(0.0, 0.0, 1005.0)).norm() < 1e-9);
        assert!((out.stretch - 1.0).abs() < 1e-12);
    }

    #[test]
    fn rope_slack_and_never_pushes() {
        // Slack: L = 0.5 < L₀ = 1, even when moving apart fast there is no force.
        let mut body = BodyState::at_rest(Vector3::new(0.0, 0.0, 1.5));
        body.linear_velocity.z = -10.0;
        let out = rope()
            .evaluate(&body, &AnchorTarget::fixed(Vector3::new(0.0, 0.0, 2.0)))
            .unwrap();
        assert!(!out.taut && out.tension == 0.0 && out.wrench.force == Vector3::zeros());
        assert!((out.stretch + 0.5).abs() < 1e-12);
        // Taut but closing fast: k·s + c·L̇ = 1000·0.01 + 50·(−10) < 0 → clipped to zero, no push.
        let mut body = BodyState::at_rest(Vector3::new(0.0, 0.0, 0.99));
        body.linear_velocity.z = 10.0;
        let out = rope()
            .evaluate(&body, &AnchorTarget::fixed(Vector3::new(0.0, 0.0, 2.0)))
            .unwrap();
        assert!(out.taut);
        assert_eq!(out.tension, 0.0);
        // Diagonal direction: anchor (3,4,0) from the origin, L = 5, stretch 4, T = 4000 along (0.6, 0.8, 0).
        let out = rope()
            .evaluate(
                &BodyState::default(),
                &AnchorTarget::fixed(Vector3::new(3.0, 4.0, 0.0)),
            )
            .unwrap();
        assert!((out.wrench.force - Vector3::new(2400.0, 3200.0, 0.0)).norm() < 1e-9);
    }

    #[test]
    fn rope_cap_and_validation() {
        let r = Rope::new(RopeConfig {
            max_tension: Some(300.0),
            ..Default::default()
        })
        .unwrap();
        let out = r
            .evaluate(
                &BodyState::default(),
                &AnchorTarget::fixed(Vector3::new(0.0, 0.0, 3.0)),
            )
            .unwrap();
        assert_eq!(out.tension, 300.0);
        assert!(Rope::new(RopeConfig {
            rest_length: f64::NAN,
            ..Default::default()
        })
        .is_err());
    }
}
