//! `ln Σ exp(xᵢ)` without overflow: shift by the largest term (−∞ when every term is −∞).

/// `ln Σ exp(x)` over the values `x` yields (iterated twice: once for the maximum).
#[inline]
pub fn ln_sum_exp<I>(x: I) -> f64
where
    I: IntoIterator<Item = f64> + Clone,
{
    let m = x.clone().into_iter().fold(f64::NEG_INFINITY, f64::max);
    if m == f64::NEG_INFINITY {
        return m;
    }
    m + x.into_iter().map(|v| (v - m).exp()).sum::<f64>().ln()
}

/// `ln(e^a + e^b)`: [`ln_sum_exp`] of two terms.
#[inline]
pub fn ln_add(a: f64, b: f64) -> f64 {
    ln_sum_exp([a, b])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn matches_the_direct_sum_and_survives_huge_and_empty_terms() {
        let direct = (1f64.exp() + 2f64.exp() + 0.5f64.exp()).ln();
        assert!((ln_sum_exp([1.0, 2.0, 0.5]) - direct).abs() < 1e-14);
        assert!((ln_add(1e6, 1e6) - (1e6 + 2f64.ln())).abs() < 1e-9);
        assert_eq!(ln_sum_exp([f64::NEG_INFINITY; 2]), f64::NEG_INFINITY);
        assert_eq!(ln_sum_exp(std::iter::empty::<f64>()), f64::NEG_INFINITY);
    }
}
