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
use crate::model::observation::{Observation, Track};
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
    /// The track's index in the replayed tracks (not written out).
    #[serde(skip)]
    pub track: usize,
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

/// A segment's classification, as [`OnlineClassifier::push`] reports it.
#[derive(Clone, Debug)]
pub struct SegmentClass {
    /// The segment's index within its track (1-based).
    pub segment: usize,
    /// The running profile after eq. (9), once every channel has had a fit.
    pub profile: Option<MotionProfile>,
    /// The most probable class (index into the library) under `posterior`.
    pub class: Option<usize>,
    /// The class-marginal posterior of the heading changes so far (empty before the heading
    /// channel has a segment of at least 10 samples).
    pub posterior: Vec<f64>,
    /// `P(c | Θ̂^(s))` by eqs. (7)–(8) on the running profile (empty without a profile).
    pub posterior_profile: Vec<f64>,
}

/// The online profiler with a class library: fed one observation at a time, it reports each
/// track's classes whenever one of its segments closes.
pub struct OnlineClassifier<'a, K> {
    profiler: OnlineProfiler<K, crate::filter::kalman::DenseKalman>,
    library: &'a ClassLibrary,
    heading_priors: Vec<PriorOnGrid>,
}

impl<'a, K: std::hash::Hash + Eq + Clone> OnlineClassifier<'a, K> {
    /// A classifier replaying as `how` says.
    pub fn new(how: &Replay<'a>) -> Self {
        let settings = OnlineSettings {
            segment_duration: how.segment_duration,
            noise: how.noise,
            fit: FitOptions::default(),
            grid_laws: Some(SampleDensity::channel_laws(how.dt)),
        };
        OnlineClassifier {
            profiler: OnlineProfiler::new(predictor_for(how.model), settings),
            library: how.library,
            heading_priors: how
                .library
                .priors
                .iter()
                .map(|p| PriorOnGrid::new(&p.heading, how.library.gamma))
                .collect(),
        }
    }

    /// Feed one observation of `track`; its classes when it closed a segment.
    pub fn push(&mut self, track: &K, row: &Observation) -> Option<SegmentClass> {
        let update = self.profiler.push(track, row)?;
        let posterior_marginal = self
            .profiler
            .heading_grid(track)
            .map(|g| {
                posterior(
                    &self
                        .heading_priors
                        .iter()
                        .map(|p| g.ln_marginal(p))
                        .collect::<Vec<_>>(),
                )
            })
            .unwrap_or_default();
        let posterior_profile = update
            .profile
            .map(|p| posterior(&profile_log_likelihoods(&p, self.library)))
            .unwrap_or_default();
        Some(SegmentClass {
            segment: update.segment,
            profile: update.profile,
            class: (!posterior_marginal.is_empty()).then(|| argmax(&posterior_marginal)),
            posterior: posterior_marginal,
            posterior_profile,
        })
    }
}

/// Replay the rows of `tracks` (`sources[i]` names the source of track `i`) in the order
/// `arrivals` gives (track index, observation), through the [`OnlineClassifier`].
pub fn replay(
    tracks: &[Track],
    sources: &[String],
    arrivals: impl IntoIterator<Item = (usize, Observation)>,
    how: &Replay,
) -> Vec<SegmentEvent> {
    let mut classifier = OnlineClassifier::new(how);
    let mut events = Vec::new();
    for (i, row) in arrivals {
        if let Some(c) = classifier.push(&i, &row) {
            events.push(SegmentEvent {
                t: row.t,
                file: sources[i].clone(),
                track_id: tracks[i].id.clone(),
                track: i,
                segment: c.segment,
                profile: c.profile,
                class: c.class.map(|k| how.library.names[k].clone()),
                posterior: c.posterior,
                posterior_profile: c.posterior_profile,
            });
        }
    }
    events
}
