//! A Bayes estimate of one channel's profile, beside the EM fit of [`crate::profile::fit`]: the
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
//! heavy tails of a heading measured at a speed comparable to the velocity error. Fig. 11's
//! default criterion ([`crate::discover::class_mixture`]) uses the angular law, `bic-background` the
//! Gaussian; docs/REPRODUCING.md gives what each does there.

use crate::model::mobility::{ChannelPrior, ChannelProfile, GammaParameterisation};

/// Grid of `logit λ`: from, step, points.
const LOGIT_GRID: (f64, f64, usize) = (-7.0, 0.25, 57);
/// Grid of `ln σ²`: from, step, points.
const LN_VARIANCE_GRID: (f64, f64, usize) = (-9.0, 0.2, 61);

/// How one sample is distributed about the pulse, given its total variance `v` (the noise's,
/// plus the slab's `σ²` when a pulse happened).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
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
    /// estimation noise `v` is [`crate::profile::acceleration::EstimationNoise::heading`]'s `c / v_xy²`.
    Angular {
        /// The sampling interval (s).
        dt: f64,
    },
}

impl SampleDensity {
    /// The laws of the three channels (speed, heading, vertical) for data sampled every `dt`
    /// seconds: Gaussian, the projected normal for heading changes, Gaussian.
    pub fn channel_laws(dt: f64) -> [SampleDensity; 3] {
        [
            SampleDensity::Gaussian,
            SampleDensity::Angular { dt },
            SampleDensity::Gaussian,
        ]
    }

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
/// distributed by `density` ([`grid_likelihood`]'s posterior mean); `None` for fewer than 10
/// samples.
pub fn posterior_mean_profile_with(
    a: &[f64],
    noise: &[f64],
    density: SampleDensity,
) -> Option<ChannelProfile> {
    grid_likelihood(a, noise, density).map(|g| g.posterior_mean())
}

/// The grid log-likelihood of samples `a` with noise variances `noise` (μ = 0), each sample
/// distributed by `density`; `None` for fewer than 10 samples.
///
/// Cost: the log-likelihood at each of the 3,477 grid points is a sum of `a.len()` logarithms
/// `ln((1 − λ)·p₀ₖ + λ·p₁ₖ)`. Written as `ln mₖ + ln((1 − λ)·uₖ + λ·vₖ)` with
/// `mₖ = max(p₀ₖ, p₁ₖ)` (once per σ² column), each normalised factor lies in
/// `[min(λ, 1 − λ), 1] ⊇ [9·10⁻⁴, 1]`, so the factors of [`BLOCK`] samples can be multiplied
/// before one logarithm is taken without underflow: 64 times fewer logarithms, equal to the
/// sample-by-sample sum ([`posterior_mean_profile_exact`]) to rounding.
pub fn grid_likelihood(a: &[f64], noise: &[f64], density: SampleDensity) -> Option<GridLikelihood> {
    let [g] = grid_likelihoods_at_means(a, noise, density, [0.0], None)?;
    Some(g)
}

/// [`grid_likelihood`] with the pulses' mean at each of `zs` slab standard deviations instead
/// of 0 (one grid per `z`: in row `j` the slab is centred at `μ_j = z σ_j`), what
/// [`crate::profile::pulse_mean`] samples the μ axis with. The grids share the work that does
/// not depend on the mean: the noise densities, and for the Gaussian law each sample's `ln v`.
/// Only the `ln σ²` rows `j` with `rows[j]` are computed (all without `rows`); the others are
/// `−∞`.
pub fn grid_likelihoods_at_means<const K: usize>(
    a: &[f64],
    noise: &[f64],
    density: SampleDensity,
    zs: [f64; K],
    rows: Option<&[bool]>,
) -> Option<[GridLikelihood; K]> {
    let (mut u, mut v) = (vec![0.0; a.len()], vec![0.0; a.len()]);
    grid_with(a, noise, density, zs, rows, |l0, l1, column| {
        block_column(l0, l1, column, &mut u, &mut v)
    })
}

/// One `ln σ²` row of the grid: replaces each λ of `column` by `Σₖ ln((1 − λ)·p₀ₖ + λ·p₁ₖ)`
/// from the log densities `l0`, `l1`, multiplying [`BLOCK`] samples' normalised factors before
/// one logarithm (`u`, `v`: scratch of the samples' length).
fn block_column(l0: &[f64], l1: &[f64], column: &mut [f64], u: &mut [f64], v: &mut [f64]) {
    // Normalise each sample's two densities by the larger (one `exp` per sample: the
    // larger's factor is exactly 1).
    let mut base = 0.0;
    for (((&q0, &q1), uk), vk) in l0.iter().zip(l1).zip(u.iter_mut()).zip(v.iter_mut()) {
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
}

/// Number of `logit λ` grid points (the length of a grid row).
pub const N_LOGIT: usize = LOGIT_GRID.2;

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
    grid_with(a, noise, density, [0.0], None, |l0, l1, column| {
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
    .map(|[g]| g.posterior_mean())
}

/// The grids of both, one per mean `z` (the slab centred at `z σ_j` in row `j`), on the rows
/// `rows` picks (the others `−∞`). `column(ln p₀, ln p₁, λs)` replaces each λ of one σ² column
/// by the log-likelihood `Σₖ ln((1 − λ)·p₀ₖ + λ·p₁ₖ)` (up to a constant).
fn grid_with<const K: usize>(
    a: &[f64],
    noise: &[f64],
    density: SampleDensity,
    zs: [f64; K],
    rows: Option<&[bool]>,
    mut column: impl FnMut(&[f64], &[f64], &mut [f64]),
) -> Option<[GridLikelihood; K]> {
    if a.len() < 10 {
        return None;
    }
    let noise_only: Vec<f64> = a
        .iter()
        .zip(noise)
        .map(|(&x, &n)| density.ln_density(x, n))
        .collect();
    let mut slabs: [Vec<f64>; K] = std::array::from_fn(|_| vec![0.0; a.len()]);
    let mut values = vec![0.0; N_LOGIT];
    let mut ln: [Vec<f64>; K] = std::array::from_fn(|_| Vec::with_capacity(GRID_POINTS));
    for j in 0..LN_VARIANCE_GRID.2 {
        if rows.is_some_and(|r| !r[j]) {
            for out in ln.iter_mut() {
                out.extend_from_slice(&[f64::NEG_INFINITY; N_LOGIT]);
            }
            continue;
        }
        let var = ln_variance_at(j).exp();
        let means = zs.map(|z| z * var.sqrt());
        for (k, (&x, &n)) in a.iter().zip(noise).enumerate() {
            let total = var + n;
            // `SampleDensity::ln_density` at each mean, its mean-free parts once.
            match density {
                SampleDensity::Gaussian => {
                    let ln_v = total.ln();
                    for (slab, m) in slabs.iter_mut().zip(means) {
                        let d = x - m;
                        slab[k] = -0.5 * (d * d / total + ln_v);
                    }
                }
                SampleDensity::Angular { dt } => {
                    let k2 = 1.0 / (total * dt * dt);
                    let kappa = k2.sqrt();
                    for (slab, m) in slabs.iter_mut().zip(means) {
                        slab[k] =
                            -0.5 * k2 + ln_projected_normal_factor(kappa * ((x - m) * dt).cos());
                    }
                }
            }
        }
        for (slab, out) in slabs.iter().zip(ln.iter_mut()) {
            for (i, val) in values.iter_mut().enumerate() {
                *val = 1.0 / (1.0 + (-logit_at(i)).exp());
            }
            column(&noise_only, slab, &mut values);
            out.extend_from_slice(&values);
        }
    }
    Some(ln.map(|ln| GridLikelihood { ln }))
}

/// Add, per channel (speed, heading, vertical), the grid likelihood of one more stretch of
/// samples (`samples[c]` with noise variances `noise[c]`, under `laws[c]`) to a running one
/// ([`GridLikelihood::add`]); a channel with fewer than 10 samples is left as it was, and an
/// empty running channel starts from the stretch's.
pub fn accumulate_grids(
    running: &mut [Option<GridLikelihood>; 3],
    samples: [&[f64]; 3],
    noise: [&[f64]; 3],
    laws: [Option<SampleDensity>; 3],
) {
    for (c, r) in running.iter_mut().enumerate() {
        let Some(law) = laws[c] else { continue };
        if let Some(g) = grid_likelihood(samples[c], noise[c], law) {
            match r {
                Some(r) => r.add(&g),
                None => *r = Some(g),
            }
        }
    }
}

/// Number of `ln σ²` grid points (the number of grid rows).
pub const N_LN_VARIANCE: usize = LN_VARIANCE_GRID.2;

/// Number of grid points (`57 × 61`).
pub const GRID_POINTS: usize = N_LOGIT * LN_VARIANCE_GRID.2;

/// `(logit λ, ln σ²)` of grid point `g` (row `g / 57` of `ln σ²`, column `g % 57` of
/// `logit λ`), `g < GRID_POINTS`.
pub fn grid_point(g: usize) -> (f64, f64) {
    (logit_at(g % N_LOGIT), ln_variance_at(g / N_LOGIT))
}

/// `logit λ` at column `i` of the grid.
fn logit_at(i: usize) -> f64 {
    LOGIT_GRID.0 + LOGIT_GRID.1 * i as f64
}

/// `ln σ²` at row `j` of the grid.
fn ln_variance_at(j: usize) -> f64 {
    LN_VARIANCE_GRID.0 + LN_VARIANCE_GRID.1 * j as f64
}

/// One channel's log-likelihood of `(logit λ, ln σ²)` on the grid (μ = 0), up to a constant
/// that depends on the samples only: what [`posterior_mean_profile_with`] averages over, and
/// what [`GridLikelihood::ln_marginal`] integrates against a class prior.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GridLikelihood {
    /// `ln L` at grid point `j · 57 + i` (row `j` of `ln σ²`, column `i` of `logit λ`).
    ln: Vec<f64>,
}

impl GridLikelihood {
    /// `ln L` at every grid point, in the order of [`grid_point`].
    pub fn ln_values(&self) -> &[f64] {
        &self.ln
    }

    /// Add the log-likelihood of further samples (independent of these given the profile, e.g.
    /// a later segment of the same track): the grid likelihood of both sets together.
    pub fn add(&mut self, other: &GridLikelihood) {
        for (a, b) in self.ln.iter_mut().zip(&other.ln) {
            *a += b;
        }
    }

    /// The posterior mean of `(logit λ, ln σ²)` under the flat prior on the box, as a profile.
    pub fn posterior_mean(&self) -> ChannelProfile {
        let best = self.ln.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let (mut logit, mut ln_var, mut total) = (0.0, 0.0, 0.0);
        for (g, &ll) in self.ln.iter().enumerate() {
            let w = (ll - best).exp();
            logit += w * logit_at(g % N_LOGIT);
            ln_var += w * ln_variance_at(g / N_LOGIT);
            total += w;
        }
        ChannelProfile {
            rate: 1.0 / (1.0 + (-logit / total).exp()),
            mean: 0.0,
            variance: (ln_var / total).exp(),
        }
    }

    /// `ln ∫ L(λ, σ²) P(λ, σ² | Ψ) dλ dσ²` on the grid, up to the same constant as the
    /// likelihood: the object's marginal likelihood under a class prior (eq. 4's Beta on λ and
    /// Gamma on the precision, with μ held at 0, [`PriorOnGrid`]). The constant is common to
    /// every prior, so differences between classes are exact log Bayes factors (on the grid).
    pub fn ln_marginal(&self, prior: &PriorOnGrid) -> f64 {
        let joint = || {
            self.ln
                .chunks(N_LOGIT)
                .zip(&prior.rows)
                .flat_map(|(row, r)| {
                    row.iter()
                        .zip(&prior.columns)
                        .map(move |(l, c)| l + (r + c))
                })
        };
        let best = joint().fold(f64::NEG_INFINITY, f64::max);
        if best == f64::NEG_INFINITY {
            return best;
        }
        best + joint().map(|x| (x - best).exp()).sum::<f64>().ln()
    }
}

/// A channel prior of eq. (4) as log probabilities of the grid's cells: `λ ~ Beta(a, b)` and
/// the precision `1/σ² ~ Gamma(α, β)` (β read by `gamma`), their densities taken in the
/// grid's coordinates `(logit λ, ln σ²)` (Jacobians `λ(1 − λ)` and `1/σ²`) times the cell
/// area, and normalised over the box (the prior restricted to the box; the pulse mean μ is
/// held at 0, as in the grid likelihood).
#[derive(Clone, Debug, PartialEq)]
pub struct PriorOnGrid {
    /// The log `σ²` factor of each row.
    rows: Vec<f64>,
    /// The log `λ` factor of each column.
    columns: Vec<f64>,
}

impl PriorOnGrid {
    /// The grid version of `prior`. The density is a product of a `σ²` factor and a `λ`
    /// factor, so it is built from 61 + 57 values, each factor normalised on its axis.
    pub fn new(prior: &ChannelPrior, gamma: GammaParameterisation) -> Self {
        use statrs::function::{beta::ln_beta, gamma::ln_gamma};
        let [a, b] = prior.beta;
        let (shape, scale) = (prior.gamma[0], gamma.scale(prior.gamma[1]));
        let ln_beta_ab = ln_beta(a, b);
        let ln_gamma_norm = ln_gamma(shape) + shape * scale.ln();
        // ln τ = −ln σ²; density of ln τ: τ^α e^{−τ/s} / (Γ(α) s^α).
        let mut rows: Vec<f64> = (0..LN_VARIANCE_GRID.2)
            .map(|j| {
                let ln_tau = -ln_variance_at(j);
                shape * ln_tau - ln_tau.exp() / scale - ln_gamma_norm
            })
            .collect();
        // Density of logit λ: λ^a (1 − λ)^b / B(a, b).
        let mut columns: Vec<f64> = (0..N_LOGIT)
            .map(|i| {
                let u = logit_at(i);
                let ln_lam = -(-u).exp().ln_1p();
                let ln_one_minus = -u.exp().ln_1p();
                a * ln_lam + b * ln_one_minus - ln_beta_ab
            })
            .collect();
        for axis in [&mut rows, &mut columns] {
            let best = axis.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let total = best + axis.iter().map(|l| (l - best).exp()).sum::<f64>().ln();
            for l in axis.iter_mut() {
                *l -= total;
            }
        }
        PriorOnGrid { rows, columns }
    }

    /// The log `σ²` factor of each row and the log `λ` factor of each column: cell
    /// `j · 57 + i` has log probability `rows[j] + columns[i]`.
    pub fn factors(&self) -> (&[f64], &[f64]) {
        (&self.rows, &self.columns)
    }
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

    /// The grid prior is a distribution, and for priors well inside the box its means of
    /// `logit λ` and `ln τ` are the closed forms `ψ(a) − ψ(b)` and `ψ(α) + ln β` (shape/scale)
    /// to within the grid's quadrature error (a small fraction of a step).
    #[test]
    fn prior_on_grid_has_the_prior_moments() {
        use statrs::function::gamma::digamma;
        for (beta, gamma) in [([4.0, 4.0], [10.0, 1.0]), ([4.5, 45.5], [10.0, 0.0207])] {
            let prior = ChannelPrior {
                beta,
                gamma,
                mean: 0.0,
                shrinkage: 1.0,
            };
            let g = PriorOnGrid::new(&prior, GammaParameterisation::ShapeScale);
            let (rows, columns) = g.factors();
            let p: Vec<f64> = rows
                .iter()
                .flat_map(|r| columns.iter().map(move |c| (r + c).exp()))
                .collect();
            assert!((p.iter().sum::<f64>() - 1.0).abs() < 1e-12);
            let mean_logit: f64 = p
                .iter()
                .enumerate()
                .map(|(k, w)| w * logit_at(k % N_LOGIT))
                .sum();
            let mean_ln_tau: f64 = p
                .iter()
                .enumerate()
                .map(|(k, w)| -w * ln_variance_at(k / N_LOGIT))
                .sum();
            assert!((mean_logit - (digamma(beta[0]) - digamma(beta[1]))).abs() < 0.01);
            assert!((mean_ln_tau - (digamma(gamma[0]) + gamma[1].ln())).abs() < 0.01);
        }
    }

    /// A flat likelihood carries no evidence: its marginal is 0 (the likelihood's constant)
    /// under every prior. And 300 samples of Table 1's class 1 (rare small pulses) and class 3
    /// (frequent large ones) are each given the higher marginal likelihood by their own
    /// class's prior, for every one of 20 seeded objects per class.
    #[test]
    fn marginal_likelihood_favours_the_generating_class() {
        let classes = crate::model::mobility::table1_classes();
        let gamma = GammaParameterisation::ShapeScale;
        let priors: Vec<PriorOnGrid> = [&classes[0], &classes[2]]
            .iter()
            .map(|c| PriorOnGrid::new(&c.heading, gamma))
            .collect();
        let flat = GridLikelihood {
            ln: vec![-3.0; GRID_POINTS],
        };
        for p in &priors {
            assert!((flat.ln_marginal(p) + 3.0).abs() < 1e-12);
        }
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for (own, class) in [(0, &classes[0]), (1, &classes[2])] {
            for k in 0..20 {
                let profile = class.heading.sample(gamma, &mut rng);
                let a = samples(profile.rate, profile.variance.sqrt(), 0.1, 300, 100 + k);
                let noise = vec![0.01; a.len()];
                let g = grid_likelihood(&a, &noise, SampleDensity::Gaussian).unwrap();
                let own_ll = g.ln_marginal(&priors[own]);
                let other = g.ln_marginal(&priors[1 - own]);
                assert!(
                    own_ll > other,
                    "class {own}, object {k}: {own_ll} vs {other}"
                );
            }
        }
    }

    /// The grids at several means at once are the grids at each mean alone (no cross-talk
    /// between the shared scratch), for both laws.
    #[test]
    fn grids_at_several_means_are_each_mean_s_grid() {
        let a = samples(0.3, 0.5, 0.1, 150, 9);
        let n = vec![0.01; a.len()];
        for density in [SampleDensity::Gaussian, SampleDensity::Angular { dt: 1.0 }] {
            let zs = [-1.0, 0.0, 0.7];
            let together = grid_likelihoods_at_means(&a, &n, density, zs, None).unwrap();
            for (z, g) in zs.iter().zip(&together) {
                let [alone] = grid_likelihoods_at_means(&a, &n, density, [*z], None).unwrap();
                for (x, y) in g.ln_values().iter().zip(alone.ln_values()) {
                    assert!(
                        (x - y).abs() <= 1e-12 * y.abs().max(1.0),
                        "{density:?} {z}: {x} {y}"
                    );
                }
            }
        }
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
