//! Online classification: a track's class posterior under a class library whenever one of its
//! segments closes, from the segment-wise online profile ([`crate::profile::online`], eq. 9)
//! and without reprocessing its history. Two posteriors, both from the history so far:
//!
//! * `posterior`: the class-marginal likelihood of the heading changes,
//!   `P(c | data) ∝ ∫ L(λ, σ²) P(λ, σ² | Ψ_c)`, computed on the grid of
//!   [`crate::profile::posterior`] from the track's running grid likelihood (the sum of its
//!   segments'), heading changes under the projected-normal law, the pulse mean held at 0: the
//!   online form of `--method jmpp-marginal`, exact on the grid rather than by Monte Carlo;
//! * `posterior_profile`: the paper's eqs. (7)–(8) on the running profile's heading channel
//!   ([`crate::classify::scorer::ln_profile_prior`]), the online form of `--method jmpp`.
//!
//! `class` is the most probable class under `posterior`. The streaming engine (`jmpp-engine`)
//! runs this per track; [`online_settings`] gives the profiler settings it needs.

use crate::classify::scorer::{argmax, ln_profile_prior, posterior, ClassLibrary};
use crate::model::mobility::MotionProfile;
use crate::profile::acceleration::EstimationNoise;
use crate::profile::fit::FitOptions;
use crate::profile::online::{OnlineSettings, TrackProfile};
use crate::profile::posterior::{PriorOnGrid, SampleDensity};

/// The online profiler's settings for classifying under a library: segments of
/// `segment_duration` seconds, the heading channel's running grid likelihood under the
/// projected-normal law of interval `dt` (the data's typical step), the other channels as
/// point profiles.
pub fn online_settings(noise: EstimationNoise, segment_duration: f64, dt: f64) -> OnlineSettings {
    let [_, heading, _] = SampleDensity::channel_laws(dt);
    OnlineSettings {
        segment_duration,
        noise,
        fit: FitOptions::default(),
        grid_laws: [None, Some(heading), None],
        grid_pulse_means: false,
    }
}

/// A segment's classification.
#[derive(Clone, Debug, PartialEq)]
pub struct SegmentClass {
    /// The most probable class (index into the library) under `posterior`.
    pub class: Option<usize>,
    /// The class-marginal posterior of the heading changes so far (empty before the heading
    /// channel has a segment of at least 10 samples).
    pub posterior: Vec<f64>,
    /// `P(c | Θ̂^(s))` by eqs. (7)–(8) on the running profile (empty without a profile).
    pub posterior_profile: Vec<f64>,
}

/// A class library made ready for online classification: each class's heading prior on the
/// grid, computed once.
#[derive(Clone, Debug)]
pub struct LibraryPosterior {
    library: ClassLibrary,
    heading_priors: Vec<PriorOnGrid>,
}

impl LibraryPosterior {
    /// Ready `library`.
    pub fn new(library: ClassLibrary) -> Self {
        let heading_priors = library
            .priors
            .iter()
            .map(|p| PriorOnGrid::new(&p.heading, library.gamma))
            .collect();
        LibraryPosterior {
            library,
            heading_priors,
        }
    }

    /// The library.
    pub fn library(&self) -> &ClassLibrary {
        &self.library
    }

    /// The classes of a track's running profile (after a segment closed).
    pub fn classify(&self, track: &TrackProfile) -> SegmentClass {
        let posterior_marginal = track
            .grid(1)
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
        let posterior_profile = track
            .profile()
            .map(|p| posterior(&self.profile_log_likelihoods(&p)))
            .unwrap_or_default();
        SegmentClass {
            class: (!posterior_marginal.is_empty()).then(|| argmax(&posterior_marginal)),
            posterior: posterior_marginal,
            posterior_profile,
        }
    }

    /// The class log-likelihoods of a running profile's heading channel (eq. 7).
    fn profile_log_likelihoods(&self, p: &MotionProfile) -> Vec<f64> {
        self.library
            .priors
            .iter()
            .map(|prior| ln_profile_prior(&p.heading, &prior.heading, self.library.gamma))
            .collect()
    }
}
