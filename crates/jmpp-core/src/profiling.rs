//! Steps 1–3 chained for a set of tracks: filter, extract accelerations, fit profiles, and
//! the confusion matrix of a classifier against known labels.

use crate::acceleration::{extract, EstimationNoise};
use crate::classify::{argmax, object_evidence, posterior, ClassScorer, ObjectEvidence};
use crate::model::LinearModel;
use crate::observation::Observation;
use crate::profile_fit::FitOptions;
use crate::tracking::{estimate_track, EstimationError};
use rayon::prelude::*;

/// Steps 1 and 2 and the EM fits for every track (in parallel).
pub fn evidence_for_tracks<'a>(
    tracks: impl IntoParallelIterator<Item = &'a [Observation]>,
    model: &LinearModel,
    noise: &EstimationNoise,
    options: &FitOptions,
) -> Result<Vec<ObjectEvidence>, EstimationError> {
    tracks
        .into_par_iter()
        .map(|rows| {
            let e = estimate_track(model, rows, false)?;
            let times: Vec<f64> = rows.iter().map(|r| r.t).collect();
            Ok(object_evidence(extract(&e.states, &times), noise, options))
        })
        .collect()
}

/// Classify every object: the posterior of each (in parallel).
pub fn classify_all(scorer: &dyn ClassScorer, objects: &[ObjectEvidence]) -> Vec<Vec<f64>> {
    objects
        .par_iter()
        .map(|o| posterior(&scorer.log_likelihoods(o)))
        .collect()
}

/// Confusion matrix `m[predicted][actual]` (the paper's Table 2 layout).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Confusion {
    /// Counts, rows predicted, columns actual.
    pub counts: Vec<Vec<usize>>,
}

impl Confusion {
    /// Count predictions against labels.
    pub fn new(predicted: &[usize], actual: &[usize], classes: usize) -> Self {
        let mut counts = vec![vec![0; classes]; classes];
        for (&p, &a) in predicted.iter().zip(actual) {
            counts[p][a] += 1;
        }
        Confusion { counts }
    }

    /// Classification success rate: the fraction on the diagonal.
    pub fn csr(&self) -> f64 {
        let total: usize = self.counts.iter().flatten().sum();
        let diag: usize = (0..self.counts.len()).map(|i| self.counts[i][i]).sum();
        diag as f64 / total.max(1) as f64
    }
}

/// The most probable class of each posterior.
pub fn decisions(posteriors: &[Vec<f64>]) -> Vec<usize> {
    posteriors.iter().map(|p| argmax(p)).collect()
}
