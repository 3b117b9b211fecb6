//! Prediction accuracy as in the paper's Fig. 8: position RMSE of k-step predictions
//! `x̂(k+h | k)` against the true positions, from every row that has an estimate, and the
//! coverage of their 95% ellipsoids.

use crate::filter::{Filter, Gaussian};
use crate::metrics::PredictionScore;
use crate::model::StateVector;
use crate::tracking::predict_ahead;

/// Accumulate, for each horizon in `horizons` (steps of `step` seconds), the squared position
/// error of the prediction made from every estimate `(row, x̂)` in `states` whose target row
/// exists. `truth[k]` is the true state at row `k`; rows are evenly spaced by `step`.
/// `predictor` does the time updates (see [`crate::tracking::predictor_for`]).
pub fn prediction_errors<F: Filter<State = Gaussian>>(
    predictor: &F,
    states: &[(usize, Gaussian)],
    truth: &[StateVector],
    step: f64,
    horizons: &[usize],
    acc: &mut [PredictionScore],
) {
    score_predictions(
        |g, reach, out| predict_ahead(predictor, g, step, reach, out),
        states,
        truth,
        horizons,
        acc,
    )
}

/// [`prediction_errors`] with any predictor: `predict(x̂, h_max, out)` writes the predictions
/// for `h = 1..=h_max` into `out`.
pub fn score_predictions(
    mut predict: impl FnMut(&Gaussian, usize, &mut Vec<Gaussian>),
    states: &[(usize, Gaussian)],
    truth: &[StateVector],
    horizons: &[usize],
    acc: &mut [PredictionScore],
) {
    assert_eq!(horizons.len(), acc.len(), "one accumulator per horizon");
    let max_h = horizons.iter().copied().max().unwrap_or(0);
    let mut buffer = Vec::with_capacity(max_h);
    for (k, state) in states {
        let k = *k;
        if k + 1 >= truth.len() {
            continue;
        }
        let reach = max_h.min(truth.len() - 1 - k);
        predict(state, reach, &mut buffer);
        for (h, a) in horizons.iter().zip(acc.iter_mut()) {
            if *h >= 1 && *h <= reach {
                let g = &buffer[h - 1];
                let t = &truth[k + h];
                let e = [g.mean[0] - t[0], g.mean[1] - t[1], g.mean[2] - t[2]];
                a.add(e, &g.cov.fixed_view::<3, 3>(0, 0).into_owned());
            }
        }
    }
}
