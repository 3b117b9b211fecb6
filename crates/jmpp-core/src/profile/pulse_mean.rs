//! One channel's grid likelihood with the pulse mean μ as a third axis: what a class's mean
//! `μ_c` and shrinkage `n` are fitted to by marginal likelihood
//! ([`crate::discover::mean_prior_fit`]).
//!
//! **Model.** Eq. (4) draws an object's pulse mean `μ ~ N(μ_c, σ²/n)`. The grid likelihood of
//! [`crate::profile::posterior`] holds `μ = 0`; here each cell `(λ, σ²)` of that grid also
//! carries the log-likelihood's dependence on μ, summarised by a quadratic
//!
//! ```text
//! ln L(λ, σ², μ) ≈ ℓ₀ + g μ − ½ h μ²,
//! ```
//!
//! fitted through the log-likelihoods at `μ = −δ, 0, +δ` with `δ = z₀ σ` (`z₀ =`
//! [`MEAN_OFFSET`], σ the cell's slab standard deviation): `g = (ℓ₊ − ℓ₋) / 2δ`,
//! `h = (2ℓ₀ − ℓ₊ − ℓ₋) / δ²`. The three log-likelihoods are sums over samples, so a running
//! record adds segment by segment exactly as the μ = 0 grid does. Against the Normal prior the
//! μ integral is then Gaussian and closed ([`CellQuadratic::ln_mean_factor`]), for any
//! `(μ_c, n)`: the class prior's `μ_c` and `n` can be fitted by marginal likelihood without a
//! grid over them.
//!
//! **Where it is exact and where not.** When every sample's pulse assignment is certain (λ near
//! 1, or pulses far above the noise), the log-likelihood is exactly quadratic in μ (a sum of
//! Gaussian log-densities in `x − μ`) and the summary is exact. Otherwise it is a secant
//! approximation over `μ ∈ [−δ, δ]`; a test (`the_quadratic_summary_matches_the_integral_over_the_mean`)
//! bounds its error on Table 1's classes against a quadrature in μ: within 1 nat on an
//! object's marginal likelihood. The curvature is raised where needed so that the quadratic's
//! peak lies within `2δ` of 0 (a likelihood nearly flat or convex in μ over the secant, where
//! the pulses are lost in the noise, would otherwise be extrapolated without bound). For heading changes under the
//! projected normal law the slab is centred at μ on the circle.
//!
//! Where we depart from the paper: the paper fits μ_c and n to the members' point estimates
//! `μ̂_i`; here each object's uncertainty about μ is integrated, as its uncertainty about
//! `(λ, σ²)` is on the grid.

use crate::profile::posterior::{
    grid_likelihoods_at_means, grid_point, GridLikelihood, SampleDensity, N_LN_VARIANCE, N_LOGIT,
};

/// The secant's half-width in slab standard deviations: the log-likelihood is sampled at
/// `μ = ±σ` in each cell.
pub const MEAN_OFFSET: f64 = 1.0;

/// How far beyond the secant the quadratic's peak may lie, in secant half-widths: the
/// curvature is raised, where needed, to put it within `2δ` of 0.
const PEAK_REACH: f64 = 2.0;

/// How far (nats) below the best peak a whole `ln σ²` row must fall to be left out of the
/// running record ([`MeanGridLikelihood::live_rows`]).
pub const DEAD_ROW: f64 = 60.0;

/// One channel's log-likelihood at `μ = −δ, 0, +δ` in every cell of the grid
/// (`δ = MEAN_OFFSET · σ` of the cell's row), each up to the same constant.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MeanGridLikelihood {
    below: GridLikelihood,
    zero: GridLikelihood,
    above: GridLikelihood,
}

/// A cell's log-likelihood as a quadratic in μ: `ℓ₀ + g μ − ½ h μ²`, `h ≥ 0`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CellQuadratic {
    /// `ℓ₀`: the log-likelihood at μ = 0.
    pub at_zero: f64,
    /// `g`: its slope in μ at 0.
    pub slope: f64,
    /// `h`: its curvature (the information about μ in this cell), at least 0.
    pub curvature: f64,
}

impl CellQuadratic {
    /// The highest the cell's μ integral can reach against any prior: the quadratic's peak
    /// (`−∞` for a cell not computed).
    #[inline]
    pub fn peak(&self) -> f64 {
        if self.at_zero == f64::NEG_INFINITY {
            f64::NEG_INFINITY
        } else if self.curvature > 0.0 {
            self.at_zero + 0.5 * self.slope * self.slope / self.curvature
        } else {
            self.at_zero
        }
    }

    /// `ln ∫ exp(g μ − ½ h μ²) N(μ; μ_c, 1/p₀) dμ`, the cell's factor for integrating μ out
    /// against the prior of precision `p₀ = n / σ²` (eq. 4), and the posterior of μ in the cell,
    /// `N(m, 1/p)`, as `(ln factor, m, p)`. With `p = p₀ + h` and `m = (g + p₀ μ_c) / p`:
    /// `ln factor = ½ ln(p₀ / p) + ½ p m² − ½ p₀ μ_c²`.
    #[inline]
    pub fn ln_mean_factor(&self, mean: f64, prior_precision: f64) -> (f64, f64, f64) {
        let p = prior_precision + self.curvature;
        let b = self.slope + prior_precision * mean;
        let m = b / p;
        (
            0.5 * ((prior_precision / p).ln() + b * m - prior_precision * mean * mean),
            m,
            p,
        )
    }
}

impl MeanGridLikelihood {
    /// The likelihood of further samples added (a later segment of the same track).
    pub fn add(&mut self, other: &MeanGridLikelihood) {
        self.below.add(&other.below);
        self.zero.add(&other.zero);
        self.above.add(&other.above);
    }

    /// The μ = 0 grid ([`crate::profile::posterior::grid_likelihood`]'s).
    pub fn at_zero(&self) -> &GridLikelihood {
        &self.zero
    }

    /// The `ln σ²` rows still worth computing: those with a cell whose
    /// [`CellQuadratic::peak`] is within [`DEAD_ROW`] nats of the best. Evidence only
    /// accumulates, so a row that far behind stays out of every fit's support
    /// ([`crate::discover::mean_prior_fit`] keeps cells within 23 nats); the running record
    /// then skips it.
    pub fn live_rows(&self) -> [bool; N_LN_VARIANCE] {
        let peaks: Vec<f64> = self.cells().map(|q| q.peak()).collect();
        let best = peaks.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        std::array::from_fn(|j| {
            peaks[j * N_LOGIT..(j + 1) * N_LOGIT]
                .iter()
                .any(|&p| p >= best - DEAD_ROW)
        })
    }

    /// Every cell's quadratic, in grid order.
    pub fn cells(&self) -> impl Iterator<Item = CellQuadratic> + '_ {
        (0..N_LN_VARIANCE).flat_map(move |j| {
            let delta = MEAN_OFFSET * (0.5 * grid_point(j * N_LOGIT).1).exp();
            let r = j * N_LOGIT..(j + 1) * N_LOGIT;
            let (b, z, a) = (
                &self.below.ln_values()[r.clone()],
                &self.zero.ln_values()[r.clone()],
                &self.above.ln_values()[r],
            );
            (0..N_LOGIT).map(move |i| quadratic(b[i], z[i], a[i], delta))
        })
    }
}

/// The quadratic through the log-likelihoods at `μ = −δ, 0, +δ` (module docs).
#[inline]
fn quadratic(l_minus: f64, l0: f64, l_plus: f64, delta: f64) -> CellQuadratic {
    let slope = (l_plus - l_minus) / (2.0 * delta);
    let curvature = (2.0 * l0 - l_plus - l_minus) / (delta * delta);
    CellQuadratic {
        at_zero: l0,
        slope,
        curvature: curvature.max(slope.abs() / (PEAK_REACH * delta)),
    }
}

/// The mean-aware grid likelihood of samples `a` with noise variances `noise`, each sample
/// distributed by `density`; `None` for fewer than 10 samples. Three times the cost of
/// [`crate::profile::posterior::grid_likelihood`] at most.
pub fn mean_grid_likelihood(
    a: &[f64],
    noise: &[f64],
    density: SampleDensity,
) -> Option<MeanGridLikelihood> {
    mean_grid_on_rows(a, noise, density, None)
}

/// [`mean_grid_likelihood`] on the `ln σ²` rows `rows` picks (all without it), the others
/// `−∞`.
fn mean_grid_on_rows(
    a: &[f64],
    noise: &[f64],
    density: SampleDensity,
    rows: Option<&[bool]>,
) -> Option<MeanGridLikelihood> {
    let [below, zero, above] =
        grid_likelihoods_at_means(a, noise, density, [-MEAN_OFFSET, 0.0, MEAN_OFFSET], rows)?;
    Some(MeanGridLikelihood { below, zero, above })
}

/// Add, per channel (speed, heading, vertical), the mean-aware grid likelihood of one more
/// stretch of samples to a running one, as
/// [`crate::profile::posterior::accumulate_grids`] does for the μ = 0 grid.
pub fn accumulate_mean_grids(
    running: &mut [Option<MeanGridLikelihood>; 3],
    samples: [&[f64]; 3],
    noise: [&[f64]; 3],
    laws: [Option<SampleDensity>; 3],
) {
    for (c, r) in running.iter_mut().enumerate() {
        let Some(law) = laws[c] else { continue };
        let live = r.as_ref().map(MeanGridLikelihood::live_rows);
        if let Some(g) = mean_grid_on_rows(samples[c], noise[c], law, live.as_ref().map(|l| &l[..]))
        {
            match r {
                Some(r) => r.add(&g),
                None => *r = Some(g),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::mobility::{table1_classes, GammaParameterisation};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, Normal};

    /// Samples of one object of eq. (2): pulses `N(μ, σ²)` at rate λ, plus noise.
    fn object(lam: f64, mean: f64, sd: f64, noise_sd: f64, n: usize, seed: u64) -> Vec<f64> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let pulse = Normal::new(mean, sd).unwrap();
        let noise = Normal::new(0.0, noise_sd).unwrap();
        (0..n)
            .map(|_| {
                let p = if rng.gen::<f64>() < lam {
                    pulse.sample(&mut rng)
                } else {
                    0.0
                };
                p + noise.sample(&mut rng)
            })
            .collect()
    }

    /// The exact `ln ∫ L(λ, σ², μ) N(μ; 0, σ²/n) dμ` in one cell, by a 401-point rule over
    /// ±8 prior standard deviations (the log-likelihood at each μ from the samples directly).
    fn integral_over_mean(a: &[f64], noise_var: f64, g: usize, n: f64) -> f64 {
        let (logit, ln_var) = grid_point(g);
        let (lam, var) = (1.0 / (1.0 + (-logit).exp()), ln_var.exp());
        let sd = (var / n).sqrt();
        let ln_at = |mu: f64| -> f64 {
            a.iter()
                .map(|&x| {
                    let l0 = SampleDensity::Gaussian.ln_density(x, noise_var);
                    let l1 = SampleDensity::Gaussian.ln_density(x - mu, var + noise_var);
                    let m = l0.max(l1);
                    m + ((1.0 - lam) * (l0 - m).exp() + lam * (l1 - m).exp()).ln()
                })
                .sum()
        };
        let points = 401;
        let h = 16.0 * sd / (points - 1) as f64;
        let terms: Vec<f64> = (0..points)
            .map(|k| {
                let mu = -8.0 * sd + k as f64 * h;
                ln_at(mu)
                    - 0.5 * (mu / sd).powi(2)
                    - (sd * (2.0 * std::f64::consts::PI).sqrt()).ln()
                    + h.ln()
            })
            .collect();
        crate::numeric::log_sum_exp::ln_sum_exp(terms)
    }

    /// For objects of each of Table 1's classes (μ drawn from its prior, 400 samples, noise a
    /// tenth of a typical pulse and at the pulses' size), the quadratic summary's μ integral
    /// agrees with a 401-point quadrature in μ: over the cells within 10 nats of the object's
    /// best (every third cell), the object's log marginal likelihood within 1 nat, and every
    /// cell within 3 nats of the best within 3 nats. (Largest seen: 0.76 and 2.9, for a class 2
    /// object whose pulse mean is −0.56 σ.)
    #[test]
    fn the_quadratic_summary_matches_the_integral_over_the_mean() {
        let gamma = GammaParameterisation::ShapeScale;
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let lse = |v: &[f64]| crate::numeric::log_sum_exp::ln_sum_exp(v.iter().copied());
        for (c, class) in table1_classes().iter().enumerate() {
            let prior = class.speed;
            for k in 0..3 {
                let p = prior.sample(gamma, &mut rng);
                let sd = p.variance.sqrt();
                for noise_sd in [0.1 * sd, sd] {
                    let a = object(p.rate, p.mean, sd, noise_sd, 400, 10 * k + c as u64);
                    let noise = vec![noise_sd * noise_sd; a.len()];
                    let grid = mean_grid_likelihood(&a, &noise, SampleDensity::Gaussian).unwrap();
                    let n = prior.shrinkage;
                    let approx: Vec<f64> = grid
                        .cells()
                        .enumerate()
                        .map(|(g, q)| {
                            let tau = (-grid_point(g).1).exp();
                            q.at_zero + q.ln_mean_factor(0.0, n * tau).0
                        })
                        .collect();
                    let best = approx.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                    let (mut near, mut exact) = (vec![], vec![]);
                    for (g, &l) in approx.iter().enumerate() {
                        if l < best - 10.0 || g % 3 != 0 {
                            continue;
                        }
                        let e = integral_over_mean(&a, noise_sd * noise_sd, g, n);
                        if l > best - 3.0 {
                            assert!(
                                (l - e).abs() < 3.0,
                                "class {c} object {k} noise {noise_sd}: cell {g} {l} vs {e}"
                            );
                        }
                        near.push(l);
                        exact.push(e);
                    }
                    if !near.is_empty() {
                        let error = lse(&near) - lse(&exact);
                        assert!(error.abs() < 1.0, "class {c} object {k}: {error}");
                    }
                }
            }
        }
    }

    /// The running record of two stretches is that of both together, on all three μ samples,
    /// in every row it kept; the rows it left out after the first stretch are more than
    /// [`DEAD_ROW`] nats behind the best peak of both together too, and there are some.
    #[test]
    fn stretches_add() {
        let a = object(0.5, 0.3, 1.0, 0.1, 200, 1);
        let noise = vec![0.01; a.len()];
        let whole = mean_grid_likelihood(&a, &noise, SampleDensity::Gaussian).unwrap();
        let mut running = [None, None, None];
        for part in [&a[..120], &a[120..]] {
            accumulate_mean_grids(
                &mut running,
                [part, part, part],
                [&noise[..part.len()]; 3],
                [None, Some(SampleDensity::Gaussian), None],
            );
        }
        let running = running[1].as_ref().unwrap();
        let best = whole
            .cells()
            .map(|q| q.peak())
            .fold(f64::NEG_INFINITY, f64::max);
        let mut skipped = 0;
        for (x, y) in running.cells().zip(whole.cells()) {
            if x.at_zero == f64::NEG_INFINITY {
                assert!(y.peak() < best - DEAD_ROW, "{y:?}");
                skipped += 1;
                continue;
            }
            assert!((x.at_zero - y.at_zero).abs() < 1e-9 * y.at_zero.abs().max(1.0));
            assert!((x.slope - y.slope).abs() < 1e-6 * y.slope.abs().max(1.0));
        }
        assert!(skipped > 0);
    }
}
