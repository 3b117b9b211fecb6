//! Quantiles of the chi-square distribution (statrs' inverse CDF), for innovation gates and
//! likelihood-ratio thresholds.

/// `χ²₃(0.95)`, the 95% quantile of the chi-square distribution with 3 degrees of freedom
/// (the 95% prediction ellipsoid's radius), tabulated so that hot loops need no inverse CDF.
pub const CHI2_3_95: f64 = 7.814_727_903_251_178;

/// Chi-square quantile with `dof` degrees of freedom at upper tail `p`.
pub fn chi2_quantile(dof: usize, p: f64) -> f64 {
    use statrs::distribution::{ChiSquared, ContinuousCDF};
    ChiSquared::new(dof as f64)
        .expect("positive dof")
        .inverse_cdf(1.0 - p)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_values() {
        assert!((chi2_quantile(3, 0.001) - 16.266).abs() < 1e-3);
        assert!((chi2_quantile(2, 0.001) - 13.816).abs() < 1e-3);
        assert!((chi2_quantile(3, 0.01) - 11.345).abs() < 1e-3);
        assert!((chi2_quantile(3, 0.05) - CHI2_3_95).abs() < 1e-9);
    }
}
