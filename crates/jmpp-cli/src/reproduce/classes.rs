//! The shared experiment behind Tables 2 and 3 and Fig. 9: simulate a labelled test set (and a
//! separate training set for the supervised methods), run Steps 1–2, and classify with every
//! method.

use jmpp_baselines::assignment::map_to_labels;
use jmpp_baselines::logistic::Logistic;
use jmpp_baselines::{clustering, gp, mpo};
use jmpp_core::classify::scorer::{
    object_evidence, Channel, ClassLibrary, ClassScorer, MarginalLikelihood, ObjectEvidence,
    ProductOfExperts, ProfileBayes, Qda,
};
use jmpp_core::filter::tracking::estimate_track;
use jmpp_core::model::linear::LinearModel;
use jmpp_core::profile::acceleration::{calibrate_noise, extract, EstimationNoise};
use jmpp_core::profile::batch::{classify_all, decisions, Confusion};
use jmpp_core::profile::fit::FitOptions;
use jmpp_core::sim::simulation::{simulate, Scenario};
use rayon::prelude::*;

/// Seed offset of the training set: never the test set's streams.
pub const TRAINING_SEED_OFFSET: u64 = 1_000_003;
/// Seed offset of the noise calibration run.
pub const CALIBRATION_SEED_OFFSET: u64 = 2_000_003;
/// Objects per class in the training set of the supervised methods.
pub const TRAINING_OBJECTS_PER_CLASS: usize = 300;
/// Monte Carlo draws per class and channel of the marginal likelihood.
pub const MARGINAL_DRAWS: usize = 400;

/// One labelled, profiled set of objects, with the features of the supervised baselines.
pub struct LabelledSet {
    pub objects: Vec<ObjectEvidence>,
    pub labels: Vec<usize>,
    /// MPO features per object.
    pub mpo: Vec<Vec<f64>>,
    /// GP features per object.
    pub gp: Vec<Vec<f64>>,
}

/// Simulate and profile `scenario` with `seed`: Step 1 (filter), Step 2 (accelerations and
/// EM fits), and the baselines' features from the same filtered states.
pub fn labelled_set(
    scenario: &Scenario,
    model: &LinearModel,
    noise: &EstimationNoise,
    seed: u64,
) -> anyhow::Result<LabelledSet> {
    let tracks = simulate(scenario, seed)?;
    let options = FitOptions::default();
    let per_object: Vec<(ObjectEvidence, Vec<f64>, Vec<f64>)> = tracks
        .par_iter()
        .map(|t| {
            let e = estimate_track(model, &t.rows, false)?;
            let times: Vec<f64> = t.rows.iter().map(|r| r.t).collect();
            let evidence = object_evidence(extract(&e.states, &times), noise, &options);
            let fixes: Vec<(f64, f64, f64)> = e
                .states
                .iter()
                .map(|(k, g)| (times[*k], g.mean[0], g.mean[1]))
                .collect();
            let ts: Vec<f64> = e.states.iter().map(|(k, _)| times[*k]).collect();
            let speed: Vec<f64> = e
                .states
                .iter()
                .map(|(_, g)| g.mean[3].hypot(g.mean[4]))
                .collect();
            let heading: Vec<f64> = e
                .states
                .iter()
                .map(|(_, g)| g.mean[4].atan2(g.mean[3]))
                .collect();
            Ok((
                evidence,
                mpo::features(&fixes),
                gp::features(&ts, &speed, &heading),
            ))
        })
        .collect::<anyhow::Result<_>>()?;
    let mut set = LabelledSet {
        objects: Vec::with_capacity(per_object.len()),
        labels: tracks.iter().map(|t| t.class).collect(),
        mpo: Vec::new(),
        gp: Vec::new(),
    };
    for (e, m, g) in per_object {
        set.objects.push(e);
        set.mpo.push(m);
        set.gp.push(g);
    }
    Ok(set)
}

/// The baselines of Table 3 on `test`, supervised ones trained on `train`.
pub fn baseline_methods(
    scenario: &Scenario,
    test: &LabelledSet,
    train: &LabelledSet,
    seed: u64,
) -> Vec<MethodResult> {
    let classes = scenario.classes.len();
    let dims = channels(scenario).len();
    let series: Vec<_> = test.objects.iter().map(|o| &o.series).collect();
    let pooled = clustering::pool(&series, dims);
    let n = test.objects.len();
    let km = clustering::majority(
        &clustering::kmeans(&pooled.points, classes, 5, seed),
        &pooled.owner,
        n,
        classes,
    );
    let fcm = clustering::summed_membership(
        &clustering::fuzzy_cmeans(&pooled.points, classes, seed),
        &pooled.owner,
        n,
        classes,
    );
    let supervised = |train_f: &[Vec<f64>], test_f: &[Vec<f64>]| -> Vec<usize> {
        let model = Logistic::train(train_f, &train.labels, classes, 1e-3);
        test_f.iter().map(|f| model.predict(f)).collect()
    };
    let result = |name: &str, d: Vec<usize>| MethodResult {
        name: name.to_string(),
        confusion: Confusion::new(&d, &test.labels, classes),
    };
    vec![
        result("kmeans", map_to_labels(&km, &test.labels, classes)),
        result("fcm", map_to_labels(&fcm, &test.labels, classes)),
        result("mpo", supervised(&train.mpo, &test.mpo)),
        result("gp", supervised(&train.gp, &test.gp)),
    ]
}

/// The result of one method.
pub struct MethodResult {
    pub name: String,
    pub confusion: Confusion,
}

/// Channels that carry information in a scenario (no vertical channel in 2D).
pub fn channels(scenario: &Scenario) -> Vec<Channel> {
    match scenario.dimensions {
        jmpp_core::sim::simulation::Dimensions::Spatial => Channel::ALL.to_vec(),
        jmpp_core::sim::simulation::Dimensions::Planar => vec![Channel::Speed, Channel::Heading],
    }
}

/// Calibrate the estimation noise for `scenario` (40 pulse-free tracks), for filtered states
/// or, with `smooth`, RTS-smoothed ones.
pub fn calibration(
    scenario: &Scenario,
    model: &LinearModel,
    smooth: bool,
    seed: u64,
) -> EstimationNoise {
    calibrate_noise(
        scenario,
        model,
        smooth,
        40,
        seed.wrapping_add(CALIBRATION_SEED_OFFSET),
    )
}

/// The jmpp classifiers, by name: the paper's pipeline on the heading channel, the same on all
/// channels, the class-marginal likelihood (heading channel), QDA on the EM profiles of all
/// channels, and the product of the last two.
pub const JMPP_METHODS: [&str; 5] = [
    "jmpp",
    "jmpp-all-channels",
    "jmpp-marginal",
    "jmpp-qda",
    "jmpp-ensemble",
];

/// Build the classifier `name` (one of [`JMPP_METHODS`]); QDA and the ensemble need `train`.
pub fn build_scorer(
    name: &str,
    library: &ClassLibrary,
    all: &[Channel],
    train: Option<&LabelledSet>,
    seed: u64,
) -> Box<dyn ClassScorer> {
    let marginal =
        || MarginalLikelihood::new(library, vec![Channel::Heading], MARGINAL_DRAWS, seed);
    let qda = || {
        let t = train.expect("QDA needs a training set");
        Qda::train(&t.objects, &t.labels, library.len(), all.to_vec())
    };
    match name {
        "jmpp" => Box::new(ProfileBayes {
            library: library.clone(),
            channels: vec![Channel::Heading],
        }),
        "jmpp-all-channels" => Box::new(ProfileBayes {
            library: library.clone(),
            channels: all.to_vec(),
        }),
        "jmpp-marginal" => Box::new(marginal()),
        "jmpp-qda" => Box::new(qda()),
        "jmpp-ensemble" => Box::new(ProductOfExperts(vec![
            Box::new(qda()),
            Box::new(marginal()),
        ])),
        other => panic!("unknown method {other}"),
    }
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
    let mut push = |name: &str, scorer: &dyn ClassScorer| {
        let d = decisions(&classify_all(scorer, &test.objects));
        out.push(MethodResult {
            name: name.to_string(),
            confusion: Confusion::new(&d, &test.labels, classes),
        });
    };
    for name in JMPP_METHODS {
        let scorer = build_scorer(name, &library, &all, Some(train), seed);
        push(name, scorer.as_ref());
    }
    out
}

/// Every method of Table 3 on `scenario` with `seed`: calibrate, simulate the test set and a
/// separate training set, profile both, classify.
pub fn all_methods(
    scenario: &Scenario,
    model: &LinearModel,
    seed: u64,
) -> anyhow::Result<Vec<MethodResult>> {
    let noise = calibration(scenario, model, false, seed);
    let test = labelled_set(scenario, model, &noise, seed)?;
    let mut training = scenario.clone();
    for c in &mut training.classes {
        c.objects = TRAINING_OBJECTS_PER_CLASS;
    }
    let train = labelled_set(
        &training,
        model,
        &noise,
        seed.wrapping_add(TRAINING_SEED_OFFSET),
    )?;
    let mut methods = jmpp_methods(scenario, &test, &train, seed);
    methods.extend(baseline_methods(scenario, &test, &train, seed));
    Ok(methods)
}
