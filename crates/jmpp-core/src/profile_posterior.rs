//! A Bayes estimate of one channel's profile, beside the EM fit of [`crate::profile_fit`]: the
//! posterior mean of `(logit λ, ln σ²)` under a flat prior on the box
//! `[−7, 7] × [−9, 3]`, with the pulse mean held at 0, computed on a 57 × 61 grid.
//!
//! Why: a single object's maximum-likelihood fit often sits on a boundary (λ̂ at its cap, or a
//! slab collapsed to σ̂² ≈ 0 when the pulses are lost in the noise), so the fits of many objects
//! pile up on a few values. A mixture component placed on such a pile has an unbounded
//! likelihood, and a likelihood criterion for the number of classes then keeps adding
//! components (Fig. 11: false births in 95 of 100 repetitions with EM profiles). The posterior
//! mean is a continuous function of the data, is close to the MLE where the data identify the
//! profile, and where they do not it sits inside the box by an amount the data decide. The box
//! is this estimator's one choice: λ from 0.0009 to 0.999 per step, σ from 0.011 to 4.5 (rad or
//! m/s per step). Holding μ at 0 matches Table 1, whose class means are 0.

use crate::mobility::ChannelProfile;

/// Grid of `logit λ`: from, step, points.
const LOGIT_GRID: (f64, f64, usize) = (-7.0, 0.25, 57);
/// Grid of `ln σ²`: from, step, points.
const LN_VARIANCE_GRID: (f64, f64, usize) = (-9.0, 0.2, 61);

/// The posterior-mean profile of samples `a` with noise variances `noise` (μ = 0); `None` for
/// fewer than 10 samples.
///
/// Cost: the log-likelihood at each of the 3,477 grid points is a sum of `a.len()` logarithms
/// `ln((1 − λ)·p₀ₖ + λ·p₁ₖ)`. Written as `ln mₖ + ln((1 − λ)·uₖ + λ·vₖ)` with
/// `mₖ = max(p₀ₖ, p₁ₖ)` (once per σ² column), each normalised factor lies in
/// `[min(λ, 1 − λ), 1] ⊇ [9·10⁻⁴, 1]`, so the factors of [`BLOCK`] samples can be multiplied
/// before one logarithm is taken without underflow: 16 times fewer logarithms, equal to the
/// sample-by-sample sum ([`posterior_mean_profile_exact`]) to rounding.
pub fn posterior_mean_profile(a: &[f64], noise: &[f64]) -> Option<ChannelProfile> {
    let (mut u, mut v) = (vec![0.0; a.len()], vec![0.0; a.len()]);
    posterior_with(a, noise, |p0, p1, column| {
        // Normalise each sample's two densities by the larger (1 when both underflow).
        let mut base = 0.0;
        for (((&q0, &q1), uk), vk) in p0.iter().zip(p1).zip(&mut u).zip(&mut v) {
            let m = q0.max(q1);
            (*uk, *vk) = if m > 0.0 {
                base += m.ln();
                (q0 / m, q1 / m)
            } else {
                base += f64::MIN_POSITIVE.ln();
                (1.0, 1.0)
            };
        }
        for lam in column.iter_mut() {
            let l = *lam;
            let mut ll = base;
            for (bu, bv) in u.chunks(BLOCK).zip(v.chunks(BLOCK)) {
                let product: f64 = bu
                    .iter()
                    .zip(bv)
                    .map(|(&x, &y)| (1.0 - l) * x + l * y)
                    .product();
                ll += product.ln();
            }
            *lam = ll;
        }
    })
}

/// Samples whose normalised likelihood factors are multiplied before one logarithm
/// ([`posterior_mean_profile`]): `(9·10⁻⁴)¹⁶ ≈ 2·10⁻⁴⁹`, far from underflow.
pub const BLOCK: usize = 16;

/// [`posterior_mean_profile`] with one logarithm per sample and grid point: the reference
/// it is tested and benchmarked against (`cargo bench -p jmpp-core --bench posterior`).
pub fn posterior_mean_profile_exact(a: &[f64], noise: &[f64]) -> Option<ChannelProfile> {
    posterior_with(a, noise, |p0, p1, column| {
        for lam in column.iter_mut() {
            let l = *lam;
            *lam = p0
                .iter()
                .zip(p1)
                .map(|(&q0, &q1)| ((1.0 - l) * q0 + l * q1).max(f64::MIN_POSITIVE).ln())
                .sum();
        }
    })
}

/// The grid posterior of both. `column(p₀, p₁, λs)` replaces each λ of one σ² column by the
/// log-likelihood `Σₖ ln((1 − λ)·p₀ₖ + λ·p₁ₖ)` (up to a constant).
fn posterior_with(
    a: &[f64],
    noise: &[f64],
    mut column: impl FnMut(&[f64], &[f64], &mut [f64]),
) -> Option<ChannelProfile> {
    if a.len() < 10 {
        return None;
    }
    let noise_only: Vec<f64> = a
        .iter()
        .zip(noise)
        .map(|(&x, &n)| (-0.5 * x * x / n).exp() / n.sqrt())
        .collect();
    let mut slab = vec![0.0; a.len()];
    let mut values = vec![0.0; LOGIT_GRID.2];
    let mut grid = Vec::with_capacity(LOGIT_GRID.2 * LN_VARIANCE_GRID.2);
    for j in 0..LN_VARIANCE_GRID.2 {
        let ln_var = LN_VARIANCE_GRID.0 + LN_VARIANCE_GRID.1 * j as f64;
        let var = ln_var.exp();
        for ((s, &x), &n) in slab.iter_mut().zip(a).zip(noise) {
            let t = var + n;
            *s = (-0.5 * x * x / t).exp() / t.sqrt();
        }
        for (i, v) in values.iter_mut().enumerate() {
            let logit = LOGIT_GRID.0 + LOGIT_GRID.1 * i as f64;
            *v = 1.0 / (1.0 + (-logit).exp());
        }
        column(&noise_only, &slab, &mut values);
        for (i, &ll) in values.iter().enumerate() {
            grid.push((LOGIT_GRID.0 + LOGIT_GRID.1 * i as f64, ln_var, ll));
        }
    }
    let best = grid.iter().map(|g| g.2).fold(f64::NEG_INFINITY, f64::max);
    let (mut logit, mut ln_var, mut total) = (0.0, 0.0, 0.0);
    for (l, v, ll) in grid {
        let w = (ll - best).exp();
        logit += w * l;
        ln_var += w * v;
        total += w;
    }
    Some(ChannelProfile {
        rate: 1.0 / (1.0 + (-logit / total).exp()),
        mean: 0.0,
        variance: (ln_var / total).exp(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, Normal};

    fn samples(lam: f64, sd: f64, noise_sd: f64, n: usize, seed: u64) -> Vec<f64> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let pulse = Normal::new(0.0, sd).unwrap();
        let noise = Normal::new(0.0, noise_sd).unwrap();
        (0..n)
            .map(|_| {
                let p = if rand::Rng::gen::<f64>(&mut rng) < lam {
                    pulse.sample(&mut rng)
                } else {
                    0.0
                };
                p + noise.sample(&mut rng)
            })
            .collect()
    }

    /// The block products equal the sample-by-sample logarithms to rounding, also with an
    /// outlier whose densities underflow.
    #[test]
    fn fast_and_exact_posteriors_agree() {
        for seed in 1..5 {
            let mut a = samples(0.1, 0.5, 0.2, 300, seed);
            // An outlier whose densities underflow at every grid point.
            a[7] = 1e3;
            let n = vec![0.04; 300];
            let fast = posterior_mean_profile(&a, &n).unwrap();
            let exact = posterior_mean_profile_exact(&a, &n).unwrap();
            assert!(
                (fast.rate - exact.rate).abs() < 1e-12 * exact.rate,
                "{fast:?} {exact:?}"
            );
            assert!((fast.variance - exact.variance).abs() < 1e-12 * exact.variance);
        }
    }

    /// Identified profile (λ = 0.3, σ = 1 against noise 0.1, 1000 samples): the posterior mean
    /// is within sampling error of the truth (λ's standard error ≈ √(0.3·0.7/1000) ≈ 0.015, ln
    /// σ²'s ≈ √(2/300) ≈ 0.08; four of each are allowed).
    #[test]
    fn posterior_mean_recovers_an_identified_profile() {
        let a = samples(0.3, 1.0, 0.1, 1000, 1);
        let p = posterior_mean_profile(&a, &[0.01; 1000]).unwrap();
        assert!((p.rate - 0.3).abs() < 4.0 * 0.015, "{p:?}");
        assert!(p.variance.ln().abs() < 4.0 * 0.08, "{p:?}");
    }

    /// Noise alone: no boundary value. Two noise-only series give different, finite estimates
    /// with small pulse intensity, unlike the EM fit, whose slab collapses.
    #[test]
    fn noise_alone_gives_a_continuous_estimate_inside_the_box() {
        let p1 = posterior_mean_profile(&samples(0.0, 1.0, 0.2, 300, 2), &[0.04; 300]).unwrap();
        let p2 = posterior_mean_profile(&samples(0.0, 1.0, 0.2, 300, 3), &[0.04; 300]).unwrap();
        for p in [p1, p2] {
            assert!(p.rate > 1e-3 && p.rate < 0.999 && p.variance > 1.3e-4 && p.variance < 20.0);
            assert!(p.rate * p.variance < 0.04, "{p:?}");
        }
        assert_ne!(p1, p2);
        assert_eq!(posterior_mean_profile(&[0.0; 9], &[1.0; 9]), None);
    }
}
