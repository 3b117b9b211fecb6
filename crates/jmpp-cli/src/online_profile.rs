//! `jmpp profile --online T`: the recorded rows replayed in the order they arrived (by time,
//! every track interleaved) through the segment-wise online profiler
//! ([`jmpp_core::profile::online::OnlineProfiler`], Step 4's eq. 9), classifying each track's running
//! profile whenever one of its segments of `T` seconds closes. Each closed segment is one event:
//! the time, the track, the segment's index, the running profile Θ̂^(s), and two class
//! posteriors under the class library, both from the history so far and neither reprocessing it:
//!
//! * `posterior`: the class-marginal likelihood of the heading changes,
//!   `P(c | data) ∝ ∫ L(λ, σ²) P(λ, σ² | Ψ_c)`, computed on the grid of
//!   [`jmpp_core::profile::posterior`] from the track's running grid likelihood (the sum of its
//!   segments'), heading changes under the projected-normal law, the pulse mean held at 0: the
//!   online form of `--method jmpp-marginal`, exact on the grid rather than by Monte Carlo;
//! * `posterior_profile`: the paper's eqs. (7)–(8) on the running profile's heading channel
//!   ([`jmpp_core::classify::scorer::ln_profile_prior`]), the online form of `--method jmpp`.
//!
//! `class` is the most probable class under `posterior`. The events show how a track's class
//! settles as its history grows.

use crate::report::{create_file, print_json, Format};
use jmpp_core::classify::scorer::{argmax, ln_profile_prior, posterior, ClassLibrary};
use jmpp_core::filter::tracking::predictor_for;
use jmpp_core::model::linear::LinearModel;
use jmpp_core::model::mobility::MotionProfile;
use jmpp_core::profile::acceleration::EstimationNoise;
use jmpp_core::profile::fit::FitOptions;
use jmpp_core::profile::online::{OnlineProfiler, OnlineSettings};
use jmpp_core::profile::posterior::{PriorOnGrid, SampleDensity};
use jmpp_io::observations::Track;
use std::io::Write;
use std::path::Path;

/// One closed segment of one track.
#[derive(Clone, Debug, serde::Serialize)]
pub struct SegmentEvent {
    /// Time of the row that closed the segment (s).
    pub t: f64,
    /// The input file.
    pub file: String,
    /// The track.
    pub track_id: String,
    /// The segment's index within its track (1-based).
    pub segment: usize,
    /// The running profile after eq. (9), once every channel has had a fit.
    pub profile: Option<MotionProfile>,
    /// The most probable class under `posterior` (`None` before the heading channel has a
    /// segment of at least 10 samples).
    pub class: Option<String>,
    /// The class-marginal posterior of the heading changes so far, per class of the library
    /// (empty when `class` is `None`).
    pub posterior: Vec<f64>,
    /// `P(c | Θ̂^(s))` by eqs. (7)–(8) on the running profile's heading channel (empty without
    /// a profile).
    pub posterior_profile: Vec<f64>,
}

/// The class log-likelihoods of a running profile's heading channel (eq. 7).
fn profile_log_likelihoods(p: &MotionProfile, library: &ClassLibrary) -> Vec<f64> {
    library
        .priors
        .iter()
        .map(|prior| ln_profile_prior(&p.heading, &prior.heading, library.gamma))
        .collect()
}

/// Every track's rows in arrival order: by time, ties in track order (a stable sort of the
/// tracks' rows, each track already in time order).
fn arrival_order(tracks: &[(String, Track)]) -> Vec<(usize, usize)> {
    let mut order: Vec<(usize, usize)> = tracks
        .iter()
        .enumerate()
        .flat_map(|(i, (_, t))| (0..t.rows.len()).map(move |k| (i, k)))
        .collect();
    order.sort_by(|a, b| {
        tracks[a.0].1.rows[a.1]
            .t
            .total_cmp(&tracks[b.0].1.rows[b.1].t)
    });
    order
}

/// How to replay.
#[derive(Clone, Copy, Debug)]
pub struct Replay<'a> {
    /// Step 1's model.
    pub model: &'a LinearModel,
    /// The estimation noise of the accelerations.
    pub noise: EstimationNoise,
    /// The classes.
    pub library: &'a ClassLibrary,
    /// Segment duration T (s).
    pub segment_duration: f64,
    /// The data's typical step (s): the projected-normal law's interval.
    pub dt: f64,
}

/// Replay `tracks` through the online profiler.
pub fn replay(tracks: &[(String, Track)], how: &Replay) -> Vec<SegmentEvent> {
    let Replay {
        model,
        noise,
        library,
        segment_duration,
        dt,
    } = *how;
    let settings = OnlineSettings {
        segment_duration,
        noise,
        fit: FitOptions::default(),
        grid_laws: Some(SampleDensity::channel_laws(dt)),
    };
    let heading_priors: Vec<PriorOnGrid> = library
        .priors
        .iter()
        .map(|p| PriorOnGrid::new(&p.heading, library.gamma))
        .collect();
    let mut profiler = OnlineProfiler::new(predictor_for(model), settings);
    let mut events = Vec::new();
    for (i, k) in arrival_order(tracks) {
        let (file, track) = &tracks[i];
        let row = &track.rows[k];
        if let Some(update) = profiler.push(&i, row) {
            let marginal = profiler
                .heading_grid(&i)
                .map(|g| {
                    posterior(
                        &heading_priors
                            .iter()
                            .map(|p| g.ln_marginal(p))
                            .collect::<Vec<_>>(),
                    )
                })
                .unwrap_or_default();
            let by_profile = update
                .profile
                .map(|p| posterior(&profile_log_likelihoods(&p, library)))
                .unwrap_or_default();
            events.push(SegmentEvent {
                t: row.t,
                file: file.clone(),
                track_id: track.id.clone(),
                segment: update.segment,
                profile: update.profile,
                class: (!marginal.is_empty()).then(|| library.names[argmax(&marginal)].clone()),
                posterior: marginal,
                posterior_profile: by_profile,
            });
        }
    }
    events
}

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
