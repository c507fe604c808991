//! The inverse of the joint-space mass matrix straight from q, in O(nv · depth) (the articulated-body
//! recursion run on all unit torques at once, world frame, as in Carpentier & Mansard, RSS 2018).
//!
//! With zero velocity and zero gravity, ABA maps a torque τ to `M⁻¹ τ`; running it on the nv columns of the
//! identity together gives `M⁻¹`. The articulated inertias `IA_i`, `U_i = IA_i S_i` and `D_i` do not depend on
//! τ. What does is carried as blocks over columns of the identity:
//!
//! * pass 2 (leaves to root): the bias force `p_i` of every column lives in one shared `6 × nv` buffer `F`
//!   (non-zero only on the columns of the strict subtree of i, which are disjoint between siblings and
//!   contiguous in a depth-first dof order). Row block i of a partial result is `D_i⁻¹ (e_i - S_iᵀ F)` on the
//!   subtree of i; then `F += U_i · partial_i` on that subtree hands the children's bias to the parent;
//! * pass 3 (root to leaves): `M⁻¹[i, k] = partial_i[k] - (U_i D_i⁻¹)ᵀ A_parent[:, k]`, and the accelerations
//!   `A_i[:, k] = A_parent[:, k] + S_i M⁻¹[i, k]` for k ≥ the first dof of i (enough by symmetry). `A` is kept
//!   per tree depth: a body overwrites its depth's level, which only its own subtree reads afterwards.
//!
//! `F` and `A` are stored as six contiguous rows of nv, so every inner loop runs over a contiguous column range.

use crate::cholesky::{ltdl_factor, mass_matrix_inverse};
use crate::crba::{crba, write_world_subspace};
use crate::data::Data;
use crate::error::{check_vec, InputError};
use crate::forward_kinematics::placement_step;
use crate::model::Model;
use crate::spatial::OriginInertia;
use nalgebra::{Cholesky, Matrix6, SMatrix, U6};

/// The inverse of the joint-space mass matrix, `M(q)⁻¹`, computed from q directly (articulated-body
/// recursion on all unit torques, O(nv · depth)), armature included exactly as [`crba`] puts it on the
/// diagonal of M.
///
/// Writes `data.mass_matrix_inverse` (`[nv × nv]`, both triangles), plus `data.parent_from_body`,
/// `data.world_from_body` and `data.joint_jacobians` (world motion subspaces, as [`crba`]). It does not
/// write `data.mass_matrix` nor its factor.
///
/// Prefer it over [`crba`] + [`ltdl_factor`] + [`mass_matrix_inverse`] when only `M⁻¹` is needed: on the G1
/// free flyer (nv 35) it takes about 30 % less time than that sequence. When M itself or its factor is also
/// needed (solves), the three-step sequence gives all of them. Models whose subtrees are not contiguous in
/// dof order (joints not in depth-first order) fall back to that sequence (and then also write
/// `data.mass_matrix` and its factor).
///
/// Fails with [`InputError::WrongLength`] / [`InputError::NonFinite`] on a bad q, with the configuration
/// errors of the other algorithms (e.g. a zero quaternion), and with [`InputError::NotPositiveDefinite`] if a
/// joint's articulated inertia `Sᵀ IA S + armature` is not positive definite.
pub fn mass_matrix_inverse_from_q(
    model: &Model,
    data: &mut Data,
    q: &[f64],
) -> Result<(), InputError> {
    check_vec("q", q, model.nq)?;
    if !model.contiguous_subtrees {
        crba(model, data, q)?;
        ltdl_factor(model, data)?;
        return mass_matrix_inverse(model, data);
    }
    #[cfg(target_arch = "x86_64")]
    if crate::simd::has_avx2_fma() {
        // SAFETY: the CPU supports AVX2 and FMA (checked just above).
        return unsafe { by_articulated_bodies_avx2(model, data, q) };
    }
    by_articulated_bodies(model, data, q)
}

/// [`by_articulated_bodies`] compiled for AVX2 + FMA (4-lane column sweeps).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn by_articulated_bodies_avx2(
    model: &Model,
    data: &mut Data,
    q: &[f64],
) -> Result<(), InputError> {
    by_articulated_bodies(model, data, q)
}

/// The three passes (q already checked, subtrees contiguous).
#[inline(always)]
fn by_articulated_bodies(model: &Model, data: &mut Data, q: &[f64]) -> Result<(), InputError> {
    let nj = model.njoints();
    let nv = model.nv;
    // Pass 1 (root to leaves): placements, world motion subspaces, world rigid inertias.
    for i in 1..nj {
        placement_step(model, data, i, q)?;
        let j = &model.joints[i];
        let omi = data.world_from_body[i];
        write_world_subspace(&j.jtype, &omi, j.idx_v, &mut data.joint_jacobians);
        data.articulated_inertia[i] =
            OriginInertia::from_inertia(&model.bodies[i].inertia, &omi).matrix();
    }
    // Pass 2 (leaves to root).
    data.minv_force.fill(0.0);
    for i in (1..nj).rev() {
        if model.joints[i].nv == 6 {
            backward_node::<6>(model, data, i)?;
        } else {
            backward_scalar(model, data, i)?;
        }
    }
    // Pass 3 (root to leaves).
    for i in 1..nj {
        if model.joints[i].nv == 6 {
            forward_node::<6>(model, data, i);
        } else {
            forward_scalar(model, data, i);
        }
    }
    // Mirror the rows written (columns k ≥ i of row i) into the other triangle.
    let inv = data.mass_matrix_inverse.as_mut_slice();
    for k in 1..nv {
        // Row k, columns 0..k, from column k of the rows above (a strided read, no bounds checks).
        let (above, rest) = inv.split_at_mut(k * nv);
        for (x, y) in rest[..k].iter_mut().zip(above[k..].iter().step_by(nv)) {
            *x = *y;
        }
    }
    Ok(())
}

/// `out[k] += Σ_c w[c] x[c][k]` over `out`'s length.
#[inline(always)]
fn add_comb<const N: usize>(out: &mut [f64], w: &[f64; N], x: [&[f64]; N]) {
    let n = out.len();
    let x = x.map(|s| &s[..n]);
    for k in 0..n {
        let mut s = 0.0;
        for c in 0..N {
            s += w[c] * x[c][k];
        }
        out[k] += s;
    }
}

/// `out[k] = base[k] + Σ_c w[c] x[c][k]` over `out`'s length.
#[inline(always)]
fn set_comb<const N: usize>(out: &mut [f64], base: &[f64], w: &[f64; N], x: [&[f64]; N]) {
    let n = out.len();
    let base = &base[..n];
    let x = x.map(|s| &s[..n]);
    for k in 0..n {
        let mut s = base[k];
        for c in 0..N {
            s += w[c] * x[c][k];
        }
        out[k] = s;
    }
}

/// The six rows of a `6 × nv` structure-of-arrays block, each restricted to columns `lo..hi`.
#[inline(always)]
fn rows6(buf: &[f64], nv: usize, lo: usize, hi: usize) -> [&[f64]; 6] {
    [
        &buf[lo..hi],
        &buf[nv + lo..nv + hi],
        &buf[2 * nv + lo..2 * nv + hi],
        &buf[3 * nv + lo..3 * nv + hi],
        &buf[4 * nv + lo..4 * nv + hi],
        &buf[5 * nv + lo..5 * nv + hi],
    ]
}

/// The six rows of a `6 × nv` structure-of-arrays block, mutable, each restricted to columns `lo..hi`.
#[inline(always)]
fn rows6_mut(buf: &mut [f64], nv: usize, lo: usize, hi: usize) -> [&mut [f64]; 6] {
    let (r0, rest) = buf.split_at_mut(nv);
    let (r1, rest) = rest.split_at_mut(nv);
    let (r2, rest) = rest.split_at_mut(nv);
    let (r3, rest) = rest.split_at_mut(nv);
    let (r4, rest) = rest.split_at_mut(nv);
    let r5 = &mut rest[..nv];
    [
        &mut r0[lo..hi],
        &mut r1[lo..hi],
        &mut r2[lo..hi],
        &mut r3[lo..hi],
        &mut r4[lo..hi],
        &mut r5[lo..hi],
    ]
}

/// `p[r][c] += a[r][c] - x[r] y[c]` on 6 × 6 matrices.
#[inline(always)]
fn add_rank1_update(p: &mut Matrix6<f64>, a: &Matrix6<f64>, x: &[f64; 6], y: &[f64; 6]) {
    let (p, a) = (p.as_mut_slice(), a.as_slice());
    for c in 0..6 {
        for r in 0..6 {
            p[6 * c + r] += a[6 * c + r] - x[r] * y[c];
        }
    }
}

/// Pass 2 at a joint with one dof (scalar D), the partial row and the bias update in one sweep over the
/// subtree's columns.
#[inline(always)]
fn backward_scalar(model: &Model, data: &mut Data, i: usize) -> Result<(), InputError> {
    let nv = model.nv;
    let j = &model.joints[i];
    let iv = j.idx_v;
    let hi = iv + model.dof_subtree[iv];
    let p = j.parent.0;
    let ia = &data.articulated_inertia[i];
    let sv = data.joint_jacobians.as_slice();
    let s: [f64; 6] = std::array::from_fn(|c| sv[6 * iv + c]);
    let ias = ia.as_slice();
    // U = IA S, as the sum of IA's columns.
    let mut u = [0.0; 6];
    for (c, sc) in s.iter().enumerate() {
        for (r, ur) in u.iter_mut().enumerate() {
            *ur += ias[6 * c + r] * sc;
        }
    }
    let d = (s[0] * u[0] + s[1] * u[1])
        + (s[2] * u[2] + s[3] * u[3])
        + (s[4] * u[4] + s[5] * u[5])
        + model.armature[iv];
    if d.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
        return Err(InputError::NotPositiveDefinite { dof: iv, value: d });
    }
    let dinv = 1.0 / d;
    let w: [f64; 6] = s.map(|x| -x * dinv);
    let ud: [f64; 6] = u.map(|x| x * dinv);
    data.minv_ud[i].as_mut_slice()[..6].copy_from_slice(&ud);
    let row = &mut data.mass_matrix_inverse.as_mut_slice()[iv * nv..(iv + 1) * nv];
    row[hi..].fill(0.0);
    let row = &mut row[iv..hi];
    row[0] = dinv;
    let n = row.len();
    let [f0, f1, f2, f3, f4, f5] = rows6_mut(data.minv_force.as_mut_slice(), nv, iv, hi);
    if p == 0 {
        for k in 1..n {
            row[k] = (w[0] * f0[k] + w[1] * f1[k])
                + (w[2] * f2[k] + w[3] * f3[k])
                + (w[4] * f4[k] + w[5] * f5[k]);
        }
        return Ok(());
    }
    // Partial row -D⁻¹ Sᵀ F on the descendants, then F += U · partial (F is zero on the own column).
    let (f0, f1, f2, f3, f4, f5) = (
        &mut f0[..n],
        &mut f1[..n],
        &mut f2[..n],
        &mut f3[..n],
        &mut f4[..n],
        &mut f5[..n],
    );
    f0[0] = ud[0];
    f1[0] = ud[1];
    f2[0] = ud[2];
    f3[0] = ud[3];
    f4[0] = ud[4];
    f5[0] = ud[5];
    partial_row_and_bias(row, f0, f1, f2, f3, f4, f5, &w, &u);
    let (lo, hi) = data.articulated_inertia.split_at_mut(i);
    add_rank1_update(&mut lo[p], &hi[0], &ud, &u);
    Ok(())
}

/// Pass 3 at a joint with one dof: its row of `M⁻¹` for columns ≥ its dof and, if it has children, its
/// accelerations, in one sweep.
#[inline(always)]
fn forward_scalar(model: &Model, data: &mut Data, i: usize) {
    let nv = model.nv;
    let j = &model.joints[i];
    let iv = j.idx_v;
    let has_children = model.dof_subtree[iv] > 1;
    let p = j.parent.0;
    let level = model.supports[i].len() - 1;
    let block = 6 * nv;
    let (before, here) = data.minv_accel.split_at_mut(level * block);
    let row = &mut data.mass_matrix_inverse.as_mut_slice()[iv * nv + iv..(iv + 1) * nv];
    let n = row.len();
    let sv = data.joint_jacobians.as_slice();
    let s: [f64; 6] = std::array::from_fn(|c| sv[6 * iv + c]);
    if p == 0 {
        if has_children {
            let [a0, a1, a2, a3, a4, a5] = rows6_mut(&mut here[..block], nv, iv, nv);
            let (a0, a1, a2, a3, a4, a5) = (
                &mut a0[..n],
                &mut a1[..n],
                &mut a2[..n],
                &mut a3[..n],
                &mut a4[..n],
                &mut a5[..n],
            );
            for k in 1..n {
                let m = row[k];
                a0[k] = s[0] * m;
                a1[k] = s[1] * m;
                a2[k] = s[2] * m;
                a3[k] = s[3] * m;
                a4[k] = s[4] * m;
                a5[k] = s[5] * m;
            }
        }
        return;
    }
    let udm = data.minv_ud[i].as_slice();
    let w: [f64; 6] = std::array::from_fn(|c| -udm[c]);
    let [p0, p1, p2, p3, p4, p5] = rows6(&before[(level - 1) * block..], nv, iv, nv);
    let (p0, p1, p2, p3, p4, p5) = (&p0[..n], &p1[..n], &p2[..n], &p3[..n], &p4[..n], &p5[..n]);
    // M⁻¹[i, k] = partial[i, k] - (U D⁻¹)ᵀ A_parent[:, k].
    macro_rules! mk {
        ($k:expr) => {{
            let k = $k;
            row[k]
                + ((w[0] * p0[k] + w[1] * p1[k]) + (w[2] * p2[k] + w[3] * p3[k]))
                + (w[4] * p4[k] + w[5] * p5[k])
        }};
    }
    if !has_children {
        for k in 0..n {
            row[k] = mk!(k);
        }
        return;
    }
    row[0] = mk!(0);
    let [a0, a1, a2, a3, a4, a5] = rows6_mut(&mut here[..block], nv, iv, nv);
    row_and_accel(row, a0, a1, a2, a3, a4, a5, p0, p1, p2, p3, p4, p5, &w, &s);
}

/// Pass 2 sweep of a one-dof joint over its descendants' columns `1..` (separate arguments, so the
/// compiler knows the rows do not overlap): `row = w · F`, then `F += u row`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn partial_row_and_bias(
    row: &mut [f64],
    f0: &mut [f64],
    f1: &mut [f64],
    f2: &mut [f64],
    f3: &mut [f64],
    f4: &mut [f64],
    f5: &mut [f64],
    w: &[f64; 6],
    u: &[f64; 6],
) {
    let n = row.len();
    let (f0, f1, f2, f3, f4, f5) = (
        &mut f0[..n],
        &mut f1[..n],
        &mut f2[..n],
        &mut f3[..n],
        &mut f4[..n],
        &mut f5[..n],
    );
    for k in 1..n {
        let x = (w[0] * f0[k] + w[1] * f1[k])
            + (w[2] * f2[k] + w[3] * f3[k])
            + (w[4] * f4[k] + w[5] * f5[k]);
        row[k] = x;
        f0[k] += u[0] * x;
        f1[k] += u[1] * x;
        f2[k] += u[2] * x;
        f3[k] += u[3] * x;
        f4[k] += u[4] * x;
        f5[k] += u[5] * x;
    }
}

/// Pass 3 sweep of a one-dof joint with children over columns `1..`: `row += w · A_parent`, then
/// `A = A_parent + s row`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn row_and_accel(
    row: &mut [f64],
    a0: &mut [f64],
    a1: &mut [f64],
    a2: &mut [f64],
    a3: &mut [f64],
    a4: &mut [f64],
    a5: &mut [f64],
    p0: &[f64],
    p1: &[f64],
    p2: &[f64],
    p3: &[f64],
    p4: &[f64],
    p5: &[f64],
    w: &[f64; 6],
    s: &[f64; 6],
) {
    let n = row.len();
    let (a0, a1, a2, a3, a4, a5) = (
        &mut a0[..n],
        &mut a1[..n],
        &mut a2[..n],
        &mut a3[..n],
        &mut a4[..n],
        &mut a5[..n],
    );
    let (p0, p1, p2, p3, p4, p5) = (&p0[..n], &p1[..n], &p2[..n], &p3[..n], &p4[..n], &p5[..n]);
    for k in 1..n {
        let m = row[k]
            + ((w[0] * p0[k] + w[1] * p1[k]) + (w[2] * p2[k] + w[3] * p3[k]))
            + (w[4] * p4[k] + w[5] * p5[k]);
        row[k] = m;
        a0[k] = p0[k] + s[0] * m;
        a1[k] = p1[k] + s[1] * m;
        a2[k] = p2[k] + s[2] * m;
        a3[k] = p3[k] + s[3] * m;
        a4[k] = p4[k] + s[4] * m;
        a5[k] = p5[k] + s[5] * m;
    }
}

/// Pass 2 at joint `i` with `N` dofs: D⁻¹, the partial rows of `M⁻¹` on the subtree, the bias handed to
/// the parent and the parent's articulated inertia.
#[inline(always)]
fn backward_node<const N: usize>(
    model: &Model,
    data: &mut Data,
    i: usize,
) -> Result<(), InputError> {
    let nv = model.nv;
    let j = &model.joints[i];
    let iv = j.idx_v;
    let (mid, hi) = (iv + N, iv + model.dof_subtree[iv]);
    let p = j.parent.0;
    let ia = data.articulated_inertia[i];
    let s = data.joint_jacobians.fixed_view::<6, N>(0, iv).into_owned();
    let u: SMatrix<f64, 6, N> = ia * s;
    let mut d: SMatrix<f64, N, N> = s.transpose() * u;
    for m in 0..N {
        d[(m, m)] += model.armature[iv + m];
    }
    let dinv: SMatrix<f64, N, N> = if N == 1 {
        let x = d[(0, 0)];
        if x.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
            return Err(InputError::NotPositiveDefinite { dof: iv, value: x });
        }
        SMatrix::<f64, N, N>::from_element(1.0 / x)
    } else {
        // N == 6 (free flyer).
        let d6 = d.fixed_view::<6, 6>(0, 0).into_owned();
        let chol = Cholesky::<f64, U6>::new(d6).ok_or_else(|| InputError::NotPositiveDefinite {
            dof: iv,
            value: d6.determinant(),
        })?;
        let inv6: Matrix6<f64> = chol.inverse();
        SMatrix::<f64, N, N>::from_fn(|r, c| inv6[(r, c)])
    };
    // W = S D⁻¹: the descendant part of the partial rows is -Wᵀ F.
    let w: SMatrix<f64, 6, N> = s * dinv;
    let f = data.minv_force.as_slice();
    let inv = data.mass_matrix_inverse.as_mut_slice();
    for m in 0..N {
        let row = &mut inv[(iv + m) * nv..(iv + m + 1) * nv];
        for (mm, x) in row[iv..mid].iter_mut().enumerate() {
            *x = dinv[(m, mm)];
        }
        let desc = &mut row[mid..hi];
        desc.fill(0.0);
        let wm: [f64; 6] = std::array::from_fn(|c| -w[(c, m)]);
        add_comb::<6>(desc, &wm, rows6(f, nv, mid, hi));
        row[hi..].fill(0.0);
    }
    if p != 0 {
        let ud: SMatrix<f64, 6, N> = u * dinv;
        data.minv_ud[i].fixed_view_mut::<6, N>(0, 0).copy_from(&ud);
        // F[:, subtree] += U · partial rows (F is zero on the own columns so far).
        let inv = data.mass_matrix_inverse.as_slice();
        let f = data.minv_force.as_mut_slice();
        let rows: [&[f64]; N] =
            std::array::from_fn(|m| &inv[(iv + m) * nv + iv..(iv + m) * nv + hi]);
        for c in 0..6 {
            let uc: [f64; N] = std::array::from_fn(|m| u[(c, m)]);
            add_comb::<N>(&mut f[c * nv + iv..c * nv + hi], &uc, rows);
        }
        let ia_a = ia - ud * u.transpose();
        data.articulated_inertia[p] += ia_a;
    }
    Ok(())
}

/// Pass 3 at joint `i` with `N` dofs: its rows of `M⁻¹` for columns ≥ its first dof, then its accelerations
/// for the columns its descendants need.
#[inline(always)]
fn forward_node<const N: usize>(model: &Model, data: &mut Data, i: usize) {
    let nv = model.nv;
    let j = &model.joints[i];
    let iv = j.idx_v;
    let mid = iv + N;
    let has_children = model.dof_subtree[iv] > N;
    let p = j.parent.0;
    let level = model.supports[i].len() - 1;
    let block = 6 * nv;
    let (before, here) = data.minv_accel.split_at_mut(level * block);
    let inv = data.mass_matrix_inverse.as_mut_slice();
    if p != 0 {
        // M⁻¹[i, k] = partial[i, k] - (U D⁻¹)ᵀ A_parent[:, k].
        let ap = &before[(level - 1) * block..];
        let ud = &data.minv_ud[i];
        for m in 0..N {
            let wm: [f64; 6] = std::array::from_fn(|c| -ud[(c, m)]);
            add_comb::<6>(
                &mut inv[(iv + m) * nv + iv..(iv + m + 1) * nv],
                &wm,
                rows6(ap, nv, iv, nv),
            );
        }
    }
    if has_children {
        let s = data.joint_jacobians.fixed_view::<6, N>(0, iv);
        let rows: [&[f64]; N] =
            std::array::from_fn(|m| &inv[(iv + m) * nv + mid..(iv + m + 1) * nv]);
        let a = &mut here[..block];
        for c in 0..6 {
            let sc: [f64; N] = std::array::from_fn(|m| s[(c, m)]);
            let out = &mut a[c * nv + mid..(c + 1) * nv];
            if p != 0 {
                let ap =
                    &before[(level - 1) * block + c * nv + mid..(level - 1) * block + (c + 1) * nv];
                set_comb::<N>(out, ap, &sc, rows);
            } else {
                out.fill(0.0);
                add_comb::<N>(out, &sc, rows);
            }
        }
    }
}

#[cfg(test)]
mod tests;
