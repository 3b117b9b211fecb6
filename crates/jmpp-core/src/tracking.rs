//! Running a [`Filter`] along one track: initiate at the first measurement, then a time update
//! per row and a measurement update where the row has a measurement.

use crate::filter::{DenseKalman, Filter, Gaussian, KalmanFilter};
use crate::model::{InputTreatment, LinearModel};
use crate::observation::Observation;
use crate::smoother::rts_smooth;
use crate::unknown_input::{DelayedInputEstimator, InputEstimate};

/// Run `filter` along `rows` (in time order) and call `sink(row_index, state)` after each row
/// from the first measured one on. Rows before the first measurement have no estimate and are
/// not passed to `sink`; the number of such rows is returned so callers can report them.
///
/// No allocation happens here: the per-row work is one `predict` and at most one `update`.
#[inline]
pub fn run_track<F: Filter>(
    filter: &F,
    rows: &[Observation],
    mut sink: impl FnMut(usize, &F::State),
) -> usize {
    let Some(first) = rows.iter().position(|r| r.measurement.is_some()) else {
        return rows.len();
    };
    let mut state = filter.initiate(rows[first].measurement.as_ref().expect("measured row"));
    let mut t_prev = rows[first].t;
    sink(first, &state);
    for (i, row) in rows.iter().enumerate().skip(first + 1) {
        filter.predict(&mut state, row.t - t_prev);
        if let Some(z) = &row.measurement {
            filter.update(&mut state, z);
        }
        t_prev = row.t;
        sink(i, &state);
    }
    first
}

/// The filtered estimates of a track as Gaussians, with the index of the row each belongs to.
pub fn filter_track<F: Filter>(filter: &F, rows: &[Observation]) -> Vec<(usize, Gaussian)> {
    let mut out = Vec::with_capacity(rows.len());
    run_track(filter, rows, |i, s| out.push((i, filter.gaussian(s))));
    out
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
}

/// Step 1 on one track: the folded-input Kalman filter (axis or dense form, whichever is exact
/// for the model), optionally followed by the RTS smoother, or the delayed input estimator.
pub fn estimate_track(
    model: &LinearModel,
    rows: &[Observation],
    smooth: bool,
) -> Result<TrackEstimates, EstimationError> {
    let first = rows
        .iter()
        .position(|r| r.measurement.is_some())
        .unwrap_or(rows.len());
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
                states,
                inputs: None,
                rows_before_first_measurement: first,
            })
        }
        InputTreatment::Estimated { fallback_variance } => {
            if smooth {
                return Err(EstimationError::SmoothingNeedsFoldedInput);
            }
            let out = DelayedInputEstimator::new(*model, fallback_variance).run(rows);
            let (states, inputs) = out.into_iter().map(|(i, g, a)| ((i, g), a)).unzip();
            Ok(TrackEstimates {
                states,
                inputs: Some(inputs),
                rows_before_first_measurement: first,
            })
        }
    }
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
