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
//! boundary estimate, so no velocity change is lost between them. A track's first
//! [`START_UP_STATES`] filter states are left out (the batch profiler's rule: the velocity is
//! the filter's prior until it has seen a few fixes).
//!
//! **Grid likelihoods** ([`OnlineSettings::grid_laws`]). Beside the point profile, a track can
//! keep, per channel, the running sum of its segments' log-likelihoods of `(logit λ, ln σ²)` on
//! the grid of [`crate::profile::posterior`]. The samples of different segments are independent
//! given the profile, so the sum is exactly the likelihood of the whole history, again updated
//! from the newest segment alone: the online form of what a class prior is fitted to by
//! marginal likelihood ([`crate::discover::class_mixture::fit_class_prior_marginal`]).

use crate::classify::scorer::object_evidence;
use crate::filter::kalman::{Filter, Gaussian};
use crate::filter::tracking::TrackFilter;
use crate::model::mobility::{ChannelProfile, MotionProfile};
use crate::model::observation::Observation;
use crate::profile::acceleration::START_UP_STATES;
use crate::profile::acceleration::{extract, EstimationNoise};
use crate::profile::fit::{ChannelFit, FitOptions};
use crate::profile::posterior::{accumulate_grids, GridLikelihood, SampleDensity};
use crate::profile::pulse_mean::{accumulate_mean_grids, MeanGridLikelihood};
use std::collections::HashMap;

/// Settings of the online profiler.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct OnlineSettings {
    /// Segment duration T (s).
    pub segment_duration: f64,
    /// Estimation noise of the accelerations.
    pub noise: EstimationNoise,
    /// EM settings.
    pub fit: FitOptions,
    /// Per channel (speed, heading, vertical), the sample law of its running grid likelihood
    /// ([`OnlineProfiler::grids`]); a channel without one keeps its point profile only.
    pub grid_laws: [Option<SampleDensity>; 3],
    /// Keep the grid likelihoods with the pulse mean as a third axis
    /// ([`crate::profile::pulse_mean`], three times the memory and cost), for fitting a class's
    /// `μ_c` and `n` by marginal likelihood ([`OnlineProfiler::mean_grids`]).
    #[serde(default)]
    pub grid_pulse_means: bool,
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

/// One track's segment-wise profile, fed the track's filter estimates one at a time: the
/// per-track part of [`OnlineProfiler`], which a streaming engine keeps beside its own filter
/// state. Memory: the current segment's estimates (`(usize, Gaussian)` and a time, 352 bytes a
/// row) plus, with [`OnlineSettings::grid_laws`], one grid of [`GRID_POINTS`] values per
/// channel kept (27.8 KB each).
///
/// [`GRID_POINTS`]: crate::profile::posterior::GRID_POINTS
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TrackProfile {
    segment_start: Option<f64>,
    /// Row times and estimates of the current segment.
    times: Vec<f64>,
    states: Vec<(usize, Gaussian)>,
    segments: usize,
    /// Filter states made so far (the first [`START_UP_STATES`] are not profiled).
    filtered: usize,
    /// Per channel: sum of fitted (λ, μ, σ²) and the number of fitted segments.
    sums: [([f64; 3], usize); 3],
    /// Per channel: the running grid log-likelihood (with [`OnlineSettings::grid_laws`]).
    grids: [Option<GridLikelihood>; 3],
    /// Per channel: the running mean-aware grid (with [`OnlineSettings::grid_pulse_means`],
    /// instead of `grids`).
    #[serde(default)]
    mean_grids: [Option<MeanGridLikelihood>; 3],
}

/// A closed segment, as [`TrackProfile::push`] reports it.
#[derive(Clone, Debug)]
pub struct SegmentUpdate {
    /// Index of the segment that closed (1-based).
    pub segment: usize,
    /// The segment's own fits `θ̂^(s)` per channel (speed, heading, vertical).
    pub segment_fits: [Option<ChannelFit>; 3],
    /// The running profile `Θ̂^(s)` after eq. (9), once every channel has had a fit.
    pub profile: Option<MotionProfile>,
}

impl TrackProfile {
    /// A track with no estimate yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// The running profile, once every channel has been fitted at least once.
    pub fn profile(&self) -> Option<MotionProfile> {
        let channel = |c: usize| -> Option<ChannelProfile> {
            let (sum, n) = self.sums[c];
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

    /// The running grid likelihood of channel `c` (0 speed, 1 heading, 2 vertical), once it
    /// has had a segment of at least 10 samples (with [`OnlineSettings::grid_laws`]).
    pub fn grid(&self, c: usize) -> Option<&GridLikelihood> {
        self.grids[c]
            .as_ref()
            .or_else(|| self.mean_grids[c].as_ref().map(MeanGridLikelihood::at_zero))
    }

    /// The running mean-aware grid likelihood of channel `c` (with
    /// [`OnlineSettings::grid_pulse_means`]).
    pub fn mean_grid(&self, c: usize) -> Option<&MeanGridLikelihood> {
        self.mean_grids[c].as_ref()
    }

    /// Segments closed so far.
    pub fn segments(&self) -> usize {
        self.segments
    }

    /// Feed the track's filter estimate `g` at time `t` (each estimate of the track's
    /// [`TrackFilter`], in order). Returns the update when it closed a segment.
    pub fn push(
        &mut self,
        settings: &OnlineSettings,
        t: f64,
        g: Gaussian,
    ) -> Option<SegmentUpdate> {
        let segment_start = *self.segment_start.get_or_insert(t);
        self.times.push(t);
        self.filtered += 1;
        if self.filtered > START_UP_STATES {
            self.states.push((self.times.len() - 1, g));
        }
        if t - segment_start < settings.segment_duration {
            return None;
        }
        // Close the segment: Step 2 on it alone, then eq. (9).
        let series = extract(&self.states, &self.times);
        let evidence = object_evidence(series, &settings.noise, &settings.fit);
        self.segments += 1;
        for (c, fit) in evidence.fits.iter().enumerate() {
            if let Some(f) = fit {
                let (sum, n) = &mut self.sums[c];
                sum[0] += f.profile.rate;
                sum[1] += f.profile.mean;
                sum[2] += f.profile.variance;
                *n += 1;
            }
        }
        if settings.grid_laws.iter().any(Option::is_some) {
            let [n0, n1, n2] = &evidence.noise;
            let samples = [
                &evidence.series.speed[..],
                &evidence.series.heading[..],
                &evidence.series.vertical[..],
            ];
            if settings.grid_pulse_means {
                accumulate_mean_grids(
                    &mut self.mean_grids,
                    samples,
                    [n0, n1, n2],
                    settings.grid_laws,
                );
            } else {
                accumulate_grids(&mut self.grids, samples, [n0, n1, n2], settings.grid_laws);
            }
        }
        // The boundary estimate starts the next segment.
        self.times.clear();
        self.states.clear();
        self.times.push(t);
        if self.filtered > START_UP_STATES {
            self.states.push((0, g));
        }
        self.segment_start = Some(t);
        Some(SegmentUpdate {
            segment: self.segments,
            segment_fits: evidence.fits,
            profile: self.profile(),
        })
    }
}

#[derive(Clone, Debug)]
struct TrackState<S> {
    filter: TrackFilter<S>,
    profile: TrackProfile,
}

/// The online profiler over any [`Filter`]: per track a [`TrackFilter`] and a [`TrackProfile`].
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
        self.tracks.get(track).and_then(|s| s.profile.profile())
    }

    /// All running profiles that exist.
    pub fn profiles(&self) -> impl Iterator<Item = (&K, MotionProfile)> {
        self.tracks
            .iter()
            .filter_map(|(k, s)| s.profile.profile().map(|p| (k, p)))
    }

    /// The running grid likelihoods of a track per channel (speed, heading, vertical), once
    /// every channel has had a segment of at least 10 samples; `None` without
    /// [`OnlineSettings::grid_laws`].
    pub fn grids(&self, track: &K) -> Option<[&GridLikelihood; 3]> {
        let p = &self.tracks.get(track)?.profile;
        Some([p.grid(0)?, p.grid(1)?, p.grid(2)?])
    }

    /// The running mean-aware grid likelihoods of a track per channel, once every channel has
    /// had a segment of at least 10 samples; `None` without
    /// [`OnlineSettings::grid_pulse_means`].
    pub fn mean_grids(&self, track: &K) -> Option<[&MeanGridLikelihood; 3]> {
        let p = &self.tracks.get(track)?.profile;
        Some([p.mean_grid(0)?, p.mean_grid(1)?, p.mean_grid(2)?])
    }

    /// The running grid likelihood of a track's heading channel alone (with
    /// [`OnlineSettings::grid_laws`], once it has had a segment of at least 10 samples).
    pub fn heading_grid(&self, track: &K) -> Option<&GridLikelihood> {
        self.tracks.get(track)?.profile.grid(1)
    }

    /// Feed one observation of `track`. Returns the update when it closed a segment.
    /// Time must increase within a track (rows out of order are the reader's to reject).
    pub fn push(&mut self, track: &K, row: &Observation) -> Option<ProfileUpdate<K>> {
        let entry = self
            .tracks
            .entry(track.clone())
            .or_insert_with(|| TrackState {
                filter: TrackFilter::new(),
                profile: TrackProfile::new(),
            });
        let g = self.filter.gaussian(entry.filter.push(&self.filter, row)?);
        let u = entry.profile.push(&self.settings, row.t, g)?;
        Some(ProfileUpdate {
            track: track.clone(),
            segment: u.segment,
            segment_fits: u.segment_fits,
            profile: u.profile,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::filter::kalman::AxisKalman;
    use crate::model::linear::LinearModel;
    use crate::profile::fit::fit_channel;
    use crate::profile::posterior::grid_likelihood;
    use crate::sim::calibration::calibrate_noise;
    use crate::sim::simulation::{simulate, Scenario};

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
            grid_laws: [Some(SampleDensity::Gaussian); 3],
            grid_pulse_means: false,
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
        // Segment 1 of track 0 is the batch fit of rows 0..=80 without the start-up states.
        let filt = crate::filter::tracking::filter_track(&filter, &tracks[0].rows[..=80]);
        let times: Vec<f64> = tracks[0].rows.iter().map(|r| r.t).collect();
        let series = extract(&filt[START_UP_STATES..], &times);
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
        // The running grid likelihood after both segments is that of the whole series: the
        // segments share their boundary estimate, so together they hold every sample once.
        let whole = crate::filter::tracking::filter_track(&filter, &tracks[0].rows);
        let series = extract(&whole[START_UP_STATES..], &times);
        let heading_noise: Vec<f64> = (0..series.len())
            .map(|k| noise.heading(series.horizontal_speed[k], series.dt[k]))
            .collect();
        let batch =
            grid_likelihood(&series.heading, &heading_noise, SampleDensity::Gaussian).unwrap();
        let running = sequential.grids(&tracks[0].id).unwrap()[1];
        for (a, b) in running.ln_values().iter().zip(batch.ln_values()) {
            assert!((a - b).abs() <= 1e-9 * b.abs().max(1.0), "{a} against {b}");
        }
    }
}
