//! A fast `sin_cos` for joint angles: Cody-Waite reduction by π/2 and fdlibm's minimax polynomials on
//! [-π/4, π/4] (within ~1 ulp), inlined instead of two libm calls. Falls back to the
//! standard library for |x| > 1e5 and non-finite input.

// The constants are fdlibm's published values, kept digit for digit.
#![allow(clippy::excessive_precision)]

const INV_PIO2: f64 = std::f64::consts::FRAC_2_PI;
const ROUND_SHIFT: f64 = 6_755_399_441_055_744.0;
const PIO2_1: f64 = 1.570_796_326_734_125_614_17;
const PIO2_1T: f64 = 6.077_100_506_506_192_249_32e-11;

const S1: f64 = -1.666_666_666_666_663_243_48e-1;
const S2: f64 = 8.333_333_333_322_489_461_24e-3;
const S3: f64 = -1.984_126_982_985_794_931_34e-4;
const S4: f64 = 2.755_731_370_707_006_767_89e-6;
const S5: f64 = -2.505_076_025_340_686_341_95e-8;
const S6: f64 = 1.589_690_995_211_550_102_21e-10;

const C1: f64 = 4.166_666_666_666_660_190_37e-2;
const C2: f64 = -1.388_888_888_887_410_957_49e-3;
const C3: f64 = 2.480_158_728_947_672_941_78e-5;
const C4: f64 = -2.755_731_435_139_066_330_35e-7;
const C5: f64 = 2.087_572_321_298_174_827_90e-9;
const C6: f64 = -1.135_964_755_778_819_482_65e-11;

/// `(sin x, cos x)`.
#[inline(always)]
pub(crate) fn sin_cos(x: f64) -> (f64, f64) {
    if x.is_nan() || x.abs() >= 1e5 {
        return x.sin_cos();
    }
    // Reduce: x = k π/2 + r, |r| <= π/4 (k·PIO2_1 is exact for |k| < 2^20).
    // Rounding by adding and removing 1.5·2^52 (exact for |k| < 2^51; ties go to even, which keeps
    // |r| <= π/4) avoids a libm `round` call on targets without SSE4.1.
    let k = (x * INV_PIO2 + ROUND_SHIFT) - ROUND_SHIFT;
    let r = (x - k * PIO2_1) - k * PIO2_1T;
    let z = r * r;
    let s = r + r * z * (S1 + z * (S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)))));
    let hz = 0.5 * z;
    let w = 1.0 - hz;
    let c =
        w + (((1.0 - w) - hz) + z * z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6))))));
    // Rotate by the quadrant without branches (random angles make a `match` mispredict): odd
    // quadrants swap sin and cos, then bit 1 of k flips the sine's sign and bit 1 of k + 1 the cosine's.
    let k = k as i64 as u64;
    let swap = (k & 1).wrapping_neg();
    let (sb, cb) = (s.to_bits(), c.to_bits());
    let sin = (sb & !swap) | (cb & swap);
    let cos = (cb & !swap) | (sb & swap);
    (
        f64::from_bits(sin ^ ((k & 2) << 62)),
        f64::from_bits(cos ^ ((k.wrapping_add(1) & 2) << 62)),
    )
}

#[cfg(test)]
mod tests {
    #[test]
    fn matches_std_within_a_few_ulp() {
        let mut worst: f64 = 0.0;
        let mut x = -40.0;
        while x < 40.0 {
            let (s, c) = super::sin_cos(x);
            worst = worst.max((s - x.sin()).abs()).max((c - x.cos()).abs());
            x += 0.000_731;
        }
        assert!(worst < 4e-16, "worst {worst:e}");
        assert!(super::sin_cos(f64::NAN).0.is_nan());
        assert_eq!(super::sin_cos(1e6), 1e6f64.sin_cos());
    }
}
