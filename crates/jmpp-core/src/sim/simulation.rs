//! The generative simulator: per class `Ψ_c`, per object `Θ_i ~ P(Θ | Ψ_c)`, per step the
//! spike-and-slab pulses of eq. (3) integrated into the state of eq. (1).
//!
//! One step, as the reproduction notes found works (the paper does not spell it out):
//! from the current velocity take the horizontal speed `s` and heading `θ`; apply the pulses
//! `s ← s + a·dt`, `θ ← θ + a_θ·dt`, `v_z ← v_z + a_z·dt`; the input is the resulting velocity
//! change `F·a = v_new − v_old`; then `x(k+1) = A x(k) + F a(k) + w(k)`, `w ~ N(0, Q)`.
//! A speed pulse that takes `s` below zero reverses the direction of travel.
//!
//! Randomness: each track draws its motion from ChaCha8 stream `2·id` and its observations
//! from stream `2·id + 1` of `seed`, so output is bit-for-bit reproducible for a seed and
//! independent of thread count, and the same seed gives the same true trajectories whatever
//! the observation rate: every row draws its presence coin and its noise, so the observations
//! present at a lower rate are a subset of those at a higher one (coupled comparisons, Fig. 8).

use crate::model::linear::{transition, StateVector};
use crate::model::mobility::{
    table1_classes, ClassPrior, GammaParameterisation, MotionProfile, PriorError,
};
use crate::model::observation::{Measurement, Observation};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Planar or spatial motion.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Dimensions {
    /// Motion in the xy plane (`v_z = 0`, the paper's Figs. 9 and 11); z is not observed.
    #[serde(rename = "2d")]
    Planar,
    /// Motion in 3D.
    #[serde(rename = "3d")]
    Spatial,
}

/// One class of a scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClassSpec {
    /// Name (e.g. "class 1", "multirotor").
    pub name: String,
    /// Number of objects of this class.
    pub objects: usize,
    /// Hyper-parameters `Ψ_c`.
    pub prior: ClassPrior,
    /// The class flies in formation: its objects share one motion profile, one start heading
    /// and one sequence of input pulses (a leader's commands), each with its own start
    /// position and process noise, so their relative positions drift only by the noise.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub formation: bool,
}

/// The most rows (objects × steps) a scenario may simulate: each takes about 100 bytes
/// (observation and truth).
pub const MAX_ROWS: usize = 10_000_000;

/// A complete simulation scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Name for reports.
    pub name: String,
    /// The classes.
    pub classes: Vec<ClassSpec>,
    /// Steps per track.
    pub steps: usize,
    /// Time step (s).
    pub dt: f64,
    /// Process noise variance per position component per step (the paper's R = I₆: 1).
    pub process_noise_position: f64,
    /// Process noise variance per velocity component per step (the paper: 1).
    pub process_noise_velocity: f64,
    /// Measurement noise variance per axis (the paper's Q = I₃: 1).
    pub measurement_noise: f64,
    /// Initial speed (m/s); the heading is uniform in [0, 2π).
    pub initial_speed: f64,
    /// Start positions are uniform in `[-h, h]` per axis.
    pub start_half_width: f64,
    /// Probability `r` that an observation is present.
    pub observation_rate: f64,
    /// 2D or 3D.
    pub dimensions: Dimensions,
    /// Reading of the Gamma prior.
    #[serde(default)]
    pub gamma: GammaParameterisation,
    /// A bounded area: objects reflect off the walls of `[-b, b]` per axis (horizontal, and
    /// vertical in 3D), the velocity component across the wall reversed. The motion model
    /// knows no walls, so predictions across a reflection are off, as they would be for a
    /// swarm kept in an area.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bound: Option<f64>,
}

/// Errors in a scenario.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum ScenarioError {
    /// A numeric setting is out of its range.
    #[error("{field}: {message}")]
    Invalid {
        /// The offending field.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// A class prior is invalid.
    #[error("classes[{class}].prior: {source}")]
    Prior {
        /// Index of the class.
        class: usize,
        /// The prior error.
        source: PriorError,
    },
}

impl Scenario {
    /// The paper's Table 1 scenario with the readings of the notes: 3 classes of 100 objects,
    /// 300 steps of 1 s, `Q = I₆`, `R = I₃`, speed 10 m/s, starts in `[-100, 100]³`, r = 1, 3D,
    /// Gamma as shape/scale, vertical channel = speed channel.
    pub fn paper() -> Scenario {
        let classes = table1_classes()
            .into_iter()
            .enumerate()
            .map(|(i, prior)| ClassSpec {
                name: format!("class {}", i + 1),
                objects: 100,
                prior,
                formation: false,
            })
            .collect();
        Scenario {
            name: "paper".into(),
            classes,
            steps: 300,
            dt: 1.0,
            process_noise_position: 1.0,
            process_noise_velocity: 1.0,
            measurement_noise: 1.0,
            initial_speed: 10.0,
            start_half_width: 100.0,
            observation_rate: 1.0,
            dimensions: Dimensions::Spatial,
            gamma: GammaParameterisation::ShapeScale,
            bound: None,
        }
    }

    /// Check every setting; the error names the field.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        let bad = |field: &str, message: &str| {
            Err(ScenarioError::Invalid {
                field: field.into(),
                message: message.into(),
            })
        };
        if self.classes.is_empty() {
            return bad("classes", "at least one class is needed");
        }
        if self.steps == 0 {
            return bad("steps", "must be at least 1");
        }
        let rows = self
            .classes
            .iter()
            .try_fold(0usize, |n, c| n.checked_add(c.objects))
            .and_then(|n| n.checked_mul(self.steps));
        if rows.is_none_or(|r| r > MAX_ROWS) {
            return bad(
                "steps",
                "objects × steps must be at most 10,000,000 rows (about 1 GB)",
            );
        }
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return bad("dt", "must be positive and finite");
        }
        for (name, v, max) in [
            ("process_noise_position", self.process_noise_position, 1e12),
            ("process_noise_velocity", self.process_noise_velocity, 1e12),
            ("measurement_noise", self.measurement_noise, 1e12),
            ("initial_speed", self.initial_speed, 1e5),
            ("start_half_width", self.start_half_width, 1e8),
        ] {
            if !(0.0..=max).contains(&v) {
                return bad(name, &format!("must be from 0 to {max:e}, got {v}"));
            }
        }
        if !(0.0..=1.0).contains(&self.observation_rate) {
            return bad("observation_rate", "must be in [0, 1]");
        }
        if let Some(b) = self.bound {
            if !(b.is_finite() && b > 0.0 && b <= 1e8) {
                return bad("bound", &format!("must be within (0, 1e8] m, got {b}"));
            }
            if self.start_half_width > b {
                return bad("start_half_width", "must be within the bound");
            }
        }
        for (i, c) in self.classes.iter().enumerate() {
            c.prior
                .validate()
                .map_err(|source| ScenarioError::Prior { class: i, source })?;
        }
        Ok(())
    }

    /// Total number of objects.
    pub fn object_count(&self) -> usize {
        self.classes.iter().map(|c| c.objects).sum()
    }

    /// Class index of each track id, in track order.
    pub fn class_of_tracks(&self) -> Vec<usize> {
        self.classes
            .iter()
            .enumerate()
            .flat_map(|(c, spec)| std::iter::repeat_n(c, spec.objects))
            .collect()
    }
}

/// One simulated object.
#[derive(Clone, Debug)]
pub struct SimulatedTrack {
    /// Track id (0-based, class by class).
    pub id: usize,
    /// Index of its class in the scenario.
    pub class: usize,
    /// Its true motion profile `Θ_i`.
    pub profile: MotionProfile,
    /// True states, one per step.
    pub truth: Vec<StateVector>,
    /// Observations, one row per step (measurement `None` where missing).
    pub rows: Vec<Observation>,
}

/// Simulate every object of `scenario` (in parallel; the result does not depend on threads).
pub fn simulate(scenario: &Scenario, seed: u64) -> Result<Vec<SimulatedTrack>, ScenarioError> {
    scenario.validate()?;
    let classes = scenario.class_of_tracks();
    Ok(classes
        .par_iter()
        .enumerate()
        .map(|(id, &class)| simulate_track(scenario, class, id, seed))
        .collect())
}

/// The random stream a formation class draws its profile, start heading and pulses from.
fn formation_stream(seed: u64, class: usize) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream((1 << 40) + class as u64);
    rng
}

/// Simulate one object of class `class` with its own random stream (a formation class's
/// profile, heading and pulses from the class's stream).
pub fn simulate_track(scenario: &Scenario, class: usize, id: usize, seed: u64) -> SimulatedTrack {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(2 * id as u64);
    let spec = &scenario.classes[class];
    if spec.formation {
        let mut shared = formation_stream(seed, class);
        let profile = spec.prior.sample(scenario.gamma, &mut shared);
        return simulate_with_profile(scenario, class, id, seed, profile, rng, Some(shared));
    }
    let profile = spec.prior.sample(scenario.gamma, &mut rng);
    simulate_with_profile(scenario, class, id, seed, profile, rng, None)
}

/// Simulate one object with a given motion profile (e.g. rate 0 everywhere for a pulse-free
/// calibration run), with the same random streams as [`simulate_track`].
pub fn simulate_track_with_profile(
    scenario: &Scenario,
    class: usize,
    id: usize,
    seed: u64,
    profile: MotionProfile,
) -> SimulatedTrack {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(2 * id as u64);
    let shared = scenario.classes[class]
        .formation
        .then(|| formation_stream(seed, class));
    simulate_with_profile(scenario, class, id, seed, profile, rng, shared)
}

/// Draw from the formation's stream when there is one, else from the object's own.
fn input_draw<T>(
    shared: &mut Option<ChaCha8Rng>,
    own: &mut ChaCha8Rng,
    draw: impl FnOnce(&mut ChaCha8Rng) -> T,
) -> T {
    match shared {
        Some(s) => draw(s),
        None => draw(own),
    }
}

fn simulate_with_profile(
    scenario: &Scenario,
    class: usize,
    id: usize,
    seed: u64,
    profile: MotionProfile,
    mut rng: ChaCha8Rng,
    mut shared: Option<ChaCha8Rng>,
) -> SimulatedTrack {
    let mut rng_obs = ChaCha8Rng::seed_from_u64(seed);
    rng_obs.set_stream(2 * id as u64 + 1);
    let spatial = scenario.dimensions == Dimensions::Spatial;
    let dt = scenario.dt;
    let a = transition(dt);
    let (sq_p, sq_v, sr) = (
        scenario.process_noise_position.sqrt(),
        scenario.process_noise_velocity.sqrt(),
        scenario.measurement_noise.sqrt(),
    );
    let h = scenario.start_half_width;
    let heading0 = input_draw(&mut shared, &mut rng, |r| r.gen::<f64>()) * std::f64::consts::TAU;
    let mut x = StateVector::zeros();
    x[0] = rng.gen_range(-h..=h);
    x[1] = rng.gen_range(-h..=h);
    if spatial {
        x[2] = rng.gen_range(-h..=h);
    }
    x[3] = scenario.initial_speed * heading0.cos();
    x[4] = scenario.initial_speed * heading0.sin();

    let mut truth = Vec::with_capacity(scenario.steps);
    let mut rows = Vec::with_capacity(scenario.steps);
    for k in 0..scenario.steps {
        let t = k as f64 * dt;
        truth.push(x);
        let present = rng_obs.gen::<f64>() < scenario.observation_rate;
        let mut n = || sr * rng_obs.sample::<f64, _>(StandardNormal);
        let (mx, my, mz) = (x[0] + n(), x[1] + n(), x[2] + n());
        let measurement = present.then(|| {
            if spatial {
                Measurement::full(mx, my, mz)
            } else {
                Measurement::horizontal(mx, my)
            }
        });
        rows.push(Observation { t, measurement });

        // Input: spike-and-slab pulses on speed, heading and vertical speed (eq. 3).
        let speed = x[3].hypot(x[4]);
        let heading = x[4].atan2(x[3]);
        let new_speed =
            speed + input_draw(&mut shared, &mut rng, |r| profile.speed.sample_pulse(r)) * dt;
        let new_heading =
            heading + input_draw(&mut shared, &mut rng, |r| profile.heading.sample_pulse(r)) * dt;
        let dvz = if spatial {
            input_draw(&mut shared, &mut rng, |r| profile.vertical.sample_pulse(r)) * dt
        } else {
            0.0
        };
        let input = [
            new_speed * new_heading.cos() - x[3],
            new_speed * new_heading.sin() - x[4],
            dvz,
        ];
        let mut next = a * x;
        for i in 0..3 {
            next[i + 3] += input[i];
        }
        let axes = if spatial { 3 } else { 2 };
        for i in 0..axes {
            next[i] += sq_p * rng.sample::<f64, _>(StandardNormal);
            next[i + 3] += sq_v * rng.sample::<f64, _>(StandardNormal);
        }
        if let Some(b) = scenario.bound {
            for i in 0..axes {
                // Reflect off a wall; a step longer than the box ends on the wall.
                if next[i].abs() > b {
                    next[i] = (2.0 * b * next[i].signum() - next[i]).clamp(-b, b);
                    next[i + 3] = -next[i + 3];
                }
            }
        }
        x = next;
    }
    SimulatedTrack {
        id,
        class,
        profile,
        truth,
        rows,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Settings that passed validation and then panicked or aborted (capacity overflow, an
    /// 8 GB allocation, rand's range overflow, a non-finite standard deviation) are refused
    /// by `validate`, naming the field.
    #[test]
    fn hostile_settings_are_refused_before_simulating() {
        let field_of = |s: &Scenario| match s.validate() {
            Err(ScenarioError::Invalid { field, .. }) => field,
            Err(ScenarioError::Prior { source, .. }) => format!("prior: {source}"),
            Ok(()) => "accepted".into(),
        };
        let mut s = Scenario::paper();
        s.steps = i64::MAX as usize;
        assert_eq!(field_of(&s), "steps");
        let mut s = Scenario::paper();
        s.classes[0].objects = i64::MAX as usize;
        assert_eq!(field_of(&s), "steps");
        let mut s = Scenario::paper();
        s.classes[0].objects = 1_000_000_000;
        assert_eq!(field_of(&s), "steps");
        let mut s = Scenario::paper();
        s.start_half_width = 1e308;
        assert_eq!(field_of(&s), "start_half_width");
        for bad in [1e-300, 1e300] {
            let mut s = Scenario::paper();
            s.classes[1].prior.heading.gamma = [bad, bad];
            assert!(field_of(&s).starts_with("prior: gamma.alpha"), "{bad}");
            let mut s = Scenario::paper();
            s.classes[1].prior.speed.shrinkage = bad;
            assert!(field_of(&s).starts_with("prior: shrinkage"), "{bad}");
        }
        let mut s = Scenario::paper();
        s.classes[2].prior.vertical.mean = 1e308;
        assert!(field_of(&s).starts_with("prior: mean"));
        // The edge of the range simulates without a panic.
        let mut s = Scenario::paper();
        s.steps = 20;
        s.classes[0].prior.heading.gamma = [1e-100, 1e-100];
        s.classes[0].prior.heading.shrinkage = 1e-100;
        assert_eq!(field_of(&s), "accepted");
        simulate(&s, 1).unwrap();
    }

    #[test]
    fn same_seed_same_tracks_bit_for_bit() {
        let mut s = Scenario::paper();
        s.steps = 50;
        s.observation_rate = 0.7;
        let a = simulate(&s, 3).unwrap();
        let b = simulate(&s, 3).unwrap();
        for (x, y) in a.iter().zip(&b) {
            assert_eq!(x.truth, y.truth);
            assert_eq!(x.rows, y.rows);
        }
        let c = simulate(&s, 4).unwrap();
        assert_ne!(a[0].truth, c[0].truth);
    }

    /// The fraction of present observations matches r within 5 binomial standard errors.
    #[test]
    fn observation_rate_is_respected() {
        let mut s = Scenario::paper();
        s.steps = 200;
        s.observation_rate = 0.3;
        let tracks = simulate(&s, 11).unwrap();
        let n = tracks.len() * s.steps;
        let present = tracks
            .iter()
            .flat_map(|t| &t.rows)
            .filter(|r| r.measurement.is_some())
            .count();
        let p = present as f64 / n as f64;
        let se = (0.3 * 0.7 / n as f64).sqrt();
        assert!((p - 0.3).abs() < 5.0 * se, "rate {p}");
    }

    #[test]
    fn truth_does_not_depend_on_the_observation_rate() {
        let mut s = Scenario::paper();
        s.steps = 60;
        let full = simulate(&s, 9).unwrap();
        s.observation_rate = 0.5;
        let half = simulate(&s, 9).unwrap();
        for (a, b) in full.iter().zip(&half) {
            assert_eq!(a.truth, b.truth);
            for (ra, rb) in a.rows.iter().zip(&b.rows) {
                if rb.measurement.is_some() {
                    assert_eq!(ra, rb);
                }
            }
        }
    }

    #[test]
    fn planar_tracks_stay_in_the_plane() {
        let mut s = Scenario::paper();
        s.dimensions = Dimensions::Planar;
        s.steps = 40;
        for t in simulate(&s, 1).unwrap() {
            assert!(t.truth.iter().all(|x| x[2] == 0.0 && x[5] == 0.0));
        }
    }

    #[test]
    fn invalid_settings_are_named() {
        let mut s = Scenario::paper();
        s.observation_rate = 1.5;
        let e = s.validate().unwrap_err();
        assert!(e.to_string().starts_with("observation_rate"));
        let mut s = Scenario::paper();
        s.classes[1].prior.speed.beta[0] = -1.0;
        assert_eq!(
            s.validate().unwrap_err().to_string(),
            "classes[1].prior: beta.a must be from 1e-100 to 1e100, got -1"
        );
    }

    /// A formation's objects keep their relative positions up to the process noise (their
    /// spread grows like a random walk, not like the spread of free objects), share one
    /// profile, and a bounded area keeps every true position within its walls.
    #[test]
    fn formations_hold_together_and_bounds_hold() {
        let mut s = Scenario::paper();
        s.steps = 200;
        for c in &mut s.classes {
            c.objects = 5;
        }
        s.classes[1].formation = true;
        s.bound = Some(300.0);
        let tracks = simulate(&s, 9).unwrap();
        for t in &tracks {
            assert!(t.truth.iter().all(|x| (0..3).all(|i| x[i].abs() <= 300.0)));
        }
        let spread = |class: usize, k: usize| {
            let members: Vec<_> = tracks.iter().filter(|t| t.class == class).collect();
            let first = members[0].truth[k];
            members[1..]
                .iter()
                .map(|t| ((t.truth[k] - first).fixed_rows::<3>(0)).norm())
                .fold(0.0, f64::max)
        };
        // Starts within ±100 m (at most 350 m apart); the same class flying free, without
        // walls, spreads farther in 100 s.
        let formation = tracks.iter().filter(|t| t.class == 1).collect::<Vec<_>>();
        assert!(formation.windows(2).all(|w| w[0].profile == w[1].profile));
        let mut free = s.clone();
        free.bound = None;
        free.classes[1].formation = false;
        let free_tracks = simulate(&free, 9).unwrap();
        let free_spread = {
            let members: Vec<_> = free_tracks.iter().filter(|t| t.class == 1).collect();
            let first = members[0].truth[100];
            members[1..]
                .iter()
                .map(|t| ((t.truth[100] - first).fixed_rows::<3>(0)).norm())
                .fold(0.0, f64::max)
        };
        assert!(spread(1, 100) < 600.0, "{}", spread(1, 100));
        assert!(free_spread > spread(1, 100), "{free_spread}");
        let mut bad = s.clone();
        bad.bound = Some(50.0);
        assert!(bad.validate().is_err());
    }
}
