//! The class of a track at any observation rate, for the class-aware predictor
//! ([`crate::predict::class_aware`]). A departure from Step 3 of the paper, whose classifier reads the
//! EM profile Θ̂ of a fully observed track: with rows missing, the per-step acceleration series
//! smears a turn over the gap and Θ̂ drifts from the class's (Fig. 8 at r = 0.5 took a fifth of
//! class 3 for class 2). So the estimate here
//!
//! 1. reads two kinds of evidence: the EM profile `(logit λ̂, μ̂, ln σ̂²)` of every channel from
//!    RTS-smoothed states ([`crate::classify::scorer::profile_features`]), and per class `c > 1` the
//!    per-measurement log-likelihood ratio `(ln p(z | c) − ln p(z | 1)) / n` of a
//!    [`FilterBank`], which scores the measurements themselves and so widens its innovations
//!    over gaps instead of smearing anything;
//! 2. learns what these look like for each class **at the data's rate**: Gaussian
//!    class-conditional densities ([`GaussianDiscriminant`], i.e. QDA) fitted to the features of
//!    simulated objects of the known classes, observed at the same rate as the data.
//!
//! Training data are simulated by the caller (with a seed of its own, never the test data's);
//! [`RateAwareClassifier::features`] is what to compute on them, in parallel if wished.

use crate::classify::registry::TrainingError;
use crate::classify::scorer::{
    argmax, object_evidence, profile_features, Channel, GaussianDiscriminant,
};
use crate::filter::tracking::{estimate_track, EstimationError};
use crate::model::linear::LinearModel;
use crate::model::observation::Observation;
use crate::predict::class_aware::FilterBank;
use crate::profile::acceleration::{extract, EstimationNoise};
use crate::profile::fit::FitOptions;
use crate::sim::simulation::{simulate, Scenario};
use rayon::prelude::*;

/// The class estimate of [the module](self).
#[derive(Clone, Debug)]
pub struct RateAwareClassifier {
    model: LinearModel,
    noise: EstimationNoise,
    channels: Vec<Channel>,
    bank: FilterBank,
    discriminant: Option<GaussianDiscriminant>,
}

impl RateAwareClassifier {
    /// An untrained classifier: `noise` is the estimation noise of RTS-smoothed states at the
    /// data's rate ([`crate::sim::calibration::calibrate_noise`] with smoothing), `channels` those
    /// whose EM profiles are features, `bank` the class-aware filters of every class. Until
    /// [`train`](Self::train) it scores by the filter bank alone.
    pub fn new(
        model: &LinearModel,
        noise: EstimationNoise,
        channels: Vec<Channel>,
        bank: FilterBank,
    ) -> Self {
        RateAwareClassifier {
            model: *model,
            noise,
            channels,
            bank,
            discriminant: None,
        }
    }

    /// The features of one track; `None` when a channel has too few samples for an EM fit.
    pub fn features(&self, rows: &[Observation]) -> Result<Option<Vec<f64>>, EstimationError> {
        let times: Vec<f64> = rows.iter().map(|r| r.t).collect();
        let smoothed = estimate_track(&self.model, rows, true)?.states;
        let evidence = object_evidence(
            extract(&smoothed, &times),
            &self.noise,
            &FitOptions::default(),
        );
        let bank = self.bank.log_likelihoods(rows);
        let n = rows
            .iter()
            .filter(|r| r.measurement.is_some())
            .count()
            .max(1) as f64;
        Ok(profile_features(&evidence, &self.channels).map(|mut f| {
            f.extend(bank[1..].iter().map(|l| (l - bank[0]) / n));
            f
        }))
    }

    /// [`train`](Self::train) on `objects_per_class` objects of each of `scenario`'s classes,
    /// simulated with `seed` (never the data's seed): what to learn from when the data are
    /// at `scenario`'s interval and observation rate. Objects too short for every EM fit are
    /// left out.
    pub fn train_on_simulated(
        &mut self,
        scenario: &Scenario,
        objects_per_class: usize,
        seed: u64,
    ) -> Result<(), TrainingError> {
        let mut training = scenario.clone();
        for c in &mut training.classes {
            c.objects = objects_per_class;
        }
        let tracks = simulate(&training, seed)?;
        let features = tracks
            .par_iter()
            .map(|t| Ok(self.features(&t.rows)?.map(|f| (f, t.class))))
            .collect::<Result<Vec<_>, EstimationError>>()?;
        let (features, labels): (Vec<Vec<f64>>, Vec<usize>) =
            features.into_iter().flatten().unzip();
        self.train(&features, &labels);
        Ok(())
    }

    /// Fit the class-conditional densities to labelled features (`labels[i]` in `0..C`, the
    /// bank's classes).
    pub fn train(&mut self, features: &[Vec<f64>], labels: &[usize]) {
        self.discriminant = Some(GaussianDiscriminant::fit(
            features,
            labels,
            self.bank.classes(),
        ));
    }

    /// `ln p(evidence | c)` for every class (up to a common constant): the discriminant's on
    /// the features, or the filter bank's when the track is too short for every EM fit or the
    /// classifier is untrained.
    pub fn log_likelihoods(&self, rows: &[Observation]) -> Result<Vec<f64>, EstimationError> {
        Ok(match (&self.discriminant, self.features(rows)?) {
            (Some(d), Some(f)) => d.log_likelihoods(&f),
            _ => self.bank.log_likelihoods(rows),
        })
    }

    /// The most likely class.
    pub fn estimate(&self, rows: &[Observation]) -> Result<usize, EstimationError> {
        Ok(argmax(&self.log_likelihoods(rows)?))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::mobility::{table1_classes, GammaParameterisation};
    use crate::predict::class_aware::InputMoments;
    use crate::sim::calibration::calibrate_noise;
    use crate::sim::simulation::{simulate, Scenario};
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    /// Trained at r = 0.5 on 40 objects per class, the estimate is right for most of 60 test
    /// objects of another seed. The 3-class error rate measured in Fig. 8 at that rate is about
    /// 7% (300 objects, seeds 1–5); with the smaller training set here we ask for at least 48
    /// of 60, i.e. 80%, more than 3 binomial standard errors (3·√(0.07·0.93/60) ≈ 0.10) below
    /// 93%.
    #[test]
    fn trained_at_the_data_rate_it_classifies_intermittent_tracks() {
        let mut s = Scenario::paper();
        s.steps = 200;
        s.observation_rate = 0.5;
        let model = LinearModel::paper(10.0);
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let draws = InputMoments::class_draws(
            &table1_classes(),
            GammaParameterisation::ShapeScale,
            1.0,
            16,
            &mut rng,
        );
        let noise = calibrate_noise(&s, &model, true, 10, 3);
        let mut classifier = RateAwareClassifier::new(
            &model,
            noise,
            Channel::ALL.to_vec(),
            FilterBank::new(&model, draws, 1.0),
        );
        classifier.train_on_simulated(&s, 40, 11).unwrap();
        let mut test = s.clone();
        test.classes.iter_mut().for_each(|c| c.objects = 20);
        let tracks = simulate(&test, 12).unwrap();
        let right = tracks
            .iter()
            .filter(|t| classifier.estimate(&t.rows).unwrap() == t.class)
            .count();
        assert!(right >= 48, "{right} of 60");
    }
}
