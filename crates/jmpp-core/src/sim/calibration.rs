//! Calibration of the acceleration estimation noise (the paper's Step 2 needs the variance of
//! `â − a`, which it does not give): pulse-free movers simulated like the data (its noises,
//! step, speed, dimensions and observation rate), filtered with the data's model, and the
//! mean square of their acceleration estimates per channel. For recorded data sampled every
//! `dt` seconds, [`calibration_scenario`] simulates at a step that divides `dt` and keeps
//! every m-th observation.

use crate::filter::kalman::Gaussian;
use crate::filter::tracking::estimate_track;
use crate::model::linear::LinearModel;
use crate::model::mobility::MotionProfile;
use crate::profile::acceleration::{extract, EstimationNoise};
use crate::profile::reference_step::profile_states;
use crate::sim::simulation::{simulate_track_with_profile, Scenario};

/// How to simulate the calibration tracks of data sampled every `dt` seconds: movers of
/// `base` simulated at a step `h ≤ base.dt` that divides `dt` (`h = dt / m`,
/// `m = ⌈dt / base.dt⌉`) with `base`'s process noise per second, observed every `m`-th step,
/// for at least 1800 s and 120 observations (at most 40,000 steps).
#[derive(Clone, Debug)]
pub struct CalibrationSampling {
    /// The scenario at step `h`.
    pub scenario: Scenario,
    /// Every how many simulated steps an observation is kept (`m`).
    pub observe_every: usize,
}

/// [`CalibrationSampling`] for data sampled every `dt` seconds.
pub fn calibration_scenario(base: &Scenario, dt: f64) -> CalibrationSampling {
    let every = (dt / base.dt - 1e-9).ceil().max(1.0) as usize;
    let step = dt / every as f64;
    let per_second = step / base.dt;
    let mut s = base.clone();
    s.dt = step;
    s.process_noise_position = base.process_noise_position * per_second;
    s.process_noise_velocity = base.process_noise_velocity * per_second;
    let duration = 1800f64.max(120.0 * dt);
    s.steps = ((duration / step).ceil() as usize).clamp(120, 40_000);
    CalibrationSampling {
        scenario: s,
        observe_every: every,
    }
}

/// Calibrate the estimation noise on `tracks` pulse-free tracks of `scenario` (its noises,
/// dt, steps, speed, dimensions and observation rate) filtered with `model` — and RTS-smoothed
/// when `smooth`, to match how the profiled states are made — seeded. The first 10 samples of
/// each track (filter start-up) are left out.
pub fn calibrate_noise(
    scenario: &Scenario,
    model: &LinearModel,
    smooth: bool,
    tracks: usize,
    seed: u64,
) -> EstimationNoise {
    calibrate_on(scenario, 1, model, smooth, tracks, seed, |states, _| {
        states.to_vec()
    })
}

/// [`calibrate_noise`] for rate-invariant profiles: accelerations taken as
/// [`crate::profile::reference_step::profile_states`] takes them (states at least `min_interval`
/// apart, each with its window's mean velocity), on tracks of `sampling`'s scenario observed
/// every `sampling.observe_every`-th step ([`crate::sim::calibration::calibration_scenario`]).
pub fn calibrate_noise_spaced(
    sampling: &CalibrationSampling,
    model: &LinearModel,
    smooth: bool,
    tracks: usize,
    seed: u64,
    min_interval: f64,
) -> EstimationNoise {
    let scenario = &sampling.scenario;
    calibrate_on(
        scenario,
        sampling.observe_every,
        model,
        smooth,
        tracks,
        seed,
        |states, times| profile_states(states, times, min_interval),
    )
}

/// The calibration of both: `states_for` turns a track's estimates into the states whose
/// differences are the acceleration samples.
fn calibrate_on(
    scenario: &Scenario,
    observe_every: usize,
    model: &LinearModel,
    smooth: bool,
    tracks: usize,
    seed: u64,
    states_for: impl Fn(&[(usize, Gaussian)], &[f64]) -> Vec<(usize, Gaussian)>,
) -> EstimationNoise {
    let profile = MotionProfile::PULSE_FREE;
    let s = scenario;
    let burn_in = 10;
    let (mut n, mut ss, mut sh, mut sv) = (0.0, 0.0, 0.0, 0.0);
    for id in 0..tracks {
        let t = simulate_track_with_profile(s, 0, id, seed, profile);
        let rows: Vec<_> = t.rows.iter().step_by(observe_every).cloned().collect();
        let times: Vec<f64> = rows.iter().map(|r| r.t).collect();
        let Ok(e) = estimate_track(model, &rows, smooth) else {
            continue;
        };
        let a = extract(&states_for(&e.states, &times), &times);
        for k in burn_in.min(a.len())..a.len() {
            n += 1.0;
            ss += a.speed[k] * a.speed[k];
            let v = a.horizontal_speed[k];
            sh += a.heading[k] * a.heading[k] * v * v;
            sv += a.vertical[k] * a.vertical[k];
        }
    }
    EstimationNoise {
        speed: ss / n,
        heading_coefficient: sh / n,
        vertical: sv / n,
        min_speed: (ss / n).sqrt().max(1e-3),
    }
}

/// Seed offset of the calibration run: never the data's or a training set's streams.
pub const CALIBRATION_SEED_OFFSET: u64 = 2_000_003;

/// [`calibrate_noise`] on 40 pulse-free tracks of `scenario` seeded `seed +`
/// [`CALIBRATION_SEED_OFFSET`]: the calibration every classifying command uses.
pub fn calibrate(
    scenario: &Scenario,
    model: &LinearModel,
    smooth: bool,
    seed: u64,
) -> EstimationNoise {
    calibrate_noise(
        scenario,
        model,
        smooth,
        40,
        seed.wrapping_add(CALIBRATION_SEED_OFFSET),
    )
}

/// A noise model the simulator cannot draw, so no calibration movers can be made for it.
#[derive(Debug, thiserror::Error, PartialEq)]
#[error("calibration simulates {what} only; this model's is {found}")]
pub struct UnsimulatedNoise {
    /// What the simulator draws.
    pub what: &'static str,
    /// What the model has.
    pub found: &'static str,
}

/// The paper's scenario (Table 1 movers) with `model`'s noises: the template of every noise
/// calibration for recorded data, so that filter and calibration movers share one noise
/// model. The simulator adds a per-step process noise and an isotropic measurement noise;
/// another model is an error rather than an approximation.
pub fn scenario_for_model(model: &LinearModel) -> Result<Scenario, UnsimulatedNoise> {
    use crate::model::linear::{MeasurementNoise, ProcessNoise};
    let mut base = Scenario::paper();
    match model.process {
        ProcessNoise::PerStep { position, velocity } => {
            base.process_noise_position = position;
            base.process_noise_velocity = velocity;
        }
        _ => {
            return Err(UnsimulatedNoise {
                what: "a per-step process noise",
                found: "not per-step",
            })
        }
    }
    match model.measurement {
        MeasurementNoise::Isotropic(v) => base.measurement_noise = v,
        MeasurementNoise::Diagonal(_) => {
            return Err(UnsimulatedNoise {
                what: "an isotropic measurement noise",
                found: "diagonal",
            })
        }
        MeasurementNoise::Dense(_) => {
            return Err(UnsimulatedNoise {
                what: "an isotropic measurement noise",
                found: "dense",
            })
        }
    }
    Ok(base)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Calibration on the paper scenario: the speed-change noise variance is a few (m/s²)²
    /// (4.2 measured; the notes, with their own filter settings, found ~8) and the heading
    /// coefficient matches it (an isotropic velocity error has equal along- and cross-track
    /// variance; the ratio's sampling error over ~5,800 samples is a few percent).
    #[test]
    fn the_calibration_template_takes_the_models_noises_or_refuses_them() {
        use crate::model::linear::{MeasurementNoise, ProcessNoise};
        let mut model = LinearModel::paper(10.0);
        model.process = ProcessNoise::PerStep {
            position: 2.0,
            velocity: 3.0,
        };
        model.measurement = MeasurementNoise::Isotropic(25.0);
        let s = scenario_for_model(&model).unwrap();
        assert_eq!(
            (
                s.process_noise_position,
                s.process_noise_velocity,
                s.measurement_noise
            ),
            (2.0, 3.0, 25.0)
        );
        model.measurement = MeasurementNoise::Diagonal([1.0, 1.0, 4.0]);
        assert!(scenario_for_model(&model).is_err());
    }

    #[test]
    fn calibration_gives_isotropic_noise_of_the_expected_size() {
        let noise = calibrate_noise(&Scenario::paper(), &LinearModel::paper(10.0), false, 20, 1);
        assert!((4.0..16.0).contains(&noise.speed), "{noise:?}");
        let ratio = noise.heading_coefficient / noise.speed;
        assert!((0.7..1.4).contains(&ratio), "{noise:?}");
    }
}
