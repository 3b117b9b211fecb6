//! Motion profiles that mean the same at any sampling interval.
//!
//! The paper's profile Θ is per step: a pulse with probability λ per step of `dt = 1 s`, of
//! size `N(μ, σ²)` (an acceleration held for the step). Fitted to data sampled every `Δ`
//! seconds, the same mover shows the sum of the pulses of `k = Δ / 1 s` steps per sample, so
//! λ, μ and σ² depend on `Δ`. jmpp defines a recorded track's profile so that it does not:
//!
//! * **Windows of one length.** The track is cut at filtered states at least
//!   [`PROFILE_SPACING`] (10 s) apart ([`spaced_states`]; the filter runs at the data's own
//!   rate), and each window's velocity is its **mean velocity**, the chord between the
//!   filtered positions at its ends ([`window_mean_velocities`]). An acceleration sample is
//!   the change between the mean velocities of consecutive windows. This is what makes the
//!   profile rate-invariant: a filtered *velocity* lags a pulse by a time that depends on the
//!   sampling (the fewer the fixes, the longer), so a pulse is shared out between samples
//!   differently at each rate; a mean velocity over a window depends only on the positions at
//!   its ends, which any sampling places equally well.
//!   The price, the same at every rate: a pulse at a uniformly random place in a window is
//!   seen as two parts, `u·a` in one sample and `(1 − u)·a` in the next (`u ~ U(0, 1)`), so
//!   against the paper's per-step Θ the fitted rate is up to twice and the mean about half
//!   (heading, simulated λ = 0.05, μ = 0.3: 0.097 and 0.156 at both 1 s and 5 s, the test
//!   below).
//! * **Noise calibrated at the data's interval** ([`crate::sim::calibration::calibration_scenario`]): the estimation
//!   noise (which includes the mover's own process noise, integrated over a window) is
//!   measured on pulse-free tracks of the base scenario's movers (simulated at its 1 s step,
//!   or finer for faster data, with its process noise per second) observed at the track's
//!   sampling interval and filtered with its filter. Simulating at the data's interval with
//!   the per-step process noise kept per step would make a 5 s mover five times smoother than
//!   the same mover seen at 1 s.
//! * **The fit converted to the reference step by moments** ([`to_reference_step`]): the
//!   number of pulses in a sample is `N ~ Binomial(k, λ)`, `k = Δ / 1 s` (continued to
//!   non-integer `k`), so the fitted pulse rate is `λ_Δ = P(N ≥ 1) = 1 − (1 − λ)^k`, and a
//!   fitted pulse (the sample's change given `N ≥ 1`, per second of `Δ`) has mean
//!   `μ·E[N | N ≥ 1] / k` and variance `(σ²·E[N | N ≥ 1] + μ²·Var[N | N ≥ 1]) / k²`. Solving
//!   these for (λ, μ, σ²) gives the profile at the reference step; at `k = 1` the conversion
//!   is the identity.
//!
//! The test `one_mover_sampled_at_1_s_and_5_s_gets_the_same_profile` shows the same
//! simulated mover sampled at 1 s and at 5 s getting the same speed and heading profile
//! within three standard errors of 24 tracks (it prints heading rate 0.097 at both rates and
//! mean 0.156 at both). The filtered velocities in place of the windows' mean velocities give
//! 0.058 against 0.075 and 0.264 against 0.204 on 36 tracks (docs/design.md).
//!
//! This is our choice where the paper, which samples every 1 s, is silent. Its limits: the
//! slab of the sum of several pulses is not exactly normal; irregular intervals are converted
//! with the track's median `Δ`; the split of a pulse between two samples is not undone, so a
//! recorded track's profile is comparable with another recorded track's, not exactly with a
//! per-step Θ of the paper's tables.

use crate::filter::kalman::Gaussian;
use crate::model::linear::StateVector;
use crate::model::mobility::ChannelProfile;

/// The reference step of profiles (s): the paper's sampling interval.
pub const REFERENCE_STEP: f64 = 1.0;

/// Least time between the states whose velocity difference is one acceleration sample (s).
pub const PROFILE_SPACING: f64 = 10.0;

/// States at least `min_interval` apart (up to 1% early, for timing jitter), starting with
/// the first: for acceleration extraction over intervals of at least the reference step.
pub fn spaced_states(
    states: &[(usize, Gaussian)],
    times: &[f64],
    min_interval: f64,
) -> Vec<(usize, Gaussian)> {
    let mut out: Vec<(usize, Gaussian)> = Vec::with_capacity(states.len());
    for s in states {
        match out.last() {
            Some((k, _)) if times[s.0] - times[*k] < 0.99 * min_interval => {}
            _ => out.push(*s),
        }
    }
    out
}

/// The states whose differences are a recorded track's acceleration samples: states at
/// least `min_interval` apart ([`spaced_states`]), each carrying its window's mean velocity
/// ([`window_mean_velocities`]).
pub fn profile_states(
    states: &[(usize, Gaussian)],
    times: &[f64],
    min_interval: f64,
) -> Vec<(usize, Gaussian)> {
    window_mean_velocities(&spaced_states(states, times, min_interval), times)
}

/// Each state but the last with its velocity replaced by the mean velocity to the next state
/// (the chord between the two estimated positions over the time between them); positions and
/// covariances are kept. One state fewer than given.
pub fn window_mean_velocities(
    states: &[(usize, Gaussian)],
    times: &[f64],
) -> Vec<(usize, Gaussian)> {
    states
        .windows(2)
        .map(|w| {
            let (k0, a) = w[0];
            let (k1, b) = (w[1].0, &w[1].1);
            let dt = times[k1] - times[k0];
            let mut g = a;
            for axis in 0..3 {
                g.mean[axis + 3] = (b.mean[axis] - a.mean[axis]) / dt;
            }
            (k0, g)
        })
        .collect()
}

/// `(E[N | N ≥ 1], Var[N | N ≥ 1])` for `N ~ Binomial(k, λ)` continued to real `k ≥ 1`.
fn conditional_count(k: f64, rate: f64) -> (f64, f64) {
    let p_any = 1.0 - (1.0 - rate).powf(k);
    if p_any <= 0.0 {
        return (1.0, 0.0);
    }
    let mean = k * rate;
    let second = k * rate * (1.0 - rate) + mean * mean;
    let e1 = (mean / p_any).max(1.0);
    (e1, (second / p_any - e1 * e1).max(0.0))
}

/// The profile at the reference step of a channel fitted to samples `dt` seconds apart
/// (`dt ≥ reference`; shorter intervals are taken as the reference).
pub fn to_reference_step(fitted: ChannelProfile, dt: f64, reference: f64) -> ChannelProfile {
    let k = (dt / reference).max(1.0);
    let lambda_dt = fitted.rate.clamp(0.0, 1.0);
    let rate = if lambda_dt >= 1.0 {
        1.0
    } else {
        1.0 - (1.0 - lambda_dt).powf(1.0 / k)
    };
    let (e1, var_n) = conditional_count(k, rate);
    let mean = fitted.mean * k / e1;
    let variance = ((fitted.variance * k * k - mean * mean * var_n) / e1).max(0.0);
    ChannelProfile {
        rate,
        mean,
        variance,
    }
}

/// The inverse: what a channel with reference-step profile `p` looks like fitted to samples
/// `dt` seconds apart.
pub fn at_sampling_interval(p: ChannelProfile, dt: f64, reference: f64) -> ChannelProfile {
    let k = (dt / reference).max(1.0);
    let (e1, var_n) = conditional_count(k, p.rate);
    ChannelProfile {
        rate: 1.0 - (1.0 - p.rate).powf(k),
        mean: p.mean * e1 / k,
        variance: (p.variance * e1 + p.mean * p.mean * var_n) / (k * k),
    }
}

/// The online form of [`profile_states`] followed by
/// [`crate::profile::acceleration::extract`]: a track's filter states pushed one at a time
/// (the first [`crate::profile::acceleration::START_UP_STATES`] left out, as the batch profile
/// does), its acceleration samples appended as windows close. Keeps the last spaced state and
/// the last window's mean velocity; the same arithmetic as the batch functions, so the
/// samples are equal bit for bit.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct WindowSamples {
    states: usize,
    /// The last spaced state: its time and mean.
    spaced: Option<(f64, StateVector)>,
    /// The last window: its start and its state with the window's mean velocity.
    window: Option<(f64, StateVector)>,
    /// The acceleration samples so far.
    pub series: crate::profile::acceleration::AccelerationSeries,
}

impl WindowSamples {
    /// The filter's state after the row at `t`; true when it closed a sample.
    pub fn push(&mut self, t: f64, state: &Gaussian) -> bool {
        self.states += 1;
        if self.states <= crate::profile::acceleration::START_UP_STATES {
            return false;
        }
        if let Some((t0, _)) = self.spaced {
            if t - t0 < 0.99 * PROFILE_SPACING {
                return false;
            }
        }
        let Some((t0, a)) = self.spaced.replace((t, state.mean)) else {
            return false;
        };
        let dt = t - t0;
        let mut w = a;
        for axis in 0..3 {
            w[axis + 3] = (state.mean[axis] - a[axis]) / dt;
        }
        let closed = match self.window {
            Some((tw, previous)) => {
                self.series.push_pair(&previous, &w, t0 - tw);
                true
            }
            None => false,
        };
        self.window = Some((t0, w));
        closed
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::classify::scorer::object_evidence;
    use crate::filter::tracking::estimate_track;
    use crate::model::linear::LinearModel;
    use crate::model::mobility::MotionProfile;
    use crate::profile::acceleration::extract;
    use crate::profile::fit::FitOptions;
    use crate::sim::calibration::{calibrate_noise_spaced, calibration_scenario};
    use crate::sim::simulation::{simulate_track_with_profile, Scenario};

    #[test]
    fn conversion_is_the_identity_at_the_reference_step_and_inverts() {
        let p = ChannelProfile {
            rate: 0.2,
            mean: 0.5,
            variance: 0.3,
        };
        for dt in [1.0, 2.5, 5.0, 30.0] {
            let q = to_reference_step(at_sampling_interval(p, dt, 1.0), dt, 1.0);
            assert!((q.rate - p.rate).abs() < 1e-12, "{dt}: {q:?}");
            assert!((q.mean - p.mean).abs() < 1e-12, "{dt}: {q:?}");
            assert!((q.variance - p.variance).abs() < 1e-9, "{dt}: {q:?}");
        }
    }

    /// The same simulated mover (1 s steps) observed every 1 s and every 5 s: the profiles
    /// fitted at each rate and converted to the reference step agree within sampling error.
    /// Sampling error: the spread of the fits over 24 independent tracks; the test asks for
    /// agreement of the means within 3 standard errors of their difference, on the heading
    /// and speed channels' rate and mean. `cargo test -p jmpp-core reference_step --
    /// --nocapture` prints the figures.
    #[test]
    fn one_mover_sampled_at_1_s_and_5_s_gets_the_same_profile() {
        let mover = MotionProfile {
            speed: ChannelProfile {
                rate: 0.05,
                mean: 2.0,
                variance: 0.25,
            },
            heading: ChannelProfile {
                rate: 0.05,
                mean: 0.3,
                variance: 0.0025,
            },
            vertical: ChannelProfile {
                rate: 0.0,
                mean: 0.0,
                variance: 0.0,
            },
        };
        let mut scenario = Scenario::paper();
        scenario.steps = 3000;
        let model = LinearModel::paper(10.0);
        let spacing = PROFILE_SPACING;
        let fine = calibration_scenario(&scenario, 1.0);
        let fine = calibrate_noise_spaced(&fine, &model, false, 40, 7, spacing);
        let coarse = calibration_scenario(&scenario, 5.0);
        let coarse = calibrate_noise_spaced(&coarse, &model, false, 40, 7, spacing);
        let options = FitOptions::default();
        let replicates = 24;
        // [rate, mean] of speed and heading, per replicate, at 1 s and at 5 s; and the
        // clustering feature ln(cruise speed + 0.5).
        let mut fits: [Vec<[f64; 4]>; 2] = [Vec::new(), Vec::new()];
        let mut cruise: [Vec<f64>; 2] = [Vec::new(), Vec::new()];
        for id in 0..replicates {
            let track = simulate_track_with_profile(&scenario, 0, id, 11, mover);
            for (r, every) in [1usize, 5].into_iter().enumerate() {
                let rows: Vec<_> = track.rows.iter().step_by(every).cloned().collect();
                let times: Vec<f64> = rows.iter().map(|r| r.t).collect();
                let e = estimate_track(&model, &rows, false).unwrap();
                let noise = if every == 1 { &fine } else { &coarse };
                let states = profile_states(&e.states, &times, spacing);
                let series = extract(&states, &times);
                let v = crate::numeric::median::quantile_high(
                    &mut series.horizontal_speed.clone(),
                    crate::profile::batch::CRUISE_QUANTILE,
                )
                .unwrap();
                cruise[r].push((v + 0.5).ln());
                let ev = object_evidence(series, noise, &options);
                let s = to_reference_step(ev.fits[0].as_ref().unwrap().profile, spacing, 1.0);
                let h = to_reference_step(ev.fits[1].as_ref().unwrap().profile, spacing, 1.0);
                fits[r].push([s.rate, s.mean, h.rate, h.mean]);
            }
        }
        let stats = |v: &[[f64; 4]], j: usize| {
            let n = v.len() as f64;
            let m = v.iter().map(|x| x[j]).sum::<f64>() / n;
            let var = v.iter().map(|x| (x[j] - m).powi(2)).sum::<f64>() / (n - 1.0);
            (m, var / n)
        };
        let mut failures = Vec::new();
        for (j, name) in ["speed rate", "speed mean", "heading rate", "heading mean"]
            .iter()
            .enumerate()
        {
            let (m1, se1) = stats(&fits[0], j);
            let (m5, se5) = stats(&fits[1], j);
            let tol = 3.0 * (se1 + se5).sqrt();
            eprintln!("{name}: 1 s {m1:.4}, 5 s {m5:.4}, tolerance {tol:.4}");
            if (m1 - m5).abs() > tol {
                failures.push(format!("{name}: 1 s {m1} vs 5 s {m5} (±{tol})"));
            }
        }
        // The cruise speed, paired: the same track at both rates.
        let d: Vec<f64> = cruise[0]
            .iter()
            .zip(&cruise[1])
            .map(|(a, b)| a - b)
            .collect();
        let n = d.len() as f64;
        let md = d.iter().sum::<f64>() / n;
        let se = (d.iter().map(|x| (x - md).powi(2)).sum::<f64>() / (n - 1.0) / n).sqrt();
        let m1 = cruise[0].iter().sum::<f64>() / n;
        eprintln!(
            "ln(cruise speed + 0.5): 1 s {m1:.4}, 5 s {:.4}, paired difference {md:.4} ± {se:.4}",
            m1 - md
        );
        if md.abs() > 3.0 * se.max(1e-3) {
            failures.push(format!("cruise speed: difference {md} (se {se})"));
        }
        assert!(failures.is_empty(), "{failures:?}");
    }
}
