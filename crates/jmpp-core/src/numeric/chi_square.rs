//! Quantiles of the chi-square distribution (statrs' inverse CDF), for innovation gates and
//! likelihood-ratio thresholds.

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
    }
}
