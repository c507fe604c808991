//! Tree-sparse factorisation `M = Lᵀ D L` of the mass matrix and solves with it (Featherstone,
//! *Rigid Body Dynamics Algorithms*, §6.3 "LTDL"): the factor has the sparsity of `M`, so the cost is
//! proportional to Σ (depth of each dof)² instead of nv³.

use crate::data::Data;
use crate::error::{check_vec, InputError};
use crate::model::Model;
use nalgebra::DVector;

const NONE: usize = usize::MAX;

/// Factorises `data.mass_matrix` (run [`crba`](crate::crba) first) as `Lᵀ D L`, `L` unit lower
/// triangular with the tree's sparsity.
///
/// Writes `data.mass_matrix_factor` (entry `(k, i)` with `i` an ancestor dof of `k` holds `L[k][i]`,
/// `(k, k)` holds `D[k]`; other entries are untouched and meaningless) and
/// `data.mass_matrix_factor_dinv` (`[nv]`, 1 / D). Fails if a pivot is not > 0.
pub fn ltdl_factor(model: &Model, data: &mut Data) -> Result<(), InputError> {
    let nv = model.nv;
    let h = data.mass_matrix_factor.as_mut_slice();
    let m = data.mass_matrix.as_slice();
    // Copy M on each branch (row k: the entries of k's ancestors and the diagonal).
    for k in 0..nv {
        for &i in chain(model, k) {
            h[k + i * nv] = m[k + i * nv];
        }
    }
    // Eliminate from the leaves: for each ancestor i of k, H[i][j] -= H[k][i] H[k][j] / H[k][k] over
    // the chain of i (which is the rest of the chain of k).
    for k in (0..nv).rev() {
        let d = h[k + k * nv];
        if d.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
            return Err(InputError::NotPositiveDefinite { dof: k, value: d });
        }
        let ancestors = &chain(model, k)[1..];
        for (t, &i) in ancestors.iter().enumerate() {
            let a = h[k + i * nv] / d;
            for &j in &ancestors[t..] {
                let hkj = h[k + j * nv];
                h[i + j * nv] -= a * hkj;
            }
            h[k + i * nv] = a;
        }
        data.mass_matrix_factor_dinv[k] = 1.0 / d;
    }
    Ok(())
}

/// Dof `k` and its ancestors up to the root, nearest first.
#[inline(always)]
fn chain(model: &Model, k: usize) -> &[usize] {
    &model.dof_chain[model.dof_chain_start[k]..model.dof_chain_start[k + 1]]
}

/// `x = L⁻¹ x` (from the root down), `h` the factor (column-major).
#[inline]
fn solve_l(model: &Model, h: &[f64], x: &mut [f64]) {
    let nv = model.nv;
    for i in 0..nv {
        let mut s = x[i];
        for &j in &chain(model, i)[1..] {
            s -= h[i + j * nv] * x[j];
        }
        x[i] = s;
    }
}

/// Solves `M x = b` in place with the factor of [`ltdl_factor`]: `x = L⁻¹ D⁻¹ L⁻ᵀ b`.
pub fn ltdl_solve_in_place(model: &Model, data: &Data, x: &mut [f64]) -> Result<(), InputError> {
    check_vec("b", x, model.nv)?;
    let nv = model.nv;
    let h = data.mass_matrix_factor.as_slice();
    // y = L⁻ᵀ b (from the leaves up).
    for i in (0..nv).rev() {
        let xi = x[i];
        for &j in &chain(model, i)[1..] {
            x[j] -= h[i + j * nv] * xi;
        }
    }
    // z = D⁻¹ y.
    for (xi, di) in x.iter_mut().zip(data.mass_matrix_factor_dinv.iter()) {
        *xi *= di;
    }
    // x = L⁻¹ z.
    solve_l(model, h, x);
    Ok(())
}

/// Solves `M x = b` with the factor of [`ltdl_factor`]; writes `data.solve_buffer` (`[nv]`).
pub fn ltdl_solve(model: &Model, data: &mut Data, b: &[f64]) -> Result<(), InputError> {
    check_vec("b", b, model.nv)?;
    let mut x = std::mem::replace(&mut data.solve_buffer, DVector::zeros(0));
    x.copy_from_slice(b);
    let r = ltdl_solve_in_place(model, data, x.as_mut_slice());
    data.solve_buffer = x;
    r
}

/// The full inverse of the mass matrix from the factor of [`ltdl_factor`], into
/// `data.mass_matrix_inverse` (`[nv × nv]`, both triangles).
///
/// With depth-first dof order (every subtree contiguous) it sums `M⁻¹ = Σ_j D⁻¹_j u_j u_jᵀ` over the
/// columns `u_j` of `L⁻¹`, each nonzero only on the subtree of `j`; otherwise column k solves
/// `M x = e_k`.
pub fn mass_matrix_inverse(model: &Model, data: &mut Data) -> Result<(), InputError> {
    if model.contiguous_subtrees {
        inverse_by_subtrees(model, data);
    } else {
        inverse_by_columns(model, data);
    }
    Ok(())
}

/// `M⁻¹ = L⁻¹ D⁻¹ L⁻ᵀ` with every subtree a contiguous range of dofs.
fn inverse_by_subtrees(model: &Model, data: &mut Data) {
    let nv = model.nv;
    let ns = &model.dof_subtree;
    let h = data.mass_matrix_factor.as_slice();
    let dinv = data.mass_matrix_factor_dinv.as_slice();
    let u = data.inverse_scratch.as_mut_slice();
    let inv = data.mass_matrix_inverse.as_mut_slice();
    inv.fill(0.0);
    for j in 0..nv {
        let end = j + ns[j];
        // Column j of L⁻¹ on the subtree of j: forward substitution, pushing each entry down its subtree
        // (the descendants of a are rows a+1..a+ns[a] of column a of L).
        let col = &mut u[j * nv..(j + 1) * nv];
        col[j..end].fill(0.0);
        col[j] = 1.0;
        for a in j..end {
            let xa = col[a];
            let lo = a + 1;
            let hi = a + ns[a];
            if xa != 0.0 && hi > lo {
                for (x, l) in col[lo..hi].iter_mut().zip(&h[a * nv + lo..a * nv + hi]) {
                    *x -= xa * l;
                }
            }
        }
        // Lower triangle of the subtree block += D⁻¹_j u_j u_jᵀ, column by column.
        let col = &u[j * nv..(j + 1) * nv];
        for b in j..end {
            let c = dinv[j] * col[b];
            if c != 0.0 {
                for (y, x) in inv[b * nv + b..b * nv + end].iter_mut().zip(&col[b..end]) {
                    *y += c * x;
                }
            }
        }
    }
    // Mirror the lower triangle into the upper one.
    for b in 0..nv {
        for a in b + 1..nv {
            inv[b + a * nv] = inv[a + b * nv];
        }
    }
}

/// Column k of `M⁻¹` solves `M x = e_k`, where `L⁻ᵀ e_k` only touches the ancestors of k.
fn inverse_by_columns(model: &Model, data: &mut Data) {
    let nv = model.nv;
    let parent = &model.dof_parent;
    let h = data.mass_matrix_factor.as_slice();
    let dinv = data.mass_matrix_factor_dinv.as_slice();
    let inv = data.mass_matrix_inverse.as_mut_slice();
    for k in 0..nv {
        let x = &mut inv[k * nv..(k + 1) * nv];
        x.fill(0.0);
        // y = L⁻ᵀ e_k: walk up the ancestors of k.
        x[k] = 1.0;
        let mut i = k;
        while i != NONE {
            let xi = x[i];
            let mut j = parent[i];
            while j != NONE {
                x[j] -= h[i + j * nv] * xi;
                j = parent[j];
            }
            x[i] = xi * dinv[i];
            i = parent[i];
        }
        // x = L⁻¹ D⁻¹ y.
        solve_l(model, h, x);
    }
}
