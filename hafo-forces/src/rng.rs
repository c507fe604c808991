//! Seeding and the few distributions the models draw from.

use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// The generator every model owns: ChaCha8, seeded with `rand::SeedableRng::seed_from_u64`.
pub type ForceRng = ChaCha8Rng;

/// A well-mixed per-environment seed from a base seed (SplitMix64 of `base ⊕ golden·(env + 1)`), so that
/// environment `i` of a batch gets an independent, reproducible stream.
#[must_use]
pub fn env_seed(base: u64, env: usize) -> u64 {
    let mut z = base
        ^ (env as u64)
            .wrapping_add(1)
            .wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Uniform draw in `[lo, hi)`; returns `lo` when `lo == hi` (never panics on an empty range).
pub(crate) fn uniform(rng: &mut ForceRng, lo: f64, hi: f64) -> f64 {
    lo + (hi - lo) * rng.random::<f64>()
}

/// Uniform draw from a `(min, max)` pair.
pub(crate) fn uniform_pair(rng: &mut ForceRng, range: (f64, f64)) -> f64 {
    uniform(rng, range.0, range.1)
}

/// Dirichlet(1, 1, 1) sample: three unit exponentials, normalised (uniform on the 2-simplex).
pub(crate) fn dirichlet3(rng: &mut ForceRng) -> [f64; 3] {
    // −ln(1 − U) with U ∈ [0, 1) is finite and >= 0.
    let e: [f64; 3] = std::array::from_fn(|_| -(1.0 - rng.random::<f64>()).ln());
    let s: f64 = e.iter().sum();
    if s > 0.0 {
        e.map(|x| x / s)
    } else {
        [1.0 / 3.0; 3]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn env_seeds_differ_and_repeat() {
        assert_eq!(env_seed(7, 3), env_seed(7, 3));
        assert_ne!(env_seed(7, 3), env_seed(7, 4));
        assert_ne!(env_seed(7, 0), env_seed(8, 0));
    }

    #[test]
    fn dirichlet_is_on_the_simplex() {
        let mut rng = ForceRng::seed_from_u64(1);
        let mut mean = [0.0; 3];
        for _ in 0..3000 {
            let w = dirichlet3(&mut rng);
            assert!(w.iter().all(|x| (0.0..=1.0).contains(x)));
            assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-12);
            for k in 0..3 {
                mean[k] += w[k] / 3000.0;
            }
        }
        // Each component has mean 1/3 (standard deviation of the mean ≈ 0.004).
        assert!(
            mean.iter().all(|m| (m - 1.0 / 3.0).abs() < 0.03),
            "{mean:?}"
        );
        assert_eq!(uniform(&mut rng, 2.0, 2.0), 2.0);
    }
}
