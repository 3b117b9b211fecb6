//! Online class recognition, the rest of the paper's Step 4: re-cluster the running profiles
//! after each segment round, with the number of clusters searched in `[C − ΔC, C + ΔC]`; keep
//! class identities from round to round; log births and deaths; refit each class's Ψ_c.
//!
//! **Features.** A profile is clustered on its heading channel, `(logit λ, ln(σ² + 0.01))`: the
//! channel that the reproduction notes (and our Table 3) found informative; the speed channel's
//! profile is dominated by estimation noise. Two criteria choose the number of clusters:
//!
//! * [`Criterion::Bic`] (the default): a Gaussian mixture with full covariances fitted by EM
//!   (k-means++ start) for each candidate count, and the count with the lowest Bayesian
//!   information criterion `−2 ln L + p ln N` (Schwarz 1978). A full-covariance likelihood is
//!   invariant to an affine change of the features (its Jacobian is the same for every count),
//!   so this criterion has **no free scale**.
//! * [`Criterion::Paper`]: the paper's `f = α Σ_w + (1 − α) β n_C` with K-means and
//!   `Σ_w = Σ_c Σ_i ‖Θ_i − μ_c‖² / (n_C N)`, on z-scored features multiplied by `scale`. The
//!   paper does not give the scale and the result depends on it entirely (the notes: only a
//!   factor between about 18.5 and 37 picks 4 clusters at the start); 35 is the notes' value.
//!
//! **Identities.** New clusters are matched to the previous round's classes by the Hungarian
//! method on the squared distance between centres; an unmatched new cluster is a birth (a new
//! id), an unmatched old class a death; both are logged with the round.

use crate::assignment::min_cost_assignment;
use crate::clustering::{dist2, kmeans_fit};
use crate::hyper_fit::fit_class_prior;
use crate::mobility::{ClassPrior, GammaParameterisation, MotionProfile};

/// Clustering features of a profile: heading channel `(logit λ, ln(σ² + 0.01))`.
pub fn features(p: &MotionProfile) -> [f64; 2] {
    let lam = p.heading.rate.clamp(1e-6, 1.0 - 1e-6);
    [(lam / (1.0 - lam)).ln(), (p.heading.variance + 0.01).ln()]
}

/// How the number of clusters is chosen.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Criterion {
    /// Lowest BIC of a full-covariance Gaussian mixture (no free scale).
    Bic,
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
    /// The paper's criterion with its α, β and the notes' scale.
    pub const PAPER: Criterion = Criterion::Paper {
        alpha: 0.2,
        beta: 10.0,
        scale: 35.0,
    };
}

/// A 2-D Gaussian mixture.
#[derive(Clone, Debug)]
struct Gmm {
    weights: Vec<f64>,
    means: Vec<[f64; 2]>,
    covs: Vec<[f64; 3]>, // [xx, xy, yy]
    log_likelihood: f64,
}

fn ln_gauss2(x: &[f64; 2], m: &[f64; 2], c: &[f64; 3]) -> f64 {
    let det = c[0] * c[2] - c[1] * c[1];
    let (dx, dy) = (x[0] - m[0], x[1] - m[1]);
    let q = (c[2] * dx * dx - 2.0 * c[1] * dx * dy + c[0] * dy * dy) / det;
    -0.5 * (q + det.ln()) - std::f64::consts::LN_2 - std::f64::consts::PI.ln()
}

/// EM for a full-covariance 2-D mixture from a k-means start; covariances get `1e-6` of the
/// data variance added (a ridge that keeps them invertible).
fn fit_gmm(points: &[[f64; 2]], k: usize, seed: u64) -> (Gmm, Vec<usize>) {
    let pts: Vec<Vec<f64>> = points.iter().map(|p| p.to_vec()).collect();
    let km = kmeans_fit(&pts, k, 3, seed);
    let n = points.len();
    let k = km.centres.len();
    let mean_all = [
        points.iter().map(|p| p[0]).sum::<f64>() / n as f64,
        points.iter().map(|p| p[1]).sum::<f64>() / n as f64,
    ];
    let var_all = points
        .iter()
        .map(|p| (p[0] - mean_all[0]).powi(2) + (p[1] - mean_all[1]).powi(2))
        .sum::<f64>()
        / (2.0 * n as f64);
    let ridge = 1e-6 * var_all.max(1e-12);
    let mut resp = vec![vec![0.0; k]; n];
    for (i, &a) in km.assignment.iter().enumerate() {
        resp[i][a] = 1.0;
    }
    let mut g = Gmm {
        weights: vec![1.0 / k as f64; k],
        means: vec![[0.0; 2]; k],
        covs: vec![[1.0, 0.0, 1.0]; k],
        log_likelihood: f64::NEG_INFINITY,
    };
    for _ in 0..200 {
        // M-step.
        for c in 0..k {
            let w: f64 = resp.iter().map(|r| r[c]).sum::<f64>().max(1e-12);
            let m = [
                resp.iter()
                    .zip(points)
                    .map(|(r, p)| r[c] * p[0])
                    .sum::<f64>()
                    / w,
                resp.iter()
                    .zip(points)
                    .map(|(r, p)| r[c] * p[1])
                    .sum::<f64>()
                    / w,
            ];
            let mut cov = [ridge, 0.0, ridge];
            for (r, p) in resp.iter().zip(points) {
                let (dx, dy) = (p[0] - m[0], p[1] - m[1]);
                cov[0] += r[c] * dx * dx / w;
                cov[1] += r[c] * dx * dy / w;
                cov[2] += r[c] * dy * dy / w;
            }
            g.weights[c] = w / n as f64;
            g.means[c] = m;
            g.covs[c] = cov;
        }
        // E-step.
        let mut ll = 0.0;
        for (r, p) in resp.iter_mut().zip(points) {
            let l: Vec<f64> = (0..k)
                .map(|c| g.weights[c].ln() + ln_gauss2(p, &g.means[c], &g.covs[c]))
                .collect();
            let mx = l.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let s: f64 = l.iter().map(|v| (v - mx).exp()).sum();
            ll += mx + s.ln();
            for c in 0..k {
                r[c] = (l[c] - mx).exp() / s;
            }
        }
        let done = ll - g.log_likelihood < 1e-8 * (1.0 + ll.abs());
        g.log_likelihood = ll;
        if done {
            break;
        }
    }
    let assignment = resp
        .iter()
        .map(|r| (0..k).max_by(|&a, &b| r[a].total_cmp(&r[b])).unwrap_or(0))
        .collect();
    (g, assignment)
}

/// One clustering of the profiles.
#[derive(Clone, Debug)]
pub struct Clustering {
    /// Cluster of every profile.
    pub assignment: Vec<usize>,
    /// Centre of every cluster (in feature space).
    pub centres: Vec<[f64; 2]>,
}

/// Cluster `points` with the number of clusters chosen by `criterion` in `counts`.
pub fn choose_clusters(
    points: &[[f64; 2]],
    counts: std::ops::RangeInclusive<usize>,
    criterion: Criterion,
    seed: u64,
) -> Clustering {
    let n = points.len();
    let lo = (*counts.start()).max(1);
    let hi = (*counts.end()).min(n.max(1));
    let mut best: Option<(f64, Clustering)> = None;
    for k in lo..=hi.max(lo) {
        let (score, clustering) = match criterion {
            Criterion::Bic => {
                let (g, assignment) = fit_gmm(points, k, seed);
                let params = (6 * g.weights.len() - 1) as f64; // 2 means, 3 covariance, 1 weight each
                let bic = -2.0 * g.log_likelihood + params * (n as f64).ln();
                (
                    bic,
                    Clustering {
                        assignment,
                        centres: g.means,
                    },
                )
            }
            Criterion::Paper { alpha, beta, scale } => {
                let mean = [0, 1].map(|d| points.iter().map(|p| p[d]).sum::<f64>() / n as f64);
                let sd = [0, 1].map(|d| {
                    (points.iter().map(|p| (p[d] - mean[d]).powi(2)).sum::<f64>() / n as f64)
                        .sqrt()
                        .max(1e-12)
                });
                let z: Vec<Vec<f64>> = points
                    .iter()
                    .map(|p| (0..2).map(|d| scale * (p[d] - mean[d]) / sd[d]).collect())
                    .collect();
                let km = kmeans_fit(&z, k, 3, seed);
                let within = km.inertia / (km.centres.len() as f64 * n as f64);
                let f = alpha * within + (1.0 - alpha) * beta * km.centres.len() as f64;
                let centres = km
                    .centres
                    .iter()
                    .map(|c| [0, 1].map(|d| c[d] / scale * sd[d] + mean[d]))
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
        if best.as_ref().is_none_or(|(b, _)| score < *b) {
            best = Some((score, clustering));
        }
    }
    best.expect("at least one candidate count").1
}

/// A class the recognizer currently knows.
#[derive(Clone, Debug)]
pub struct RecognizedClass {
    /// Stable id.
    pub id: usize,
    /// Centre in feature space.
    pub centre: [f64; 2],
    /// Number of member profiles.
    pub members: usize,
    /// Hyper-parameters refitted on the members.
    pub prior: ClassPrior,
}

/// A change of the class set.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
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
#[derive(Clone, Copy, Debug)]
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
}

/// The online class recognizer.
#[derive(Clone, Debug)]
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
        let points: Vec<[f64; 2]> = profiles.iter().map(features).collect();
        let previous = if self.classes.is_empty() {
            self.settings.initial_classes
        } else {
            self.classes.len()
        };
        let range =
            previous.saturating_sub(self.settings.delta).max(1)..=previous + self.settings.delta;
        let seed = self.settings.seed.wrapping_add(self.round as u64);
        let clustering = choose_clusters(&points, range, self.settings.criterion, seed);
        let k = clustering.centres.len();
        // Match new clusters to old classes.
        let mut ids = vec![usize::MAX; k];
        if !self.classes.is_empty() {
            let cost =
                |new: usize, old: usize| dist2(&clustering.centres[new], &self.classes[old].centre);
            if k <= self.classes.len() {
                let m: Vec<Vec<f64>> = (0..k)
                    .map(|c| (0..self.classes.len()).map(|o| cost(c, o)).collect())
                    .collect();
                for (c, o) in min_cost_assignment(&m).into_iter().enumerate() {
                    ids[c] = self.classes[o].id;
                }
            } else {
                let m: Vec<Vec<f64>> = (0..self.classes.len())
                    .map(|o| (0..k).map(|c| cost(c, o)).collect())
                    .collect();
                for (o, c) in min_cost_assignment(&m).into_iter().enumerate() {
                    ids[c] = self.classes[o].id;
                }
            }
        }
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
                centre: clustering.centres[c],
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
    use crate::mobility::table1_classes;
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
