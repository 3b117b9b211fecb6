//! Joint input-and-state estimation when the input reaches the measurements one step late.
//!
//! The paper (Fig. 5) cites Hsieh (2010) and Darouach & Zasadzinski for "Kalman filtering with
//! unknown input". Those estimators, and the unbiased minimum-variance (UMV) filter of
//! Gillijns & De Moor (Automatica 43, 2007), need `rank(H F) = rank(F)`: the input must show in
//! the very next measurement. In eq. (1) `H F = 0`: an input at step k changes the velocity,
//! which reaches the position, and so the measurement, only at step k+2 (`H A F = dt·I`). The
//! input is therefore estimable only **with a delay of one step**, as in the delayed
//! estimators of Sundaram & Hadjicostis (IEEE TAC 52(2), 2007) and Yong, Zhu & Frazzoli
//! (Automatica 63, 2016).
//!
//! What is implemented is Gillijns & De Moor's three-stage structure with that delay:
//!
//! 1. **Time update** without input: `x̃ = A x̂(k)`.
//! 2. **Input estimation** from the two-step innovation `ν₂ = z(k+2) − H A x̃`, in which
//!    `G = H A F` multiplies `a(k)`, after removing the part of its noise predictable from the
//!    one-step innovation `ν₁ = z(k+1) − H x̃` (which `a(k)` does not touch since `H F = 0`):
//!    `â(k) = (Gᵀ S⁻¹ G)⁻¹ Gᵀ S⁻¹ ν₂'` — the weighted least-squares (UMV) input estimate.
//! 3. **Measurement update** of `x̃ + F â(k)` with `ν₁`, the gain minimising the error variance
//!    among estimators unbiased for every input.
//!
//! Every error is a linear map of one noise vector `[e(k), w(k), w(k+1), ζ(k+1), ζ(k+2)]`, so
//! covariances are computed exactly, including the correlation between the new estimate and
//! `w(k+1)`, `ζ(k+2)` that step 2 creates (carried into the next step). The estimator is
//! unbiased whatever the input sequence; a test checks that on a constant large input.
//!
//! Where `z(k+2)` is missing the input cannot be estimated; that step falls back to treating
//! `a(k)` as zero-mean noise of variance `fallback_input_variance` (the folded filter). The
//! input of an unobserved axis (z in 2D) is taken as that noise as well.

use crate::filter::kalman::Gaussian;
use crate::model::linear::{
    input_matrix, measurement_matrix, transition, LinearModel, StateVector,
};
use crate::model::observation::{Measurement, Observation, ObservedAxes};
use nalgebra::{DMatrix, DVector, Vector3};

const N: usize = 27;
const E: usize = 0;
const W1: usize = 6;
const W2: usize = 12;
const Z1: usize = 18;
const Z2: usize = 21;
const AI: usize = 24;

/// One step's output of [`DelayedInputEstimator`].
#[derive(Clone, Copy, Debug)]
pub struct InputEstimate {
    /// Estimated input `â(k)` (velocity increment over the step, m/s); zero where it could
    /// not be estimated.
    pub input: Vector3<f64>,
    /// Its error covariance diagonal.
    pub variance: Vector3<f64>,
    /// Whether `a(k)` was estimated (true) or taken as noise (false).
    pub estimated: bool,
}

/// The delayed UMV input-and-state estimator for the model of eq. (1).
#[derive(Clone, Copy, Debug)]
pub struct DelayedInputEstimator {
    model: LinearModel,
    /// Variance per second of an input that cannot be estimated.
    pub fallback_input_variance: f64,
}

fn rows_of(z: &Measurement) -> usize {
    match z.axes {
        ObservedAxes::All => 3,
        ObservedAxes::Horizontal => 2,
    }
}

fn psd_inverse(m: &DMatrix<f64>) -> DMatrix<f64> {
    match m.clone().cholesky() {
        Some(c) => c.inverse(),
        None => m.clone().pseudo_inverse(1e-12).expect("pseudo-inverse"),
    }
}

impl DelayedInputEstimator {
    /// An estimator on `model` (its input treatment is ignored: the input is estimated).
    /// `fallback_input_variance` is per second; a step of `dt` uses `fallback·dt`.
    pub fn new(model: LinearModel, fallback_input_variance: f64) -> Self {
        DelayedInputEstimator {
            model,
            fallback_input_variance,
        }
    }

    /// Run along a track. Returns, for each row from the first measured one on, the state
    /// estimate and the estimate of the input applied after that row.
    pub fn run(&self, rows: &[Observation]) -> Vec<(usize, Gaussian, InputEstimate)> {
        let mut out = Vec::with_capacity(rows.len());
        let Some(first) = rows.iter().position(|r| r.measurement.is_some()) else {
            return out;
        };
        let h = measurement_matrix();
        let f = input_matrix();
        let r3 = self.model.measurement.matrix();
        let z0 = rows[first].measurement.expect("measured");
        let init = crate::filter::kalman::DenseKalman::new(self.model);
        let g0 = crate::filter::kalman::Filter::initiate(&init, &z0);
        let mut mean = DVector::from_column_slice(g0.mean.as_slice());
        let mut p = DMatrix::from_column_slice(6, 6, g0.cov.as_slice());
        let mut c_w = DMatrix::<f64>::zeros(6, 6);
        let mut c_z = DMatrix::<f64>::zeros(6, 3);
        let f_d = DMatrix::from_column_slice(6, 3, f.as_slice());

        for k in first..rows.len() {
            if k + 1 >= rows.len() {
                out.push((
                    k,
                    to_gaussian(&mean, &p),
                    no_input(self.fallback_input_variance),
                ));
                break;
            }
            let dt1 = rows[k + 1].t - rows[k].t;
            let a1 = DMatrix::from_column_slice(6, 6, transition(dt1).as_slice());
            let q1 = self.model.process.matrix(dt1, 0.0);
            let (a2, q2) = if k + 2 < rows.len() {
                let dt2 = rows[k + 2].t - rows[k + 1].t;
                (
                    DMatrix::from_column_slice(6, 6, transition(dt2).as_slice()),
                    self.model.process.matrix(dt2, 0.0),
                )
            } else {
                (DMatrix::identity(6, 6), self.model.process.matrix(1.0, 0.0))
            };

            // Joint covariance of the noise vector.
            let mut sigma = DMatrix::<f64>::zeros(N, N);
            sigma.view_mut((E, E), (6, 6)).copy_from(&p);
            sigma.view_mut((E, W1), (6, 6)).copy_from(&c_w);
            sigma.view_mut((W1, E), (6, 6)).copy_from(&c_w.transpose());
            sigma.view_mut((E, Z1), (6, 3)).copy_from(&c_z);
            sigma.view_mut((Z1, E), (3, 6)).copy_from(&c_z.transpose());
            sigma
                .view_mut((W1, W1), (6, 6))
                .copy_from(&DMatrix::from_column_slice(6, 6, q1.as_slice()));
            sigma
                .view_mut((W2, W2), (6, 6))
                .copy_from(&DMatrix::from_column_slice(6, 6, q2.as_slice()));
            let r_d = DMatrix::from_column_slice(3, 3, r3.as_slice());
            sigma.view_mut((Z1, Z1), (3, 3)).copy_from(&r_d);
            sigma.view_mut((Z2, Z2), (3, 3)).copy_from(&r_d);

            let x_tilde = &a1 * &mean;
            let z1 = rows[k + 1].measurement;
            let z2 = rows.get(k + 2).and_then(|r| r.measurement);

            // ν₁ = H₁ (A₁ e + w(k)) + ζ(k+1).
            let (nu1, l1) = match &z1 {
                Some(z) => {
                    let m = rows_of(z);
                    let h1 = DMatrix::from_fn(m, 6, |i, j| h[(i, j)]);
                    let nu = DVector::from_fn(m, |i, _| z.position[i]) - &h1 * &x_tilde;
                    let mut l = DMatrix::<f64>::zeros(m, N);
                    l.view_mut((0, E), (m, 6)).copy_from(&(&h1 * &a1));
                    l.view_mut((0, W1), (m, 6)).copy_from(&h1);
                    for i in 0..m {
                        l[(i, Z1 + i)] = 1.0;
                    }
                    (Some(nu), Some(l))
                }
                None => (None, None),
            };

            // Input: estimated from ν₂ where z(k+2) exists, else noise of the fallback variance.
            let mut e_a = DMatrix::<f64>::zeros(3, N); // â − a as a map of the noise vector
            let mut a_hat = DVector::<f64>::zeros(3);
            let estimated_axes = z2.as_ref().map_or(0, rows_of);
            // Inputs that cannot be estimated act as noise; their error is â − a = −a.
            for i in estimated_axes..3 {
                sigma[(AI + i, AI + i)] = self.fallback_input_variance * dt1;
                e_a[(i, AI + i)] = -1.0;
            }
            if let Some(z) = &z2 {
                let m = estimated_axes;
                let h2 = DMatrix::from_fn(m, 6, |i, j| h[(i, j)]);
                let h2a2 = &h2 * &a2;
                let f_sel = f_d.columns(0, m).into_owned();
                let g = &h2a2 * &f_sel;
                let mut nu2 = DVector::from_fn(m, |i, _| z.position[i]) - &h2a2 * &x_tilde;
                let mut l2 = DMatrix::<f64>::zeros(m, N);
                l2.view_mut((0, E), (m, 6)).copy_from(&(&h2a2 * &a1));
                l2.view_mut((0, W1), (m, 6)).copy_from(&h2a2);
                l2.view_mut((0, W2), (m, 6)).copy_from(&h2);
                for i in 0..m {
                    l2[(i, Z2 + i)] = 1.0;
                }
                // The unestimated inputs (axes beyond m) act on ν₂ as noise.
                let f_rest = f_d.columns(m, 3 - m).into_owned();
                if m < 3 {
                    l2.view_mut((0, AI + m), (m, 3 - m))
                        .copy_from(&(&h2a2 * &f_rest));
                }
                if let (Some(nu1), Some(l1)) = (&nu1, &l1) {
                    let s11 = l1 * &sigma * l1.transpose();
                    let s21 = &l2 * &sigma * l1.transpose();
                    let proj = &s21 * psd_inverse(&s11);
                    nu2 -= &proj * nu1;
                    l2 -= &proj * l1;
                }
                let s = &l2 * &sigma * l2.transpose();
                let s_inv = psd_inverse(&s);
                let gt_s = g.transpose() * &s_inv;
                let info = &gt_s * &g;
                let m_gain = psd_inverse(&info) * gt_s;
                let est = &m_gain * &nu2;
                let err = &m_gain * &l2;
                for i in 0..m {
                    a_hat[i] = est[i];
                    e_a.row_mut(i).copy_from(&err.row(i));
                }
            }

            // err₀ = x(k+1) − x̃ − F â = A₁ e + w(k) − F (â − a).
            let mut e0 = DMatrix::<f64>::zeros(6, N);
            e0.view_mut((0, E), (6, 6)).copy_from(&a1);
            e0.view_mut((0, W1), (6, 6)).fill_with_identity();
            e0 -= &f_d * &e_a;
            let mut x_new = &x_tilde + &f_d * &a_hat;
            let mut e_new = e0.clone();
            if let (Some(nu1), Some(l1)) = (&nu1, &l1) {
                // a(k) never reaches ν₁ (H F = 0), so this gain keeps the estimate unbiased.
                let s11 = l1 * &sigma * l1.transpose();
                let k_gain = &e0 * &sigma * l1.transpose() * psd_inverse(&s11);
                x_new += &k_gain * nu1;
                e_new -= &k_gain * l1;
            }
            let p_new = &e_new * &sigma * e_new.transpose();
            let p_a = &e_a * &sigma * e_a.transpose();
            out.push((
                k,
                to_gaussian(&mean, &p),
                InputEstimate {
                    input: Vector3::new(a_hat[0], a_hat[1], a_hat[2]),
                    variance: Vector3::new(p_a[(0, 0)], p_a[(1, 1)], p_a[(2, 2)]),
                    estimated: estimated_axes > 0,
                },
            ));
            // Correlations of the new estimate with the noises the next step reuses.
            c_w = e_new.columns(W2, 6) * sigma.view((W2, W2), (6, 6));
            c_z = e_new.columns(Z2, 3) * sigma.view((Z2, Z2), (3, 3));
            mean = x_new;
            p = (&p_new + p_new.transpose()) * 0.5;
        }
        out
    }
}

fn no_input(var: f64) -> InputEstimate {
    InputEstimate {
        input: Vector3::zeros(),
        variance: Vector3::repeat(var),
        estimated: false,
    }
}

fn to_gaussian(mean: &DVector<f64>, p: &DMatrix<f64>) -> Gaussian {
    Gaussian {
        mean: StateVector::from_column_slice(mean.as_slice()),
        cov: crate::model::linear::StateCovariance::from_column_slice(p.as_slice()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, StandardNormal};

    /// Simulate eq. (1) with a constant input, returning truth and observations.
    fn constant_input_track(
        input: [f64; 3],
        steps: usize,
        rate: f64,
        seed: u64,
    ) -> (Vec<StateVector>, Vec<Observation>) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let a = transition(1.0);
        let mut x = StateVector::new(0.0, 0.0, 0.0, 5.0, -3.0, 1.0);
        let mut truth = vec![];
        let mut rows = vec![];
        for k in 0..steps {
            truth.push(x);
            let present = rand::Rng::gen::<f64>(&mut rng) < rate;
            let mut n = || -> f64 { StandardNormal.sample(&mut rng) };
            let m = Measurement::full(x[0] + n(), x[1] + n(), x[2] + n());
            rows.push(Observation {
                t: k as f64,
                measurement: present.then_some(m),
            });
            let mut next = a * x;
            for i in 0..3 {
                next[i + 3] += input[i];
                next[i] += n();
                next[i + 3] += n();
            }
            x = next;
        }
        (truth, rows)
    }

    /// Unbiasedness: with a large constant input the mean input estimate is the input, and the
    /// mean state error is zero, within 5 standard errors (over estimated steps).
    #[test]
    fn input_and_state_estimates_are_unbiased() {
        let input = [2.0, -1.5, 0.5];
        let est = DelayedInputEstimator::new(LinearModel::paper(0.0), 100.0);
        let mut sum = Vector3::zeros();
        let mut sum_sq = Vector3::zeros();
        let mut count = 0.0;
        let mut pos_err = Vector3::zeros();
        let mut pos_err_sq = Vector3::zeros();
        for seed in 0..40 {
            let rate = if seed % 2 == 0 { 1.0 } else { 0.7 };
            let (truth, rows) = constant_input_track(input, 60, rate, seed);
            for (k, g, a) in est.run(&rows) {
                if a.estimated && k > 2 {
                    sum += a.input;
                    sum_sq += a.input.component_mul(&a.input);
                    let e = g.mean.fixed_rows::<3>(0) - truth[k].fixed_rows::<3>(0);
                    pos_err += e;
                    pos_err_sq += e.component_mul(&e);
                    count += 1.0;
                }
            }
        }
        for i in 0..3 {
            let mean = sum[i] / count;
            let sd = (sum_sq[i] / count - mean * mean).sqrt();
            // Successive estimates are correlated; 5 SE on the iid bound times 3 for that.
            assert!(
                (mean - input[i]).abs() < 15.0 * sd / count.sqrt(),
                "axis {i}: mean input {mean}, sd {sd}"
            );
            let em = pos_err[i] / count;
            let esd = (pos_err_sq[i] / count - em * em).sqrt();
            assert!(em.abs() < 15.0 * esd / count.sqrt(), "axis {i}: bias {em}");
        }
    }

    /// With every observation present, the reported input variance matches the empirical
    /// error variance (within 20%; the sampling error of a variance from ~1100 errors with
    /// lag-one correlation is about 6%). With missing rows the fallback variance makes the
    /// report conservative by design, so that case is not tested for equality.
    #[test]
    fn reported_input_variance_is_honest() {
        let input = [1.0, 0.0, -1.0];
        let est = DelayedInputEstimator::new(LinearModel::paper(0.0), 100.0);
        let (mut sq, mut reported, mut n) = (0.0, 0.0, 0.0);
        for seed in 100..120 {
            let (_, rows) = constant_input_track(input, 60, 1.0, seed);
            for (k, _, a) in est.run(&rows) {
                if a.estimated && k > 2 {
                    sq += (a.input[0] - input[0]).powi(2);
                    reported += a.variance[0];
                    n += 1.0;
                }
            }
        }
        let ratio = sq / reported;
        assert!((0.8..1.25).contains(&ratio), "empirical/reported = {ratio}");
        assert!(n > 1000.0);
    }
}
