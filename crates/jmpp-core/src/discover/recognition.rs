//! Online class recognition, the rest of the paper's Step 4: re-cluster the running profiles
//! after each segment round, with the number of clusters searched in `[C − ΔC, C + ΔC]`; keep
//! class identities from round to round; log births and deaths; refit each class's Ψ_c.
//!
//! **Features.** A profile is clustered on its heading channel: the channel that the
//! reproduction notes (and our Table 3) found informative; the speed channel's profile is
//! dominated by estimation noise. Three criteria choose the number of clusters:
//!
//! * [`Criterion::BicWithBackground`] (the default of `jmpp reproduce fig11`): a Gaussian
//!   mixture with full covariances plus a uniform background component over the data's
//!   bounding box, fitted by EM (k-means++ start) for each candidate count, and the count with
//!   the lowest Bayesian information criterion `−2 ln L + p ln N` (Schwarz 1978), on
//!   `(logit λ, ln σ²)` ([`natural_features`]). A full-covariance likelihood is invariant to an
//!   affine change of the features (its Jacobian is the same for every count), and the
//!   background's density is one over the box's volume, so this criterion has **no free
//!   scale**. The background keeps a few scattered objects from each getting a class. Meant for
//!   profiles without boundary piles, such as [`crate::profile::posterior`]'s posterior means.
//! * [`Criterion::Bic`]: the same without the background, on `(logit λ, ln(σ² + 0.01))`
//!   ([`shifted_features`]); what `jmpp profile --discover` uses on its own features.
//! * [`Criterion::Paper`]: the paper's `f = α Σ_w + (1 − α) β n_C` with K-means and
//!   `Σ_w = Σ_c Σ_i ‖Θ_i − μ_c‖² / (n_C N)`, on z-scored [`shifted_features`] multiplied by `scale`.
//!   The paper does not give the scale and the result depends on it entirely (the notes: only
//!   a factor between about 18.5 and 37 picks 4 clusters at the start); 35 is the notes' value.
//!
//! **Identities.** New clusters are matched to the previous round's classes by the Hungarian
//! method on the squared distance between centres; an unmatched new cluster is a birth (a new
//! id), an unmatched old class a death; both are logged with the round.

use crate::discover::hyper_fit::fit_class_prior;
use crate::model::mobility::{ClassPrior, GammaParameterisation, MotionProfile};
use crate::numeric::assignment::min_cost_assignment;
use crate::numeric::kmeans::{dist2, kmeans_fit};

/// Clustering features of a profile for [`Criterion::BicWithBackground`]: heading channel
/// `(logit λ, ln σ²)`.
pub fn natural_features(p: &MotionProfile) -> [f64; 2] {
    let lam = p.heading.rate.clamp(1e-6, 1.0 - 1e-6);
    [
        (lam / (1.0 - lam)).ln(),
        p.heading.variance.max(1e-300).ln(),
    ]
}

/// Clustering features of a profile: heading channel `(logit λ, ln(σ² + 0.01))`.
pub fn shifted_features(p: &MotionProfile) -> [f64; 2] {
    let lam = p.heading.rate.clamp(1e-6, 1.0 - 1e-6);
    [(lam / (1.0 - lam)).ln(), (p.heading.variance + 0.01).ln()]
}

/// How the number of clusters is chosen.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Criterion {
    /// Lowest BIC of a full-covariance Gaussian mixture (no free scale).
    Bic,
    /// Lowest BIC of a full-covariance Gaussian mixture plus a uniform background component
    /// over the data's bounding box (the "noise component" of Banfield & Raftery 1993 and
    /// mclust, Fraley & Raftery 2002), so that scattered objects are not each given a class;
    /// on `(logit λ, ln σ²)` of the heading profile. No free scale: the background's density is
    /// one over the box's volume.
    BicWithBackground,
    /// The paper's penalised within-cluster variance.
    Paper {
        /// α (paper: 0.2).
        alpha: f64,
        /// β (paper: 10).
        beta: f64,
        /// Factor applied to the z-scored features (not in the paper; 35 per the notes).
        scale: f64,
    },
}

impl Criterion {
    /// The features this criterion clusters a profile on: [`natural_features`] for
    /// [`Criterion::BicWithBackground`], [`shifted_features`] for the others.
    pub fn features_of(&self, p: &MotionProfile) -> [f64; 2] {
        match self {
            Criterion::BicWithBackground => natural_features(p),
            _ => shifted_features(p),
        }
    }

    /// The paper's criterion with its α, β and the notes' scale.
    pub const PAPER: Criterion = Criterion::Paper {
        alpha: 0.2,
        beta: 10.0,
        scale: 35.0,
    };
}

/// A Gaussian mixture with full covariances in `d` dimensions.
#[derive(Clone, Debug)]
pub struct GaussianMixture {
    /// Weight of every component.
    pub weights: Vec<f64>,
    /// Mean of every component.
    pub means: Vec<Vec<f64>>,
    /// Covariance of every component (row-major `d × d`, with the fit's ridge).
    pub covariances: Vec<Vec<f64>>,
    /// Log-likelihood of the points it was fitted to.
    pub log_likelihood: f64,
}

/// One component's density, ready for evaluation: `ln w − ½ ln det Σ − (d/2) ln 2π` and the
/// lower Cholesky factor of `Σ` (row-major `d × d`).
struct Component {
    ln_norm: f64,
    chol: Vec<f64>,
}

/// The Cholesky factor of the row-major `d × d` matrix `a` in place (lower triangle); `false`
/// when `a` is not positive definite.
fn cholesky_in_place(a: &mut [f64], d: usize) -> bool {
    for j in 0..d {
        let mut diag = a[j * d + j];
        for k in 0..j {
            diag -= a[j * d + k] * a[j * d + k];
        }
        if diag <= 0.0 || !diag.is_finite() {
            return false;
        }
        let l = diag.sqrt();
        a[j * d + j] = l;
        for i in j + 1..d {
            let mut v = a[i * d + j];
            for k in 0..j {
                v -= a[i * d + k] * a[j * d + k];
            }
            a[i * d + j] = v / l;
        }
        for k in j + 1..d {
            a[j * d + k] = 0.0;
        }
    }
    true
}

impl Component {
    /// `ln w + ln N(x; m, Σ)`, with `y` scratch of length `d`.
    #[inline]
    fn ln_density(&self, x: &[f64], m: &[f64], y: &mut [f64]) -> f64 {
        let d = x.len();
        let mut q = 0.0;
        for i in 0..d {
            let row = &self.chol[i * d..i * d + i];
            let v = x[i] - m[i] - row.iter().zip(&y[..i]).map(|(l, y)| l * y).sum::<f64>();
            y[i] = v / self.chol[i * d + i];
            q += y[i] * y[i];
        }
        self.ln_norm - 0.5 * q
    }
}

/// EM for a full-covariance mixture of `k` components from a k-means start, with a uniform
/// background component over the bounding box when `background` (its weight estimated, its
/// members still assigned to their likeliest Gaussian); covariances get
/// `1e-6` of the data's mean variance added (a ridge that keeps them invertible). Converged
/// when the log-likelihood gains less than `1e-5 (1 + |ln L|)` (BIC differences between counts are
/// orders of magnitude larger), or after 200 iterations.
/// Allocation-free per iteration.
fn fit_gmm(
    points: &[Vec<f64>],
    k: usize,
    background: bool,
    seed: u64,
) -> (GaussianMixture, Vec<usize>) {
    let km = kmeans_fit(points, k, 3, seed);
    let n = points.len();
    let d = points.first().map_or(0, Vec::len);
    let k = km.centres.len();
    let mean_all: Vec<f64> = (0..d)
        .map(|j| points.iter().map(|p| p[j]).sum::<f64>() / n as f64)
        .collect();
    let var_all = points
        .iter()
        .map(|p| (0..d).map(|j| (p[j] - mean_all[j]).powi(2)).sum::<f64>())
        .sum::<f64>()
        / (d.max(1) * n) as f64;
    let ridge = 1e-6 * var_all.max(1e-12);
    let ln_2pi = (2.0 * std::f64::consts::PI).ln();
    let mut resp = vec![0.0; n * k];
    for (i, &a) in km.assignment.iter().enumerate() {
        resp[i * k + a] = 1.0;
    }
    let mut g = GaussianMixture {
        weights: vec![1.0 / k as f64; k],
        means: vec![vec![0.0; d]; k],
        covariances: vec![vec![0.0; d * d]; k],
        log_likelihood: f64::NEG_INFINITY,
    };
    let mut comps: Vec<Component> = (0..k)
        .map(|_| Component {
            ln_norm: 0.0,
            chol: vec![0.0; d * d],
        })
        .collect();
    let (mut l, mut y, mut centred) = (vec![0.0; k], vec![0.0; d], vec![0.0; d]);
    // The background: weight w₀ (EM-estimated), density 1 / (volume of the bounding box).
    let ln_volume: f64 = (0..d)
        .map(|j| {
            let (lo, hi) = points
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                    (a.min(p[j]), b.max(p[j]))
                });
            (hi - lo).max(1e-12).ln()
        })
        .sum();
    // Start with 5% of every point's mass on the background (so its first M-step weight is
    // 0.05, not zero, from which EM could not grow it).
    let w_start = if background { 0.05 } else { 0.0 };
    let mut w0 = w_start;
    let mut resp0 = vec![w_start; n];
    resp.iter_mut().for_each(|r| *r *= 1.0 - w_start);
    let per = 1 + d + d * d;
    let mut stats = vec![0.0; k * per];
    for _ in 0..200 {
        // M-step: one pass for every component's weight, first and second moments, about
        // the data's mean (which keeps `E xxᵀ − m mᵀ` free of cancellation).
        stats.iter_mut().for_each(|v| *v = 0.0);
        for (i, p) in points.iter().enumerate() {
            for (j, x) in centred.iter_mut().enumerate() {
                *x = p[j] - mean_all[j];
            }
            for c in 0..k {
                let r = resp[i * k + c];
                if r == 0.0 {
                    continue;
                }
                let st = &mut stats[c * per..(c + 1) * per];
                st[0] += r;
                for a in 0..d {
                    let ra = r * centred[a];
                    st[1 + a] += ra;
                    for b2 in 0..=a {
                        st[1 + d + a * d + b2] += ra * centred[b2];
                    }
                }
            }
        }
        for c in 0..k {
            let st = &stats[c * per..(c + 1) * per];
            let w = st[0].max(1e-12);
            let m = &mut g.means[c];
            let cov = &mut comps[c].chol;
            for a in 0..d {
                let ma = st[1 + a] / w;
                for b2 in 0..=a {
                    let mb = st[1 + b2] / w;
                    cov[a * d + b2] = st[1 + d + a * d + b2] / w - ma * mb;
                    cov[b2 * d + a] = cov[a * d + b2];
                }
                cov[a * d + a] += ridge;
            }
            for (a, v) in m.iter_mut().enumerate() {
                *v = st[1 + a] / w + mean_all[a];
            }
            g.weights[c] = w / n as f64;
            g.covariances[c].copy_from_slice(cov);
            let ok = cholesky_in_place(cov, d);
            let ln_det: f64 = if ok {
                2.0 * (0..d).map(|j| cov[j * d + j].ln()).sum::<f64>()
            } else {
                f64::INFINITY
            };
            comps[c].ln_norm = g.weights[c].ln() - 0.5 * ln_det - 0.5 * d as f64 * ln_2pi;
        }
        if background {
            w0 = (resp0.iter().sum::<f64>() / n as f64).max(1e-9);
        }
        // E-step. The log-likelihood is `Σ (mxᵢ + ln sᵢ)` with each `sᵢ` in `[1, k + 1]`, so
        // the `sᵢ` of 64 points are multiplied before one logarithm: at most `(k + 1)⁶⁴`,
        // finite for any `k` below 60,000.
        let l0 = if background {
            w0.ln() - ln_volume
        } else {
            f64::NEG_INFINITY
        };
        let (mut ll, mut block, mut in_block) = (0.0, 1.0, 0);
        for (i, p) in points.iter().enumerate() {
            for (c, lc) in l.iter_mut().enumerate() {
                *lc = if comps[c].ln_norm.is_finite() {
                    comps[c].ln_density(p, &g.means[c], &mut y)
                } else {
                    f64::NEG_INFINITY
                };
            }
            let mx = l.iter().copied().fold(l0, f64::max);
            // Weights below e^-50 of the largest are zero (and skip exp's underflow path).
            let mut s = 0.0;
            for lc in l.iter_mut() {
                let d = *lc - mx;
                *lc = if d > -50.0 { d.exp() } else { 0.0 };
                s += *lc;
            }
            let e0 = if l0 - mx > -50.0 {
                (l0 - mx).exp()
            } else {
                0.0
            };
            s += e0;
            ll += mx;
            block *= s;
            in_block += 1;
            if in_block == 64 {
                ll += block.ln();
                (block, in_block) = (1.0, 0);
            }
            resp0[i] = e0 / s;
            for c in 0..k {
                resp[i * k + c] = l[c] / s;
            }
        }
        ll += block.ln();
        let done = ll - g.log_likelihood < 1e-5 * (1.0 + ll.abs());
        g.log_likelihood = ll;
        if done {
            break;
        }
    }
    let assignment = (0..n)
        .map(|i| {
            (0..k)
                .max_by(|&a, &b| resp[i * k + a].total_cmp(&resp[i * k + b]))
                .unwrap_or(0)
        })
        .collect();
    (g, assignment)
}

/// The most full-covariance components `points` carry: `n / (d + 1)`, at least one.
fn most_components(points: &[Vec<f64>]) -> usize {
    let d = points.first().map_or(0, Vec::len);
    (points.len() / (d + 1)).max(1)
}

/// The BIC of a full-covariance mixture fitted to `n` points: `d` means, `d(d+1)/2`
/// covariances and a weight per component, less one weight, plus the background's weight.
fn mixture_bic(g: &GaussianMixture, n: usize, background: bool) -> f64 {
    let d = g.means.first().map_or(0, Vec::len);
    let per = d + d * (d + 1) / 2 + 1;
    let params = (per * g.weights.len() - 1 + usize::from(background)) as f64;
    -2.0 * g.log_likelihood + params * (n as f64).ln()
}

/// The full-covariance Gaussian mixture of lowest BIC over the component counts `counts`
/// (at most `n / (d + 1)`, as [`score_counts`] tries them), and every point's likeliest
/// component.
pub fn lowest_bic_mixture(
    points: &[Vec<f64>],
    counts: std::ops::RangeInclusive<usize>,
    seed: u64,
) -> (GaussianMixture, Vec<usize>) {
    let n = points.len();
    let lo = (*counts.start()).max(1);
    let hi = (*counts.end()).min(most_components(points));
    (lo.min(hi)..=hi)
        .map(|k| fit_gmm(points, k, false, seed))
        .map(|(g, a)| (mixture_bic(&g, n, false), g, a))
        .reduce(|best, next| if next.0 < best.0 { next } else { best })
        .map(|(_, g, a)| (g, a))
        .expect("at least one component count")
}

/// One clustering of the profiles.
#[derive(Clone, Debug)]
pub struct Clustering {
    /// Cluster of every profile.
    pub assignment: Vec<usize>,
    /// Centre of every cluster (in feature space).
    pub centres: Vec<Vec<f64>>,
}

/// Cluster `points` (all of one dimension `d`) with the number of clusters chosen by
/// `criterion` in `counts`: the count with the lowest score ([`score_counts`]).
pub fn choose_clusters(
    points: &[Vec<f64>],
    counts: std::ops::RangeInclusive<usize>,
    criterion: Criterion,
    seed: u64,
) -> Clustering {
    choose_with_evidence(score_counts(points, counts, criterion, seed), None, 0.0)
}

/// From scored candidates, the lowest score, unless the candidate with `preferred` clusters
/// scores within `evidence` of it, in which case that one: a change of count away from
/// `preferred` must be supported by at least `evidence`. For a BIC, `ΔBIC ≈ 2 ln B` (the Bayes
/// factor), and Kass & Raftery (1995) call 2 to 6 "positive", 6 to 10 "strong" and above 10
/// "very strong" evidence; 0 is the plain lowest BIC.
pub fn choose_with_evidence(
    mut candidates: Vec<(f64, Clustering)>,
    preferred: Option<usize>,
    evidence: f64,
) -> Clustering {
    // The first of the lowest scores (a NaN score ranks above every number).
    let lowest = (0..candidates.len())
        .min_by(|&a, &b| candidates[a].0.total_cmp(&candidates[b].0))
        .expect("at least one candidate count");
    let best = candidates[lowest].0;
    let index = preferred
        .and_then(|k| {
            candidates
                .iter()
                .position(|(s, c)| c.centres.len() == k && *s <= best + evidence)
        })
        .unwrap_or(lowest);
    candidates.swap_remove(index).1
}

/// Every candidate count of `counts` with its score under `criterion` (lower is better) and
/// its clustering, in order of count. The BIC counts `d` means, `d(d+1)/2` covariances and a
/// weight per component, less one weight, and tries at most `n / (d + 1)` components (at
/// least one).
pub fn score_counts(
    points: &[Vec<f64>],
    counts: std::ops::RangeInclusive<usize>,
    criterion: Criterion,
    seed: u64,
) -> Vec<(f64, Clustering)> {
    let n = points.len();
    let d = points.first().map_or(0, Vec::len);
    let lo = (*counts.start()).max(1);
    // A full covariance needs d + 1 points: more components than n / (d + 1) would sit on
    // single points, where the likelihood is unbounded and BIC would always take them.
    let hi = match criterion {
        Criterion::Bic | Criterion::BicWithBackground => {
            (*counts.end()).min(most_components(points))
        }
        Criterion::Paper { .. } => (*counts.end()).min(n.max(1)),
    };
    let mut out = Vec::with_capacity(hi + 1 - lo.min(hi));
    for k in lo.min(hi)..=hi {
        let (score, clustering) = match criterion {
            Criterion::Bic | Criterion::BicWithBackground => {
                let background = criterion == Criterion::BicWithBackground;
                let (g, assignment) = fit_gmm(points, k, background, seed);
                (
                    mixture_bic(&g, n, background),
                    Clustering {
                        assignment,
                        centres: g.means,
                    },
                )
            }
            Criterion::Paper { alpha, beta, scale } => {
                let mean: Vec<f64> = (0..d)
                    .map(|j| points.iter().map(|p| p[j]).sum::<f64>() / n as f64)
                    .collect();
                let sd: Vec<f64> = (0..d)
                    .map(|j| {
                        (points.iter().map(|p| (p[j] - mean[j]).powi(2)).sum::<f64>() / n as f64)
                            .sqrt()
                            .max(1e-12)
                    })
                    .collect();
                let z: Vec<Vec<f64>> = points
                    .iter()
                    .map(|p| (0..d).map(|j| scale * (p[j] - mean[j]) / sd[j]).collect())
                    .collect();
                let km = kmeans_fit(&z, k, 3, seed);
                let within = km.inertia / (km.centres.len() as f64 * n as f64);
                let f = alpha * within + (1.0 - alpha) * beta * km.centres.len() as f64;
                let centres = km
                    .centres
                    .iter()
                    .map(|c| (0..d).map(|j| c[j] / scale * sd[j] + mean[j]).collect())
                    .collect();
                (
                    f,
                    Clustering {
                        assignment: km.assignment,
                        centres,
                    },
                )
            }
        };
        out.push((score, clustering));
    }
    out
}

/// Stable identities across clusterings: match `new` cluster centres to `old` class centres by
/// the Hungarian method on squared distance, so that the total distance is least. Returns, per
/// new cluster, the index of its old class, or `None` when there are more new clusters than
/// old classes and this one is left over (a birth). Old classes matched by none have died.
pub fn match_identities(new: &[Vec<f64>], old: &[Vec<f64>]) -> Vec<Option<usize>> {
    let mut out = vec![None; new.len()];
    if old.is_empty() {
        return out;
    }
    if new.len() <= old.len() {
        let m: Vec<Vec<f64>> = new
            .iter()
            .map(|c| old.iter().map(|o| dist2(c, o)).collect())
            .collect();
        for (c, o) in min_cost_assignment(&m).into_iter().enumerate() {
            out[c] = Some(o);
        }
    } else {
        let m: Vec<Vec<f64>> = old
            .iter()
            .map(|o| new.iter().map(|c| dist2(c, o)).collect())
            .collect();
        for (o, c) in min_cost_assignment(&m).into_iter().enumerate() {
            out[c] = Some(o);
        }
    }
    out
}

/// A class the recognizer currently knows.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RecognizedClass {
    /// Stable id.
    pub id: usize,
    /// Centre in feature space.
    pub centre: Vec<f64>,
    /// Number of member profiles.
    pub members: usize,
    /// Hyper-parameters refitted on the members.
    pub prior: ClassPrior,
}

/// A change of the class set.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum ClassEvent {
    /// A class appeared at this round.
    Born {
        /// Its id.
        id: usize,
        /// The round.
        round: usize,
    },
    /// A class disappeared at this round.
    Died {
        /// Its id.
        id: usize,
        /// The round.
        round: usize,
    },
}

/// Settings of the recognizer.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RecognitionSettings {
    /// The criterion for the number of clusters.
    pub criterion: Criterion,
    /// Number of clusters tried around the previous count (ΔC; paper: 3).
    pub delta: usize,
    /// The count assumed before the first round (C(1); paper: 4).
    pub initial_classes: usize,
    /// Reading of the Gamma priors of refitted classes.
    pub gamma: GammaParameterisation,
    /// Seed of the clusterings.
    pub seed: u64,
    /// Evidence a change of the class count needs ([`choose_with_evidence`]; for the BIC
    /// criteria, in units of `2 ln B`): the count stays at the previous round's (at the first
    /// round, at `initial_classes`) unless another count's score is lower by more than this.
    /// 0: the lowest score every round.
    pub evidence: f64,
}

/// The online class recognizer.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Recognizer {
    settings: RecognitionSettings,
    /// The current classes.
    pub classes: Vec<RecognizedClass>,
    /// Every birth and death so far.
    pub events: Vec<ClassEvent>,
    next_id: usize,
    round: usize,
}

impl Recognizer {
    /// A recognizer with no classes yet.
    pub fn new(settings: RecognitionSettings) -> Self {
        Recognizer {
            settings,
            classes: Vec::new(),
            events: Vec::new(),
            next_id: 0,
            round: 0,
        }
    }

    /// Re-cluster `profiles` (one per object) and update the classes; returns the class id of
    /// every profile.
    pub fn recluster(&mut self, profiles: &[MotionProfile]) -> Vec<usize> {
        self.round += 1;
        if profiles.is_empty() {
            return Vec::new();
        }
        let points: Vec<Vec<f64>> = profiles
            .iter()
            .map(|p| self.settings.criterion.features_of(p).to_vec())
            .collect();
        let previous = if self.classes.is_empty() {
            self.settings.initial_classes
        } else {
            self.classes.len()
        };
        let range =
            previous.saturating_sub(self.settings.delta).max(1)..=previous + self.settings.delta;
        let seed = self.settings.seed.wrapping_add(self.round as u64);
        let clustering = choose_with_evidence(
            score_counts(&points, range, self.settings.criterion, seed),
            Some(previous),
            self.settings.evidence,
        );
        let k = clustering.centres.len();
        // Match new clusters to old classes.
        let old: Vec<Vec<f64>> = self.classes.iter().map(|c| c.centre.clone()).collect();
        let mut ids: Vec<usize> = match_identities(&clustering.centres, &old)
            .into_iter()
            .map(|m| m.map_or(usize::MAX, |o| self.classes[o].id))
            .collect();
        let round = self.round;
        for id in ids.iter_mut().filter(|id| **id == usize::MAX) {
            *id = self.next_id;
            self.next_id += 1;
            self.events.push(ClassEvent::Born { id: *id, round });
        }
        for old in &self.classes {
            if !ids.contains(&old.id) {
                self.events.push(ClassEvent::Died { id: old.id, round });
            }
        }
        let mut classes = Vec::with_capacity(k);
        for (c, &id) in ids.iter().enumerate() {
            let members: Vec<MotionProfile> = profiles
                .iter()
                .zip(&clustering.assignment)
                .filter(|(_, &a)| a == c)
                .map(|(p, _)| *p)
                .collect();
            if members.is_empty() {
                continue;
            }
            classes.push(RecognizedClass {
                id,
                centre: clustering.centres[c].clone(),
                members: members.len(),
                prior: fit_class_prior(&members, self.settings.gamma),
            });
        }
        self.classes = classes;
        clustering.assignment.iter().map(|&c| ids[c]).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::mobility::table1_classes;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn profiles(counts: &[usize], seed: u64) -> (Vec<MotionProfile>, Vec<usize>) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let classes = table1_classes();
        let mut out = Vec::new();
        let mut labels = Vec::new();
        for (c, &n) in counts.iter().enumerate() {
            for _ in 0..n {
                out.push(classes[c].sample(GammaParameterisation::ShapeScale, &mut rng));
                labels.push(c);
            }
        }
        (out, labels)
    }

    /// The evidence rule: the preferred count is kept while its score is within the margin of
    /// the best, and given up once it is not; with no preference, or a margin of 0, the lowest
    /// score wins.
    #[test]
    fn a_change_of_count_needs_the_stated_evidence() {
        let candidate = |k: usize, score: f64| {
            (
                score,
                Clustering {
                    assignment: vec![0; k],
                    centres: vec![vec![0.0]; k],
                },
            )
        };
        let scores = || {
            vec![
                candidate(3, 105.0),
                candidate(4, 100.0),
                candidate(5, 108.0),
            ]
        };
        let count = |c: Clustering| c.centres.len();
        assert_eq!(count(choose_with_evidence(scores(), None, 6.0)), 4);
        assert_eq!(count(choose_with_evidence(scores(), Some(3), 0.0)), 4);
        assert_eq!(count(choose_with_evidence(scores(), Some(3), 6.0)), 3);
        assert_eq!(count(choose_with_evidence(scores(), Some(5), 6.0)), 4);
        assert_eq!(count(choose_with_evidence(scores(), Some(5), 8.0)), 5);
        // A preferred count that is not among the candidates: the lowest score.
        assert_eq!(count(choose_with_evidence(scores(), Some(9), 100.0)), 4);
        // A NaN score is never the lowest (the old first-lowest rule did not panic on it).
        let with_nan = vec![
            candidate(2, f64::NAN),
            candidate(3, 105.0),
            candidate(4, 100.0),
        ];
        assert_eq!(count(choose_with_evidence(with_nan, Some(2), 6.0)), 4);
    }

    /// Table 1's three classes plus ten objects scattered over the same box: with the
    /// background component the scattered ones get no class of their own (plain BIC gives five
    /// of them a fourth class).
    #[test]
    fn background_component_absorbs_scattered_objects() {
        let (mut p, _) = profiles(&[100, 100, 100], 1);
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for _ in 0..10 {
            let mut q = p[0];
            let logit: f64 = rand::Rng::gen_range(&mut rng, -6.0..6.0);
            q.heading.rate = 1.0 / (1.0 + (-logit).exp());
            q.heading.variance = rand::Rng::gen_range(&mut rng, -8.0f64..2.0).exp();
            p.push(q);
        }
        let mut r = Recognizer::new(RecognitionSettings {
            criterion: Criterion::BicWithBackground,
            delta: 3,
            initial_classes: 4,
            gamma: GammaParameterisation::ShapeScale,
            seed: 7,
            evidence: 0.0,
        });
        r.recluster(&p);
        assert_eq!(
            r.classes.len(),
            3,
            "{:?}",
            r.classes.iter().map(|c| c.members).collect::<Vec<_>>()
        );
    }

    /// Clusters are matched to the nearest old classes whatever their order; a left-over
    /// cluster is a birth.
    /// Three points in two dimensions cannot carry more than one full-covariance component:
    /// without the cap each would get a component of its own (a degenerate, unbounded
    /// likelihood that BIC always prefers).
    #[test]
    fn a_handful_of_points_gets_no_more_components_than_it_can_carry() {
        let points = vec![vec![0.0, 0.0], vec![0.1, -0.05], vec![-0.02, 0.08]];
        for criterion in [Criterion::Bic, Criterion::BicWithBackground] {
            let c = choose_clusters(&points, 1..=8, criterion, 1);
            assert_eq!(c.centres.len(), 1, "{criterion:?}");
        }
        let six: Vec<Vec<f64>> = (0..6)
            .map(|i| vec![i as f64 * 10.0, 0.3 * i as f64])
            .collect();
        // Asked for 5 to 8, six points get the 2 components they can carry.
        assert_eq!(
            choose_clusters(&six, 5..=8, Criterion::Bic, 1)
                .centres
                .len(),
            2
        );
    }

    #[test]
    fn identities_follow_the_centres() {
        let old = vec![vec![0.0, 0.0], vec![10.0, 0.0]];
        let new = vec![vec![9.5, 0.2], vec![30.0, 30.0], vec![0.3, -0.1]];
        assert_eq!(match_identities(&new, &old), vec![Some(1), None, Some(0)]);
        assert_eq!(match_identities(&new[..1], &old), vec![Some(1)]);
        assert_eq!(match_identities(&new, &[]), vec![None; 3]);
    }

    /// On true Table 1 profiles the BIC criterion finds 3 classes whatever C(1), and ids stay
    /// stable when the same objects are re-clustered.
    #[test]
    fn bic_finds_the_three_table1_classes_and_keeps_ids() {
        let (p, labels) = profiles(&[100, 100, 100], 1);
        let mut r = Recognizer::new(RecognitionSettings {
            criterion: Criterion::Bic,
            delta: 3,
            initial_classes: 4,
            gamma: GammaParameterisation::ShapeScale,
            seed: 7,
            evidence: 0.0,
        });
        let first = r.recluster(&p);
        assert_eq!(r.classes.len(), 3);
        // Purity: the share of each true class in its most common cluster.
        let mut purity = 0;
        for c in 0..3 {
            let mut counts = std::collections::HashMap::new();
            for (l, id) in labels.iter().zip(&first) {
                if *l == c {
                    *counts.entry(*id).or_insert(0) += 1;
                }
            }
            purity += counts.values().max().copied().unwrap_or(0);
        }
        // True profiles of Table 1 overlap little (the notes: CSR 1.00 with true Θ).
        assert!(purity >= 290, "purity {purity} of 300");
        let second = r.recluster(&p);
        assert_eq!(first, second);
        assert_eq!(r.events.len(), 3, "three births, no deaths: {:?}", r.events);
    }
}
