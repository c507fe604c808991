//! The constraint solve of the Euler step: the rows (one per contact direction — normal and tangents, or
//! the pyramid's edges — on its body, then one per violated joint limit), the Delassus matrix
//! `A = J M̃⁻¹ Jᵀ` through the mass-matrix factor, the soft-constraint regulariser, reference acceleration
//! and cones of the conic program, the warm start, the solve (PGS + active set, or Clarabel), the next
//! warm start, the constrained acceleration `a₀ + M̃⁻¹ Jᵀ f`, and the contact force readouts.

use nalgebra::{Matrix3, Vector3};

use crate::sim::clarabel_solver::ClarabelContactSolver;
use crate::sim::contact::{solve_fast, Block, ConeKind};
use crate::sim::error::StepError;

use super::checks::{ensure_finite, input_error};
use super::config::SolverKind;
use super::data::{ContactForce, RowKind, SimData};
use super::model::SimModel;

/// Builds the rows, the Delassus matrix and the program, solves it and sets `sd.acc`.
pub(super) fn constraints(sm: &SimModel, sd: &mut SimData) -> Result<(), StepError> {
    let m = &sm.model;
    let nv = m.nv;
    let dt = sm.config.dt;
    let params = &sm.config.contact;
    let (kstiff, bdamp) = params.stiffness_damping(dt);
    let per = match params.cone {
        ConeKind::Elliptic => 3,
        ConeKind::Pyramidal => 4,
    };
    // ---- rows: contact directions on their bodies (n, t1, t2 or the pyramid edges), then limits ----
    sd.contact_frames.clear();
    sd.rows.clear();
    sd.rows_body.clear();
    sd.rows_pos.clear();
    sd.rows_kind.clear();
    for (ci, c) in sd.contacts.iter().enumerate() {
        let fr = contact_frame(&c.normal);
        sd.contact_frames.push(fr);
        let row = |r: usize| Vector3::new(fr[(r, 0)], fr[(r, 1)], fr[(r, 2)]);
        let (n, t1, t2) = (row(0), row(1), row(2));
        let mu = c.friction;
        let dirs = match params.cone {
            ConeKind::Elliptic => [n, t1, t2, Vector3::zeros()],
            ConeKind::Pyramidal => [n + t1 * mu, n - t1 * mu, n + t2 * mu, n - t2 * mu],
        };
        let b = c.body.0;
        let chain_len = sm.chains[b].len();
        for (r, d) in dirs.iter().take(per).enumerate() {
            // Row velocity d · (V_lin + V_ang × p) = (d, p × d) · V_b.
            let pd = c.point.cross(d);
            sd.rows
                .push_body_row(b, chain_len, [d.x, d.y, d.z, pd.x, pd.y, pd.z]);
            sd.rows_body.push(b);
            let is_friction = params.cone == ConeKind::Elliptic && r > 0;
            sd.rows_pos.push(if is_friction { 0.0 } else { -c.depth });
            sd.rows_kind.push(RowKind::Contact { contact: ci });
        }
    }
    sd.active_limits = 0;
    if sm.config.joint_limits {
        let lo = m.lower_position_limit();
        let hi = m.upper_position_limit();
        for act in &sm.actuators {
            let qk = sd.q[act.idx_q];
            let (dist, sign) = if qk - lo[act.idx_q] < 0.0 {
                (qk - lo[act.idx_q], 1.0)
            } else if hi[act.idx_q] - qk < 0.0 {
                (hi[act.idx_q] - qk, -1.0)
            } else {
                continue;
            };
            let b = act.joint.0;
            sd.rows.push_dof_row(act.idx_v, b, sm.chains[b].len(), sign);
            sd.rows_body.push(b);
            sd.rows_pos.push(dist);
            sd.rows_kind.push(RowKind::Limit);
            sd.active_limits += 1;
        }
    }
    let n = sd.rows_body.len();
    // ---- Delassus A = J M̃⁻¹ Jᵀ through the factor; v and a₀ reduced to the row sources ----
    sd.program.reset(n);
    let jac = &sd.data.joint_jacobians;
    sd.rows.delassus(
        &sm.chains,
        jac,
        sd.data.mass_matrix_factor.as_slice(),
        &sd.data.mass_matrix_factor_dinv,
        nv,
        &mut sd.program.h,
    );
    sd.rows.reduce(
        &sm.chains,
        jac,
        &sd.world_velocity,
        sd.v.as_slice(),
        sd.acc_free.as_slice(),
    );
    // ---- regulariser, reference acceleration and the linear term ----
    let mut r = 0;
    while r < n {
        let (len, depth, mu) = match sd.rows_kind[r] {
            RowKind::Contact { contact } => {
                let c = &sd.contacts[contact];
                (per, c.depth, c.friction)
            }
            RowKind::Limit => (1, -sd.rows_pos[r], 0.0),
        };
        let d = params.solimp.impedance(depth);
        let ratio = (1.0 - d) / d;
        for i in r..r + len {
            let (vel, afree) = sd.rows.row_velocity_and_free_acc(i);
            let aii = sd.program.h[i * n + i];
            let reg = match (sd.rows_kind[i], params.cone) {
                (RowKind::Contact { .. }, ConeKind::Elliptic) if i > r => {
                    ratio * sd.program.h[r * n + r] / params.impratio
                }
                (RowKind::Contact { .. }, ConeKind::Elliptic) | (RowKind::Limit, _) => ratio * aii,
                (RowKind::Contact { .. }, ConeKind::Pyramidal) => {
                    2.0 * mu * mu * ratio * aii / params.impratio
                }
            };
            let reg = reg.max(1e-15);
            let aref = -bdamp * vel - kstiff * d * sd.rows_pos[i];
            sd.program.r[i] = reg;
            sd.program.h[i * n + i] += reg;
            sd.program.g[i] = afree - aref;
        }
        match sd.rows_kind[r] {
            RowKind::Contact { .. } if params.cone == ConeKind::Elliptic => {
                sd.program.blocks.push(Block::Cone { start: r, mu });
            }
            _ => {
                for i in r..r + len {
                    sd.program.blocks.push(Block::NonNeg { start: i });
                }
            }
        }
        r += len;
    }
    // ---- warm start from the previous step's contact forces ----
    sd.lambda.clear();
    sd.lambda.resize(n, 0.0);
    for (ci, c) in sd.contacts.iter().enumerate() {
        let key = c.key();
        if let Some(p) = sd.warm_keys.iter().position(|&k| k == key) {
            let base = ci * per;
            sd.lambda[base..base + per].copy_from_slice(&sd.warm_vals[p][..per]);
        }
    }
    // ---- solve ----
    if n > 0 {
        match sm.config.solver {
            SolverKind::Pgs => {
                sd.pgs_info = solve_fast(
                    &sd.program,
                    &mut sd.lambda,
                    &sm.config.pgs,
                    &mut sd.active_set,
                );
            }
            SolverKind::Clarabel => {
                let solver = sd
                    .clarabel
                    .get_or_insert_with(|| Box::new(ClarabelContactSolver::new(1e-10)));
                solver
                    .solve(&sd.program, &mut sd.lambda)
                    .map_err(|reason| StepError::Solver {
                        env: sd.env_index,
                        solver: "clarabel",
                        reason,
                        contacts: sd.contacts.len(),
                    })?;
            }
        }
    }
    let bodies = m.bodies();
    ensure_finite(
        sd.env_index,
        "constraint force",
        sd.lambda.iter().copied().enumerate(),
        |i| &bodies[sd.rows_body[i]].name,
    )?;
    // ---- keep the solution for the next warm start ----
    sd.new_keys.clear();
    sd.new_vals.clear();
    for (ci, c) in sd.contacts.iter().enumerate() {
        let mut vals = [0.0; 4];
        vals[..per].copy_from_slice(&sd.lambda[ci * per..ci * per + per]);
        sd.new_keys.push(c.key());
        sd.new_vals.push(vals);
    }
    std::mem::swap(&mut sd.warm_keys, &mut sd.new_keys);
    std::mem::swap(&mut sd.warm_vals, &mut sd.new_vals);
    // ---- generalised constraint force Jᵀ f and the constrained acceleration a₀ + M̃⁻¹ Jᵀ f ----
    sd.tau_constraint.fill(0.0);
    sd.rows.add_transpose_times(
        &sm.chains,
        &sd.data.joint_jacobians,
        &sd.lambda,
        sd.tau_constraint.as_mut_slice(),
    );
    sd.tmp_nv.copy_from(&sd.tau_constraint);
    crate::ltdl_solve_in_place(m, &sd.data, sd.tmp_nv.as_mut_slice())
        .map_err(|e| input_error(sm, sd.env_index, e))?;
    for k in 0..nv {
        sd.acc[k] = sd.acc_free[k] + sd.tmp_nv[k];
    }
    // ---- contact force readouts ----
    sd.contact_forces.clear();
    sd.body_contact_force.fill(Vector3::zeros());
    for (ci, c) in sd.contacts.iter().enumerate() {
        let l = &sd.lambda[ci * per..ci * per + per];
        let (fnorm, t1, t2) = match params.cone {
            ConeKind::Elliptic => (l[0], l[1], l[2]),
            ConeKind::Pyramidal => (
                l.iter().sum(),
                c.friction * (l[0] - l[1]),
                c.friction * (l[2] - l[3]),
            ),
        };
        let fr = &sd.contact_frames[ci];
        let world =
            fr.row(0).transpose() * fnorm + fr.row(1).transpose() * t1 + fr.row(2).transpose() * t2;
        sd.contact_forces.push(ContactForce {
            normal: fnorm,
            tangent: [t1, t2],
            world,
        });
        sd.body_contact_force[c.body.0] += world;
    }
    Ok(())
}

/// Deterministic contact frame: rows are the normal and two tangents.
fn contact_frame(n: &Vector3<f64>) -> Matrix3<f64> {
    let e = if n.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let t1 = n.cross(&e).normalize();
    let t2 = n.cross(&t1);
    Matrix3::from_rows(&[n.transpose(), t1.transpose(), t2.transpose()])
}
