//! The engine against the batch code it must agree with, and under messy arrivals.

use jmpp_core::classify::online::online_settings;
use jmpp_core::classify::scorer::ClassLibrary;
use jmpp_core::filter::kalman::{AxisKalman, Filter};
use jmpp_core::filter::track_cleaning::{clean_track, CleaningSettings};
use jmpp_core::filter::tracking::filter_track;
use jmpp_core::model::linear::LinearModel;
use jmpp_core::model::observation::{Measurement, Observation, Track};
use jmpp_core::sim::calibration::calibrate_noise;
use jmpp_core::sim::simulation::{simulate, Scenario};
use jmpp_engine::event::{EndReason, Estimate};
use jmpp_engine::{Engine, EngineSettings, EngineState, Event, EventBody};
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn tracks(seed: u64, steps: usize, per_class: usize) -> (Scenario, Vec<Track>) {
    let mut scenario = Scenario::paper();
    scenario.steps = steps;
    for c in &mut scenario.classes {
        c.objects = per_class;
    }
    let tracks = simulate(&scenario, seed)
        .unwrap()
        .into_iter()
        .map(|t| Track {
            id: t.id.to_string(),
            rows: t.rows,
            attributes: Vec::new(),
            frame_origin: None,
        })
        .collect();
    (scenario, tracks)
}

/// Every row of every track in time order, tracks interleaved (ties in track order).
fn arrivals(tracks: &[Track]) -> Vec<(usize, Observation)> {
    let mut all: Vec<(usize, Observation)> = tracks
        .iter()
        .enumerate()
        .flat_map(|(i, t)| t.rows.iter().map(move |r| (i, *r)))
        .collect();
    all.sort_by(|a, b| a.1.t.total_cmp(&b.1.t));
    all
}

fn run(
    engine: &mut Engine<AxisKalman>,
    tracks: &[Track],
    rows: &[(usize, Observation)],
) -> Vec<Event> {
    let mut out = Vec::new();
    for (i, r) in rows {
        engine.push("sim", &tracks[*i].id, r, &mut out);
    }
    engine.finish(&mut out);
    out
}

fn states_of(events: &[Event], track: &str) -> Vec<(f64, Estimate)> {
    events
        .iter()
        .filter_map(|e| match &e.body {
            EventBody::State(s) if &*s.name.track == track => Some((e.t, s.estimate)),
            _ => None,
        })
        .collect()
}

/// The engine's states are the batch filter's (`jmpp track`'s code), bit for bit, whatever the
/// interleaving of tracks.
#[test]
fn states_equal_the_batch_filter_exactly() {
    let (_, tracks) = tracks(3, 120, 3);
    let model = LinearModel::paper(10.0);
    let filter = AxisKalman::new(model).unwrap();
    let mut engine = Engine::new(filter, EngineSettings::new(model)).unwrap();
    let events = run(&mut engine, &tracks, &arrivals(&tracks));
    for t in &tracks {
        let (pieces, _) = clean_track(&t.rows, &CleaningSettings::default());
        let batch = filter_track(&filter, &pieces[0]);
        let got = states_of(&events, &t.id);
        assert_eq!(got.len(), batch.len());
        for ((t_got, e), (i, g)) in got.iter().zip(&batch) {
            assert_eq!(*t_got, pieces[0][*i].t);
            assert_eq!(*e, Estimate::from(&filter.gaussian(&filter_state(g))));
        }
    }
}

/// A Gaussian is its own axis state's Gaussian (for comparison through one conversion).
fn filter_state(g: &jmpp_core::filter::kalman::Gaussian) -> jmpp_core::filter::kalman::AxisState {
    let mut s = jmpp_core::filter::kalman::AxisState {
        mean: [0.0; 6],
        cov: [[0.0; 3]; 3],
    };
    for a in 0..3 {
        s.mean[a] = g.mean[a];
        s.mean[a + 3] = g.mean[a + 3];
        s.cov[a] = [g.cov[(a, a)], g.cov[(a, a + 3)], g.cov[(a + 3, a + 3)]];
    }
    s
}

/// Rows shuffled within the reorder window give the in-order states; rows later than the
/// window are counted as late and leave the others' states alone when they are missing rows.
#[test]
fn the_reorder_window_restores_time_order_and_counts_what_is_later() {
    let (_, tracks) = tracks(5, 80, 2);
    let model = LinearModel::paper(10.0);
    let filter = AxisKalman::new(model).unwrap();
    let in_order = arrivals(&tracks);
    let reference = run(
        &mut Engine::new(filter, EngineSettings::new(model)).unwrap(),
        &tracks,
        &in_order,
    );
    // Each row delayed by a random 0–1.9 s (rows are 1 s apart): arrival order differs.
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let mut delayed: Vec<(f64, (usize, Observation))> = in_order
        .iter()
        .map(|a| (a.1.t + rng.gen_range(0.0..1.9), *a))
        .collect();
    delayed.sort_by(|a, b| a.0.total_cmp(&b.0));
    let shuffled: Vec<_> = delayed.into_iter().map(|d| d.1).collect();
    assert_ne!(shuffled, in_order);
    let settings = EngineSettings {
        max_delay: 2.0,
        ..EngineSettings::new(model)
    };
    let mut engine = Engine::new(filter, settings).unwrap();
    let got = run(&mut engine, &tracks, &shuffled);
    for t in &tracks {
        assert_eq!(states_of(&got, &t.id), states_of(&reference, &t.id));
    }
    assert_eq!(engine.stats().late, 0);
    // Without a window the same arrivals have late rows, counted, and no state goes back.
    let mut engine = Engine::new(filter, EngineSettings::new(model)).unwrap();
    let got = run(&mut engine, &tracks, &shuffled);
    let stats = engine.stats();
    assert!(stats.late > 0);
    let states: usize = tracks.iter().map(|t| states_of(&got, &t.id).len()).sum();
    assert_eq!(states as u64 + stats.late, stats.observations);
}

/// Duplicates are dropped and counted; a silent track ends after the timeout and frees its
/// slot; beyond the live-track bound the longest silent is evicted.
#[test]
fn duplicates_idle_tracks_and_the_track_bound_are_counted() {
    let model = LinearModel::paper(10.0);
    let filter = AxisKalman::new(model).unwrap();
    let settings = EngineSettings {
        idle_timeout: 10.0,
        max_tracks: 2,
        ..EngineSettings::new(model)
    };
    let mut engine = Engine::new(filter, settings).unwrap();
    let at = |t: f64, x: f64| Observation {
        t,
        measurement: Some(Measurement::full(x, 0.0, 0.0)),
    };
    let mut out = Vec::new();
    engine.push("s", "a", &at(0.0, 0.0), &mut out);
    engine.push("s", "a", &at(0.0, 0.0), &mut out); // exact duplicate
    engine.push("s", "a", &at(0.0, 1.0), &mut out); // duplicate time
    engine.push("s", "b", &at(1.0, 0.0), &mut out);
    engine.push("s", "c", &at(2.0, 0.0), &mut out); // evicts a (silent since 0)
    for k in 3..30 {
        engine.push("s", "c", &at(k as f64, k as f64), &mut out); // b goes idle
    }
    let s = engine.stats();
    assert_eq!((s.exact_duplicates, s.duplicate_times), (1, 1));
    assert_eq!((s.tracks_evicted, s.tracks_idle, s.live_tracks), (1, 1, 1));
    let ends: Vec<(String, EndReason)> = out
        .iter()
        .filter_map(|e| match &e.body {
            EventBody::TrackEnd(t) => Some((t.name.track.to_string(), t.reason)),
            _ => None,
        })
        .collect();
    assert_eq!(
        ends,
        [
            ("a".into(), EndReason::Evicted),
            ("b".into(), EndReason::Idle)
        ]
    );
    // Sequence numbers are consecutive.
    for (k, e) in out.iter().enumerate() {
        assert_eq!(e.seq, k as u64);
    }
}

/// A checkpoint taken half-way (serialised, read back) resumes to exactly the events of an
/// uninterrupted run, with profiling, a class library, a reorder window and predictions on.
#[test]
fn a_resumed_checkpoint_gives_the_uninterrupted_events() {
    let (scenario, tracks) = tracks(11, 200, 2);
    let model = LinearModel::paper(10.0);
    let filter = AxisKalman::new(model).unwrap();
    let noise = calibrate_noise(&scenario, &model, false, 10, 1);
    let settings = EngineSettings {
        max_delay: 1.5,
        stats_every: Some(50.0),
        prediction: Some(jmpp_engine::PredictionSettings {
            step: 1.0,
            steps: 3,
        }),
        profiling: Some(online_settings(noise, 60.0, scenario.dt)),
        library: Some(ClassLibrary::from_scenario(&scenario)),
        ..EngineSettings::new(model)
    };
    let mut rows = arrivals(&tracks);
    // Some disorder within the window.
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    for chunk in rows.chunks_mut(4) {
        chunk.shuffle(&mut rng);
    }
    let whole = run(
        &mut Engine::new(filter, settings.clone()).unwrap(),
        &tracks,
        &rows,
    );
    assert!(whole
        .iter()
        .any(|e| matches!(&e.body, EventBody::Class(c) if c.class.is_some())));
    let half = rows.len() / 2;
    let mut engine = Engine::new(filter, settings).unwrap();
    let mut first = Vec::new();
    for (i, r) in &rows[..half] {
        engine.push("sim", &tracks[*i].id, r, &mut first);
    }
    let mut bytes = Vec::new();
    ciborium::into_writer(&engine.state(), &mut bytes).unwrap();
    drop(engine);
    let state: EngineState<_> = ciborium::from_reader(bytes.as_slice()).unwrap();
    let mut resumed = Engine::from_state(filter, state);
    let rest = run(&mut resumed, &tracks, &rows[half..]);
    assert_eq!(first.len() + rest.len(), whole.len());
    assert_eq!(&whole[first.len()..], &rest[..]);
    // And as JSON lines, byte for byte.
    let line = |e: &Event| serde_json::to_string(e).unwrap();
    for (a, b) in whole[first.len()..].iter().zip(&rest) {
        assert_eq!(line(a), line(b));
    }
}

/// Observations with a non-finite time or coordinate are counted, not filtered.
#[test]
fn non_finite_observations_are_counted() {
    let model = LinearModel::paper(10.0);
    let mut engine =
        Engine::new(AxisKalman::new(model).unwrap(), EngineSettings::new(model)).unwrap();
    let mut out = Vec::new();
    for (t, x) in [(f64::NAN, 0.0), (0.0, f64::INFINITY), (1.0, 1.0)] {
        let row = Observation {
            t,
            measurement: Some(Measurement::full(x, 0.0, 0.0)),
        };
        engine.push("s", "a", &row, &mut out);
    }
    let s = engine.stats();
    assert_eq!((s.observations, s.non_finite, s.states), (3, 2, 1));
}

/// Two tracks 10 m apart at t = 0, parting at 10 m/s along x, and a third 50 km away, under a
/// 300 m disk: the link comes up at the first round and no link reaches the far track; its
/// break is predicted before it happens, for about the time the distance reaches the range
/// (t = 29); it goes down at 29 ± 1.5 s; a resumed checkpoint gives the same events.
#[test]
fn a_parting_pair_comes_up_is_predicted_to_break_and_goes_down() {
    let model = LinearModel::paper(1.0);
    let filter = AxisKalman::new(model).unwrap();
    let settings = EngineSettings {
        topology: Some(jmpp_engine::TopologySettings {
            link: jmpp_core::topology::link_model::LinkModel::Disk { range: 300.0 },
            every: 1.0,
            horizon: 10.0,
        }),
        ..EngineSettings::new(model)
    };
    let tracks: Vec<Track> = ["a", "b", "far"]
        .iter()
        .map(|id| Track {
            id: id.to_string(),
            rows: Vec::new(),
            attributes: Vec::new(),
            frame_origin: None,
        })
        .collect();
    let mut rows = Vec::new();
    for k in 0..60 {
        let t = k as f64;
        for (i, x) in [-5.0 - 5.0 * t, 5.0 + 5.0 * t, 50_000.0]
            .into_iter()
            .enumerate()
        {
            rows.push((
                i,
                Observation {
                    t,
                    measurement: Some(Measurement::full(x, 0.0, 100.0)),
                },
            ));
        }
    }
    let mut engine = Engine::new(filter, settings.clone()).unwrap();
    let events = run(&mut engine, &tracks, &rows);
    let links: Vec<(f64, &EventBody)> = events
        .iter()
        .filter(|e| {
            matches!(
                e.body,
                EventBody::LinkUp(_) | EventBody::LinkDown(_) | EventBody::LinkBreakPredicted(_)
            )
        })
        .map(|e| (e.t, &e.body))
        .collect();
    for (_, body) in &links {
        let (EventBody::LinkUp(l) | EventBody::LinkDown(l) | EventBody::LinkBreakPredicted(l)) =
            body
        else {
            unreachable!()
        };
        assert_eq!((&*l.a.track, &*l.b.track), ("a", "b"));
    }
    assert!(
        matches!(links[0], (t, EventBody::LinkUp(_)) if t <= 1.0),
        "{links:?}"
    );
    let (down, _) = *links.last().unwrap();
    assert!(matches!(links.last().unwrap().1, EventBody::LinkDown(_)));
    assert!((down - 29.0).abs() <= 1.5, "down at {down}");
    let last_break = links
        .iter()
        .rev()
        .find_map(|(t, b)| match b {
            EventBody::LinkBreakPredicted(l) => Some(t + l.break_in_s.unwrap()),
            _ => None,
        })
        .expect("a predicted break");
    assert!(
        (last_break - 29.0).abs() <= 2.0,
        "predicted for {last_break}"
    );
    // Resume from a checkpoint halfway: the same events after it.
    let mut first = Engine::new(filter, settings).unwrap();
    let mut out = Vec::new();
    let half = rows.len() / 2;
    for (i, r) in &rows[..half] {
        first.push("sim", &tracks[*i].id, r, &mut out);
    }
    let state = serde_json::to_string(&first.state()).unwrap();
    let mut resumed: Engine<AxisKalman> =
        Engine::from_state(filter, serde_json::from_str(&state).unwrap());
    let mut rest = Vec::new();
    for (i, r) in &rows[half..] {
        resumed.push("sim", &tracks[*i].id, r, &mut rest);
    }
    resumed.finish(&mut rest);
    out.extend(rest);
    assert_eq!(out, events);
}
