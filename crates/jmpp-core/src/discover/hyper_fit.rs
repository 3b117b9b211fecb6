//! Maximum-likelihood refit of a class's hyper-parameters Ψ_c from its members' profiles
//! (the paper's section IV, Step 4: "the collected motion profiles of each cluster ... is used
//! to refine the relevant clusters hyper parameters Ψ_c by applying maximum likelihood
//! estimation to (4)").
//!
//! * **Beta** on λ: Newton's method on `(a, b)` with the digamma and trigamma functions
//!   (Minka, "Estimating a Dirichlet distribution", 2000), from the method-of-moments start,
//!   halving any step that would leave the positive quadrant.
//! * **Gamma** on τ = 1/σ²: the shape solves `ln α − ψ(α) = ln τ̄ − mean(ln τ)` (Newton from
//!   Minka's closed-form start, "Estimating a Gamma distribution", 2002); scale = τ̄/α,
//!   reported in the library's parameterisation.
//! * **Normal** on μ: `μ_c` = the members' mean; the shrinkage `n` maximises the likelihood of
//!   `μ_i ~ N(μ_c, σ_i²/n)`: `n = 1 / mean((μ_i − μ_c)²/σ_i²)`.
//!
//! **Small classes.** With fewer than [`MIN_MEMBERS`] members there is not enough to fit
//! spreads: the Beta keeps the members' mean with concentration `a + b = 10`, the Gamma keeps
//! their mean precision with shape 2, and `n = 1` — weakly informative priors centred on what
//! the members show. A sample with no spread (all members equal) is treated the same way.

use crate::model::mobility::{
    ChannelPrior, ChannelProfile, ClassPrior, GammaParameterisation, MotionProfile,
};
use statrs::function::gamma::digamma;

/// Fewest members for a full maximum-likelihood fit.
pub const MIN_MEMBERS: usize = 3;

/// Trigamma ψ′(x) for x > 0: recurrence up to x ≥ 10, then the asymptotic series
/// (Abramowitz & Stegun 6.4.12).
pub fn trigamma(mut x: f64) -> f64 {
    let mut acc = 0.0;
    while x < 10.0 {
        acc += 1.0 / (x * x);
        x += 1.0;
    }
    let x2 = 1.0 / (x * x);
    acc + 1.0 / x
        + x2 / 2.0
        + (1.0 / x) * x2 * (1.0 / 6.0 - x2 * (1.0 / 30.0 - x2 * (1.0 / 42.0 - x2 / 30.0)))
}

/// Beta `(a, b)` by maximum likelihood from samples in (0, 1) (clamped to [1e-9, 1 − 1e-9]).
pub fn fit_beta(samples: &[f64]) -> [f64; 2] {
    let x: Vec<f64> = samples.iter().map(|v| v.clamp(1e-9, 1.0 - 1e-9)).collect();
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n.max(1.0);
    let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n.max(1.0);
    if x.len() < MIN_MEMBERS {
        return [10.0 * mean, 10.0 * (1.0 - mean)];
    }
    let sl = x.iter().map(|v| v.ln()).sum::<f64>() / n;
    let sl1 = x.iter().map(|v| (1.0 - v).ln()).sum::<f64>() / n;
    fit_beta_moments(BetaMoments {
        mean,
        variance: var,
        mean_ln: sl,
        mean_ln_complement: sl1,
    })
}

/// What a Beta fit needs of a sample or of a distribution over λ: `E λ`, `Var λ` (for the
/// method-of-moments start) and the sufficient statistics `E ln λ`, `E ln(1 − λ)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BetaMoments {
    /// `E λ`.
    pub mean: f64,
    /// `Var λ`.
    pub variance: f64,
    /// `E ln λ`.
    pub mean_ln: f64,
    /// `E ln(1 − λ)`.
    pub mean_ln_complement: f64,
}

/// Beta `(a, b)` maximising the expected log density under the given moments (for a sample's
/// own moments, its maximum-likelihood fit; for the expected moments of an E-step, the
/// M-step): Newton's method from the method-of-moments start, as [`fit_beta`]. No spread
/// (`variance` ≈ 0) gives the mean with concentration `a + b = 10`.
pub fn fit_beta_moments(m: BetaMoments) -> [f64; 2] {
    let mean = m.mean;
    if m.variance <= 1e-12 {
        return [10.0 * mean, 10.0 * (1.0 - mean)];
    }
    let common = (mean * (1.0 - mean) / m.variance - 1.0).max(1e-3);
    let (mut a, mut b) = (mean * common, (1.0 - mean) * common);
    let (sl, sl1) = (m.mean_ln, m.mean_ln_complement);
    for _ in 0..100 {
        let ab = digamma(a + b);
        let (ga, gb) = (ab - digamma(a) + sl, ab - digamma(b) + sl1);
        let tab = trigamma(a + b);
        let (haa, hbb, hab) = (tab - trigamma(a), tab - trigamma(b), tab);
        let det = haa * hbb - hab * hab;
        if det.abs() < 1e-300 || !det.is_finite() {
            break;
        }
        let (da, db) = ((hbb * ga - hab * gb) / det, (haa * gb - hab * ga) / det);
        if !(da.is_finite() && db.is_finite()) {
            break;
        }
        let mut t = 1.0;
        while a - t * da <= 0.0 || b - t * db <= 0.0 {
            t *= 0.5;
        }
        a -= t * da;
        b -= t * db;
        if (t * da).abs() < 1e-10 * a && (t * db).abs() < 1e-10 * b {
            break;
        }
    }
    [a, b]
}

/// Gamma `(shape, scale)` by maximum likelihood from positive samples.
pub fn fit_gamma(samples: &[f64]) -> (f64, f64) {
    let x: Vec<f64> = samples.iter().map(|v| v.max(1e-300)).collect();
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n.max(1.0);
    if x.len() < MIN_MEMBERS {
        return (2.0, mean / 2.0);
    }
    fit_gamma_moments(mean, x.iter().map(|v| v.ln()).sum::<f64>() / n)
}

/// Gamma `(shape, scale)` maximising the expected log density under `E τ = mean` and
/// `E ln τ = mean_ln` (the sufficient statistics; see [`fit_beta_moments`]): the shape solves
/// `ln α − ψ(α) = ln E τ − E ln τ` by Newton's method from Minka's start. No spread gives
/// shape 2.
pub fn fit_gamma_moments(mean: f64, mean_ln: f64) -> (f64, f64) {
    let s = mean.ln() - mean_ln;
    if s <= 1e-12 || !s.is_finite() {
        return (2.0, mean / 2.0);
    }
    let mut alpha = (3.0 - s + ((s - 3.0).powi(2) + 24.0 * s).sqrt()) / (12.0 * s);
    for _ in 0..100 {
        let f = alpha.ln() - digamma(alpha) - s;
        let df = 1.0 / alpha - trigamma(alpha);
        let mut next = alpha - f / df;
        if next <= 0.0 {
            next = alpha / 2.0;
        }
        let done = (next - alpha).abs() < 1e-12 * alpha;
        alpha = next;
        if done {
            break;
        }
    }
    (alpha, mean / alpha)
}

/// Smallest pulse variance a member contributes to the Gamma and Normal fits: a channel
/// without pulses (σ² = 0, e.g. a ship's vertical channel) would otherwise give an infinite
/// precision.
pub const VARIANCE_FLOOR: f64 = 1e-6;

/// Fit one channel's prior from its members' profiles.
pub fn fit_channel_prior(members: &[ChannelProfile], gamma: GammaParameterisation) -> ChannelPrior {
    let beta = fit_beta(&members.iter().map(|p| p.rate).collect::<Vec<_>>());
    let variance = |p: &ChannelProfile| p.variance.max(VARIANCE_FLOOR);
    let (shape, scale) = fit_gamma(
        &members
            .iter()
            .map(|p| 1.0 / variance(p))
            .collect::<Vec<_>>(),
    );
    let second = gamma.second_parameter(scale);
    let n = members.len().max(1) as f64;
    let mean = members.iter().map(|p| p.mean).sum::<f64>() / n;
    let spread = members
        .iter()
        .map(|p| (p.mean - mean).powi(2) / variance(p))
        .sum::<f64>()
        / n;
    let shrinkage = if members.len() < MIN_MEMBERS || spread <= 1e-12 {
        1.0
    } else {
        1.0 / spread
    };
    ChannelPrior {
        beta,
        gamma: [shape, second],
        mean,
        shrinkage,
    }
}

/// Fit a class's Ψ_c from its members' profiles Θ_i.
pub fn fit_class_prior(members: &[MotionProfile], gamma: GammaParameterisation) -> ClassPrior {
    let channel = |f: fn(&MotionProfile) -> ChannelProfile| {
        fit_channel_prior(&members.iter().map(f).collect::<Vec<_>>(), gamma)
    };
    ClassPrior {
        speed: channel(|m| m.speed),
        heading: channel(|m| m.heading),
        vertical: channel(|m| m.vertical),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::mobility::table1_classes;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn trigamma_matches_known_values() {
        // ψ'(1) = π²/6, ψ'(1/2) = π²/2.
        let pi2 = std::f64::consts::PI.powi(2);
        assert!((trigamma(1.0) - pi2 / 6.0).abs() < 1e-10);
        assert!((trigamma(0.5) - pi2 / 2.0).abs() < 1e-10);
        assert!((trigamma(10.0) - 0.105_166_335_681_685).abs() < 1e-10);
    }

    /// The Table 1 priors are recovered from 4,000 true profiles of each class: every fitted
    /// parameter within 15% of the truth, i.e. five relative standard errors (the asymptotic
    /// relative standard errors of these MLEs at n = 4,000 are at most about 3%).
    #[test]
    fn recovers_table1_priors_from_true_profiles() {
        let mut rng = ChaCha8Rng::seed_from_u64(12);
        let g = GammaParameterisation::ShapeScale;
        for prior in table1_classes() {
            let members: Vec<MotionProfile> =
                (0..4000).map(|_| prior.sample(g, &mut rng)).collect();
            let fit = fit_class_prior(&members, g);
            for (got, want) in [
                (fit.heading.beta[0], prior.heading.beta[0]),
                (fit.heading.beta[1], prior.heading.beta[1]),
                (fit.heading.gamma[0], prior.heading.gamma[0]),
                (fit.heading.gamma[1], prior.heading.gamma[1]),
                (fit.heading.shrinkage, prior.heading.shrinkage),
            ] {
                assert!((got / want - 1.0).abs() < 0.15, "{got} vs {want}");
            }
            assert!(fit.heading.mean.abs() < 0.2);
        }
    }

    #[test]
    fn tiny_classes_get_weak_priors_centred_on_their_members() {
        let p = ChannelProfile {
            rate: 0.2,
            mean: 0.5,
            variance: 4.0,
        };
        let fit = fit_channel_prior(&[p], GammaParameterisation::ShapeScale);
        assert!((fit.beta[0] / (fit.beta[0] + fit.beta[1]) - 0.2).abs() < 1e-12);
        assert!((fit.gamma[0] * fit.gamma[1] - 0.25).abs() < 1e-12);
        assert_eq!(fit.shrinkage, 1.0);
        fit.validate().unwrap();
    }
}
