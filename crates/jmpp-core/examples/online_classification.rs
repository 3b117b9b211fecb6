//! Classify movers online, segment by segment, as their observations arrive: three objects of
//! each Table 1 class, observations interleaved, fed one at a time to the online profiler; at
//! the end of every 60 s segment each object's class posterior is computed from its history
//! so far, by the class-marginal likelihood of its heading changes on the grid (the running
//! grid likelihood integrated against each class's prior).
//!
//! `cargo run --release -p jmpp-core --example online_classification`

use jmpp_core::classify::scorer::{argmax, posterior};
use jmpp_core::filter::tracking::predictor_for;
use jmpp_core::model::linear::LinearModel;
use jmpp_core::profile::fit::FitOptions;
use jmpp_core::profile::online::{OnlineProfiler, OnlineSettings};
use jmpp_core::profile::posterior::{PriorOnGrid, SampleDensity};
use jmpp_core::sim::calibration::calibrate_noise;
use jmpp_core::sim::simulation::{simulate_track, Scenario};

fn main() {
    let mut scenario = Scenario::paper();
    scenario.steps = 241;
    let model = LinearModel::paper(10.0);
    // The acceleration estimates' noise, calibrated on pulse-free tracks like these.
    let noise = calibrate_noise(&scenario, &model, false, 20, 7);
    let settings = OnlineSettings {
        segment_duration: 60.0,
        noise,
        fit: FitOptions::default(),
        grid_laws: SampleDensity::channel_laws(scenario.dt).map(Some),
        grid_pulse_means: false,
    };
    let mut profiler = OnlineProfiler::new(predictor_for(&model), settings);
    // Each class's heading prior on the grid.
    let priors: Vec<PriorOnGrid> = scenario
        .classes
        .iter()
        .map(|c| PriorOnGrid::new(&c.prior.heading, scenario.gamma))
        .collect();
    let tracks: Vec<_> = (0..scenario.classes.len())
        .flat_map(|class| (0..3).map(move |k| (class, class * 100 + k)))
        .map(|(class, id)| simulate_track(&scenario, class, id, 42))
        .collect();
    // Row k of every track, then row k + 1: observations in the order they arrive.
    for k in 0..scenario.steps {
        for t in &tracks {
            let Some(update) = profiler.push(&t.id, &t.rows[k]) else {
                continue;
            };
            let Some(grid) = profiler.heading_grid(&t.id) else {
                continue;
            };
            let ln: Vec<f64> = priors.iter().map(|p| grid.ln_marginal(p)).collect();
            let p = posterior(&ln);
            let c = argmax(&p);
            println!(
                "t = {:>3} s  object {:>3} ({})  segment {}:  {} (P = {:.3})",
                t.rows[k].t,
                t.id,
                scenario.classes[t.class].name,
                update.segment,
                scenario.classes[c].name,
                p[c]
            );
        }
    }
}
