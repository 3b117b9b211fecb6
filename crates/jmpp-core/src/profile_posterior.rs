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
//!
//! Each sample follows eq. (2)'s spike-and-slab law with a [`SampleDensity`]: Gaussian noise
//! and slab (the paper's reading, [`posterior_mean_profile`]), or, for heading changes, the
//! projected normal law on the circle ([`SampleDensity::Angular`]), which wraps and has the
//! heavy tails of a heading measured at a speed comparable to the velocity error. Fig. 11
//! uses the Gaussian by default; docs/REPRODUCING.md gives what each does there.

use crate::mobility::ChannelProfile;

/// Grid of `logit λ`: from, step, points.
const LOGIT_GRID: (f64, f64, usize) = (-7.0, 0.25, 57);
/// Grid of `ln σ²`: from, step, points.
const LN_VARIANCE_GRID: (f64, f64, usize) = (-9.0, 0.2, 61);

/// How one sample is distributed about the pulse, given its total variance `v` (the noise's,
/// plus the slab's `σ²` when a pulse happened).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SampleDensity {
    /// `N(0, v)`: the paper's eq. (2) with Gaussian estimation noise.
    Gaussian,
    /// A heading change `â_θ = wrap(Δθ)/dt`: the angle `Δθ = â_θ·dt` follows the **projected
    /// normal** (angular Gaussian) law of the direction of a 2D vector `N((κ, 0), I)`, with
    /// `κ² = 1 / (v dt²)`:
    ///
    /// ```text
    /// f(Δθ) = e^{−κ²/2} / (2π) · [1 + x Φ(x)/φ(x)],   x = κ cos Δθ
    /// ```
    ///
    /// (Mardia & Jupp, *Directional Statistics*, 2000, §3.5.6). For small `v` it is `N(0, v)`;
    /// as `v` grows it tends to the uniform law on the circle. Two things the Gaussian gets
    /// wrong and this gets right: a heading measured at a speed comparable to the velocity
    /// error flips by up to ±π far more often than a Gaussian tail allows (in Fig. 11's
    /// scenario such flips made slow, calm objects look like big-pulse movers), and a pulse of
    /// σ ≳ 2 rad wraps and is spread over the whole circle, so its σ² is not identified above
    /// that (the Gaussian instead fits the wrapped changes with a smaller σ²). The slab's
    /// convolution with the noise is approximated by the same law at the summed variance. The
    /// estimation noise `v` is [`crate::acceleration::EstimationNoise::heading`]'s `c / v_xy²`.
    Angular {
        /// The sampling interval (s).
        dt: f64,
    },
}

impl SampleDensity {
    /// `ln f(x; v)` up to a constant common to all samples and variances.
    #[inline]
    pub fn ln_density(self, x: f64, v: f64) -> f64 {
        match self {
            SampleDensity::Gaussian => -0.5 * (x * x / v + v.ln()),
            SampleDensity::Angular { dt } => {
                let k2 = 1.0 / (v * dt * dt);
                -0.5 * k2 + ln_projected_normal_factor(k2.sqrt() * (x * dt).cos())
            }
        }
    }
}

/// `ln(1 + x Φ(x)/φ(x))`, the bracket of the projected normal density, for every real `x`:
/// directly for `|x| ≤ 8`; above, `x²/2 + ln(√(2π)·x·Φ(x) + e^{−x²/2})`; below, from the
/// asymptotic series of Mills' ratio, `1/t² − 3/t⁴ + 15/t⁶ − 105/t⁸` with `t = −x` (its next
/// term is below 10⁻⁵ of the sum there).
fn ln_projected_normal_factor(x: f64) -> f64 {
    const SQRT_2PI: f64 = 2.506_628_274_631_000_5;
    let phi_cdf = |x: f64| 0.5 * statrs::function::erf::erfc(-x / std::f64::consts::SQRT_2);
    if x > 8.0 {
        0.5 * x * x + (SQRT_2PI * x * phi_cdf(x) + (-0.5 * x * x).exp()).ln()
    } else if x >= -8.0 {
        (1.0 + x * phi_cdf(x) * SQRT_2PI * (0.5 * x * x).exp()).ln()
    } else {
        let u = 1.0 / (x * x);
        (u * (1.0 - 3.0 * u * (1.0 - 5.0 * u * (1.0 - 7.0 * u)))).ln()
    }
}

/// The posterior-mean profile of samples `a` with noise variances `noise` (μ = 0) under
/// Gaussian noise; `None` for fewer than 10 samples.
pub fn posterior_mean_profile(a: &[f64], noise: &[f64]) -> Option<ChannelProfile> {
    posterior_mean_profile_with(a, noise, SampleDensity::Gaussian)
}

/// The posterior-mean profile of samples `a` with noise variances `noise` (μ = 0), each sample
/// distributed by `density`; `None` for fewer than 10 samples.
///
/// Cost: the log-likelihood at each of the 3,477 grid points is a sum of `a.len()` logarithms
/// `ln((1 − λ)·p₀ₖ + λ·p₁ₖ)`. Written as `ln mₖ + ln((1 − λ)·uₖ + λ·vₖ)` with
/// `mₖ = max(p₀ₖ, p₁ₖ)` (once per σ² column), each normalised factor lies in
/// `[min(λ, 1 − λ), 1] ⊇ [9·10⁻⁴, 1]`, so the factors of [`BLOCK`] samples can be multiplied
/// before one logarithm is taken without underflow: 64 times fewer logarithms, equal to the
/// sample-by-sample sum ([`posterior_mean_profile_exact`]) to rounding.
pub fn posterior_mean_profile_with(
    a: &[f64],
    noise: &[f64],
    density: SampleDensity,
) -> Option<ChannelProfile> {
    let (mut u, mut v) = (vec![0.0; a.len()], vec![0.0; a.len()]);
    posterior_with(a, noise, density, |l0, l1, column| {
        // Normalise each sample's two densities by the larger (one `exp` per sample: the
        // larger's factor is exactly 1).
        let mut base = 0.0;
        for (((&q0, &q1), uk), vk) in l0.iter().zip(l1).zip(&mut u).zip(&mut v) {
            (*uk, *vk) = if q0 >= q1 {
                base += q0;
                (1.0, (q1 - q0).exp())
            } else {
                base += q1;
                ((q0 - q1).exp(), 1.0)
            };
        }
        // Samples outer, λ inner: the 57 running products are independent, so the loop is
        // bound by throughput (and vectorises) rather than by one chain of multiplications.
        let mut lam = [0.0; N_LOGIT];
        lam.copy_from_slice(column);
        let one_minus = lam.map(|l| 1.0 - l);
        let mut ll = [base; N_LOGIT];
        for (bu, bv) in u.chunks(BLOCK).zip(v.chunks(BLOCK)) {
            let mut product = [1.0; N_LOGIT];
            for (&x, &y) in bu.iter().zip(bv) {
                for ((p, &l), &m) in product.iter_mut().zip(&lam).zip(&one_minus) {
                    *p *= m * x + l * y;
                }
            }
            for (s, p) in ll.iter_mut().zip(&product) {
                *s += p.ln();
            }
        }
        column.copy_from_slice(&ll);
    })
}

/// Number of `logit λ` grid points.
const N_LOGIT: usize = LOGIT_GRID.2;

/// Samples whose normalised likelihood factors are multiplied before one logarithm
/// ([`posterior_mean_profile_with`]): `(9·10⁻⁴)⁶⁴ ≈ 10⁻¹⁹⁵`, far from underflow
/// (`f64` goes down to 2·10⁻³⁰⁸).
pub const BLOCK: usize = 64;

/// [`posterior_mean_profile_with`] with one logarithm per sample and grid point: the
/// reference it is tested and benchmarked against (`cargo bench -p jmpp-core --bench
/// posterior`).
pub fn posterior_mean_profile_exact(
    a: &[f64],
    noise: &[f64],
    density: SampleDensity,
) -> Option<ChannelProfile> {
    posterior_with(a, noise, density, |l0, l1, column| {
        for lam in column.iter_mut() {
            let l = *lam;
            *lam = l0
                .iter()
                .zip(l1)
                .map(|(&q0, &q1)| {
                    let m = q0.max(q1);
                    m + ((1.0 - l) * (q0 - m).exp() + l * (q1 - m).exp()).ln()
                })
                .sum();
        }
    })
}

/// The grid posterior of both. `column(ln p₀, ln p₁, λs)` replaces each λ of one σ² column by
/// the log-likelihood `Σₖ ln((1 − λ)·p₀ₖ + λ·p₁ₖ)` (up to a constant).
fn posterior_with(
    a: &[f64],
    noise: &[f64],
    density: SampleDensity,
    mut column: impl FnMut(&[f64], &[f64], &mut [f64]),
) -> Option<ChannelProfile> {
    if a.len() < 10 {
        return None;
    }
    let noise_only: Vec<f64> = a
        .iter()
        .zip(noise)
        .map(|(&x, &n)| density.ln_density(x, n))
        .collect();
    let mut slab = vec![0.0; a.len()];
    let mut values = vec![0.0; LOGIT_GRID.2];
    let mut grid = Vec::with_capacity(LOGIT_GRID.2 * LN_VARIANCE_GRID.2);
    for j in 0..LN_VARIANCE_GRID.2 {
        let ln_var = LN_VARIANCE_GRID.0 + LN_VARIANCE_GRID.1 * j as f64;
        let var = ln_var.exp();
        for ((s, &x), &n) in slab.iter_mut().zip(a).zip(noise) {
            *s = density.ln_density(x, var + n);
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
    /// outlier whose densities underflow at every grid point (below e⁻²²⁵⁰, for which the
    /// log densities are kept).
    #[test]
    fn fast_and_exact_posteriors_agree() {
        for seed in 1..5 {
            let mut a = samples(0.1, 0.5, 0.2, 300, seed);
            // An outlier whose densities underflow at every grid point.
            a[7] = 300.0;
            let n = vec![0.04; 300];
            let fast = posterior_mean_profile(&a, &n).unwrap();
            let exact = posterior_mean_profile_exact(&a, &n, SampleDensity::Gaussian).unwrap();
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

    /// The projected normal law integrates to one over the circle, has variance `v` when `v` is
    /// small and tends to the uniform law's π²/3 when it is large (less `2κ√(π/2)` to first
    /// order in `κ = 1/√v`); the three branches of its
    /// bracket meet continuously at `x = ±8`.
    #[test]
    fn projected_normal_is_a_density_with_the_right_limits() {
        let density = SampleDensity::Angular { dt: 1.0 };
        let m = 200_000;
        let h = 2.0 * std::f64::consts::PI / m as f64;
        for (v, var_expected, tol) in [
            (1e-4, 1e-4, 1e-6),
            (0.01, 0.0101, 2e-4),
            // κ = 0.01: the uniform law's π²/3 less the first-order term 2κ√(π/2).
            (
                1e4,
                std::f64::consts::PI.powi(2) / 3.0 - 0.02 * (std::f64::consts::PI / 2.0).sqrt(),
                1e-3,
            ),
        ] {
            // The constant dropped by `ln_density`: ln 2π.
            let f = |x: f64| (density.ln_density(x, v) - (2.0 * std::f64::consts::PI).ln()).exp();
            let (mut mass, mut var) = (0.0, 0.0);
            for i in 0..m {
                let x = -std::f64::consts::PI + (i as f64 + 0.5) * h;
                mass += f(x) * h;
                var += x * x * f(x) * h;
            }
            assert!((mass - 1.0).abs() < 1e-6, "v = {v}: mass {mass}");
            assert!((var - var_expected).abs() < tol, "v = {v}: variance {var}");
        }
        for x in [8.0_f64, -8.0] {
            let (below, above) = (
                ln_projected_normal_factor(x - 1e-9),
                ln_projected_normal_factor(x + 1e-9),
            );
            assert!(
                (below - above).abs() < 1e-4 * below.abs().max(1.0),
                "{x}: {below} {above}"
            );
        }
    }

    /// A pulse-free heading series measured at a speed comparable to the velocity error (the
    /// angle of `N((κ, 0), I)` with κ = 1/√0.3, so that about 3% of the changes flip by more
    /// than π/2): under the Gaussian law the flips look like rare pulses bigger than the noise
    /// (seed 11: λ 0.11, σ² 1.9 against the noise's 0.3), under the projected normal they are
    /// noise (λ 0.19, σ² 0.012: pulses a twenty-fifth of the noise).
    #[test]
    fn heading_flips_at_low_speed_are_noise_under_the_angular_law() {
        let v = 0.3;
        let kappa = 1.0 / f64::sqrt(v);
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let z = Normal::new(0.0_f64, 1.0).unwrap();
        let a: Vec<f64> = (0..2000)
            .map(|_| z.sample(&mut rng).atan2(kappa + z.sample(&mut rng)))
            .collect();
        let noise = vec![v; a.len()];
        let flips = a
            .iter()
            .filter(|x| x.abs() > std::f64::consts::FRAC_PI_2)
            .count();
        assert!(flips > 30, "{flips} flips");
        let gaussian = posterior_mean_profile_with(&a, &noise, SampleDensity::Gaussian).unwrap();
        let angular =
            posterior_mean_profile_with(&a, &noise, SampleDensity::Angular { dt: 1.0 }).unwrap();
        assert!(gaussian.variance > v, "{gaussian:?}");
        assert!(angular.variance < 0.1 * v, "{angular:?}");
        let exact =
            posterior_mean_profile_exact(&a, &noise, SampleDensity::Angular { dt: 1.0 }).unwrap();
        assert!((angular.rate - exact.rate).abs() < 1e-12 * exact.rate);
    }
}
