//! Element-wise passes of the MLP (bias + activation, activation backward, bias gradient),
//! compiled twice: portable, and with AVX2+FMA enabled, picked at run time.

use crate::mlp::Activation;
use crate::scalar::Scalar;
use std::sync::OnceLock;

/// Whether the CPU has AVX2 and FMA (checked once).
fn has_avx2_fma() -> bool {
    static FLAG: OnceLock<bool> = OnceLock::new();
    *FLAG.get_or_init(|| {
        #[cfg(target_arch = "x86_64")]
        {
            std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma")
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            false
        }
    })
}

/// Generates a portable body, an AVX2+FMA copy and a dispatcher for one kernel.
macro_rules! dispatched {
    ($(#[$doc:meta])* fn $name:ident / $avx:ident / $body:ident ($($arg:ident: $ty:ty),*)) => {
        $(#[$doc])*
        pub(crate) fn $name<T: Scalar>($($arg: $ty),*) {
            #[cfg(target_arch = "x86_64")]
            if has_avx2_fma() {
                // SAFETY: the CPU supports AVX2 and FMA (checked above).
                unsafe { $avx($($arg),*) };
                return;
            }
            $body($($arg),*)
        }

        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx2,fma")]
        unsafe fn $avx<T: Scalar>($($arg: $ty),*) {
            $body($($arg),*)
        }
    };
}

dispatched! {
    /// `y[r][c] = act(y[r][c] + bias[c])` over a row-major `[rows][bias.len()]` block.
    fn bias_activation / bias_activation_avx2 / bias_activation_body(y: &mut [T], bias: &[T], act: Activation)
}

dispatched! {
    /// `dx[i] *= act'(y[i])` with `y` the activation's output.
    fn activation_backward / activation_backward_avx2 / activation_backward_body(dx: &mut [T], y: &[T], act: Activation)
}

dispatched! {
    /// `out[c] = sum_r m[r][c]` over a row-major `[rows][cols]` block.
    fn column_sums / column_sums_avx2 / column_sums_body(m: &[T], cols: usize, out: &mut [T])
}

#[inline(always)]
fn bias_activation_body<T: Scalar>(y: &mut [T], bias: &[T], act: Activation) {
    let cols = bias.len();
    // One match outside the loop so each arm is a tight vectorisable loop.
    match act {
        Activation::Elu => {
            for row in y.chunks_exact_mut(cols) {
                for (v, &b) in row.iter_mut().zip(bias) {
                    *v = Activation::Elu.apply(*v + b);
                }
            }
        }
        Activation::Tanh => {
            for row in y.chunks_exact_mut(cols) {
                for (v, &b) in row.iter_mut().zip(bias) {
                    *v = Activation::Tanh.apply(*v + b);
                }
            }
        }
        Activation::Relu => {
            for row in y.chunks_exact_mut(cols) {
                for (v, &b) in row.iter_mut().zip(bias) {
                    *v = Activation::Relu.apply(*v + b);
                }
            }
        }
        Activation::Identity => {
            for row in y.chunks_exact_mut(cols) {
                for (v, &b) in row.iter_mut().zip(bias) {
                    *v += b;
                }
            }
        }
    }
}

#[inline(always)]
fn activation_backward_body<T: Scalar>(dx: &mut [T], y: &[T], act: Activation) {
    match act {
        Activation::Elu => {
            for (d, &v) in dx.iter_mut().zip(y) {
                *d *= Activation::Elu.derivative_from_output(v);
            }
        }
        Activation::Tanh => {
            for (d, &v) in dx.iter_mut().zip(y) {
                *d *= Activation::Tanh.derivative_from_output(v);
            }
        }
        Activation::Relu => {
            for (d, &v) in dx.iter_mut().zip(y) {
                *d *= Activation::Relu.derivative_from_output(v);
            }
        }
        Activation::Identity => {}
    }
}

#[inline(always)]
fn column_sums_body<T: Scalar>(m: &[T], cols: usize, out: &mut [T]) {
    out.fill(T::from_f64(0.0));
    for row in m.chunks_exact(cols) {
        for (o, &v) in out.iter_mut().zip(row) {
            *o += v;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kernels_match_scalar_definitions() {
        let y0: Vec<f32> = (0..24).map(|i| (i as f32 - 11.0) * 0.3).collect();
        let bias = [0.1f32, -0.2, 0.3];
        for act in [
            Activation::Elu,
            Activation::Tanh,
            Activation::Relu,
            Activation::Identity,
        ] {
            let mut y = y0.clone();
            bias_activation(&mut y, &bias, act);
            for (i, (&got, &x)) in y.iter().zip(&y0).enumerate() {
                let pre = (x + bias[i % 3]) as f64;
                let want = match act {
                    Activation::Elu => {
                        if pre > 0.0 {
                            pre
                        } else {
                            pre.exp() - 1.0
                        }
                    }
                    Activation::Tanh => pre.tanh(),
                    Activation::Relu => pre.max(0.0),
                    Activation::Identity => pre,
                };
                assert!(
                    (got as f64 - want).abs() < 1e-6,
                    "{act:?} {pre} {got} {want}"
                );
            }
        }
        let mut sums = [0.0f32; 3];
        column_sums(&y0, 3, &mut sums);
        let want0: f32 = y0.iter().step_by(3).sum();
        assert!((sums[0] - want0).abs() < 1e-6);
    }
}
