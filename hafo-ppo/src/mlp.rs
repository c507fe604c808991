//! Multi-layer perceptron on faer with hand-written backpropagation.
//!
//! Layout: a batch is row-major `[batch][features]` (one sample contiguous, as environments write
//! it). Layer `l` holds `W_l` row-major `[out][in]` (PyTorch's `Linear.weight` layout) and `b_l`
//! `[out]`, all packed in one flat parameter vector so that optimisers and gradient clipping see a
//! single slice. Forward: `Y = act(X W^T + b)` (no activation on the output layer). Backward:
//! `dW = dY^T X`, `db = sum_rows(dY)`, `dX = dY W`, then `dX *= act'(X)`. Matrix products go through
//! `faer::linalg::matmul::matmul` into preallocated buffers; the bias/activation passes are fused
//! loops compiled for AVX2+FMA when the CPU has it.
//!
//! Both passes walk the batch in blocks of [`Mlp::block_rows`] rows (512 by default) and run every
//! layer on one block before the next, so a block's activations are still in the core's cache when
//! the element-wise pass after each product reads them. The weight gradient is accumulated over
//! the blocks (`dW += dY_blockᵀ X_block`), the bias gradient is summed in the same pass that applies
//! the activation derivative.

use crate::error::PpoError;
use crate::rng::Rng;
use crate::scalar::Scalar;
use faer::linalg::matmul::matmul;
use faer::{Accum, MatMut, MatRef, Par};
use serde::{Deserialize, Serialize};

/// Hidden-layer activation function.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Activation {
    /// ELU with alpha 1: `x` for x > 0, `e^x - 1` otherwise (rsl_rl and FALCON default).
    #[default]
    Elu,
    /// Hyperbolic tangent.
    Tanh,
    /// Rectified linear unit.
    Relu,
    /// No activation.
    Identity,
}

impl Activation {
    /// The activation applied to one pre-activation value.
    #[inline(always)]
    pub fn apply<T: Scalar>(self, x: T) -> T {
        let one = T::from_f64(1.0);
        let zero = T::from_f64(0.0);
        match self {
            Activation::Elu => {
                let e = x.min(zero).exp() - one;
                if x > zero {
                    x
                } else {
                    e
                }
            }
            Activation::Tanh => {
                // tanh(x) = 1 - 2 / (e^{2x} + 1), clamped so e^{2x} stays finite.
                let two = T::from_f64(2.0);
                let c = x.max(T::from_f64(-40.0)).min(T::from_f64(40.0));
                one - two / ((two * c).exp() + one)
            }
            Activation::Relu => x.max(zero),
            Activation::Identity => x,
        }
    }

    /// The derivative expressed through the activation's output `y` (all four allow it).
    #[inline(always)]
    pub fn derivative_from_output<T: Scalar>(self, y: T) -> T {
        let one = T::from_f64(1.0);
        let zero = T::from_f64(0.0);
        match self {
            Activation::Elu => {
                if y > zero {
                    one
                } else {
                    y + one
                }
            }
            Activation::Tanh => one - y * y,
            Activation::Relu => {
                if y > zero {
                    one
                } else {
                    zero
                }
            }
            Activation::Identity => one,
        }
    }
}

/// Weight initialisation scheme.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Init {
    /// PyTorch's `nn.Linear` default: W and b uniform in ±1/sqrt(fan_in) (rsl_rl, FALCON).
    #[default]
    TorchDefault,
    /// Orthogonal weights scaled by `hidden_gain` (hidden layers) or `output_gain` (last layer), zero biases.
    Orthogonal {
        /// Gain of hidden layers (sqrt(2) is usual).
        hidden_gain: f64,
        /// Gain of the output layer (0.01 for actors, 1.0 for critics is usual).
        output_gain: f64,
    },
}

/// A fully connected network with hidden activations and a linear output layer.
#[derive(Clone, Debug)]
pub struct Mlp<T: Scalar> {
    sizes: Vec<usize>,
    activation: Activation,
    params: Vec<T>,
    grads: Vec<T>,
    /// Offset of `W_l` in `params`; `b_l` follows it.
    offsets: Vec<usize>,
    /// `acts[0]` = input copy, `acts[l + 1]` = output of layer `l`, each `[capacity][size]`.
    acts: Vec<Vec<T>>,
    /// Two back-propagation buffers `[block_rows][max width]`.
    scratch: [Vec<T>; 2],
    batch: usize,
    capacity: usize,
    block_rows: usize,
    par: Par,
}

/// Most parameters one network may have (2^28: 1 GiB of f32 weights, and as much again for the gradients and
/// each AdamW moment); a larger network is refused with [`PpoError::InvalidConfig`] rather than aborting on a
/// failed allocation. The paper's networks have about 0.3 M.
pub const MAX_PARAMETERS: usize = 1 << 28;

/// Default rows per block of the blocked passes: a 512-wide block is 1 MiB in f32, so the block's
/// input and output stay in a 2 MiB L2 cache.
pub const DEFAULT_BLOCK_ROWS: usize = 512;

impl<T: Scalar> Mlp<T> {
    /// Builds a network with layer widths `sizes = [input, hidden..., output]`.
    pub fn new(
        sizes: &[usize],
        activation: Activation,
        init: Init,
        rng: &mut Rng,
    ) -> Result<Self, PpoError> {
        if sizes.len() < 2 || sizes.contains(&0) {
            return Err(PpoError::InvalidConfig {
                field: "mlp sizes",
                value: format!("{sizes:?}"),
                reason: "need at least input and output widths, all positive",
            });
        }
        let mut offsets = Vec::with_capacity(sizes.len() - 1);
        let mut n = 0usize;
        for w in sizes.windows(2) {
            offsets.push(n);
            n = w[0]
                .checked_mul(w[1])
                .and_then(|p| p.checked_add(w[1]))
                .and_then(|p| p.checked_add(n))
                .filter(|&total| total <= MAX_PARAMETERS)
                .ok_or_else(|| PpoError::InvalidConfig {
                    field: "mlp sizes",
                    value: format!("{sizes:?}"),
                    reason: "more than MAX_PARAMETERS (2^28) parameters",
                })?;
        }
        if let Init::Orthogonal {
            hidden_gain,
            output_gain,
        } = init
        {
            if !(hidden_gain.is_finite() && output_gain.is_finite()) {
                return Err(PpoError::InvalidConfig {
                    field: "orthogonal init gains",
                    value: format!("{hidden_gain}, {output_gain}"),
                    reason: "must be finite",
                });
            }
        }
        let mut mlp = Self {
            sizes: sizes.to_vec(),
            activation,
            params: vec![T::from_f64(0.0); n],
            grads: vec![T::from_f64(0.0); n],
            offsets,
            acts: vec![Vec::new(); sizes.len()],
            scratch: [Vec::new(), Vec::new()],
            batch: 0,
            capacity: 0,
            block_rows: DEFAULT_BLOCK_ROWS,
            par: Par::Seq,
        };
        mlp.initialise(init, rng);
        Ok(mlp)
    }

    /// Re-draws all parameters with `init`.
    pub fn initialise(&mut self, init: Init, rng: &mut Rng) {
        let layers = self.num_layers();
        for l in 0..layers {
            let (fan_in, fan_out) = (self.sizes[l], self.sizes[l + 1]);
            let w_off = self.offsets[l];
            let b_off = w_off + fan_in * fan_out;
            match init {
                Init::TorchDefault => {
                    let bound = 1.0 / (fan_in as f64).sqrt();
                    for p in &mut self.params[w_off..b_off + fan_out] {
                        *p = T::from_f64(rng.uniform_range(-bound, bound));
                    }
                }
                Init::Orthogonal {
                    hidden_gain,
                    output_gain,
                } => {
                    let gain = if l + 1 == layers {
                        output_gain
                    } else {
                        hidden_gain
                    };
                    let w = orthogonal(fan_out, fan_in, rng);
                    for (p, &v) in self.params[w_off..b_off].iter_mut().zip(&w) {
                        *p = T::from_f64(gain * v);
                    }
                    for p in &mut self.params[b_off..b_off + fan_out] {
                        *p = T::from_f64(0.0);
                    }
                }
            }
        }
    }

    /// Sets the faer parallelism of the matrix products.
    pub fn set_par(&mut self, par: Par) {
        self.par = par;
    }

    /// Rows per block of the blocked forward and backward passes.
    pub fn block_rows(&self) -> usize {
        self.block_rows
    }

    /// Sets the rows per block (at least 1). Results differ from another block size only by the
    /// rounding of the weight-gradient sums.
    pub fn set_block_rows(&mut self, rows: usize) {
        self.block_rows = rows.max(1);
        self.capacity = 0;
    }

    /// Layer widths `[input, hidden..., output]`.
    pub fn sizes(&self) -> &[usize] {
        &self.sizes
    }

    /// Hidden activation.
    pub fn activation(&self) -> Activation {
        self.activation
    }

    /// Number of linear layers.
    pub fn num_layers(&self) -> usize {
        self.sizes.len() - 1
    }

    /// Input width.
    pub fn input_dim(&self) -> usize {
        self.sizes[0]
    }

    /// Output width.
    pub fn output_dim(&self) -> usize {
        self.sizes[self.sizes.len() - 1]
    }

    /// All parameters, packed `[W_0, b_0, W_1, b_1, ...]`.
    pub fn params(&self) -> &[T] {
        &self.params
    }

    /// Mutable parameters.
    pub fn params_mut(&mut self) -> &mut [T] {
        &mut self.params
    }

    /// Gradients of the last [`Mlp::backward`], same packing as the parameters.
    pub fn grads(&self) -> &[T] {
        &self.grads
    }

    /// Parameters and gradients at once (for optimisers).
    pub fn params_and_grads_mut(&mut self) -> (&mut [T], &mut [T]) {
        (&mut self.params, &mut self.grads)
    }

    /// `(weight, bias)` ranges of layer `l` inside the parameter vector.
    pub fn layer_ranges(&self, l: usize) -> (core::ops::Range<usize>, core::ops::Range<usize>) {
        let w_off = self.offsets[l];
        let b_off = w_off + self.sizes[l] * self.sizes[l + 1];
        (w_off..b_off, b_off..b_off + self.sizes[l + 1])
    }

    fn ensure_capacity(&mut self, batch: usize) {
        if batch <= self.capacity {
            return;
        }
        for (buf, &width) in self.acts.iter_mut().zip(&self.sizes) {
            buf.resize(batch * width, T::from_f64(0.0));
        }
        let widest = *self.sizes.iter().max().unwrap_or(&1);
        let rows = self.block_rows.min(batch);
        for buf in &mut self.scratch {
            buf.resize(rows * widest, T::from_f64(0.0));
        }
        self.capacity = batch;
    }

    /// Forward pass over `batch` samples of `x` (`[batch][input]`); returns `[batch][output]`.
    /// Keeps the activations for a following [`Mlp::backward`].
    pub fn forward(&mut self, x: &[T], batch: usize) -> Result<&[T], PpoError> {
        crate::error::check_len("mlp input", batch * self.input_dim(), x.len())?;
        self.ensure_capacity(batch);
        self.batch = batch;
        let layers = self.num_layers();
        let n0 = self.sizes[0];
        // All layers on one block of rows before the next block.
        for r0 in (0..batch).step_by(self.block_rows) {
            let rows = self.block_rows.min(batch - r0);
            self.acts[0][r0 * n0..(r0 + rows) * n0].copy_from_slice(&x[r0 * n0..(r0 + rows) * n0]);
            for l in 0..layers {
                let (n_in, n_out) = (self.sizes[l], self.sizes[l + 1]);
                let (w, b) = self.layer_ranges(l);
                let (lo, hi) = self.acts.split_at_mut(l + 1);
                let input = &lo[l][r0 * n_in..(r0 + rows) * n_in];
                let out = &mut hi[0][r0 * n_out..(r0 + rows) * n_out];
                let weight = MatRef::from_row_major_slice(&self.params[w], n_out, n_in);
                // Y = X W^T.
                matmul(
                    MatMut::from_row_major_slice_mut(out, rows, n_out),
                    Accum::Replace,
                    MatRef::from_row_major_slice(input, rows, n_in),
                    weight.transpose(),
                    T::from_f64(1.0),
                    self.par,
                );
                // Y = act(Y + b), identity on the output layer.
                let act = if l + 1 == layers {
                    Activation::Identity
                } else {
                    self.activation
                };
                crate::kernels::bias_activation(out, &self.params[b], act);
            }
        }
        Ok(&self.acts[layers][..batch * self.output_dim()])
    }

    /// Output of the last forward pass, `[batch][output]`.
    pub fn output(&self) -> &[T] {
        &self.acts[self.num_layers()][..self.batch * self.output_dim()]
    }

    /// Back-propagates `d_out = dL/dY` (`[batch][output]`, batch of the last forward) and
    /// overwrites [`Mlp::grads`] with dL/dθ.
    pub fn backward(&mut self, d_out: &[T]) -> Result<(), PpoError> {
        let batch = self.batch;
        let n_last = self.output_dim();
        crate::error::check_len("mlp output gradient", batch * n_last, d_out.len())?;
        let layers = self.num_layers();
        // Bias gradients are sums over all blocks.
        for l in 0..layers {
            let (_, b) = self.layer_ranges(l);
            self.grads[b].fill(T::from_f64(0.0));
        }
        for (block, r0) in (0..batch).step_by(self.block_rows).enumerate() {
            let rows = self.block_rows.min(batch - r0);
            // The first block overwrites the weight gradients, later blocks add to them.
            let accum = if block == 0 {
                Accum::Replace
            } else {
                Accum::Add
            };
            let [cur, next] = &mut self.scratch;
            let (mut cur, mut next) = (cur, next);
            cur[..rows * n_last].copy_from_slice(&d_out[r0 * n_last..(r0 + rows) * n_last]);
            let b_last = self.offsets[layers - 1] + self.sizes[layers - 1] * n_last;
            crate::kernels::column_sums_add(
                &cur[..rows * n_last],
                &mut self.grads[b_last..b_last + n_last],
            );
            for l in (0..layers).rev() {
                let (n_in, n_out) = (self.sizes[l], self.sizes[l + 1]);
                let w = self.offsets[l]..self.offsets[l] + n_in * n_out;
                let delta_m = MatRef::from_row_major_slice(&cur[..rows * n_out], rows, n_out);
                let input = &self.acts[l][r0 * n_in..(r0 + rows) * n_in];
                // dW (+)= dY^T X.
                matmul(
                    MatMut::from_row_major_slice_mut(&mut self.grads[w.clone()], n_out, n_in),
                    accum,
                    delta_m.transpose(),
                    MatRef::from_row_major_slice(input, rows, n_in),
                    T::from_f64(1.0),
                    self.par,
                );
                if l == 0 {
                    break;
                }
                // dX = dY W, then through the activation of the layer below, adding the
                // column sums (that layer's bias gradient) in the same pass.
                let weight = MatRef::from_row_major_slice(&self.params[w], n_out, n_in);
                let dx = &mut next[..rows * n_in];
                matmul(
                    MatMut::from_row_major_slice_mut(dx, rows, n_in),
                    Accum::Replace,
                    delta_m,
                    weight,
                    T::from_f64(1.0),
                    self.par,
                );
                let b_below = self.offsets[l - 1] + self.sizes[l - 1] * n_in;
                crate::kernels::activation_backward_sums(
                    dx,
                    input,
                    self.activation,
                    &mut self.grads[b_below..b_below + n_in],
                );
                core::mem::swap(&mut cur, &mut next);
            }
        }
        Ok(())
    }

    /// Input gradient is not computed (inputs are data); this helper evaluates the network on one
    /// sample without touching the training caches (for tests and exports).
    pub fn eval_single(&self, x: &[T]) -> Vec<T> {
        let mut h = x.to_vec();
        let layers = self.num_layers();
        for l in 0..layers {
            let (n_in, n_out) = (self.sizes[l], self.sizes[l + 1]);
            let (w, b) = self.layer_ranges(l);
            let wt = &self.params[w];
            let bias = &self.params[b];
            let mut y = vec![T::from_f64(0.0); n_out];
            for (o, yo) in y.iter_mut().enumerate() {
                let mut s = bias[o];
                for i in 0..n_in {
                    s += wt[o * n_in + i] * h[i];
                }
                *yo = if l + 1 == layers {
                    s
                } else {
                    self.activation.apply(s)
                };
            }
            h = y;
        }
        h
    }
}

/// A `rows x cols` matrix (row-major, f64) with orthonormal rows or columns, whichever are fewer,
/// from modified Gram-Schmidt on a Gaussian matrix.
fn orthogonal(rows: usize, cols: usize, rng: &mut Rng) -> Vec<f64> {
    // Orthonormalise the shorter side: vectors of length `len`, `count` of them.
    let (count, len) = if rows <= cols {
        (rows, cols)
    } else {
        (cols, rows)
    };
    let mut v = vec![0.0f64; count * len];
    for x in v.iter_mut() {
        *x = rng.normal_pair().0;
    }
    for i in 0..count {
        for j in 0..i {
            let dot: f64 = (0..len).map(|k| v[i * len + k] * v[j * len + k]).sum();
            for k in 0..len {
                v[i * len + k] -= dot * v[j * len + k];
            }
        }
        let norm = (0..len).map(|k| v[i * len + k].powi(2)).sum::<f64>().sqrt();
        for k in 0..len {
            v[i * len + k] /= norm.max(1e-300);
        }
    }
    if rows <= cols {
        v
    } else {
        // Columns were orthonormalised: transpose into row-major rows x cols.
        let mut out = vec![0.0; rows * cols];
        for c in 0..cols {
            for r in 0..rows {
                out[r * cols + c] = v[c * len + r];
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn forward_matches_scalar_evaluation() {
        let mut rng = Rng::new(5);
        let mut mlp =
            Mlp::<f64>::new(&[3, 7, 5, 2], Activation::Elu, Init::default(), &mut rng).unwrap();
        let x: Vec<f64> = (0..12).map(|i| (i as f64 * 0.37).sin()).collect();
        let y = mlp.forward(&x, 4).unwrap().to_vec();
        for s in 0..4 {
            let r = mlp.eval_single(&x[s * 3..s * 3 + 3]);
            for o in 0..2 {
                assert!((r[o] - y[s * 2 + o]).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn orthogonal_init_is_orthonormal() {
        let mut rng = Rng::new(9);
        for (r, c) in [(4, 9), (9, 4), (5, 5)] {
            let w = orthogonal(r, c, &mut rng);
            let (count, stride_row) = if r <= c { (r, true) } else { (c, false) };
            for i in 0..count {
                for j in 0..count {
                    let dot: f64 = if stride_row {
                        (0..c).map(|k| w[i * c + k] * w[j * c + k]).sum()
                    } else {
                        (0..r).map(|k| w[k * c + i] * w[k * c + j]).sum()
                    };
                    let want = if i == j { 1.0 } else { 0.0 };
                    assert!((dot - want).abs() < 1e-10);
                }
            }
        }
    }

    #[test]
    fn bad_sizes_are_an_error() {
        let mut rng = Rng::new(0);
        assert!(Mlp::<f32>::new(&[3], Activation::Elu, Init::default(), &mut rng).is_err());
        assert!(Mlp::<f32>::new(&[3, 0, 1], Activation::Elu, Init::default(), &mut rng).is_err());
    }
}
