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
    let parent = &model.dof_parent;
    let h = data.mass_matrix_factor.as_mut_slice();
    let m = data.mass_matrix.as_slice();
    // Copy M on each branch (row k: the entries of k's ancestors and the diagonal).
    for k in 0..nv {
        let mut i = k;
        while i != NONE {
            h[k + i * nv] = m[k + i * nv];
            i = parent[i];
        }
    }
    // Eliminate from the leaves: for each ancestor i of k, H[i][j] -= H[k][i] H[k][j] / H[k][k].
    for k in (0..nv).rev() {
        let d = h[k + k * nv];
        if d.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
            return Err(InputError::NotPositiveDefinite { dof: k, value: d });
        }
        let mut i = parent[k];
        while i != NONE {
            let a = h[k + i * nv] / d;
            let mut j = i;
            while j != NONE {
                let hkj = h[k + j * nv];
                h[i + j * nv] -= a * hkj;
                j = parent[j];
            }
            h[k + i * nv] = a;
            i = parent[i];
        }
        data.mass_matrix_factor_dinv[k] = 1.0 / d;
    }
    Ok(())
}

/// `x = L⁻¹ x` (from the root down), `h` the factor (column-major).
#[inline]
fn solve_l(nv: usize, parent: &[usize], h: &[f64], x: &mut [f64]) {
    for i in 0..nv {
        let mut s = x[i];
        let mut j = parent[i];
        while j != NONE {
            s -= h[i + j * nv] * x[j];
            j = parent[j];
        }
        x[i] = s;
    }
}

/// Solves `M x = b` in place with the factor of [`ltdl_factor`]: `x = L⁻¹ D⁻¹ L⁻ᵀ b`.
pub fn ltdl_solve_in_place(model: &Model, data: &Data, x: &mut [f64]) -> Result<(), InputError> {
    check_vec("b", x, model.nv)?;
    let nv = model.nv;
    let parent = &model.dof_parent;
    let h = data.mass_matrix_factor.as_slice();
    // y = L⁻ᵀ b (from the leaves up).
    for i in (0..nv).rev() {
        let xi = x[i];
        let mut j = parent[i];
        while j != NONE {
            x[j] -= h[i + j * nv] * xi;
            j = parent[j];
        }
    }
    // z = D⁻¹ y.
    for (xi, di) in x.iter_mut().zip(data.mass_matrix_factor_dinv.iter()) {
        *xi *= di;
    }
    // x = L⁻¹ z.
    solve_l(nv, parent, h, x);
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
/// `data.mass_matrix_inverse` (`[nv × nv]`): column k solves `M x = e_k`, where `L⁻ᵀ e_k` only touches
/// the ancestors of k.
pub fn mass_matrix_inverse(model: &Model, data: &mut Data) -> Result<(), InputError> {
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
        solve_l(nv, parent, h, x);
    }
    Ok(())
}
