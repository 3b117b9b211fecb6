//! A class's whole channel prior of eq. (4), the pulse mean's Normal included, fitted by
//! marginal likelihood to its members' mean-aware grid likelihoods
//! ([`crate::profile::pulse_mean`]), and how well the data determine each of its parameters.
//!
//! **Fit** ([`fit_channel_prior`]): type-II maximum likelihood of
//! `Σᵢ ln ∫ L_i(λ, σ², μ) Beta(λ; a, b) Gamma(1/σ²; α, β) N(μ; μ_c, σ²/n)` by EM, as
//! [`crate::discover::class_mixture::fit_class_prior_marginal`] fits the Beta and Gamma with μ
//! held at 0. In each grid cell μ is integrated in closed form
//! ([`crate::profile::pulse_mean::CellQuadratic::ln_mean_factor`]), which also gives its
//! posterior `N(m, 1/p)` there. The M-step: the Beta and Gamma from the posterior's expected
//! sufficient statistics (as there), and the Normal's closed forms for `μ | τ ~ N(μ_c, 1/(nτ))`:
//!
//! ```text
//! μ_c = Σᵢ E[τμ] / Σᵢ E[τ],      n = N / Σᵢ E[τ (μ − μ_c)²]
//! ```
//!
//! (the complete-data log prior separates into the three factors, so each M-step is exact for
//! its own).
//!
//! **Identification** ([`identification`]): the observed information of the marginal
//! log-likelihood at the fit in `(ln a, ln b, ln α, ln β, μ_c / s, ln n)` (`s = 1/√(n E τ)`,
//! the spread of the members' pulse means), by central differences of its gradient (Fisher's
//! identity: the posterior expectation of the complete-data score), and from its inverse the
//! profile standard error of each coordinate. A channel prior counts as **identified** when
//! the information is positive definite and every coordinate's 95% interval (`1.96` standard
//! errors) is narrower than `ln 2`: to second order, the profile log-likelihood falls by the
//! 1.92 nats of a 95% likelihood-ratio bound before any parameter changes by a factor of 2.
//! The rule reads the data only, never the truth (Fig. 10's `components` compare with the
//! truth separately).

use crate::discover::class_mixture::prior_from_margins;
use crate::model::mobility::{ChannelPrior, GammaParameterisation};
use crate::profile::posterior::{grid_point, PriorOnGrid, N_LN_VARIANCE, N_LOGIT};
use crate::profile::pulse_mean::{CellQuadratic, MeanGridLikelihood};
use nalgebra::{SMatrix, SVector};

/// Rows of the grid (`ln σ²` values).
const ROWS: usize = N_LN_VARIANCE;

/// Cells whose μ-profile log-likelihood is this far below an object's best are left out
/// (`e⁻²³ ≈ 10⁻¹⁰`: what they could add to a member's marginal likelihood under any prior
/// that favours them by less than `e⁷`).
const SUPPORT: f64 = -23.0;

/// EM stops when an iteration gains less than this (nats), as
/// [`crate::discover::class_mixture::fit_mixture`] does.
const CONVERGED: f64 = 0.01;

/// Iterations of a fit from no start, at most ([`fit_channel_prior`]).
pub const MAX_ITERATIONS: usize = 200;

/// The members' mean-aware grid likelihoods, each kept on the cells that can carry its
/// posterior, as `(cell, ℓ₀ − best, g, h)`.
#[derive(Clone, Debug, Default)]
pub struct MeanPopulation {
    starts: Vec<usize>,
    cells: Vec<u32>,
    at_zero: Vec<f64>,
    slope: Vec<f64>,
    curvature: Vec<f64>,
    ln_scale: Vec<f64>,
}

impl MeanPopulation {
    /// No members.
    pub fn new() -> Self {
        MeanPopulation {
            starts: vec![0],
            ..Default::default()
        }
    }

    /// Add a member.
    pub fn push(&mut self, g: &MeanGridLikelihood) {
        let quadratics: Vec<CellQuadratic> = g.cells().collect();
        let best = quadratics
            .iter()
            .map(CellQuadratic::peak)
            .fold(f64::NEG_INFINITY, f64::max);
        for (cell, q) in quadratics.iter().enumerate() {
            // (A cell not computed has a peak of −∞ and fails the test.)
            if q.peak() < best + SUPPORT || q.peak().is_nan() {
                continue;
            }
            self.cells.push(cell as u32);
            self.at_zero.push(q.at_zero - best);
            self.slope.push(q.slope);
            self.curvature.push(q.curvature);
        }
        self.starts.push(self.cells.len());
        self.ln_scale.push(best);
    }

    /// Number of members.
    pub fn len(&self) -> usize {
        self.ln_scale.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.ln_scale.is_empty()
    }
}

/// The E-step's sums over the members.
struct Expectations {
    /// `Σᵢ ln p_i`.
    log_likelihood: f64,
    /// Posterior mass per `logit λ` column and `ln σ²` row, summed over members.
    columns: [f64; N_LOGIT],
    rows: [f64; ROWS],
    /// `Σᵢ E[τ]`, `Σᵢ E[τμ]`, `Σᵢ E[τμ²]`.
    tau: f64,
    tau_mu: f64,
    tau_mu2: f64,
}

/// The precision `τ = 1/σ²` of each row.
fn row_precisions() -> [f64; ROWS] {
    std::array::from_fn(|j| (-grid_point(j * N_LOGIT).1).exp())
}

/// The E-step under `prior` (its Beta and Gamma on the grid, and `μ ~ N(mean, σ²/shrinkage)`).
///
/// Every cell's log weight is at most 0 (a member's values are kept relative to its best
/// peak, the μ factor is at most the peak's rise, the prior's log probabilities are below 0),
/// so the weights are taken as they are in one pass; only a member whose weights all
/// underflow is summed again relative to its largest.
fn expectations(
    pop: &MeanPopulation,
    prior: &ChannelPrior,
    gamma: GammaParameterisation,
) -> Expectations {
    let grid = PriorOnGrid::new(prior, gamma);
    let (row_ln, column_ln) = grid.factors();
    expectations_under(pop, prior, row_ln, column_ln)
}

/// [`expectations`] with the grid prior's log factors given per row and column (all 0: every
/// cell alike) and `μ ~ N(prior.mean, σ²/prior.shrinkage)`.
fn expectations_under(
    pop: &MeanPopulation,
    prior: &ChannelPrior,
    row_ln: &[f64],
    column_ln: &[f64],
) -> Expectations {
    let tau = row_precisions();
    let mut e = Expectations {
        log_likelihood: 0.0,
        columns: [0.0; N_LOGIT],
        rows: [0.0; ROWS],
        tau: 0.0,
        tau_mu: 0.0,
        tau_mu2: 0.0,
    };
    let mut columns = [0.0; N_LOGIT];
    let mut rows = [0.0; ROWS];
    for i in 0..pop.len() {
        let range = pop.starts[i]..pop.starts[i + 1];
        let mut pass = |shift: f64| {
            columns.fill(0.0);
            rows.fill(0.0);
            let (mut total, mut t, mut tm, mut tm2, mut best) =
                (0.0, 0.0, 0.0, 0.0, f64::NEG_INFINITY);
            for k in range.clone() {
                let cell = pop.cells[k] as usize;
                let (j, c) = (cell / N_LOGIT, cell % N_LOGIT);
                let q = CellQuadratic {
                    at_zero: pop.at_zero[k],
                    slope: pop.slope[k],
                    curvature: pop.curvature[k],
                };
                let (ln_factor, m, p) = q.ln_mean_factor(prior.mean, prior.shrinkage * tau[j]);
                let v = q.at_zero + ln_factor + row_ln[j] + column_ln[c];
                best = best.max(v);
                let w = (v - shift).exp();
                total += w;
                columns[c] += w;
                rows[j] += w;
                let wt = w * tau[j];
                t += wt;
                tm += wt * m;
                tm2 += wt * (m * m + 1.0 / p);
            }
            (total, t, tm, tm2, best)
        };
        let (mut total, mut t, mut tm, mut tm2, best) = pass(0.0);
        let mut shift = 0.0;
        if total.is_nan() || total <= 1e-250 {
            if best == f64::NEG_INFINITY || best.is_nan() {
                continue;
            }
            shift = best;
            (total, t, tm, tm2, _) = pass(shift);
        }
        e.log_likelihood += shift + total.ln() + pop.ln_scale[i];
        let inv = 1.0 / total;
        for (a, &b) in e.columns.iter_mut().zip(&columns) {
            *a += b * inv;
        }
        for (a, &b) in e.rows.iter_mut().zip(&rows) {
            *a += b * inv;
        }
        e.tau += t * inv;
        e.tau_mu += tm * inv;
        e.tau_mu2 += tm2 * inv;
    }
    e
}

/// The M-step: the prior maximising the expected complete-data log prior. `None` when the
/// expectations are degenerate.
fn maximise(
    e: &Expectations,
    members: usize,
    gamma: GammaParameterisation,
) -> Option<ChannelPrior> {
    let mut prior = prior_from_margins(&e.columns, &e.rows, members as f64, gamma)?;
    let mean = e.tau_mu / e.tau;
    let spread = e.tau_mu2 - 2.0 * mean * e.tau_mu + mean * mean * e.tau;
    if !(mean.is_finite() && spread.is_finite() && spread > 0.0) {
        return None;
    }
    prior.mean = mean;
    prior.shrinkage = members as f64 / spread;
    prior.validate().ok().map(|_| prior)
}

/// `Σᵢ ln ∫ L_i P(· | prior)`, up to the grid likelihoods' constants: the members' log
/// marginal likelihood under `prior`.
pub fn ln_marginal_likelihood(
    pop: &MeanPopulation,
    prior: &ChannelPrior,
    gamma: GammaParameterisation,
) -> f64 {
    expectations(pop, prior, gamma).log_likelihood
}

/// The channel prior of eq. (4), μ's Normal included, that maximises the members' marginal
/// likelihood, by EM from `start` (or, without one, from the members' posteriors under a
/// flat prior on the box and `μ ~ N(0, σ²)`). Stops when an iteration gains less than 0.01
/// nats, or after `iterations` (an online refit started from the last round's fit can take
/// few: EM goes on from where it stopped next round). `None` for no members.
pub fn fit_channel_prior(
    pop: &MeanPopulation,
    start: Option<ChannelPrior>,
    iterations: usize,
    gamma: GammaParameterisation,
) -> Option<ChannelPrior> {
    if pop.is_empty() {
        return None;
    }
    let members = pop.len();
    let mut prior = match start {
        Some(p) => p,
        None => {
            // Flat on the box (every cell alike: a Beta(1, 1) on λ is not flat in logit λ),
            // μ ~ N(0, σ²); only the prior's mean and shrinkage are read.
            let flat = ChannelPrior {
                beta: [1.0, 1.0],
                gamma: [1.0, 1.0],
                mean: 0.0,
                shrinkage: 1.0,
            };
            let e = expectations_under(pop, &flat, &[0.0; ROWS], &[0.0; N_LOGIT]);
            maximise(&e, members, gamma)?
        }
    };
    let mut previous = f64::NEG_INFINITY;
    for _ in 0..iterations {
        let e = expectations(pop, &prior, gamma);
        if e.log_likelihood - previous <= CONVERGED {
            break;
        }
        previous = e.log_likelihood;
        match maximise(&e, members, gamma) {
            Some(p) => prior = p,
            None => break,
        }
    }
    Some(prior)
}

/// How well the members' data determine a fitted channel prior ([`identification`]).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Identification {
    /// Profile standard errors of `(ln a, ln b, ln α, ln β, μ_c / s, ln n)`; `NaN` where the
    /// information is not positive definite.
    pub standard_errors: [f64; 6],
    /// Whether every coordinate's 95% interval is narrower than `ln 2`.
    pub identified: bool,
}

/// The coordinates of [`Identification`] (`s` the scale of μ_c), and back.
fn coordinates(p: &ChannelPrior, s: f64) -> SVector<f64, 6> {
    SVector::from([
        p.beta[0].ln(),
        p.beta[1].ln(),
        p.gamma[0].ln(),
        p.gamma[1].ln(),
        p.mean / s,
        p.shrinkage.ln(),
    ])
}

fn prior_at(x: &SVector<f64, 6>, s: f64) -> ChannelPrior {
    ChannelPrior {
        beta: [x[0].exp(), x[1].exp()],
        gamma: [x[2].exp(), x[3].exp()],
        mean: x[4] * s,
        shrinkage: x[5].exp(),
    }
}

/// Coordinate step of the central differences.
const STEP: f64 = 0.01;

/// The gradient of the members' marginal log-likelihood in the coordinates of
/// [`Identification`] (`s` the μ scale), by Fisher's identity: the posterior expectation of the
/// complete-data score. The grid priors are exponential families in `(a, b)` with statistics
/// `(ln λ, ln(1 − λ))` and in `(α, −1/scale)` with `(ln τ, τ)`, normalised on the box, so their
/// scores are the posterior's expected statistics less the prior's; μ's Normal is not
/// restricted.
fn score(
    pop: &MeanPopulation,
    prior: &ChannelPrior,
    gamma: GammaParameterisation,
    s: f64,
) -> SVector<f64, 6> {
    let e = expectations(pop, prior, gamma);
    let grid = PriorOnGrid::new(prior, gamma);
    let (row_ln, column_ln) = grid.factors();
    let members = pop.len() as f64;
    let tau = row_precisions();
    let (mut d_ln_lam, mut d_ln_one_minus) = (0.0, 0.0);
    for (c, (&mass, &ln_prior)) in e.columns.iter().zip(column_ln).enumerate() {
        let (logit, _) = grid_point(c);
        let (ln_lam, ln_one_minus) = (-(-logit).exp().ln_1p(), -logit.exp().ln_1p());
        let w = mass - members * ln_prior.exp();
        d_ln_lam += w * ln_lam;
        d_ln_one_minus += w * ln_one_minus;
    }
    let (mut d_ln_tau, mut d_tau) = (0.0, 0.0);
    for ((&mass, &ln_prior), &t) in e.rows.iter().zip(row_ln).zip(&tau) {
        let w = mass - members * ln_prior.exp();
        d_ln_tau += w * t.ln();
        d_tau += w * t;
    }
    let scale = gamma.scale(prior.gamma[1]);
    // d ln(scale) / d ln(β): +1 for a scale, −1 for a rate.
    let scale_sign = if gamma.scale(2.0) > gamma.scale(1.0) {
        1.0
    } else {
        -1.0
    };
    let (mu, n) = (prior.mean, prior.shrinkage);
    let spread = e.tau_mu2 - 2.0 * mu * e.tau_mu + mu * mu * e.tau;
    SVector::from([
        prior.beta[0] * d_ln_lam,
        prior.beta[1] * d_ln_one_minus,
        prior.gamma[0] * d_ln_tau,
        scale_sign * d_tau / scale,
        s * n * (e.tau_mu - mu * e.tau),
        0.5 * members - 0.5 * n * spread,
    ])
}

/// The identification of `prior` (a fit to `pop`) from the observed information of the
/// members' marginal log-likelihood (module docs): central differences of its gradient
/// (by Fisher's identity), 12 E-steps.
pub fn identification(
    pop: &MeanPopulation,
    prior: &ChannelPrior,
    gamma: GammaParameterisation,
) -> Identification {
    let e = expectations(pop, prior, gamma);
    let s = (pop.len() as f64 / (prior.shrinkage * e.tau)).sqrt();
    let x0 = coordinates(prior, s);
    let mut h = SMatrix::<f64, 6, 6>::zeros();
    for k in 0..6 {
        let step = SVector::<f64, 6>::from_fn(|i, _| if i == k { STEP } else { 0.0 });
        let up = score(pop, &prior_at(&(x0 + step), s), gamma, s);
        let down = score(pop, &prior_at(&(x0 - step), s), gamma, s);
        h.set_column(k, &(-(up - down) / (2.0 * STEP)));
    }
    let h = (h + h.transpose()) * 0.5;
    let nan = Identification {
        standard_errors: [f64::NAN; 6],
        identified: false,
    };
    let Some(chol) = h.cholesky() else {
        return nan;
    };
    let cov = chol.inverse();
    let standard_errors: [f64; 6] = std::array::from_fn(|k| cov[(k, k)].sqrt());
    Identification {
        standard_errors,
        identified: standard_errors
            .iter()
            .all(|se| 1.96 * se < std::f64::consts::LN_2),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::mobility::table1_classes;
    use crate::profile::posterior::SampleDensity;
    use crate::profile::pulse_mean::mean_grid_likelihood;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, Normal};

    /// Members of a class drawn from `prior`: each object's 400 samples of eq. (2) with
    /// noise of standard deviation `noise_sd`.
    fn members(prior: &ChannelPrior, count: usize, noise_sd: f64, seed: u64) -> MeanPopulation {
        let gamma = GammaParameterisation::ShapeScale;
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let noise = Normal::new(0.0, noise_sd).unwrap();
        let mut pop = MeanPopulation::new();
        for _ in 0..count {
            let p = prior.sample(gamma, &mut rng);
            let pulse = Normal::new(p.mean, p.variance.sqrt()).unwrap();
            let a: Vec<f64> = (0..400)
                .map(|_| {
                    let u = if rng.gen::<f64>() < p.rate {
                        pulse.sample(&mut rng)
                    } else {
                        0.0
                    };
                    u + noise.sample(&mut rng)
                })
                .collect();
            let g = mean_grid_likelihood(
                &a,
                &vec![noise_sd * noise_sd; a.len()],
                SampleDensity::Gaussian,
            )
            .unwrap();
            pop.push(&g);
        }
        pop
    }

    /// Table 1's class 3 (frequent pulses, n = 10) with a mean of 0.5 and class 2 (n = 2),
    /// 100 members each, noise small against the pulses: the fit recovers μ_c within 4
    /// standard errors of a mean of 100 pulse means (`σ̄/√(n·100)`) and n within a factor
    /// 1.5 (its sampling error with 100 members is about √(2/100) ≈ 14%), and calls the prior
    /// identified.
    #[test]
    fn the_fit_recovers_the_pulse_mean_prior() {
        let gamma = GammaParameterisation::ShapeScale;
        for (class, mean, noise_sd, seed) in [(2, 0.5, 0.05, 1), (1, 0.0, 0.05, 2)] {
            let mut truth = table1_classes()[class].speed;
            truth.mean = mean;
            let pop = members(&truth, 100, noise_sd, seed);
            let fit = fit_channel_prior(&pop, None, MAX_ITERATIONS, gamma).unwrap();
            // σ̄ from the Gamma's mean variance, β/(α − 1) in shape-rate terms.
            let mean_var = 1.0 / (truth.gamma[1] * (truth.gamma[0] - 1.0));
            let se = (mean_var / (truth.shrinkage * 100.0)).sqrt();
            assert!((fit.mean - mean).abs() < 4.0 * se, "{fit:?} (se {se})");
            let ratio = fit.shrinkage / truth.shrinkage;
            assert!((1.0 / 1.5..1.5).contains(&ratio), "{fit:?}");
            let id = identification(&pop, &fit, gamma);
            assert!(id.identified, "{id:?}");
        }
    }

    /// The gradient by Fisher's identity is the gradient of the marginal log-likelihood:
    /// within 1% (or 0.05 nats) of central differences of it, in every coordinate, away from
    /// the fit.
    #[test]
    fn the_score_is_the_gradient_of_the_marginal_likelihood() {
        let gamma = GammaParameterisation::ShapeScale;
        let truth = table1_classes()[1].speed;
        let pop = members(&truth, 30, 0.1, 4);
        let mut at = truth;
        at.mean = 0.2;
        at.shrinkage = 3.0;
        let s = 0.7;
        let x = coordinates(&at, s);
        let g = score(&pop, &at, gamma, s);
        for k in 0..6 {
            let step = SVector::<f64, 6>::from_fn(|i, _| if i == k { 1e-4 } else { 0.0 });
            let f = |x: &SVector<f64, 6>| ln_marginal_likelihood(&pop, &prior_at(x, s), gamma);
            let numeric = (f(&(x + step)) - f(&(x - step))) / 2e-4;
            assert!(
                (g[k] - numeric).abs() < 0.01 * numeric.abs() + 0.05,
                "coordinate {k}: {} vs {numeric}",
                g[k]
            );
        }
    }

    /// Pulses lost in the noise (class 1's rare 0.1-sized pulses under a noise of 1): the data
    /// cannot tell its prior from a neighbour's, and the rule says so.
    #[test]
    fn pulses_lost_in_the_noise_are_not_identified() {
        let gamma = GammaParameterisation::ShapeScale;
        let truth = table1_classes()[0].speed;
        let pop = members(&truth, 100, 1.0, 3);
        let fit = fit_channel_prior(&pop, None, MAX_ITERATIONS, gamma).unwrap();
        let id = identification(&pop, &fit, gamma);
        assert!(!id.identified, "{fit:?} {id:?}");
    }
}
