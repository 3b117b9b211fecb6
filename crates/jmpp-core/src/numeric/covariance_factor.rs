//! A square-root factor of a covariance matrix, for drawing Gaussian samples.

use nalgebra::SMatrix;

/// `L` with `L Lᵀ = cov`: the Cholesky factor of the symmetrised matrix with a 1e-12 ridge, or,
/// when that fails (a covariance that is not positive definite), the square roots of its
/// diagonal (negative entries taken as 0). A draw is then `mean + L z`, `z ~ N(0, I)`.
pub fn lower_factor<const D: usize>(cov: &SMatrix<f64, D, D>) -> SMatrix<f64, D, D> {
    let sym = 0.5 * (cov + cov.transpose()) + SMatrix::<f64, D, D>::identity() * 1e-12;
    sym.cholesky().map(|c| c.l()).unwrap_or_else(|| {
        SMatrix::<f64, D, D>::from_diagonal(&cov.diagonal().map(|v| v.max(0.0).sqrt()))
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Matrix2;

    /// A positive definite matrix is factored exactly; one that is not falls back to its
    /// diagonal.
    #[test]
    fn factors_reproduce_the_covariance_or_its_diagonal() {
        let cov = Matrix2::new(4.0, 1.0, 1.0, 2.0);
        let l = lower_factor(&cov);
        assert!((l * l.transpose() - cov).norm() < 1e-9);
        let indefinite = Matrix2::new(1.0, 2.0, 2.0, 1.0);
        assert_eq!(lower_factor(&indefinite), Matrix2::new(1.0, 0.0, 0.0, 1.0));
    }
}
