//! Constraint rows grouped by what they act through, and the Delassus matrix through the tree-sparse
//! factor of the mass matrix.
//!
//! Every row of the program is `J_i v = s_iᵀ (G v)` for a small *source* `G`: a contact row on body b
//! acts through the body's world twist `V_b = Σ_k S_k v_k` (S_k the world motion subspaces of b's
//! chain of ancestor dofs), with `s = (d, p × d)` for a row direction d at the world point p (the
//! point velocity is `V_lin + V_ang × p`); a joint-limit row acts through one velocity coordinate. So
//! the Delassus matrix `A = J M̃⁻¹ Jᵀ` is `A_ij = s_iᵀ Λ_ab s_j` with the 6 × 6 (or 1 × 1) blocks
//! `Λ_ab = G_a M̃⁻¹ G_bᵀ = Y_aᵀ D⁻¹ Y_b`, `Y = L⁻ᵀ Gᵀ` (M̃ = Lᵀ D L, the crate's LTDL layout). `Y_a` is
//! non-zero only on a's chain, so it costs O(depth²) per source, and `Λ_ab` sums over the dofs the two
//! chains share. The per-row work is then a few 6-vector products instead of an nv-long row each.

use nalgebra::{DVector, Matrix6xX};

use crate::spatial::Motion;

/// Marks a body without a source in [`RowSources::source_of_body`].
const NONE: usize = usize::MAX;

/// What a source's six coordinates are.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum SourceKind {
    /// The world twist of a body (all six coordinates).
    Body(usize),
    /// One velocity coordinate (only coordinate 0 is used).
    Dof(usize),
}

/// One source: its chain of dofs and the reductions of the step's vectors to its coordinates.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Source {
    /// Which coordinates.
    pub kind: SourceKind,
    /// The body whose dof chain (leaf first, in `SimModel::chains`) carries the source.
    pub chain_body: usize,
    /// Offset of the source's `Y` entries (one 6-vector per chain dof) in [`RowSources::y`].
    pub y_start: usize,
    /// `G v` (the body's world twist, or the dof's rate).
    pub vel: [f64; 6],
    /// `G a₀` (free acceleration reduced to the source).
    pub acc_free: [f64; 6],
    /// `Σ s_i f_i` over the source's rows (the wrench the constraint forces apply).
    pub wrench: [f64; 6],
}

/// The sources of the current rows and every buffer of the Delassus computation (fixed capacity).
#[derive(Clone, Debug)]
pub(crate) struct RowSources {
    /// The sources, in order of first use by a row.
    pub sources: Vec<Source>,
    /// Per body: index of its `Body` source, or `NONE`.
    source_of_body: Vec<usize>,
    /// Per row: its source.
    pub row_source: Vec<usize>,
    /// Per row: its coordinates `s_i` in the source.
    pub row_s: Vec<[f64; 6]>,
    /// `Y = L⁻ᵀ Gᵀ` of every source, one 6-vector per chain dof.
    y: Vec<[f64; 6]>,
    /// Rows grouped by source: `grouped[group_start[a]..group_start[a + 1]]` are a's rows.
    group_start: Vec<usize>,
    grouped: Vec<usize>,
    /// Per row scratch `Λ_ab s_j`.
    u: Vec<[f64; 6]>,
}

/// `a · b` for 6-vectors.
#[inline(always)]
fn dot6(a: &[f64; 6], b: &[f64; 6]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3] + a[4] * b[4] + a[5] * b[5]
}

/// Column `k` of the world motion subspaces as a 6-vector.
#[inline(always)]
fn subspace(jac: &Matrix6xX<f64>, k: usize) -> [f64; 6] {
    let c = &jac.as_slice()[6 * k..6 * k + 6];
    [c[0], c[1], c[2], c[3], c[4], c[5]]
}

impl RowSources {
    /// Buffers for up to `rows` rows, `sources` sources and `dofs` chain dofs summed over the sources.
    pub(crate) fn with_capacity(njoints: usize, rows: usize, sources: usize, dofs: usize) -> Self {
        Self {
            sources: Vec::with_capacity(sources),
            source_of_body: vec![NONE; njoints],
            row_source: Vec::with_capacity(rows),
            row_s: Vec::with_capacity(rows),
            y: Vec::with_capacity(dofs),
            group_start: Vec::with_capacity(sources + 1),
            grouped: Vec::with_capacity(rows),
            u: Vec::with_capacity(rows),
        }
    }

    /// Forgets the rows and sources of the last step.
    pub(crate) fn clear(&mut self) {
        for s in &self.sources {
            if let SourceKind::Body(b) = s.kind {
                self.source_of_body[b] = NONE;
            }
        }
        self.sources.clear();
        self.row_source.clear();
        self.row_s.clear();
        self.y.clear();
    }

    fn push_source(&mut self, kind: SourceKind, chain_body: usize, chain_len: usize) -> usize {
        self.sources.push(Source {
            kind,
            chain_body,
            y_start: self.y.len(),
            vel: [0.0; 6],
            acc_free: [0.0; 6],
            wrench: [0.0; 6],
        });
        self.y.resize(self.y.len() + chain_len, [0.0; 6]);
        self.sources.len() - 1
    }

    /// Adds a row acting on body `b` through the world-point direction row `s = (d, p × d)`.
    pub(crate) fn push_body_row(&mut self, b: usize, chain_len: usize, s: [f64; 6]) {
        let mut src = self.source_of_body[b];
        if src == NONE {
            src = self.push_source(SourceKind::Body(b), b, chain_len);
            self.source_of_body[b] = src;
        }
        self.row_source.push(src);
        self.row_s.push(s);
    }

    /// Adds a row `sign · v[dof]` (a joint limit); `chain_body` is the body of the dof's joint.
    pub(crate) fn push_dof_row(
        &mut self,
        dof: usize,
        chain_body: usize,
        chain_len: usize,
        sign: f64,
    ) {
        let src = self.push_source(SourceKind::Dof(dof), chain_body, chain_len);
        self.row_source.push(src);
        self.row_s.push([sign, 0.0, 0.0, 0.0, 0.0, 0.0]);
    }

    /// `G` of source `a` at chain dof `k`.
    #[inline(always)]
    fn g_at(kind: SourceKind, jac: &Matrix6xX<f64>, k: usize) -> [f64; 6] {
        match kind {
            SourceKind::Body(_) => subspace(jac, k),
            SourceKind::Dof(d) if d == k => [1.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            SourceKind::Dof(_) => [0.0; 6],
        }
    }

    /// Reduces v and a₀ to every source: `vel = G v` (body twists taken from `twists`), `acc_free = G a₀`.
    pub(crate) fn reduce(
        &mut self,
        chains: &[Vec<usize>],
        jac: &Matrix6xX<f64>,
        twists: &[Motion],
        v: &[f64],
        acc_free: &[f64],
    ) {
        for s in &mut self.sources {
            match s.kind {
                SourceKind::Body(b) => {
                    s.vel = twists[b].to_vector().into();
                    let mut a = [0.0; 6];
                    for &k in &chains[s.chain_body] {
                        let g = subspace(jac, k);
                        for c in 0..6 {
                            a[c] += g[c] * acc_free[k];
                        }
                    }
                    s.acc_free = a;
                }
                SourceKind::Dof(d) => {
                    s.vel = [v[d], 0.0, 0.0, 0.0, 0.0, 0.0];
                    s.acc_free = [acc_free[d], 0.0, 0.0, 0.0, 0.0, 0.0];
                }
            }
        }
    }

    /// `(J_i v, J_i a₀)` of row `i` (after [`RowSources::reduce`]).
    #[inline]
    pub(crate) fn row_velocity_and_free_acc(&self, i: usize) -> (f64, f64) {
        let s = &self.row_s[i];
        let src = &self.sources[self.row_source[i]];
        (dot6(s, &src.vel), dot6(s, &src.acc_free))
    }

    /// Writes row `i` of the constraint Jacobian densely into `out` (`[nv]`).
    pub(crate) fn dense_row(
        &self,
        chains: &[Vec<usize>],
        jac: &Matrix6xX<f64>,
        i: usize,
        out: &mut [f64],
    ) {
        out.fill(0.0);
        let s = &self.row_s[i];
        let src = &self.sources[self.row_source[i]];
        for &k in &chains[src.chain_body] {
            out[k] = dot6(s, &Self::g_at(src.kind, jac, k));
        }
    }

    /// Number of rows.
    pub(crate) fn len(&self) -> usize {
        self.row_source.len()
    }

    /// Writes the Delassus matrix of the rows into `h` (row-major `n × n`, both triangles), from the
    /// factor `factor` (`[nv × nv]`, the crate's LTDL layout: `(k, i)` holds `L[k][i]` for an ancestor
    /// `i` of `k`) and `dinv` (1 / D).
    pub(crate) fn delassus(
        &mut self,
        chains: &[Vec<usize>],
        jac: &Matrix6xX<f64>,
        factor: &[f64],
        dinv: &DVector<f64>,
        nv: usize,
        h: &mut [f64],
    ) {
        let n = self.row_source.len();
        let ns = self.sources.len();
        // Y = L⁻ᵀ Gᵀ on each source's chain: leaf first, each dof's entry moves to its ancestors.
        for s in &self.sources {
            let chain = &chains[s.chain_body];
            let y = &mut self.y[s.y_start..s.y_start + chain.len()];
            for (yk, &k) in y.iter_mut().zip(chain) {
                *yk = Self::g_at(s.kind, jac, k);
            }
            for (pos, &i) in chain.iter().enumerate() {
                let yi = y[pos];
                if yi == [0.0; 6] {
                    continue;
                }
                for (yj, &j) in y[pos + 1..].iter_mut().zip(&chain[pos + 1..]) {
                    let l = factor[i + j * nv];
                    for c in 0..6 {
                        yj[c] -= l * yi[c];
                    }
                }
            }
        }
        // Rows grouped by source (counting sort, stable).
        self.group_start.clear();
        self.group_start.resize(ns + 1, 0);
        for &a in &self.row_source {
            self.group_start[a + 1] += 1;
        }
        for a in 0..ns {
            self.group_start[a + 1] += self.group_start[a];
        }
        self.grouped.clear();
        self.grouped.resize(n, 0);
        self.u.clear();
        self.u.resize(n, [0.0; 6]);
        let mut fill = 0;
        for a in 0..ns {
            for (r, &src) in self.row_source.iter().enumerate() {
                if src == a {
                    self.grouped[fill] = r;
                    fill += 1;
                }
            }
        }
        // Blocks Λ_ab = Σ over the shared chain of Y_a[k] Y_b[k]ᵀ / D_k, then A_ij = s_iᵀ Λ_ab s_j.
        for a in 0..ns {
            let sa = self.sources[a];
            let ca = &chains[sa.chain_body];
            for b in a..ns {
                let sb = self.sources[b];
                let cb = &chains[sb.chain_body];
                // Chains are leaf first and end at the root: the shared dofs are a common suffix.
                let mut t = 0;
                while t < ca.len() && t < cb.len() && ca[ca.len() - 1 - t] == cb[cb.len() - 1 - t] {
                    t += 1;
                }
                if t == 0 {
                    continue;
                }
                let ya = &self.y[sa.y_start + ca.len() - t..sa.y_start + ca.len()];
                let yb = &self.y[sb.y_start + cb.len() - t..sb.y_start + cb.len()];
                let mut lam = [[0.0; 6]; 6];
                for ((ya, yb), &k) in ya.iter().zip(yb).zip(&ca[ca.len() - t..]) {
                    let d = dinv[k];
                    for (r, row) in lam.iter_mut().enumerate() {
                        let w = ya[r] * d;
                        for c in 0..6 {
                            row[c] += w * yb[c];
                        }
                    }
                }
                let rows_b = &self.grouped[self.group_start[b]..self.group_start[b + 1]];
                for &j in rows_b {
                    let s = &self.row_s[j];
                    let mut u = [0.0; 6];
                    for (ur, row) in u.iter_mut().zip(&lam) {
                        *ur = dot6(row, s);
                    }
                    self.u[j] = u;
                }
                let rows_a = &self.grouped[self.group_start[a]..self.group_start[a + 1]];
                for &i in rows_a {
                    let si = &self.row_s[i];
                    for &j in rows_b {
                        if a == b && j < i {
                            continue;
                        }
                        let val = dot6(si, &self.u[j]);
                        h[i * n + j] = val;
                        h[j * n + i] = val;
                    }
                }
            }
        }
    }

    /// `τ += Jᵀ f` from the row forces `f`: per source the wrench `Σ s_i f_i`, then `Gᵀ` of it.
    pub(crate) fn add_transpose_times(
        &mut self,
        chains: &[Vec<usize>],
        jac: &Matrix6xX<f64>,
        f: &[f64],
        tau: &mut [f64],
    ) {
        for s in &mut self.sources {
            s.wrench = [0.0; 6];
        }
        for ((&a, s), &fi) in self.row_source.iter().zip(&self.row_s).zip(f) {
            let w = &mut self.sources[a].wrench;
            for c in 0..6 {
                w[c] += s[c] * fi;
            }
        }
        for s in &self.sources {
            match s.kind {
                SourceKind::Body(_) => {
                    for &k in &chains[s.chain_body] {
                        tau[k] += dot6(&subspace(jac, k), &s.wrench);
                    }
                }
                SourceKind::Dof(d) => tau[d] += s.wrench[0],
            }
        }
    }
}
