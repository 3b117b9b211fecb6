//! Class-aware prediction with half the observations missing: learn what each Table 1 class
//! looks like at that rate from simulated objects, estimate the class of a new track, and
//! predict 10 s ahead with that class's input statistics instead of one blind process-noise
//! level — beside the class-blind prediction, with the truth.
//!
//! `cargo run --release -p jmpp-core --example class_aware_prediction`

use jmpp_core::classify::rate_aware::RateAwareClassifier;
use jmpp_core::classify::scorer::{Channel, ClassLibrary};
use jmpp_core::filter::kalman::DenseKalman;
use jmpp_core::filter::tracking::{filter_track, predict_ahead};
use jmpp_core::model::linear::LinearModel;
use jmpp_core::predict::class_aware::{
    predict_mixture, FilterBank, InputMoments, ProfileAwareKalman,
};
use jmpp_core::sim::calibration::calibrate_noise;
use jmpp_core::sim::simulation::{simulate_track, Scenario};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn main() {
    let mut scenario = Scenario::paper();
    scenario.observation_rate = 0.5;
    scenario.steps = 200;
    let model = LinearModel::paper(10.0);
    let library = ClassLibrary::from_scenario(&scenario);

    // Each class's input statistics: 32 profiles Θ drawn from its prior Ψ_c.
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let draws = InputMoments::class_draws(&library.priors, library.gamma, 1.0, 32, &mut rng);

    // Train the class estimate on 50 simulated objects per class at the data's rate.
    let noise = calibrate_noise(&scenario, &model, true, 20, 2);
    let mut classifier = RateAwareClassifier::new(
        &model,
        noise,
        Channel::ALL.to_vec(),
        FilterBank::new(&model, draws.clone(), scenario.dt),
    );
    classifier
        .train_on_simulated(&scenario, 50, 3)
        .expect("valid scenario");

    // One new object of each class: estimate its class, then predict 10 s from step 150.
    let blind = DenseKalman::new(model);
    for class in 0..library.len() {
        let track = simulate_track(&scenario, class, 1000 + class, 7);
        let estimated = classifier
            .estimate(&track.rows)
            .expect("folded input smooths");
        let aware = ProfileAwareKalman::new(&model, InputMoments::mean_of(&draws[estimated]), 1.0);
        let states = filter_track(&aware, &track.rows[..=150]);
        let (k, now) = *states.last().expect("measured rows");
        let (mut mixture, mut scratch) = (Vec::new(), Vec::new());
        predict_mixture(
            &model,
            &draws[estimated],
            &now,
            1.0,
            10,
            &mut mixture,
            &mut scratch,
        );
        let blind_states = filter_track(&blind, &track.rows[..=150]);
        let mut blind_ahead = Vec::new();
        predict_ahead(
            &blind,
            &blind_states.last().unwrap().1,
            1.0,
            10,
            &mut blind_ahead,
        );
        let truth = track.truth[k + 10];
        let show = |g: &jmpp_core::filter::kalman::Gaussian| {
            format!(
                "({:.0}, {:.0}) m, 95% half-widths ({:.0}, {:.0}) m",
                g.mean[0],
                g.mean[1],
                1.96 * g.cov[(0, 0)].sqrt(),
                1.96 * g.cov[(1, 1)].sqrt()
            )
        };
        println!(
            "{} (estimated: {}): truth in 10 s ({:.0}, {:.0}) m",
            library.names[class], library.names[estimated], truth[0], truth[1]
        );
        println!("  class-aware: {}", show(&mixture[9]));
        println!("  class-blind: {}", show(&blind_ahead[9]));
    }
}
