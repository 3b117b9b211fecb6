//! The hierarchical input model of the paper's section III.
//!
//! Per object `i` and channel `ζ ∈ {speed, heading, vertical}`, the input is spike-and-slab
//! (eq. 3): `a_i^ζ(k) ~ (1 − λ) δ(0) + λ N(μ, σ²)`; the object's **motion profile**
//! `Θ_i = {(λ, μ, σ²)}_ζ` ([`MotionProfile`]). Its parameters are drawn from the class
//! hyper-parameters `Ψ_c` ([`ClassPrior`]) by eq. (4):
//!
//! ```text
//! λ ~ Beta(a, b),   τ = 1/σ² ~ Gamma(α, β),   μ ~ N(μ_c, σ²/n)
//! ```
//!
//! Readings of what the paper leaves open (see `docs/` and the reproduction notes):
//! * Gamma(α, β) is **shape/scale** by default (mean τ = αβ), which makes the paper's class 3
//!   the most manoeuvrable; shape/rate is available as [`GammaParameterisation::ShapeRate`].
//! * The prior on μ uses the object's own σ² (the conjugate Normal–Gamma reading of
//!   `σ²/n`), and the class mean μ_c is 0 unless given.

use rand::Rng;
use rand_distr::{Beta, Distribution, Gamma, Normal};
use serde::{Deserialize, Serialize};

/// How the Gamma prior's second parameter is read.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GammaParameterisation {
    /// `Gamma(shape α, scale β)`, mean αβ (default; the reading that works, per the notes).
    #[default]
    ShapeScale,
    /// `Gamma(shape α, rate β)`, mean α/β.
    ShapeRate,
}

impl GammaParameterisation {
    /// The scale parameter for shape `alpha` and the paper's second parameter `beta`.
    pub fn scale(&self, beta: f64) -> f64 {
        match self {
            GammaParameterisation::ShapeScale => beta,
            GammaParameterisation::ShapeRate => 1.0 / beta,
        }
    }

    /// The paper's second parameter `β` for a fitted `scale` (the inverse of [`Self::scale`]).
    pub fn second_parameter(&self, scale: f64) -> f64 {
        match self {
            GammaParameterisation::ShapeScale => scale,
            GammaParameterisation::ShapeRate => 1.0 / scale,
        }
    }
}

/// Hyper-parameters of one channel of `Ψ_c`: `(a, b)`, `(α, β)`, `μ_c` and `n` of eq. (4).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChannelPrior {
    /// Beta parameters `(a, b)` of the pulse probability λ.
    pub beta: [f64; 2],
    /// Gamma parameters `(α, β)` of the pulse precision τ = 1/σ².
    pub gamma: [f64; 2],
    /// Class mean `μ_c` of the pulse mean (0 when not given, as the notes found).
    #[serde(default)]
    pub mean: f64,
    /// Shrinkage `n` of the pulse-mean prior.
    pub shrinkage: f64,
}

/// `Ψ_c`: the priors of a class's three channels.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClassPrior {
    /// Speed-change channel (m/s per s), horizontal plane.
    pub speed: ChannelPrior,
    /// Heading-change channel (rad/s).
    pub heading: ChannelPrior,
    /// Vertical-speed-change channel (m/s per s). Table 1 gives none; the paper scenario uses
    /// the speed parameters, as the notes did.
    pub vertical: ChannelPrior,
}

/// One channel of `Θ_i`: pulse probability per step λ, pulse mean μ and pulse variance σ².
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ChannelProfile {
    /// Probability of a pulse per step, λ.
    pub rate: f64,
    /// Pulse mean, μ.
    pub mean: f64,
    /// Pulse variance, σ².
    pub variance: f64,
}

/// `Θ_i`: the motion profile of one object.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MotionProfile {
    /// Speed channel.
    pub speed: ChannelProfile,
    /// Heading channel.
    pub heading: ChannelProfile,
    /// Vertical channel.
    pub vertical: ChannelProfile,
}

impl MotionProfile {
    /// No pulses on any channel: the object moves only by the process noise (pulse-free
    /// calibration runs).
    pub const PULSE_FREE: MotionProfile = {
        let silent = ChannelProfile {
            rate: 0.0,
            mean: 0.0,
            variance: 1.0,
        };
        MotionProfile {
            speed: silent,
            heading: silent,
            vertical: silent,
        }
    };
}

/// Errors in hyper-parameters.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum PriorError {
    /// A parameter that must be positive is not, or is beyond 1e-100 to 1e100.
    #[error("{name} must be from 1e-100 to 1e100, got {value}")]
    NotPositive {
        /// Which parameter.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// A mean beyond ±1e6.
    #[error("{name} must be within ±1e6, got {value}")]
    NotFinite {
        /// Which parameter.
        name: &'static str,
        /// Its value.
        value: f64,
    },
}

/// The range of a prior's positive parameters: wide enough for every fitted library, narrow
/// enough that a drawn variance divided by the shrinkage stays finite.
const POSITIVE_RANGE: std::ops::RangeInclusive<f64> = 1e-100..=1e100;

/// The largest magnitude of a prior's mean (m/s² or rad/s per step).
const MAX_MEAN: f64 = 1e6;

fn positive(name: &'static str, value: f64) -> Result<(), PriorError> {
    if POSITIVE_RANGE.contains(&value) {
        Ok(())
    } else {
        Err(PriorError::NotPositive { name, value })
    }
}

impl ChannelPrior {
    /// Check that every parameter is valid.
    pub fn validate(&self) -> Result<(), PriorError> {
        positive("beta.a", self.beta[0])?;
        positive("beta.b", self.beta[1])?;
        positive("gamma.alpha", self.gamma[0])?;
        positive("gamma.beta", self.gamma[1])?;
        positive("shrinkage", self.shrinkage)?;
        if !(-MAX_MEAN..=MAX_MEAN).contains(&self.mean) {
            return Err(PriorError::NotFinite {
                name: "mean",
                value: self.mean,
            });
        }
        Ok(())
    }

    /// Draw `(λ, μ, σ²)` from eq. (4). The parameters must be valid ([`Self::validate`]).
    pub fn sample<R: Rng + ?Sized>(
        &self,
        gamma: GammaParameterisation,
        rng: &mut R,
    ) -> ChannelProfile {
        let rate = Beta::new(self.beta[0], self.beta[1])
            .expect("validated Beta parameters")
            .sample(rng);
        let precision = Gamma::new(self.gamma[0], gamma.scale(self.gamma[1]))
            .expect("validated Gamma parameters")
            .sample(rng)
            .max(*POSITIVE_RANGE.start());
        let variance = 1.0 / precision;
        let mean = Normal::new(self.mean, (variance / self.shrinkage).sqrt())
            .expect("finite standard deviation")
            .sample(rng);
        ChannelProfile {
            rate,
            mean,
            variance,
        }
    }
}

impl ClassPrior {
    /// Check every channel.
    pub fn validate(&self) -> Result<(), PriorError> {
        self.speed.validate()?;
        self.heading.validate()?;
        self.vertical.validate()
    }

    /// Draw a motion profile `Θ_i ~ P(Θ | Ψ_c)`.
    pub fn sample<R: Rng + ?Sized>(
        &self,
        gamma: GammaParameterisation,
        rng: &mut R,
    ) -> MotionProfile {
        MotionProfile {
            speed: self.speed.sample(gamma, rng),
            heading: self.heading.sample(gamma, rng),
            vertical: self.vertical.sample(gamma, rng),
        }
    }
}

impl ChannelProfile {
    /// Draw one input value of eq. (3): 0 with probability 1 − λ, else N(μ, σ²).
    #[inline]
    pub fn sample_pulse<R: Rng + ?Sized>(&self, rng: &mut R) -> f64 {
        if rng.gen::<f64>() < self.rate {
            let z: f64 = rng.sample(rand_distr::StandardNormal);
            self.mean + self.variance.sqrt() * z
        } else {
            0.0
        }
    }
}

/// Table 1 of the paper: the three classes' hyper-parameters, speed and heading alike.
/// The vertical channel takes the speed channel's values (Table 1 gives none).
pub fn table1_classes() -> [ClassPrior; 3] {
    let channel = |a: f64, b: f64, alpha: f64, beta: f64, n: f64| ChannelPrior {
        beta: [a, b],
        gamma: [alpha, beta],
        mean: 0.0,
        shrinkage: n,
    };
    let class = |c: ChannelPrior| ClassPrior {
        speed: c,
        heading: c,
        vertical: c,
    };
    [
        class(channel(2.0, 50.0, 10.0, 10.0, 1.0)),
        class(channel(4.0, 4.0, 2.0, 0.5, 2.0)),
        class(channel(50.0, 2.0, 2.0, 0.1, 10.0)),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    /// Sample means of λ and τ match the Beta and Gamma means within 5 standard errors.
    #[test]
    fn sampled_profiles_follow_the_priors() {
        let prior = table1_classes()[1].speed;
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let n = 20_000;
        let draws: Vec<ChannelProfile> = (0..n)
            .map(|_| prior.sample(GammaParameterisation::ShapeScale, &mut rng))
            .collect();
        let mean_rate = draws.iter().map(|d| d.rate).sum::<f64>() / n as f64;
        let (a, b) = (prior.beta[0], prior.beta[1]);
        let rate_sd = (a * b / ((a + b).powi(2) * (a + b + 1.0))).sqrt();
        assert!((mean_rate - a / (a + b)).abs() < 5.0 * rate_sd / (n as f64).sqrt());
        let mean_tau = draws.iter().map(|d| 1.0 / d.variance).sum::<f64>() / n as f64;
        let (alpha, beta) = (prior.gamma[0], prior.gamma[1]);
        let tau_sd = (alpha * beta * beta).sqrt();
        assert!((mean_tau - alpha * beta).abs() < 5.0 * tau_sd / (n as f64).sqrt());
    }
}
