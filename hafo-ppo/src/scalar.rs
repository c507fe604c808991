//! The floating-point scalar the numeric kernels are generic over (f32 for training, f64 for
//! gradient checks).

use core::fmt::Debug;
use core::ops::Neg;

/// A real scalar usable in faer matrix products and in the PPO kernels.
pub trait Scalar:
    faer::traits::RealField + Copy + Neg<Output = Self> + Debug + Default + Send + Sync + 'static
{
    /// Converts from f64 (rounding for f32).
    fn from_f64(x: f64) -> Self;
    /// Converts to f64 (exact).
    fn to_f64(self) -> f64;
    /// e^x (a vectorisable polynomial for f32, `std` for f64).
    fn exp(self) -> Self;
    /// Natural logarithm.
    fn ln(self) -> Self;
    /// Square root.
    fn sqrt(self) -> Self;
    /// Larger of two values (NaN-agnostic).
    #[inline(always)]
    fn max(self, other: Self) -> Self {
        if self > other {
            self
        } else {
            other
        }
    }
    /// Smaller of two values (NaN-agnostic).
    #[inline(always)]
    fn min(self, other: Self) -> Self {
        if self < other {
            self
        } else {
            other
        }
    }
}

impl Scalar for f32 {
    #[inline(always)]
    fn from_f64(x: f64) -> Self {
        x as f32
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self as f64
    }
    #[inline(always)]
    fn exp(self) -> Self {
        fast_exp_f32(self)
    }
    #[inline(always)]
    fn ln(self) -> Self {
        f32::ln(self)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f32::sqrt(self)
    }
}

impl Scalar for f64 {
    #[inline(always)]
    fn from_f64(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self
    }
    #[inline(always)]
    fn exp(self) -> Self {
        f64::exp(self)
    }
    #[inline(always)]
    fn ln(self) -> Self {
        f64::ln(self)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
}

/// Branch-free e^x for f32 (relative error below 3e-7 on [-87, 88]), written so that LLVM
/// vectorises loops that call it. Inputs are clamped to [-87.3, 88].
#[inline(always)]
pub fn fast_exp_f32(x: f32) -> f32 {
    // Range reduction x = n ln2 + r, |r| <= ln2/2, with ln2 split in two for accuracy.
    let x = x.clamp(-87.3, 88.0);
    // Round x·log2(e) to the nearest integer n with the 1.5·2^23 trick: the sum's low mantissa
    // bits then hold n itself.
    let shifted = x * core::f32::consts::LOG2_E + 12_582_912.0;
    let n = shifted - 12_582_912.0;
    let r = x - n * 0.693_145_75 - n * 1.428_606_8e-6;
    // Degree-6 polynomial for e^r on the reduced interval.
    let p = 1.0
        + r * (1.0
            + r * (0.5
                + r * (0.166_666_67
                    + r * (0.041_666_668 + r * (0.008_333_452 + r * 0.001_388_949_2)))));
    // Scale by 2^n through the exponent bits, in wrapping integer arithmetic (n + 127 is in
    // [1, 254] after the clamp) so that loops calling this vectorise in every profile.
    let n_int = shifted.to_bits().wrapping_sub(0x4B40_0000);
    p * f32::from_bits(n_int.wrapping_add(127) << 23)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_exp_matches_std() {
        let mut worst = 0.0f64;
        let mut x = -87.0f32;
        while x < 88.0 {
            let e = (x as f64).exp();
            let got = fast_exp_f32(x) as f64;
            worst = worst.max(((got - e) / e).abs());
            x += 0.0137;
        }
        assert!(worst < 3e-7, "worst relative error {worst}");
    }
}
