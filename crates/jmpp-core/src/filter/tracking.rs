//! Running a [`Filter`] along one track: start at the first measurement (or from the model's
//! prior, [`crate::model::linear::StatePrior`]), then a time update per row and a measurement
//! update where the row has a measurement.

use crate::numeric::chi_square::chi2_quantile;

use crate::filter::kalman::{DenseKalman, Filter, Gaussian, KalmanFilter};
use crate::filter::smoother::rts_smooth;
use crate::filter::unknown_input::{DelayedInputEstimator, InputEstimate};
use crate::model::linear::{InputTreatment, LinearModel};
use crate::model::observation::Observation;

/// One track's filter fed one row at a time: the push form of Step 1 that the batch run
/// ([`run_track`]), the online profiler and a streaming engine share, so they cannot disagree.
///
/// Without a prior, rows before the first measurement give no estimate and the first
/// measurement initiates the state ([`Filter::initiate`]). With the model's prior
/// ([`Filter::prior`]), the state starts from it at its time (the track's first row when the
/// prior has none); rows before that time give no estimate, and the first row at or after it
/// gets a time update to it when it is later and a measurement update when it is measured.
/// Every later row: a time update over the interval, then a measurement update when measured.
/// Time must not decrease (the readers reject rows that go back).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TrackFilter<S> {
    state: Option<S>,
    last_t: f64,
    /// The prior's time once the first row fixed it.
    start_t: Option<f64>,
}

impl<S> Default for TrackFilter<S> {
    fn default() -> Self {
        TrackFilter {
            state: None,
            last_t: f64::NEG_INFINITY,
            start_t: None,
        }
    }
}

impl<S: Copy> TrackFilter<S> {
    /// A track that has seen no row.
    pub fn new() -> Self {
        Self::default()
    }

    /// Whether the track has an estimate yet.
    pub fn is_started(&self) -> bool {
        self.state.is_some()
    }

    /// The latest estimate and the time of the row it is for.
    pub fn estimate(&self) -> Option<(f64, &S)> {
        self.state.as_ref().map(|s| (self.last_t, s))
    }

    /// Feed one row; the estimate after it, when there is one.
    #[inline]
    pub fn push<F: Filter<State = S>>(&mut self, filter: &F, row: &Observation) -> Option<&S> {
        match &mut self.state {
            Some(state) => {
                filter.predict(state, row.t - self.last_t);
                if let Some(z) = &row.measurement {
                    filter.update(state, z);
                }
            }
            None => match filter.prior() {
                None => {
                    let z = row.measurement.as_ref()?;
                    self.state = Some(filter.initiate(z));
                }
                Some(prior) => {
                    let t0 = *self.start_t.get_or_insert(prior.t.unwrap_or(row.t));
                    if row.t < t0 {
                        return None;
                    }
                    let mut state = filter.start(&prior);
                    if row.t > t0 {
                        filter.predict(&mut state, row.t - t0);
                    }
                    if let Some(z) = &row.measurement {
                        filter.update(&mut state, z);
                    }
                    self.state = Some(state);
                }
            },
        }
        self.last_t = row.t;
        self.state.as_ref()
    }
}

/// The start of a track: the index of its first estimated row and the state after that row
/// ([`TrackFilter`]'s rules). `None`: no such row.
#[inline]
pub fn begin_track<F: Filter>(filter: &F, rows: &[Observation]) -> Option<(usize, F::State)> {
    let mut track = TrackFilter::new();
    rows.iter()
        .enumerate()
        .find_map(|(i, row)| track.push(filter, row).map(|s| (i, *s)))
}

/// Run `filter` along `rows` (in time order) and call `sink(row_index, state)` after each row
/// from the first estimated one on ([`TrackFilter`]). Rows before it have no estimate and are
/// not passed to `sink`; their number is returned so callers can report them.
///
/// No allocation happens here: the per-row work is one `predict` and at most one `update`.
#[inline]
pub fn run_track<F: Filter>(
    filter: &F,
    rows: &[Observation],
    mut sink: impl FnMut(usize, &F::State),
) -> usize {
    let mut track = TrackFilter::new();
    let mut first = None;
    for (i, row) in rows.iter().enumerate() {
        if let Some(state) = track.push(filter, row) {
            first.get_or_insert(i);
            sink(i, state);
        }
    }
    first.unwrap_or(rows.len())
}

/// The filtered estimates of a track as Gaussians, with the index of the row each belongs to.
pub fn filter_track<F: Filter>(filter: &F, rows: &[Observation]) -> Vec<(usize, Gaussian)> {
    let mut out = Vec::with_capacity(rows.len());
    run_track(filter, rows, |i, s| out.push((i, filter.gaussian(s))));
    out
}

/// `ln p(z₂, …, z_T | z₁)`: the log-likelihood of a track's measurements under `filter`, the
/// sum of `ln N(νₖ; 0, Sₖ)` over the innovations `νₖ = zₖ − H x̂ₖ⁻` with `Sₖ = H Pₖ⁻ Hᵀ + R`
/// (the prediction-error decomposition; Harvey 1989, sec. 3.4). Horizontal-only rows count
/// their two axes. The first measurement initiates the track and is not scored. `r` is the
/// measurement covariance. Allocation-free.
pub fn track_log_likelihood<F: Filter>(
    filter: &F,
    rows: &[Observation],
    r: &nalgebra::Matrix3<f64>,
) -> f64 {
    let Some((first, mut state)) = begin_track(filter, rows) else {
        return 0.0;
    };
    let ln_2pi = (2.0 * std::f64::consts::PI).ln();
    let mut t_prev = rows[first].t;
    let mut total = 0.0;
    for row in &rows[first + 1..] {
        filter.predict(&mut state, row.t - t_prev);
        t_prev = row.t;
        let Some(z) = &row.measurement else {
            continue;
        };
        let g = filter.gaussian(&state);
        let nu = z.position - g.mean.fixed_rows::<3>(0);
        let s = g.cov.fixed_view::<3, 3>(0, 0) + r;
        let term = if z.observed_axis_count() == 3 {
            s.cholesky().map(|c| {
                let ln_det = 2.0 * c.l().diagonal().iter().map(|x| x.ln()).sum::<f64>();
                -0.5 * (nu.dot(&c.solve(&nu)) + ln_det + 3.0 * ln_2pi)
            })
        } else {
            let nu2 = nu.fixed_rows::<2>(0).into_owned();
            s.fixed_view::<2, 2>(0, 0).into_owned().cholesky().map(|c| {
                let ln_det = 2.0 * c.l().diagonal().iter().map(|x| x.ln()).sum::<f64>();
                -0.5 * (nu2.dot(&c.solve(&nu2)) + ln_det + 2.0 * ln_2pi)
            })
        };
        total += term.unwrap_or(f64::NEG_INFINITY);
        filter.update(&mut state, z);
    }
    total
}

/// The maximum-likelihood level of the folded input: the `q` of
/// [`InputTreatment::Folded`] (velocity random-walk variance per second) that maximises
/// [`track_log_likelihood`] under `model`, searched on a grid of four points per decade over
/// `[q_min, q_max]` and refined by a parabola through the best grid point and its neighbours
/// in `ln q`. The notes found this per-object level is itself a class feature (every class-1
/// object of Table 1 picks q = 1). Returns `(q̂, ln L(q̂))` from the dense filter, so rows may
/// have any spacing; `None` when the track has fewer than two measurements or no level gives
/// a finite likelihood. A q̂ at either end of the range means the optimum lies beyond it
/// (for instance a measurement noise set far above the data's makes q̂ hit `q_min`).
pub fn input_variance_ml(
    model: &LinearModel,
    rows: &[Observation],
    q_min: f64,
    q_max: f64,
) -> Option<(f64, f64)> {
    if rows.iter().filter(|r| r.measurement.is_some()).count() < 2 {
        return None;
    }
    let r = model.measurement.matrix();
    let ll = |ln_q: f64| {
        let m = LinearModel {
            input: InputTreatment::Folded {
                variance: ln_q.exp(),
            },
            ..*model
        };
        track_log_likelihood(&DenseKalman::new(m), rows, &r)
    };
    let (lo, hi) = (q_min.ln(), q_max.ln());
    let step = std::f64::consts::LN_10 / 4.0;
    let n = ((hi - lo) / step).ceil() as usize + 1;
    let grid: Vec<(f64, f64)> = (0..n)
        .map(|i| {
            let x = (lo + i as f64 * step).min(hi);
            (x, ll(x))
        })
        .collect();
    let best = (0..n)
        .filter(|&i| grid[i].1.is_finite())
        .max_by(|&a, &b| grid[a].1.total_cmp(&grid[b].1))?;
    if best == 0 || best == n - 1 || !grid[best - 1].1.is_finite() || !grid[best + 1].1.is_finite()
    {
        return Some((grid[best].0.exp(), grid[best].1));
    }
    let ((x0, y0), (x1, y1), (x2, y2)) = (grid[best - 1], grid[best], grid[best + 1]);
    let denom = (x0 - x1) * (x0 - x2) * (x1 - x2);
    let a = (x2 * (y1 - y0) + x1 * (y0 - y2) + x0 * (y2 - y1)) / denom;
    let b = (x2 * x2 * (y0 - y1) + x1 * x1 * (y2 - y0) + x0 * x0 * (y1 - y2)) / denom;
    if a >= 0.0 || !a.is_finite() {
        return Some((x1.exp(), y1));
    }
    let x = (-b / (2.0 * a)).clamp(x0, x2);
    let y = ll(x);
    Some(if y >= y1 {
        (x.exp(), y)
    } else {
        (x1.exp(), y1)
    })
}

/// The innovation gate of [`filter_track_gated`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Gate {
    /// Reject a measurement whose normalised innovation squared `νᵀ S⁻¹ ν` exceeds the
    /// chi-square quantile with this tail probability (e.g. 0.001), for its number of axes.
    pub tail: f64,
    /// After this many consecutive rejections the filter restarts at the next measurement
    /// (the track has left the model, not the measurements).
    pub restart_after: usize,
}

impl Default for Gate {
    fn default() -> Self {
        Gate {
            tail: 0.001,
            restart_after: 3,
        }
    }
}

/// What the gate did on one track.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct GateReport {
    /// Measurements rejected as outliers (filtered as missing).
    pub rejected: usize,
    /// Restarts after [`Gate::restart_after`] consecutive rejections.
    pub restarts: usize,
}

impl GateReport {
    /// Add another track's counts.
    pub fn add(&mut self, o: &GateReport) {
        self.rejected += o.rejected;
        self.restarts += o.restarts;
    }
}

/// [`filter_track`] with an innovation gate (Bar-Shalom, Li & Kirubarajan 2001, sec. 5.4):
/// a measurement whose normalised innovation squared under the predicted covariance
/// `S = H P Hᵀ + R` (`r`: the measurement noise) exceeds the gate is filtered as missing and
/// counted. After [`Gate::restart_after`] rejections in a row, the next measurement that fails
/// the gate restarts the track instead (counted as a restart, not a rejection).
pub fn filter_track_gated<F: Filter>(
    filter: &F,
    rows: &[Observation],
    r: &nalgebra::Matrix3<f64>,
    gate: &Gate,
) -> (Vec<(usize, Gaussian)>, GateReport) {
    let mut out = Vec::with_capacity(rows.len());
    let mut report = GateReport::default();
    let Some((first, mut state)) = begin_track(filter, rows) else {
        return (out, report);
    };
    let limits = [chi2_quantile(2, gate.tail), chi2_quantile(3, gate.tail)];
    let mut t_prev = rows[first].t;
    let mut misses = 0;
    out.push((first, filter.gaussian(&state)));
    for (i, row) in rows.iter().enumerate().skip(first + 1) {
        filter.predict(&mut state, row.t - t_prev);
        t_prev = row.t;
        if let Some(z) = &row.measurement {
            let g = filter.gaussian(&state);
            let m = z.observed_axis_count();
            let nu = z.position - g.mean.fixed_rows::<3>(0);
            let s = g.cov.fixed_view::<3, 3>(0, 0) + r;
            let nis = if m == 3 {
                s.cholesky().map(|c| nu.dot(&c.solve(&nu)))
            } else {
                let nu2 = nu.fixed_rows::<2>(0).into_owned();
                s.fixed_view::<2, 2>(0, 0)
                    .into_owned()
                    .cholesky()
                    .map(|c| nu2.dot(&c.solve(&nu2)))
            };
            let limit = limits[if m == 3 { 1 } else { 0 }];
            if nis.is_some_and(|v| v <= limit) {
                filter.update(&mut state, z);
                misses = 0;
            } else if misses == gate.restart_after {
                report.restarts += 1;
                state = filter.initiate(z);
                misses = 0;
            } else {
                // Rejected: the estimate is the prediction already in hand.
                report.rejected += 1;
                misses += 1;
                out.push((i, g));
                continue;
            }
        }
        out.push((i, filter.gaussian(&state)));
    }
    (out, report)
}

/// k-step predictions `x̂(k+h | k)` for `h = 1..=horizon`, each a further time update of
/// `step` seconds with no measurement, written into `out` (cleared first).
pub fn predict_ahead<F: Filter>(
    filter: &F,
    state: &F::State,
    step: f64,
    horizon: usize,
    out: &mut Vec<Gaussian>,
) {
    out.clear();
    let mut s = *state;
    for _ in 0..horizon {
        filter.predict(&mut s, step);
        out.push(filter.gaussian(&s));
    }
}

/// The estimates of one track by whichever Step 1 estimator the model asks for.
#[derive(Clone, Debug, Default)]
pub struct TrackEstimates {
    /// `(row index, estimate)` from the first measured row on.
    pub states: Vec<(usize, Gaussian)>,
    /// Input estimates `â(k)` (same rows), when the input is estimated.
    pub inputs: Option<Vec<InputEstimate>>,
    /// Rows before the first measurement, which have no estimate.
    pub rows_before_first_measurement: usize,
}

/// Errors in choosing a Step 1 estimator.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum EstimationError {
    /// Smoothing was asked of the input estimator.
    #[error("smoothing applies to the folded-input Kalman filter, not to the estimated input")]
    SmoothingNeedsFoldedInput,
    /// The innovation gate was asked of the input estimator.
    #[error(
        "the innovation gate applies to the folded-input Kalman filter, not to the estimated input"
    )]
    GateNeedsFoldedInput,
    /// A state prior was set for the input estimator, which starts at the first measurement.
    #[error("a state prior applies to the folded-input Kalman filter, not to the estimated input")]
    PriorNeedsFoldedInput,
}

/// Index of the first estimated row (`rows.len()` when there is none).
fn first_estimated(states: &[(usize, Gaussian)], rows: &[Observation]) -> usize {
    states.first().map_or(rows.len(), |s| s.0)
}

/// Step 1 on one track: the folded-input Kalman filter (axis or dense form, whichever is exact
/// for the model), optionally followed by the RTS smoother, or the delayed input estimator.
pub fn estimate_track(
    model: &LinearModel,
    rows: &[Observation],
    smooth: bool,
) -> Result<TrackEstimates, EstimationError> {
    match model.input {
        InputTreatment::Folded { .. } => {
            let mut states = match KalmanFilter::for_model(*model) {
                KalmanFilter::Axis(f) => filter_track(&f, rows),
                KalmanFilter::Dense(f) => filter_track(&f, rows),
            };
            if smooth && !states.is_empty() {
                let times: Vec<f64> = states.iter().map(|(i, _)| rows[*i].t).collect();
                let filtered: Vec<Gaussian> = states.iter().map(|(_, g)| *g).collect();
                for (s, g) in states.iter_mut().zip(rts_smooth(model, &times, &filtered)) {
                    s.1 = g;
                }
            }
            Ok(TrackEstimates {
                rows_before_first_measurement: first_estimated(&states, rows),
                states,
                inputs: None,
            })
        }
        InputTreatment::Estimated { fallback_variance } => {
            if smooth {
                return Err(EstimationError::SmoothingNeedsFoldedInput);
            }
            if model.initiation.prior.is_some() {
                return Err(EstimationError::PriorNeedsFoldedInput);
            }
            let out = DelayedInputEstimator::new(*model, fallback_variance).run(rows);
            let (states, inputs): (Vec<_>, Vec<_>) =
                out.into_iter().map(|(i, g, a)| ((i, g), a)).unzip();
            Ok(TrackEstimates {
                rows_before_first_measurement: rows
                    .iter()
                    .position(|r| r.measurement.is_some())
                    .unwrap_or(rows.len()),
                states,
                inputs: Some(inputs),
            })
        }
    }
}

/// Step 1 on one track with the innovation gate of [`filter_track_gated`]: the folded-input
/// Kalman filter (axis or dense form), measurement noise from the model.
pub fn estimate_track_gated(
    model: &LinearModel,
    rows: &[Observation],
    gate: &Gate,
) -> Result<(TrackEstimates, GateReport), EstimationError> {
    if !matches!(model.input, InputTreatment::Folded { .. }) {
        return Err(EstimationError::GateNeedsFoldedInput);
    }
    let r = model.measurement.matrix();
    let (states, report) = match KalmanFilter::for_model(*model) {
        KalmanFilter::Axis(f) => filter_track_gated(&f, rows, &r, gate),
        KalmanFilter::Dense(f) => filter_track_gated(&f, rows, &r, gate),
    };
    Ok((
        TrackEstimates {
            rows_before_first_measurement: first_estimated(&states, rows),
            states,
            inputs: None,
        },
        report,
    ))
}

/// The filter used to predict ahead from any estimate of `model`: the dense filter with the
/// folded input variance (for an estimated input, its fallback variance).
pub fn predictor_for(model: &LinearModel) -> DenseKalman {
    let mut m = *model;
    if let InputTreatment::Estimated { fallback_variance } = model.input {
        m.input = InputTreatment::Folded {
            variance: fallback_variance,
        };
    }
    DenseKalman::new(m)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::filter::kalman::DenseKalman;
    use crate::model::linear::{MeasurementNoise, ProcessNoise};
    use crate::model::observation::Measurement;

    fn model() -> LinearModel {
        LinearModel {
            process: ProcessNoise::WhiteAcceleration {
                spectral_density: 0.1,
            },
            measurement: MeasurementNoise::Isotropic(1.0),
            ..LinearModel::paper(0.0)
        }
    }

    /// A straight track at 10 m/s with one altitude spike of 30 km: the spike is rejected, no
    /// restart; a track that jumps 50 km and stays there restarts after the set number of
    /// rejections and follows the new position.
    #[test]
    fn gate_rejects_spikes_and_restarts_after_jumps() {
        let f = DenseKalman::new(model());
        let r = model().measurement.matrix();
        let mut rows: Vec<Observation> = (0..60)
            .map(|k| Observation {
                t: k as f64,
                measurement: Some(Measurement::full(10.0 * k as f64, 0.0, 100.0)),
            })
            .collect();
        rows[30].measurement = Some(Measurement::full(300.0, 0.0, 30_100.0));
        let (est, rep) = filter_track_gated(&f, &rows, &r, &Gate::default());
        assert_eq!(
            rep,
            GateReport {
                rejected: 1,
                restarts: 0
            }
        );
        assert!((est[31].1.mean[2] - 100.0).abs() < 5.0);
        for row in rows.iter_mut().skip(40) {
            if let Some(z) = &mut row.measurement {
                z.position.x += 50_000.0;
            }
        }
        let (est, rep) = filter_track_gated(&f, &rows, &r, &Gate::default());
        assert_eq!(rep.restarts, 1);
        assert_eq!(rep.rejected, 1 + 3);
        assert!((est[59].1.mean[0] - (50_000.0 + 590.0)).abs() < 10.0);
    }

    /// The prediction-error decomposition equals the joint Gaussian density of `(z₂, z₃)` given
    /// the state the first measurement initiates, written out by hand.
    #[test]
    fn track_log_likelihood_is_the_joint_density() {
        use crate::model::linear::{measurement_matrix, transition};
        use nalgebra::{DMatrix, DVector};
        let m = model();
        let f = DenseKalman::new(m);
        let r = m.measurement.matrix();
        let zs = [
            Measurement::full(0.0, 0.0, 0.0),
            Measurement::full(9.0, 1.0, -0.5),
            Measurement::full(21.0, 1.5, 0.5),
        ];
        let rows: Vec<Observation> = zs
            .iter()
            .enumerate()
            .map(|(k, z)| Observation {
                t: k as f64,
                measurement: Some(*z),
            })
            .collect();
        let ll = track_log_likelihood(&f, &rows, &r);
        let x1 = f.initiate(&zs[0]);
        let (a, h) = (transition(1.0), measurement_matrix());
        let q = m.process.matrix(1.0, m.input.folded_variance());
        let a2 = a * a;
        let v22 = h * (a * x1.cov * a.transpose() + q) * h.transpose() + r;
        let v33 =
            h * (a2 * x1.cov * a2.transpose() + a * q * a.transpose() + q) * h.transpose() + r;
        let v32 = h * (a2 * x1.cov * a.transpose() + a * q) * h.transpose();
        let mut cov = DMatrix::zeros(6, 6);
        cov.view_mut((0, 0), (3, 3)).copy_from(&v22);
        cov.view_mut((3, 3), (3, 3)).copy_from(&v33);
        cov.view_mut((3, 0), (3, 3)).copy_from(&v32);
        cov.view_mut((0, 3), (3, 3)).copy_from(&v32.transpose());
        let mean2 = h * a * x1.mean;
        let mean3 = h * a2 * x1.mean;
        let e = DVector::from_iterator(
            6,
            (zs[1].position - mean2)
                .iter()
                .chain((zs[2].position - mean3).iter())
                .copied(),
        );
        let ch = cov.cholesky().unwrap();
        let ln_det = 2.0 * ch.l().diagonal().iter().map(|x| x.ln()).sum::<f64>();
        let direct =
            -0.5 * (e.dot(&ch.solve(&e)) + ln_det + 6.0 * (2.0 * std::f64::consts::PI).ln());
        assert!(
            (ll - direct).abs() < 1e-9 * direct.abs(),
            "{ll} vs {direct}"
        );
        // A missing middle row: only z₃ is scored, against its two-step prediction.
        let mut gap = rows.clone();
        gap[1].measurement = None;
        let e3 = zs[2].position - mean3;
        let v = v33.cholesky().unwrap();
        let ln_det3 = 2.0 * v.l().diagonal().iter().map(|x| x.ln()).sum::<f64>();
        let direct3 =
            -0.5 * (e3.dot(&v.solve(&e3)) + ln_det3 + 3.0 * (2.0 * std::f64::consts::PI).ln());
        let ll3 = track_log_likelihood(&f, &gap, &r);
        assert!((ll3 - direct3).abs() < 1e-9 * direct3.abs());
    }

    /// A track simulated with a white-noise velocity of variance 4 per step (dt = 1) and no
    /// pulses: the ML folded level is near 4. Its sampling error over 400 steps in 3 axes is
    /// about √(2/1200) ≈ 4% in q; we allow three of it.
    #[test]
    fn input_variance_ml_recovers_the_simulated_level() {
        use crate::sim::simulation::{simulate, Scenario};
        let mut s = Scenario::paper();
        s.steps = 400;
        s.process_noise_position = 0.0;
        s.process_noise_velocity = 4.0;
        s.measurement_noise = 1.0;
        for (c, class) in s.classes.iter_mut().enumerate() {
            class.objects = usize::from(c == 0);
            class.prior.speed.beta = [1e-3, 1e3];
            class.prior.heading.beta = [1e-3, 1e3];
            class.prior.vertical.beta = [1e-3, 1e3];
        }
        let t = &simulate(&s, 4).unwrap()[0];
        let m = LinearModel {
            process: crate::model::linear::ProcessNoise::PerStep {
                position: 0.0,
                velocity: 0.0,
            },
            ..LinearModel::paper(1.0)
        };
        let (q, _) = input_variance_ml(&m, &t.rows, 1e-3, 1e4).unwrap();
        assert!(
            (q / 4.0 - 1.0).abs() < 3.0 * (2.0f64 / 1200.0).sqrt(),
            "q = {q}"
        );
    }

    /// A track started from a prior (FilterPy's way: `x`, `P` set at the first row's time,
    /// then update, predict, update, ...): the first estimate is the prior updated with the
    /// first measurement, by the textbook formulas written out here, and the axis and dense
    /// filters agree along the whole track.
    #[test]
    fn a_prior_starts_the_track_before_its_first_measurement() {
        use crate::model::linear::{StatePrior, TrackInitiation};
        use crate::model::observation::Measurement;
        let prior = StatePrior {
            t: None,
            mean: [0.0; 6],
            variances: [1.0, 1.0, 1.0, 100.0, 100.0, 100.0],
        };
        let model = LinearModel {
            initiation: TrackInitiation {
                prior: Some(prior),
                ..TrackInitiation::default()
            },
            ..LinearModel::paper(0.0)
        };
        let rows: Vec<Observation> = (0..30)
            .map(|k| Observation {
                t: k as f64,
                measurement: (k % 4 != 1)
                    .then(|| Measurement::full(3.0 + 2.0 * k as f64, -1.0 + 0.5 * k as f64, 7.0)),
            })
            .collect();
        let KalmanFilter::Axis(axis) = KalmanFilter::for_model(model) else {
            panic!("axis form")
        };
        let dense = DenseKalman::new(model);
        let a = filter_track(&axis, &rows);
        let d = filter_track(&dense, &rows);
        assert_eq!(a.len(), rows.len());
        // First row: x = P Hᵀ (H P Hᵀ + R)⁻¹ z with P = diag(1, .., 100, ..), R = I, mean 0.
        assert!((a[0].1.mean[0] - 3.0 * 0.5).abs() < 1e-12);
        assert!((a[0].1.cov[(0, 0)] - 0.5).abs() < 1e-12);
        assert_eq!(a[0].1.mean[3], 0.0);
        for ((ia, ga), (id, gd)) in a.iter().zip(&d) {
            assert_eq!(ia, id);
            assert!((ga.mean - gd.mean).amax() < 1e-9, "{ia}");
            assert!((ga.cov - gd.cov).amax() < 1e-9, "{ia}");
        }
        // The estimated-input path refuses a prior rather than ignoring it.
        let estimated = LinearModel {
            input: InputTreatment::Estimated {
                fallback_variance: 1.0,
            },
            ..model
        };
        assert_eq!(
            estimate_track(&estimated, &rows, false).err(),
            Some(EstimationError::PriorNeedsFoldedInput)
        );
    }
}
