//! The predicted neighbour graph at one horizon: every pair of nodes whose link can be up,
//! with its probability ([`LinkQuadrature`]), each node's expected degree, the connected
//! components of the most likely graph (the links with `P ≥ ½`), and the probability that
//! the whole graph is connected.
//!
//! **Pruning.** Nodes are put in a grid of cubes of side `reach`, the farthest a link can
//! span at ±9 σ: the range (for path loss, at 8 σ of favourable shadowing) plus 9 times the
//! largest separation spread of any pair. Only nodes in the same or adjacent cubes are
//! paired. A pair farther apart than `reach` has a separation more than 9 of its own standard
//! deviations beyond the range, so `P < 1e-17` (the χ₃ tail): pruning loses no pair with
//! `P > 1e-6` (a test checks it against all pairs).
//!
//! **Connectivity** is not a function of the link probabilities alone (links that share a
//! node are dependent), so it is estimated by drawing node positions (nodes independent, as
//! in the link probabilities) and shadowing (pairs independent), seeded, and counting the
//! draws whose graph is connected; its standard error is `√(p(1 − p)/draws)`.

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
/// 8 σ of favourable shadowing.
pub fn model_reach(model: &LinkModel) -> f64 {
    match model {
        LinkModel::Disk { range } => *range,
        LinkModel::PathLoss(p) => p.range_at(-8.0 * p.shadowing),
    }
}

/// Candidate pairs `(a, b)`, `a < b`, of nodes within `reach` of each other by their means
/// (a superset: adjacent grid cubes).
pub fn candidate_pairs(nodes: &[NodeForecast], reach: f64) -> Vec<(usize, usize)> {
    let cell = |p: &Vector3<f64>| {
        [
            (p.x / reach).floor() as i64,
            (p.y / reach).floor() as i64,
            (p.z / reach).floor() as i64,
        ]
    };
    let mut grid: HashMap<[i64; 3], Vec<usize>> = HashMap::new();
    for (i, n) in nodes.iter().enumerate() {
        grid.entry(cell(&n.mean)).or_default().push(i);
    }
    let mut pairs = Vec::new();
    for (i, n) in nodes.iter().enumerate() {
        let c = cell(&n.mean);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    if let Some(others) = grid.get(&[c[0] + dx, c[1] + dy, c[2] + dz]) {
                        for &j in others {
                            if j > i && (nodes[j].mean - n.mean).norm() <= reach {
                                pairs.push((i, j));
                            }
                        }
                    }
                }
            }
        }
    }
    pairs.sort_unstable();
    pairs
}

/// The largest standard deviation of a covariance (the square root of its largest
/// eigenvalue, bounded above by the trace).
fn largest_sd(cov: &Matrix3<f64>) -> f64 {
    cov.symmetric_eigenvalues().max().max(0.0).sqrt()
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
    let spread = nodes.iter().map(|n| largest_sd(&n.cov)).fold(0.0, f64::max);
    // A pair's separation spread is at most √2 times the largest node spread.
    let reach = model_reach(model) + 9.0 * std::f64::consts::SQRT_2 * spread;
    let pairs = candidate_pairs(nodes, reach.max(f64::MIN_POSITIVE));
    let mut links = Vec::new();
    let mut expected_degree = vec![0.0; nodes.len()];
    for &(a, b) in &pairs {
        let mean = nodes[a].mean - nodes[b].mean;
        let cov = nodes[a].cov + nodes[b].cov;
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

/// `P(connected)` by joint draws of positions and shadowing over the listed links (a link not
/// listed has `P ≤ 1e-6` and is taken as down).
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
    if draws == 0 {
        return f64::NAN;
    }
    let factors: Vec<Matrix3<f64>> = nodes
        .iter()
        .map(|n| {
            let sym = 0.5 * (n.cov + n.cov.transpose()) + Matrix3::identity() * 1e-12;
            sym.cholesky().map(|c| c.l()).unwrap_or_else(|| {
                Matrix3::from_diagonal(&n.cov.diagonal().map(|v| v.max(0.0).sqrt()))
            })
        })
        .collect();
    let mut positions = vec![Vector3::zeros(); nodes.len()];
    let mut up = Vec::with_capacity(links.len());
    let mut connected = 0usize;
    for _ in 0..draws {
        for (p, (n, l)) in positions.iter_mut().zip(nodes.iter().zip(&factors)) {
            let z = Vector3::from_fn(|_, _| StandardNormal.sample(rng));
            *p = n.mean + l * z;
        }
        up.clear();
        for link in links {
            let distance = (positions[link.a] - positions[link.b]).norm();
            let range = match model {
                LinkModel::Disk { range } => *range,
                LinkModel::PathLoss(p) => {
                    let x: f64 = StandardNormal.sample(rng);
                    p.range_at(p.shadowing * x)
                }
            };
            if distance <= range {
                up.push((link.a, link.b));
            }
        }
        if components(nodes.len(), &up).len() == 1 {
            connected += 1;
        }
    }
    connected as f64 / draws as f64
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
    /// such a probability is listed, with the same probability.
    #[test]
    fn pruning_loses_no_likely_pair() {
        let nodes = swarm(150, 3);
        let model = LinkModel::Disk { range: 300.0 };
        let q = LinkQuadrature::new();
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let g = predicted_graph(&nodes, &model, &q, 10, &mut rng);
        let mut all = 0;
        for a in 0..nodes.len() {
            for b in a + 1..nodes.len() {
                let p = q.disk(
                    &(nodes[a].mean - nodes[b].mean),
                    &(nodes[a].cov + nodes[b].cov),
                    300.0,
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
        assert!(
            g.pairs_evaluated < nodes.len() * (nodes.len() - 1) / 2 / 4,
            "{}",
            g.pairs_evaluated
        );
    }

    /// Three nodes 100 m apart in a line with a 150 m range: the joint draws find the
    /// connectivity that a direct simulation of the three positions finds (connected when at
    /// least two of the three links hold), within both standard errors.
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
        let mut rng = ChaCha8Rng::seed_from_u64(99);
        let mut direct = 0usize;
        for _ in 0..draws {
            let p: Vec<Vector3<f64>> = nodes
                .iter()
                .map(|n| {
                    let sd = n.cov[(0, 0)].sqrt();
                    n.mean
                        + Vector3::from_fn(|_, _| {
                            sd * Distribution::<f64>::sample(&StandardNormal, &mut rng)
                        })
                })
                .collect();
            let up = [(0, 1), (0, 2), (1, 2)]
                .iter()
                .filter(|&&(a, b)| (p[a] - p[b]).norm() <= 150.0)
                .count();
            if up >= 2 {
                direct += 1;
            }
        }
        let d = direct as f64 / draws as f64;
        let se = (2.0 * d * (1.0 - d) / draws as f64).sqrt().max(1e-4);
        assert!(
            (g.connected - d).abs() < 4.5 * se,
            "{} against {d}",
            g.connected
        );
        let far = [node(0.0, 1.0), node(1000.0, 1.0)];
        let g = predicted_graph(&far, &model, &q, 100, &mut rng);
        assert!(g.links.is_empty());
        assert_eq!(g.components.len(), 2);
        assert_eq!(g.connected, 0.0);
    }
}
