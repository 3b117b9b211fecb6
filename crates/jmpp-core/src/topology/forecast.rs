//! Each node's predictive position at a horizon, class-blind: its last filtered state
//! predicted forward by the motion model with the folded input (Step 1's time update,
//! [`crate::filter::tracking::predictor_for`]), from its own time to the snapshot time plus
//! the horizon. A class-aware forecast predicts with a class's filter instead
//! ([`crate::predict::class_aware::ProfileAwareKalman`], as `jmpp reproduce topology` does).

use crate::filter::kalman::{Filter, Gaussian};
use crate::filter::tracking::predictor_for;
use crate::model::linear::LinearModel;
use crate::topology::neighbour_graph::NodeForecast;
use nalgebra::{Matrix3, Vector3};

/// The position and velocity of `state` (estimated at `t`) predicted to `at` (`at ≥ t`).
pub fn predict_to(model: &LinearModel, state: &Gaussian, t: f64, at: f64) -> Gaussian {
    let mut g = *state;
    let dt = at - t;
    if dt > 0.0 {
        predictor_for(model).predict(&mut g, dt);
    }
    g
}

/// The position part of a state: its mean and covariance.
pub fn position_of(g: &Gaussian) -> NodeForecast {
    NodeForecast {
        mean: Vector3::new(g.mean[0], g.mean[1], g.mean[2]),
        cov: Matrix3::from_fn(|i, j| g.cov[(i, j)]),
    }
}

/// The velocity mean of a state.
pub fn velocity_of(g: &Gaussian) -> Vector3<f64> {
    Vector3::new(g.mean[3], g.mean[4], g.mean[5])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::filter::tracking::estimate_track;
    use crate::sim::simulation::{simulate, Scenario};

    /// Predicting 10 s ahead moves the mean by about 10 s of velocity and widens the
    /// position covariance.
    #[test]
    fn predictions_move_with_the_velocity_and_widen() {
        let mut s = Scenario::paper();
        s.steps = 60;
        let track = &simulate(&s, 2).unwrap()[0];
        let model = LinearModel::paper(1.0);
        let e = estimate_track(&model, &track.rows, false).unwrap();
        let (i, last) = *e.states.last().unwrap();
        let t = track.rows[i].t;
        let ahead = predict_to(&model, &last, t, t + 10.0);
        let moved = position_of(&ahead).mean - position_of(&last).mean;
        assert!((moved - velocity_of(&last) * 10.0).norm() < 1e-6);
        assert!(ahead.cov[(0, 0)] > last.cov[(0, 0)]);
        assert_eq!(predict_to(&model, &last, t, t), last);
    }
}
