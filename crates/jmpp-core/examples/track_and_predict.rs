//! Simulate one object of each Table 1 class with 30% of observations missing, filter it, and
//! predict 5 s ahead from the last estimate with a 95% position interval per axis.
//!
//! `cargo run --release -p jmpp-core --example track_and_predict`

use jmpp_core::filter::kalman::{Filter, KalmanFilter};
use jmpp_core::filter::tracking::{predict_ahead, run_track};
use jmpp_core::model::linear::LinearModel;
use jmpp_core::sim::simulation::{simulate_track, Scenario};

fn main() {
    let mut scenario = Scenario::paper();
    scenario.observation_rate = 0.7;
    let model = LinearModel::paper(10.0);
    let KalmanFilter::Axis(filter) = KalmanFilter::for_model(model) else {
        unreachable!("the paper's model is axis-separable")
    };
    for class in 0..scenario.classes.len() {
        let id = class * 100;
        let track = simulate_track(&scenario, class, id, 42);
        let mut last = None;
        run_track(&filter, &track.rows, |k, s| last = Some((k, *s)));
        let (k, state) = last.expect("at least one observation");
        let mut ahead = Vec::new();
        predict_ahead(&filter, &state, scenario.dt, 5, &mut ahead);
        let p = ahead.last().unwrap();
        let truth_now = track.truth[k];
        println!(
            "{}: last estimate at t = {} s: ({:.1}, {:.1}, {:.1}) m (truth ({:.1}, {:.1}, {:.1}))",
            scenario.classes[class].name,
            track.rows[k].t,
            filter.gaussian(&state).mean[0],
            filter.gaussian(&state).mean[1],
            filter.gaussian(&state).mean[2],
            truth_now[0],
            truth_now[1],
            truth_now[2]
        );
        println!(
            "   in 5 s: ({:.1} ± {:.1}, {:.1} ± {:.1}, {:.1} ± {:.1}) m (95%)",
            p.mean[0],
            1.96 * p.cov[(0, 0)].sqrt(),
            p.mean[1],
            1.96 * p.cov[(1, 1)].sqrt(),
            p.mean[2],
            1.96 * p.cov[(2, 2)].sqrt()
        );
    }
}
