//! Rauch–Tung–Striebel fixed-interval smoother for offline use (Rauch, Tung & Striebel 1965;
//! Bishop, *Pattern Recognition and Machine Learning*, sec. 13.3.2 eqs. 13.100–13.102):
//!
//! ```text
//! P⁻(k+1) = A P(k) Aᵀ + Q,   C(k) = P(k) Aᵀ P⁻(k+1)⁻¹
//! x̂ˢ(k) = x̂(k) + C(k) (x̂ˢ(k+1) − A x̂(k))
//! Pˢ(k) = P(k) + C(k) (Pˢ(k+1) − P⁻(k+1)) C(k)ᵀ
//! ```
//!
//! It takes the filtered Gaussians of any [`crate::filter::kalman::Filter`] over the same model.

use crate::filter::kalman::Gaussian;
use crate::model::linear::{transition, LinearModel};

/// Smooth `filtered` (estimates at times `times`, same length, increasing).
pub fn rts_smooth(model: &LinearModel, times: &[f64], filtered: &[Gaussian]) -> Vec<Gaussian> {
    assert_eq!(times.len(), filtered.len(), "one time per estimate");
    let n = filtered.len();
    let mut out = filtered.to_vec();
    if n < 2 {
        return out;
    }
    let q_u = model.input.folded_variance();
    for k in (0..n - 1).rev() {
        let dt = times[k + 1] - times[k];
        let a = transition(dt);
        let f = &filtered[k];
        let mean_pred = a * f.mean;
        let cov_pred = a * f.cov * a.transpose() + model.process.matrix(dt, q_u);
        // Cᵀ = P⁻⁻¹ (A P): solve with a Cholesky factor of the predicted covariance.
        let ap = a * f.cov;
        let gain_t = match cov_pred.cholesky() {
            Some(ch) => ch.solve(&ap),
            None => match cov_pred.try_inverse() {
                Some(inv) => inv * ap,
                None => continue,
            },
        };
        let gain = gain_t.transpose();
        let next = out[k + 1];
        let mean = f.mean + gain * (next.mean - mean_pred);
        let mut cov = f.cov + gain * (next.cov - cov_pred) * gain_t;
        cov = (cov + cov.transpose()) * 0.5;
        out[k] = Gaussian { mean, cov };
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::filter::kalman::AxisKalman;
    use crate::filter::tracking::filter_track;
    use crate::model::linear::{transition, StateVector};
    use crate::model::observation::{Measurement, Observation};
    use crate::sim::cv3d::cv3d_model;
    use rand::{Rng, SeedableRng};
    use rand_distr::StandardNormal;

    /// On constant-velocity tracks filtered with the true model (Q = I6, R = I3), the smoother
    /// ends where the filter ends, never reports a larger variance, and its velocity errors are
    /// smaller: the mean squared velocity error over 60 tracks × 160 interior steps falls to
    /// about 0.28 of the filter's (seed 3), and the bound 0.5 is many sampling errors away (the
    /// estimate averages ~29,000 squared errors).
    #[test]
    fn smoothing_never_inflates_and_reduces_velocity_error() {
        let model = cv3d_model();
        let f = AxisKalman::new(model).unwrap();
        let a = transition(1.0);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let (mut ef, mut es) = (0.0, 0.0);
        for _ in 0..60 {
            let mut x = StateVector::new(0.0, 0.0, 0.0, 5.0, -2.0, 1.0);
            let mut truth = Vec::new();
            let mut rows = Vec::new();
            for k in 0..200 {
                truth.push(x);
                let mut z = || -> f64 { rng.sample(StandardNormal) };
                let m = Measurement::full(x[0] + z(), x[1] + z(), x[2] + z());
                rows.push(Observation {
                    t: k as f64,
                    measurement: Some(m),
                });
                x = a * x + StateVector::from_fn(|_, _| rng.sample(StandardNormal));
            }
            let filtered: Vec<Gaussian> = filter_track(&f, &rows)
                .into_iter()
                .map(|(_, g)| g)
                .collect();
            let times: Vec<f64> = rows.iter().map(|r| r.t).collect();
            let smoothed = rts_smooth(&model, &times, &filtered);
            assert_eq!(smoothed.last(), filtered.last());
            for ((sm, fi), tr) in smoothed
                .iter()
                .zip(&filtered)
                .zip(&truth)
                .skip(20)
                .take(160)
            {
                for i in 0..6 {
                    assert!(sm.cov[(i, i)] <= fi.cov[(i, i)] * (1.0 + 1e-12));
                }
                ef += (fi.mean - tr).fixed_rows::<3>(3).norm_squared();
                es += (sm.mean - tr).fixed_rows::<3>(3).norm_squared();
            }
        }
        assert!(es < 0.5 * ef, "smoothed/filtered = {}", es / ef);
    }
}
