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
/// Writes `data.mass_matrix_factor` (strictly lower part = L, diagonal = D; other entries untouched
/// and meaningless) and `data.mass_matrix_factor_dinv` (`[nv]`, 1 / D). Fails if a pivot is not > 0.
pub fn ltdl_factor(model: &Model, data: &mut Data) -> Result<(), InputError> {
    let nv = model.nv;
    let parent = &model.dof_parent;
    let h = &mut data.mass_matrix_factor;
    let m = &data.mass_matrix;
    // Copy the lower triangle on each branch (H[k][i] for i an ancestor of k, and the diagonal).
    for k in 0..nv {
        let mut i = k;
        while i != NONE {
            h[(k, i)] = m[(k, i)];
            i = parent[i];
        }
    }
    // Eliminate from the leaves: for each ancestor i of k, H[i][j] -= H[k][i] H[k][j] / H[k][k].
    for k in (0..nv).rev() {
        let d = h[(k, k)];
        if d.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
            return Err(InputError::NotPositiveDefinite { dof: k, value: d });
        }
        let mut i = parent[k];
        while i != NONE {
            let a = h[(k, i)] / d;
            let mut j = i;
            while j != NONE {
                let hkj = h[(k, j)];
                h[(i, j)] -= a * hkj;
                j = parent[j];
            }
            h[(k, i)] = a;
            i = parent[i];
        }
        data.mass_matrix_factor_dinv[k] = 1.0 / d;
    }
    Ok(())
}

/// Solves `M x = b` in place with the factor of [`ltdl_factor`]: `x = L⁻¹ D⁻¹ L⁻ᵀ b`.
pub fn ltdl_solve_in_place(model: &Model, data: &Data, x: &mut [f64]) -> Result<(), InputError> {
    check_vec("b", x, model.nv)?;
    let nv = model.nv;
    let parent = &model.dof_parent;
    let h = &data.mass_matrix_factor;
    // y = L⁻ᵀ b (from the leaves up).
    for i in (0..nv).rev() {
        let xi = x[i];
        let mut j = parent[i];
        while j != NONE {
            x[j] -= h[(i, j)] * xi;
            j = parent[j];
        }
    }
    // z = D⁻¹ y.
    for (xi, di) in x.iter_mut().zip(data.mass_matrix_factor_dinv.iter()) {
        *xi *= di;
    }
    // x = L⁻¹ z (from the root down).
    for i in 0..nv {
        let mut s = x[i];
        let mut j = parent[i];
        while j != NONE {
            s -= h[(i, j)] * x[j];
            j = parent[j];
        }
        x[i] = s;
    }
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

/// The full inverse of the mass matrix from the factor of [`ltdl_factor`], into `data.mass_matrix_inverse`
/// (`[nv × nv]`), by solving against each unit vector.
pub fn mass_matrix_inverse(model: &Model, data: &mut Data) -> Result<(), InputError> {
    let nv = model.nv;
    let mut inv = std::mem::replace(
        &mut data.mass_matrix_inverse,
        nalgebra::DMatrix::zeros(0, 0),
    );
    for k in 0..nv {
        let mut col = inv.column_mut(k);
        col.fill(0.0);
        col[k] = 1.0;
        ltdl_solve_in_place(model, data, col.as_mut_slice())?;
    }
    data.mass_matrix_inverse = inv;
    Ok(())
}
