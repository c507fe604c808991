//! The crate's hand-vectorised kernels, each beside the plain version it must agree with.
//!
//! Every kernel here has a plain form that is always compiled (it is what non-x86 targets run, and what the
//! tests at the bottom compare the vector form with on x86), so the algorithms that call these kernels read as
//! ordinary arithmetic and the intrinsics stay in this one file:
//!
//! | kernel | vector form | plain form | used by |
//! |---|---|---|---|
//! | [`Pair6::dot`]: `sᵀ f` for a fixed 6-vector `f` | SSE2 lane pairs | [`dot6_plain`] | CRBA's column products |
//! | [`origin_inertia`]: a body inertia expressed in another frame | SSE2 | [`origin_inertia_plain`] | CRBA, `M⁻¹` |
//! | [`has_avx2_fma`]: whether whole passes may be compiled for AVX2 + FMA | - | - | `M⁻¹` by articulated bodies |
//!
//! SSE2 is part of the x86-64 baseline, so the SSE2 forms need no run-time check.

use nalgebra::{Matrix3, Vector3};

use crate::spatial::{Inertia, OriginInertia, SE3};

/// A 6-vector `f` prepared for many dot products `sᵀ f` (three SSE2 lane pairs on x86-64).
#[derive(Clone, Copy)]
pub(crate) struct Pair6 {
    #[cfg(target_arch = "x86_64")]
    p: [core::arch::x86_64::__m128d; 3],
    #[cfg(not(target_arch = "x86_64"))]
    p: [f64; 6],
}

impl Pair6 {
    /// Prepares `f`.
    #[inline(always)]
    pub(crate) fn new(f: &[f64; 6]) -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            use core::arch::x86_64::_mm_set_pd;
            // SAFETY: SSE2 is part of the x86-64 baseline.
            unsafe {
                Self {
                    p: [
                        _mm_set_pd(f[1], f[0]),
                        _mm_set_pd(f[3], f[2]),
                        _mm_set_pd(f[5], f[4]),
                    ],
                }
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            Self { p: *f }
        }
    }

    /// `sᵀ f`, summed as [`dot6_plain`] sums it (so both forms give the same bits).
    #[inline(always)]
    pub(crate) fn dot(&self, s: &[f64; 6]) -> f64 {
        #[cfg(target_arch = "x86_64")]
        {
            use core::arch::x86_64::*;
            // SAFETY: SSE2 is part of the x86-64 baseline; `s` is six contiguous f64 (unaligned loads).
            unsafe {
                let s01 = _mm_loadu_pd(s.as_ptr());
                let s23 = _mm_loadu_pd(s.as_ptr().add(2));
                let s45 = _mm_loadu_pd(s.as_ptr().add(4));
                let acc = _mm_add_pd(
                    _mm_add_pd(_mm_mul_pd(s01, self.p[0]), _mm_mul_pd(s23, self.p[1])),
                    _mm_mul_pd(s45, self.p[2]),
                );
                _mm_cvtsd_f64(acc) + _mm_cvtsd_f64(_mm_unpackhi_pd(acc, acc))
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            dot6_plain(s, &self.p)
        }
    }
}

/// `sᵀ f` as `(s0 f0 + s2 f2 + s4 f4) + (s1 f1 + s3 f3 + s5 f5)`: the even and the odd lanes of
/// [`Pair6::dot`].
#[cfg_attr(target_arch = "x86_64", allow(dead_code))]
#[inline(always)]
pub(crate) fn dot6_plain(s: &[f64; 6], f: &[f64; 6]) -> f64 {
    (s[0] * f[0] + s[2] * f[2] + s[4] * f[4]) + (s[1] * f[1] + s[3] * f[3] + s[5] * f[5])
}

/// The body inertia `i` (given in frame `b`) expressed about the origin of frame `a`:
/// `c = R com + t`, `I = R I_c Rᵀ + m (|c|² 1 − c cᵀ)`.
#[inline(always)]
pub(crate) fn origin_inertia(i: &Inertia, a_from_b: &SE3) -> OriginInertia {
    #[cfg(target_arch = "x86_64")]
    {
        origin_inertia_sse2(i, a_from_b)
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        origin_inertia_plain(i, a_from_b)
    }
}

/// [`origin_inertia`] on scalars.
#[cfg_attr(target_arch = "x86_64", allow(dead_code))]
#[inline(always)]
pub(crate) fn origin_inertia_plain(i: &Inertia, a_from_b: &SE3) -> OriginInertia {
    let r = &a_from_b.rotation;
    let c = r * i.com + a_from_b.translation;
    let m = i.mass;
    // R I_c Rᵀ is symmetric: the lower triangle mirrors the upper.
    let a = r * i.rotational_inertia_at_com;
    let row = |k: usize, l: usize| a.row(k).transpose().dot(&r.row(l).transpose());
    let cc = c.norm_squared();
    let (xx, yy, zz) = (
        row(0, 0) + m * (cc - c.x * c.x),
        row(1, 1) + m * (cc - c.y * c.y),
        row(2, 2) + m * (cc - c.z * c.z),
    );
    let (xy, xz, yz) = (
        row(0, 1) - m * c.x * c.y,
        row(0, 2) - m * c.x * c.z,
        row(1, 2) - m * c.y * c.z,
    );
    OriginInertia {
        mass: m,
        first_moment: c * m,
        rotational: Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz),
    }
}

/// [`origin_inertia`] with each 3-vector column held as an (x, y) SSE2 pair plus a scalar z: about 40 %
/// fewer instructions than the plain form, which CRBA runs once per body.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn origin_inertia_sse2(i: &Inertia, a_from_b: &SE3) -> OriginInertia {
    use core::arch::x86_64::*;
    let r = a_from_b.rotation.data.0;
    let ic = i.rotational_inertia_at_com.data.0;
    let t = &a_from_b.translation;
    let m = i.mass;
    // SAFETY: SSE2 is part of the x86-64 baseline; every load reads two f64 of a [f64; 3].
    unsafe {
        let xy = |v: &[f64; 3]| _mm_loadu_pd(v.as_ptr());
        let splat = |v: f64| _mm_set1_pd(v);
        let (r0, r1, r2) = (xy(&r[0]), xy(&r[1]), xy(&r[2]));
        // Σ_m column_m w_m for the columns of R: ((x, y) pair, z).
        let comb = |w: [f64; 3]| {
            let p = _mm_add_pd(
                _mm_add_pd(_mm_mul_pd(r0, splat(w[0])), _mm_mul_pd(r1, splat(w[1]))),
                _mm_mul_pd(r2, splat(w[2])),
            );
            (p, r[0][2] * w[0] + r[1][2] * w[1] + r[2][2] * w[2])
        };
        // A = R I_c by columns, then column l of A Rᵀ = Σ_m A_m R[l][m].
        let a = [comb(ic[0]), comb(ic[1]), comb(ic[2])];
        let bcol = |l: usize| {
            let w = [r[0][l], r[1][l], r[2][l]];
            let p = _mm_add_pd(
                _mm_add_pd(
                    _mm_mul_pd(a[0].0, splat(w[0])),
                    _mm_mul_pd(a[1].0, splat(w[1])),
                ),
                _mm_mul_pd(a[2].0, splat(w[2])),
            );
            (p, a[0].1 * w[0] + a[1].1 * w[1] + a[2].1 * w[2])
        };
        let (b0, b1, b2) = (bcol(0), bcol(1), bcol(2));
        let lo = |p: __m128d| _mm_cvtsd_f64(p);
        let hi = |p: __m128d| _mm_cvtsd_f64(_mm_unpackhi_pd(p, p));
        let (cxy, cz) = comb([i.com.x, i.com.y, i.com.z]);
        let (cx, cy, cz) = (lo(cxy) + t.x, hi(cxy) + t.y, cz + t.z);
        let cc = cx * cx + cy * cy + cz * cz;
        let (xx, yy, zz) = (
            lo(b0.0) + m * (cc - cx * cx),
            hi(b1.0) + m * (cc - cy * cy),
            b2.1 + m * (cc - cz * cz),
        );
        let (xy_, xz, yz) = (
            lo(b1.0) - m * cx * cy,
            lo(b2.0) - m * cx * cz,
            hi(b2.0) - m * cy * cz,
        );
        OriginInertia {
            mass: m,
            first_moment: Vector3::new(cx * m, cy * m, cz * m),
            rotational: Matrix3::new(xx, xy_, xz, xy_, yy, yz, xz, yz, zz),
        }
    }
}

/// Whether the CPU has AVX2 and FMA (checked once), for passes compiled a second time with those features.
#[cfg(target_arch = "x86_64")]
pub(crate) fn has_avx2_fma() -> bool {
    static FLAG: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    *FLAG.get_or_init(|| {
        std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma")
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn finite() -> impl Strategy<Value = f64> {
        -10.0..10.0f64
    }

    proptest! {
        /// The vector dot product gives the plain one's bits.
        #[test]
        fn pair6_dot_is_the_plain_dot(f in prop::array::uniform6(finite()), s in prop::array::uniform6(finite())) {
            prop_assert_eq!(Pair6::new(&f).dot(&s).to_bits(), dot6_plain(&s, &f).to_bits());
        }

        /// The vector origin inertia agrees with the plain one (their sums differ in order) and with the
        /// spatial-algebra transform.
        #[test]
        fn origin_inertia_is_the_plain_one(
            mass in 0.01..20.0f64,
            com in prop::array::uniform3(-0.5..0.5f64),
            diag in prop::array::uniform3(0.001..0.5f64),
            rpy in prop::array::uniform3(-3.1..3.1f64),
            xyz in prop::array::uniform3(-2.0..2.0f64),
        ) {
            let i = Inertia::new(
                mass,
                Vector3::from(com),
                Matrix3::from_diagonal(&Vector3::from(diag)),
            );
            let x = SE3::from_rpy_xyz(rpy, xyz);
            let v = origin_inertia(&i, &x).matrix();
            let p = origin_inertia_plain(&i, &x).matrix();
            let scale = 1.0 + p.amax();
            prop_assert!((v - p).amax() <= 1e-14 * scale, "{}", (v - p).amax());
            prop_assert!((p - i.transformed(&x).matrix()).amax() <= 1e-13 * scale);
        }
    }
}
