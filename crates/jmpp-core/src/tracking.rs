//! Running a [`Filter`] along one track: initiate at the first measurement, then a time update
//! per row and a measurement update where the row has a measurement.

use crate::filter::{Filter, Gaussian};
use crate::observation::Observation;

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
