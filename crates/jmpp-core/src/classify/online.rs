//! Online classification of recorded tracks, the library call behind `jmpp profile --online T`:
//! the rows replayed in the order they arrived (by time, every track interleaved) through the
//! segment-wise online profiler ([`crate::profile::online::OnlineProfiler`], eq. 9),
//! classifying each track's running
//! profile whenever one of its segments of `T` seconds closes. Each closed segment is one event:
//! the time, the track, the segment's index, the running profile Θ̂^(s), and two class
//! posteriors under the class library, both from the history so far and neither reprocessing it:
//!
//! * `posterior`: the class-marginal likelihood of the heading changes,
//!   `P(c | data) ∝ ∫ L(λ, σ²) P(λ, σ² | Ψ_c)`, computed on the grid of
//!   [`crate::profile::posterior`] from the track's running grid likelihood (the sum of its
//!   segments'), heading changes under the projected-normal law, the pulse mean held at 0: the
//!   online form of `--method jmpp-marginal`, exact on the grid rather than by Monte Carlo;
//! * `posterior_profile`: the paper's eqs. (7)–(8) on the running profile's heading channel
//!   ([`crate::classify::scorer::ln_profile_prior`]), the online form of `--method jmpp`.
//!
//! `class` is the most probable class under `posterior`. The events show how a track's class
//! settles as its history grows.

use crate::classify::scorer::{argmax, ln_profile_prior, posterior, ClassLibrary};
use crate::filter::tracking::predictor_for;
use crate::model::linear::LinearModel;
use crate::model::mobility::MotionProfile;
use crate::model::observation::Track;
use crate::profile::acceleration::EstimationNoise;
use crate::profile::fit::FitOptions;
use crate::profile::online::{OnlineProfiler, OnlineSettings};
use crate::profile::posterior::{PriorOnGrid, SampleDensity};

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
