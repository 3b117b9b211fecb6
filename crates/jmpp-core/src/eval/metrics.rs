//! Error measures of the paper's section V.

use crate::model::linear::StateVector;
use crate::numeric::chi_square::CHI2_3_95;
use nalgebra::Matrix3;

/// Running sums for the paper's MSE ratio `Σ‖x − x̂‖² / Σ‖x‖²` (Fig. 7), on the full state and
/// on positions only.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MseRatio {
    err_state: f64,
    norm_state: f64,
    err_position: f64,
    norm_position: f64,
}

impl MseRatio {
    /// Add one (truth, estimate) pair.
    pub fn add(&mut self, truth: &StateVector, estimate: &StateVector) {
        for i in 0..6 {
            let e = (truth[i] - estimate[i]).powi(2);
            let n = truth[i].powi(2);
            self.err_state += e;
            self.norm_state += n;
            if i < 3 {
                self.err_position += e;
                self.norm_position += n;
            }
        }
    }

    /// The ratio on the full state (the paper's definition).
    pub fn state(&self) -> f64 {
        self.err_state / self.norm_state
    }

    /// The ratio on positions only.
    pub fn position(&self) -> f64 {
        self.err_position / self.norm_position
    }
}

/// Running root-mean-square of position errors (Fig. 8): `sqrt(mean ‖p − p̂‖²)`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PositionRmse {
    sum_sq: f64,
    count: usize,
}

impl PositionRmse {
    /// Add one squared position error.
    #[inline]
    pub fn add_squared(&mut self, squared_error: f64) {
        self.sum_sq += squared_error;
        self.count += 1;
    }

    /// Merge another accumulator.
    pub fn merge(&mut self, other: &PositionRmse) {
        self.sum_sq += other.sum_sq;
        self.count += other.count;
    }

    /// The RMSE (NaN when empty).
    pub fn value(&self) -> f64 {
        (self.sum_sq / self.count as f64).sqrt()
    }

    /// Number of errors added.
    pub fn count(&self) -> usize {
        self.count
    }
}

/// Position RMSE and the coverage of the 95% prediction ellipsoids (Fig. 8 and class-aware
/// prediction): the fraction of predictions whose true position lies inside
/// `eᵀ P⁻¹ e ≤ χ²₃(0.95)`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PredictionScore {
    /// Position RMSE.
    pub rmse: PositionRmse,
    /// Predictions whose truth lay inside the 95% ellipsoid.
    pub inside: usize,
}

/// The squared Mahalanobis distance `eᵀ P⁻¹ e` (infinite when `P` is not positive definite).
pub fn mahalanobis_squared(e: [f64; 3], p: &Matrix3<f64>) -> f64 {
    let e = nalgebra::Vector3::from(e);
    p.cholesky()
        .map_or(f64::INFINITY, |ch| ch.solve(&e).dot(&e))
}

impl PredictionScore {
    /// Add one prediction: the error `e` and the position covariance `p` (row-major 3×3).
    pub fn add(&mut self, e: [f64; 3], p: &nalgebra::Matrix3<f64>) {
        self.rmse
            .add_squared(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]);
        if mahalanobis_squared(e, p) <= CHI2_3_95 {
            self.inside += 1;
        }
    }

    /// Merge another score.
    pub fn merge(&mut self, other: &PredictionScore) {
        self.rmse.merge(&other.rmse);
        self.inside += other.inside;
    }

    /// Coverage of the 95% ellipsoids (NaN when empty).
    pub fn coverage(&self) -> f64 {
        self.inside as f64 / self.rmse.count() as f64
    }
}
