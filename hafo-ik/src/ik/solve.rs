//! Solving to convergence: ticks until the tasks are reached, the descent is stationary or the budget
//! runs out, with seeded restarts out of local minima.

use crate::error::IkError;
use std::f64::consts::PI;

use super::report::{SolveReport, SolveStatus, TaskError};
use super::solver::IkSolver;

impl IkSolver {
    /// Runs ticks from `q` until every task is within tolerance, the descent is stationary, or
    /// `max_iterations` ticks ran. `q` holds the final configuration.
    pub fn solve(&mut self, q: &mut [f64], max_iterations: usize) -> Result<SolveReport, IkError> {
        self.check_start(q)?;
        let mut merit_history = Vec::with_capacity(max_iterations);
        let mut task_cost_history = Vec::with_capacity(max_iterations);
        let errors = self.errors_at(q)?;
        if self.within_tolerance(&errors) {
            return Ok(SolveReport {
                status: SolveStatus::Converged,
                iterations: 0,
                restarts: 0,
                errors,
                merit_history,
                task_cost_history,
            });
        }
        let window = self.settings.stall_window.max(1);
        let mut best_score = self.normalized_error(&errors);
        let mut best_q = q.to_vec();
        let (mut restarts, mut since_restart) = (0, 0);
        let mut scores: Vec<f64> = Vec::with_capacity(max_iterations);
        let mut status = SolveStatus::MaxIterations;
        let mut iterations = max_iterations;
        for iteration in 1..=max_iterations {
            let report = self.tick(q)?;
            merit_history.push(report.merit_after);
            task_cost_history.push(report.task_cost);
            since_restart += 1;
            let score = self.normalized_error(&report.errors);
            scores.push(score);
            if score < best_score {
                best_score = score;
                best_q.copy_from_slice(q);
            }
            if report.reached {
                best_q.copy_from_slice(q);
                status = SolveStatus::Converged;
                iterations = iteration;
                break;
            }
            // Stalled: stationary, or less than the required progress of the normalised error over
            // the window (at any error level: a slow final approach is a stall too).
            let h = &scores;
            let slow = since_restart > window
                && h[h.len() - 1] > (1.0 - self.settings.stall_progress) * h[h.len() - 1 - window];
            let stationary = report.max_step <= self.settings.stationary_step;
            if (stationary || slow) && restarts < self.settings.restarts {
                restarts += 1;
                since_restart = 0;
                self.restart(q, &report.errors, restarts)?;
                continue;
            }
            // Plateau: the task cost changed by less than 1e-5 (relative) over the window.
            let c = &task_cost_history;
            let plateau =
                since_restart > window && c[c.len() - 1] > (1.0 - 1e-5) * c[c.len() - 1 - window];
            if stationary || plateau {
                status = SolveStatus::Unreachable;
                iterations = iteration;
                break;
            }
        }
        // Return the best configuration seen (the last one unless restarts found a worse basin).
        q.copy_from_slice(&best_q);
        let errors = self.errors_at(q)?;
        if self.within_tolerance(&errors) {
            status = SolveStatus::Converged;
        } else if status == SolveStatus::Converged {
            status = SolveStatus::MaxIterations;
        }
        Ok(SolveReport {
            status,
            iterations,
            restarts,
            errors,
            merit_history,
            task_cost_history,
        })
    }

    /// Sum over the tasks of the squared errors in units of the tolerances (≤ 2 per task when it is
    /// within tolerance): the scale-free measure by which `solve` judges progress and keeps the best
    /// configuration.
    fn normalized_error(&self, errors: &[TaskError]) -> f64 {
        let (tp, to) = (
            self.settings.position_tolerance,
            self.settings.orientation_tolerance,
        );
        errors
            .iter()
            .map(|e| (e.position / tp).powi(2) + (e.orientation / to).powi(2))
            .sum()
    }

    /// Whether every task error is within the tolerances.
    fn within_tolerance(&self, errors: &[TaskError]) -> bool {
        errors.iter().all(|e| {
            e.position <= self.settings.position_tolerance
                && e.orientation <= self.settings.orientation_tolerance
        })
    }

    /// Re-draws the IK joints that move the tasks not yet within tolerance: `restart_candidates`
    /// draws, uniform within the limits (clipped to ±π; seeded, deterministic), and keeps the one
    /// with the lowest task cost. Other joints keep their values.
    fn restart(
        &mut self,
        q: &mut [f64],
        errors: &[TaskError],
        count: usize,
    ) -> Result<(), IkError> {
        let mut state = self
            .settings
            .seed
            .wrapping_add(0x9E37_79B9_7F4A_7C15u64.wrapping_mul(count as u64 + 1));
        let mut uniform = move || {
            // splitmix64
            state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^= z >> 31;
            (z >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut moving: Vec<usize> = Vec::new();
        for (t, e) in errors.iter().enumerate() {
            if e.position > self.settings.position_tolerance
                || e.orientation > self.settings.orientation_tolerance
            {
                moving.extend(&self.task_joints[t]);
            }
        }
        let mut candidate = q.to_vec();
        let (mut best_cost, mut best) = (f64::INFINITY, q.to_vec());
        for _ in 0..self.settings.restart_candidates.max(1) {
            for &a in &moving {
                let j = &self.joints;
                let (lo, hi) = (j.lower[a].max(-PI), j.upper[a].min(PI));
                candidate[j.idx_q[a]] = lo + (hi - lo) * uniform();
            }
            // Score: position error in units of L, plus orientation error (the position decides the basin).
            let errors = self.errors_at(&candidate)?;
            let scale = self.settings.restart_length;
            let cost: f64 = errors
                .iter()
                .map(|e| (e.position / scale).powi(2) + e.orientation.powi(2))
                .sum();
            if cost < best_cost {
                best_cost = cost;
                best.copy_from_slice(&candidate);
            }
        }
        q.copy_from_slice(&best);
        Ok(())
    }
}
