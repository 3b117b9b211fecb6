//! The constant-velocity benchmark workload (CV-3D) used to compare jmpp with other Kalman
//! filter libraries: dt = 1 s, `Q = I₆`, `R = I₃`, a fraction of observations missing at
//! random, random initial velocity. No input pulses: this measures the filter alone.

use crate::filter::kalman::Filter;
use crate::filter::tracking::run_track;
use crate::model::linear::{transition, InputTreatment, LinearModel, StateVector, TrackInitiation};
use crate::model::observation::{Measurement, Observation};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use rayon::prelude::*;

/// Observations of `tracks` tracks of `steps` rows each, stored track after track.
#[derive(Clone, Debug)]
pub struct Workload {
    /// Number of tracks.
    pub tracks: usize,
    /// Rows per track.
    pub steps: usize,
    /// All rows, track-major (`rows[track * steps + k]`).
    pub rows: Vec<Observation>,
}

impl Workload {
    /// The rows of one track.
    pub fn track(&self, i: usize) -> &[Observation] {
        &self.rows[i * self.steps..(i + 1) * self.steps]
    }
}

/// The model the workload is filtered with: `Q = I₆`, `R = I₃`, no folded input.
pub fn cv3d_model() -> LinearModel {
    LinearModel {
        input: InputTreatment::Folded { variance: 0.0 },
        initiation: TrackInitiation::default(),
        ..LinearModel::paper(0.0)
    }
}

/// Generate the CV-3D workload: each track starts at the origin ± 100 m with a velocity of
/// N(0, 10²) per axis, evolves by `x ← A x + w`, `w ~ N(0, I₆)`, and is observed with
/// `R = I₃`; each row is missing with probability `missing`.
pub fn cv3d_workload(tracks: usize, steps: usize, missing: f64, seed: u64) -> Workload {
    let a = transition(1.0);
    let rows = (0..tracks)
        .into_par_iter()
        .flat_map_iter(|i| {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            rng.set_stream(i as u64);
            let mut n = move || -> f64 { rng.sample(StandardNormal) };
            let mut x = StateVector::from_fn(|j, _| if j < 3 { 100.0 * n() } else { 10.0 * n() });
            let mut rows = Vec::with_capacity(steps);
            let mut rng_miss = ChaCha8Rng::seed_from_u64(seed ^ 0x9e37_79b9_7f4a_7c15);
            rng_miss.set_stream(i as u64);
            for k in 0..steps {
                let m = Measurement::full(x[0] + n(), x[1] + n(), x[2] + n());
                let present = k == 0 || rng_miss.gen::<f64>() >= missing;
                rows.push(Observation {
                    t: k as f64,
                    measurement: present.then_some(m),
                });
                x = a * x + StateVector::from_fn(|_, _| n());
            }
            rows
        })
        .collect();
    Workload {
        tracks,
        steps,
        rows,
    }
}

/// Filter every track of `workload` and return the final state of each, in parallel over
/// tracks on the current rayon pool.
pub fn filter_final_states<F: Filter>(filter: &F, workload: &Workload) -> Vec<Option<F::State>> {
    workload
        .rows
        .par_chunks(workload.steps)
        .map(|rows| {
            let mut last = None;
            run_track(filter, rows, |_, s| last = Some(*s));
            last
        })
        .collect()
}
