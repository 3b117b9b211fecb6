//! Prediction accuracy as in the paper's Fig. 8: position RMSE of k-step predictions
//! `x̂(k+h | k)` against the true positions, from every row that has an estimate, and the
//! coverage of their 95% ellipsoids.

use crate::eval::metrics::PredictionScore;
use crate::filter::kalman::{Filter, Gaussian};
use crate::filter::tracking::predict_ahead;
use crate::model::linear::StateVector;
use crate::numeric::chi_square::CHI2_3_95;
use nalgebra::Matrix3;

/// Accumulate, for each horizon in `horizons` (steps of `step` seconds), the squared position
/// error of the prediction made from every estimate `(row, x̂)` in `states` whose target row
/// exists. `truth[k]` is the true state at row `k`; rows are evenly spaced by `step`.
/// `predictor` does the time updates (see [`crate::filter::tracking::predictor_for`]).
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
    predict: impl FnMut(&Gaussian, usize, &mut Vec<Gaussian>),
    states: &[(usize, Gaussian)],
    truth: &[StateVector],
    horizons: &[usize],
    acc: &mut [PredictionScore],
) {
    assert_eq!(horizons.len(), acc.len(), "one accumulator per horizon");
    for_each_prediction(predict, states, truth, horizons, |i, e, p| acc[i].add(e, p));
}

/// Call `visit(i, e, P)` for every prediction of horizon `horizons[i]` made from an estimate in
/// `states` whose target row exists: `e` is the position error, `P` the predicted position
/// covariance.
pub fn for_each_prediction(
    mut predict: impl FnMut(&Gaussian, usize, &mut Vec<Gaussian>),
    states: &[(usize, Gaussian)],
    truth: &[StateVector],
    horizons: &[usize],
    mut visit: impl FnMut(usize, [f64; 3], &Matrix3<f64>),
) {
    let max_h = horizons.iter().copied().max().unwrap_or(0);
    let mut buffer = Vec::with_capacity(max_h);
    for (k, state) in states {
        let k = *k;
        if k + 1 >= truth.len() {
            continue;
        }
        let reach = max_h.min(truth.len() - 1 - k);
        predict(state, reach, &mut buffer);
        for (i, h) in horizons.iter().enumerate() {
            if *h >= 1 && *h <= reach {
                let g = &buffer[h - 1];
                let t = &truth[k + h];
                let e = [g.mean[0] - t[0], g.mean[1] - t[1], g.mean[2] - t[2]];
                visit(i, e, &g.cov.fixed_view::<3, 3>(0, 0).into_owned());
            }
        }
    }
}

/// The factor `κ` by which predicted covariances must be scaled for their 95% ellipsoids to
/// hold 95% of `distances` (squared Mahalanobis distances of predictions made on a calibration
/// set): `κ = q̂₀.₉₅ / χ²₃(0.95)`, with `q̂₀.₉₅` the empirical 95% quantile (the
/// `⌈0.95·(n+1)⌉`-th smallest, the split-conformal rule of Vovk et al. 2005, Lei et al. 2018,
/// which gives at least 95% coverage on exchangeable new data). `None` when there are fewer
/// than 20 distances. Reorders `distances`.
pub fn region_scale(distances: &mut [f64]) -> Option<f64> {
    let n = distances.len();
    if n < 20 {
        return None;
    }
    let rank = ((0.95 * (n + 1) as f64).ceil() as usize).min(n);
    let (_, q, _) = distances.select_nth_unstable_by(rank - 1, f64::total_cmp);
    Some(*q / CHI2_3_95)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::eval::metrics::mahalanobis_squared;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, StandardNormal};

    /// Gaussian errors need no scaling: κ is 1 within the sampling error of a 95% quantile,
    /// `√(p(1−p)/n) / f(q)` with `f(q) ≈ 0.0154` the χ²₃ density at its 95% point (≈ 0.029 in
    /// κ for n = 4000; we allow 4 of those). Errors twice as spread need κ = 4, exactly.
    #[test]
    fn region_scale_is_one_for_gaussian_errors() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let p = Matrix3::identity();
        let mut d: Vec<f64> = (0..4000)
            .map(|_| {
                let e: [f64; 3] = std::array::from_fn(|_| StandardNormal.sample(&mut rng));
                mahalanobis_squared(e, &p)
            })
            .collect();
        let mut wide: Vec<f64> = d.iter().map(|x| 4.0 * x).collect();
        let k = region_scale(&mut d).unwrap();
        assert!((k - 1.0).abs() < 4.0 * 0.029, "{k}");
        assert!((region_scale(&mut wide).unwrap() - 4.0 * k).abs() < 1e-12);
        assert_eq!(region_scale(&mut [1.0; 19]), None);
    }
}
