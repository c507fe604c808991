//! The projector onto the null space of the stacked, weighted task Jacobian, in which the posture task
//! acts (so it never biases the task solution), computed on the rows' nonzero spans with a profile
//! Cholesky factor of the Gram matrix.

use super::solver::IkSolver;
use super::task::nonzero_span;

impl IkSolver {
    /// The projector `N = I − Jᵀ (J Jᵀ + εI)⁻¹ J` onto the null space of the stacked, weighted task
    /// Jacobian (ε = 1e-6 regularises singular configurations), into `projector` (row-major n × n).
    ///
    /// Every row of `J` is zero outside a span of columns (the joints that move its task), so the
    /// Gram matrix, its Cholesky factor and `Y = L⁻¹ J` are computed on the spans only: for two
    /// hands on disjoint arms the Gram matrix is block diagonal and the work drops about fourfold.
    pub(super) fn null_space_projector(&mut self) {
        let n = self.joints.len();
        // Stack the weighted task rows, with each row's nonzero column span.
        self.stacked.clear();
        self.spans.clear();
        for (task, s) in self.tasks.iter().zip(&self.scratch) {
            for r in 0..task.kind.rows() {
                let w = s.weight[r].sqrt();
                if w > 0.0 {
                    let row = &s.jacobian[r * n..(r + 1) * n];
                    self.stacked.extend(row.iter().map(|v| w * v));
                    self.spans.push(nonzero_span(row));
                }
            }
        }
        let m = self.stacked.len() / n;
        let (jw, spans) = (&self.stacked, &mut self.spans);
        // Gram matrix G = J Jᵀ + εI (lower triangle; zero where two rows' spans do not overlap).
        self.gram.clear();
        self.gram.resize(m * m, 0.0);
        let g = &mut self.gram;
        for a in 0..m {
            for b in 0..=a {
                let (lo, hi) = (spans[a].0.max(spans[b].0), spans[a].1.min(spans[b].1));
                let dot: f64 = if lo < hi {
                    jw[a * n + lo..a * n + hi]
                        .iter()
                        .zip(&jw[b * n + lo..b * n + hi])
                        .map(|(x, y)| x * y)
                        .sum()
                } else {
                    0.0
                };
                g[a * m + b] = dot + if a == b { 1e-6 } else { 0.0 };
            }
        }
        // Profile of each Gram row (first nonzero entry): the Cholesky factor keeps it.
        self.profile.clear();
        self.profile
            .extend((0..m).map(|i| (0..i).find(|&k| g[i * m + k] != 0.0).unwrap_or(i)));
        let first = &self.profile;
        // Cholesky factor L (lower, in place), inner products over the common profile only.
        for j in 0..m {
            let mut d = g[j * m + j];
            for k in first[j]..j {
                d -= g[j * m + k] * g[j * m + k];
            }
            let d = d.max(1e-12).sqrt();
            g[j * m + j] = d;
            for i in j + 1..m {
                if first[i] > j {
                    continue;
                }
                let mut v = g[i * m + j];
                for k in first[i].max(first[j])..j {
                    v -= g[i * m + k] * g[j * m + k];
                }
                g[i * m + j] = v / d;
            }
        }
        // Y = L⁻¹ J (m × n), so that Jᵀ G⁻¹ J = Yᵀ Y; each row's span widens by the rows it uses.
        let mut y = std::mem::take(&mut self.relative);
        y.clear();
        y.extend_from_slice(jw);
        for i in 0..m {
            let (mut lo, mut hi) = spans[i];
            for k in first[i]..i {
                let l = g[i * m + k];
                if l == 0.0 {
                    continue;
                }
                let (klo, khi) = spans[k];
                if klo >= khi {
                    continue;
                }
                let (row_k, row_i) = (k * n, i * n);
                for c in klo..khi {
                    y[row_i + c] -= l * y[row_k + c];
                }
                (lo, hi) = if lo < hi {
                    (lo.min(klo), hi.max(khi))
                } else {
                    (klo, khi)
                };
            }
            spans[i] = (lo, hi);
            let d = g[i * m + i];
            for v in &mut y[i * n + lo..i * n + hi] {
                *v /= d;
            }
        }
        // N = I − Σ_i y_iᵀ y_i over each row's span, upper triangle then mirrored.
        let p = &mut self.projector;
        p.iter_mut().for_each(|v| *v = 0.0);
        for a in 0..n {
            p[a * n + a] = 1.0;
        }
        for (i, row) in y[..m * n].chunks_exact(n).enumerate() {
            let (lo, hi) = spans[i];
            for a in lo..hi {
                let ya = row[a];
                if ya == 0.0 {
                    continue;
                }
                for (pb, &yb) in p[a * n + a..a * n + hi].iter_mut().zip(&row[a..hi]) {
                    *pb -= ya * yb;
                }
            }
        }
        for a in 0..n {
            for b in 0..a {
                p[a * n + b] = p[b * n + a];
            }
        }
        y.truncate(6 * n);
        y.resize(6 * n, 0.0);
        self.relative = y;
    }
}
