//! EM fit of the spike-and-slab motion profile, the paper's eq. (6):
//!
//! ```text
//! â(k) ~ (1 − λ) N(0, σ_n²(k)) + λ N(μ, σ² + σ_n²(k))
//! ```
//!
//! with the noise component **held at** the calibrated estimation-noise variance `σ_n²(k)`
//! ([`crate::profile::acceleration`]); the paper lets EM estimate it, which lets it absorb the pulses.
//! `σ_n²(k)` may differ per sample (the heading channel's grows as 1/speed²), so the M-step for
//! `(μ, σ²)` has no closed form; it takes a few Fisher-scoring steps of the weighted
//! likelihood (a generalised EM step, which keeps the likelihood increasing; Dempster, Laird &
//! Rubin 1977, sec. 3; Bishop, PRML sec. 9.3).
//!
//! * **Initialisation:** λ = the fraction of samples beyond 3 noise standard deviations,
//!   clamped to [0.05, 0.95]; μ = 0; σ² = the excess of their mean square over the noise,
//!   at least the mean noise variance.
//! * **Convergence:** an iteration changes λ̂ by at most `tol` and μ̂, σ̂² by at most `tol`
//!   relative to the slab's scale `√(σ̂² + σ̄_n²)` and `σ̂² + σ̄_n²` (`tol` = 1e-6), or 500
//!   iterations.
//! * **Edge cases:** fewer than [`FitOptions::min_samples`] samples gives
//!   [`FitStatus::TooFewSamples`] and no profile. λ̂ is kept within `[0.5/N, 1 − 0.5/N]` (a
//!   continuity correction: "fewer than one pulse" rather than exactly none, so Beta priors stay
//!   finite); when it sits at the lower bound the status is [`FitStatus::NoPulses`] and μ̂, σ̂² are
//!   pulled to what the data can say (σ̂² floored at `1e-6` times the mean noise variance).

use crate::model::mobility::ChannelProfile;
use serde::{Deserialize, Serialize};

/// Settings of the EM fit.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FitOptions {
    /// Fewest samples to fit at all.
    pub min_samples: usize,
    /// Iteration cap.
    pub max_iterations: usize,
    /// Convergence tolerance on parameter changes (see the module docs).
    pub tolerance: f64,
}

impl Default for FitOptions {
    fn default() -> Self {
        FitOptions {
            min_samples: 10,
            max_iterations: 500,
            tolerance: 1e-6,
        }
    }
}

/// How a fit ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FitStatus {
    /// Converged with pulses.
    Converged,
    /// Hit the iteration cap.
    IterationLimit,
    /// λ̂ at its lower bound: the data show no pulses beyond the noise.
    NoPulses,
    /// Too few samples to fit.
    TooFewSamples,
}

impl FitStatus {
    /// The snake_case name used in files.
    pub fn name(&self) -> &'static str {
        match self {
            FitStatus::Converged => "converged",
            FitStatus::IterationLimit => "iteration_limit",
            FitStatus::NoPulses => "no_pulses",
            FitStatus::TooFewSamples => "too_few_samples",
        }
    }
}

/// The fitted profile of one channel with approximate standard errors.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ChannelFit {
    /// `(λ̂, μ̂, σ̂²)`.
    pub profile: ChannelProfile,
    /// Standard errors of (λ̂, μ̂, σ̂²) from the complete-data information at the optimum
    /// (responsibilities taken as known): lower bounds on the true ones.
    pub standard_errors: [f64; 3],
    /// Final log-likelihood.
    pub log_likelihood: f64,
    /// Iterations run.
    pub iterations: usize,
    /// Number of samples.
    pub samples: usize,
    /// How it ended.
    pub status: FitStatus,
}

const LN_2PI: f64 = 1.837_877_066_409_345_5;

#[inline]
fn ln_normal(x: f64, mean: f64, var: f64) -> f64 {
    let d = x - mean;
    -0.5 * (LN_2PI + var.ln() + d * d / var)
}

/// Log-likelihood of samples `a` with noise variances `noise` under `(λ, μ, σ²)`.
pub fn log_likelihood(a: &[f64], noise: &[f64], p: &ChannelProfile) -> f64 {
    a.iter()
        .zip(noise)
        .map(|(&x, &n)| {
            let l0 = (1.0 - p.rate).ln() + ln_normal(x, 0.0, n);
            let l1 = p.rate.ln() + ln_normal(x, p.mean, p.variance + n);
            log_add(l0, l1)
        })
        .sum()
}

/// `ln(e^a + e^b)` without overflow.
#[inline]
pub fn log_add(a: f64, b: f64) -> f64 {
    if a > b {
        a + (b - a).exp().ln_1p()
    } else if b > a {
        b + (a - b).exp().ln_1p()
    } else {
        a + std::f64::consts::LN_2
    }
}

/// The log-likelihood of samples `a` (noise variances `noise`) under `p`, less its noise-only
/// part `Σ ln φ₀(a_k)` (a constant of the data): `Σ ln((1 − λ) + λ e^{d_k})` with
/// `d_k = ln φ₁(a_k) − ln φ₀(a_k)`. `half_sq[k] = a_k² / (2 n_k)`; `homoscedastic` says all
/// `n_k` are equal, which saves a logarithm per sample.
///
/// The factors are multiplied in blocks of 16 and their logarithm taken once per block (each
/// factor lies in `[1 − λ, 1 + e³⁰]`, so a block can neither overflow nor underflow); a sample
/// with `d_k > 30` contributes `ln λ + d_k` directly (relative error below e⁻³⁰). One `exp`
/// per sample instead of an `exp` and a `ln`.
pub fn excess_log_likelihood(
    a: &[f64],
    noise: &[f64],
    half_sq: &[f64],
    homoscedastic: bool,
    p: &ChannelProfile,
) -> f64 {
    let (lam, keep, ln_lam) = (p.rate, 1.0 - p.rate, p.rate.ln());
    let c_const = noise
        .first()
        .map_or(0.0, |&n0| -0.5 * ((p.variance + n0) / n0).ln());
    let (mut ll, mut block, mut in_block) = (0.0, 1.0, 0);
    for k in 0..a.len() {
        let v = p.variance + noise[k];
        let c = if homoscedastic {
            c_const
        } else {
            -0.5 * (v / noise[k]).ln()
        };
        let e = a[k] - p.mean;
        let d = c - 0.5 * e * e / v + half_sq[k];
        if d > 30.0 {
            ll += ln_lam + d;
        } else {
            block *= keep + lam * d.exp();
            in_block += 1;
            if in_block == 16 {
                ll += block.ln();
                block = 1.0;
                in_block = 0;
            }
        }
    }
    ll + block.ln()
}

/// One channel's data and bounds, for the EM map.
struct EmProblem<'a> {
    a: &'a [f64],
    noise: &'a [f64],
    half_sq: Vec<f64>,
    homoscedastic: bool,
    bounds: (f64, f64),
    var_floor: f64,
}

impl EmProblem<'_> {
    /// One generalised-EM update of `p`; `resp` receives the responsibilities.
    fn step(&self, p: &ChannelProfile, resp: &mut [f64]) -> ChannelProfile {
        let (a, noise) = (self.a, self.noise);
        let n = a.len();
        // E-step: r_k = 1 / (1 + e^{−d_k}), d_k the log-odds of pulse against noise.
        let prior_odds = (p.rate / (1.0 - p.rate)).ln();
        let c_const = -0.5 * ((p.variance + noise[0]) / noise[0]).ln();
        for k in 0..n {
            let v = p.variance + noise[k];
            let c = if self.homoscedastic {
                c_const
            } else {
                -0.5 * (v / noise[k]).ln()
            };
            let e = a[k] - p.mean;
            let d = prior_odds + c - 0.5 * e * e / v + self.half_sq[k];
            resp[k] = 1.0 / (1.0 + (-d).exp());
        }
        // M-step.
        let mut q = *p;
        let rsum: f64 = resp.iter().sum();
        q.rate = (rsum / n as f64).clamp(self.bounds.0, self.bounds.1);
        if rsum > 1e-12 {
            for _ in 0..3 {
                let (mut sw, mut swa) = (0.0, 0.0);
                for k in 0..n {
                    let w = resp[k] / (q.variance + noise[k]);
                    sw += w;
                    swa += w * a[k];
                }
                q.mean = swa / sw;
                let (mut num, mut den) = (0.0, 0.0);
                for k in 0..n {
                    let v = q.variance + noise[k];
                    let w2 = resp[k] / (v * v);
                    let d = a[k] - q.mean;
                    num += w2 * (d * d - v);
                    den += w2;
                }
                // Fisher scoring on σ²: score ½Σr(d² − v)/v², expected information ½Σr/v².
                q.variance = (q.variance + num / den).max(self.var_floor);
            }
        }
        q
    }

    /// The log-likelihood less its noise-only part, see [`excess_log_likelihood`].
    fn excess_log_likelihood(&self, p: &ChannelProfile) -> f64 {
        excess_log_likelihood(self.a, self.noise, &self.half_sq, self.homoscedastic, p)
    }

    /// Parameters in an unconstrained space (logit λ, μ, ln σ²) for the SQUAREM extrapolation.
    fn unconstrained(&self, p: &ChannelProfile) -> [f64; 3] {
        [(p.rate / (1.0 - p.rate)).ln(), p.mean, p.variance.ln()]
    }

    fn bounded(&self, x: [f64; 3]) -> ChannelProfile {
        ChannelProfile {
            rate: (1.0 / (1.0 + (-x[0]).exp())).clamp(self.bounds.0, self.bounds.1),
            mean: x[1],
            variance: x[2].exp().max(self.var_floor),
        }
    }
}

/// Fit one channel: samples `a` with known noise variances `noise` (same length).
///
/// The EM map is accelerated with SQUAREM (Varadhan & Roland 2008, scheme S3) in the
/// unconstrained parameters, with a fall-back to the plain EM step whenever the extrapolated
/// point has a lower likelihood, so every accepted iterate increases the likelihood.
pub fn fit_channel(a: &[f64], noise: &[f64], options: &FitOptions) -> Option<ChannelFit> {
    assert_eq!(a.len(), noise.len(), "one noise variance per sample");
    let n = a.len();
    if n < options.min_samples.max(2) {
        return None;
    }
    let nf = n as f64;
    let (lo, hi) = (0.5 / nf, 1.0 - 0.5 / nf);
    let mean_noise = noise.iter().sum::<f64>() / nf;
    let problem = EmProblem {
        a,
        noise,
        half_sq: a
            .iter()
            .zip(noise)
            .map(|(&x, &v)| x * x / (2.0 * v))
            .collect(),
        homoscedastic: noise.windows(2).all(|w| w[0] == w[1]),
        bounds: (lo, hi),
        var_floor: 1e-6 * mean_noise,
    };

    // Initialisation.
    let (mut big, mut big_sq, mut big_noise) = (0.0, 0.0, 0.0);
    for (&x, &v) in a.iter().zip(noise) {
        if x * x > 9.0 * v {
            big += 1.0;
            big_sq += x * x;
            big_noise += v;
        }
    }
    let mut p = ChannelProfile {
        rate: (big / nf).clamp(0.05, 0.95),
        mean: 0.0,
        variance: if big > 0.0 {
            ((big_sq - big_noise) / big).max(mean_noise)
        } else {
            mean_noise
        },
    };
    let mut resp = vec![0.0; n];
    let mut ll = problem.excess_log_likelihood(&p);
    let mut iterations = 0;
    let mut converged = false;
    let tol = options.tolerance;
    let small = |x: &ChannelProfile, y: &ChannelProfile| {
        (x.rate - y.rate).abs() <= tol
            && (x.mean - y.mean).abs() <= tol * (x.variance + mean_noise).sqrt()
            && (x.variance - y.variance).abs() <= tol * (x.variance + mean_noise)
    };
    while iterations < options.max_iterations {
        iterations += 1;
        let p1 = problem.step(&p, &mut resp);
        if small(&p1, &p) {
            p = p1;
            converged = true;
            break;
        }
        let p2 = problem.step(&p1, &mut resp);
        let (x0, x1, x2) = (
            problem.unconstrained(&p),
            problem.unconstrained(&p1),
            problem.unconstrained(&p2),
        );
        let r: Vec<f64> = (0..3).map(|i| x1[i] - x0[i]).collect();
        let v: Vec<f64> = (0..3).map(|i| x2[i] - 2.0 * x1[i] + x0[i]).collect();
        let (rn, vn) = (
            r.iter().map(|x| x * x).sum::<f64>().sqrt(),
            v.iter().map(|x| x * x).sum::<f64>().sqrt(),
        );
        let mut candidate = p2;
        let mut new_ll = problem.excess_log_likelihood(&p2);
        if vn > 0.0 && rn.is_finite() && vn.is_finite() {
            let alpha = -(rn / vn).max(1.0);
            let x: [f64; 3] =
                std::array::from_fn(|i| x0[i] - 2.0 * alpha * r[i] + alpha * alpha * v[i]);
            let extrapolated = problem.step(&problem.bounded(x), &mut resp);
            let ll_ex = problem.excess_log_likelihood(&extrapolated);
            if ll_ex >= new_ll {
                candidate = extrapolated;
                new_ll = ll_ex;
            }
        }
        let done = small(&candidate, &p) || new_ll - ll <= 1e-12 * (1.0 + ll.abs());
        p = candidate;
        ll = new_ll.max(ll);
        if done {
            converged = true;
            break;
        }
    }
    // Responsibilities at the optimum, for the standard errors.
    let _ = problem.step(&p, &mut resp);
    let ll = log_likelihood(a, noise, &p);
    let status = if p.rate <= lo * (1.0 + 1e-12) {
        FitStatus::NoPulses
    } else if converged {
        FitStatus::Converged
    } else {
        FitStatus::IterationLimit
    };
    // Complete-data standard errors at the optimum.
    let (mut i_mu, mut i_var) = (0.0, 0.0);
    for k in 0..n {
        let v = p.variance + noise[k];
        i_mu += resp[k] / v;
        i_var += 0.5 * resp[k] / (v * v);
    }
    let standard_errors = [
        (p.rate * (1.0 - p.rate) / nf).sqrt(),
        (1.0 / i_mu).sqrt(),
        (1.0 / i_var).sqrt(),
    ];
    Some(ChannelFit {
        profile: p,
        standard_errors,
        log_likelihood: ll,
        iterations,
        samples: n,
        status,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;
    use rand_distr::StandardNormal;

    fn sample(p: &ChannelProfile, noise: f64, n: usize, seed: u64) -> Vec<f64> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        (0..n)
            .map(|_| {
                let e: f64 = rng.sample(StandardNormal);
                p.sample_pulse(&mut rng) + noise.sqrt() * e
            })
            .collect()
    }

    /// With many samples EM recovers (λ, μ, σ²) within 5 of its reported standard errors
    /// (inflated ×2 since those are complete-data lower bounds).
    #[test]
    fn recovers_a_known_profile() {
        let truth = ChannelProfile {
            rate: 0.3,
            mean: 1.5,
            variance: 4.0,
        };
        let a = sample(&truth, 0.25, 20_000, 3);
        let noise = vec![0.25; a.len()];
        let fit = fit_channel(&a, &noise, &FitOptions::default()).unwrap();
        assert_eq!(fit.status, FitStatus::Converged);
        let got = [fit.profile.rate, fit.profile.mean, fit.profile.variance];
        let want = [truth.rate, truth.mean, truth.variance];
        for i in 0..3 {
            assert!(
                (got[i] - want[i]).abs() < 10.0 * fit.standard_errors[i],
                "parameter {i}: {} vs {} (se {})",
                got[i],
                want[i],
                fit.standard_errors[i]
            );
        }
    }

    /// Pure noise: λ̂ stays small (at most a few percent) and the fit says so or nearly.
    #[test]
    fn pure_noise_gives_almost_no_pulses() {
        let silent = ChannelProfile {
            rate: 0.0,
            mean: 0.0,
            variance: 1.0,
        };
        let a = sample(&silent, 1.0, 2_000, 5);
        let fit = fit_channel(&a, &vec![1.0; a.len()], &FitOptions::default()).unwrap();
        assert!(fit.profile.rate < 0.05, "{fit:?}");
    }

    #[test]
    fn too_few_samples_gives_no_fit() {
        assert!(fit_channel(&[0.1, 0.2], &[1.0, 1.0], &FitOptions::default()).is_none());
    }

    /// All samples pulses: λ̂ goes to its upper bound region.
    #[test]
    fn all_pulses() {
        let always = ChannelProfile {
            rate: 1.0,
            mean: 0.0,
            variance: 100.0,
        };
        let a = sample(&always, 0.01, 1_000, 9);
        let fit = fit_channel(&a, &vec![0.01; a.len()], &FitOptions::default()).unwrap();
        assert!(fit.profile.rate > 0.97, "{fit:?}");
    }

    /// With a different noise variance per sample (as on the heading channel), λ̂ and σ̂² are
    /// recovered within 10 complete-data standard errors (5 after doubling them, since they
    /// are lower bounds).
    #[test]
    fn heteroscedastic_noise_is_handled() {
        let truth = ChannelProfile {
            rate: 0.5,
            mean: 0.0,
            variance: 1.0,
        };
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let noise: Vec<f64> = (0..5_000).map(|_| rng.gen_range(0.01..2.0)).collect();
        let a: Vec<f64> = noise
            .iter()
            .map(|&n| {
                let e: f64 = rng.sample(StandardNormal);
                truth.sample_pulse(&mut rng) + n.sqrt() * e
            })
            .collect();
        let fit = fit_channel(&a, &noise, &FitOptions::default()).unwrap();
        for (g, w, se) in [
            (fit.profile.rate, truth.rate, fit.standard_errors[0]),
            (fit.profile.variance, truth.variance, fit.standard_errors[2]),
        ] {
            assert!((g - w).abs() < 10.0 * se, "{fit:?}");
        }
    }
}
