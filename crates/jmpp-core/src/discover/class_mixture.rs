//! Classes as a mixture of the paper's class priors over the objects' data, and the birth of a
//! class by a likelihood-ratio test: the default recogniser of `jmpp reproduce fig11`.
//!
//! **Model.** Each class `c` is one channel's prior of eq. (4), `λ ~ Beta(a_c, b_c)` and the
//! precision `1/σ² ~ Gamma(α_c, β_c)` (μ held at 0), with a weight `w_c`. An object `i` enters
//! through its grid likelihood `L_i(λ, σ²)` ([`crate::profile::posterior::grid_likelihood`]),
//! so its marginal likelihood under a class is `p_ic = Σ_g L_i(g) P(g | Ψ_c)` on the grid: the
//! object's uncertainty is integrated, never replaced by a point estimate (the
//! posterior-mean point estimates of [`crate::discover::recognition`] pile into knots where the data do
//! not identify a profile, and a Gaussian component on a knot is a false birth). This is the
//! hierarchical model the paper writes (eqs. 3–4), fitted as a mixture.
//!
//! **Fit** ([`fit_mixture`]): EM. The E-step's responsibilities are `r_ic ∝ w_c p_ic`; the
//! M-step refits each class's Beta and Gamma to the expected sufficient statistics
//! (`E ln λ`, `E ln(1 − λ)`, `E τ`, `E ln τ`) of the objects' posteriors under that class,
//! weighted by `r_ic` ([`crate::discover::hyper_fit::fit_beta_moments`],
//! [`crate::discover::hyper_fit::fit_gamma_moments`]): the EM of the hierarchical model on the grid
//! (Dempster, Laird & Rubin 1977), with one departure. The priors are used restricted to the
//! grid's box, but the M-step fits the unrestricted Beta and Gamma to the moments, ignoring the
//! mass the box cuts off; the two agree wherever a class's posteriors stay inside the box. The
//! exact M-step of the restricted priors (a two-parameter exponential family per axis on the
//! grid, fitted by Newton's method) makes both figures worse: Fig. 11's P(5 classes) plateaus
//! at 0.90, and Fig. 10's ratio after 10 × 80 points is 300 instead of 201 (docs/design.md).
//!
//! **Birth** ([`birth_test`]): with the current classes held fixed, one more class is fitted by
//! EM (its Beta, Gamma and weight `π`), started on the objects the current classes explain
//! worst relative to a flat prior. The statistic is the log-likelihood gain
//! `T = Σᵢ ln((1 − π) + π p_i,new / p_i,known)`, as in [`crate::discover::novelty_test`] but with the new
//! class learned, and the class is born when `T` exceeds the BIC's price of its 5 parameters,
//! `(5/2) ln N` (Schwarz 1978): no free scale. Holding the current classes fixed is what keeps
//! the test from splitting a known class whose spread the model does not fit exactly. A joint refit
//! of 5 classes to Fig. 11's 4 known ones is preferred by ΔBIC 17–27 in 3 of 8 seeds, by
//! splitting class 2 (docs/design.md).
//!
//! **Online** ([`MixtureRecognizer`]): the first round fits the mixture; every round runs one
//! birth test, and the youngest class keeps being refitted with the older ones held.
//!
//! **Where we depart from the paper.** The paper re-clusters the running profiles Θ̂ with its
//! penalised within-cluster variance and refits each Ψ_c on its members' profiles; here the
//! classes are fitted to the objects' likelihoods directly (the profiles are integrated out),
//! and the count changes by a test rather than a search over `[C − ΔC, C + ΔC]`: at most one
//! birth a round. Only the youngest class can die (when its weight falls below one object);
//! the held classes are not tested for death or merging.

use crate::discover::hyper_fit::{fit_beta_moments, fit_gamma_moments, BetaMoments};
use crate::discover::recognition::{score_counts, ClassEvent, Criterion};
use crate::model::mobility::{ChannelPrior, GammaParameterisation};
use crate::numeric::log_sum_exp::{ln_add, ln_sum_exp};
use crate::profile::posterior::{
    grid_point, GridLikelihood, PriorOnGrid, GRID_POINTS, N_LOGIT as LOGIT_POINTS,
};

/// Relative size below which a grid likelihood's values are left out of an object's runs
/// (`e⁻³⁴·⁵ ≈ 10⁻¹⁵` of its largest): sums over the grid change by less than 10⁻¹² relative.
const SUPPORT: f64 = -34.5;

/// One contiguous stretch of an object's grid likelihood within one `ln σ²` row: grid cells
/// `first .. first + len`, values from `offset` in [`Population::values`].
#[derive(Clone, Copy, Debug, Default)]
struct Run {
    first: u32,
    len: u32,
    offset: u32,
}

/// The objects' grid likelihoods, each scaled by its largest value and kept, row by row of the
/// grid, from its first to its last value above 10⁻¹⁵ of the largest (a posterior's support
/// is an interval along each row, so the sums are contiguous and vectorise).
#[derive(Clone, Debug, Default)]
pub struct Population {
    /// Start of each object's runs in `runs` (one more than there are objects).
    starts: Vec<usize>,
    runs: Vec<Run>,
    values: Vec<f64>,
    /// `max_g ln L_i(g)`.
    ln_scale: Vec<f64>,
    /// `Σ_g L_i(g)`, scaled: the flat prior's sum.
    flat: Vec<f64>,
}

impl Population {
    /// No objects.
    pub fn new() -> Self {
        Population {
            starts: vec![0],
            ..Default::default()
        }
    }

    /// Add an object.
    pub fn push(&mut self, g: &GridLikelihood) {
        let ln = g.ln_values();
        let best = ln.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let mut flat = 0.0;
        for (j, row) in ln.chunks(LOGIT_POINTS).enumerate() {
            let inside = |l: &f64| l - best >= SUPPORT;
            let (Some(lo), Some(hi)) = (row.iter().position(inside), row.iter().rposition(inside))
            else {
                continue;
            };
            self.runs.push(Run {
                first: (j * LOGIT_POINTS + lo) as u32,
                len: (hi + 1 - lo) as u32,
                offset: self.values.len() as u32,
            });
            for &l in &row[lo..=hi] {
                let v = (l - best).exp();
                flat += v;
                self.values.push(v);
            }
        }
        self.starts.push(self.runs.len());
        self.ln_scale.push(best);
        self.flat.push(flat);
    }

    /// Number of objects.
    pub fn len(&self) -> usize {
        self.ln_scale.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.ln_scale.is_empty()
    }

    /// Object `i`'s runs, each as (its cells' start, its values).
    fn runs(&self, i: usize) -> impl Iterator<Item = (usize, &[f64])> {
        self.runs[self.starts[i]..self.starts[i + 1]]
            .iter()
            .map(|r| {
                let o = r.offset as usize;
                (r.first as usize, &self.values[o..o + r.len as usize])
            })
    }

    /// `Σ_g L_i(g) · weights[g]` (scaled by `e^{−ln_scale_i}`) for the objects from `from` on
    /// (`out[i − from]`).
    fn dot_from(&self, from: usize, weights: &[f64], out: &mut [f64]) {
        for (i, o) in (from..).zip(out.iter_mut()) {
            *o = self
                .runs(i)
                .map(|(first, values)| {
                    let w = &weights[first..first + values.len()];
                    dot(values, w)
                })
                .sum();
        }
    }

    /// `agg[g] += Σᵢ coef[i] · L_i(g)` (scaled).
    fn accumulate(&self, coef: &[f64], agg: &mut [f64]) {
        for (i, &k) in coef.iter().enumerate() {
            if k == 0.0 {
                continue;
            }
            for (first, values) in self.runs(i) {
                let a = &mut agg[first..first + values.len()];
                for (a, &v) in a.iter_mut().zip(values) {
                    *a += k * v;
                }
            }
        }
    }

    /// `ln Σ_g L_i(g) / G`: object `i`'s marginal likelihood under the flat prior on the box.
    fn ln_flat(&self, i: usize) -> f64 {
        (self.flat[i] / GRID_POINTS as f64).ln() + self.ln_scale[i]
    }
}

/// `Σ aₖ bₖ` with four running sums, so that the loop vectorises (one sum would fix the order
/// of the additions).
#[inline]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let tail: f64 = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .map(|(x, y)| x * y)
        .sum();
    for (x, y) in ca.zip(cb) {
        for k in 0..4 {
            acc[k] += x[k] * y[k];
        }
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

/// One class of the mixture.
#[derive(Clone, Debug, PartialEq)]
pub struct MixtureClass {
    /// Its prior (the heading channel's Beta and Gamma; μ 0, shrinkage 1).
    pub prior: ChannelPrior,
    /// Its weight.
    pub weight: f64,
}

/// A class's prior on the grid, ready for sums: cell probabilities divided by the largest.
struct Cells {
    weights: Vec<f64>,
    ln_scale: f64,
}

impl Cells {
    /// The flat prior on the box (unnormalised: every cell 1).
    fn flat() -> Self {
        Cells {
            weights: vec![1.0; GRID_POINTS],
            ln_scale: 0.0,
        }
    }

    fn new(prior: &ChannelPrior, gamma: GammaParameterisation) -> Self {
        let g = PriorOnGrid::new(prior, gamma);
        let (rows, columns) = g.factors();
        let scaled = |axis: &[f64]| {
            let best = axis.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            (
                axis.iter().map(|l| (l - best).exp()).collect::<Vec<f64>>(),
                best,
            )
        };
        let ((r, rb), (c, cb)) = (scaled(rows), scaled(columns));
        let mut weights = Vec::with_capacity(GRID_POINTS);
        for x in &r {
            weights.extend(c.iter().map(|y| x * y));
        }
        Cells {
            weights,
            ln_scale: rb + cb,
        }
    }
}

/// Per-object marginal sums `s_i = Σ_g L_i(g) P(g)` (scaled) and their logarithms
/// `ln p_i = ln s_i + ln_scale_i + ln_scale_P`, for every object.
fn marginals(pop: &Population, cells: &Cells, sums: &mut [f64], ln: &mut [f64]) {
    marginals_from(pop, 0, cells, sums, ln);
}

/// [`marginals`] for the objects from `from` on (`sums[i − from]`, `ln[i − from]`).
fn marginals_from(pop: &Population, from: usize, cells: &Cells, sums: &mut [f64], ln: &mut [f64]) {
    pop.dot_from(from, &cells.weights, sums);
    for ((l, &s), &scale) in ln.iter_mut().zip(sums.iter()).zip(&pop.ln_scale[from..]) {
        *l = s.ln() + scale + cells.ln_scale;
    }
}

/// The M-step of one class: Beta and Gamma fitted to the expected sufficient statistics of the
/// objects' posteriors under `cells`, object `i` weighted by `resp[i]` (its posterior under the
/// class is `L_i(g) P(g) / s_i`). `None` when the weights are all 0.
fn refit(
    pop: &Population,
    cells: &Cells,
    sums: &[f64],
    resp: &[f64],
    gamma: GammaParameterisation,
    agg: &mut [f64],
) -> Option<ChannelPrior> {
    let coef: Vec<f64> = resp
        .iter()
        .zip(sums)
        .map(|(&r, &s)| if s > 0.0 { r / s } else { 0.0 })
        .collect();
    agg.iter_mut().for_each(|a| *a = 0.0);
    pop.accumulate(&coef, agg);
    for (a, &w) in agg.iter_mut().zip(&cells.weights) {
        *a *= w;
    }
    prior_from_posterior(agg, gamma)
}

/// Beta and Gamma fitted to the grid distribution `agg` (unnormalised).
fn prior_from_posterior(agg: &[f64], gamma: GammaParameterisation) -> Option<ChannelPrior> {
    let total: f64 = agg.iter().sum();
    // The moments of λ need the distribution's column sums, those of τ its row sums.
    let mut columns = [0.0; LOGIT_POINTS];
    let mut rows = vec![0.0; GRID_POINTS / LOGIT_POINTS];
    for (row, chunk) in rows.iter_mut().zip(agg.chunks(LOGIT_POINTS)) {
        for (c, &a) in columns.iter_mut().zip(chunk) {
            *c += a;
        }
        *row = chunk.iter().sum();
    }
    prior_from_margins(&columns, &rows, total, gamma)
}

/// Beta and Gamma fitted to a grid distribution given by its margins: `columns[i]`, the
/// (unnormalised) mass of `logit λ` column `i`, and `rows[j]`, that of `ln σ²` row `j`, of
/// total mass `total` (μ 0, shrinkage 1).
pub(crate) fn prior_from_margins(
    columns: &[f64],
    rows: &[f64],
    total: f64,
    gamma: GammaParameterisation,
) -> Option<ChannelPrior> {
    if total.is_nan() || total <= 0.0 || total.is_infinite() {
        return None;
    }
    let (mut m_lam, mut m_lam2, mut m_ln, mut m_ln1, mut m_tau, mut m_ln_tau) =
        (0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    for (i, &a) in columns.iter().enumerate() {
        let w = a / total;
        let (logit, _) = grid_point(i);
        let lam = 1.0 / (1.0 + (-logit).exp());
        m_lam += w * lam;
        m_lam2 += w * lam * lam;
        m_ln += w * -(-logit).exp().ln_1p();
        m_ln1 += w * -logit.exp().ln_1p();
    }
    for (j, &a) in rows.iter().enumerate() {
        let w = a / total;
        let (_, ln_var) = grid_point(j * LOGIT_POINTS);
        m_tau += w * (-ln_var).exp();
        m_ln_tau += w * -ln_var;
    }
    let beta = fit_beta_moments(BetaMoments {
        mean: m_lam,
        variance: (m_lam2 - m_lam * m_lam).max(0.0),
        mean_ln: m_ln,
        mean_ln_complement: m_ln1,
    });
    let (shape, scale) = fit_gamma_moments(m_tau, m_ln_tau);
    let prior = ChannelPrior {
        beta,
        gamma: [shape, gamma.second_parameter(scale)],
        mean: 0.0,
        shrinkage: 1.0,
    };
    prior.validate().ok().map(|_| prior)
}

/// A fitted mixture.
#[derive(Clone, Debug, PartialEq)]
pub struct Mixture {
    /// Its classes.
    pub classes: Vec<MixtureClass>,
    /// Every object's class of highest responsibility.
    pub assignment: Vec<usize>,
    /// Its log-likelihood `Σᵢ ln Σ_c w_c p_ic`.
    pub log_likelihood: f64,
}

/// [`fit_mixture`] stops when an iteration gains less than this log-likelihood (nats): a
/// thousandth of a birth's price at the least.
const CONVERGED: f64 = 0.01;

/// Iterations of [`fit_mixture`] at most.
const MAX_ITERATIONS: usize = 200;

/// Fit the mixture by EM from a first assignment of every object to one of `k` classes
/// (`labels[i] < k`): the first M-step takes each object's posterior under the flat prior.
/// Stops when an iteration gains less than 0.01 nats. A class that loses every
/// object is dropped.
pub fn fit_mixture(
    pop: &Population,
    labels: &[usize],
    k: usize,
    gamma: GammaParameterisation,
) -> Mixture {
    let n = pop.len();
    let mut agg = vec![0.0; GRID_POINTS];
    let flat = Cells::flat();
    let mut classes: Vec<MixtureClass> = (0..k)
        .filter_map(|c| {
            let resp: Vec<f64> = labels
                .iter()
                .map(|&l| f64::from(u8::from(l == c)))
                .collect();
            let members = resp.iter().sum::<f64>();
            refit(pop, &flat, &pop.flat, &resp, gamma, &mut agg).map(|prior| MixtureClass {
                prior,
                weight: members / n as f64,
            })
        })
        .collect();
    let mut previous = f64::NEG_INFINITY;
    let mut lnp = vec![vec![0.0; n]; classes.len()];
    let mut s = vec![vec![0.0; n]; classes.len()];
    let mut log_likelihood = f64::NEG_INFINITY;
    let mut resp = vec![vec![0.0; n]; classes.len()];
    for _ in 0..MAX_ITERATIONS {
        let cells: Vec<Cells> = classes
            .iter()
            .map(|c| Cells::new(&c.prior, gamma))
            .collect();
        for (c, cell) in cells.iter().enumerate() {
            marginals(pop, cell, &mut s[c], &mut lnp[c]);
        }
        log_likelihood = 0.0;
        let mut row = vec![0.0; classes.len()];
        for i in 0..n {
            for (c, class) in classes.iter().enumerate() {
                row[c] = class.weight.ln() + lnp[c][i];
            }
            let total = ln_sum_exp(row.iter().copied());
            log_likelihood += total;
            for c in 0..classes.len() {
                resp[c][i] = (row[c] - total).exp();
            }
        }
        let converged = log_likelihood - previous <= CONVERGED;
        previous = log_likelihood;
        if converged {
            break;
        }
        for (c, class) in classes.iter_mut().enumerate() {
            class.weight = resp[c].iter().sum::<f64>() / n as f64;
            if let Some(p) = refit(pop, &cells[c], &s[c], &resp[c], gamma, &mut agg) {
                class.prior = p;
            }
        }
    }
    let assignment: Vec<usize> = (0..n)
        .map(|i| {
            (0..classes.len())
                .max_by(|&a, &b| resp[a][i].total_cmp(&resp[b][i]))
                .unwrap_or(0)
        })
        .collect();
    // Drop the classes no object is assigned to, and renumber.
    let mut keep: Vec<usize> = (0..classes.len())
        .filter(|c| assignment.contains(c))
        .collect();
    if keep.is_empty() {
        keep = (0..classes.len()).collect();
    }
    let index: Vec<Option<usize>> = (0..classes.len())
        .map(|c| keep.iter().position(|&k| k == c))
        .collect();
    let total_weight: f64 = keep.iter().map(|&c| classes[c].weight).sum();
    Mixture {
        classes: keep
            .iter()
            .map(|&c| MixtureClass {
                prior: classes[c].prior,
                weight: classes[c].weight / total_weight,
            })
            .collect(),
        assignment: assignment.iter().map(|&c| index[c].unwrap_or(0)).collect(),
        log_likelihood,
    }
}

/// One class's prior fitted to its members' grid likelihoods by marginal likelihood
/// (type-II maximum likelihood, empirical Bayes): the Beta and Gamma that maximise
/// `Σᵢ ln ∫ L_i(λ, σ²) P(λ, σ² | Ψ_c)`, by the EM of [`fit_mixture`] with one class. Unlike
/// a fit to the members' point profiles ([`crate::discover::hyper_fit::fit_class_prior`]), an object
/// whose pulses are lost in the noise constrains the prior only as far as its data do (Bishop,
/// *Pattern Recognition and Machine Learning*, 2006, §3.5). The pulse mean is held at 0 and
/// the shrinkage at 1 (this grid has no μ axis; [`crate::discover::mean_prior_fit`] fits μ_c
/// and n on one that has). `None` for an empty population.
///
/// Where the data do not identify the profile (a flat likelihood over part of the box), the
/// marginal likelihood is flat there too and the fit stops where EM's gain falls below
/// 0.01 nats, which can be far from the generating prior: docs/REPRODUCING.md, Fig. 10.
pub fn fit_class_prior_marginal(
    pop: &Population,
    gamma: GammaParameterisation,
) -> Option<ChannelPrior> {
    if pop.is_empty() {
        return None;
    }
    let m = fit_mixture(pop, &vec![0; pop.len()], 1, gamma);
    m.classes.first().map(|c| c.prior)
}

/// What [`birth_test`] found.
#[derive(Clone, Debug, PartialEq)]
pub struct Birth {
    /// The log-likelihood gain `T` of the extra class.
    pub statistic: f64,
    /// Its price, `(5/2) ln N`.
    pub penalty: f64,
    /// The extra class (its weight is `π`).
    pub class: MixtureClass,
    /// Whether `T` exceeds the price.
    pub born: bool,
}

/// Iterations of a new class's EM at most ([`birth_test`]).
const BIRTH_ITERATIONS: usize = 15;

/// Iterations of the youngest class's EM at most per round ([`MixtureRecognizer::round`]):
/// it starts where the last round left it, with one object more.
const TRACKING_ITERATIONS: usize = 3;

/// How [`fit_extra`] starts.
enum Start<'a> {
    /// On the `max(5, N/20)` objects with the largest `ln p_flat − ln p_known`.
    Novel,
    /// From a class.
    From(&'a MixtureClass),
}

/// `ln p_i` under `class`'s prior alone, for the objects from `from` on.
fn ln_marginals_from(
    pop: &Population,
    from: usize,
    class: &MixtureClass,
    gamma: GammaParameterisation,
) -> Vec<f64> {
    let n = pop.len() - from;
    let (mut sums, mut lnp) = (vec![0.0; n], vec![0.0; n]);
    marginals_from(
        pop,
        from,
        &Cells::new(&class.prior, gamma),
        &mut sums,
        &mut lnp,
    );
    lnp
}

/// `ln((1 − π) e^{known} + π e^{extra})`.
#[inline]
fn ln_mix(known: f64, extra: f64, pi: f64) -> f64 {
    ln_add((1.0 - pi).ln() + known, pi.ln() + extra)
}

/// What [`fit_extra`] fitted.
struct Extra {
    class: MixtureClass,
    /// `Σᵢ ln((1 − π) + π p_i / e^{known_i})`, at least 0.
    gain: f64,
    /// `ln p_i` of every object under the class's prior.
    ln_density: Vec<f64>,
}

/// EM (at most `iterations` steps) for one class added, with weight `π`, to a fixed mixture
/// whose log density at each object is `known[i]`: the extra class's Beta, Gamma and `π`,
/// with its log-likelihood gain. `None` when it cannot start (no objects, or a start with no
/// weight).
fn fit_extra(
    pop: &Population,
    known: &[f64],
    start: Start,
    gamma: GammaParameterisation,
    iterations: usize,
) -> Option<Extra> {
    let n = pop.len();
    if n == 0 {
        return None;
    }
    let mut sums = vec![0.0; n];
    let mut lnp = vec![0.0; n];
    let mut agg = vec![0.0; GRID_POINTS];
    let mut resp = vec![0.0; n];
    let (mut prior, mut pi) = match start {
        Start::Novel => {
            let mut novelty: Vec<(f64, usize)> =
                (0..n).map(|i| (pop.ln_flat(i) - known[i], i)).collect();
            novelty.sort_by(|a, b| b.0.total_cmp(&a.0));
            for &(_, i) in novelty.iter().take((n / 20).max(5).min(n)) {
                resp[i] = 1.0;
            }
            (
                refit(pop, &Cells::flat(), &pop.flat, &resp, gamma, &mut agg)?,
                0.05,
            )
        }
        Start::From(c) => (c.prior, c.weight.clamp(1e-6, 1.0 - 1e-6)),
    };
    // Each step evaluates the gain of the current (prior, π), then moves them; the gain never
    // falls (EM) but can creep along a plateau before it climbs, so every step is taken
    // unless one gains nothing.
    let mut gain = f64::NEG_INFINITY;
    let mut best = MixtureClass { prior, weight: pi };
    let mut best_ln = Vec::new();
    for step in 0..=iterations {
        let cells = Cells::new(&prior, gamma);
        marginals(pop, &cells, &mut sums, &mut lnp);
        let g: f64 = lnp
            .iter()
            .zip(known)
            .map(|(&l, &k)| ln_mix(k, l, pi) - k)
            .sum();
        let gained = g - gain;
        if g >= gain {
            gain = g;
            best = MixtureClass { prior, weight: pi };
            best_ln.clone_from(&lnp);
        }
        if step == iterations || gained <= 0.0 {
            break;
        }
        for ((r, &l), &k) in resp.iter_mut().zip(&lnp).zip(known) {
            let (a, b) = ((1.0 - pi).ln() + k, pi.ln() + l);
            *r = 1.0 / (1.0 + (a - b).exp());
        }
        pi = (resp.iter().sum::<f64>() / n as f64).clamp(1e-6, 1.0 - 1e-6);
        match refit(pop, &cells, &sums, &resp, gamma, &mut agg) {
            Some(p) => prior = p,
            None => break,
        }
    }
    Some(Extra {
        class: best,
        gain: gain.max(0.0),
        ln_density: best_ln,
    })
}

/// Test for one more class than the fixed mixture whose log density at each object is
/// `known[i]` (module documentation): the extra class fitted by EM from the objects least
/// explained by the mixture relative to the flat prior, and born when its gain exceeds the
/// BIC's price `(5/2) ln N`. `None` for an empty population.
pub fn birth_test(pop: &Population, known: &[f64], gamma: GammaParameterisation) -> Option<Birth> {
    let extra = fit_extra(pop, known, Start::Novel, gamma, BIRTH_ITERATIONS)?;
    let penalty = 2.5 * (pop.len() as f64).ln();
    Some(Birth {
        statistic: extra.gain,
        penalty,
        class: extra.class,
        born: extra.gain > penalty,
    })
}

/// Every object's `ln Σ_c w_c p_ic` under `classes`.
pub fn ln_mixture_density(
    pop: &Population,
    classes: &[MixtureClass],
    gamma: GammaParameterisation,
) -> Vec<f64> {
    ln_mixture_density_from(pop, 0, classes, gamma)
}

/// [`ln_mixture_density`] for the objects from `from` on.
fn ln_mixture_density_from(
    pop: &Population,
    from: usize,
    classes: &[MixtureClass],
    gamma: GammaParameterisation,
) -> Vec<f64> {
    let mut out = vec![f64::NEG_INFINITY; pop.len() - from];
    for class in classes {
        for (o, l) in out
            .iter_mut()
            .zip(ln_marginals_from(pop, from, class, gamma))
        {
            *o = ln_add(*o, class.weight.ln() + l);
        }
    }
    out
}

/// Settings of [`MixtureRecognizer`].
#[derive(Clone, Copy, Debug)]
pub struct MixtureSettings {
    /// The count of the first round (C(1); paper: 4).
    pub initial_classes: usize,
    /// Reading of the Gamma priors.
    pub gamma: GammaParameterisation,
    /// Seed of the first round's clustering.
    pub seed: u64,
}

/// The online recogniser on the mixture.
///
/// * **First round:** the objects' start features are clustered into `initial_classes`
///   (the Gaussian mixture with a background of [`Criterion::BicWithBackground`] at that
///   count) and the mixture is fitted by EM from there ([`fit_mixture`]).
/// * **Every round**, the first included: the **youngest** class (the last born after the
///   first round, if any) is refitted by EM on all objects so far with the other classes
///   held (EM from where it was, at most 3 steps), and it dies if its weight falls below one object;
///   then one [`birth_test`] runs against the whole mixture. On a birth the youngest class
///   joins the held ones and the new class becomes the youngest.
///
/// Why the older classes are held: refitting them jointly with a newcomer lets EM split a known
/// class whose spread the Beta × Gamma family does not fit exactly and hand half of it to the
/// new class (measured: a "fifth class" of 20–40 class-2 objects and 9–14 of class 5, with a
/// pure class 5 born later as a sixth; docs/design.md); the youngest class is the one estimated from
/// the fewest objects, so it is the one that keeps learning. Births and deaths are logged with
/// the round, with stable ids.
#[derive(Clone, Debug)]
pub struct MixtureRecognizer {
    settings: MixtureSettings,
    /// The held classes, their weights within the whole mixture.
    pub held: Vec<MixtureClass>,
    /// The youngest class, its weight within the whole mixture.
    pub youngest: Option<MixtureClass>,
    /// The id of each held class, then of the youngest.
    pub ids: Vec<usize>,
    /// Every birth and death so far.
    pub events: Vec<ClassEvent>,
    /// The last birth test.
    pub last_test: Option<Birth>,
    /// `ln Σ_held w_c p_ic` of the objects seen so far (weights within the held classes).
    held_density: Vec<f64>,
    next_id: usize,
    round: usize,
}

impl MixtureRecognizer {
    /// A recogniser with no classes yet.
    pub fn new(settings: MixtureSettings) -> Self {
        MixtureRecognizer {
            settings,
            held: Vec::new(),
            youngest: None,
            ids: Vec::new(),
            events: Vec::new(),
            last_test: None,
            held_density: Vec::new(),
            next_id: 0,
            round: 0,
        }
    }

    /// Number of current classes.
    pub fn classes(&self) -> usize {
        self.held.len() + usize::from(self.youngest.is_some())
    }

    /// The held classes with weights normalised among themselves.
    fn held_normalised(&self) -> Vec<MixtureClass> {
        let total: f64 = self.held.iter().map(|c| c.weight).sum();
        self.held
            .iter()
            .map(|c| MixtureClass {
                prior: c.prior,
                weight: c.weight / total,
            })
            .collect()
    }

    /// One round over every object so far (`pop`; objects are only ever added); `start` holds
    /// each object's clustering features and is read at the first round only. Returns the
    /// class count.
    pub fn round(&mut self, pop: &Population, start: &[Vec<f64>]) -> usize {
        self.round += 1;
        let n = pop.len();
        if n == 0 {
            return self.classes();
        }
        let gamma = self.settings.gamma;
        if self.held.is_empty() {
            let k = self.settings.initial_classes.max(1);
            let labels = score_counts(
                start,
                k..=k,
                Criterion::BicWithBackground,
                self.settings.seed,
            )
            .pop()
            .map(|(_, c)| c.assignment)
            .filter(|a| a.len() == n)
            .unwrap_or_else(|| vec![0; n]);
            let k = labels.iter().max().map_or(1, |m| m + 1);
            self.held = fit_mixture(pop, &labels, k, gamma).classes;
            for _ in 0..self.held.len() {
                self.born();
            }
            self.held_density = ln_mixture_density(pop, &self.held, gamma);
        }
        // The held mixture's density at the objects added since the last round.
        if self.held_density.len() < n {
            let from = self.held_density.len();
            let added = ln_mixture_density_from(pop, from, &self.held_normalised(), gamma);
            self.held_density.extend(added);
        }
        // Refit the youngest class with the others held.
        let mut known = self.held_density.clone();
        if let Some(young) = self.youngest.take() {
            match fit_extra(
                pop,
                &self.held_density,
                Start::From(&young),
                gamma,
                TRACKING_ITERATIONS,
            ) {
                Some(Extra {
                    class, ln_density, ..
                }) if class.weight * n as f64 >= 1.0 => {
                    for (k, &l) in known.iter_mut().zip(&ln_density) {
                        *k = ln_mix(*k, l, class.weight);
                    }
                    let scale =
                        (1.0 - class.weight) / self.held.iter().map(|c| c.weight).sum::<f64>();
                    for c in &mut self.held {
                        c.weight *= scale;
                    }
                    self.youngest = Some(class);
                }
                _ => {
                    let id = self.ids.pop().expect("the youngest has an id");
                    self.events.push(ClassEvent::Died {
                        id,
                        round: self.round,
                    });
                    let total: f64 = self.held.iter().map(|c| c.weight).sum();
                    for c in &mut self.held {
                        c.weight /= total;
                    }
                }
            }
        }
        let test = birth_test(pop, &known, gamma);
        if let Some(b) = test.as_ref().filter(|b| b.born) {
            let pi = b.class.weight;
            if let Some(young) = self.youngest.take() {
                self.held.push(young);
            }
            for c in &mut self.held {
                c.weight *= 1.0 - pi;
            }
            // The whole current mixture becomes the held one.
            self.held_density = known;
            self.youngest = Some(b.class.clone());
            self.born();
        }
        self.last_test = test;
        self.classes()
    }

    /// Every object's current class, as an index into [`Self::ids`] (the held classes, then
    /// the youngest): the one of highest `w_c p_ic`.
    pub fn assignment(&self, pop: &Population) -> Vec<usize> {
        let gamma = self.settings.gamma;
        let mut best = vec![(f64::NEG_INFINITY, 0usize); pop.len()];
        for (c, class) in self.held.iter().chain(&self.youngest).enumerate() {
            for (b, l) in best.iter_mut().zip(ln_marginals_from(pop, 0, class, gamma)) {
                let v = class.weight.ln() + l;
                if v > b.0 {
                    *b = (v, c);
                }
            }
        }
        best.into_iter().map(|(_, c)| c).collect()
    }

    fn born(&mut self) {
        self.ids.push(self.next_id);
        self.events.push(ClassEvent::Born {
            id: self.next_id,
            round: self.round,
        });
        self.next_id += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::profile::posterior::{grid_likelihood, SampleDensity};
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, Normal};

    fn prior(a: f64, b: f64, shape: f64, scale: f64) -> ChannelPrior {
        ChannelPrior {
            beta: [a, b],
            gamma: [shape, scale],
            mean: 0.0,
            shrinkage: 1.0,
        }
    }

    /// Grid likelihoods of objects of a class: profiles drawn from `p`, 300 samples each with
    /// noise variance 0.01.
    fn draw(p: &ChannelPrior, count: usize, rng: &mut ChaCha8Rng) -> Vec<GridLikelihood> {
        let noise = Normal::new(0.0, 0.1).unwrap();
        (0..count)
            .map(|_| {
                let profile = p.sample(GammaParameterisation::ShapeScale, rng);
                let pulse = Normal::new(0.0, profile.variance.sqrt()).unwrap();
                let a: Vec<f64> = (0..300)
                    .map(|_| {
                        let x = if rand::Rng::gen::<f64>(rng) < profile.rate {
                            pulse.sample(rng)
                        } else {
                            0.0
                        };
                        x + noise.sample(rng)
                    })
                    .collect();
                grid_likelihood(&a, &vec![0.01; a.len()], SampleDensity::Gaussian).unwrap()
            })
            .collect()
    }

    /// [`draw`] added to `pop`; returns each object's `(logit λ, ln σ²)` posterior mean.
    fn objects(
        p: &ChannelPrior,
        count: usize,
        rng: &mut ChaCha8Rng,
        pop: &mut Population,
    ) -> Vec<Vec<f64>> {
        draw(p, count, rng)
            .iter()
            .map(|g| {
                pop.push(g);
                let m = g.posterior_mean();
                vec![(m.rate / (1.0 - m.rate)).ln(), m.variance.ln()]
            })
            .collect()
    }

    /// The recogniser on a world of two classes (60 objects each), then objects of a third
    /// kind one per round: two classes at the first round (no false birth), the third born
    /// within 20 new objects and no class after it, and the log says so; at the end at least
    /// 80% of the new objects sit in the born class (in this seeded run it is born with the
    /// third new object and holds all 20).
    #[test]
    fn recogniser_keeps_the_known_world_and_births_the_new_kind() {
        let gamma = GammaParameterisation::ShapeScale;
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let mut pop = Population::new();
        let mut start = objects(&prior(2.0, 38.0, 10.0, 0.1), 60, &mut rng, &mut pop);
        start.extend(objects(
            &prior(30.0, 10.0, 10.0, 10.0),
            60,
            &mut rng,
            &mut pop,
        ));
        let mut r = MixtureRecognizer::new(MixtureSettings {
            initial_classes: 2,
            gamma,
            seed: 1,
        });
        assert_eq!(r.round(&pop, &start), 2);
        let mut counts = Vec::new();
        for _ in 0..20 {
            objects(&prior(40.0, 60.0, 10.0, 0.1), 1, &mut rng, &mut pop);
            counts.push(r.round(&pop, &start));
        }
        let born = counts.iter().position(|&k| k == 3).expect("a third class");
        assert!(counts[born..].iter().all(|&k| k == 3), "{counts:?}");
        assert!(r.events.contains(&ClassEvent::Born {
            id: 2,
            round: born + 2
        }));
        let assignment = r.assignment(&pop);
        let in_new = assignment[120..].iter().filter(|&&c| r.ids[c] == 2).count();
        assert!(in_new >= 16, "{in_new} of 20");
    }

    /// Two well-separated classes (rare large pulses; frequent small ones), 60 objects each:
    /// EM from a half-right start recovers both, each object in its own class, with each
    /// class's mean rate within 4 standard errors of the population's (Beta(2, 38): λ̄ 0.05;
    /// Beta(30, 10): 0.75). A third class is not born; with 15 objects of a third kind (λ
    /// about 0.4, σ² about 1) it is.
    #[test]
    fn em_recovers_classes_and_the_birth_test_sees_a_new_one() {
        let gamma = GammaParameterisation::ShapeScale;
        let a = prior(2.0, 38.0, 10.0, 0.1); // σ² ≈ 1 / (10 · 0.1) = 1
        let b = prior(30.0, 10.0, 10.0, 10.0); // σ² ≈ 0.01
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        let mut pop = Population::new();
        objects(&a, 60, &mut rng, &mut pop);
        objects(&b, 60, &mut rng, &mut pop);
        // Start: the first 30 of each right, the rest swapped.
        let labels: Vec<usize> = (0..120)
            .map(|i| usize::from((i >= 60) ^ (i % 60 >= 30)))
            .collect();
        let m = fit_mixture(&pop, &labels, 2, gamma);
        assert_eq!(m.classes.len(), 2);
        let first = m.assignment[0];
        for i in 0..120 {
            assert_eq!(m.assignment[i] == first, i < 60, "object {i}");
        }
        let mean_rate = |p: &ChannelPrior| p.beta[0] / (p.beta[0] + p.beta[1]);
        let (ra, rb) = (
            mean_rate(&m.classes[first].prior),
            mean_rate(&m.classes[1 - first].prior),
        );
        // Standard errors of a mean of 60 Beta draws: sqrt(Var/60).
        let se = |x: f64, s: f64| (x * (1.0 - x) / (s + 1.0) / 60.0).sqrt();
        assert!((ra - 0.05).abs() < 4.0 * se(0.05, 40.0) + 0.01, "{ra}");
        assert!((rb - 0.75).abs() < 4.0 * se(0.75, 40.0) + 0.01, "{rb}");
        let known = ln_mixture_density(&pop, &m.classes, gamma);
        let none = birth_test(&pop, &known, gamma).unwrap();
        assert!(!none.born, "{none:?}");
        objects(&prior(40.0, 60.0, 10.0, 0.1), 15, &mut rng, &mut pop);
        let known = ln_mixture_density(&pop, &m.classes, gamma);
        let some = birth_test(&pop, &known, gamma).unwrap();
        assert!(some.born, "{some:?}");
        let p = &some.class.prior;
        assert!((mean_rate(p) - 0.4).abs() < 0.1, "{p:?}");
    }

    /// Where the data identify the profiles, the marginal-likelihood fit of one class finds the
    /// generating prior's mean rate and mean precision within their sampling error.
    #[test]
    fn marginal_fit_recovers_an_identified_class_prior() {
        let gamma = GammaParameterisation::ShapeScale;
        let truth = prior(8.0, 24.0, 10.0, 0.1); // E λ = 0.25, E τ = 1
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let mut pop = Population::new();
        let n = 200.0;
        objects(&truth, n as usize, &mut rng, &mut pop);
        let p = fit_class_prior_marginal(&pop, gamma).unwrap();
        let rate = p.beta[0] / (p.beta[0] + p.beta[1]);
        let tau = p.gamma[0] * p.gamma[1];
        // Standard errors: the spread of the objects' λ and τ over `n` objects, plus each
        // object's own estimation error (about 75 pulses in 300 samples: λ to ±0.025, σ² to
        // ±sqrt(2/75)), both over sqrt(n).
        let se_rate = ((0.25 * 0.75 / 33.0 + 0.025f64.powi(2)) / n).sqrt();
        let se_tau = ((10.0 * 0.01 + 2.0 / 75.0) / n).sqrt();
        assert!((rate - 0.25).abs() < 4.0 * se_rate, "{p:?}");
        assert!((tau - 1.0).abs() < 4.0 * se_tau, "{p:?}");
        assert!(fit_class_prior_marginal(&Population::new(), gamma).is_none());
    }

    #[test]
    fn sparse_rows_keep_the_sums() {
        let p = prior(4.0, 4.0, 2.0, 0.5);
        let gamma = GammaParameterisation::ShapeScale;
        let grids = draw(&p, 3, &mut ChaCha8Rng::seed_from_u64(3));
        let mut pop = Population::new();
        grids.iter().for_each(|g| pop.push(g));
        assert_eq!(pop.len(), 3);
        let (mut s, mut l) = (vec![0.0; 3], vec![0.0; 3]);
        marginals(&pop, &Cells::new(&p, gamma), &mut s, &mut l);
        let dense = PriorOnGrid::new(&p, gamma);
        for (i, (li, g)) in l.iter().zip(&grids).enumerate() {
            let d = g.ln_marginal(&dense);
            assert!(
                (li - d).abs() < 1e-10 * d.abs().max(1.0),
                "{i}: {li} vs {d}"
            );
        }
    }
}
