//! The predicted neighbour graph at one horizon: every pair of nodes whose link can be up,
//! with its probability ([`LinkQuadrature`]), each node's expected degree, the connected
//! components of the most likely graph (the links with `P ≥ ½`), and the probability that
//! the whole graph is connected.
//!
//! **Pruning.** A pair whose means are farther apart than `reach + 4.9 (σ_a + σ_b)` is not
//! computed, `reach` the farthest a link spans ([`model_reach`]) and `σ` each node's largest
//! spread: its separation spread along the line between the means is at most `σ_a + σ_b`,
//! so it is more than 4.9 standard deviations beyond `reach` and `P < 1e-6` (for the disk
//! `P ≤ Φ(−4.9) < 4.8e-7`; for path loss `P ≤ 2 Φ(−4.9)`). A grid finds the pairs
//! ([`candidate_pairs`]), a cheap bound ([`LinkQuadrature::upper_bound`]) drops more before
//! any quadrature, and a test checks against all pairs that none with `P > 1e-6` is lost.
//!
//! **Connectivity** is not a function of the link probabilities alone (links that share a
//! node are dependent), so it is estimated by drawing node positions (nodes independent, as
//! in the link probabilities) and shadowing (pairs independent), seeded, and counting the
//! draws whose graph is connected; its standard error is `√(p(1 − p)/draws)`. Links with
//! `P ≥ 1 − 1e-9` are taken as up in every draw (their nodes drawn as one group), and no draw
//! is made when the answer is fixed: 0 when even the listed links cannot connect the graph,
//! 1 when the certain ones do.

use crate::numeric::covariance_factor::lower_factor;
use crate::topology::link_model::LinkModel;
use crate::topology::link_probability::LinkQuadrature;
use nalgebra::{Matrix3, Vector3};
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};
use std::collections::HashMap;

/// A node's predicted position at the horizon: mean (m) and covariance (m²).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NodeForecast {
    /// Mean position.
    pub mean: Vector3<f64>,
    /// Position covariance.
    pub cov: Matrix3<f64>,
}

/// A link that can be up, with its probability.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct PredictedLink {
    /// The first node (index into the forecasts), `a < b`.
    pub a: usize,
    /// The second node.
    pub b: usize,
    /// `P(link up)`.
    pub probability: f64,
}

/// The predicted graph at one horizon.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct PredictedGraph {
    /// Links with `P > 1e-6`, by `(a, b)`.
    pub links: Vec<PredictedLink>,
    /// Expected degree of each node (the sum of its links' probabilities).
    pub expected_degree: Vec<f64>,
    /// Connected components of the most likely graph (links with `P ≥ ½`), each sorted, in
    /// order of their smallest node.
    pub components: Vec<Vec<usize>>,
    /// `P(the graph is connected)`, by `draws` joint draws.
    pub connected: f64,
    /// Draws behind `connected`.
    pub draws: usize,
    /// Pairs whose probability was computed (after pruning), of `n(n − 1)/2`.
    pub pairs_evaluated: usize,
}

/// Least probability a link is listed with.
pub const MIN_LINK_PROBABILITY: f64 = 1e-6;

/// The farthest a link can span under `model` (m): the range, or for path loss the range at
/// 4.9 σ of favourable shadowing, beyond which `P(up | ρ) = Φ(−4.9) < 5e-7`.
pub fn model_reach(model: &LinkModel) -> f64 {
    match model {
        LinkModel::Disk { range } => *range,
        LinkModel::PathLoss(p) => p.range_at(-4.9 * p.shadowing),
    }
}

/// A node's largest position spread: the square root of the largest eigenvalue of `Σ`.
fn spread_bound(cov: &Matrix3<f64>) -> f64 {
    (0.5 * (cov + cov.transpose()))
        .symmetric_eigenvalues()
        .max()
        .max(0.0)
        .sqrt()
}

/// Standard deviations of the separation beyond the reach at which a pair is not computed:
/// `Φ(−4.9) < 4.8e-7`.
pub const PRUNE_SDS: f64 = 4.9;

/// Pairs `(a, b)`, `a < b`, whose means are within `reach + 4.9 (σ_a + σ_b)` of each other,
/// `σ` each node's largest spread: every pair outside has a separation more than 4.9 of its
/// own standard deviations (along the line between the means) beyond `reach`.
///
/// Nodes with a spread up to the 90th percentile go in a grid of cubes of side
/// `reach + 9.8 σ₉₀`, where such a pair lies in the same or adjacent cubes; each of the
/// others is checked against every node.
pub fn candidate_pairs(nodes: &[NodeForecast], reach: f64) -> Vec<(usize, usize)> {
    let spreads: Vec<f64> = nodes.iter().map(|n| spread_bound(&n.cov)).collect();
    let mut sorted = spreads.clone();
    sorted.sort_by(f64::total_cmp);
    let typical = sorted.get(sorted.len() * 9 / 10).copied().unwrap_or(0.0);
    let side = (reach + 2.0 * PRUNE_SDS * typical).max(f64::MIN_POSITIVE);
    let cell = |p: &Vector3<f64>| {
        [
            (p.x / side).floor() as i64,
            (p.y / side).floor() as i64,
            (p.z / side).floor() as i64,
        ]
    };
    let near = |a: usize, b: usize| {
        (nodes[a].mean - nodes[b].mean).norm() <= reach + PRUNE_SDS * (spreads[a] + spreads[b])
    };
    let mut grid: HashMap<[i64; 3], Vec<usize>> = HashMap::new();
    let mut wide = Vec::new();
    for (i, n) in nodes.iter().enumerate() {
        if spreads[i] <= typical {
            grid.entry(cell(&n.mean)).or_default().push(i);
        } else {
            wide.push(i);
        }
    }
    let mut pairs = Vec::new();
    for (i, n) in nodes.iter().enumerate() {
        if spreads[i] > typical {
            continue;
        }
        let c = cell(&n.mean);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    if let Some(others) = grid.get(&[c[0] + dx, c[1] + dy, c[2] + dz]) {
                        pairs.extend(
                            others
                                .iter()
                                .filter(|&&j| j > i && near(i, j))
                                .map(|&j| (i, j)),
                        );
                    }
                }
            }
        }
    }
    for &w in &wide {
        for (j, &spread) in spreads.iter().enumerate() {
            // A wide node meets every node; two wide nodes meet once.
            if j != w && (spread <= typical || j > w) && near(w, j) {
                pairs.push((w.min(j), w.max(j)));
            }
        }
    }
    pairs.sort_unstable();
    pairs
}

/// The predicted graph of `nodes` under `model`; `draws` joint draws from `rng` for the
/// connectivity.
pub fn predicted_graph(
    nodes: &[NodeForecast],
    model: &LinkModel,
    quadrature: &LinkQuadrature,
    draws: usize,
    rng: &mut impl Rng,
) -> PredictedGraph {
    let pairs = candidate_pairs(nodes, model_reach(model));
    let mut links = Vec::new();
    let mut expected_degree = vec![0.0; nodes.len()];
    for &(a, b) in &pairs {
        let mean = nodes[a].mean - nodes[b].mean;
        let cov = nodes[a].cov + nodes[b].cov;
        if quadrature.upper_bound(model, &mean, &cov) <= MIN_LINK_PROBABILITY {
            continue;
        }
        let p = quadrature.link_probability(model, &mean, &cov);
        if p > MIN_LINK_PROBABILITY {
            links.push(PredictedLink {
                a,
                b,
                probability: p,
            });
            expected_degree[a] += p;
            expected_degree[b] += p;
        }
    }
    let likely: Vec<(usize, usize)> = links
        .iter()
        .filter(|l| l.probability >= 0.5)
        .map(|l| (l.a, l.b))
        .collect();
    let components = components(nodes.len(), &likely);
    let connected = connected_probability(nodes, model, &links, draws, rng);
    PredictedGraph {
        links,
        expected_degree,
        components,
        connected,
        draws,
        pairs_evaluated: pairs.len(),
    }
}

/// Union–find root with path halving.
fn root(parent: &mut [usize], mut i: usize) -> usize {
    while parent[i] != i {
        parent[i] = parent[parent[i]];
        i = parent[i];
    }
    i
}

/// Connected components of `n` nodes joined by `edges`, each sorted, by smallest node.
pub fn components(n: usize, edges: &[(usize, usize)]) -> Vec<Vec<usize>> {
    let mut parent: Vec<usize> = (0..n).collect();
    for &(a, b) in edges {
        let (ra, rb) = (root(&mut parent, a), root(&mut parent, b));
        if ra != rb {
            parent[ra.max(rb)] = ra.min(rb);
        }
    }
    let mut groups: HashMap<usize, Vec<usize>> = HashMap::new();
    for i in 0..n {
        let r = root(&mut parent, i);
        groups.entry(r).or_default().push(i);
    }
    let mut out: Vec<Vec<usize>> = groups.into_values().collect();
    out.sort_by_key(|g| g[0]);
    out
}

/// Groups whose links a connectivity draw examines first: those with fewest links, where a
/// node cut off shows.
const WEAK_GROUPS: usize = 16;

/// A link at least this likely is taken as up in every draw of the connectivity estimate.
pub const CERTAIN_LINK: f64 = 1.0 - 1e-9;

/// `P(connected)` by joint draws of positions and shadowing over the listed links (a link not
/// listed has `P ≤ 1e-6` and is taken as down; a link with `P ≥ 1 − 1e-9` as up, so the
/// nodes it joins are drawn as one). Without a draw: 0 when the listed links cannot connect
/// the graph (every draw would say so), 1 when the certain links alone connect it.
fn connected_probability(
    nodes: &[NodeForecast],
    model: &LinkModel,
    links: &[PredictedLink],
    draws: usize,
    rng: &mut impl Rng,
) -> f64 {
    if nodes.len() <= 1 {
        return 1.0;
    }
    let n = nodes.len();
    let mut possible: Vec<usize> = (0..n).collect();
    let mut possible_groups = n;
    let mut certain: Vec<usize> = (0..n).collect();
    let mut certain_groups = n;
    for l in links {
        possible_groups -= join(&mut possible, l.a, l.b);
        if l.probability >= CERTAIN_LINK {
            certain_groups -= join(&mut certain, l.a, l.b);
        }
    }
    if possible_groups > 1 {
        return 0.0;
    }
    if certain_groups == 1 {
        return 1.0;
    }
    if draws == 0 {
        return f64::NAN;
    }
    // The uncertain links, between groups of certainly linked nodes. A draw ends as soon as
    // its answer is known: connected when one group is left, apart when some group has seen
    // every one of its uncertain links down (it is cut off). The links of the groups with
    // fewest come first, so that a cut-off group shows early, and the rest in the order of
    // their nodes, which joins neighbourhoods soonest (all links weakest first took three times
    // as long to join 1,000 nodes under path loss). Positions are drawn as a link needs them.
    let group: Vec<usize> = (0..n).map(|i| root(&mut certain, i)).collect();
    let mut uncertain: Vec<&PredictedLink> = links
        .iter()
        .filter(|l| l.probability < CERTAIN_LINK && group[l.a] != group[l.b])
        .collect();
    let mut incident = vec![0usize; n];
    for l in &uncertain {
        incident[group[l.a]] += 1;
        incident[group[l.b]] += 1;
    }
    // The links of the few groups with fewest links first, weakest first; the rest in order.
    let mut weakest: Vec<usize> = (0..n).filter(|&i| group[i] == i).collect();
    weakest.sort_by_key(|&g| (incident[g], g));
    let mut rank = vec![WEAK_GROUPS; n];
    for (k, &g) in weakest.iter().take(WEAK_GROUPS).enumerate() {
        rank[g] = k;
    }
    uncertain.sort_by_key(|l| (rank[group[l.a]].min(rank[group[l.b]]), l.a, l.b));
    let factors: Vec<Matrix3<f64>> = nodes.iter().map(|n| lower_factor(&n.cov)).collect();
    let mut positions = vec![Vector3::zeros(); n];
    let mut drawn_in = vec![usize::MAX; n];
    let mut parent: Vec<usize> = Vec::with_capacity(n);
    let mut unseen: Vec<usize> = Vec::with_capacity(n);
    let mut connected = 0usize;
    for draw in 0..draws {
        parent.clear();
        parent.extend_from_slice(&group);
        unseen.clear();
        unseen.extend_from_slice(&incident);
        let mut groups = certain_groups;
        for link in &uncertain {
            for i in [link.a, link.b] {
                if drawn_in[i] != draw {
                    let z = Vector3::from_fn(|_, _| StandardNormal.sample(rng));
                    positions[i] = nodes[i].mean + factors[i] * z;
                    drawn_in[i] = draw;
                }
            }
            let distance_squared = (positions[link.a] - positions[link.b]).norm_squared();
            let range = match model {
                LinkModel::Disk { range } => *range,
                LinkModel::PathLoss(p) => {
                    let x: f64 = StandardNormal.sample(rng);
                    p.range_at(p.shadowing * x)
                }
            };
            if distance_squared <= range * range {
                groups -= join(&mut parent, link.a, link.b);
                if groups == 1 {
                    break;
                }
            } else {
                let (ga, gb) = (group[link.a], group[link.b]);
                unseen[ga] -= 1;
                unseen[gb] -= 1;
                if unseen[ga] == 0 || unseen[gb] == 0 {
                    break;
                }
            }
        }
        if groups == 1 {
            connected += 1;
        }
    }
    connected as f64 / draws as f64
}

/// Join the groups of `a` and `b`; 1 when they were two.
fn join(parent: &mut [usize], a: usize, b: usize) -> usize {
    let (ra, rb) = (root(parent, a), root(parent, b));
    if ra == rb {
        return 0;
    }
    parent[ra.max(rb)] = ra.min(rb);
    1
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn swarm(n: usize, seed: u64) -> Vec<NodeForecast> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        (0..n)
            .map(|_| NodeForecast {
                mean: Vector3::new(
                    rng.gen_range(0.0..3000.0),
                    rng.gen_range(0.0..3000.0),
                    rng.gen_range(50.0..150.0),
                ),
                cov: Matrix3::from_diagonal(&Vector3::new(
                    rng.gen_range(1.0..900.0),
                    rng.gen_range(1.0..900.0),
                    rng.gen_range(1.0..100.0),
                )),
            })
            .collect()
    }

    /// The grid loses no pair with P > 1e-6: every pair computed without pruning that has
    /// such a probability is listed, with the same probability; under the disk and under
    /// path loss, with a fifth of the nodes far less certain than the rest.
    #[test]
    fn pruning_loses_no_likely_pair() {
        let mut nodes = swarm(150, 3);
        for n in nodes.iter_mut().step_by(5) {
            n.cov *= 60.0;
        }
        let q = LinkQuadrature::new();
        let path_loss = LinkModel::PathLoss(crate::topology::link_model::PathLoss {
            transmit_power: 20.0,
            noise_power: -95.0,
            snr_min: 10.0,
            reference_loss: 40.0,
            reference_distance: 1.0,
            exponent: 3.5,
            shadowing: 4.0,
        });
        for model in [LinkModel::Disk { range: 300.0 }, path_loss] {
            let mut rng = ChaCha8Rng::seed_from_u64(1);
            let g = predicted_graph(&nodes, &model, &q, 10, &mut rng);
            let mut all = 0;
            for a in 0..nodes.len() {
                for b in a + 1..nodes.len() {
                    let p = q.link_probability(
                        &model,
                        &(nodes[a].mean - nodes[b].mean),
                        &(nodes[a].cov + nodes[b].cov),
                    );
                    if p > MIN_LINK_PROBABILITY {
                        all += 1;
                        let l = g
                            .links
                            .iter()
                            .find(|l| (l.a, l.b) == (a, b))
                            .expect("listed");
                        assert_eq!(l.probability, p);
                    }
                }
            }
            assert_eq!(all, g.links.len());
            assert!(all > 100, "{model:?}: {all} links");
            assert!(
                g.pairs_evaluated < nodes.len() * (nodes.len() - 1) / 2 / 2,
                "{model:?}: {}",
                g.pairs_evaluated
            );
        }
    }

    /// The fraction of `draws` joint draws of isotropic node positions (seeded by `seed`)
    /// whose disk graph of `range`, every pair judged, is connected.
    fn direct_connectivity(nodes: &[NodeForecast], range: f64, draws: usize, seed: u64) -> f64 {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let n = nodes.len();
        let mut connected = 0usize;
        for _ in 0..draws {
            let p: Vec<Vector3<f64>> = nodes
                .iter()
                .map(|node| {
                    let sd = node.cov[(0, 0)].sqrt();
                    node.mean
                        + Vector3::from_fn(|_, _| {
                            sd * Distribution::<f64>::sample(&StandardNormal, &mut rng)
                        })
                })
                .collect();
            let edges: Vec<(usize, usize)> = (0..n)
                .flat_map(|a| (a + 1..n).map(move |b| (a, b)))
                .filter(|&(a, b)| (p[a] - p[b]).norm() <= range)
                .collect();
            if components(n, &edges).len() == 1 {
                connected += 1;
            }
        }
        connected as f64 / draws as f64
    }

    /// Three nodes 100 m apart in a line with a 150 m range: the joint draws find the
    /// connectivity that a direct simulation of the three positions finds (connected when at
    /// least two of the three links hold), within both standard errors; so does a chain of
    /// seven, against the components of every pair in each draw.
    #[test]
    fn connectivity_matches_a_direct_simulation() {
        let node = |x: f64, v: f64| NodeForecast {
            mean: Vector3::new(x, 0.0, 0.0),
            cov: Matrix3::identity() * v,
        };
        let nodes = [node(0.0, 900.0), node(100.0, 1e-6), node(200.0, 900.0)];
        let model = LinkModel::Disk { range: 150.0 };
        let q = LinkQuadrature::new();
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let draws = 20_000;
        let g = predicted_graph(&nodes, &model, &q, draws, &mut rng);
        assert_eq!(g.links.len(), 3, "{:?}", g.links);
        assert_eq!(g.components, vec![vec![0, 1, 2]]);
        let d = direct_connectivity(&nodes, 150.0, draws, 99);
        let se = (2.0 * d * (1.0 - d) / draws as f64).sqrt().max(1e-4);
        assert!(
            (g.connected - d).abs() < 4.5 * se,
            "{} against {d}",
            g.connected
        );
        // A chain of seven with uncertain links to the next and the one after: the draws that
        // stop early (a node cut off, or one group left) count as a full evaluation does.
        let chain: Vec<NodeForecast> = (0..7)
            .map(|i| node(100.0 * i as f64, if i % 2 == 0 { 400.0 } else { 100.0 }))
            .collect();
        let model = LinkModel::Disk { range: 140.0 };
        let mut rng = ChaCha8Rng::seed_from_u64(6);
        let g = predicted_graph(&chain, &model, &q, draws, &mut rng);
        let d = direct_connectivity(&chain, 140.0, draws, 98);
        let se = (2.0 * d * (1.0 - d) / draws as f64).sqrt().max(1e-4);
        assert!(
            d > 0.1 && d < 0.9,
            "a chain neither surely apart nor joined: {d}"
        );
        assert!(
            (g.connected - d).abs() < 4.5 * se,
            "chain: {} against {d}",
            g.connected
        );
        let far = [node(0.0, 1.0), node(1000.0, 1.0)];
        let g = predicted_graph(&far, &model, &q, 100, &mut rng);
        assert!(g.links.is_empty());
        assert_eq!(g.components.len(), 2);
        assert_eq!(g.connected, 0.0);
    }
}
