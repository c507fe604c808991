//! Position-PD actuation per joint, with torque clipping at the effort limit.
//!
//! For actuator i on velocity coordinate k:
//! `τ_k = clip(kp_i (q*_i − q_k) + kd_i (v*_i − v_k) + τff_i, −effort_k, effort_k)`.
//! When the torque is not clipped its velocity derivative is `−kd_i`; the step moves that term to the
//! left-hand side (`M + dt·kd` on the diagonal) so the PD damping is integrated implicitly.

/// Per-actuator PD gains, targets and feed-forward torques of one environment.
#[derive(Clone, Debug, PartialEq)]
pub struct PdControl {
    /// Proportional gains (N·m/rad or N/m), one per actuator.
    pub kp: Vec<f64>,
    /// Derivative gains (N·m·s/rad or N·s/m), one per actuator.
    pub kd: Vec<f64>,
    /// Target positions, one per actuator.
    pub q_target: Vec<f64>,
    /// Target velocities, one per actuator.
    pub v_target: Vec<f64>,
    /// Feed-forward torques, one per actuator.
    pub tau_ff: Vec<f64>,
}

impl PdControl {
    /// All zeros for `n` actuators (a passive robot).
    #[must_use]
    pub fn zeros(n: usize) -> Self {
        Self {
            kp: vec![0.0; n],
            kd: vec![0.0; n],
            q_target: vec![0.0; n],
            v_target: vec![0.0; n],
            tau_ff: vec![0.0; n],
        }
    }

    /// Number of actuators.
    #[must_use]
    pub fn len(&self) -> usize {
        self.kp.len()
    }

    /// True when there is no actuator.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.kp.is_empty()
    }
}

/// Evaluates one actuator: returns the applied torque and whether it was clipped.
#[inline]
#[must_use]
#[allow(clippy::too_many_arguments)]
pub fn pd_torque(
    kp: f64,
    kd: f64,
    q_target: f64,
    v_target: f64,
    tau_ff: f64,
    q: f64,
    v: f64,
    effort: f64,
) -> (f64, bool) {
    let raw = kp * (q_target - q) + kd * (v_target - v) + tau_ff;
    if raw > effort {
        (effort, true)
    } else if raw < -effort {
        (-effort, true)
    } else {
        (raw, false)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pd_clips_at_effort() {
        assert_eq!(
            pd_torque(100.0, 2.0, 0.1, 0.0, 0.0, 0.0, 0.0, 88.0),
            (10.0, false)
        );
        assert_eq!(
            pd_torque(100.0, 2.0, 1.0, 0.0, 0.0, 0.0, 0.0, 88.0),
            (88.0, true)
        );
        assert_eq!(
            pd_torque(100.0, 2.0, 0.0, 0.0, -5.0, 0.0, 1.0, 4.0),
            (-4.0, true)
        );
        assert_eq!(
            pd_torque(0.0, 0.0, 0.0, 0.0, 3.0, 0.0, 0.0, f64::INFINITY),
            (3.0, false)
        );
    }
}
