//! Segment-wise online profiling, the first part of the paper's Step 4 (sec. IV, eq. 9).
//!
//! Observations arrive one at a time, tracks interleaved in any order, each track in time
//! order. Each track runs its own Step 1 filter; its estimates are collected into segments of
//! a set duration T. When a segment ends, Step 2 runs on **that segment alone** (acceleration
//! extraction and the EM fit of each channel), giving `θ̂_i^(s)`, and the running profile is
//! updated by eq. (9):
//!
//! ```text
//! Θ̂_i^(s) = ((s − 1) Θ̂_i^(s−1) + θ̂_i^(s)) / s
//! ```
//!
//! per channel, where `s` counts that channel's fitted segments (a segment too short to fit a
//! channel leaves it unchanged). History is never reprocessed: a track keeps its filter state,
//! the current segment's estimates and the running sums. Consecutive segments share their
//! boundary estimate, so no velocity change is lost between them.

use crate::acceleration::{extract, EstimationNoise};
use crate::classify::object_evidence;
use crate::filter::{Filter, Gaussian};
use crate::mobility::{ChannelProfile, MotionProfile};
use crate::observation::Observation;
use crate::profile_fit::{ChannelFit, FitOptions};
use std::collections::HashMap;

/// Settings of the online profiler.
#[derive(Clone, Copy, Debug)]
pub struct OnlineSettings {
    /// Segment duration T (s).
    pub segment_duration: f64,
    /// Estimation noise of the accelerations.
    pub noise: EstimationNoise,
    /// EM settings.
    pub fit: FitOptions,
}

/// What the profiler reports when a track's segment closes.
#[derive(Clone, Debug)]
pub struct ProfileUpdate<K> {
    /// The track.
    pub track: K,
    /// Index of the segment that closed (1-based).
    pub segment: usize,
    /// The segment's own fits `θ̂^(s)` per channel (speed, heading, vertical).
    pub segment_fits: [Option<ChannelFit>; 3],
    /// The running profile `Θ̂^(s)` after eq. (9), once every channel has had a fit.
    pub profile: Option<MotionProfile>,
}

#[derive(Clone, Debug)]
struct TrackState<S> {
    filter: Option<S>,
    last_t: f64,
    segment_start: f64,
    /// Row times and estimates of the current segment.
    times: Vec<f64>,
    states: Vec<(usize, Gaussian)>,
    segments: usize,
    /// Per channel: sum of fitted (λ, μ, σ²) and the number of fitted segments.
    sums: [([f64; 3], usize); 3],
}

/// The online profiler over any [`Filter`].
pub struct OnlineProfiler<K, F: Filter> {
    filter: F,
    settings: OnlineSettings,
    tracks: HashMap<K, TrackState<F::State>>,
}

impl<K: std::hash::Hash + Eq + Clone, F: Filter> OnlineProfiler<K, F> {
    /// A profiler running `filter` per track.
    pub fn new(filter: F, settings: OnlineSettings) -> Self {
        OnlineProfiler {
            filter,
            settings,
            tracks: HashMap::new(),
        }
    }

    /// Number of tracks seen.
    pub fn track_count(&self) -> usize {
        self.tracks.len()
    }

    /// The running profile of a track, once every channel has been fitted at least once.
    pub fn profile(&self, track: &K) -> Option<MotionProfile> {
        self.tracks.get(track).and_then(running_profile)
    }

    /// All running profiles that exist.
    pub fn profiles(&self) -> impl Iterator<Item = (&K, MotionProfile)> {
        self.tracks
            .iter()
            .filter_map(|(k, s)| running_profile(s).map(|p| (k, p)))
    }

    /// Feed one observation of `track`. Returns the update when it closed a segment.
    /// Time must increase within a track (rows out of order are the reader's to reject).
    pub fn push(&mut self, track: &K, row: &Observation) -> Option<ProfileUpdate<K>> {
        let entry = self
            .tracks
            .entry(track.clone())
            .or_insert_with(|| TrackState {
                filter: None,
                last_t: row.t,
                segment_start: row.t,
                times: Vec::new(),
                states: Vec::new(),
                segments: 0,
                sums: [([0.0; 3], 0); 3],
            });
        match (&mut entry.filter, &row.measurement) {
            (None, None) => return None,
            (None, Some(z)) => {
                entry.filter = Some(self.filter.initiate(z));
                entry.segment_start = row.t;
            }
            (Some(s), z) => {
                self.filter.predict(s, row.t - entry.last_t);
                if let Some(z) = z {
                    self.filter.update(s, z);
                }
            }
        }
        entry.last_t = row.t;
        let g = self
            .filter
            .gaussian(entry.filter.as_ref().expect("initiated"));
        entry.times.push(row.t);
        entry.states.push((entry.times.len() - 1, g));
        if row.t - entry.segment_start < self.settings.segment_duration {
            return None;
        }
        // Close the segment: Step 2 on it alone, then eq. (9).
        let series = extract(&entry.states, &entry.times);
        let evidence = object_evidence(series, &self.settings.noise, &self.settings.fit);
        entry.segments += 1;
        for (c, fit) in evidence.fits.iter().enumerate() {
            if let Some(f) = fit {
                let (sum, n) = &mut entry.sums[c];
                sum[0] += f.profile.rate;
                sum[1] += f.profile.mean;
                sum[2] += f.profile.variance;
                *n += 1;
            }
        }
        // The boundary estimate starts the next segment.
        let last = *entry.states.last().expect("non-empty");
        entry.times.clear();
        entry.states.clear();
        entry.times.push(row.t);
        entry.states.push((0, last.1));
        entry.segment_start = row.t;
        Some(ProfileUpdate {
            track: track.clone(),
            segment: entry.segments,
            segment_fits: evidence.fits,
            profile: running_profile(entry),
        })
    }
}

fn running_profile<S>(s: &TrackState<S>) -> Option<MotionProfile> {
    let channel = |c: usize| -> Option<ChannelProfile> {
        let (sum, n) = s.sums[c];
        (n > 0).then(|| ChannelProfile {
            rate: sum[0] / n as f64,
            mean: sum[1] / n as f64,
            variance: sum[2] / n as f64,
        })
    };
    Some(MotionProfile {
        speed: channel(0)?,
        heading: channel(1)?,
        vertical: channel(2)?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::acceleration::calibrate_noise;
    use crate::filter::AxisKalman;
    use crate::model::LinearModel;
    use crate::profile_fit::fit_channel;
    use crate::simulation::{simulate, Scenario};

    /// Interleaving tracks changes nothing, and each segment's fit is exactly the batch fit
    /// of that segment's rows: the online profiler reprocesses no history.
    #[test]
    fn online_segments_equal_batch_fits_whatever_the_interleaving() {
        let mut scenario = Scenario::paper();
        scenario.steps = 161;
        for c in &mut scenario.classes {
            c.objects = 2;
        }
        let tracks = simulate(&scenario, 3).unwrap();
        let model = LinearModel::paper(10.0);
        let noise = calibrate_noise(&scenario, &model, false, 10, 1);
        let settings = OnlineSettings {
            segment_duration: 80.0,
            noise,
            fit: FitOptions::default(),
        };
        let filter = AxisKalman::new(model).unwrap();
        // Track after track.
        let mut sequential = OnlineProfiler::new(filter, settings);
        let mut seq_updates = Vec::new();
        for t in &tracks {
            for r in &t.rows {
                seq_updates.extend(sequential.push(&t.id, r));
            }
        }
        // Round-robin interleaving.
        let mut interleaved = OnlineProfiler::new(filter, settings);
        let mut int_updates = Vec::new();
        for k in 0..scenario.steps {
            for t in tracks.iter().rev() {
                int_updates.extend(interleaved.push(&t.id, &t.rows[k]));
            }
        }
        assert_eq!(seq_updates.len(), 2 * tracks.len());
        for t in &tracks {
            let a = sequential.profile(&t.id).unwrap();
            let b = interleaved.profile(&t.id).unwrap();
            assert_eq!(a, b);
        }
        // Segment 1 of track 0 is the batch fit of rows 0..=80.
        let filt = crate::tracking::filter_track(&filter, &tracks[0].rows[..=80]);
        let times: Vec<f64> = tracks[0].rows.iter().map(|r| r.t).collect();
        let series = extract(&filt, &times);
        let heading_noise: Vec<f64> = (0..series.len())
            .map(|k| noise.heading(series.horizontal_speed[k], series.dt[k]))
            .collect();
        let batch = fit_channel(&series.heading, &heading_noise, &FitOptions::default()).unwrap();
        let online = seq_updates
            .iter()
            .find(|u| u.track == tracks[0].id && u.segment == 1)
            .unwrap();
        assert_eq!(online.segment_fits[1].unwrap().profile, batch.profile);
        // Eq. (9): after two segments the running λ is the mean of the two segment λs.
        let second = seq_updates
            .iter()
            .find(|u| u.track == tracks[0].id && u.segment == 2)
            .unwrap();
        let mean = 0.5
            * (online.segment_fits[1].unwrap().profile.rate
                + second.segment_fits[1].unwrap().profile.rate);
        assert!((second.profile.unwrap().heading.rate - mean).abs() < 1e-15);
    }
}
