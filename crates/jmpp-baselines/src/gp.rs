//! GP: per-trajectory Gaussian-process hyper-parameters as features (the paper: "we trained a
//! Gaussian process for the observed trajectories ... and classified the objects based on the
//! obtained GP parameters").
//!
//! For the speed series and the (unwrapped) heading series of a trajectory, a GP with constant
//! mean (the series mean), a Matérn-3/2 covariance `σ_f² (1 + √3 τ/ℓ) e^{−√3 τ/ℓ}` and white
//! noise `σ_n²` is fitted by maximising the exact log marginal likelihood over
//! `(ln σ_f², ln ℓ, ln σ_n²)` (Nelder–Mead from a data-driven start). The likelihood is
//! evaluated in O(n) through the Matérn-3/2 kernel's state-space form (Hartikainen & Särkkä,
//! "Kalman filtering and smoothing solutions to temporal Gaussian process regression models",
//! 2010) — the same number as the O(n³) Cholesky form, on irregular times too. Where the paper
//! is silent we chose the kernel (Matérn-3/2 rather than squared-exponential: exact O(n)
//! likelihood, and the usual choice for rough motion series) and the six log
//! hyper-parameters as features.

use crate::nelder_mead::minimise;

/// Exact log marginal likelihood of `(t, y)` under a zero-mean Matérn-3/2 GP with
/// `(σ_f², ℓ, σ_n²)` plus white noise, by the state-space Kalman filter.
pub fn matern32_log_likelihood(t: &[f64], y: &[f64], signal: f64, length: f64, noise: f64) -> f64 {
    let lam = 3f64.sqrt() / length;
    // Stationary covariance of [f, f'].
    let (p00, p11) = (signal, lam * lam * signal);
    let (mut m0, mut m1) = (0.0, 0.0);
    let (mut c00, mut c01, mut c11) = (p00, 0.0, p11);
    let mut ll = 0.0;
    let ln_2pi = (2.0 * std::f64::consts::PI).ln();
    for k in 0..y.len() {
        if k > 0 {
            let dt = t[k] - t[k - 1];
            let e = (-lam * dt).exp();
            let a = [
                [e * (1.0 + lam * dt), e * dt],
                [-e * lam * lam * dt, e * (1.0 - lam * dt)],
            ];
            let (n0, n1) = (a[0][0] * m0 + a[0][1] * m1, a[1][0] * m0 + a[1][1] * m1);
            m0 = n0;
            m1 = n1;
            // C ← A C Aᵀ + (P∞ − A P∞ Aᵀ).
            let ac = |c: [[f64; 2]; 2]| {
                let t00 = a[0][0] * c[0][0] + a[0][1] * c[1][0];
                let t01 = a[0][0] * c[0][1] + a[0][1] * c[1][1];
                let t10 = a[1][0] * c[0][0] + a[1][1] * c[1][0];
                let t11 = a[1][0] * c[0][1] + a[1][1] * c[1][1];
                [
                    [t00 * a[0][0] + t01 * a[0][1], t00 * a[1][0] + t01 * a[1][1]],
                    [t10 * a[0][0] + t11 * a[0][1], t10 * a[1][0] + t11 * a[1][1]],
                ]
            };
            let cc = ac([[c00, c01], [c01, c11]]);
            let pp = ac([[p00, 0.0], [0.0, p11]]);
            c00 = cc[0][0] + p00 - pp[0][0];
            c01 = cc[0][1] - pp[0][1];
            c11 = cc[1][1] + p11 - pp[1][1];
        }
        let s = c00 + noise;
        let v = y[k] - m0;
        ll -= 0.5 * (ln_2pi + s.ln() + v * v / s);
        let (k0, k1) = (c00 / s, c01 / s);
        m0 += k0 * v;
        m1 += k1 * v;
        let (n00, n01, n11) = (c00 - k0 * c00, c01 - k0 * c01, c11 - k1 * c01);
        c00 = n00;
        c01 = n01;
        c11 = n11;
    }
    ll
}

/// Fitted `(ln σ_f², ln ℓ, ln σ_n²)` of one series (mean removed).
pub fn fit_series(t: &[f64], y: &[f64]) -> [f64; 3] {
    let n = y.len().max(1) as f64;
    let mean = y.iter().sum::<f64>() / n;
    let centred: Vec<f64> = y.iter().map(|v| v - mean).collect();
    let var = (centred.iter().map(|v| v * v).sum::<f64>() / n).max(1e-12);
    let span = (t.last().copied().unwrap_or(1.0) - t.first().copied().unwrap_or(0.0)).max(1e-9);
    let dt = span / (n - 1.0).max(1.0);
    let objective = |p: &[f64; 3]| {
        // Keep the search inside sane bounds: length between a step and 10 spans.
        if p[1] < (0.3 * dt).ln() || p[1] > (10.0 * span).ln() || p[0] > (1e6 * var).ln() {
            return f64::INFINITY;
        }
        -matern32_log_likelihood(t, &centred, p[0].exp(), p[1].exp(), p[2].exp() + 1e-9 * var)
    };
    let start = [var.ln(), (5.0 * dt).ln(), (0.1 * var).ln()];
    let (x, _) = minimise(objective, start, 1.0, 1e-6, 400);
    x
}

/// The six GP features of a trajectory: fitted log hyper-parameters of its speed and its
/// unwrapped heading series.
pub fn features(t: &[f64], speed: &[f64], heading: &[f64]) -> Vec<f64> {
    let mut unwrapped = Vec::with_capacity(heading.len());
    let mut acc = heading.first().copied().unwrap_or(0.0);
    for (i, &h) in heading.iter().enumerate() {
        if i > 0 {
            acc += jmpp_core::profile::acceleration::wrap_angle(h - heading[i - 1]);
        }
        unwrapped.push(acc);
    }
    let mut f = fit_series(t, speed).to_vec();
    f.extend(fit_series(t, &unwrapped));
    f
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The state-space likelihood equals the dense Cholesky one.
    #[test]
    fn state_space_likelihood_equals_dense_form() {
        let t: Vec<f64> = (0..30)
            .map(|k| k as f64 * 0.7 + (k as f64 * 1.3).sin() * 0.2)
            .collect();
        let y: Vec<f64> = t
            .iter()
            .map(|x| (0.5 * x).sin() + 0.1 * (3.0 * x).cos())
            .collect();
        let (s, l, n) = (1.3, 2.0, 0.05);
        let kernel = |a: f64, b: f64| {
            let r = 3f64.sqrt() * (a - b).abs() / l;
            s * (1.0 + r) * (-r).exp()
        };
        let m = y.len();
        let mut k = vec![vec![0.0; m]; m];
        for i in 0..m {
            for j in 0..m {
                k[i][j] = kernel(t[i], t[j]) + if i == j { n } else { 0.0 };
            }
        }
        // Cholesky.
        let mut lo = vec![vec![0.0; m]; m];
        for i in 0..m {
            for j in 0..=i {
                let s: f64 = (0..j).map(|p| lo[i][p] * lo[j][p]).sum();
                lo[i][j] = if i == j {
                    (k[i][i] - s).sqrt()
                } else {
                    (k[i][j] - s) / lo[j][j]
                };
            }
        }
        let mut z = vec![0.0; m];
        for i in 0..m {
            let s: f64 = (0..i).map(|p| lo[i][p] * z[p]).sum();
            z[i] = (y[i] - s) / lo[i][i];
        }
        let dense = -0.5 * z.iter().map(|v| v * v).sum::<f64>()
            - (0..m).map(|i| lo[i][i].ln()).sum::<f64>()
            - 0.5 * m as f64 * (2.0 * std::f64::consts::PI).ln();
        let ss = matern32_log_likelihood(&t, &y, s, l, n);
        assert!((dense - ss).abs() < 1e-9 * dense.abs(), "{dense} vs {ss}");
    }
}
