//! Step 2 of the paper's section IV: acceleration extraction, and the variance of its
//! estimation noise.
//!
//! From consecutive state estimates (eq. 2 and the text under it):
//! `â(k) = (v̂_xy(k+1) − v̂_xy(k)) / dt` (speed change in the horizontal plane),
//! `â_θ(k) = wrap(θ̂(k+1) − θ̂(k)) / dt` with the heading `θ = atan2(v_y, v_x)` and the
//! difference wrapped to (−π, π], and `â_z(k) = (v̂_z(k+1) − v̂_z(k)) / dt`.
//!
//! **Estimation noise.** EM (eq. 6) needs the variance `σ_n²` of `â − a`. The literal
//! pipeline lets EM estimate it, and then it absorbs the pulses (the reproduction notes: CSR
//! 0.37–0.53). jmpp holds it fixed, **calibrated on a pulse-free simulation** with the same
//! noises, time step, speed and filter ([`crate::sim::calibration::calibrate_noise`]): the speed and vertical channels
//! get a constant variance, the heading channel `c / v_xy²` (the heading of a velocity
//! estimate with isotropic error `ε` has error ≈ `ε_⊥ / v_xy`, so its variance scales as
//! 1/speed²), with `v_xy` the estimated speed at that step. We chose calibration over a
//! closed form from the filter covariance because the filter is deliberately mismatched (its
//! folded input variance is not the truth's), so its own covariance does not give the
//! variance of the increments of its estimate; the simulation measures exactly that.

use crate::filter::kalman::Gaussian;
use crate::model::linear::StateVector;
use serde::{Deserialize, Serialize};

/// Filter states left out at the start of a track before accelerations are extracted (its
/// velocity is the prior's until the filter has seen a few fixes).
pub const START_UP_STATES: usize = 5;

/// Wrap an angle difference to (−π, π].
#[inline]
pub fn wrap_angle(a: f64) -> f64 {
    let tau = std::f64::consts::TAU;
    let mut w = a % tau;
    if w <= -std::f64::consts::PI {
        w += tau;
    } else if w > std::f64::consts::PI {
        w -= tau;
    }
    w
}

/// The three acceleration series of one track, one sample per pair of consecutive estimates.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct AccelerationSeries {
    /// Speed change `â` (m/s²).
    pub speed: Vec<f64>,
    /// Heading change `â_θ` (rad/s).
    pub heading: Vec<f64>,
    /// Vertical speed change `â_z` (m/s²).
    pub vertical: Vec<f64>,
    /// Estimated horizontal speed at the start of each sample (m/s), for the heading noise.
    pub horizontal_speed: Vec<f64>,
    /// Time step of each sample (s).
    pub dt: Vec<f64>,
}

impl AccelerationSeries {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.speed.len()
    }

    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.speed.is_empty()
    }
}

/// Extract the series from state estimates `(row, x̂)` with row times `times[row]`.
pub fn extract(states: &[(usize, Gaussian)], times: &[f64]) -> AccelerationSeries {
    let n = states.len().saturating_sub(1);
    let mut out = AccelerationSeries {
        speed: Vec::with_capacity(n),
        heading: Vec::with_capacity(n),
        vertical: Vec::with_capacity(n),
        horizontal_speed: Vec::with_capacity(n),
        dt: Vec::with_capacity(n),
    };
    for w in states.windows(2) {
        let dt = times[w[1].0] - times[w[0].0];
        out.push_pair(&w[0].1.mean, &w[1].1.mean, dt);
    }
    out
}

impl AccelerationSeries {
    /// Append the sample between consecutive estimates with means `a` and `b`, `dt` apart.
    pub fn push_pair(&mut self, a: &StateVector, b: &StateVector, dt: f64) {
        let s0 = a[3].hypot(a[4]);
        let s1 = b[3].hypot(b[4]);
        let h0 = a[4].atan2(a[3]);
        let h1 = b[4].atan2(b[3]);
        self.speed.push((s1 - s0) / dt);
        self.heading.push(wrap_angle(h1 - h0) / dt);
        self.vertical.push((b[5] - a[5]) / dt);
        self.horizontal_speed.push(s0);
        self.dt.push(dt);
    }
}

/// Variances of the estimation noise of each channel.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct EstimationNoise {
    /// Variance of `â − a` on the speed channel ((m/s²)²).
    pub speed: f64,
    /// `c` in `Var(â_θ − a_θ) = c / v_xy²` ((m/s²)²).
    pub heading_coefficient: f64,
    /// Variance of `â_z − a_z` ((m/s²)²).
    pub vertical: f64,
    /// Smallest horizontal speed used in `c / v_xy²` (m/s): below it the heading is noise.
    pub min_speed: f64,
}

impl EstimationNoise {
    /// Heading-noise variance at horizontal speed `speed`, capped at that of a uniformly
    /// random heading change (π²/3 per dt²), which it is once the speed is lost in the noise.
    #[inline]
    pub fn heading(&self, speed: f64, dt: f64) -> f64 {
        let s = speed.max(self.min_speed);
        (self.heading_coefficient / (s * s)).min(std::f64::consts::PI.powi(2) / 3.0 / (dt * dt))
    }
}

/// Each sample's noise variance per channel (speed, heading, vertical) for `series`: the
/// channel's variance, and for heading changes [`EstimationNoise::heading`] at the sample's
/// speed and step.
pub fn noise_variances(series: &AccelerationSeries, noise: &EstimationNoise) -> [Vec<f64>; 3] {
    let n = series.len();
    let heading = (0..n)
        .map(|k| noise.heading(series.horizontal_speed[k], series.dt[k]))
        .collect();
    [vec![noise.speed; n], heading, vec![noise.vertical; n]]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn angles_wrap_into_the_half_open_interval() {
        use std::f64::consts::PI;
        assert!((wrap_angle(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-12);
        assert!((wrap_angle(-3.0 * PI / 2.0) - PI / 2.0).abs() < 1e-12);
        assert_eq!(wrap_angle(PI), PI);
        assert!((wrap_angle(-PI) - PI).abs() < 1e-12);
        assert_eq!(wrap_angle(0.25), 0.25);
    }
}
