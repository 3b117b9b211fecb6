//! Filter settings shared by `track`, `demo` and `reproduce`.

use clap::{Args, ValueEnum};
use jmpp_core::filter::tracking::Gate;
use jmpp_core::model::linear::{
    InputTreatment, LinearModel, MeasurementNoise, ProcessNoise, StatePrior, TrackInitiation,
};

/// How the unknown input is handled.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ValueEnum)]
pub enum UnknownInput {
    /// Folded into the process noise with variance `--input-variance` (default).
    #[default]
    Folded,
    /// Estimated jointly with the state, one step late (delayed UMV estimator).
    Estimated,
}

/// Model and filter options.
#[derive(Args, Debug, Clone)]
pub struct ModelArgs {
    /// Process noise variance per position component per step (the paper's R = I6: 1).
    #[arg(long, default_value_t = 1.0)]
    pub process_noise_position: f64,
    /// Process noise variance per velocity component per step (the paper: 1).
    #[arg(long, default_value_t = 1.0)]
    pub process_noise_velocity: f64,
    /// Measurement noise variance per axis (the paper's Q = I3: 1).
    #[arg(long, default_value_t = 1.0)]
    pub measurement_noise: f64,
    /// Treatment of the unknown input a(k).
    #[arg(long, value_enum, default_value_t = UnknownInput::Folded)]
    pub unknown_input: UnknownInput,
    /// Variance q of the folded input, (m/s)² per second of velocity random walk; also the
    /// fallback of the estimated input where it cannot be estimated.
    #[arg(long, default_value_t = 10.0)]
    pub input_variance: f64,
    /// Velocity variance at track start, (m/s)².
    #[arg(long, default_value_t = 1.0e4)]
    pub initial_velocity_variance: f64,
    /// Start every track from this prior state mean `x,y,z,vx,vy,vz` (m, m/s) instead of its
    /// first measurement (with --prior-variance): the row at the prior's time is then its
    /// first measurement update, as in FilterPy with `x` and `P` set.
    #[arg(
        long,
        value_delimiter = ',',
        value_name = "X,Y,Z,VX,VY,VZ",
        allow_negative_numbers = true,
        requires = "prior_variance"
    )]
    pub prior_mean: Option<Vec<f64>>,
    /// The prior's variances of `x,y,z,vx,vy,vz` (m², (m/s)²); its covariance is diagonal.
    #[arg(
        long,
        value_delimiter = ',',
        value_name = "VAR_X,..,VAR_VZ",
        requires = "prior_mean"
    )]
    pub prior_variance: Option<Vec<f64>>,
    /// Time (s) the prior applies at; default: each track's first row.
    #[arg(long, requires = "prior_mean")]
    pub prior_time: Option<f64>,
}

impl ModelArgs {
    /// The state prior of `--prior-mean`, `--prior-variance` and `--prior-time`, validated.
    pub fn prior(&self) -> anyhow::Result<Option<StatePrior>> {
        let (Some(mean), Some(variances)) = (&self.prior_mean, &self.prior_variance) else {
            return Ok(None);
        };
        let six = |name: &str, v: &[f64]| -> anyhow::Result<[f64; 6]> {
            <[f64; 6]>::try_from(v).map_err(|_| {
                anyhow::anyhow!("{name} takes 6 comma-separated numbers, got {}", v.len())
            })
        };
        let mean = six("--prior-mean", mean)?;
        let variances = six("--prior-variance", variances)?;
        anyhow::ensure!(
            mean.iter().all(|v| v.is_finite()),
            "--prior-mean must be finite, got {mean:?}"
        );
        anyhow::ensure!(
            variances.iter().all(|v| v.is_finite() && *v > 0.0),
            "--prior-variance must be finite and > 0, got {variances:?}"
        );
        if let Some(t) = self.prior_time {
            anyhow::ensure!(t.is_finite(), "--prior-time must be finite, got {t}");
        }
        Ok(Some(StatePrior {
            t: self.prior_time,
            mean,
            variances,
        }))
    }

    /// The linear model these options describe.
    pub fn model(&self) -> anyhow::Result<LinearModel> {
        for (name, v) in [
            ("--process-noise-position", self.process_noise_position),
            ("--process-noise-velocity", self.process_noise_velocity),
            ("--input-variance", self.input_variance),
        ] {
            anyhow::ensure!(
                v.is_finite() && v >= 0.0,
                "{name} must be finite and >= 0, got {v}"
            );
        }
        for (name, v) in [
            ("--measurement-noise", self.measurement_noise),
            (
                "--initial-velocity-variance",
                self.initial_velocity_variance,
            ),
        ] {
            anyhow::ensure!(
                v.is_finite() && v > 0.0,
                "{name} must be finite and > 0, got {v}"
            );
        }
        Ok(LinearModel {
            process: ProcessNoise::PerStep {
                position: self.process_noise_position,
                velocity: self.process_noise_velocity,
            },
            measurement: MeasurementNoise::Isotropic(self.measurement_noise),
            input: match self.unknown_input {
                UnknownInput::Folded => InputTreatment::Folded {
                    variance: self.input_variance,
                },
                UnknownInput::Estimated => InputTreatment::Estimated {
                    fallback_variance: self.input_variance,
                },
            },
            initiation: TrackInitiation {
                velocity_variance: self.initial_velocity_variance,
                prior: self.prior()?,
            },
        })
    }
}

/// The innovation gate of a `--gate TAIL` option (`None` when not given); the error names the
/// option when the tail probability is not in (0, 1).
pub fn gate_from_tail(tail: Option<f64>) -> anyhow::Result<Option<Gate>> {
    tail.map(|tail| {
        anyhow::ensure!(
            tail > 0.0 && tail < 1.0,
            "--gate is a tail probability in (0, 1), got {tail}"
        );
        Ok(Gate {
            tail,
            ..Gate::default()
        })
    })
    .transpose()
}
