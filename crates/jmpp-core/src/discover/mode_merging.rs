//! Classes as modes, not as Gaussian components: the components of a fitted mixture whose
//! pairwise mixtures have no deep density dip between them are one class.
//!
//! A BIC-chosen Gaussian mixture models the *density* of the features; a kind of mover whose
//! features are not Gaussian (airliners' cruise speeds spread from slow departures to fast
//! cruise) takes several components. Following Hennig (2010, "Methods for merging Gaussian
//! mixture components", *Adv. Data Anal. Classif.* 4:3–34, the ridgeline ratio method, after
//! Ray & Lindsay 2005), two components `i, j` are joined when the density of their
//! two-component mixture along the ridgeline
//! `x*(α) = (αΣᵢ⁻¹ + (1−α)Σⱼ⁻¹)⁻¹ (αΣᵢ⁻¹μᵢ + (1−α)Σⱼ⁻¹μⱼ)`, `α ∈ [0, 1]` (which holds every
//! mode and saddle of the pair), never falls below [`RIDGELINE_CUTOFF`] of the lower of its
//! outermost maxima; a unimodal pair has ratio 1. Classes are the connected components of the
//! graph of joined pairs (as `fpc::ridgeline.diagnosis` merges them), which departs from
//! Hennig's hierarchical re-evaluation of merged clusters: one pass, no refit.

use crate::discover::recognition::{lowest_bic_mixture, Clustering, GaussianMixture};
use nalgebra::{DMatrix, DVector};

/// Least ridgeline ratio for two components to be one class: their density may dip to a
/// fifth of its lower peak. On the development set any cutoff from 0.111 to 0.864 gives the
/// same classes (docs/design.md).
pub const RIDGELINE_CUTOFF: f64 = 0.2;

/// Points on the ridgeline at which the pair's density is evaluated (`α` in steps of 0.001,
/// `fpc`'s default).
const RIDGELINE_POINTS: usize = 1001;

/// The ridgeline ratio of components `i` and `j` of `mixture`: the least density of their
/// two-component mixture (weights renormalised) along the ridgeline between the first and the
/// last local maximum, over the lower of those two maxima; 1 when the pair is unimodal along
/// it.
pub fn ridgeline_ratio(mixture: &GaussianMixture, i: usize, j: usize) -> f64 {
    let d = mixture.means[i].len();
    let matrix = |c: &[f64]| DMatrix::from_row_slice(d, d, c);
    let (Some(inv_i), Some(inv_j)) = (
        matrix(&mixture.covariances[i]).try_inverse(),
        matrix(&mixture.covariances[j]).try_inverse(),
    ) else {
        return 0.0;
    };
    let (mu_i, mu_j) = (
        DVector::from_column_slice(&mixture.means[i]),
        DVector::from_column_slice(&mixture.means[j]),
    );
    let (h_i, h_j) = (&inv_i * &mu_i, &inv_j * &mu_j);
    let w = mixture.weights[i] / (mixture.weights[i] + mixture.weights[j]);
    // Each component's weight times its normalising constant, once.
    let norm = |inv: &DMatrix<f64>, weight: f64| {
        weight * inv.determinant().max(0.0).sqrt()
            / (2.0 * std::f64::consts::PI).powf(d as f64 / 2.0)
    };
    let (c_i, c_j) = (norm(&inv_i, w), norm(&inv_j, 1.0 - w));
    let density: Vec<f64> = (0..RIDGELINE_POINTS)
        .map(|s| {
            let alpha = s as f64 / (RIDGELINE_POINTS - 1) as f64;
            let a = &inv_i * alpha + &inv_j * (1.0 - alpha);
            let x = a
                .try_inverse()
                .expect("a convex combination of positive definite inverses")
                * (&h_i * alpha + &h_j * (1.0 - alpha));
            let (e_i, e_j) = (&x - &mu_i, &x - &mu_j);
            c_i * (-0.5 * e_i.dot(&(&inv_i * &e_i))).exp()
                + c_j * (-0.5 * e_j.dot(&(&inv_j * &e_j))).exp()
        })
        .collect();
    let n = density.len();
    let mut first = 0;
    while first + 1 < n && density[first + 1] >= density[first] {
        first += 1;
    }
    let mut last = n - 1;
    while last > 0 && density[last - 1] >= density[last] {
        last -= 1;
    }
    if first >= last {
        return 1.0;
    }
    let dip = density[first..=last]
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    let peak = density[first].min(density[last]);
    if peak > 0.0 {
        dip / peak
    } else {
        0.0
    }
}

/// The [`ridgeline_ratio`] of every pair `(i, j)`, `i < j`, of `mixture`'s components.
pub fn pair_ratios(mixture: &GaussianMixture) -> Vec<(usize, usize, f64)> {
    let k = mixture.weights.len();
    (0..k)
        .flat_map(|i| (i + 1..k).map(move |j| (i, j)))
        .map(|(i, j)| (i, j, ridgeline_ratio(mixture, i, j)))
        .collect()
}

/// The class of every component of `mixture`: connected components of the graph in which two
/// components are joined when their [`ridgeline_ratio`] is at least `cutoff`, numbered in
/// order of their first component.
pub fn merge_modes(mixture: &GaussianMixture, cutoff: f64) -> Vec<usize> {
    join_pairs(mixture.weights.len(), &pair_ratios(mixture), cutoff)
}

/// [`merge_modes`] from the pairs' ratios ([`pair_ratios`]) of `k` components.
fn join_pairs(k: usize, ratios: &[(usize, usize, f64)], cutoff: f64) -> Vec<usize> {
    let mut parent: Vec<usize> = (0..k).collect();
    fn root(parent: &mut [usize], mut a: usize) -> usize {
        while parent[a] != a {
            parent[a] = parent[parent[a]];
            a = parent[a];
        }
        a
    }
    for &(i, j, _) in ratios.iter().filter(|r| r.2 >= cutoff) {
        let (ri, rj) = (root(&mut parent, i), root(&mut parent, j));
        parent[ri.max(rj)] = ri.min(rj);
    }
    let mut class_of_root = vec![usize::MAX; k];
    let mut next = 0;
    (0..k)
        .map(|i| {
            let r = root(&mut parent, i);
            if class_of_root[r] == usize::MAX {
                class_of_root[r] = next;
                next += 1;
            }
            class_of_root[r]
        })
        .collect()
}

/// Classes of `points` as modes: the mixture of lowest BIC over `counts` components
/// ([`lowest_bic_mixture`]), its components joined by [`merge_modes`] at `cutoff`.
#[derive(Clone, Debug)]
pub struct ModeClustering {
    /// Class of every point (its likeliest component's class) and each class's centre: the
    /// weight-averaged mean of its components.
    pub clustering: Clustering,
    /// The means of each class's components.
    pub component_centres: Vec<Vec<Vec<f64>>>,
    /// What the classes were made of: every component and the ridgeline ratio of every pair.
    pub joins: ModeJoins,
}

/// The components of a [`ModeClustering`] and why they were joined or not.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ModeJoins {
    /// Mean of every component.
    pub means: Vec<Vec<f64>>,
    /// Weight of every component.
    pub weights: Vec<f64>,
    /// Class of every component.
    pub class_of: Vec<usize>,
    /// [`ridgeline_ratio`] of every pair `(i, j)`, `i < j`.
    pub ratios: Vec<(usize, usize, f64)>,
    /// The cutoff the pairs were joined at.
    pub cutoff: f64,
}

/// Cluster `points` into modes ([`ModeClustering`]).
pub fn choose_modes(
    points: &[Vec<f64>],
    counts: std::ops::RangeInclusive<usize>,
    cutoff: f64,
    seed: u64,
) -> ModeClustering {
    let (mixture, component) = lowest_bic_mixture(points, counts, seed);
    let ratios = pair_ratios(&mixture);
    let class_of = join_pairs(mixture.weights.len(), &ratios, cutoff);
    let classes = class_of.iter().max().map_or(0, |&c| c + 1);
    let d = points.first().map_or(0, Vec::len);
    let mut centres = vec![vec![0.0; d]; classes];
    let mut weight = vec![0.0; classes];
    let mut component_centres = vec![Vec::new(); classes];
    for (k, &c) in class_of.iter().enumerate() {
        weight[c] += mixture.weights[k];
        for (x, m) in centres[c].iter_mut().zip(&mixture.means[k]) {
            *x += mixture.weights[k] * m;
        }
        component_centres[c].push(mixture.means[k].clone());
    }
    for (centre, w) in centres.iter_mut().zip(&weight) {
        centre.iter_mut().for_each(|x| *x /= w.max(1e-300));
    }
    ModeClustering {
        clustering: Clustering {
            assignment: component.iter().map(|&k| class_of[k]).collect(),
            centres,
        },
        component_centres,
        joins: ModeJoins {
            means: mixture.means.clone(),
            weights: mixture.weights.clone(),
            class_of,
            ratios,
            cutoff,
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pair_1d(separation: f64, w: f64) -> GaussianMixture {
        GaussianMixture {
            weights: vec![w, 1.0 - w],
            means: vec![vec![0.0], vec![separation]],
            covariances: vec![vec![1.0], vec![1.0]],
            log_likelihood: 0.0,
        }
    }

    /// Two equal normals of unit variance make a unimodal mixture exactly when their means
    /// are at most 2 apart; beyond, the ratio is the density midway over the density at a
    /// mode, which for a separation of 4 is computed here from the normal density.
    #[test]
    fn the_ratio_of_two_equal_normals_is_known() {
        assert_eq!(ridgeline_ratio(&pair_1d(1.9, 0.5), 0, 1), 1.0);
        let phi = |x: f64| (-0.5 * x * x).exp();
        // The mode of 0.5 N(0,1) + 0.5 N(4,1) near 0 solves x = 4φ(x−4) / (φ(x) + φ(x−4)).
        let mut mode: f64 = 0.0;
        for _ in 0..200 {
            mode = 4.0 * phi(mode - 4.0) / (phi(mode) + phi(mode - 4.0));
        }
        let expected = 2.0 * phi(2.0) / (phi(mode) + phi(mode - 4.0));
        let r = ridgeline_ratio(&pair_1d(4.0, 0.5), 0, 1);
        assert!((r - expected).abs() < 1e-4, "{r} against {expected}");
        assert!(ridgeline_ratio(&pair_1d(12.0, 0.5), 0, 1) < 1e-7);
    }

    /// A small component on the shoulder of a large one adds no mode: one class.
    #[test]
    fn a_shoulder_is_not_a_mode() {
        let m = pair_1d(2.5, 0.9);
        assert_eq!(ridgeline_ratio(&m, 0, 1), 1.0);
        assert_eq!(merge_modes(&m, RIDGELINE_CUTOFF), vec![0, 0]);
    }

    /// Three 2D components: two that overlap in a correlated ridge, one far away.
    #[test]
    fn components_join_by_their_ridgeline() {
        let m = GaussianMixture {
            weights: vec![0.4, 0.4, 0.2],
            means: vec![vec![0.0, 0.0], vec![1.5, 1.5], vec![10.0, -10.0]],
            covariances: vec![
                vec![1.0, 0.8, 0.8, 1.0],
                vec![1.0, 0.8, 0.8, 1.0],
                vec![1.0, 0.0, 0.0, 1.0],
            ],
            log_likelihood: 0.0,
        };
        assert_eq!(merge_modes(&m, RIDGELINE_CUTOFF), vec![0, 0, 1]);
        assert!(ridgeline_ratio(&m, 0, 2) < 1e-9);
    }

    /// A kind whose feature spreads flat over a wide range (as airliners' cruise speeds do)
    /// takes several components of the lowest-BIC mixture, which were several classes; as
    /// modes it is one class, and a second, narrow kind beside it stays its own.
    #[test]
    fn a_flat_kind_is_one_class_beside_a_narrow_one() {
        use rand::{Rng, SeedableRng};
        use rand_distr::{Distribution, Normal};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let narrow = Normal::new(3.8, 0.1).unwrap();
        let mut points: Vec<Vec<f64>> = (0..300).map(|_| vec![rng.gen_range(4.6..5.6)]).collect();
        points.extend((0..60).map(|_| vec![narrow.sample(&mut rng)]));
        let (mixture, _) = lowest_bic_mixture(&points, 1..=8, 1);
        assert!(mixture.weights.len() >= 3, "{mixture:?}");
        let modes = choose_modes(&points, 1..=8, RIDGELINE_CUTOFF, 1);
        assert_eq!(modes.clustering.centres.len(), 2, "{modes:?}");
        let a = &modes.clustering.assignment;
        assert!(a[..300].iter().all(|&c| c == a[0]));
        assert!(a[300..].iter().all(|&c| c == a[300]));
        assert_ne!(a[0], a[300]);
        assert_eq!(
            modes.component_centres.iter().map(Vec::len).sum::<usize>(),
            mixture.weights.len()
        );
    }
}
