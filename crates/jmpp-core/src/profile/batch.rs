//! Steps 1–3 chained for a set of tracks: filter, extract accelerations, fit profiles, and
//! the confusion matrix of a classifier against known labels.

use crate::classify::scorer::Channel;
use crate::classify::scorer::{argmax, object_evidence, posterior, ClassScorer, ObjectEvidence};
use crate::filter::tracking::{
    estimate_track, estimate_track_gated, EstimationError, Gate, GateReport,
};
use crate::model::linear::LinearModel;
use crate::model::mobility::{ChannelProfile, MotionProfile};
use crate::model::observation::Observation;
use crate::numeric::median::{median_high, quantile_high};
use crate::profile::acceleration::{extract, AccelerationSeries, EstimationNoise};
use crate::profile::fit::{log_likelihood, ChannelFit, FitOptions};
use crate::profile::reference_step::{
    profile_states, to_reference_step, PROFILE_SPACING, REFERENCE_STEP,
};
use rayon::prelude::*;

/// Steps 1 and 2 and the EM fits for one track.
pub fn evidence_for_track(
    rows: &[Observation],
    model: &LinearModel,
    noise: &EstimationNoise,
    options: &FitOptions,
) -> Result<ObjectEvidence, EstimationError> {
    let e = estimate_track(model, rows, false)?;
    let times: Vec<f64> = rows.iter().map(|r| r.t).collect();
    Ok(object_evidence(extract(&e.states, &times), noise, options))
}

/// Classify every object: the posterior of each (in parallel).
pub fn classify_all(scorer: &dyn ClassScorer, objects: &[ObjectEvidence]) -> Vec<Vec<f64>> {
    objects
        .par_iter()
        .map(|o| posterior(&scorer.log_likelihoods(o)))
        .collect()
}

/// Confusion matrix `m[predicted][actual]` (the paper's Table 2 layout).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Confusion {
    /// Counts, rows predicted, columns actual.
    pub counts: Vec<Vec<usize>>,
}

impl Confusion {
    /// Count predictions against labels.
    pub fn new(predicted: &[usize], actual: &[usize], classes: usize) -> Self {
        let mut counts = vec![vec![0; classes]; classes];
        for (&p, &a) in predicted.iter().zip(actual) {
            counts[p][a] += 1;
        }
        Confusion { counts }
    }

    /// Classification success rate: the fraction on the diagonal.
    pub fn csr(&self) -> f64 {
        let total: usize = self.counts.iter().flatten().sum();
        let diag: usize = (0..self.counts.len()).map(|i| self.counts[i][i]).sum();
        diag as f64 / total.max(1) as f64
    }
}

/// The most probable class of each posterior.
pub fn decisions(posteriors: &[Vec<f64>]) -> Vec<usize> {
    posteriors.iter().map(|p| argmax(p)).collect()
}

/// A recorded track's motion profile stated at the reference step
/// ([`crate::profile::reference_step`]): Steps 1–2 on states at least
/// [`PROFILE_SPACING`] apart, EM per channel, and the
/// conversion of each fit to the reference step.
#[derive(Clone, Debug)]
pub struct TrackProfile {
    /// Θ̂ at the reference step; a channel without a fit has no pulses.
    pub profile: MotionProfile,
    /// The EM fits at the track's own spacing (`None`: too few samples).
    pub fits: [Option<ChannelFit>; 3],
    /// Acceleration samples.
    pub samples: usize,
    /// Median time between the states used (s).
    pub interval: f64,
    /// Median estimated horizontal speed (m/s).
    pub median_speed: f64,
    /// The speed it keeps when it moves: the 90th percentile of its windows' horizontal mean
    /// speeds ([`CRUISE_QUANTILE`], m/s). Unlike the median, it does not depend on how much of
    /// the recording the mover spent still (taxiing, hovering, moored).
    pub cruise_speed: f64,
    /// The maximum-likelihood folded-input level q̂ of the track ((m/s)² per s,
    /// [`crate::filter::tracking::input_variance_ml`] over `[1e-3, 1e4]`): how hard it manoeuvres
    /// overall, pulses and all.
    pub input_variance: f64,
}

pub use crate::profile::acceleration::START_UP_STATES;

/// The quantile of a track's window speeds that [`TrackProfile::cruise_speed`] takes.
pub const CRUISE_QUANTILE: f64 = 0.9;

/// Least likelihood-ratio statistic `2(ln L̂ − ln L₀)` of a channel's spike-and-slab fit over
/// noise alone for its pulses to count: χ²₃ at 0.99 (a conservative reading, λ = 0 being on
/// the boundary). Below it the channel has no pulses (a slab that collapses onto the spike,
/// `λ → 1, μ → 0, σ² → 0`, fits noise alone equally well and means nothing).
pub const PULSE_EVIDENCE: f64 = 11.34;

/// Profile one recorded track; `noise` must be calibrated for its sampling and spacing
/// ([`crate::sim::calibration::calibrate_noise_spaced`]).
pub fn track_profile(
    rows: &[Observation],
    model: &LinearModel,
    noise: &EstimationNoise,
    options: &FitOptions,
) -> Result<TrackProfile, EstimationError> {
    track_profile_gated(rows, model, noise, options, None).map(|(p, _)| p)
}

/// [`track_profile`] with the filter's measurements gated by `gate`
/// ([`crate::filter::tracking::estimate_track_gated`]: outliers filtered as missing, restarts after
/// runs of them), and what the gate did.
pub fn track_profile_gated(
    rows: &[Observation],
    model: &LinearModel,
    noise: &EstimationNoise,
    options: &FitOptions,
    gate: Option<&Gate>,
) -> Result<(TrackProfile, GateReport), EstimationError> {
    let (e, report) = match gate {
        Some(g) => estimate_track_gated(model, rows, g)?,
        None => (estimate_track(model, rows, false)?, GateReport::default()),
    };
    let times: Vec<f64> = rows.iter().map(|r| r.t).collect();
    // Leave out the filter's start-up (its velocity is the prior's until a few fixes).
    let settled = &e.states[START_UP_STATES.min(e.states.len())..];
    let series = extract(&profile_states(settled, &times, PROFILE_SPACING), &times);
    let input_variance = crate::filter::tracking::input_variance_ml(model, rows, 1e-3, 1e4)
        .map_or(f64::NAN, |(q, _)| q);
    Ok((
        profile_of_series(series, noise, options, input_variance),
        report,
    ))
}

/// The rate-invariant profile of a track's acceleration samples (consecutive windows' mean
/// velocities, [`profile_states`]): each channel's EM fit, kept where its pulses beat noise
/// alone by [`PULSE_EVIDENCE`], converted to the reference step at the samples' median
/// interval. The part of [`track_profile`] after the filter, shared with the online form
/// ([`crate::profile::reference_step::WindowSamples`]); `input_variance` is reported as given.
pub fn profile_of_series(
    series: AccelerationSeries,
    noise: &EstimationNoise,
    options: &FitOptions,
    input_variance: f64,
) -> TrackProfile {
    let interval = median_high(&mut series.dt.clone()).unwrap_or(0.0);
    let mut speeds = series.horizontal_speed.clone();
    let median_speed = median_high(&mut speeds).unwrap_or(0.0);
    let cruise_speed = quantile_high(&mut speeds, CRUISE_QUANTILE).unwrap_or(0.0);
    let samples = series.len();
    let evidence = object_evidence(series, noise, options);
    let channels = [Channel::Speed, Channel::Heading, Channel::Vertical];
    let channel = |c: usize| {
        evidence.fits[c]
            .as_ref()
            .filter(|f| {
                let none = ChannelProfile {
                    rate: 0.0,
                    mean: 0.0,
                    variance: 0.0,
                };
                let noise_only =
                    log_likelihood(evidence.samples(channels[c]), &evidence.noise[c], &none);
                2.0 * (f.log_likelihood - noise_only) >= PULSE_EVIDENCE
            })
            .map(|f| to_reference_step(f.profile, interval, REFERENCE_STEP))
            .unwrap_or(ChannelProfile {
                rate: 0.0,
                mean: 0.0,
                variance: 0.0,
            })
    };
    TrackProfile {
        profile: MotionProfile {
            speed: channel(0),
            heading: channel(1),
            vertical: channel(2),
        },
        fits: evidence.fits,
        samples,
        interval,
        median_speed,
        cruise_speed,
        input_variance,
    }
}
