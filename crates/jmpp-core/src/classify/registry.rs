//! The classifiers by name, typed: which [`ClassScorer`] a `--method` builds, what it needs
//! (a training set of simulated objects for QDA and the ensemble), and the seed offsets that
//! keep a training set's random streams apart from the data's.
//!
//! | method | scorer | paper |
//! |---|---|---|
//! | `jmpp` | eqs. (7)–(8) on the EM profile of the heading channel | the paper's Step 3 |
//! | `jmpp-all-channels` | the same on every channel | |
//! | `jmpp-marginal` | class-marginal likelihood of the heading changes (Monte Carlo over Θ) | departs: integrates Θ out |
//! | `jmpp-qda` | QDA on the EM profiles of every channel, trained on simulated objects | departs: supervised on simulation |
//! | `jmpp-ensemble` | product of `jmpp-qda` and `jmpp-marginal` | departs |

use crate::classify::scorer::{
    object_evidence, Channel, ClassLibrary, ClassScorer, MarginalLikelihood, ObjectEvidence,
    ProductOfExperts, ProfileBayes, Qda,
};
use crate::filter::tracking::{estimate_track, EstimationError, TrackEstimates};
use crate::model::linear::LinearModel;
use crate::profile::acceleration::{extract, EstimationNoise};
use crate::profile::fit::FitOptions;
use crate::sim::simulation::{simulate, Dimensions, Scenario, ScenarioError};
use rayon::prelude::*;

/// Seed offset of a training set: never the test set's streams.
pub const TRAINING_SEED_OFFSET: u64 = 1_000_003;
/// Objects per class in the training set of the supervised methods.
pub const TRAINING_OBJECTS_PER_CLASS: usize = 300;
/// Monte Carlo draws per class and channel of the marginal likelihood.
pub const MARGINAL_DRAWS: usize = 400;

/// A classifier of Step 3.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Method {
    /// The paper's eqs. (7)–(8) on the heading channel's EM profile.
    Jmpp,
    /// Eqs. (7)–(8) on every channel.
    JmppAllChannels,
    /// The class-marginal likelihood of the heading changes.
    JmppMarginal,
    /// QDA on the EM profiles of every channel.
    JmppQda,
    /// The product of QDA and the marginal likelihood.
    JmppEnsemble,
}

impl Method {
    /// Every method, in the order the tables list them.
    pub const ALL: [Method; 5] = [
        Method::Jmpp,
        Method::JmppAllChannels,
        Method::JmppMarginal,
        Method::JmppQda,
        Method::JmppEnsemble,
    ];
    /// Their names, as the command line and the tables write them.
    pub const NAMES: [&'static str; 5] = [
        "jmpp",
        "jmpp-all-channels",
        "jmpp-marginal",
        "jmpp-qda",
        "jmpp-ensemble",
    ];

    /// The method's name.
    pub fn name(self) -> &'static str {
        Self::NAMES[self as usize]
    }

    /// The method called `name`, if any.
    pub fn from_name(name: &str) -> Option<Method> {
        Self::NAMES
            .iter()
            .position(|n| *n == name)
            .map(|i| Self::ALL[i])
    }

    /// Whether the method is trained on simulated objects (QDA and the ensemble).
    pub fn needs_training(self) -> bool {
        matches!(self, Method::JmppQda | Method::JmppEnsemble)
    }
}

/// Profiled objects with their true classes: what the supervised methods learn from.
#[derive(Clone, Debug, Default)]
pub struct TrainingSet {
    /// Each object's Step 2 evidence.
    pub objects: Vec<ObjectEvidence>,
    /// Each object's class (index into the scenario's classes).
    pub labels: Vec<usize>,
}

/// Why a labelled set could not be made.
#[derive(Debug, thiserror::Error)]
pub enum TrainingError {
    /// The scenario is invalid.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// A track could not be filtered.
    #[error(transparent)]
    Estimation(#[from] EstimationError),
}

/// Simulate `scenario` with `seed` and profile every object: Step 1 (filter with `model`) and
/// Step 2 (accelerations and EM fits under `noise`); `extra` computes any further per-object
/// features from the row times and the filtered states (the baselines' features).
pub fn labelled_objects<X: Send>(
    scenario: &Scenario,
    model: &LinearModel,
    noise: &EstimationNoise,
    seed: u64,
    extra: impl Fn(&[f64], &TrackEstimates) -> X + Sync,
) -> Result<(TrainingSet, Vec<X>), TrainingError> {
    let tracks = simulate(scenario, seed)?;
    let options = FitOptions::default();
    let per_object: Vec<(ObjectEvidence, X)> = tracks
        .par_iter()
        .map(|t| {
            let e = estimate_track(model, &t.rows, false)?;
            let times: Vec<f64> = t.rows.iter().map(|r| r.t).collect();
            let evidence = object_evidence(extract(&e.states, &times), noise, &options);
            Ok((evidence, extra(&times, &e)))
        })
        .collect::<Result<_, TrainingError>>()?;
    let (objects, extras) = per_object.into_iter().unzip();
    Ok((
        TrainingSet {
            objects,
            labels: tracks.iter().map(|t| t.class).collect(),
        },
        extras,
    ))
}

/// The training set of `scenario`'s classes for the supervised methods:
/// [`TRAINING_OBJECTS_PER_CLASS`] objects per class, simulated with `seed +`
/// [`TRAINING_SEED_OFFSET`].
pub fn training_set(
    scenario: &Scenario,
    model: &LinearModel,
    noise: &EstimationNoise,
    seed: u64,
) -> Result<TrainingSet, TrainingError> {
    let mut training = scenario.clone();
    for c in &mut training.classes {
        c.objects = TRAINING_OBJECTS_PER_CLASS;
    }
    let (set, _) = labelled_objects(
        &training,
        model,
        noise,
        seed.wrapping_add(TRAINING_SEED_OFFSET),
        |_, _| (),
    )?;
    Ok(set)
}

/// Channels that carry information in a scenario (no vertical channel in 2D).
pub fn channels(dimensions: Dimensions) -> Vec<Channel> {
    match dimensions {
        Dimensions::Spatial => Channel::ALL.to_vec(),
        Dimensions::Planar => vec![Channel::Speed, Channel::Heading],
    }
}

/// A supervised method was asked for without a training set.
#[derive(Debug, thiserror::Error)]
#[error("{0} is trained on simulated objects and needs a training set")]
pub struct NeedsTraining(pub &'static str);

/// Build the classifier `method` under `library` on the channels `all`; QDA and the ensemble
/// need `train`.
pub fn build_scorer(
    method: Method,
    library: &ClassLibrary,
    all: &[Channel],
    train: Option<&TrainingSet>,
    seed: u64,
) -> Result<Box<dyn ClassScorer>, NeedsTraining> {
    let marginal =
        || MarginalLikelihood::new(library, vec![Channel::Heading], MARGINAL_DRAWS, seed);
    let qda = || {
        let t = train.ok_or(NeedsTraining(method.name()))?;
        Ok(Qda::train(
            &t.objects,
            &t.labels,
            library.len(),
            all.to_vec(),
        ))
    };
    Ok(match method {
        Method::Jmpp => Box::new(ProfileBayes {
            library: library.clone(),
            channels: vec![Channel::Heading],
        }),
        Method::JmppAllChannels => Box::new(ProfileBayes {
            library: library.clone(),
            channels: all.to_vec(),
        }),
        Method::JmppMarginal => Box::new(marginal()),
        Method::JmppQda => Box::new(qda()?),
        Method::JmppEnsemble => Box::new(ProductOfExperts(vec![
            Box::new(qda()?),
            Box::new(marginal()),
        ])),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_unknown_names_are_none() {
        for m in Method::ALL {
            assert_eq!(Method::from_name(m.name()), Some(m));
        }
        assert_eq!(Method::from_name("qda"), None);
    }

    #[test]
    fn a_supervised_method_without_training_is_an_error_not_a_panic() {
        let library = ClassLibrary::from_scenario(&Scenario::paper());
        let err = build_scorer(Method::JmppQda, &library, &Channel::ALL, None, 1)
            .err()
            .unwrap();
        assert!(err.to_string().contains("jmpp-qda"), "{err}");
        assert!(build_scorer(Method::Jmpp, &library, &Channel::ALL, None, 1).is_ok());
    }
}
