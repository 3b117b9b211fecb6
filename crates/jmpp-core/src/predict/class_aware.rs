//! Class-aware prediction: the paper's point (sec. II, IV) that class-specific input improves
//! prediction. Instead of one blind process-noise level, the time update takes the input
//! statistics of the object's class (or of its own profile Θ): the pulse rate and size of the
//! speed channel act **along** the track, those of the heading channel **across** it.
//!
//! One step of the simulator's motion (see [`crate::sim::simulation`]) turns the horizontal velocity
//! `v = s·u` into `v' = (s + A)(cos Δ·u + sin Δ·u⊥)` with `A = a·dt`, `Δ = a_θ·dt` independent
//! spike-and-slab draws, and `v_z' = v_z + a_z·dt`. Its first two moments are closed-form:
//! for `Δ ~ (1 − λ)δ₀ + λN(μ, σ²)·dt`, `E e^{ikΔ} = (1 − λ) + λ e^{−k²σ²dt²/2} e^{ikμdt}`.
//! The time update matches them (a moment-matched linear-Gaussian step, as in assumed-density
//! filtering): the mean velocity is rotated and scaled by `(1 + E A/s)·[E cos Δ, −E sin Δ;
//! E sin Δ, E cos Δ]`, and the conditional covariance of `v'`, rotated from the track frame,
//! is added to the paper's fixed process noise. `s²` is taken as `E|v_xy|² = |v̂_xy|² +
//! tr P_vv` (a heading change preserves speed, so the speed scale must not shrink with the
//! mean velocity when headings are random).
//!
//! Class moments average the per-profile moments over `Θ ~ P(Θ | Ψ_c)`; the moments are linear
//! in the quantities averaged, and the speed and heading channels are independent under the
//! prior, so the averages give the class's exact one-step moments.

use crate::filter::kalman::{DenseKalman, Filter, Gaussian};
use crate::model::linear::StatePrior;
use crate::model::linear::{InputTreatment, LinearModel, StateCovariance};
use crate::model::mobility::{ChannelProfile, ClassPrior, GammaParameterisation, MotionProfile};
use crate::model::observation::Measurement;
use rand::Rng;

/// Expected values of the input functions the time update needs, per step of `dt`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct InputMoments {
    /// `E[A]`, `E[A²]` of the speed change over a step.
    pub speed: [f64; 2],
    /// `E cos Δ`, `E sin Δ`, `E cos 2Δ`, `E sin 2Δ` of the heading change over a step.
    pub heading: [f64; 4],
    /// `E[a_z dt]`, `E[(a_z dt)²]`.
    pub vertical: [f64; 2],
}

fn linear(p: &ChannelProfile, dt: f64) -> [f64; 2] {
    [
        p.rate * p.mean * dt,
        p.rate * (p.variance + p.mean * p.mean) * dt * dt,
    ]
}

fn angular(p: &ChannelProfile, dt: f64) -> [f64; 4] {
    let mut out = [0.0; 4];
    for (i, k) in [1.0f64, 2.0].into_iter().enumerate() {
        let damp = (-0.5 * k * k * p.variance * dt * dt).exp();
        let phase = k * p.mean * dt;
        out[2 * i] = (1.0 - p.rate) + p.rate * damp * phase.cos();
        out[2 * i + 1] = p.rate * damp * phase.sin();
    }
    out
}

impl InputMoments {
    /// Moments of one profile Θ over a step of `dt`.
    pub fn of_profile(theta: &MotionProfile, dt: f64) -> Self {
        InputMoments {
            speed: linear(&theta.speed, dt),
            heading: angular(&theta.heading, dt),
            vertical: linear(&theta.vertical, dt),
        }
    }

    /// Moments of a class: the average over `draws` profiles drawn from `prior`.
    pub fn of_class<R: Rng + ?Sized>(
        prior: &ClassPrior,
        gamma: GammaParameterisation,
        dt: f64,
        draws: usize,
        rng: &mut R,
    ) -> Self {
        InputMoments::mean_of(&InputMoments::draws(prior, gamma, dt, draws.max(1), rng))
    }

    /// The moments of `n` profiles drawn from `prior`, one after another from `rng`.
    pub fn draws<R: Rng + ?Sized>(
        prior: &ClassPrior,
        gamma: GammaParameterisation,
        dt: f64,
        n: usize,
        rng: &mut R,
    ) -> Vec<Self> {
        (0..n)
            .map(|_| InputMoments::of_profile(&prior.sample(gamma, rng), dt))
            .collect()
    }

    /// [`draws`](Self::draws) for every class of `priors` in turn: `out[class][draw]`, the
    /// input of [`FilterBank::new`] and of [`predict_mixture`] per class.
    pub fn class_draws<R: Rng + ?Sized>(
        priors: &[ClassPrior],
        gamma: GammaParameterisation,
        dt: f64,
        n: usize,
        rng: &mut R,
    ) -> Vec<Vec<Self>> {
        priors
            .iter()
            .map(|p| InputMoments::draws(p, gamma, dt, n, rng))
            .collect()
    }

    /// The average of several profiles' moments (the moments of their equal mixture).
    pub fn mean_of(draws: &[InputMoments]) -> Self {
        let mut m = InputMoments::default();
        let w = 1.0 / draws.len().max(1) as f64;
        for one in draws {
            for i in 0..2 {
                m.speed[i] += w * one.speed[i];
                m.vertical[i] += w * one.vertical[i];
            }
            for i in 0..4 {
                m.heading[i] += w * one.heading[i];
            }
        }
        m
    }
}

/// A Kalman filter whose time update uses the input moments of a class or profile.
#[derive(Clone, Copy, Debug)]
pub struct ProfileAwareKalman {
    dense: DenseKalman,
    base: LinearModel,
    moments: InputMoments,
    /// The step the moments are for (s); other steps scale them as a pulse per step would not,
    /// so callers predict with this step.
    pub dt: f64,
    /// The model's process noise over `dt`.
    process: StateCovariance,
}

impl ProfileAwareKalman {
    /// A filter on `model`'s noises (its input treatment is replaced by `moments`).
    pub fn new(model: &LinearModel, moments: InputMoments, dt: f64) -> Self {
        let base = LinearModel {
            input: InputTreatment::Folded { variance: 0.0 },
            ..*model
        };
        ProfileAwareKalman {
            dense: DenseKalman::new(base),
            base,
            moments,
            dt,
            process: base.process.matrix(dt, 0.0),
        }
    }
}

impl Filter for ProfileAwareKalman {
    type State = Gaussian;

    fn initiate(&self, z: &Measurement) -> Gaussian {
        self.dense.initiate(z)
    }

    fn start(&self, prior: &StatePrior) -> Gaussian {
        self.dense.start(prior)
    }

    fn prior(&self) -> Option<StatePrior> {
        self.dense.prior()
    }

    /// The moment-matched time update. Written out for its structure (this is the inner loop
    /// of mixture prediction and of the filter bank): `F = [[I, dt·I], [0, B ⊕ 1]]`, so
    /// `F P Fᵀ` takes two terms per entry instead of a dense 6×6 product, and the track's
    /// heading enters through `(vx, vy)/|v|` instead of `atan2` then `cos`/`sin`.
    fn predict(&self, g: &mut Gaussian, dt: f64) {
        let m = &self.moments;
        let (vx, vy) = (g.mean[3], g.mean[4]);
        let s2 = vx * vx + vy * vy + g.cov[(3, 3)] + g.cov[(4, 4)];
        let s = s2.sqrt().max(1e-9);
        let [ea, ea2] = m.speed;
        let [ec, es, ec2, es2] = m.heading;
        let first = s + ea; // E(s + A)
        let second = s2 + 2.0 * s * ea + ea2; // E(s + A)²
                                              // Mean map on the horizontal velocity: (1 + E A / s) · rotation-scaling.
        let scale = first / s;
        let b = [[ec * scale, -es * scale], [es * scale, ec * scale]];
        // Conditional covariance in the track frame (along, cross), rotated by the track's
        // heading θ = atan2(vy, vx) (θ = 0 at rest).
        let (ma, mc) = (first * ec, first * es);
        let caa = second * 0.5 * (1.0 + ec2) - ma * ma;
        let ccc = second * 0.5 * (1.0 - ec2) - mc * mc;
        let cac = second * 0.5 * es2 - ma * mc;
        let speed = (vx * vx + vy * vy).sqrt();
        let (c, sn) = if speed > 0.0 {
            (vx / speed, vy / speed)
        } else {
            (1.0, 0.0)
        };
        // R · [[caa, cac], [cac, ccc]] · Rᵀ with R = [[c, −sn], [sn, c]].
        let (cc, ss, cs) = (c * c, sn * sn, c * sn);
        let q_xx = cc * caa - 2.0 * cs * cac + ss * ccc;
        let q_yy = ss * caa + 2.0 * cs * cac + cc * ccc;
        let q_xy = cs * (caa - ccc) + (cc - ss) * cac;
        let [ez, ez2] = m.vertical;

        // Mean: positions move with the old velocity; velocities map through B.
        let x = g.mean;
        for i in 0..3 {
            g.mean[i] = x[i] + dt * x[i + 3];
        }
        g.mean[3] = b[0][0] * x[3] + b[0][1] * x[4];
        g.mean[4] = b[1][0] * x[3] + b[1][1] * x[4];
        g.mean[5] = x[5] + ez;

        // Covariance: rows of F·P, then columns of (F·P)·Fᵀ.
        let p = g.cov;
        let mut fp = StateCovariance::zeros();
        for j in 0..6 {
            for i in 0..3 {
                fp[(i, j)] = p[(i, j)] + dt * p[(i + 3, j)];
            }
            fp[(3, j)] = b[0][0] * p[(3, j)] + b[0][1] * p[(4, j)];
            fp[(4, j)] = b[1][0] * p[(3, j)] + b[1][1] * p[(4, j)];
            fp[(5, j)] = p[(5, j)];
        }
        let q = if dt == self.dt {
            &self.process
        } else {
            &self.base.process.matrix(dt, 0.0)
        };
        for i in 0..6 {
            for j in 0..3 {
                g.cov[(i, j)] = fp[(i, j)] + dt * fp[(i, j + 3)] + q[(i, j)];
            }
            g.cov[(i, 3)] = fp[(i, 3)] * b[0][0] + fp[(i, 4)] * b[0][1] + q[(i, 3)];
            g.cov[(i, 4)] = fp[(i, 3)] * b[1][0] + fp[(i, 4)] * b[1][1] + q[(i, 4)];
            g.cov[(i, 5)] = fp[(i, 5)] + q[(i, 5)];
        }
        g.cov[(3, 3)] += q_xx;
        g.cov[(4, 4)] += q_yy;
        g.cov[(3, 4)] += q_xy;
        g.cov[(4, 3)] += q_xy;
        g.cov[(5, 5)] += (ez2 - ez * ez).max(0.0);
    }

    fn update(&self, g: &mut Gaussian, z: &Measurement) {
        self.dense.update(g, z);
    }

    fn gaussian(&self, g: &Gaussian) -> Gaussian {
        *g
    }
}

/// Predict `horizon` steps ahead from `g` with the mixture over `draws` (input moments of
/// individual profiles Θ drawn from a class), moment-matched at each horizon:
/// `mean = avg mᵢ`, `cov = avg(Pᵢ + mᵢmᵢᵀ) − mean·meanᵀ`. Where a class's objects differ, the
/// h-step spread is an average over objects of compounded turning (`E_Θ[(E cos Δ)^h]`), not
/// the compounding of the class-average turn (`(E_Θ E cos Δ)^h`), which the single
/// moment-matched filter gives; the mixture keeps that difference. `scratch` is reused.
pub fn predict_mixture(
    model: &LinearModel,
    draws: &[InputMoments],
    g: &Gaussian,
    dt: f64,
    horizon: usize,
    out: &mut Vec<Gaussian>,
    scratch: &mut Vec<Gaussian>,
) {
    out.clear();
    out.resize(
        horizon,
        Gaussian {
            mean: crate::model::linear::StateVector::zeros(),
            cov: StateCovariance::zeros(),
        },
    );
    let w = 1.0 / draws.len().max(1) as f64;
    for m in draws {
        let f = ProfileAwareKalman::new(model, *m, dt);
        crate::filter::tracking::predict_ahead(&f, g, dt, horizon, scratch);
        for (o, p) in out.iter_mut().zip(scratch.iter()) {
            o.mean += p.mean;
            // Symmetric: the upper triangle only, mirrored below.
            for j in 0..6 {
                for i in 0..=j {
                    o.cov[(i, j)] += p.cov[(i, j)] + p.mean[i] * p.mean[j];
                }
            }
        }
    }
    for o in out.iter_mut() {
        o.mean *= w;
        for j in 0..6 {
            for i in 0..=j {
                let v = o.cov[(i, j)] * w - o.mean[i] * o.mean[j];
                o.cov[(i, j)] = v;
                o.cov[(j, i)] = v;
            }
        }
    }
}

/// Class estimation by a bank of class-aware filters: `ln p(z | c) = ln (1/M) Σₘ p(z | Θₘ)`
/// over `M` profiles `Θₘ` drawn from each class, each `p(z | Θₘ)` the innovation likelihood of
/// a [`ProfileAwareKalman`] with that profile's input moments
/// ([`crate::filter::tracking::track_log_likelihood`]). This is the multiple-model adaptive estimator
/// (Magill 1965; Bar-Shalom, Li & Kirubarajan 2001, sec. 11.6) with the class's profiles as the
/// models: it scores the measurements themselves, so missing rows widen the predicted
/// innovations instead of smearing the acceleration series that [`crate::classify::scorer`] works on,
/// and it is valid at any observation rate. A departure: each filter's time update is the
/// moment-matched Gaussian of the class-aware filter, not the exact spike-and-slab step; for
/// near-random turns (Table 1's class 3) that Gaussian is far from the ring-shaped truth and
/// the bank alone confuses the agile classes, so Fig. 8 feeds its log-likelihood ratios to a
/// discriminant trained at the data's rate rather than taking its argmax.
#[derive(Clone, Debug)]
pub struct FilterBank {
    model: LinearModel,
    dt: f64,
    /// `draws[class]`: input moments of the profiles drawn from that class.
    draws: Vec<Vec<InputMoments>>,
}

impl FilterBank {
    /// A bank over `draws[class]` (see [`InputMoments::of_profile`]) for steps of `dt`.
    pub fn new(model: &LinearModel, draws: Vec<Vec<InputMoments>>, dt: f64) -> Self {
        FilterBank {
            model: *model,
            dt,
            draws,
        }
    }

    /// Number of classes.
    pub fn classes(&self) -> usize {
        self.draws.len()
    }

    /// `ln p(rows | c)` for every class (up to a constant common to all classes).
    pub fn log_likelihoods(&self, rows: &[crate::model::observation::Observation]) -> Vec<f64> {
        let r = self.model.measurement.matrix();
        self.draws
            .iter()
            .map(|draws| {
                let lls: Vec<f64> = draws
                    .iter()
                    .map(|m| {
                        let f = ProfileAwareKalman::new(&self.model, *m, self.dt);
                        crate::filter::tracking::track_log_likelihood(&f, rows, &r)
                    })
                    .collect();
                let max = lls.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                if !max.is_finite() {
                    return max;
                }
                let sum: f64 = lls.iter().map(|l| (l - max).exp()).sum();
                max + (sum / draws.len() as f64).ln()
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::mobility::table1_classes;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    /// The structured time update is the dense one, `F P Fᵀ + Q + Q_input` with the heading
    /// from `atan2`, to rounding: random states (at rest too), moments of drawn profiles, the
    /// moments' step and another.
    #[test]
    fn structured_time_update_is_the_dense_product() {
        use crate::model::linear::StateVector;
        use nalgebra::Matrix2;
        let model = LinearModel::paper(10.0);
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let draws = InputMoments::class_draws(
            &table1_classes(),
            crate::model::mobility::GammaParameterisation::ShapeScale,
            1.0,
            4,
            &mut rng,
        );
        for (k, m) in draws.iter().flatten().enumerate() {
            let f = ProfileAwareKalman::new(&model, *m, 1.0);
            let mut g = Gaussian {
                mean: StateVector::from_fn(|_, _| rng.gen_range(-30.0..30.0)),
                cov: {
                    let a = StateCovariance::from_fn(|_, _| rng.gen_range(-2.0..2.0));
                    a * a.transpose() + StateCovariance::identity()
                },
            };
            if k == 0 {
                g.mean[3] = 0.0;
                g.mean[4] = 0.0;
            }
            let dt = if k % 2 == 0 { 1.0 } else { 0.5 };
            // The dense form.
            let (vx, vy) = (g.mean[3], g.mean[4]);
            let s2 = vx * vx + vy * vy + g.cov[(3, 3)] + g.cov[(4, 4)];
            let sp = s2.sqrt().max(1e-9);
            let theta = vy.atan2(vx);
            let [ea, ea2] = m.speed;
            let [ec, es, ec2, es2] = m.heading;
            let (first, second) = (sp + ea, s2 + 2.0 * sp * ea + ea2);
            let b = Matrix2::new(ec, -es, es, ec) * (first / sp);
            let (ma, mc) = (first * ec, first * es);
            let c = Matrix2::new(
                second * 0.5 * (1.0 + ec2) - ma * ma,
                second * 0.5 * es2 - ma * mc,
                second * 0.5 * es2 - ma * mc,
                second * 0.5 * (1.0 - ec2) - mc * mc,
            );
            let r = Matrix2::new(theta.cos(), -theta.sin(), theta.sin(), theta.cos());
            let q_xy = r * c * r.transpose();
            let mut fm = StateCovariance::identity();
            let mut q = model.process.matrix(dt, 0.0);
            for i in 0..3 {
                fm[(i, i + 3)] = dt;
            }
            for i in 0..2 {
                for j in 0..2 {
                    fm[(3 + i, 3 + j)] = b[(i, j)];
                    q[(3 + i, 3 + j)] += q_xy[(i, j)];
                }
            }
            q[(5, 5)] += (m.vertical[1] - m.vertical[0] * m.vertical[0]).max(0.0);
            let mut mean = fm * g.mean;
            mean[5] += m.vertical[0];
            let cov = fm * g.cov * fm.transpose() + q;
            f.predict(&mut g, dt);
            assert!((g.mean - mean).amax() < 1e-12 * (1.0 + mean.amax()), "{k}");
            assert!((g.cov - cov).amax() < 1e-12 * (1.0 + cov.amax()), "{k}");
        }
    }

    /// Without pulses the filter is the paper's plain filter.
    #[test]
    fn no_pulses_is_the_plain_filter() {
        let theta = MotionProfile::PULSE_FREE;
        let model = LinearModel::paper(0.0);
        let aware = ProfileAwareKalman::new(&model, InputMoments::of_profile(&theta, 1.0), 1.0);
        let plain = DenseKalman::new(model);
        let z = Measurement::full(1.0, 2.0, 3.0);
        let mut a = aware.initiate(&z);
        let mut p = plain.initiate(&z);
        a.mean[3] = 5.0;
        p.mean[3] = 5.0;
        for k in 0..5 {
            aware.predict(&mut a, 1.0);
            plain.predict(&mut p, 1.0);
            let z = Measurement::full(k as f64, 1.0, 2.0);
            aware.update(&mut a, &z);
            plain.update(&mut p, &z);
        }
        assert!((a.mean - p.mean).norm() < 1e-9 && (a.cov - p.cov).norm() < 1e-9);
    }

    /// The one-step velocity moments match a Monte Carlo of the simulator's step.
    #[test]
    fn one_step_moments_match_monte_carlo() {
        let prior = table1_classes()[1];
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let theta = prior.sample(GammaParameterisation::ShapeScale, &mut rng);
        let moments = InputMoments::of_profile(&theta, 1.0);
        let model = LinearModel {
            process: crate::model::linear::ProcessNoise::PerStep {
                position: 0.0,
                velocity: 0.0,
            },
            ..LinearModel::paper(0.0)
        };
        let f = ProfileAwareKalman::new(&model, moments, 1.0);
        let mut g = Gaussian {
            mean: crate::model::linear::StateVector::new(0.0, 0.0, 0.0, 6.0, 8.0, 0.0),
            cov: StateCovariance::zeros(),
        };
        f.predict(&mut g, 1.0);
        let n = 200_000;
        let (mut mx, mut my, mut sxx) = (0.0, 0.0, 0.0);
        for _ in 0..n {
            let s = 10.0 + theta.speed.sample_pulse(&mut rng);
            let h = 8f64.atan2(6.0) + theta.heading.sample_pulse(&mut rng);
            let (x, y) = (s * h.cos(), s * h.sin());
            mx += x;
            my += y;
            sxx += x * x;
        }
        let (mx, my) = (mx / n as f64, my / n as f64);
        let vx = sxx / n as f64 - mx * mx;
        let se_mean = (vx / n as f64).sqrt();
        assert!(
            (g.mean[3] - mx).abs() < 5.0 * se_mean,
            "{} vs {mx}",
            g.mean[3]
        );
        assert!(
            (g.mean[4] - my).abs() < 5.0 * se_mean * 2.0,
            "{} vs {my}",
            g.mean[4]
        );
        // Variance: relative sampling error of a variance ~ sqrt(2/n) × kurtosis factor.
        assert!(
            (g.cov[(3, 3)] - vx).abs() < 0.05 * vx,
            "{} vs {vx}",
            g.cov[(3, 3)]
        );
    }

    /// The filter bank tells the quiet class 1 (λ ≈ 0.04, σ ≈ 0.1 rad) from the agile class 3
    /// (λ ≈ 0.96, σ ≈ 2.2 rad) from the measurements alone, with every row and with four rows
    /// in five missing: a quiet object is never scored agile nor the reverse (no error is
    /// expected at all; two of 40 are allowed). Between the agile classes 2 and 3 it is weak on
    /// its own (here 9 of 20 class 3 objects score highest under class 2): the moment-matched
    /// Gaussian of a near-random turn is far from the true, ring-shaped step, which is why
    /// Fig. 8 uses its likelihoods as features of a trained discriminant.
    #[test]
    fn filter_bank_separates_quiet_from_agile() {
        use crate::sim::simulation::{simulate, Scenario};
        let mut s = Scenario::paper();
        s.steps = 120;
        for (c, class) in s.classes.iter_mut().enumerate() {
            class.objects = if c == 1 { 1 } else { 20 };
        }
        let model = LinearModel::paper(10.0);
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let draws = InputMoments::class_draws(
            &table1_classes(),
            GammaParameterisation::ShapeScale,
            1.0,
            16,
            &mut rng,
        );
        let bank = FilterBank::new(&model, draws, 1.0);
        for rate in [1.0, 0.2] {
            s.observation_rate = rate;
            let tracks = simulate(&s, 3).unwrap();
            let right = tracks
                .iter()
                .filter(|t| t.class != 1)
                .filter(|t| {
                    let quiet =
                        crate::classify::scorer::argmax(&bank.log_likelihoods(&t.rows)) == 0;
                    quiet == (t.class == 0)
                })
                .count();
            assert!(right >= 38, "{right} of 40 at r = {rate}");
        }
    }

    /// A mixture of identical profiles is the single moment-matched prediction; a mixture of
    /// two different ones has the mixture's mean and a covariance at least each part's spread
    /// about that mean would give.
    #[test]
    fn mixture_prediction_reduces_to_the_single_filter() {
        let model = LinearModel::paper(0.0);
        let mut rng = ChaCha8Rng::seed_from_u64(8);
        let classes = table1_classes();
        let m1 = InputMoments::of_profile(
            &classes[1].sample(GammaParameterisation::ShapeScale, &mut rng),
            1.0,
        );
        let m3 = InputMoments::of_profile(
            &classes[2].sample(GammaParameterisation::ShapeScale, &mut rng),
            1.0,
        );
        let mut g =
            ProfileAwareKalman::new(&model, m1, 1.0).initiate(&Measurement::full(0.0, 0.0, 0.0));
        g.mean[3] = 10.0;
        let (mut out, mut scratch, mut single) = (Vec::new(), Vec::new(), Vec::new());
        predict_mixture(&model, &[m1, m1], &g, 1.0, 5, &mut out, &mut scratch);
        crate::filter::tracking::predict_ahead(
            &ProfileAwareKalman::new(&model, m1, 1.0),
            &g,
            1.0,
            5,
            &mut single,
        );
        for (a, b) in out.iter().zip(&single) {
            assert!(
                (a.mean - b.mean).norm() < 1e-9 && (a.cov - b.cov).norm() < 1e-6 * b.cov.norm()
            );
        }
        predict_mixture(&model, &[m1, m3], &g, 1.0, 5, &mut out, &mut scratch);
        let mut other = Vec::new();
        crate::filter::tracking::predict_ahead(
            &ProfileAwareKalman::new(&model, m3, 1.0),
            &g,
            1.0,
            5,
            &mut other,
        );
        let mean = (single[4].mean + other[4].mean) * 0.5;
        assert!((out[4].mean - mean).norm() < 1e-9);
        let spread = (single[4].mean - mean) * (single[4].mean - mean).transpose();
        assert!(
            out[4].cov[(0, 0)]
                >= 0.5 * (single[4].cov[(0, 0)] + other[4].cov[(0, 0)]) + spread[(0, 0)] - 1e-6
        );
    }
}
