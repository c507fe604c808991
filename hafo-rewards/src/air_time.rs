//! legged_gym's per-foot air-time bookkeeping, so the stateless feet_air_time term can be fed from contact forces.

use crate::error::RewardError;
use serde::{Deserialize, Serialize};

/// Tracks each foot's air time across steps of one environment, the way legged_gym does, and exposes the two inputs
/// the feet_air_time term reads: the air time at this step and whether the foot touched down this step.
///
/// Per step: contact = f_z > threshold; filtered = contact ∨ contact at the previous step (the previous-step OR
/// smooths PhysX's flickering contacts); first_contact = (air time > 0) ∧ filtered; air time += dt; the reported air
/// time is that sum; the stored air time is then zeroed on filtered contact.
///
/// ```
/// use hafo_rewards::AirTimeTracker;
/// let mut t = AirTimeTracker::new(1, 1.0);
/// t.update(&[[0.0, 0.0, 0.0]], 0.25).unwrap(); // lift-off: still "in contact" through the filter
/// t.update(&[[0.0, 0.0, 0.0]], 0.25).unwrap(); // swing
/// t.update(&[[0.0, 0.0, 300.0]], 0.25).unwrap(); // touch-down
/// assert_eq!(t.first_contact(), &[true]);
/// assert_eq!(t.air_time(), &[0.5]);
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AirTimeTracker {
    /// Vertical force above which a foot is in contact (legged_gym: 1 N).
    contact_threshold: f64,
    /// Raw contact of each foot at the previous step.
    last_contact: Vec<bool>,
    /// Running air time of each foot (zeroed on contact).
    running: Vec<f64>,
    /// Air time reported for this step (before zeroing).
    reported: Vec<f64>,
    /// Touch-down flag of this step.
    first: Vec<bool>,
}

impl AirTimeTracker {
    /// A tracker for `n_feet` feet, all starting in contact with zero air time.
    #[must_use]
    pub fn new(n_feet: usize, contact_threshold: f64) -> Self {
        AirTimeTracker {
            contact_threshold,
            last_contact: vec![true; n_feet],
            running: vec![0.0; n_feet],
            reported: vec![0.0; n_feet],
            first: vec![false; n_feet],
        }
    }

    /// Advance one control step from the feet's contact forces (world frame, z vertical). Allocates nothing.
    pub fn update(&mut self, feet_contact_forces: &[[f64; 3]], dt: f64) -> Result<(), RewardError> {
        if feet_contact_forces.len() != self.running.len() {
            return Err(RewardError::LengthMismatch {
                field: "feet_contact_forces",
                expected: self.running.len(),
                found: feet_contact_forces.len(),
            });
        }
        if !(dt.is_finite() && dt > 0.0) {
            return Err(RewardError::InvalidInput {
                field: "dt",
                index: 0,
                value: dt,
                reason: "must be finite and > 0",
            });
        }
        if let Some(i) = feet_contact_forces.iter().position(|f| !f[2].is_finite()) {
            return Err(RewardError::NonFiniteInput {
                field: "feet_contact_forces",
                index: 3 * i + 2,
                value: feet_contact_forces[i][2],
            });
        }
        for (i, f) in feet_contact_forces.iter().enumerate() {
            // Filtered contact and touch-down detection.
            let contact = f[2] > self.contact_threshold;
            let filtered = contact || self.last_contact[i];
            self.last_contact[i] = contact;
            self.first[i] = self.running[i] > 0.0 && filtered;
            // Count this step, report, then zero on contact.
            self.running[i] += dt;
            self.reported[i] = self.running[i];
            if filtered {
                self.running[i] = 0.0;
            }
        }
        Ok(())
    }

    /// Air time of each foot at this step (feed to [`RewardInputs::feet_air_time`](crate::RewardInputs)).
    #[must_use]
    pub fn air_time(&self) -> &[f64] {
        &self.reported
    }

    /// Whether each foot touched down this step (feed to
    /// [`RewardInputs::feet_first_contact`](crate::RewardInputs)).
    #[must_use]
    pub fn first_contact(&self) -> &[bool] {
        &self.first
    }

    /// Reset at an episode start: every foot in contact, zero air time.
    pub fn reset(&mut self) {
        self.last_contact.fill(true);
        self.running.fill(0.0);
        self.reported.fill(0.0);
        self.first.fill(false);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const UP: [f64; 3] = [0.0, 0.0, 0.0];
    const DOWN: [f64; 3] = [0.0, 0.0, 200.0];

    #[test]
    fn standing_foot_never_reports_touch_down() {
        let mut t = AirTimeTracker::new(2, 1.0);
        for _ in 0..5 {
            t.update(&[DOWN, DOWN], 0.02).unwrap();
            assert_eq!(t.first_contact(), &[false, false]);
            // legged_gym reports dt for a foot in contact (it is added before the zeroing).
            assert_eq!(t.air_time(), &[0.02, 0.02]);
        }
    }

    #[test]
    fn swing_then_touch_down() {
        let mut t = AirTimeTracker::new(2, 1.0);
        t.update(&[DOWN, DOWN], 0.1).unwrap();
        // Foot 0 lifts. First step in the air: filtered contact still true (last step was contact) → zeroed.
        t.update(&[UP, DOWN], 0.1).unwrap();
        assert_eq!(t.first_contact(), &[false, false]);
        // Three steps truly in the air: 0.1, 0.2, 0.3.
        for k in 1..=3 {
            t.update(&[UP, DOWN], 0.1).unwrap();
            assert!((t.air_time()[0] - 0.1 * k as f64).abs() < 1e-12);
            assert_eq!(t.first_contact(), &[false, false]);
        }
        // Touch-down: first contact with 0.4 s in the air.
        t.update(&[DOWN, DOWN], 0.1).unwrap();
        assert_eq!(t.first_contact(), &[true, false]);
        assert!((t.air_time()[0] - 0.4).abs() < 1e-12);
        // Next step it is an ordinary stance step again.
        t.update(&[DOWN, DOWN], 0.1).unwrap();
        assert_eq!(t.first_contact(), &[false, false]);
        t.reset();
        assert_eq!(t.air_time(), &[0.0, 0.0]);
    }

    #[test]
    fn bad_inputs() {
        let mut t = AirTimeTracker::new(2, 1.0);
        assert!(matches!(
            t.update(&[DOWN], 0.02),
            Err(RewardError::LengthMismatch { .. })
        ));
        assert!(matches!(
            t.update(&[DOWN, DOWN], 0.0),
            Err(RewardError::InvalidInput { field: "dt", .. })
        ));
        assert!(matches!(
            t.update(&[DOWN, [0.0, 0.0, f64::NAN]], 0.02),
            Err(RewardError::NonFiniteInput {
                field: "feet_contact_forces",
                index: 5,
                ..
            })
        ));
    }
}
