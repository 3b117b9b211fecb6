//! `jmpp profile --online T`: the tracks replayed in arrival order through the streaming
//! engine (`jmpp-engine`) with profiling and the class library on; each closed segment's
//! `profile` and `class` events as one CSV row, and a summary per class.

use crate::wording::counted;
use jmpp_args::output::{create_file, print_json, Format};
use jmpp_core::classify::online::online_settings;
use jmpp_core::classify::recorded::SamplingKey;
use jmpp_core::classify::scorer::ClassLibrary;
use jmpp_core::filter::track_cleaning::{CleaningSettings, RepeatedPositions};
use jmpp_core::filter::tracking::predictor_for;
use jmpp_core::model::linear::LinearModel;
use jmpp_core::model::observation::Track;
use jmpp_core::profile::online::OnlineSettings;
use jmpp_core::sim::calibration::calibrate;
use jmpp_engine::{Engine, EngineSettings, EventBody};
use jmpp_io::sink::{EventSink, SegmentCsv, SegmentEvent};
use jmpp_io::source::TrackReplay;
use std::collections::HashSet;
use std::path::Path;

/// How to replay.
pub struct Replay<'a> {
    /// Step 1's model.
    pub model: &'a LinearModel,
    /// The classes.
    pub library: &'a ClassLibrary,
    /// Segment duration T (s).
    pub segment_duration: f64,
    /// Seed of the calibrations.
    pub seed: u64,
}

/// Profiling settings at the sampling of each of `tracks`, one per [`SamplingKey`] present
/// (the calibration `jmpp profile` makes for it): a replayed track is profiled at its own
/// sampling, whatever else is replayed with it.
pub(crate) fn profiling_by_sampling(
    tracks: &[Track],
    model: &LinearModel,
    library: &ClassLibrary,
    segment_duration: f64,
    seed: u64,
) -> anyhow::Result<Vec<(SamplingKey, OnlineSettings)>> {
    let mut keys: Vec<SamplingKey> = tracks.iter().map(SamplingKey::of).collect();
    keys.sort();
    keys.dedup();
    keys.into_iter()
        .map(|key| {
            let scenario = key.scenario(model, library)?;
            let noise = calibrate(&scenario, model, false, seed);
            Ok((key, online_settings(noise, segment_duration, scenario.dt)))
        })
        .collect()
}

/// Run the replay and report: the events as CSV (`out`), and a summary (per track its last
/// event; per class how many tracks end in it) as a table or JSON with every event.
pub fn run(
    tracks: &[Track],
    files: &[String],
    how: &Replay,
    accounting: &crate::input::Accounting,
    out: &Path,
    format: Format,
    busy: &jmpp_args::output::ProgressBar,
) -> anyhow::Result<()> {
    let (library, segment_duration) = (how.library, how.segment_duration);
    let settings = EngineSettings {
        // The tracks are cleaned already: nothing to drop, keep, or split again.
        cleaning: CleaningSettings {
            max_gap: f64::INFINITY,
            repeated: RepeatedPositions::Keep,
            min_step: 0.0,
        },
        idle_timeout: f64::MAX,
        max_tracks: tracks.len().max(1),
        // Every track is profiled at its own sampling.
        profiling: None,
        profiling_by_sampling: profiling_by_sampling(
            tracks,
            how.model,
            library,
            segment_duration,
            how.seed,
        )?,
        library: Some(library.clone()),
        ..EngineSettings::new(*how.model)
    };
    let calibrations: Vec<serde_json::Value> = settings
        .profiling_by_sampling
        .iter()
        .map(|(k, p)| {
            serde_json::json!({
                "interval_s": k.interval(),
                "observation_rate": k.observation_rate(),
                "planar": k.planar,
                "estimation_noise": p.noise,
            })
        })
        .collect();
    let mut engine =
        Engine::new(predictor_for(how.model), settings).map_err(|e| anyhow::anyhow!(e))?;
    for (t, file) in tracks.iter().zip(files) {
        engine.set_track_sampling(file, &t.id, SamplingKey::of(t));
    }
    let mut emitted = Vec::new();
    let mut events: Vec<SegmentEvent> = Vec::new();
    let mut collect = |emitted: &mut Vec<jmpp_engine::Event>| {
        let mut profile = None;
        for e in emitted.drain(..) {
            match e.body {
                EventBody::Profile(p) => profile = Some(p),
                EventBody::Class(c) => {
                    let p = profile.take().expect("a class event follows its profile");
                    events.push(SegmentEvent {
                        t: e.t,
                        file: c.name.source.to_string(),
                        track_id: c.name.track.to_string(),
                        segment: c.segment,
                        profile: p.profile,
                        class: c.class,
                        posterior: c.posterior,
                        posterior_profile: c.posterior_profile,
                    });
                }
                _ => {}
            }
        }
    };
    for a in TrackReplay::new(tracks) {
        engine.push(
            &files[a.track],
            &tracks[a.track].id,
            &a.observation,
            &mut emitted,
        );
        collect(&mut emitted);
    }
    engine.finish(&mut emitted);
    collect(&mut emitted);
    let mut csv = SegmentCsv::new(create_file(out)?, &library.names)?;
    for e in &events {
        csv.send(e)?;
    }
    csv.into_inner()?.finish()?;
    // Per track, the class of its last event with a class.
    let mut seen = HashSet::new();
    let mut counts = vec![0usize; library.len()];
    for e in events.iter().rev().filter(|e| e.class.is_some()) {
        if seen.insert((&e.file, &e.track_id)) {
            let c = e.class.as_ref().expect("filtered");
            counts[library
                .names
                .iter()
                .position(|n| n == c)
                .expect("a library class")] += 1;
        }
    }
    let unclassified = tracks.len() - seen.len();
    busy.finish_and_clear();
    match format {
        Format::Json => print_json(&serde_json::json!({
            "input": accounting.json,
            "segment_duration": segment_duration,
            "classes": library.names,
            "calibrations": calibrations,
            "final_counts": library.names.iter().zip(&counts)
                .map(|(n, c)| (n.clone(), serde_json::json!(c)))
                .collect::<serde_json::Map<_, _>>(),
            "tracks_unclassified": unclassified,
            "events": events,
        })),
        Format::Table => {
            accounting.print();
            println!(
                "{} of {segment_duration} s closed over {}; class of each track at its last \
                 segment:",
                counted(events.len(), "segment", "segments"),
                counted(tracks.len(), "track", "tracks")
            );
            for (n, c) in library.names.iter().zip(&counts) {
                println!("  {n:<16} {c}");
            }
            println!(
                "  {:<16} {unclassified} (too short: no segment closed with a class)",
                "unclassified"
            );
            println!(
                "every segment's running profile and posterior: {}",
                out.display()
            );
        }
    }
    Ok(())
}
