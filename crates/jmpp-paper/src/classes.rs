//! The shared experiment behind Tables 2 and 3 and Fig. 9: simulate a labelled test set (and a
//! separate training set for the supervised methods), run Steps 1–2, and classify with every
//! method.

use jmpp_baselines::assignment::map_to_labels;
use jmpp_baselines::logistic::Logistic;
use jmpp_baselines::{clustering, gp, mpo};
use jmpp_core::classify::registry::channels;
use jmpp_core::classify::registry::{
    build_scorer, labelled_objects, Method, TrainingSet, TRAINING_OBJECTS_PER_CLASS,
    TRAINING_SEED_OFFSET,
};
use jmpp_core::classify::scorer::{ClassLibrary, ClassScorer};
use jmpp_core::model::linear::LinearModel;
use jmpp_core::profile::acceleration::EstimationNoise;
use jmpp_core::profile::batch::{classify_all, decisions, Confusion};
use jmpp_core::sim::calibration::calibrate;
use jmpp_core::sim::simulation::Scenario;

/// One labelled, profiled set of objects, with the features of the supervised baselines.
pub struct LabelledSet {
    /// Each object's Step 2 evidence and true class.
    pub set: TrainingSet,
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
    let (set, features) = labelled_objects(scenario, model, noise, seed, |times, e| {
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
        (mpo::features(&fixes), gp::features(&ts, &speed, &heading))
    })?;
    let (mpo, gp) = features.into_iter().unzip();
    Ok(LabelledSet { set, mpo, gp })
}

/// The baselines of Table 3 on `test`, supervised ones trained on `train`.
pub fn baseline_methods(
    scenario: &Scenario,
    test: &LabelledSet,
    train: &LabelledSet,
    seed: u64,
) -> Vec<MethodResult> {
    let classes = scenario.classes.len();
    let dims = channels(scenario.dimensions).len();
    let series: Vec<_> = test.set.objects.iter().map(|o| &o.series).collect();
    let pooled = clustering::pool(&series, dims);
    let n = test.set.objects.len();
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
        let model = Logistic::train(train_f, &train.set.labels, classes, 1e-3);
        test_f.iter().map(|f| model.predict(f)).collect()
    };
    let result = |name: &str, d: Vec<usize>| MethodResult {
        name: name.to_string(),
        confusion: Confusion::new(&d, &test.set.labels, classes),
    };
    vec![
        result("kmeans", map_to_labels(&km, &test.set.labels, classes)),
        result("fcm", map_to_labels(&fcm, &test.set.labels, classes)),
        result("mpo", supervised(&train.mpo, &test.mpo)),
        result("gp", supervised(&train.gp, &test.gp)),
    ]
}

/// The result of one method.
pub struct MethodResult {
    /// The method's name.
    pub name: String,
    /// Its confusion matrix on the test set.
    pub confusion: Confusion,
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
    let all = channels(scenario.dimensions);
    let mut out = Vec::new();
    let mut push = |name: &str, scorer: &dyn ClassScorer| {
        let d = decisions(&classify_all(scorer, &test.set.objects));
        out.push(MethodResult {
            name: name.to_string(),
            confusion: Confusion::new(&d, &test.set.labels, classes),
        });
    };
    for method in Method::ALL {
        let scorer = build_scorer(method, &library, &all, Some(&train.set), seed)
            .expect("a training set is given");
        push(method.name(), scorer.as_ref());
    }
    out
}

/// Every method of Table 3 on `scenario` with `seed`: calibrate, simulate the test set and a
/// separate training set, profile both, classify.
pub fn all_methods(
    scenario: &Scenario,
    model: &LinearModel,
    seed: u64,
    bar: &jmpp_args::output::ProgressBar,
) -> anyhow::Result<Vec<MethodResult>> {
    let noise = calibrate(scenario, model, false, seed);
    let test = labelled_set(scenario, model, &noise, seed)?;
    bar.inc(1);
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
    bar.inc(1);
    let mut methods = jmpp_methods(scenario, &test, &train, seed);
    bar.inc(1);
    methods.extend(baseline_methods(scenario, &test, &train, seed));
    bar.inc(1);
    Ok(methods)
}

/// The steps [`all_methods`] ticks its progress bar by: the test set, the training set, the
/// jmpp methods, the baselines.
pub const ALL_METHODS_STEPS: u64 = 4;
