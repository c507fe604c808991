//! One IK tick: linearise every task, assemble and solve the box QP, accept the step by backtracking on
//! the weighted task cost.

use crate::error::IkError;
use hafo_dynamics::{
    compute_joint_jacobians, forward_kinematics, frame_placement, get_frame_jacobian, Motion,
    ReferenceFrame, SE3,
};

use super::report::TickReport;
use super::solver::IkSolver;
use super::task::{nonzero_span, relative_pose, task_error, TaskKind};

/// A task cost below this (≈ 1 µm / 1 µrad errors) is treated as zero by the step acceptance, so
/// the posture may move the arms in the tasks' null space once they are reached.
const NEGLIGIBLE_COST: f64 = 1e-12;

impl IkSolver {
    /// One IK tick: linearise at `q`, solve the QP, back-track on the merit, and write the new
    /// configuration into `q` (only the IK joints change).
    pub fn tick(&mut self, q: &mut [f64]) -> Result<TickReport, IkError> {
        self.check_start(q)?;
        let n = self.joints.len();

        // Kinematics and Jacobians at q; task errors and Jacobian rows.
        compute_joint_jacobians(&self.model, &mut self.data, q)?;
        let mut task_cost = 0.0;
        for t in 0..self.tasks.len() {
            task_cost += self.linearise(t)?;
        }
        self.joints.gather(q, &mut self.q_subset);
        let merit_before = task_cost;

        // Assemble H and g.
        let lambda = self.settings.damping + self.settings.error_damping * task_cost;
        let wp = self.settings.posture_weight;
        let qp = &mut self.qp;
        qp.h.iter_mut().for_each(|v| *v = 0.0);
        qp.g.iter_mut().for_each(|v| *v = 0.0);
        for (task, s) in self.tasks.iter().zip(&self.scratch) {
            let rows = task.kind.rows();
            for r in 0..rows {
                let w = s.weight[r];
                if w == 0.0 {
                    continue;
                }
                let row = &s.jacobian[r * n..(r + 1) * n];
                let e = task.gain * s.error[r];
                // Only the row's nonzero span (joints that move the task).
                let (lo, hi) = nonzero_span(row);
                for a in lo..hi {
                    let wa = w * row[a];
                    if wa == 0.0 {
                        continue;
                    }
                    qp.g[a] -= wa * e;
                    let h_row = &mut qp.h[a * n + lo..a * n + hi];
                    for (h, rb) in h_row.iter_mut().zip(&row[lo..hi]) {
                        *h += wa * rb;
                    }
                }
            }
        }
        for a in 0..n {
            qp.h[a * n + a] += lambda;
        }
        // Posture in the tasks' null space: H += w_p N, g −= w_p N (q_nom − q).
        if wp > 0.0 {
            self.null_space_projector();
            let (nproj, r) = (&self.projector, &mut self.posture_rhs);
            for a in 0..n {
                let k = self.joints.idx_q[a];
                r[a] = self.nominal[k] - q[k];
            }
            let qp = &mut self.qp;
            for a in 0..n {
                let row = &nproj[a * n..(a + 1) * n];
                qp.g[a] -= wp * row.iter().zip(r.iter()).map(|(x, y)| x * y).sum::<f64>();
                for (h, p) in qp.h[a * n..(a + 1) * n].iter_mut().zip(row) {
                    *h += wp * p;
                }
            }
        }

        // Box: position limits on q + Δq, velocity limits and the step cap on Δq.
        let qp = &mut self.qp;
        let dt = self.settings.dt;
        for a in 0..n {
            let j = &self.joints;
            let reach = (j.velocity[a] * dt).min(self.settings.max_step);
            let v = self.q_subset[a];
            qp.lower[a] = (j.lower[a] - v).clamp(-reach, reach);
            qp.upper[a] = (j.upper[a] - v).clamp(-reach, reach);
        }
        let info = self.solver.solve(&self.qp, &mut self.step)?;

        // Back-tracking on the merit: halve the step until the merit does not increase.
        let mut scale = 1.0;
        let mut backtracks = 0;
        let (mut merit_after, mut cost_after);
        loop {
            self.q_trial.copy_from_slice(q);
            for a in 0..n {
                let k = self.joints.idx_q[a];
                let j = &self.joints;
                self.q_trial[k] = (q[k] + scale * self.step[a]).clamp(j.lower[a], j.upper[a]);
            }
            let trial = std::mem::take(&mut self.q_trial);
            let evaluated = self.evaluate(&trial);
            self.q_trial = trial;
            (cost_after, merit_after) = evaluated?;
            let accept = merit_after <= merit_before || merit_after <= NEGLIGIBLE_COST;
            if accept || backtracks >= self.settings.max_backtracks {
                break;
            }
            backtracks += 1;
            scale *= 0.5;
        }
        if merit_after > merit_before && merit_after > NEGLIGIBLE_COST {
            // No acceptable step: stay.
            self.q_trial.copy_from_slice(q);
            let trial = std::mem::take(&mut self.q_trial);
            let evaluated = self.evaluate(&trial);
            self.q_trial = trial;
            (cost_after, merit_after) = evaluated?;
            scale = 0.0;
        }

        // Commit and report.
        let mut max_step: f64 = 0.0;
        let mut velocity_limited = false;
        for a in 0..n {
            let k = self.joints.idx_q[a];
            let moved = self.q_trial[k] - q[k];
            max_step = max_step.max(moved.abs());
            let reach = (self.joints.velocity[a] * dt).min(self.settings.max_step);
            if scale == 1.0 && moved.abs() >= reach * (1.0 - 1e-9) {
                velocity_limited = true;
            }
            q[k] = self.q_trial[k];
        }
        let errors = self.errors();
        let reached = errors.iter().all(|e| {
            e.position <= self.settings.position_tolerance
                && e.orientation <= self.settings.orientation_tolerance
        });
        Ok(TickReport {
            errors,
            merit_before,
            merit_after,
            task_cost: cost_after,
            max_step,
            velocity_limited,
            backtracks,
            reached,
            qp: info,
        })
    }

    /// Task cost and merit at a full configuration `q` (runs forward kinematics).
    fn evaluate(&mut self, q: &[f64]) -> Result<(f64, f64), IkError> {
        forward_kinematics(&self.model, &mut self.data, q)?;
        let mut cost = 0.0;
        for task in &self.tasks {
            let current = relative_pose(&self.model, &self.data, task)?;
            let (error, weight) = task_error(task, &current);
            cost += 0.5
                * (0..task.kind.rows())
                    .map(|r| weight[r] * error[r] * error[r])
                    .sum::<f64>();
        }
        Ok((cost, cost))
    }

    /// Fills task `t`'s error, weights and Jacobian rows (joint Jacobians computed); returns its cost.
    fn linearise(&mut self, t: usize) -> Result<f64, IkError> {
        let n = self.joints.len();
        let task = &self.tasks[t];
        let world_from_frame = frame_placement(&self.model, &self.data, task.frame)?;
        let world_from_reference = match task.reference {
            None => SE3::identity(),
            Some(r) => frame_placement(&self.model, &self.data, r)?,
        };
        let reference_from_frame = world_from_reference.inverse_compose(&world_from_frame);
        let (error, weight) = task_error(task, &reference_from_frame);

        // Relative LOCAL Jacobian columns of the IK joints: J_frame − Ad(T_rel⁻¹) J_reference.
        let relative = &mut self.relative;
        get_frame_jacobian(
            &self.model,
            &mut self.data,
            task.frame,
            ReferenceFrame::Local,
        )?;
        for (k, &iv) in self.joints.idx_v.iter().enumerate() {
            for r in 0..6 {
                relative[r * n + k] = self.data.frame_jacobian[(r, iv)];
            }
        }
        if let (Some(r), true) = (task.reference, task.reference_moves) {
            get_frame_jacobian(&self.model, &mut self.data, r, ReferenceFrame::Local)?;
            for (k, &iv) in self.joints.idx_v.iter().enumerate() {
                let col = Motion::from_slice(&[
                    self.data.frame_jacobian[(0, iv)],
                    self.data.frame_jacobian[(1, iv)],
                    self.data.frame_jacobian[(2, iv)],
                    self.data.frame_jacobian[(3, iv)],
                    self.data.frame_jacobian[(4, iv)],
                    self.data.frame_jacobian[(5, iv)],
                ]);
                let moved = reference_from_frame.act_inv(&col);
                for r in 0..3 {
                    relative[r * n + k] -= moved.linear[r];
                    relative[(r + 3) * n + k] -= moved.angular[r];
                }
            }
        }

        // Task rows: position rows rotated into reference axes; orientation rows as they are.
        let s = &mut self.scratch[t];
        s.error = error;
        s.weight = weight;
        match task.kind {
            TaskKind::Pose => s.jacobian.copy_from_slice(relative),
            TaskKind::Orientation => s.jacobian.copy_from_slice(&relative[3 * n..6 * n]),
            TaskKind::Position => {
                let rot = &reference_from_frame.rotation;
                for r in 0..3 {
                    for k in 0..n {
                        s.jacobian[r * n + k] =
                            (0..3).map(|c| rot[(r, c)] * relative[c * n + k]).sum();
                    }
                }
            }
        }
        let rows = task.kind.rows();
        Ok(0.5
            * (0..rows)
                .map(|r| weight[r] * error[r] * error[r])
                .sum::<f64>())
    }
}
