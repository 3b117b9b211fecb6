//! Steps 1–3 on recorded tracks with a class library: the library call behind
//! `jmpp profile FILES --classes LIB`. The estimation noise is calibrated on pulse-free movers
//! like the data (its median interval, its dimensionality, the model's noises,
//! [`crate::sim::calibration`]); each track is filtered, its accelerations extracted and its
//! profile fitted (Steps 1–2), and the chosen [`Method`] gives its class posterior (Step 3).

use crate::classify::registry::{build_scorer, channels, training_set, Method, TrainingError};
use crate::classify::scorer::{posterior, ClassLibrary, ObjectEvidence};
use crate::filter::tracking::EstimationError;
use crate::model::linear::LinearModel;
use crate::model::observation::{median_interval, Track};
use crate::numeric::median::median_high;
use crate::profile::acceleration::EstimationNoise;
use crate::profile::batch::evidence_for_tracks;
use crate::profile::fit::FitOptions;
use crate::sim::calibration::{calibrate, scenario_for_model, UnsimulatedNoise};
use crate::sim::simulation::{ClassSpec, Dimensions, Scenario};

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
/// median interval), planar when every track is horizontal-only, with the library's classes (300
/// objects each, for a training set).
pub fn calibration_scenario_for(
    tracks: &[Track],
    model: &LinearModel,
    library: &ClassLibrary,
) -> Result<Scenario, RecordedError> {
    let mut steps: Vec<f64> = tracks.iter().map(|t| median_interval(&t.rows)).collect();
    let dt = median_high(&mut steps).ok_or(RecordedError::NoTracks)?;
    let planar = tracks.iter().all(|t| t.is_horizontal_only());
    calibration_scenario_at(model, library, dt, planar)
}

/// The calibration scenario of [`calibration_scenario_for`] for data not yet seen: sampled
/// every `dt` seconds, planar or not as given (what a live stream's settings say).
pub fn calibration_scenario_at(
    model: &LinearModel,
    library: &ClassLibrary,
    dt: f64,
    planar: bool,
) -> Result<Scenario, RecordedError> {
    if !(1e-3..=3600.0).contains(&dt) {
        return Err(RecordedError::Interval(dt));
    }
    let mut scenario = scenario_for_model(model)?;
    scenario.dt = dt;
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
    planar: bool,
}

impl Default for TrackSampling {
    fn default() -> Self {
        TrackSampling {
            intervals: Vec::new(),
            planar: true,
        }
    }
}

impl TrackSampling {
    /// Count one track.
    pub fn add(&mut self, track: &Track) {
        self.intervals.push(median_interval(&track.rows));
        self.planar &= track.is_horizontal_only();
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
        calibration_scenario_at(model, library, dt, self.planar)
    }
}

/// Step 3 for recorded tracks, set up once (noise calibrated, scorer built and trained) and
/// then applied to any number of tracks, in batches: what [`classify_tracks`] does, without
/// holding every track's evidence.
pub struct RecordedClassifier {
    /// The calibration scenario.
    pub scenario: Scenario,
    /// The calibrated estimation noise.
    pub noise: EstimationNoise,
    scorer: Box<dyn crate::classify::scorer::ClassScorer>,
}

impl RecordedClassifier {
    /// Calibrate at `scenario` (from [`calibration_scenario_for`] or [`TrackSampling`]) and
    /// build `method`'s scorer for `library`; `seed` seeds the calibration, the Monte Carlo
    /// draws and the training set.
    pub fn new(
        scenario: Scenario,
        model: &LinearModel,
        library: &ClassLibrary,
        method: Method,
        seed: u64,
    ) -> Result<Self, RecordedError> {
        let noise = calibrate(&scenario, model, false, seed);
        let train = if method.needs_training() {
            Some(training_set(&scenario, model, &noise, seed)?)
        } else {
            None
        };
        let scorer = build_scorer(
            method,
            library,
            &channels(scenario.dimensions),
            train.as_ref(),
            seed,
        )
        .expect("a training set is made for the methods that need one");
        Ok(RecordedClassifier {
            scenario,
            noise,
            scorer,
        })
    }

    /// Each track's Step 2 evidence and class posterior (tracks in parallel).
    pub fn classify<'a>(
        &self,
        model: &LinearModel,
        tracks: impl rayon::iter::IntoParallelIterator<
            Item = &'a [crate::model::observation::Observation],
        >,
    ) -> Result<(Vec<ObjectEvidence>, Vec<Vec<f64>>), RecordedError> {
        let objects = evidence_for_tracks(tracks, model, &self.noise, &FitOptions::default())?;
        let posteriors = objects
            .iter()
            .map(|o| posterior(&self.scorer.log_likelihoods(o)))
            .collect();
        Ok((objects, posteriors))
    }
}

/// Classify `tracks` under `library` with `method`; `seed` seeds the calibration, the Monte
/// Carlo draws and the training set.
pub fn classify_tracks(
    tracks: &[Track],
    model: &LinearModel,
    library: &ClassLibrary,
    method: Method,
    seed: u64,
) -> Result<Classified, RecordedError> {
    let scenario = calibration_scenario_for(tracks, model, library)?;
    let classifier = RecordedClassifier::new(scenario, model, library, method, seed)?;
    let (objects, posteriors) = classifier.classify(
        model,
        tracks.iter().map(|t| t.rows.as_slice()).collect::<Vec<_>>(),
    )?;
    Ok(Classified {
        scenario: classifier.scenario,
        noise: classifier.noise,
        objects,
        posteriors,
    })
}
