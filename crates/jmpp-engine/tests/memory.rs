//! Memory per live track: a counting global allocator measures the heap the engine holds
//! (net of frees) for 10,000 live tracks of an ADS-B-like feed (ICAO hex ids, one source),
//! with states and 5-step predictions, after their rows have been filtered.

use jmpp_core::filter::kalman::{AxisKalman, Filter};
use jmpp_core::model::linear::LinearModel;
use jmpp_core::model::observation::{Measurement, Observation};
use jmpp_engine::{Engine, EngineSettings, Event, PredictionSettings};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicIsize, Ordering};

struct Counting;

static LIVE_BYTES: AtomicIsize = AtomicIsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        LIVE_BYTES.fetch_add(layout.size() as isize, Ordering::Relaxed);
        System.alloc(layout)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        LIVE_BYTES.fetch_sub(layout.size() as isize, Ordering::Relaxed);
        System.dealloc(ptr, layout)
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Heap bytes per live track, net of what the engine holds with no tracks.
fn bytes_per_track(settings: EngineSettings, tracks: usize) -> f64 {
    let model = settings.model;
    let filter = AxisKalman::new(model).unwrap();
    let mut events: Vec<Event> = Vec::with_capacity(64);
    let ids: Vec<String> = (0..tracks)
        .map(|i| format!("{:06x}", 0x400000 + i))
        .collect();
    let before = LIVE_BYTES.load(Ordering::Relaxed);
    let mut engine = Engine::new(filter, settings).unwrap();
    for step in 0..20 {
        for (i, id) in ids.iter().enumerate() {
            let t = step as f64 + i as f64 * 1e-6;
            let row = Observation {
                t,
                measurement: Some(Measurement::full(100.0 * t, i as f64, 1000.0)),
            };
            engine.push("tcp://127.0.0.1:30005", id, &row, &mut events);
            events.clear();
        }
    }
    assert_eq!(engine.stats().live_tracks, tracks as u64);
    let held = LIVE_BYTES.load(Ordering::Relaxed) - before;
    drop(engine);
    held as f64 / tracks as f64
}

#[test]
fn a_live_track_takes_at_most_two_kilobytes() {
    let mut settings = EngineSettings::new(LinearModel::paper(10.0));
    settings.prediction = Some(PredictionSettings {
        step: 1.0,
        steps: 5,
    });
    let per_track = bytes_per_track(settings, 10_000);
    println!(
        "{per_track:.0} bytes per live track (states, 5-step predictions; {} bytes of it the \
         track's slot)",
        jmpp_engine::engine::live_track_bytes::<<AxisKalman as Filter>::State>()
    );
    assert!(per_track <= 2048.0, "{per_track} bytes per live track");
}
