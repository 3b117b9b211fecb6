//! The one interface of a channel's profile estimate: from a channel's acceleration samples
//! and their noise variances to `(λ, μ, σ²)` ([`ChannelProfiler`]). Two implementations:
//!
//! * [`EmProfiler`]: the paper's eq. (6), the EM fit of the spike-and-slab mixture with the
//!   noise held fixed ([`crate::profile::fit`]);
//! * [`PosteriorMeanProfiler`]: the posterior mean of `(logit λ, ln σ²)` under a flat prior on
//!   the grid of [`crate::profile::posterior`], μ held at 0: continuous in the data where EM
//!   fits pile up on boundary values.

use crate::model::mobility::ChannelProfile;
use crate::profile::fit::{fit_channel, FitOptions};
use crate::profile::posterior::{posterior_mean_profile_with, SampleDensity};

/// An estimate of one channel's profile.
pub trait ChannelProfiler: Sync {
    /// The profile of `samples` with per-sample noise variances `noise` (same length);
    /// `None` when there are too few samples.
    fn profile(&self, samples: &[f64], noise: &[f64]) -> Option<ChannelProfile>;
}

/// The EM fit of eq. (6).
#[derive(Clone, Copy, Debug, Default)]
pub struct EmProfiler(pub FitOptions);

impl ChannelProfiler for EmProfiler {
    fn profile(&self, samples: &[f64], noise: &[f64]) -> Option<ChannelProfile> {
        fit_channel(samples, noise, &self.0).map(|f| f.profile)
    }
}

/// The grid posterior mean under a sample law.
#[derive(Clone, Copy, Debug)]
pub struct PosteriorMeanProfiler(pub SampleDensity);

impl ChannelProfiler for PosteriorMeanProfiler {
    fn profile(&self, samples: &[f64], noise: &[f64]) -> Option<ChannelProfile> {
        posterior_mean_profile_with(samples, noise, self.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Both estimates see frequent big pulses in a series that has them, and (nearly) none in
    /// pure noise.
    #[test]
    fn both_profilers_tell_pulses_from_noise() {
        let noise = vec![0.01; 400];
        let quiet: Vec<f64> = (0..400)
            .map(|k| 0.1 * ((k * 7919 % 13) as f64 / 6.0 - 1.0))
            .collect();
        let pulsed: Vec<f64> = quiet
            .iter()
            .enumerate()
            .map(|(k, q)| {
                if k % 4 == 0 {
                    q + if k % 8 == 0 { 3.0 } else { -3.0 }
                } else {
                    *q
                }
            })
            .collect();
        let profilers: [&dyn ChannelProfiler; 2] = [
            &EmProfiler(FitOptions::default()),
            &PosteriorMeanProfiler(SampleDensity::Gaussian),
        ];
        for p in profilers {
            let on = p.profile(&pulsed, &noise).unwrap();
            let off = p.profile(&quiet, &noise).unwrap();
            assert!(on.rate > 0.15 && on.variance > 1.0, "{on:?}");
            assert!(
                off.rate * off.variance < 0.1 * on.rate * on.variance,
                "{off:?} {on:?}"
            );
        }
        assert!(EmProfiler::default().profile(&[1.0], &[1.0]).is_none());
    }
}
