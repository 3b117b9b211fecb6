//! How a node's future trajectory is drawn, one step at a time, for
//! [`crate::topology::link_lifetime`]: a [`MotionSampler`] starts a trajectory (drawing what
//! it keeps for its whole length) and moves a state by one step.
//!
//! * [`GaussianSteps`]: the one-step Gaussian of a filter's time update, given the state
//!   exactly (mean `E[x' | x]`, covariance `Cov[x' | x]`). For the class-aware filter
//!   ([`crate::predict::class_aware::ProfileAwareKalman`]) the spike-and-slab pulses are then
//!   replaced by the Gaussian of their first two moments, and every trajectory moves with the
//!   class's average input statistics.
//! * [`SpikeAndSlabSteps`]: the paper's motion model itself (eq. 3). Each trajectory draws its
//!   own profile `Θ ~ P(Θ | Ψ_c)` from the class prior, then at every step a pulse on speed,
//!   heading and vertical speed (0 with probability `1 − λ`, else `N(μ, σ²)`), applied to the
//!   velocity as the simulator applies it ([`crate::sim::simulation`]), plus the model's process
//!   noise `Q` (the paper's `R`). Its predictive distribution is the class's prior predictive,
//!   non-Gaussian as the truth is: a class whose heading pulses are large and frequent spreads
//!   its positions over a curved, heavy-tailed region that no single Gaussian of the same
//!   moments matches (docs/TOPOLOGY.md gives what that does to calibration).

use crate::filter::kalman::{Filter, Gaussian};
use crate::model::linear::{transition, LinearModel, StateCovariance, StateVector};
use crate::model::mobility::{ClassPrior, GammaParameterisation, MotionProfile};
use crate::numeric::covariance_factor::lower_factor;
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};

/// Draws trajectories step by step.
pub trait MotionSampler {
    /// What one trajectory keeps for its whole length.
    type Path;

    /// Start a trajectory.
    fn begin<R: Rng + ?Sized>(&self, rng: &mut R) -> Self::Path;

    /// The state one step of `dt` after `x`.
    fn step<R: Rng + ?Sized>(
        &self,
        path: &Self::Path,
        x: &StateVector,
        dt: f64,
        rng: &mut R,
    ) -> StateVector;
}

/// A draw from `N(mean, cov)`; a covariance that is not positive definite is taken by its
/// diagonal.
pub fn draw_gaussian<R: Rng + ?Sized>(g: &Gaussian, rng: &mut R) -> StateVector {
    let z = StateVector::from_fn(|_, _| StandardNormal.sample(rng));
    g.mean + lower_factor(&g.cov) * z
}

/// The one-step Gaussians of a filter's time update.
#[derive(Clone, Copy, Debug)]
pub struct GaussianSteps<'a, F>(pub &'a F);

impl<F: Filter<State = Gaussian>> MotionSampler for GaussianSteps<'_, F> {
    type Path = ();

    fn begin<R: Rng + ?Sized>(&self, _rng: &mut R) {}

    fn step<R: Rng + ?Sized>(&self, _: &(), x: &StateVector, dt: f64, rng: &mut R) -> StateVector {
        let mut g = Gaussian {
            mean: *x,
            cov: StateCovariance::zeros(),
        };
        self.0.predict(&mut g, dt);
        draw_gaussian(&g, rng)
    }
}

/// The paper's motion model: a profile per trajectory from the class prior, spike-and-slab
/// pulses every step, and the model's process noise.
#[derive(Clone, Debug)]
pub struct SpikeAndSlabSteps {
    prior: ClassPrior,
    gamma: GammaParameterisation,
    /// The step the process noise factor is for (s).
    dt: f64,
    /// `L` with `L Lᵀ = Q(dt)`.
    noise_factor: StateCovariance,
}

impl SpikeAndSlabSteps {
    /// Trajectories of class `prior` (its Gamma read as `gamma`) under `model`'s process
    /// noise, in steps of `dt`.
    pub fn new(
        prior: ClassPrior,
        gamma: GammaParameterisation,
        model: &LinearModel,
        dt: f64,
    ) -> Self {
        SpikeAndSlabSteps {
            prior,
            gamma,
            dt,
            noise_factor: lower_factor(&model.process.matrix(dt, 0.0)),
        }
    }
}

impl MotionSampler for SpikeAndSlabSteps {
    type Path = MotionProfile;

    fn begin<R: Rng + ?Sized>(&self, rng: &mut R) -> MotionProfile {
        self.prior.sample(self.gamma, rng)
    }

    /// The simulator's step: speed and heading of `(vx, vy)` moved by a pulse times `dt`,
    /// vertical speed by a pulse times `dt`, then `x' = F x + input + w`, `w ~ N(0, Q)`.
    /// `dt` must be the step the sampler was made for (its noise is for that step).
    fn step<R: Rng + ?Sized>(
        &self,
        theta: &MotionProfile,
        x: &StateVector,
        dt: f64,
        rng: &mut R,
    ) -> StateVector {
        debug_assert!((dt - self.dt).abs() <= 1e-12 * self.dt.max(1.0));
        let speed = x[3].hypot(x[4]);
        let heading = x[4].atan2(x[3]);
        let new_speed = speed + theta.speed.sample_pulse(rng) * dt;
        let new_heading = heading + theta.heading.sample_pulse(rng) * dt;
        let dvz = theta.vertical.sample_pulse(rng) * dt;
        let mut next = transition(dt) * x;
        next[3] += new_speed * new_heading.cos() - x[3];
        next[4] += new_speed * new_heading.sin() - x[4];
        next[5] += dvz;
        let z = StateVector::from_fn(|_, _| StandardNormal.sample(rng));
        next + self.noise_factor * z
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::simulation::{simulate, Scenario};
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    /// Ten-step displacements of the sampler and of the simulator, from the same start speed,
    /// agree in mean squared horizontal distance and in the fraction beyond its median, to
    /// their sampling error (class 2 of Table 1, whose pulses make the law far from Gaussian).
    #[test]
    fn the_sampler_moves_as_the_simulator_does() {
        let mut scenario = Scenario::paper();
        scenario.steps = 11;
        scenario.observation_rate = 1.0;
        scenario.classes = vec![scenario.classes[1].clone()];
        scenario.classes[0].objects = 4000;
        let tracks = simulate(&scenario, 5).unwrap();
        let sim: Vec<f64> = tracks
            .iter()
            .map(|t| {
                let (a, b) = (t.truth[0], t.truth[10]);
                (b[0] - a[0]).hypot(b[1] - a[1])
            })
            .collect();
        let model = LinearModel {
            process: crate::model::linear::ProcessNoise::PerStep {
                position: scenario.process_noise_position,
                velocity: scenario.process_noise_velocity,
            },
            ..LinearModel::paper(1.0)
        };
        let sampler =
            SpikeAndSlabSteps::new(scenario.classes[0].prior, scenario.gamma, &model, 1.0);
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let drawn: Vec<f64> = tracks
            .iter()
            .map(|t| {
                let theta = sampler.begin(&mut rng);
                let mut x = t.truth[0];
                for _ in 0..10 {
                    x = sampler.step(&theta, &x, 1.0, &mut rng);
                }
                (x[0] - t.truth[0][0]).hypot(x[1] - t.truth[0][1])
            })
            .collect();
        let n = sim.len() as f64;
        let mean_sq = |v: &[f64]| v.iter().map(|d| d * d).sum::<f64>() / n;
        let sd_sq = |v: &[f64], m: f64| {
            (v.iter().map(|d| (d * d - m).powi(2)).sum::<f64>() / n).sqrt() / n.sqrt()
        };
        let (ms, md) = (mean_sq(&sim), mean_sq(&drawn));
        let se = (sd_sq(&sim, ms).powi(2) + sd_sq(&drawn, md).powi(2)).sqrt();
        assert!((ms - md).abs() < 4.0 * se, "{ms} against {md} ± {se}");
        let mut sorted = sim.clone();
        sorted.sort_by(f64::total_cmp);
        let median = sorted[sorted.len() / 2];
        let beyond = drawn.iter().filter(|&&d| d > median).count() as f64 / n;
        // Binomial error of a fraction near 1/2 over n, for each of the two samples.
        assert!(
            (beyond - 0.5).abs() < 4.0 * (0.5f64 / n).sqrt(),
            "{beyond} beyond the simulator's median"
        );
    }
}
