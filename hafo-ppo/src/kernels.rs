//! Element-wise passes of the MLP (bias + activation, activation backward, bias gradient),
//! compiled three times: portable, with AVX2+FMA, and with AVX-512 (16 f32 lanes, 32 vector
//! registers for the e^x polynomial of the ELU), the widest the CPU has picked at run time.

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

/// Whether the CPU has AVX-512 F/VL on top of AVX2 and FMA (checked once).
fn has_avx512() -> bool {
    static FLAG: OnceLock<bool> = OnceLock::new();
    *FLAG.get_or_init(|| {
        #[cfg(target_arch = "x86_64")]
        {
            has_avx2_fma()
                && std::is_x86_feature_detected!("avx512f")
                && std::is_x86_feature_detected!("avx512vl")
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            false
        }
    })
}

/// Generates a portable body, AVX2+FMA and AVX-512 copies and a dispatcher for one kernel.
macro_rules! dispatched {
    ($(#[$doc:meta])* fn $name:ident / $avx:ident / $avx512:ident / $body:ident ($($arg:ident: $ty:ty),*)) => {
        $(#[$doc])*
        pub(crate) fn $name<T: Scalar>($($arg: $ty),*) {
            #[cfg(target_arch = "x86_64")]
            if has_avx512() {
                // SAFETY: the CPU supports AVX-512 F/VL, AVX2 and FMA (checked above).
                unsafe { $avx512($($arg),*) };
                return;
            }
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

        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx512f,avx512vl,avx2,fma")]
        unsafe fn $avx512<T: Scalar>($($arg: $ty),*) {
            $body($($arg),*)
        }
    };
}

dispatched! {
    /// `y[r][c] = act(y[r][c] + bias[c])` over a row-major `[rows][bias.len()]` block.
    fn bias_activation / bias_activation_avx2 / bias_activation_avx512 / bias_activation_body(y: &mut [T], bias: &[T], act: Activation)
}

dispatched! {
    /// `dx[r][c] *= act'(y[r][c])` with `y` the activation's output, then `sums[c] += dx[r][c]`
    /// over a row-major `[rows][sums.len()]` block.
    fn activation_backward_sums / activation_backward_sums_avx2 / activation_backward_sums_avx512 / activation_backward_sums_body(dx: &mut [T], y: &[T], act: Activation, sums: &mut [T])
}

dispatched! {
    /// `out[c] += sum_r m[r][c]` over a row-major `[rows][out.len()]` block.
    fn column_sums_add / column_sums_add_avx2 / column_sums_add_avx512 / column_sums_add_body(m: &[T], out: &mut [T])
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
fn activation_backward_sums_body<T: Scalar>(
    dx: &mut [T],
    y: &[T],
    act: Activation,
    sums: &mut [T],
) {
    let cols = sums.len();
    // One match outside the loop so each arm is a tight vectorisable loop.
    macro_rules! rows {
        ($act:expr) => {
            for (drow, yrow) in dx.chunks_exact_mut(cols).zip(y.chunks_exact(cols)) {
                for ((d, &v), s) in drow.iter_mut().zip(yrow).zip(sums.iter_mut()) {
                    *d *= $act.derivative_from_output(v);
                    *s += *d;
                }
            }
        };
    }
    match act {
        Activation::Elu => rows!(Activation::Elu),
        Activation::Tanh => rows!(Activation::Tanh),
        Activation::Relu => rows!(Activation::Relu),
        Activation::Identity => column_sums_add_body(dx, sums),
    }
}

#[inline(always)]
fn column_sums_add_body<T: Scalar>(m: &[T], out: &mut [T]) {
    for row in m.chunks_exact(out.len()) {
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
        let mut sums = [1.0f32; 3];
        column_sums_add(&y0, &mut sums);
        let want0: f32 = 1.0 + y0.iter().step_by(3).sum::<f32>();
        assert!((sums[0] - want0).abs() < 1e-5);
        // Activation derivative through the output, and the column sums of the result.
        for act in [
            Activation::Elu,
            Activation::Tanh,
            Activation::Relu,
            Activation::Identity,
        ] {
            let mut y = y0.clone();
            bias_activation(&mut y, &bias, act);
            let mut dx: Vec<f32> = (0..24).map(|i| 0.1 * i as f32 - 1.0).collect();
            let d0 = dx.clone();
            let mut sums = [0.5f32; 3];
            activation_backward_sums(&mut dx, &y, act, &mut sums);
            let mut want_sums = [0.5f64; 3];
            for i in 0..24 {
                let want = d0[i] as f64 * act.derivative_from_output(y[i] as f64);
                assert!((dx[i] as f64 - want).abs() < 1e-6, "{act:?}");
                want_sums[i % 3] += want;
            }
            for c in 0..3 {
                assert!((sums[c] as f64 - want_sums[c]).abs() < 1e-5, "{act:?}");
            }
        }
    }
}
