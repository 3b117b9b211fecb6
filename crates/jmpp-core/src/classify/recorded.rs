//! Steps 1–3 on recorded tracks with a class library: the library call behind
//! `jmpp profile FILES --classes LIB`. The estimation noise is calibrated on pulse-free movers
//! sampled like the track ([`SamplingKey`]: its median interval, its observation rate, its
//! dimensionality; the model's noises, [`crate::sim::calibration`]); each track is filtered,
//! its accelerations extracted and its profile fitted (Steps 1–2), and the chosen
//! [`RecordedMethod`] gives its class posterior (Step 3): a [`Method`] on the profile, or the
//! rate-aware estimate on the rows, trained at the track's sampling key.
//!
//! One calibration and one trained scorer per sampling key, shared by the tracks of that key:
//! a track's profile and class depend on its own rows alone, never on the other tracks or
//! files of the run.

use crate::classify::rate_aware::RateAwareClassifier;
use crate::classify::registry::{
    build_scorer, channels, training_set, Method, TrainingError, TRAINING_SEED_OFFSET,
};
use crate::classify::scorer::{posterior, ClassLibrary, ClassScorer, ObjectEvidence};
use crate::filter::tracking::EstimationError;
use crate::model::linear::LinearModel;
use crate::model::observation::{median_interval, Track};
use crate::predict::class_aware::{FilterBank, InputMoments};
use crate::profile::acceleration::EstimationNoise;
use crate::profile::batch::evidence_for_track;
use crate::profile::fit::FitOptions;
use crate::sim::calibration::{calibrate, scenario_for_model, UnsimulatedNoise};
use crate::sim::simulation::{ClassSpec, Dimensions, Scenario};
use rand::SeedableRng;
use rayon::prelude::*;
use std::collections::BTreeMap;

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

/// The calibration scenario at a sampling: the paper's movers with the model's noises, sampled
/// every `dt` seconds with a measurement at a share `observation_rate` of the steps, planar or
/// not as given (a track's [`SamplingKey`], or what a live stream's settings say), with the
/// library's classes (300 objects each, for a training set).
///
/// The rate matters: a scorer trained on fully observed movers reads the profiles of tracks
/// with rows missing as another class's (at r = 0.8, 90 of 100 of the paper's class 3 became
/// class 2), while one trained at the data's rate keeps its accuracy (Fig. 8's rate-aware
/// estimate rests on the same idea).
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
    /// The calibrations, one per sampling key of the tracks, by key.
    pub calibrations: Vec<Calibration>,
    /// Each track's key, evidence and posterior, in input order.
    pub tracks: Vec<TrackClass>,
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

/// The sampling a track is calibrated and scored at: its median row interval on the 1–2–5
/// series (a 1.4 s track at 1 s, a 1.5 s one at 2 s), its observation rate (the share of its
/// rows with a measurement) to a tenth (at least 0.1), and whether it has no altitude. A
/// function of the track alone, so its calibration is the same whatever else is in the run;
/// coarse, so a recording of many intervals needs few calibrations and training sets.
#[derive(
    Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, serde::Serialize, serde::Deserialize,
)]
pub struct SamplingKey {
    /// The interval (ms).
    pub interval_ms: u64,
    /// The observation rate (tenths, 1–10).
    pub rate_tenths: u8,
    /// Horizontal-only (no altitude).
    pub planar: bool,
}

impl SamplingKey {
    /// The key of `track`.
    pub fn of(track: &Track) -> Self {
        let rows = track.rows.len().max(1);
        let measured = track
            .rows
            .iter()
            .filter(|r| r.measurement.is_some())
            .count();
        SamplingKey {
            interval_ms: one_two_five_ms(median_interval(&track.rows)),
            rate_tenths: ((10 * measured + rows / 2) / rows).clamp(1, 10) as u8,
            planar: track.is_horizontal_only(),
        }
    }

    /// The interval (s).
    pub fn interval(self) -> f64 {
        self.interval_ms as f64 / 1e3
    }

    /// The observation rate.
    pub fn observation_rate(self) -> f64 {
        f64::from(self.rate_tenths) / 10.0
    }

    /// The calibration scenario at this sampling ([`calibration_scenario_at`]).
    pub fn scenario(
        self,
        model: &LinearModel,
        library: &ClassLibrary,
    ) -> Result<Scenario, RecordedError> {
        calibration_scenario_at(
            model,
            library,
            self.interval(),
            self.observation_rate(),
            self.planar,
        )
    }
}

/// An interval (s) on the 1–2–5 series, in ms, nearest in ratio (the boundaries are √2, √10
/// and √50 times a power of ten). Outside the calibration's 1 ms – 1 h it is kept as it is
/// (to the ms), so that the calibration reports it.
fn one_two_five_ms(dt: f64) -> u64 {
    if !(1e-3..=3600.0).contains(&dt) {
        return (dt.max(0.0) * 1e3).round() as u64;
    }
    let decade = dt.log10().floor();
    let m = dt / 10f64.powf(decade);
    let step = if m < 2f64.sqrt() {
        1.0
    } else if m < 10f64.sqrt() {
        2.0
    } else if m < 50f64.sqrt() {
        5.0
    } else {
        10.0
    };
    ((step * 10f64.powf(decade) * 1e3).round() as u64).clamp(1, 3_600_000)
}

enum Scoring {
    Profile(Box<dyn ClassScorer>),
    RateAware(Box<RateAwareClassifier>),
}

impl Scoring {
    /// `method`'s scorer for `library` at `scenario`, whose calibrated noise is `noise`.
    fn new(
        scenario: &Scenario,
        noise: &EstimationNoise,
        model: &LinearModel,
        library: &ClassLibrary,
        method: RecordedMethod,
        seed: u64,
    ) -> Result<Self, RecordedError> {
        Ok(match method {
            RecordedMethod::Profile(method) => {
                let train = if method.needs_training() {
                    Some(training_set(scenario, model, noise, seed)?)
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
                Scoring::RateAware(Box::new(rate_aware(scenario, model, library, seed)?))
            }
        })
    }
}

/// One sampling key's calibration, and its scorer once a track of the key needs one.
struct Calibrated {
    scenario: Scenario,
    noise: EstimationNoise,
    scoring: Option<Scoring>,
}

/// One sampling key's calibration as a run reports it.
#[derive(Clone, Debug)]
pub struct Calibration {
    /// The key.
    pub key: SamplingKey,
    /// Its calibration scenario.
    pub scenario: Scenario,
    /// Its calibrated estimation noise.
    pub noise: EstimationNoise,
}

/// What [`RecordedClassifier::classify`] gives each track.
#[derive(Clone, Debug)]
pub struct TrackClass {
    /// The sampling key it was calibrated at.
    pub key: SamplingKey,
    /// Its Step 2 evidence.
    pub evidence: ObjectEvidence,
    /// Its posterior over the library's classes; `None` when the track is too short for a
    /// profile on any channel (a posterior from a handful of samples is no evidence of a
    /// class).
    pub posterior: Option<Vec<f64>>,
}

/// Step 3 for recorded tracks: each track calibrated and scored at its own [`SamplingKey`],
/// each key's calibration made when a track first needs it and its scorer trained when a
/// track of the key first has a profile; applied to any number of tracks, in batches, without
/// holding every track's evidence.
pub struct RecordedClassifier {
    model: LinearModel,
    library: ClassLibrary,
    method: RecordedMethod,
    seed: u64,
    keys: BTreeMap<SamplingKey, Calibrated>,
}

impl RecordedClassifier {
    /// A classifier by `method` under `library`; `seed` seeds every calibration, Monte Carlo
    /// draw and training set (the same for every key).
    pub fn new(
        model: &LinearModel,
        library: &ClassLibrary,
        method: RecordedMethod,
        seed: u64,
    ) -> Self {
        RecordedClassifier {
            model: *model,
            library: library.clone(),
            method,
            seed,
            keys: BTreeMap::new(),
        }
    }

    /// Every calibration made so far, by key.
    pub fn calibrations(&self) -> Vec<Calibration> {
        self.keys
            .iter()
            .map(|(key, c)| Calibration {
                key: *key,
                scenario: c.scenario.clone(),
                noise: c.noise,
            })
            .collect()
    }

    /// Each track's key, Step 2 evidence and class posterior (keys, then tracks, in
    /// parallel).
    pub fn classify(&mut self, tracks: &[&Track]) -> Result<Vec<TrackClass>, RecordedError> {
        let keys: Vec<SamplingKey> = tracks.iter().map(|t| SamplingKey::of(t)).collect();
        let (model, library, method, seed) = (self.model, &self.library, self.method, self.seed);
        let mut new: Vec<SamplingKey> = keys
            .iter()
            .filter(|k| !self.keys.contains_key(k))
            .copied()
            .collect();
        new.sort();
        new.dedup();
        let made = new
            .par_iter()
            .map(|key| {
                let scenario = key.scenario(&model, library)?;
                let noise = calibrate(&scenario, &model, false, seed);
                Ok((
                    *key,
                    Calibrated {
                        scenario,
                        noise,
                        scoring: None,
                    },
                ))
            })
            .collect::<Result<Vec<_>, RecordedError>>()?;
        self.keys.extend(made);
        let calibrated = &self.keys;
        let evidence = tracks
            .par_iter()
            .zip(&keys)
            .map(|(t, key)| {
                let noise = &calibrated[key].noise;
                evidence_for_track(&t.rows, &model, noise, &FitOptions::default())
            })
            .collect::<Result<Vec<ObjectEvidence>, EstimationError>>()?;
        // A scorer for every key with a track long enough for a profile.
        let has_profile = |e: &ObjectEvidence| e.fits.iter().any(Option::is_some);
        let mut needed: Vec<SamplingKey> = keys
            .iter()
            .zip(&evidence)
            .filter(|(k, e)| has_profile(e) && self.keys[k].scoring.is_none())
            .map(|(k, _)| *k)
            .collect();
        needed.sort();
        needed.dedup();
        let scorers = needed
            .par_iter()
            .map(|key| {
                let c = &self.keys[key];
                Ok((
                    *key,
                    Scoring::new(&c.scenario, &c.noise, &model, library, method, seed)?,
                ))
            })
            .collect::<Result<Vec<_>, RecordedError>>()?;
        for (key, scoring) in scorers {
            self.keys.get_mut(&key).expect("calibrated").scoring = Some(scoring);
        }
        let calibrated = &self.keys;
        tracks
            .par_iter()
            .zip(keys.par_iter())
            .zip(evidence.into_par_iter())
            .map(|((t, key), evidence)| {
                let posterior = if has_profile(&evidence) {
                    Some(
                        match calibrated[key].scoring.as_ref().expect("trained above") {
                            Scoring::Profile(scorer) => {
                                posterior(&scorer.log_likelihoods(&evidence))
                            }
                            Scoring::RateAware(classifier) => {
                                posterior(&classifier.log_likelihoods(&t.rows)?)
                            }
                        },
                    )
                } else {
                    None
                };
                Ok(TrackClass {
                    key: *key,
                    evidence,
                    posterior,
                })
            })
            .collect()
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

/// Classify `tracks` under `library` with `method`, each at its own [`SamplingKey`]; `seed`
/// seeds the calibrations, the Monte Carlo draws and the training sets.
pub fn classify_tracks(
    tracks: &[Track],
    model: &LinearModel,
    library: &ClassLibrary,
    method: RecordedMethod,
    seed: u64,
) -> Result<Classified, RecordedError> {
    if tracks.is_empty() {
        return Err(RecordedError::NoTracks);
    }
    let mut classifier = RecordedClassifier::new(model, library, method, seed);
    let refs: Vec<&Track> = tracks.iter().collect();
    let classes = classifier.classify(&refs)?;
    Ok(Classified {
        calibrations: classifier.calibrations(),
        tracks: classes,
    })
}
