//! Steps 1–3 on recorded tracks with a class library: the library call behind
//! `jmpp profile FILES --classes LIB`. The estimation noise is calibrated on pulse-free movers
//! like the data (its median interval, its observation rate, its dimensionality, the model's
//! noises, [`crate::sim::calibration`]); each track is filtered, its accelerations extracted and
//! its profile fitted (Steps 1–2), and the chosen [`RecordedMethod`] gives its class posterior
//! (Step 3): a [`Method`] on the profile, or the rate-aware estimate on the rows.
//!
//! The calibration is shared by the tracks of a run, so a track's class can depend on the
//! other tracks through their typical interval and observation rate.

use crate::classify::rate_aware::RateAwareClassifier;
use crate::classify::registry::{
    build_scorer, channels, training_set, Method, TrainingError, TRAINING_SEED_OFFSET,
};
use crate::classify::scorer::{posterior, ClassLibrary, ClassScorer, ObjectEvidence};
use crate::filter::tracking::EstimationError;
use crate::model::linear::LinearModel;
use crate::model::observation::{median_interval, Track};
use crate::numeric::median::median_high;
use crate::predict::class_aware::{FilterBank, InputMoments};
use crate::profile::acceleration::EstimationNoise;
use crate::profile::batch::evidence_for_tracks;
use crate::profile::fit::FitOptions;
use crate::sim::calibration::{calibrate, scenario_for_model, UnsimulatedNoise};
use crate::sim::simulation::{ClassSpec, Dimensions, Scenario};
use rand::SeedableRng;
use rayon::prelude::*;

/// Why tracks could not be classified.
#[derive(Debug, thiserror::Error)]
pub enum RecordedError {
    /// No tracks.
    #[error("no tracks in the input")]
    NoTracks,
    /// A sampling interval the calibration cannot simulate.
    #[error(
        "a sampling interval of {0:.3e} s (the tracks' median, or --interval); classifying \
         needs 1 ms to 1 h (the estimation noise is calibrated on movers simulated at it)"
    )]
    Interval(f64),
    /// The model's noises cannot be simulated for calibration.
    #[error(transparent)]
    Noise(#[from] UnsimulatedNoise),
    /// The training set could not be made.
    #[error(transparent)]
    Training(#[from] TrainingError),
    /// A track could not be filtered.
    #[error(transparent)]
    Estimation(#[from] EstimationError),
}

/// The calibration scenario for `tracks` under `library`: the paper's movers with the model's
/// noises, at the tracks' typical interval (the higher median over tracks of each track's
/// median interval) and their observation rate (the share of rows with a measurement, over
/// all tracks), planar when every track is horizontal-only, with the library's classes (300
/// objects each, for a training set).
///
/// The rate matters: a scorer trained on fully observed movers reads the profiles of tracks
/// with rows missing as another class's (at r = 0.8, 90 of 100 of the paper's class 3 became
/// class 2), while one trained at the data's rate keeps its accuracy (Fig. 8's rate-aware
/// estimate rests on the same idea).
pub fn calibration_scenario_for(
    tracks: &[Track],
    model: &LinearModel,
    library: &ClassLibrary,
) -> Result<Scenario, RecordedError> {
    let mut sampling = TrackSampling::default();
    tracks.iter().for_each(|t| sampling.add(t));
    sampling.scenario(model, library)
}

/// The calibration scenario of [`calibration_scenario_for`] for data not yet seen: sampled
/// every `dt` seconds with a measurement at a share `observation_rate` of the steps, planar or
/// not as given (what a live stream's settings say).
pub fn calibration_scenario_at(
    model: &LinearModel,
    library: &ClassLibrary,
    dt: f64,
    observation_rate: f64,
    planar: bool,
) -> Result<Scenario, RecordedError> {
    if !(1e-3..=3600.0).contains(&dt) {
        return Err(RecordedError::Interval(dt));
    }
    let mut scenario = scenario_for_model(model)?;
    scenario.dt = dt;
    scenario.observation_rate = observation_rate;
    scenario.dimensions = if planar {
        Dimensions::Planar
    } else {
        Dimensions::Spatial
    };
    scenario.gamma = library.gamma;
    scenario.classes = library
        .names
        .iter()
        .zip(&library.priors)
        .map(|(name, prior)| ClassSpec {
            name: name.clone(),
            objects: crate::classify::registry::TRAINING_OBJECTS_PER_CLASS,
            prior: *prior,
            formation: false,
        })
        .collect();
    Ok(scenario)
}

/// Every track's evidence and class posterior.
#[derive(Clone, Debug)]
pub struct Classified {
    /// The calibration scenario ([`calibration_scenario_for`]).
    pub scenario: Scenario,
    /// The calibrated estimation noise.
    pub noise: EstimationNoise,
    /// Each track's Step 2 evidence.
    pub objects: Vec<ObjectEvidence>,
    /// Each track's posterior over the library's classes.
    pub posteriors: Vec<Vec<f64>>,
}

/// The sampling of a set of tracks, gathered one track at a time: each track's median
/// interval and whether every track is horizontal-only, for [`calibration_scenario_for`]
/// without holding the tracks.
#[derive(Clone, Debug)]
pub struct TrackSampling {
    intervals: Vec<f64>,
    rows: usize,
    measured: usize,
    planar: bool,
}

impl Default for TrackSampling {
    fn default() -> Self {
        TrackSampling {
            intervals: Vec::new(),
            rows: 0,
            measured: 0,
            planar: true,
        }
    }
}

impl TrackSampling {
    /// Count one track.
    pub fn add(&mut self, track: &Track) {
        self.intervals.push(median_interval(&track.rows));
        self.rows += track.rows.len();
        self.measured += track
            .rows
            .iter()
            .filter(|r| r.measurement.is_some())
            .count();
        self.planar &= track.is_horizontal_only();
    }

    /// The share of the rows counted that carry a measurement (1 when no row was counted).
    pub fn observation_rate(&self) -> f64 {
        if self.rows == 0 {
            1.0
        } else {
            self.measured as f64 / self.rows as f64
        }
    }

    /// Tracks counted.
    pub fn len(&self) -> usize {
        self.intervals.len()
    }

    /// Whether no track was counted.
    pub fn is_empty(&self) -> bool {
        self.intervals.is_empty()
    }

    /// [`calibration_scenario_for`] the tracks counted.
    pub fn scenario(
        &self,
        model: &LinearModel,
        library: &ClassLibrary,
    ) -> Result<Scenario, RecordedError> {
        let dt = median_high(&mut self.intervals.clone()).ok_or(RecordedError::NoTracks)?;
        calibration_scenario_at(model, library, dt, self.observation_rate(), self.planar)
    }
}

/// How `jmpp profile --classes` scores a track: one of Step 3's [`Method`]s on the track's
/// EM profile, or the rate-aware estimate ([`RateAwareClassifier`]: EM profiles of smoothed
/// states and the class-aware filter bank's likelihoods, learned on simulated objects at the
/// data's observation rate).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RecordedMethod {
    /// A Step 3 scorer on the EM profile.
    Profile(Method),
    /// The rate-aware estimate.
    RateAware,
}

impl RecordedMethod {
    /// The rate-aware estimate's name.
    pub const RATE_AWARE: &'static str = "jmpp-rate-aware";
    /// Every name, [`Method::NAMES`] then [`Self::RATE_AWARE`].
    pub const NAMES: [&'static str; Method::NAMES.len() + 1] = {
        let mut names = [Self::RATE_AWARE; Method::NAMES.len() + 1];
        let mut i = 0;
        while i < Method::NAMES.len() {
            names[i] = Method::NAMES[i];
            i += 1;
        }
        names
    };

    /// The method called `name`, if any.
    pub fn from_name(name: &str) -> Option<Self> {
        if name == Self::RATE_AWARE {
            Some(RecordedMethod::RateAware)
        } else {
            Method::from_name(name).map(RecordedMethod::Profile)
        }
    }

    /// The method's name.
    pub fn name(self) -> &'static str {
        match self {
            RecordedMethod::Profile(m) => m.name(),
            RecordedMethod::RateAware => Self::RATE_AWARE,
        }
    }
}

/// Profiles drawn per class for the rate-aware estimate's filter bank (as Fig. 8's).
pub const RATE_AWARE_DRAWS: usize = 32;
/// Simulated objects per class the rate-aware estimate learns from (as Fig. 8's).
pub const RATE_AWARE_OBJECTS_PER_CLASS: usize = 100;
/// Seed offset of the rate-aware estimate's profile draws.
const RATE_AWARE_DRAWS_SEED_OFFSET: u64 = 2_000_003;

enum Scoring {
    Profile(Box<dyn ClassScorer>),
    RateAware(Box<RateAwareClassifier>),
}

/// Step 3 for recorded tracks, set up once (noise calibrated, scorer built and trained) and
/// then applied to any number of tracks, in batches: what [`classify_tracks`] does, without
/// holding every track's evidence.
pub struct RecordedClassifier {
    /// The calibration scenario.
    pub scenario: Scenario,
    /// The calibrated estimation noise.
    pub noise: EstimationNoise,
    scoring: Scoring,
}

impl RecordedClassifier {
    /// Calibrate at `scenario` (from [`calibration_scenario_for`] or [`TrackSampling`]) and
    /// build `method`'s scorer for `library`; `seed` seeds the calibration, the Monte Carlo
    /// draws and the training set.
    pub fn new(
        scenario: Scenario,
        model: &LinearModel,
        library: &ClassLibrary,
        method: RecordedMethod,
        seed: u64,
    ) -> Result<Self, RecordedError> {
        let noise = calibrate(&scenario, model, false, seed);
        let scoring = match method {
            RecordedMethod::Profile(method) => {
                let train = if method.needs_training() {
                    Some(training_set(&scenario, model, &noise, seed)?)
                } else {
                    None
                };
                Scoring::Profile(
                    build_scorer(
                        method,
                        library,
                        &channels(scenario.dimensions),
                        train.as_ref(),
                        seed,
                    )
                    .expect("a training set is made for the methods that need one"),
                )
            }
            RecordedMethod::RateAware => {
                Scoring::RateAware(Box::new(rate_aware(&scenario, model, library, seed)?))
            }
        };
        Ok(RecordedClassifier {
            scenario,
            noise,
            scoring,
        })
    }

    /// Each track's Step 2 evidence and class posterior (tracks in parallel).
    pub fn classify(
        &self,
        model: &LinearModel,
        tracks: &[&[crate::model::observation::Observation]],
    ) -> Result<(Vec<ObjectEvidence>, Vec<Vec<f64>>), RecordedError> {
        let objects = evidence_for_tracks(
            tracks.par_iter().copied(),
            model,
            &self.noise,
            &FitOptions::default(),
        )?;
        let posteriors = match &self.scoring {
            Scoring::Profile(scorer) => objects
                .iter()
                .map(|o| posterior(&scorer.log_likelihoods(o)))
                .collect(),
            Scoring::RateAware(classifier) => tracks
                .par_iter()
                .map(|rows| Ok(posterior(&classifier.log_likelihoods(rows)?)))
                .collect::<Result<_, EstimationError>>()?,
        };
        Ok((objects, posteriors))
    }
}

/// The rate-aware estimate for `library`, learned on [`RATE_AWARE_OBJECTS_PER_CLASS`]
/// objects per class simulated at `scenario` (the data's interval and observation rate), with
/// the estimation noise of smoothed states calibrated there.
fn rate_aware(
    scenario: &Scenario,
    model: &LinearModel,
    library: &ClassLibrary,
    seed: u64,
) -> Result<RateAwareClassifier, RecordedError> {
    let mut rng =
        rand_chacha::ChaCha8Rng::seed_from_u64(seed.wrapping_add(RATE_AWARE_DRAWS_SEED_OFFSET));
    let draws = InputMoments::class_draws(
        &library.priors,
        library.gamma,
        scenario.dt,
        RATE_AWARE_DRAWS,
        &mut rng,
    );
    let mut classifier = RateAwareClassifier::new(
        model,
        calibrate(scenario, model, true, seed),
        channels(scenario.dimensions),
        FilterBank::new(model, draws, scenario.dt),
    );
    classifier.train_on_simulated(
        scenario,
        RATE_AWARE_OBJECTS_PER_CLASS,
        seed.wrapping_add(TRAINING_SEED_OFFSET),
    )?;
    Ok(classifier)
}

/// Classify `tracks` under `library` with `method`; `seed` seeds the calibration, the Monte
/// Carlo draws and the training set.
pub fn classify_tracks(
    tracks: &[Track],
    model: &LinearModel,
    library: &ClassLibrary,
    method: RecordedMethod,
    seed: u64,
) -> Result<Classified, RecordedError> {
    let scenario = calibration_scenario_for(tracks, model, library)?;
    let classifier = RecordedClassifier::new(scenario, model, library, method, seed)?;
    let rows: Vec<&[crate::model::observation::Observation]> =
        tracks.iter().map(|t| t.rows.as_slice()).collect();
    let (objects, posteriors) = classifier.classify(model, &rows)?;
    Ok(Classified {
        scenario: classifier.scenario,
        noise: classifier.noise,
        objects,
        posteriors,
    })
}
