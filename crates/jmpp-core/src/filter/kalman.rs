//! Step 1 of the paper's section IV: Kalman filtering with intermittent observations.
//!
//! When an observation is missing only the time update runs ("in the case of intermittent
//! observation, the prediction is performed solely based on the time update equations");
//! Sinopoli et al. (2004) and Jia et al. (2013) analyse this filter.
//!
//! Two interchangeable implementations of one [`Filter`] interface, in the spirit of Stone
//! Soup's predictor/updater components:
//!
//! * [`DenseKalman`]: the textbook filter on the full 6×6 covariance (Bishop, *Pattern
//!   Recognition and Machine Learning*, sec. 13.3.1). Accepts every [`LinearModel`].
//! * [`AxisKalman`]: exploits the structure of eq. (1). With `A = [I dt·I; 0 I]`, `H = [I 0]`,
//!   a process noise that does not couple axes and a diagonal measurement noise, the filter
//!   separates exactly into three independent (position, velocity) filters of dimension 2
//!   with a scalar measurement each. One update then costs ~60 flops and one division per
//!   axis instead of several 6×6 products and a 3×3 inverse, and the state takes 120 bytes.
//!   It gives the same numbers as [`DenseKalman`] up to rounding (a test checks 1e-9).
//!
//! [`KalmanFilter::for_model`] picks the axis form whenever the model allows it and the dense
//! form otherwise, so the structure we exploit never changes a result.

use crate::model::geodesy::FrameChange;
use crate::model::linear::{
    axis_blocks_to_dense, measurement_matrix, transition, LinearModel, ProcessNoise,
    StateCovariance, StatePrior, StateVector,
};
use crate::model::observation::{Measurement, ObservedAxes};
use nalgebra::Matrix3;

/// A Gaussian state estimate: mean and covariance on `[x y z vx vy vz]`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Gaussian {
    /// Mean.
    pub mean: StateVector,
    /// Covariance.
    pub cov: StateCovariance,
}

impl Gaussian {
    /// The same estimate in another ENU frame: positions by `p' = R p + o`, velocities by
    /// `v' = R v`, the covariance by `J P Jᵀ` with `J = diag(R, R)` (exact: the change is
    /// affine).
    pub fn in_frame(&self, change: &FrameChange) -> Gaussian {
        let r = Matrix3::from_fn(|i, j| change.rotation[i][j]);
        let mut j = StateCovariance::zeros();
        j.fixed_view_mut::<3, 3>(0, 0).copy_from(&r);
        j.fixed_view_mut::<3, 3>(3, 3).copy_from(&r);
        let mut mean = j * self.mean;
        for i in 0..3 {
            mean[i] += change.offset[i];
        }
        let cov = j * self.cov * j.transpose();
        Gaussian {
            mean,
            // Symmetric as the input is (rounding leaves the two triangles apart).
            cov: (cov + cov.transpose()) * 0.5,
        }
    }
}

/// One stage-swappable filter: initiate, time update, measurement update.
///
/// `State` is the filter's own compact per-track state (a `Copy` value), so a tracker is a
/// map from track id to `State` whatever the implementation.
pub trait Filter: Sync {
    /// Per-track filter state.
    type State: Copy + Send + Sync + std::fmt::Debug;

    /// Start a track at its first measurement: position from the measurement with the
    /// measurement variance, velocity zero with the model's initiation variance.
    fn initiate(&self, z: &Measurement) -> Self::State;

    /// Start a track from a prior: its mean, and its variances on the diagonal.
    fn start(&self, prior: &StatePrior) -> Self::State;

    /// The prior tracks start from, if the model sets one (else each track starts at its
    /// first measurement, [`Filter::initiate`]).
    fn prior(&self) -> Option<StatePrior>;

    /// Time update over `dt` seconds: `x ← A(dt) x`, `P ← A P Aᵀ + Q(dt)`.
    fn predict(&self, state: &mut Self::State, dt: f64);

    /// Measurement update with `z`.
    fn update(&self, state: &mut Self::State, z: &Measurement);

    /// The estimate as a full Gaussian.
    fn gaussian(&self, state: &Self::State) -> Gaussian;
}

/// The textbook Kalman filter on dense 6×6 matrices.
#[derive(Clone, Copy, Debug)]
pub struct DenseKalman {
    model: LinearModel,
    r: Matrix3<f64>,
}

impl DenseKalman {
    /// A dense filter for any model.
    pub fn new(model: LinearModel) -> Self {
        DenseKalman {
            model,
            r: model.measurement.matrix(),
        }
    }
}

impl Filter for DenseKalman {
    type State = Gaussian;

    fn initiate(&self, z: &Measurement) -> Gaussian {
        let mut mean = StateVector::zeros();
        let mut cov = StateCovariance::zeros();
        let n = z.observed_axis_count();
        for i in 0..n {
            mean[i] = z.position[i];
            for j in 0..n {
                cov[(i, j)] = self.r[(i, j)];
            }
        }
        for i in 3..6 {
            cov[(i, i)] = self.model.initiation.velocity_variance;
        }
        Gaussian { mean, cov }
    }

    fn prior(&self) -> Option<StatePrior> {
        self.model.initiation.prior
    }

    fn start(&self, prior: &StatePrior) -> Gaussian {
        Gaussian {
            mean: StateVector::from_column_slice(&prior.mean),
            cov: StateCovariance::from_diagonal(&StateVector::from_column_slice(&prior.variances)),
        }
    }

    fn predict(&self, s: &mut Gaussian, dt: f64) {
        let a = transition(dt);
        s.mean = a * s.mean;
        s.cov = a * s.cov * a.transpose()
            + self
                .model
                .process
                .matrix(dt, self.model.input.folded_variance());
    }

    fn update(&self, s: &mut Gaussian, z: &Measurement) {
        let h = measurement_matrix();
        match z.axes {
            ObservedAxes::All => {
                let innovation = z.position - h * s.mean;
                let ph = s.cov * h.transpose();
                let sm = h * ph + self.r;
                let s_inv = sm
                    .try_inverse()
                    .expect("innovation covariance is positive definite");
                let k = ph * s_inv;
                s.mean += k * innovation;
                s.cov -= k * h * s.cov;
            }
            ObservedAxes::Horizontal => {
                let h2 = h.fixed_rows::<2>(0).into_owned();
                let innovation = z.position.fixed_rows::<2>(0) - h2 * s.mean;
                let ph = s.cov * h2.transpose();
                let sm = h2 * ph + self.r.fixed_view::<2, 2>(0, 0);
                let s_inv = sm
                    .try_inverse()
                    .expect("innovation covariance is positive definite");
                let k = ph * s_inv;
                s.mean += k * innovation;
                s.cov -= k * h2 * s.cov;
            }
        }
    }

    fn gaussian(&self, s: &Gaussian) -> Gaussian {
        *s
    }
}

/// Per-track state of [`AxisKalman`]: the mean on `[x y z vx vy vz]` and, per axis, the
/// symmetric 2×2 covariance `[pp, pv, vv]` of (position, velocity). 120 bytes.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct AxisState {
    /// Mean `[x y z vx vy vz]`.
    pub mean: [f64; 6],
    /// Per-axis covariance blocks `[pp, pv, vv]`.
    pub cov: [[f64; 3]; 3],
}

/// Process-noise block of one axis as a function of `dt`, precomputed from [`ProcessNoise`].
#[derive(Clone, Copy, Debug)]
enum AxisNoise {
    /// Fixed per-step block plus `q_u·dt` on velocity.
    PerStep { pp: f64, vv: f64, input: f64 },
    /// `q·[dt³/3, dt²/2; dt²/2, dt]` plus `q_u·dt` on velocity.
    White { q: f64, input: f64 },
}

impl AxisNoise {
    #[inline(always)]
    fn block(&self, dt: f64) -> (f64, f64, f64) {
        match *self {
            AxisNoise::PerStep { pp, vv, input } => (pp, 0.0, vv + input * dt),
            AxisNoise::White { q, input } => {
                let dt2 = dt * dt;
                (q * dt2 * dt * (1.0 / 3.0), 0.5 * q * dt2, (q + input) * dt)
            }
        }
    }
}

/// The axis-separated Kalman filter, for models whose process noise does not couple axes and
/// whose measurement noise is diagonal ([`AxisKalman::new`] returns `None` otherwise).
#[derive(Clone, Copy, Debug)]
pub struct AxisKalman {
    noise: AxisNoise,
    r: [f64; 3],
    velocity_variance: f64,
    prior: Option<StatePrior>,
}

impl AxisKalman {
    /// The axis form, or `None` when the model couples axes.
    pub fn new(model: LinearModel) -> Option<Self> {
        let r = model.measurement.diagonal()?;
        let input = model.input.folded_variance();
        let noise = match model.process {
            ProcessNoise::PerStep { position, velocity } => AxisNoise::PerStep {
                pp: position,
                vv: velocity,
                input,
            },
            ProcessNoise::WhiteAcceleration { spectral_density } => AxisNoise::White {
                q: spectral_density,
                input,
            },
            ProcessNoise::Dense(_) => return None,
        };
        Some(AxisKalman {
            noise,
            r,
            velocity_variance: model.initiation.velocity_variance,
            prior: model.initiation.prior,
        })
    }

    /// Scalar update of one axis.
    #[inline(always)]
    fn update_axis(s: &mut AxisState, i: usize, z: f64, r: f64) {
        let [pp, pv, vv] = s.cov[i];
        let inv = 1.0 / (pp + r);
        let k0 = pp * inv;
        let k1 = pv * inv;
        let y = z - s.mean[i];
        s.mean[i] += k0 * y;
        s.mean[i + 3] += k1 * y;
        // P ← (I − K H) P, the same form as the dense filter.
        s.cov[i] = [pp - k0 * pp, pv - k0 * pv, vv - k1 * pv];
    }
}

impl Filter for AxisKalman {
    type State = AxisState;

    fn initiate(&self, z: &Measurement) -> AxisState {
        let n = z.observed_axis_count();
        let mut mean = [0.0; 6];
        let mut cov = [[0.0, 0.0, self.velocity_variance]; 3];
        for i in 0..n {
            mean[i] = z.position[i];
            cov[i][0] = self.r[i];
        }
        AxisState { mean, cov }
    }

    fn prior(&self) -> Option<StatePrior> {
        self.prior
    }

    fn start(&self, prior: &StatePrior) -> AxisState {
        let v = prior.variances;
        AxisState {
            mean: prior.mean,
            cov: [[v[0], 0.0, v[3]], [v[1], 0.0, v[4]], [v[2], 0.0, v[5]]],
        }
    }

    #[inline(always)]
    fn predict(&self, s: &mut AxisState, dt: f64) {
        let (qpp, qpv, qvv) = self.noise.block(dt);
        for i in 0..3 {
            s.mean[i] += dt * s.mean[i + 3];
            let [pp, pv, vv] = s.cov[i];
            let pv_dt = pv + dt * vv;
            s.cov[i] = [pp + dt * (pv + pv_dt) + qpp, pv_dt + qpv, vv + qvv];
        }
    }

    #[inline(always)]
    fn update(&self, s: &mut AxisState, z: &Measurement) {
        Self::update_axis(s, 0, z.position.x, self.r[0]);
        Self::update_axis(s, 1, z.position.y, self.r[1]);
        if z.axes == ObservedAxes::All {
            Self::update_axis(s, 2, z.position.z, self.r[2]);
        }
    }

    fn gaussian(&self, s: &AxisState) -> Gaussian {
        Gaussian {
            mean: StateVector::from_column_slice(&s.mean),
            cov: axis_blocks_to_dense(&s.cov),
        }
    }
}

/// The filter chosen for a model: the axis form where it applies, the dense form otherwise.
#[derive(Clone, Copy, Debug)]
#[allow(clippy::large_enum_variant)] // built once per run, never per update
pub enum KalmanFilter {
    /// [`AxisKalman`].
    Axis(AxisKalman),
    /// [`DenseKalman`].
    Dense(DenseKalman),
}

impl KalmanFilter {
    /// Pick the fastest exact implementation for `model`.
    pub fn for_model(model: LinearModel) -> Self {
        match AxisKalman::new(model) {
            Some(f) => KalmanFilter::Axis(f),
            None => KalmanFilter::Dense(DenseKalman::new(model)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::filter::tracking::run_track;
    use crate::model::linear::{InputTreatment, MeasurementNoise, TrackInitiation};
    use crate::model::observation::Observation;
    use crate::sim::cv3d::{cv3d_model, cv3d_workload};

    fn assert_close(a: &Gaussian, b: &Gaussian, tol: f64) {
        for i in 0..6 {
            let scale = a.mean[i].abs().max(1.0);
            assert!((a.mean[i] - b.mean[i]).abs() <= tol * scale, "mean {i}");
            for j in 0..6 {
                let scale = a.cov[(i, j)].abs().max(a.cov[(i, i)].abs().max(1e-300));
                assert!(
                    (a.cov[(i, j)] - b.cov[(i, j)]).abs() <= tol * scale,
                    "cov {i},{j}: {} vs {}",
                    a.cov[(i, j)],
                    b.cov[(i, j)]
                );
            }
        }
    }

    /// The axis-separated filter equals the dense textbook filter to 1e-9 relative at every
    /// row of the CV-3D benchmark workload (20% missing).
    #[test]
    fn axis_filter_equals_dense_textbook_filter() {
        let w = cv3d_workload(50, 100, 0.2, 5);
        let model = cv3d_model();
        let axis = AxisKalman::new(model).unwrap();
        let dense = DenseKalman::new(model);
        for t in 0..w.tracks {
            let rows = w.track(t);
            let mut a = vec![];
            run_track(&axis, rows, |_, s| a.push(axis.gaussian(s)));
            let mut d = vec![];
            run_track(&dense, rows, |_, s| d.push(*s));
            assert_eq!(a.len(), d.len());
            for (x, y) in a.iter().zip(&d) {
                assert_close(x, y, 1e-9);
            }
        }
    }

    /// Same on irregular dt, white-noise acceleration, unequal axis variances, horizontal-only
    /// rows and a folded input.
    #[test]
    fn axis_filter_equals_dense_on_irregular_general_models() {
        let model = LinearModel {
            process: ProcessNoise::WhiteAcceleration {
                spectral_density: 0.7,
            },
            measurement: MeasurementNoise::Diagonal([4.0, 9.0, 25.0]),
            input: InputTreatment::Folded { variance: 3.0 },
            initiation: TrackInitiation {
                velocity_variance: 400.0,
                prior: None,
            },
        };
        let mut t = 0.0;
        let rows: Vec<Observation> = (0..200)
            .map(|k| {
                t += 0.2 + (k % 7) as f64 * 0.9;
                let (x, y, z) = (k as f64 * 3.0, (k as f64).sin() * 50.0, 100.0 - k as f64);
                let measurement = match k % 5 {
                    0 => None,
                    1 => Some(Measurement::horizontal(x, y)),
                    _ => Some(Measurement::full(x, y, z)),
                };
                Observation { t, measurement }
            })
            .collect();
        let axis = AxisKalman::new(model).unwrap();
        let dense = DenseKalman::new(model);
        let mut a = vec![];
        run_track(&axis, &rows, |_, s| a.push(axis.gaussian(s)));
        let mut d = vec![];
        run_track(&dense, &rows, |_, s| d.push(*s));
        for (x, y) in a.iter().zip(&d) {
            assert_close(x, y, 1e-9);
        }
    }

    #[test]
    fn coupled_models_fall_back_to_dense() {
        let mut q = StateCovariance::identity();
        q[(0, 1)] = 0.1;
        q[(1, 0)] = 0.1;
        let model = LinearModel {
            process: ProcessNoise::Dense(q),
            ..LinearModel::paper(1.0)
        };
        assert!(matches!(
            KalmanFilter::for_model(model),
            KalmanFilter::Dense(_)
        ));
        assert!(matches!(
            KalmanFilter::for_model(LinearModel::paper(1.0)),
            KalmanFilter::Axis(_)
        ));
    }

    #[test]
    fn axis_state_is_small() {
        assert!(std::mem::size_of::<AxisState>() <= 400);
        assert!(std::mem::size_of::<Gaussian>() <= 400);
    }
}
