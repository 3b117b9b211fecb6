//! How well a clustering agrees with known labels: purity and the adjusted Rand index
//! (Hubert & Arabie 1985), both over the same items.

use std::collections::HashMap;

/// The contingency table `n[cluster][label]` with the label names in order of first appearance.
fn contingency(clusters: &[usize], labels: &[&str]) -> (Vec<Vec<u64>>, Vec<String>) {
    let mut label_index: HashMap<&str, usize> = HashMap::new();
    let mut names = Vec::new();
    let k = clusters.iter().copied().max().map_or(0, |m| m + 1);
    let mut table: Vec<Vec<u64>> = vec![Vec::new(); k];
    for (&c, &l) in clusters.iter().zip(labels) {
        let j = *label_index.entry(l).or_insert_with(|| {
            names.push(l.to_string());
            names.len() - 1
        });
        for row in table.iter_mut() {
            row.resize(names.len(), 0);
        }
        table[c][j] += 1;
    }
    (table, names)
}

/// Purity: the share of items whose cluster's most common label is their own (1 when every
/// cluster is pure; it rewards many small clusters, so read it with the ARI). `None` when
/// there are no items.
pub fn purity(clusters: &[usize], labels: &[&str]) -> Option<f64> {
    if clusters.is_empty() {
        return None;
    }
    let (table, _) = contingency(clusters, labels);
    let majority: u64 = table
        .iter()
        .map(|r| r.iter().copied().max().unwrap_or(0))
        .sum();
    Some(majority as f64 / clusters.len() as f64)
}

fn pairs(n: u64) -> f64 {
    (n * n.saturating_sub(1)) as f64 / 2.0
}

/// Adjusted Rand index: 1 for identical partitions, about 0 for a random one (it can be
/// negative). `None` with fewer than two items or when both partitions are trivial.
pub fn adjusted_rand_index(clusters: &[usize], labels: &[&str]) -> Option<f64> {
    let n = clusters.len() as u64;
    if n < 2 {
        return None;
    }
    let (table, names) = contingency(clusters, labels);
    let index: f64 = table.iter().flatten().map(|&v| pairs(v)).sum();
    let a: f64 = table.iter().map(|r| pairs(r.iter().sum())).sum();
    let b: f64 = (0..names.len())
        .map(|j| pairs(table.iter().map(|r| r[j]).sum()))
        .sum();
    let expected = a * b / pairs(n);
    let max = 0.5 * (a + b);
    if (max - expected).abs() < 1e-12 {
        return None;
    }
    Some((index - expected) / (max - expected))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identical_partitions_and_a_worked_example() {
        let labels = ["a", "a", "b", "b", "c", "c"];
        assert_eq!(purity(&[0, 0, 1, 1, 2, 2], &labels), Some(1.0));
        assert!((adjusted_rand_index(&[2, 2, 0, 0, 1, 1], &labels).unwrap() - 1.0).abs() < 1e-12);
        // sklearn's docstring example: labels_true [0,0,1,1], labels_pred [0,0,1,2]
        // → adjusted_rand_score 0.5714285714285715; purity 1.
        let t = ["0", "0", "1", "1"];
        let ari = adjusted_rand_index(&[0, 0, 1, 2], &t).unwrap();
        assert!((ari - 0.571_428_571_428_571_5).abs() < 1e-12, "{ari}");
        assert_eq!(purity(&[0, 0, 0, 1], &t), Some(0.75));
    }
}
