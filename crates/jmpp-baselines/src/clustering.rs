//! K-means and fuzzy c-means "directly on the datapoints of the estimated driving forces"
//! (the paper, sec. V): every per-step acceleration sample `(â, â_θ[, â_z])` of every
//! trajectory is one point; each dimension is z-scored over the pooled points (the channels
//! have different units); the clusters found are turned into one decision per trajectory
//! (K-means: the majority of its points' clusters; FCM: the largest summed membership), and
//! clusters are mapped to labels by the assignment that maximises matches
//! ([`crate::assignment`]).

pub use jmpp_core::numeric::kmeans::kmeans;
use jmpp_core::numeric::kmeans::{dist2, seed_centres};
use jmpp_core::profile::acceleration::AccelerationSeries;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Pooled, z-scored points and the trajectory each belongs to.
pub struct PooledPoints {
    /// Points, `dims` values each.
    pub points: Vec<Vec<f64>>,
    /// Index of the trajectory of each point.
    pub owner: Vec<usize>,
}

/// Pool the samples of `series` using `dims` channels (2: speed and heading; 3: and vertical).
pub fn pool(series: &[&AccelerationSeries], dims: usize) -> PooledPoints {
    let mut points = Vec::new();
    let mut owner = Vec::new();
    for (i, s) in series.iter().enumerate() {
        for k in 0..s.len() {
            let p = [s.speed[k], s.heading[k], s.vertical[k]];
            points.push(p[..dims].to_vec());
            owner.push(i);
        }
    }
    for d in 0..dims {
        let n = points.len().max(1) as f64;
        let mean = points.iter().map(|p| p[d]).sum::<f64>() / n;
        let sd = (points.iter().map(|p| (p[d] - mean).powi(2)).sum::<f64>() / n).sqrt();
        let sd = if sd > 0.0 { sd } else { 1.0 };
        for p in &mut points {
            p[d] = (p[d] - mean) / sd;
        }
    }
    PooledPoints { points, owner }
}

/// Fuzzy c-means (Bezdek 1981) with fuzzifier `m = 2`, from k-means++ seeds; returns the
/// membership of every point in every cluster.
pub fn fuzzy_cmeans(points: &[Vec<f64>], k: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut centres = seed_centres(points, k, &mut rng);
    let dims = points[0].len();
    let mut u = vec![vec![0.0; k]; points.len()];
    for _ in 0..300 {
        // Memberships: u_ic = 1 / Σ_j (d_ic / d_ij)^{2/(m−1)} with m = 2.
        for (ui, p) in u.iter_mut().zip(points) {
            let d: Vec<f64> = centres.iter().map(|c| dist2(p, c).max(1e-300)).collect();
            for c in 0..k {
                ui[c] = 1.0 / d.iter().map(|dj| d[c] / dj).sum::<f64>();
            }
        }
        let mut shift: f64 = 0.0;
        for c in 0..k {
            let mut num = vec![0.0; dims];
            let mut den = 0.0;
            for (ui, p) in u.iter().zip(points) {
                let w = ui[c] * ui[c];
                den += w;
                for d in 0..dims {
                    num[d] += w * p[d];
                }
            }
            let new: Vec<f64> = num.iter().map(|v| v / den).collect();
            shift = shift.max(dist2(&new, &centres[c]));
            centres[c] = new;
        }
        if shift < 1e-12 {
            break;
        }
    }
    u
}

/// One decision per trajectory from point clusters: the majority cluster of its points.
pub fn majority(assign: &[usize], owner: &[usize], objects: usize, k: usize) -> Vec<usize> {
    let mut votes = vec![vec![0usize; k]; objects];
    for (&a, &o) in assign.iter().zip(owner) {
        votes[o][a] += 1;
    }
    votes
        .iter()
        .map(|v| (0..k).max_by_key(|&c| v[c]).unwrap_or(0))
        .collect()
}

/// One decision per trajectory from memberships: the largest summed membership.
pub fn summed_membership(u: &[Vec<f64>], owner: &[usize], objects: usize, k: usize) -> Vec<usize> {
    let mut sums = vec![vec![0.0; k]; objects];
    for (ui, &o) in u.iter().zip(owner) {
        for c in 0..k {
            sums[o][c] += ui[c];
        }
    }
    sums.iter()
        .map(|s| (0..k).max_by(|&a, &b| s[a].total_cmp(&s[b])).unwrap_or(0))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    use rand::Rng;

    #[test]
    fn kmeans_and_fcm_find_three_blobs() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let mut points = Vec::new();
        for c in 0..3 {
            for _ in 0..100 {
                points.push(vec![c as f64 * 10.0 + rng.gen::<f64>(), rng.gen::<f64>()]);
            }
        }
        let a = kmeans(&points, 3, 3, 2);
        for c in 0..3 {
            assert!(a[c * 100..(c + 1) * 100].iter().all(|&x| x == a[c * 100]));
        }
        let u = fuzzy_cmeans(&points, 3, 2);
        let hard: Vec<usize> = u
            .iter()
            .map(|m| (0..3).max_by(|&i, &j| m[i].total_cmp(&m[j])).unwrap())
            .collect();
        for c in 0..3 {
            assert!(hard[c * 100..(c + 1) * 100]
                .iter()
                .all(|&x| x == hard[c * 100]));
        }
    }
}
