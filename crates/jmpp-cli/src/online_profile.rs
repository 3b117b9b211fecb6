//! `jmpp profile --online T`: the events of [`jmpp_core::classify::online::replay`] as CSV,
//! and a summary per class.

use jmpp_args::output::{create_file, print_json, Format};
use jmpp_core::classify::online::{replay, Replay, SegmentEvent};
use jmpp_core::model::observation::Track;
use std::io::Write;
use std::path::Path;

/// Run the replay and report: the events as CSV (`out`), and a summary (per track its last
/// event; per class how many tracks end in it) as a table or JSON with every event.
pub fn run(
    tracks: &[(String, Track)],
    how: &Replay,
    out: &Path,
    format: Format,
) -> anyhow::Result<()> {
    let (library, segment_duration) = (how.library, how.segment_duration);
    anyhow::ensure!(
        segment_duration.is_finite() && segment_duration > 0.0,
        "--online must be a positive number of seconds, got {segment_duration}"
    );
    let events = replay(tracks, how);
    let mut csv = create_file(out)?;
    write!(csv, "t,file,track_id,segment,class")?;
    for n in &library.names {
        write!(csv, ",p[{n}]")?;
    }
    for n in &library.names {
        write!(csv, ",p_profile[{n}]")?;
    }
    for ch in ["speed", "heading", "vertical"] {
        write!(csv, ",{ch}_rate,{ch}_mean,{ch}_variance")?;
    }
    writeln!(csv)?;
    for e in &events {
        write!(
            csv,
            "{:?},{},{},{},{}",
            e.t,
            e.file,
            e.track_id,
            e.segment,
            e.class.as_deref().unwrap_or("")
        )?;
        for post in [&e.posterior, &e.posterior_profile] {
            if post.is_empty() {
                write!(csv, "{}", ",".repeat(library.len()))?;
            }
            for p in post {
                write!(csv, ",{p:?}")?;
            }
        }
        match &e.profile {
            Some(p) => {
                for c in [p.speed, p.heading, p.vertical] {
                    write!(csv, ",{:?},{:?},{:?}", c.rate, c.mean, c.variance)?;
                }
            }
            None => write!(csv, "{}", ",".repeat(9))?,
        }
        writeln!(csv)?;
    }
    csv.flush()?;
    // Per track, the class of its last event with a profile.
    let mut last: Vec<Option<&SegmentEvent>> = vec![None; tracks.len()];
    let index: std::collections::HashMap<(&str, &str), usize> = tracks
        .iter()
        .enumerate()
        .map(|(i, (f, t))| ((f.as_str(), t.id.as_str()), i))
        .collect();
    for e in events.iter().filter(|e| e.class.is_some()) {
        last[index[&(e.file.as_str(), e.track_id.as_str())]] = Some(e);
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
