//! k-means with k-means++ seeding (Lloyd 1982; Arthur & Vassilvitskii 2007), seeded, for the
//! re-clustering of motion profiles and for the K-means baseline.

use rand::Rng;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Squared Euclidean distance.
#[inline]
pub fn dist2(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum()
}

/// k-means++ seeding (Arthur & Vassilvitskii 2007).
pub fn seed_centres(points: &[Vec<f64>], k: usize, rng: &mut ChaCha8Rng) -> Vec<Vec<f64>> {
    let mut centres = vec![points[rng.gen_range(0..points.len())].clone()];
    let mut d: Vec<f64> = points.iter().map(|p| dist2(p, &centres[0])).collect();
    while centres.len() < k {
        let total: f64 = d.iter().sum();
        let mut u = rng.gen::<f64>() * total;
        let mut pick = points.len() - 1;
        for (i, di) in d.iter().enumerate() {
            u -= di;
            if u <= 0.0 {
                pick = i;
                break;
            }
        }
        centres.push(points[pick].clone());
        for (di, p) in d.iter_mut().zip(points) {
            *di = di.min(dist2(p, centres.last().unwrap()));
        }
    }
    centres
}

/// A k-means solution.
#[derive(Clone, Debug, PartialEq)]
pub struct KMeans {
    /// Cluster of every point.
    pub assignment: Vec<usize>,
    /// Cluster centres.
    pub centres: Vec<Vec<f64>>,
    /// Sum of squared distances to the assigned centres.
    pub inertia: f64,
}

/// Lloyd's k-means from k-means++ seeds, best of `restarts` by inertia.
pub fn kmeans_fit(points: &[Vec<f64>], k: usize, restarts: usize, seed: u64) -> KMeans {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let k = k.clamp(1, points.len().max(1));
    let mut best: Option<KMeans> = None;
    let dims = points[0].len();
    let (mut sums, mut counts) = (vec![0.0; k * dims], vec![0usize; k]);
    for _ in 0..restarts.max(1) {
        let mut centres = seed_centres(points, k, &mut rng);
        let mut assign = vec![0; points.len()];
        for _ in 0..300 {
            let mut changed = false;
            for (a, p) in assign.iter_mut().zip(points) {
                // The nearest centre, the first of equals.
                let (mut c, mut best) = (0, f64::INFINITY);
                for (i, centre) in centres.iter().enumerate() {
                    let d = dist2(p, centre);
                    if d < best {
                        (c, best) = (i, d);
                    }
                }
                changed |= *a != c;
                *a = c;
            }
            sums.iter_mut().for_each(|s| *s = 0.0);
            counts.iter_mut().for_each(|n| *n = 0);
            for (&a, p) in assign.iter().zip(points) {
                counts[a] += 1;
                for (s, x) in sums[a * dims..(a + 1) * dims].iter_mut().zip(p) {
                    *s += x;
                }
            }
            for (c, centre) in centres.iter_mut().enumerate() {
                if counts[c] > 0 {
                    for (x, s) in centre.iter_mut().zip(&sums[c * dims..(c + 1) * dims]) {
                        *x = s / counts[c] as f64;
                    }
                }
            }
            if !changed {
                break;
            }
        }
        let inertia: f64 = assign
            .iter()
            .zip(points)
            .map(|(a, p)| dist2(p, &centres[*a]))
            .sum();
        if best.as_ref().is_none_or(|b| inertia < b.inertia) {
            best = Some(KMeans {
                assignment: assign,
                centres,
                inertia,
            });
        }
    }
    best.expect("at least one restart")
}

/// [`kmeans_fit`]'s assignment only.
pub fn kmeans(points: &[Vec<f64>], k: usize, restarts: usize, seed: u64) -> Vec<usize> {
    kmeans_fit(points, k, restarts, seed).assignment
}
