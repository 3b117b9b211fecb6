//! The shared experiment behind Tables 2 and 3 and Fig. 9: simulate a labelled test set (and a
//! separate training set for the supervised methods), run Steps 1–2, and classify with every
//! method.

use jmpp_core::acceleration::{calibrate_noise, EstimationNoise};
use jmpp_core::classify::{
    Channel, ClassLibrary, MarginalLikelihood, ObjectEvidence, ProductOfExperts, ProfileBayes, Qda,
};
use jmpp_core::model::LinearModel;
use jmpp_core::profile_fit::FitOptions;
use jmpp_core::profiling::{classify_all, decisions, evidence_for_tracks, Confusion};
use jmpp_core::simulation::{simulate, Scenario};

/// Seed offset of the training set: never the test set's streams.
pub const TRAINING_SEED_OFFSET: u64 = 1_000_003;
/// Seed offset of the noise calibration run.
pub const CALIBRATION_SEED_OFFSET: u64 = 2_000_003;
/// Objects per class in the training set of the supervised methods.
pub const TRAINING_OBJECTS_PER_CLASS: usize = 400;
/// Monte Carlo draws per class and channel of the marginal likelihood.
pub const MARGINAL_DRAWS: usize = 400;

/// One labelled, profiled set of objects.
pub struct LabelledSet {
    pub objects: Vec<ObjectEvidence>,
    pub labels: Vec<usize>,
}

/// Simulate and profile `scenario` with `seed`.
pub fn labelled_set(
    scenario: &Scenario,
    model: &LinearModel,
    noise: &EstimationNoise,
    seed: u64,
) -> anyhow::Result<LabelledSet> {
    let tracks = simulate(scenario, seed)?;
    let objects = evidence_for_tracks(
        tracks.iter().map(|t| t.rows.as_slice()).collect::<Vec<_>>(),
        model,
        noise,
        &FitOptions::default(),
    )?;
    Ok(LabelledSet {
        objects,
        labels: tracks.iter().map(|t| t.class).collect(),
    })
}

/// The result of one method.
pub struct MethodResult {
    pub name: String,
    pub confusion: Confusion,
}

/// Channels that carry information in a scenario (no vertical channel in 2D).
pub fn channels(scenario: &Scenario) -> Vec<Channel> {
    match scenario.dimensions {
        jmpp_core::simulation::Dimensions::Spatial => Channel::ALL.to_vec(),
        jmpp_core::simulation::Dimensions::Planar => vec![Channel::Speed, Channel::Heading],
    }
}

/// Calibrate the estimation noise for `scenario` (40 pulse-free tracks).
pub fn calibration(scenario: &Scenario, model: &LinearModel, seed: u64) -> EstimationNoise {
    calibrate_noise(
        scenario,
        model,
        40,
        seed.wrapping_add(CALIBRATION_SEED_OFFSET),
    )
}

/// Evaluate the jmpp methods (the paper's and the stronger ones) on `test`.
pub fn jmpp_methods(
    scenario: &Scenario,
    test: &LabelledSet,
    train: &LabelledSet,
    seed: u64,
) -> Vec<MethodResult> {
    let library = ClassLibrary::from_scenario(scenario);
    let classes = library.len();
    let all = channels(scenario);
    let mut out = Vec::new();
    let mut push = |name: &str, scorer: &dyn jmpp_core::classify::ClassScorer| {
        let d = decisions(&classify_all(scorer, &test.objects));
        out.push(MethodResult {
            name: name.to_string(),
            confusion: Confusion::new(&d, &test.labels, classes),
        });
    };
    let marginal = MarginalLikelihood::new(&library, vec![Channel::Heading], MARGINAL_DRAWS, seed);
    let qda = Qda::train(&train.objects, &train.labels, classes, all.clone());
    push(
        "jmpp",
        &ProfileBayes {
            library: library.clone(),
            channels: vec![Channel::Heading],
        },
    );
    push(
        "jmpp-all-channels",
        &ProfileBayes {
            library: library.clone(),
            channels: all.clone(),
        },
    );
    push("jmpp-marginal", &marginal);
    push("jmpp-qda", &qda);
    push("jmpp-ensemble", &ProductOfExperts(vec![&qda, &marginal]));
    out
}
