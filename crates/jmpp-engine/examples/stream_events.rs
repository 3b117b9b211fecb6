//! The streaming engine on a simulated sky: two objects of each Table 1 class, their
//! observations interleaved in time and shuffled within windows of 2 s (so that a track's rows arrive out of order),
//! pushed one at a time through a 2 s reorder window with 5-step predictions and the paper's
//! class library. Prints how many events of each kind came out, and each track's last class
//! posterior against its true class.
//!
//! `cargo run --release -p jmpp-engine --example stream_events`

use jmpp_core::classify::online::online_settings;
use jmpp_core::classify::scorer::ClassLibrary;
use jmpp_core::filter::kalman::AxisKalman;
use jmpp_core::model::linear::LinearModel;
use jmpp_core::model::observation::Observation;
use jmpp_core::sim::calibration::calibrate_noise;
use jmpp_core::sim::simulation::{simulate, Scenario};
use jmpp_engine::{Engine, EngineSettings, EventBody, PredictionSettings};
use rand::seq::SliceRandom;
use rand::SeedableRng;
use std::collections::BTreeMap;

fn main() {
    let mut scenario = Scenario::paper();
    scenario.steps = 300;
    for c in &mut scenario.classes {
        c.objects = 2;
    }
    let objects = simulate(&scenario, 1).unwrap();
    let model = LinearModel::paper(10.0);
    let noise = calibrate_noise(&scenario, &model, false, 20, 7);
    let settings = EngineSettings {
        max_delay: 2.0,
        prediction: Some(PredictionSettings {
            step: 1.0,
            steps: 5,
        }),
        profiling: Some(online_settings(noise, 60.0, scenario.dt)),
        library: Some(ClassLibrary::from_scenario(&scenario)),
        ..EngineSettings::new(model)
    };
    let mut engine = Engine::new(AxisKalman::new(model).unwrap(), settings).unwrap();

    // Arrival order: by time, tracks interleaved, shuffled within windows of 2 s.
    let mut arrivals: Vec<(String, Observation)> = objects
        .iter()
        .flat_map(|o| o.rows.iter().map(move |r| (o.id.to_string(), *r)))
        .collect();
    arrivals.sort_by(|a, b| a.1.t.total_cmp(&b.1.t));
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    for window in arrivals.chunk_by_mut(|a, b| (a.1.t / 2.0).floor() == (b.1.t / 2.0).floor()) {
        window.shuffle(&mut rng);
    }

    let mut events = Vec::new();
    let mut kinds: BTreeMap<&str, usize> = BTreeMap::new();
    let mut last_class: BTreeMap<String, (Option<String>, Vec<f64>)> = BTreeMap::new();
    let mut count = |events: &mut Vec<jmpp_engine::Event>| {
        for e in events.drain(..) {
            let kind = match &e.body {
                EventBody::State(_) => "state",
                EventBody::Prediction(_) => "prediction",
                EventBody::Profile(_) => "profile",
                EventBody::Class(c) => {
                    last_class.insert(
                        c.name.track.to_string(),
                        (c.class.clone(), c.posterior.clone()),
                    );
                    "class"
                }
                EventBody::ClassBirth(_) => "class_birth",
                EventBody::ClassDeath(_) => "class_death",
                EventBody::TrackEnd(_) => "track_end",
                EventBody::Stats(_) => "stats",
                EventBody::LinkUp(_) => "link_up",
                EventBody::LinkBreakPredicted(_) => "link_break_predicted",
                EventBody::LinkDown(_) => "link_down",
            };
            *kinds.entry(kind).or_default() += 1;
        }
    };
    for (track, row) in &arrivals {
        engine.push("sim", track, row, &mut events);
        count(&mut events);
    }
    engine.finish(&mut events);
    count(&mut events);

    println!("{} observations pushed; events by kind:", arrivals.len());
    for (k, n) in &kinds {
        println!("  {k:<11} {n}");
    }
    println!("track  true class  last posterior (class 1, 2, 3)  class");
    for o in &objects {
        let (class, posterior) = &last_class[&o.id.to_string()];
        let p: Vec<String> = posterior.iter().map(|p| format!("{p:.3}")).collect();
        println!(
            "{:>5}  {:<10}  {:<30}  {}",
            o.id,
            scenario.classes[o.class].name,
            p.join(", "),
            class.as_deref().unwrap_or("-")
        );
    }
    let stats = engine.stats();
    println!(
        "late {}, states {}, live tracks at the end {}",
        stats.late, stats.states, stats.live_tracks
    );
}
