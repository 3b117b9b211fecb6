//! The likelihood-ratio test for the presence of a new class when every class prior is known:
//! the ceiling of Fig. 11 for a given per-object likelihood.
//!
//! Fig. 11 asks how many objects of an unseen class a recogniser needs before it reports the
//! class. A recogniser has to learn every class's Ψ from the objects themselves. An **oracle**
//! that is told all of them, the known classes' and the new one's, faces only the question
//! "is there a component of the new class in this population?", for which the
//! likelihood-ratio test is the most powerful test at its false-alarm rate (Neyman & Pearson
//! 1933). The oracle does not know how many new objects there are, so the new class's weight π
//! is maximised over (a generalised likelihood-ratio test):
//!
//! ```text
//! T = max_{0 ≤ π ≤ 1}  Σᵢ ln((1 − π) + π · rᵢ),    rᵢ = p(xᵢ | Ψ_new) / p(xᵢ | known classes)
//! ```
//!
//! with `p(xᵢ | known classes)` the known classes' mixture at their population weights and
//! each `p(xᵢ | Ψ)` an object's marginal likelihood (for instance
//! [`crate::profile::posterior::GridLikelihood::ln_marginal`]). `T ≥ 0`, and `T = 0` when the
//! population gives no support to a new component. No recogniser that learns Ψ from the same
//! likelihoods can expect to detect the new class earlier at the same false-birth rate.

use crate::numeric::log_sum_exp::ln_sum_exp;

/// `ln((1 − π) + π e^{ln_r})`, stable for any `ln_r` (`π` in `[0, 1]`).
#[inline]
fn ln_mixture(pi: f64, ln_r: f64) -> f64 {
    if pi <= 0.0 {
        return 0.0;
    }
    if pi >= 1.0 || ln_r == f64::INFINITY {
        return ln_r;
    }
    let (a, b) = ((1.0 - pi).ln(), pi.ln() + ln_r);
    let m = a.max(b);
    m + ((a - m).exp() + (b - m).exp()).ln()
}

/// `d/dπ ln((1 − π) + π r) = (r − 1) / ((1 − π) + π r)`, stable for any `ln_r`.
#[inline]
fn slope(pi: f64, ln_r: f64) -> f64 {
    if ln_r >= 0.0 {
        // Divide through by r.
        let inv = (-ln_r).exp();
        (1.0 - inv) / (pi + (1.0 - pi) * inv)
    } else {
        let r = ln_r.exp();
        (r - 1.0) / ((1.0 - pi) + pi * r)
    }
}

/// The statistic `T` of the module documentation for objects with log ratios
/// `ln_ratios[i] = ln rᵢ`, and the weight `π̂` that attains it. The objective is concave in π,
/// so `π̂` is 0 when its slope at 0 is not positive, 1 when its slope at 1 is not negative,
/// and otherwise the root of the slope, found by bisection to full precision. `(0, 0)` for no
/// objects; NaN ratios are not allowed.
pub fn new_class_statistic(ln_ratios: &[f64]) -> (f64, f64) {
    let total_slope = |pi: f64| ln_ratios.iter().map(|&l| slope(pi, l)).sum::<f64>();
    let value = |pi: f64| ln_ratios.iter().map(|&l| ln_mixture(pi, l)).sum::<f64>();
    if ln_ratios.is_empty() || total_slope(0.0) <= 0.0 {
        return (0.0, 0.0);
    }
    if total_slope(1.0) >= 0.0 {
        return (value(1.0), 1.0);
    }
    let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if total_slope(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let pi = 0.5 * (lo + hi);
    (value(pi).max(0.0), pi)
}

/// `ln rᵢ = ln p(xᵢ | Ψ_new) − ln Σ_c w_c p(xᵢ | Ψ_c)` from the object's log marginal
/// likelihood under the new class, `ln_new`, and `(w_c, ln p(xᵢ | Ψ_c))` of the known classes
/// (weights summing to 1), by log-sum-exp. −∞ under the new class gives −∞; no known class,
/// or −∞ under all of them, gives +∞ (the object fits nothing known).
pub fn ln_ratio(ln_new: f64, known: &[(f64, f64)]) -> f64 {
    let ln_known = ln_sum_exp(known.iter().map(|&(w, l)| w.ln() + l));
    if ln_known == f64::NEG_INFINITY {
        return if ln_new == f64::NEG_INFINITY {
            f64::NEG_INFINITY
        } else {
            f64::INFINITY
        };
    }
    ln_new - ln_known
}

/// The threshold of a test at false-alarm rate `alpha` from the statistic's values `null`
/// under the null hypothesis (no new class): the smallest observed value that at most
/// `alpha · null.len()` of them exceed, so that "`T` > threshold" has an empirical false-alarm
/// rate of at most `alpha`. `None` for no values.
pub fn threshold(null: &[f64], alpha: f64) -> Option<f64> {
    if null.is_empty() {
        return None;
    }
    let mut sorted = null.to_vec();
    sorted.sort_by(f64::total_cmp);
    let allowed = (alpha.clamp(0.0, 1.0) * sorted.len() as f64).floor() as usize;
    Some(sorted[sorted.len() - 1 - allowed.min(sorted.len() - 1)])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Brute force over a fine grid of π agrees with the bisection.
    #[test]
    fn statistic_is_the_maximum_over_the_weight() {
        let cases: [&[f64]; 4] = [
            &[-3.0, -1.0, 0.5, 2.0, -0.2, 4.0, -6.0],
            &[-2.0, -2.0, -0.1],
            &[3.0, 2.0, 5.0],
            &[800.0, -900.0, -1.0, -2.0, -3.0],
        ];
        for ratios in cases {
            let (t, pi) = new_class_statistic(ratios);
            let brute = (0..=100_000)
                .map(|k| {
                    let p = k as f64 / 100_000.0;
                    ratios.iter().map(|&l| ln_mixture(p, l)).sum::<f64>()
                })
                .fold(0.0_f64, f64::max);
            assert!(
                (t - brute).abs() <= 1e-6 * (1.0 + brute.abs()),
                "{ratios:?}: {t} vs {brute}"
            );
            assert!((0.0..=1.0).contains(&pi));
        }
    }

    /// Closed forms: all ratios ≤ 1 give T = 0; all ratios r > 1 give π̂ = 1 and T = n ln r;
    /// otherwise π̂ is inside (0, 1) when the mean of r − 1 is positive.
    #[test]
    fn closed_forms() {
        assert_eq!(new_class_statistic(&[-1.0, -0.5, 0.0]), (0.0, 0.0));
        assert_eq!(new_class_statistic(&[]), (0.0, 0.0));
        let (t, pi) = new_class_statistic(&[2.0; 5]);
        assert_eq!(pi, 1.0);
        assert!((t - 10.0).abs() < 1e-12);
        // One object of r = e⁴ among 30 with r = e⁻¹: Σ(r − 1) = 53.6 − 19.0 > 0, so π̂ > 0.
        let mut ratios = vec![-1.0; 30];
        ratios.push(4.0);
        let (t, pi) = new_class_statistic(&ratios);
        assert!(t > 0.0 && pi > 0.0 && pi < 1.0);
    }

    #[test]
    fn ratio_against_the_known_mixture() {
        // p_new = e⁻¹, known: ½ e⁻² + ½ e⁻³.
        let expected = -1.0 - (0.5 * (-2.0_f64).exp() + 0.5 * (-3.0_f64).exp()).ln();
        assert!((ln_ratio(-1.0, &[(0.5, -2.0), (0.5, -3.0)]) - expected).abs() < 1e-12);
        // Far below f64's range: the same difference.
        let far = ln_ratio(-1001.0, &[(0.5, -1002.0), (0.5, -1003.0)]);
        assert!((far - expected).abs() < 1e-9);
        assert_eq!(ln_ratio(-1.0, &[]), f64::INFINITY);
        assert_eq!(
            ln_ratio(f64::NEG_INFINITY, &[(1.0, f64::NEG_INFINITY)]),
            f64::NEG_INFINITY
        );
    }

    #[test]
    fn threshold_keeps_the_false_alarms_at_alpha() {
        let null: Vec<f64> = (0..100).map(|k| k as f64).collect();
        let t = threshold(&null, 0.05).unwrap();
        assert_eq!(null.iter().filter(|&&x| x > t).count(), 5);
        assert_eq!(threshold(&null, 0.0), Some(99.0));
        assert_eq!(threshold(&[], 0.05), None);
        // Ties: none of three equal values exceeds the threshold.
        assert_eq!(threshold(&[1.0, 1.0, 1.0], 0.5), Some(1.0));
    }
}
