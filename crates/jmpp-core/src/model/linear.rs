//! The universal mobility model of the paper's section III, eq. (1):
//!
//! ```text
//! x(k+1) = A(dt) x(k) + F a(k) + w(k),   w ~ N(0, Q)
//! z(k)   = H x(k) + ζ(k),                ζ ~ N(0, R)
//! ```
//!
//! with the state `x = [x y z vx vy vz]ᵀ`, `A = [I dt·I; 0 I]`, `F = [0 I]ᵀ` and `H = [I 0]`.
//!
//! **Naming.** The paper calls the process noise covariance `R` and the measurement noise
//! covariance `Q`. jmpp follows the filtering literature instead (Bishop; Gillijns & De Moor):
//! **`Q` is the process noise, `R` the measurement noise.** The paper's simulation setting
//! "R = I₆, Q = I₃" is therefore `Q = I₆, R = I₃` here.
//!
//! The input `a(k)` enters through `F` without a `dt` factor, so in this model it is a velocity
//! increment per step; [`crate::sim::simulation`] produces it as `F·a = v_new − v_old` from speed and
//! heading changes, as the reproduction notes found works.

use nalgebra::{Matrix3, Matrix6, SMatrix, Vector3, Vector6};
use serde::{Deserialize, Serialize};

/// Number of state components `[x y z vx vy vz]`.
pub const STATE_DIM: usize = 6;
/// Number of measured components `[x y z]`.
pub const MEAS_DIM: usize = 3;

/// State vector `[x y z vx vy vz]ᵀ` (m, m/s).
pub type StateVector = Vector6<f64>;
/// State covariance.
pub type StateCovariance = Matrix6<f64>;
/// The 3×6 measurement matrix type.
pub type MeasurementMatrix = SMatrix<f64, 3, 6>;
/// The 6×3 input matrix type.
pub type InputMatrix = SMatrix<f64, 6, 3>;

/// `A(dt) = [I dt·I; 0 I]` of eq. (1).
pub fn transition(dt: f64) -> StateCovariance {
    let mut a = StateCovariance::identity();
    for i in 0..3 {
        a[(i, i + 3)] = dt;
    }
    a
}

/// `F = [0 I]ᵀ` of eq. (1): the input is a velocity increment.
pub fn input_matrix() -> InputMatrix {
    let mut f = InputMatrix::zeros();
    for i in 0..3 {
        f[(i + 3, i)] = 1.0;
    }
    f
}

/// `H = [I 0]` of eq. (1) (the paper prints it transposed; positions are what is measured).
pub fn measurement_matrix() -> MeasurementMatrix {
    let mut h = MeasurementMatrix::zeros();
    for i in 0..3 {
        h[(i, i)] = 1.0;
    }
    h
}

/// Process noise `Q` (the paper's `R`), with the unknown input optionally folded in.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
#[allow(clippy::large_enum_variant)] // a configuration value, kept `Copy`; not per track
pub enum ProcessNoise {
    /// The paper's convention: a fixed diagonal covariance added every step, whatever `dt`
    /// (the paper's simulation uses `position = velocity = 1`, i.e. `I₆`).
    PerStep {
        /// Variance added to each position component per step (m²).
        position: f64,
        /// Variance added to each velocity component per step ((m/s)²).
        velocity: f64,
    },
    /// Continuous white-noise acceleration of spectral density `q` (m²/s³) per axis,
    /// discretised exactly: per axis `q·[dt³/3, dt²/2; dt²/2, dt]` (Bar-Shalom, Li & Kirubarajan,
    /// sec. 6.2.2). The natural choice for irregular sampling.
    WhiteAcceleration {
        /// Spectral density per axis (m²/s³).
        spectral_density: f64,
    },
    /// Any constant symmetric positive semi-definite 6×6 matrix added every step. It may couple
    /// axes; filters then fall back to the dense textbook form.
    Dense(StateCovariance),
}

impl ProcessNoise {
    /// The paper's `I₆` (its `R = I₆`).
    pub const PAPER: ProcessNoise = ProcessNoise::PerStep {
        position: 1.0,
        velocity: 1.0,
    };

    /// The 2×2 per-axis block `[pp pv; pv vv]` for a step of length `dt`, with the folded
    /// unknown-input variance `input_variance` added to the velocity term as `q_u·dt`
    /// (a velocity random walk, consistent when steps are subdivided).
    /// `None` when this noise couples axes.
    #[inline]
    pub fn axis_block(&self, dt: f64, input_variance: f64) -> Option<[f64; 3]> {
        match *self {
            ProcessNoise::PerStep { position, velocity } => {
                Some([position, 0.0, velocity + input_variance * dt])
            }
            ProcessNoise::WhiteAcceleration {
                spectral_density: q,
            } => {
                let dt2 = dt * dt;
                Some([
                    q * dt2 * dt / 3.0,
                    q * dt2 / 2.0,
                    q * dt + input_variance * dt,
                ])
            }
            ProcessNoise::Dense(_) => None,
        }
    }

    /// The full 6×6 covariance for a step of length `dt`, folded input included.
    pub fn matrix(&self, dt: f64, input_variance: f64) -> StateCovariance {
        match self {
            ProcessNoise::Dense(q) => {
                let mut q = *q;
                for i in 3..6 {
                    q[(i, i)] += input_variance * dt;
                }
                q
            }
            other => {
                let b = other
                    .axis_block(dt, input_variance)
                    .expect("axis-structured");
                axis_blocks_to_dense(&[b, b, b])
            }
        }
    }
}

/// Measurement noise `R` (the paper's `Q`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", content = "variance", rename_all = "snake_case")]
pub enum MeasurementNoise {
    /// `σ²·I₃` (the paper: `I₃`).
    Isotropic(f64),
    /// Independent axes with their own variances (e.g. GNSS: vertical worse than horizontal).
    Diagonal([f64; 3]),
    /// Any symmetric positive definite 3×3 matrix; filters then fall back to the dense form.
    Dense(Matrix3<f64>),
}

impl MeasurementNoise {
    /// The paper's `I₃` (its `Q = I₃`).
    pub const PAPER: MeasurementNoise = MeasurementNoise::Isotropic(1.0);

    /// Per-axis variances when the axes are independent.
    #[inline]
    pub fn diagonal(&self) -> Option<[f64; 3]> {
        match *self {
            MeasurementNoise::Isotropic(s) => Some([s, s, s]),
            MeasurementNoise::Diagonal(d) => Some(d),
            MeasurementNoise::Dense(_) => None,
        }
    }

    /// The full 3×3 covariance.
    pub fn matrix(&self) -> Matrix3<f64> {
        match self {
            MeasurementNoise::Dense(r) => *r,
            other => Matrix3::from_diagonal(&Vector3::from(other.diagonal().unwrap())),
        }
    }
}

/// How the unknown input `a(k)` of eq. (1) is treated by the filter.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum InputTreatment {
    /// Folded into the process noise as a velocity random walk of variance `variance·dt`
    /// per step (the default; `variance` = 10 (m/s)² per second for the paper scenario).
    Folded {
        /// Variance of the velocity increment per second, (m/s)²/s.
        variance: f64,
    },
    /// Estimated jointly with the state by the delayed unbiased minimum-variance estimator of
    /// [`crate::filter::unknown_input`].
    Estimated {
        /// Variance per second of an input that cannot be estimated (a missing observation
        /// two steps ahead, an unobserved axis), treated as folded noise there.
        fallback_variance: f64,
    },
}

impl InputTreatment {
    /// Variance folded into the process noise (0 when the input is estimated).
    pub fn folded_variance(&self) -> f64 {
        match *self {
            InputTreatment::Folded { variance } => variance,
            InputTreatment::Estimated { .. } => 0.0,
        }
    }
}

/// A Gaussian prior on the state at a time, before any measurement at that time: how a
/// textbook filter (FilterPy's `KalmanFilter` with `x`, `P` set) starts. Diagonal covariance.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct StatePrior {
    /// Time the prior applies at (s); `None`: each track's first row.
    pub t: Option<f64>,
    /// Prior mean `(x, y, z, vx, vy, vz)`.
    pub mean: [f64; 6],
    /// Prior variances of the same components (m², (m/s)²).
    pub variances: [f64; 6],
}

/// How a track's filter starts.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrackInitiation {
    /// Variance of each velocity component at the first observation ((m/s)²), when a track
    /// starts at its first measurement (position from it, with the measurement variance).
    pub velocity_variance: f64,
    /// A prior to start from instead: the filter starts at the prior's time with its mean and
    /// covariance, and the row at that time (if measured) is its first measurement update.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub prior: Option<StatePrior>,
}

impl Default for TrackInitiation {
    fn default() -> Self {
        // 100 m/s standard deviation: covers drones to airliners without being a diffuse prior.
        TrackInitiation {
            velocity_variance: 1.0e4,
            prior: None,
        }
    }
}

/// The linear-Gaussian model a filter runs on: `A(dt)`, `F`, `H` are fixed by eq. (1);
/// the noises and the treatment of the input are configurable.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LinearModel {
    /// Process noise `Q` (the paper's `R`).
    pub process: ProcessNoise,
    /// Measurement noise `R` (the paper's `Q`).
    pub measurement: MeasurementNoise,
    /// Unknown input handling.
    pub input: InputTreatment,
    /// Track initiation prior.
    pub initiation: TrackInitiation,
}

impl LinearModel {
    /// The paper's setting (`Q = I₆`, `R = I₃`) with the input folded in as variance `q`.
    pub fn paper(q: f64) -> Self {
        LinearModel {
            process: ProcessNoise::PAPER,
            measurement: MeasurementNoise::PAPER,
            input: InputTreatment::Folded { variance: q },
            initiation: TrackInitiation::default(),
        }
    }
}

/// Expand three per-axis 2×2 symmetric blocks `[pp, pv, vv]` into the 6×6 matrix on the
/// `[x y z vx vy vz]` ordering.
pub fn axis_blocks_to_dense(blocks: &[[f64; 3]; 3]) -> StateCovariance {
    let mut m = StateCovariance::zeros();
    for (i, b) in blocks.iter().enumerate() {
        m[(i, i)] = b[0];
        m[(i, i + 3)] = b[1];
        m[(i + 3, i)] = b[1];
        m[(i + 3, i + 3)] = b[2];
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn h_f_is_zero_and_h_a_f_is_dt_identity() {
        let h = measurement_matrix();
        let f = input_matrix();
        assert_eq!(h * f, Matrix3::zeros());
        let haf = h * transition(0.5) * f;
        assert_eq!(haf, Matrix3::identity() * 0.5);
    }

    #[test]
    fn white_acceleration_matches_dense() {
        let p = ProcessNoise::WhiteAcceleration {
            spectral_density: 2.0,
        };
        let q = p.matrix(3.0, 0.0);
        assert!((q[(0, 0)] - 2.0 * 27.0 / 3.0).abs() < 1e-12);
        assert!((q[(1, 4)] - 2.0 * 9.0 / 2.0).abs() < 1e-12);
        assert_eq!(q[(0, 1)], 0.0);
    }
}
