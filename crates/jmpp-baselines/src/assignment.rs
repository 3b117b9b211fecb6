//! Mapping unsupervised clusters to labels: the assignment that maximises the number of
//! matches, by the Hungarian method of [`jmpp_core::numeric::assignment`].

use jmpp_core::numeric::assignment::best_mapping;

/// Map per-object cluster decisions to labels by the matching that maximises agreement.
pub fn map_to_labels(clusters: &[usize], labels: &[usize], classes: usize) -> Vec<usize> {
    let mut counts = vec![vec![0; classes]; classes];
    for (&c, &l) in clusters.iter().zip(labels) {
        counts[c][l] += 1;
    }
    let m = best_mapping(&counts);
    clusters.iter().map(|&c| m[c]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn maps_clusters_to_their_majority_labels() {
        let clusters = [0, 0, 1, 1, 1, 2, 2];
        let labels = [1, 1, 0, 0, 2, 2, 2];
        assert_eq!(
            map_to_labels(&clusters, &labels, 3),
            vec![1, 1, 0, 0, 0, 2, 2]
        );
    }
}
