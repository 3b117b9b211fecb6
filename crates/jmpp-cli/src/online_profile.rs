//! `jmpp profile --online T`: the events of [`jmpp_core::classify::online::replay`] as CSV,
//! and a summary per class.

use jmpp_args::output::{create_file, print_json, Format};
use jmpp_core::classify::online::{replay, Replay, SegmentEvent};
use jmpp_core::model::observation::Track;
use jmpp_io::sink::{EventSink, SegmentCsv};
use jmpp_io::source::TrackReplay;
use std::path::Path;

/// Run the replay and report: the events as CSV (`out`), and a summary (per track its last
/// event; per class how many tracks end in it) as a table or JSON with every event.
pub fn run(
    tracks: &[Track],
    files: &[String],
    how: &Replay,
    out: &Path,
    format: Format,
) -> anyhow::Result<()> {
    let (library, segment_duration) = (how.library, how.segment_duration);
    let arrivals = TrackReplay::new(tracks).map(|a| (a.track, a.observation));
    let events = replay(tracks, files, arrivals, how);
    let mut csv = SegmentCsv::new(create_file(out)?, &library.names)?;
    for e in &events {
        csv.send(e)?;
    }
    csv.into_inner()?.finish()?;
    // Per track, the class of its last event with a profile.
    let mut last: Vec<Option<&SegmentEvent>> = vec![None; tracks.len()];
    for e in events.iter().filter(|e| e.class.is_some()) {
        last[e.track] = Some(e);
    }
    let mut counts = vec![0usize; library.len()];
    for e in last.iter().flatten() {
        if let Some(c) = &e.class {
            counts[library
                .names
                .iter()
                .position(|n| n == c)
                .expect("a library class")] += 1;
        }
    }
    let unclassified = last.iter().filter(|e| e.is_none()).count();
    match format {
        Format::Json => print_json(&serde_json::json!({
            "segment_duration": segment_duration,
            "classes": library.names,
            "estimation_noise": how.noise,
            "final_counts": library.names.iter().zip(&counts)
                .map(|(n, c)| (n.clone(), serde_json::json!(c)))
                .collect::<serde_json::Map<_, _>>(),
            "tracks_unclassified": unclassified,
            "events": events,
        })),
        Format::Table => {
            println!(
                "{} segments of {segment_duration} s closed over {} tracks; class of each track at its last segment:",
                events.len(),
                tracks.len()
            );
            for (n, c) in library.names.iter().zip(&counts) {
                println!("  {n:<16} {c}");
            }
            println!("  {:<16} {unclassified}", "unclassified");
            println!(
                "every segment's running profile and posterior: {}",
                out.display()
            );
        }
    }
    Ok(())
}
