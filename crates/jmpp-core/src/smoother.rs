//! Rauch–Tung–Striebel fixed-interval smoother for offline use (Rauch, Tung & Striebel 1965;
//! Bishop, *Pattern Recognition and Machine Learning*, sec. 13.3.2 eqs. 13.100–13.102):
//!
//! ```text
//! P⁻(k+1) = A P(k) Aᵀ + Q,   C(k) = P(k) Aᵀ P⁻(k+1)⁻¹
//! x̂ˢ(k) = x̂(k) + C(k) (x̂ˢ(k+1) − A x̂(k))
//! Pˢ(k) = P(k) + C(k) (Pˢ(k+1) − P⁻(k+1)) C(k)ᵀ
//! ```
//!
//! It takes the filtered Gaussians of any [`crate::filter::Filter`] over the same model.

use crate::filter::Gaussian;
use crate::model::{transition, LinearModel};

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
