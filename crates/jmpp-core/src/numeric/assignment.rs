//! The linear assignment problem, solved by the Hungarian method (Kuhn 1955; Munkres 1957) in
//! its O(n²m) shortest-augmenting-path form with potentials (Jonker & Volgenant 1987): keeping
//! class identities across re-clusterings, and mapping clusters to labels.

/// For a cost matrix with `rows ≤ cols` (row-major, `cost[r][c]`), the column assigned to each
/// row, minimising the total cost. Panics if `rows > cols`.
pub fn min_cost_assignment(cost: &[Vec<f64>]) -> Vec<usize> {
    let n = cost.len();
    if n == 0 {
        return Vec::new();
    }
    let m = cost[0].len();
    assert!(n <= m, "more rows than columns: transpose the problem");
    // 1-based arrays as in the classical formulation; column 0 is a virtual start.
    let inf = f64::INFINITY;
    let (mut u, mut v) = (vec![0.0; n + 1], vec![0.0; m + 1]);
    let mut p = vec![0usize; m + 1]; // p[c] = row matched to column c
    let mut way = vec![0usize; m + 1];
    for i in 1..=n {
        p[0] = i;
        let mut j0 = 0;
        let mut minv = vec![inf; m + 1];
        let mut used = vec![false; m + 1];
        loop {
            used[j0] = true;
            let i0 = p[j0];
            let mut delta = inf;
            let mut j1 = 0;
            for j in 1..=m {
                if !used[j] {
                    let cur = cost[i0 - 1][j - 1] - u[i0] - v[j];
                    if cur < minv[j] {
                        minv[j] = cur;
                        way[j] = j0;
                    }
                    if minv[j] < delta {
                        delta = minv[j];
                        j1 = j;
                    }
                }
            }
            for j in 0..=m {
                if used[j] {
                    u[p[j]] += delta;
                    v[j] -= delta;
                } else {
                    minv[j] -= delta;
                }
            }
            j0 = j1;
            if p[j0] == 0 {
                break;
            }
        }
        loop {
            let j1 = way[j0];
            p[j0] = p[j1];
            j0 = j1;
            if j0 == 0 {
                break;
            }
        }
    }
    let mut out = vec![0; n];
    for j in 1..=m {
        if p[j] != 0 {
            out[p[j] - 1] = j - 1;
        }
    }
    out
}

/// `mapping[cluster] = label` maximising the matches `Σ counts[cluster][label]` (square).
pub fn best_mapping(counts: &[Vec<usize>]) -> Vec<usize> {
    let cost: Vec<Vec<f64>> = counts
        .iter()
        .map(|row| row.iter().map(|&c| -(c as f64)).collect())
        .collect();
    min_cost_assignment(&cost)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against brute force on every 5×5 and 4×6 matrix of a seeded sample.
    #[test]
    fn matches_brute_force() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        for (n, m) in [(5, 5), (4, 6), (1, 3), (3, 3)] {
            for _ in 0..50 {
                let cost: Vec<Vec<f64>> = (0..n)
                    .map(|_| (0..m).map(|_| rng.gen_range(0.0..10.0)).collect())
                    .collect();
                let got = min_cost_assignment(&cost);
                let total: f64 = got.iter().enumerate().map(|(r, &c)| cost[r][c]).sum();
                let best = brute(&cost, 0, &mut vec![false; m]);
                assert!((total - best).abs() < 1e-9, "{total} vs {best}");
                let mut seen = got.clone();
                seen.sort();
                seen.dedup();
                assert_eq!(seen.len(), n);
            }
        }
    }

    fn brute(cost: &[Vec<f64>], r: usize, used: &mut Vec<bool>) -> f64 {
        if r == cost.len() {
            return 0.0;
        }
        let mut best = f64::INFINITY;
        for c in 0..cost[0].len() {
            if !used[c] {
                used[c] = true;
                best = best.min(cost[r][c] + brute(cost, r + 1, used));
                used[c] = false;
            }
        }
        best
    }
}
