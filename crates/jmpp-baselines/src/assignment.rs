//! Mapping unsupervised clusters to labels: the assignment that maximises the number of
//! matches (the Hungarian problem), solved exactly by enumerating permutations, which is
//! instant for the handful of classes of these experiments (at most 8).

/// `mapping[cluster] = label` maximising `Σ counts[cluster][mapping[cluster]]`;
/// `counts` is square (clusters × labels).
pub fn best_assignment(counts: &[Vec<usize>]) -> Vec<usize> {
    let k = counts.len();
    assert!(k <= 8, "enumeration is meant for at most 8 classes");
    let mut perm: Vec<usize> = (0..k).collect();
    let mut best = perm.clone();
    let mut best_score = 0usize;
    let mut first = true;
    permute(&mut perm, 0, &mut |p| {
        let s: usize = p.iter().enumerate().map(|(c, &l)| counts[c][l]).sum();
        if first || s > best_score {
            best_score = s;
            best = p.to_vec();
            first = false;
        }
    });
    best
}

fn permute(p: &mut Vec<usize>, i: usize, f: &mut impl FnMut(&[usize])) {
    if i == p.len() {
        f(p);
        return;
    }
    for j in i..p.len() {
        p.swap(i, j);
        permute(p, i + 1, f);
        p.swap(i, j);
    }
}

/// Map per-object cluster decisions to labels with [`best_assignment`].
pub fn map_to_labels(clusters: &[usize], labels: &[usize], classes: usize) -> Vec<usize> {
    let mut counts = vec![vec![0; classes]; classes];
    for (&c, &l) in clusters.iter().zip(labels) {
        counts[c][l] += 1;
    }
    let m = best_assignment(&counts);
    clusters.iter().map(|&c| m[c]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_the_permutation() {
        let counts = vec![vec![0, 5, 1], vec![7, 0, 0], vec![1, 1, 9]];
        assert_eq!(best_assignment(&counts), vec![1, 0, 2]);
    }
}
