//! The residual lifetime of a link that is up: the time until the two nodes are first out of
//! range, by sampling each node's trajectory from its motion model.
//!
//! Each node's trajectory starts from a draw of its filtered state and moves by the steps of a
//! [`MotionSampler`]: the predictor's one-step Gaussian given the state exactly
//! ([`sample_paths`]; for the class-aware predictor the spike-and-slab pulses are then replaced
//! by the Gaussian of their first two moments), or the paper's motion model itself
//! ([`crate::topology::motion_sampler::SpikeAndSlabSteps`] with [`sample_paths_with`]). The
//! two nodes are drawn independently, as in [`crate::topology::link_probability`]. The same
//! samples give `P(link up at t + h)` ([`sampled_link_probability`]).
//!
//! A sample's lifetime is the first step at which the nodes are farther apart than the range,
//! among the samples in range at the start (the lifetime is conditional on the link being up
//! now); it is censored at the horizon. From the samples: the survival `P(up throughout
//! [t, t + h] | up at t)` at each step, the median and the 5 % and 95 % quantiles (the 90 %
//! interval). The link expiration time of [`crate::topology::link_expiration`] is the
//! baseline that ignores uncertainty and manoeuvres.

use crate::filter::kalman::{Filter, Gaussian};
use crate::topology::motion_sampler::{draw_gaussian, GaussianSteps, MotionSampler};
use nalgebra::Vector3;
use rand::Rng;

/// How trajectories are sampled.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LifetimeSettings {
    /// Trajectories per node.
    pub samples: usize,
    /// Step of the trajectories (s).
    pub step: f64,
    /// Longest lifetime resolved (s); longer ones are censored there.
    pub horizon: f64,
}

impl Default for LifetimeSettings {
    fn default() -> Self {
        LifetimeSettings {
            samples: 500,
            step: 1.0,
            horizon: 60.0,
        }
    }
}

impl LifetimeSettings {
    /// Check the settings: at least 10 samples, a positive step, at most 10,000 steps.
    pub fn validate(&self) -> Result<(), String> {
        if !(10..=100_000).contains(&self.samples) {
            return Err(format!(
                "samples must be 10 to 100,000, got {}",
                self.samples
            ));
        }
        if !(self.step.is_finite() && self.step > 0.0) {
            return Err(format!("step must be positive, got {}", self.step));
        }
        if !(self.horizon.is_finite() && self.horizon >= self.step)
            || self.horizon / self.step > 10_000.0
        {
            return Err(format!(
                "horizon must be at least one step and at most 10,000 steps, got {}",
                self.horizon
            ));
        }
        Ok(())
    }

    /// Steps in the horizon.
    pub fn steps(&self) -> usize {
        (self.horizon / self.step).round() as usize
    }
}

/// A node's sampled positions: `samples × (steps + 1)`, sample-major.
#[derive(Clone, Debug)]
pub struct SampledPaths {
    steps: usize,
    positions: Vec<Vector3<f64>>,
}

impl SampledPaths {
    /// The position of sample `s` at step `k`.
    pub fn at(&self, s: usize, k: usize) -> Vector3<f64> {
        self.positions[s * (self.steps + 1) + k]
    }

    /// Samples drawn.
    pub fn samples(&self) -> usize {
        self.positions.len() / (self.steps + 1)
    }
}

/// Sample `settings.samples` trajectories of a node from its state `start` (at the snapshot
/// time) with the one-step Gaussians of `filter` ([`GaussianSteps`]).
pub fn sample_paths<F: Filter<State = Gaussian>>(
    filter: &F,
    start: &Gaussian,
    settings: &LifetimeSettings,
    rng: &mut impl Rng,
) -> SampledPaths {
    sample_paths_with(&GaussianSteps(filter), start, settings, rng)
}

/// Sample `settings.samples` trajectories of a node from its state `start` with `sampler`:
/// each starts from a draw of `start` and moves by the sampler's steps.
pub fn sample_paths_with<S: MotionSampler>(
    sampler: &S,
    start: &Gaussian,
    settings: &LifetimeSettings,
    rng: &mut impl Rng,
) -> SampledPaths {
    let steps = settings.steps();
    let mut positions = Vec::with_capacity(settings.samples * (steps + 1));
    for _ in 0..settings.samples {
        let mut x = draw_gaussian(start, rng);
        let path = sampler.begin(rng);
        positions.push(Vector3::new(x[0], x[1], x[2]));
        for _ in 0..steps {
            x = sampler.step(&path, &x, settings.step, rng);
            positions.push(Vector3::new(x[0], x[1], x[2]));
        }
    }
    SampledPaths { steps, positions }
}

/// `P(link up at step k)` from sampled trajectories: the fraction of sample pairs (sample `s`
/// of one node with sample `s` of the other) within `range` of each other at step `k`. Its
/// sampling error is at most `0.5 / √samples`.
pub fn sampled_link_probability(a: &SampledPaths, b: &SampledPaths, range: f64, k: usize) -> f64 {
    let samples = a.samples().min(b.samples());
    let r2 = range * range;
    let up = (0..samples)
        .filter(|&s| (a.at(s, k) - b.at(s, k)).norm_squared() <= r2)
        .count();
    up as f64 / samples.max(1) as f64
}

/// The residual lifetime of one link.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct LinkLifetime {
    /// Fraction of the sample pairs in range at the start.
    pub up_now: f64,
    /// `P(up throughout [t, t + k·step] | up at t)` for `k = 0..=steps`.
    pub survival: Vec<f64>,
    /// Median lifetime (s); `f64::INFINITY` when more than half outlive the horizon.
    pub median: f64,
    /// 5 % and 95 % quantiles (s), infinite where censored.
    pub interval: (f64, f64),
}

/// The lifetime of the link between `a` and `b` under a range of `range` metres: sample `s`
/// of one with sample `s` of the other. `None` when no sample pair is in range at the start.
pub fn link_lifetime(
    a: &SampledPaths,
    b: &SampledPaths,
    range: f64,
    settings: &LifetimeSettings,
) -> Option<LinkLifetime> {
    let steps = settings.steps();
    let samples = a.samples().min(b.samples());
    let r2 = range * range;
    // Lifetimes in steps; `steps + 1` for one that outlives the horizon.
    let mut lifetimes = Vec::with_capacity(samples);
    for s in 0..samples {
        if (a.at(s, 0) - b.at(s, 0)).norm_squared() > r2 {
            continue;
        }
        let k = (1..=steps)
            .find(|&k| (a.at(s, k) - b.at(s, k)).norm_squared() > r2)
            .unwrap_or(steps + 1);
        lifetimes.push(k);
    }
    if lifetimes.is_empty() {
        return None;
    }
    let n = lifetimes.len();
    let survival = (0..=steps)
        .map(|k| lifetimes.iter().filter(|&&l| l > k).count() as f64 / n as f64)
        .collect();
    lifetimes.sort_unstable();
    // The lifetime is the step at which the link is first seen down: a sample that breaks at
    // step k lived between (k − 1)·step and k·step; k·step is reported (the first instant it
    // is known down), as the truth in an evaluation on the same grid is.
    let quantile = |q: f64| {
        let i = ((q * n as f64).ceil() as usize).clamp(1, n) - 1;
        let k = lifetimes[i];
        if k > steps {
            f64::INFINITY
        } else {
            k as f64 * settings.step
        }
    };
    Some(LinkLifetime {
        up_now: n as f64 / samples as f64,
        survival,
        median: quantile(0.5),
        interval: (quantile(0.05), quantile(0.95)),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::filter::tracking::predictor_for;
    use crate::model::linear::LinearModel;
    use crate::model::linear::{StateCovariance, StateVector};
    use crate::topology::link_expiration::link_expiration_time;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn state(p: [f64; 3], v: [f64; 3], var: f64) -> Gaussian {
        let mut g = Gaussian {
            mean: StateVector::zeros(),
            cov: StateCovariance::identity() * var,
        };
        for i in 0..3 {
            g.mean[i] = p[i];
            g.mean[i + 3] = v[i];
        }
        g
    }

    /// With nearly no noise the lifetime is the link expiration time (to the step), and its
    /// interval is the step that holds it.
    #[test]
    fn a_certain_pair_lives_its_expiration_time() {
        let mut model = LinearModel::paper(0.0);
        model.process = crate::model::linear::ProcessNoise::WhiteAcceleration {
            spectral_density: 1e-12,
        };
        let f = predictor_for(&model);
        let settings = LifetimeSettings {
            samples: 50,
            step: 0.5,
            horizon: 60.0,
        };
        let a = state([0.0, 0.0, 0.0], [10.0, 0.0, 0.0], 1e-12);
        let b = state([100.0, 0.0, 0.0], [-5.0, 0.0, 0.0], 1e-12);
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let pa = sample_paths(&f, &a, &settings, &mut rng);
        let pb = sample_paths(&f, &b, &settings, &mut rng);
        let l = link_lifetime(&pa, &pb, 300.0, &settings).unwrap();
        let let_s = link_expiration_time(
            &Vector3::new(-100.0, 0.0, 0.0),
            &Vector3::new(15.0, 0.0, 0.0),
            300.0,
        );
        assert_eq!(l.up_now, 1.0);
        assert!(
            (l.median - let_s).abs() <= settings.step,
            "{} against {let_s}",
            l.median
        );
        assert_eq!(l.interval.0, l.interval.1);
        assert_eq!(l.survival[0], 1.0);
        assert_eq!(*l.survival.last().unwrap(), 0.0);
        // Out of range now: no lifetime.
        let far = state([1000.0, 0.0, 0.0], [0.0; 3], 1e-12);
        let pf = sample_paths(&f, &far, &settings, &mut rng);
        assert!(link_lifetime(&pa, &pf, 300.0, &settings).is_none());
    }

    /// Under the paper's noise the survival never rises, the 90 % interval holds the median
    /// and has width, and the median of a pair that drifts apart steadily is within 5 s of
    /// its link expiration time.
    #[test]
    fn survival_falls_and_the_interval_holds_the_median() {
        let model = LinearModel::paper(1.0);
        let f = predictor_for(&model);
        let settings = LifetimeSettings::default();
        let a = state([0.0, 0.0, 0.0], [10.0, 0.0, 0.0], 4.0);
        let b = state([50.0, 0.0, 0.0], [0.0, 10.0, 0.0], 4.0);
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let pa = sample_paths(&f, &a, &settings, &mut rng);
        let pb = sample_paths(&f, &b, &settings, &mut rng);
        let l = link_lifetime(&pa, &pb, 200.0, &settings).unwrap();
        assert!(l.survival.windows(2).all(|w| w[1] <= w[0]));
        assert!(l.interval.0 <= l.median && l.median <= l.interval.1);
        assert!(l.interval.0 < l.interval.1, "{l:?}");
        let let_s = link_expiration_time(
            &Vector3::new(-50.0, 0.0, 0.0),
            &Vector3::new(10.0, -10.0, 0.0),
            200.0,
        );
        assert!(
            (l.median - let_s).abs() < 5.0,
            "{} against {let_s}",
            l.median
        );
    }
}
