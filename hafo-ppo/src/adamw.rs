//! AdamW (decoupled weight decay, as `torch.optim.AdamW`) and global gradient-norm clipping.

use crate::scalar::Scalar;
use serde::{Deserialize, Serialize};

/// AdamW hyper-parameters (PyTorch defaults, weight decay 0.01 as FALCON).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct AdamWConfig {
    /// First-moment decay β1.
    pub beta1: f64,
    /// Second-moment decay β2.
    pub beta2: f64,
    /// Denominator epsilon.
    pub eps: f64,
    /// Decoupled weight decay λ (p ← p − lr·λ·p before the Adam step).
    pub weight_decay: f64,
}

impl Default for AdamWConfig {
    fn default() -> Self {
        Self {
            beta1: 0.9,
            beta2: 0.999,
            eps: 1e-8,
            weight_decay: 0.01,
        }
    }
}

/// AdamW state for one parameter vector (one network).
#[derive(Clone, Debug)]
pub struct AdamW<T: Scalar> {
    /// Hyper-parameters.
    pub config: AdamWConfig,
    /// First moments, one per parameter.
    pub m: Vec<T>,
    /// Second moments, one per parameter.
    pub v: Vec<T>,
    /// Number of steps taken.
    pub step: u64,
}

impl<T: Scalar> AdamW<T> {
    /// Zero state for `n` parameters.
    pub fn new(n: usize, config: AdamWConfig) -> Self {
        Self {
            config,
            m: vec![T::from_f64(0.0); n],
            v: vec![T::from_f64(0.0); n],
            step: 0,
        }
    }

    /// Starts a step (increments the step count used by the bias corrections). Call once per
    /// step, then [`AdamW::update`] for each slice of the parameter vector.
    pub fn begin_step(&mut self) {
        self.step += 1;
    }

    /// Updates `params` (which sit at `offset` in this optimiser's parameter vector) with `grads`:
    /// `p ← p(1 − lr·λ)`, `m ← β1 m + (1−β1) g`, `v ← β2 v + (1−β2) g²`,
    /// `p ← p − (lr / (1−β1^t)) · m / (sqrt(v) / sqrt(1−β2^t) + ε)` (PyTorch's arrangement).
    pub fn update(&mut self, offset: usize, params: &mut [T], grads: &[T], lr: f64) {
        let c = self.config;
        let t = self.step.max(1) as i32;
        let bc1 = 1.0 - c.beta1.powi(t);
        let bc2_sqrt = (1.0 - c.beta2.powi(t)).sqrt();
        let decay = T::from_f64(1.0 - lr * c.weight_decay);
        let step_size = T::from_f64(lr / bc1);
        let inv_bc2_sqrt = T::from_f64(1.0 / bc2_sqrt);
        let (b1, b2) = (T::from_f64(c.beta1), T::from_f64(c.beta2));
        let (one_b1, one_b2) = (T::from_f64(1.0 - c.beta1), T::from_f64(1.0 - c.beta2));
        let eps = T::from_f64(c.eps);
        let m = &mut self.m[offset..offset + params.len()];
        let v = &mut self.v[offset..offset + params.len()];
        for (((p, &g), m), v) in params.iter_mut().zip(grads).zip(m).zip(v) {
            *p *= decay;
            *m = b1 * *m + one_b1 * g;
            *v = b2 * *v + one_b2 * g * g;
            let denom = (*v).sqrt() * inv_bc2_sqrt + eps;
            *p -= step_size * *m / denom;
        }
    }
}

/// Euclidean norm over several gradient slices (accumulated in f64).
pub fn grad_norm<T: Scalar>(slices: &[&[T]]) -> f64 {
    slices
        .iter()
        .flat_map(|s| s.iter())
        .map(|&g| {
            let g = g.to_f64();
            g * g
        })
        .sum::<f64>()
        .sqrt()
}

/// Scales the gradients so that their global norm is at most `max_norm`, as
/// `torch.nn.utils.clip_grad_norm_` (factor `max_norm / (norm + 1e-6)` when below 1).
/// Returns the norm before clipping.
pub fn clip_grad_norm<T: Scalar>(slices: &mut [&mut [T]], max_norm: f64) -> f64 {
    let norm = grad_norm(&slices.iter().map(|s| &**s).collect::<Vec<_>>());
    let coef = max_norm / (norm + 1e-6);
    if coef < 1.0 {
        let c = T::from_f64(coef);
        for s in slices.iter_mut() {
            for g in s.iter_mut() {
                *g *= c;
            }
        }
    }
    norm
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clip_scales_to_max_norm() {
        let mut a = vec![3.0f64, 0.0];
        let mut b = vec![4.0f64];
        let n = clip_grad_norm(&mut [&mut a, &mut b], 1.0);
        assert_eq!(n, 5.0);
        let after = grad_norm(&[&a, &b]);
        assert!((after - 5.0 / (5.0 + 1e-6)).abs() < 1e-12);
        let mut c = vec![0.3f64];
        clip_grad_norm(&mut [&mut c], 1.0);
        assert_eq!(c[0], 0.3);
    }
}
