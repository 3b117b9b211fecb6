//! The predicted neighbour graph of 1,000 live tracks at four horizons (1, 5, 10, 30 s), one
//! thread: 1,000 nodes spread over 10 km × 10 km × 50–300 m at 5–30 m/s, each a filtered
//! state (25 m² a position coordinate, 4 m²/s² a velocity coordinate; or 400 m² vertically,
//! an altitude known to 20 m) predicted by the paper's model; a disk of 1 km and a path-loss
//! model of 1 km median range (n = 3, σ = 4 dB; at one horizon, its 200,000 links within
//! `P > 1e-6` each a 3D quadrature), 1,000 connectivity draws. Beside it, the link
//! probabilities at 10 s by the disk rule alone against the rules `disk` picks.
use criterion::{criterion_group, criterion_main, Criterion};
use jmpp_core::filter::kalman::Gaussian;
use jmpp_core::model::linear::LinearModel;
use jmpp_core::topology::forecast::{position_of, predict_to};
use jmpp_core::topology::link_model::{LinkModel, PathLoss};
use jmpp_core::topology::link_probability::LinkQuadrature;
use jmpp_core::topology::neighbour_graph::{
    candidate_pairs, model_reach, predicted_graph, NodeForecast,
};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const HORIZONS: [f64; 4] = [1.0, 5.0, 10.0, 30.0];

fn forecasts(vertical: f64) -> Vec<Vec<NodeForecast>> {
    let model = LinearModel::paper(1.0);
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let states: Vec<Gaussian> = (0..1000)
        .map(|_| {
            let mut g = Gaussian {
                mean: Default::default(),
                cov: Default::default(),
            };
            let speed = rng.gen_range(5.0..30.0);
            let heading: f64 = rng.gen_range(0.0..std::f64::consts::TAU);
            let values = [
                rng.gen_range(0.0..10_000.0),
                rng.gen_range(0.0..10_000.0),
                rng.gen_range(50.0..300.0),
                speed * heading.cos(),
                speed * heading.sin(),
                rng.gen_range(-1.0..1.0),
            ];
            for (k, v) in values.iter().enumerate() {
                g.mean[k] = *v;
                g.cov[(k, k)] = match k {
                    0 | 1 => 25.0,
                    2 => vertical,
                    _ => 4.0,
                };
            }
            g
        })
        .collect();
    HORIZONS
        .iter()
        .map(|&h| {
            states
                .iter()
                .map(|g| position_of(&predict_to(&model, g, 0.0, h)))
                .collect()
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let at = forecasts(25.0);
    let tall = forecasts(400.0);
    let q = LinkQuadrature::new();
    let disk = LinkModel::Disk { range: 1000.0 };
    let path_loss = LinkModel::PathLoss(PathLoss {
        transmit_power: 30.0,
        noise_power: -101.0,
        snr_min: 1.0,
        reference_loss: 40.0,
        reference_distance: 1.0,
        exponent: 3.0,
        shadowing: 4.0,
    });
    for (h, (nodes, tall)) in HORIZONS.iter().zip(at.iter().zip(&tall)) {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let g = predicted_graph(nodes, &disk, &q, 1000, &mut rng);
        let t = predicted_graph(tall, &disk, &q, 1000, &mut rng);
        let p = predicted_graph(nodes, &path_loss, &q, 1000, &mut rng);
        eprintln!(
            "h = {h} s: disk {} pairs evaluated, {} links, P(connected) {}; vertical 20 m {} links; path loss {} pairs, {} links, P(connected) {}",
            g.pairs_evaluated,
            g.links.len(),
            g.connected,
            t.links.len(),
            p.pairs_evaluated,
            p.links.len(),
            p.connected
        );
    }
    let graphs = |nodes: &[Vec<NodeForecast>], model: &LinkModel| {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        for n in nodes {
            predicted_graph(n, model, &q, 1000, &mut rng);
        }
    };
    let mut g = c.benchmark_group("topology_1000_nodes_4_horizons");
    g.sample_size(10);
    g.bench_function("disk_1km", |b| b.iter(|| graphs(&at, &disk)));
    g.bench_function("disk_1km_vertical_sd_20m", |b| {
        b.iter(|| graphs(&tall, &disk))
    });
    g.finish();
    let mut g = c.benchmark_group("topology_1000_nodes_1_horizon");
    g.sample_size(10);
    g.bench_function("path_loss_1km_median_at_1s", |b| {
        b.iter(|| graphs(&at[..1], &path_loss))
    });
    g.finish();
    let mut g = c.benchmark_group("topology_1000_nodes_links_at_10s");
    g.sample_size(10);
    let links = |rule: &dyn Fn(&NodeForecast, &NodeForecast) -> f64, nodes: &[NodeForecast]| {
        candidate_pairs(nodes, model_reach(&disk))
            .into_iter()
            .map(|(a, c)| rule(&nodes[a], &nodes[c]))
            .sum::<f64>()
    };
    for (name, nodes) in [("isotropic", &at[2]), ("vertical_sd_20m", &tall[2])] {
        g.bench_function(format!("{name}_disk"), |b| {
            b.iter(|| {
                links(
                    &|a, c| q.disk(&(a.mean - c.mean), &(a.cov + c.cov), 1000.0),
                    nodes,
                )
            })
        });
        g.bench_function(format!("{name}_disk_rule_alone"), |b| {
            b.iter(|| {
                links(
                    &|a, c| q.disk_reference(&(a.mean - c.mean), &(a.cov + c.cov), 1000.0),
                    nodes,
                )
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
