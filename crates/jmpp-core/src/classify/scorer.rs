//! Step 3 of the paper's section IV: the class of an object from its motion.
//!
//! Every classifier is a [`ClassScorer`]: it gives `ln p(evidence | class c)` for each class of
//! a [`ClassLibrary`], and [`posterior`] turns that into `P(c | evidence)` with the paper's
//! uniform `P(c) = 1/C` (eq. 7) in log space. Three scorers:
//!
//! * [`ProfileBayes`] — the paper's eqs. (7)–(8): `P(Θ̂ | Ψ_c)` of the EM point estimate under
//!   the Beta, Gamma and Normal priors of eq. (4).
//! * [`MarginalLikelihood`] — the class-marginal likelihood of the whole acceleration sequence,
//!   `p(â | Ψ_c) = ∫ p(â | Θ) p(Θ | Ψ_c) dΘ`, by Monte Carlo over draws `Θ ~ P(Θ | Ψ_c)` (common
//!   random numbers: the same draws for every object). It uses every sample instead of a point
//!   estimate, so a noisy channel weighs only as much as it informs. Monte Carlo rather than
//!   Laplace because the integrand is multimodal in λ (pulse versus noise), and rather than
//!   quadrature because each channel is 3-dimensional; 400 draws per channel and class keep the
//!   Monte Carlo error of the log-likelihood differences well below their size (the notes).
//! * [`Qda`] — quadratic discriminant analysis on transformed EM profiles
//!   `(logit λ̂, μ̂, ln σ̂²)` per channel, trained on objects simulated from the library's own
//!   `Ψ_c` (never on the objects it classifies).

use crate::model::mobility::{ChannelPrior, ChannelProfile, ClassPrior, GammaParameterisation};
use crate::profile::acceleration::{noise_variances, AccelerationSeries, EstimationNoise};
use crate::profile::fit::{excess_log_likelihood, fit_channel, log_add, ChannelFit, FitOptions};
use nalgebra::{DMatrix, DVector};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use statrs::function::beta::ln_beta;
use statrs::function::gamma::ln_gamma;

/// The three input channels.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Channel {
    /// Speed change.
    Speed,
    /// Heading change.
    Heading,
    /// Vertical speed change.
    Vertical,
}

impl Channel {
    /// All channels in order.
    pub const ALL: [Channel; 3] = [Channel::Speed, Channel::Heading, Channel::Vertical];

    /// Index 0..3.
    pub fn index(self) -> usize {
        self as usize
    }

    /// This channel's prior in a class.
    pub fn prior(self, c: &ClassPrior) -> &ChannelPrior {
        match self {
            Channel::Speed => &c.speed,
            Channel::Heading => &c.heading,
            Channel::Vertical => &c.vertical,
        }
    }
}

/// The known classes: names and hyper-parameters `Ψ_c`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ClassLibrary {
    /// Class names.
    pub names: Vec<String>,
    /// Hyper-parameters per class.
    pub priors: Vec<ClassPrior>,
    /// Reading of the Gamma prior.
    pub gamma: GammaParameterisation,
}

impl ClassLibrary {
    /// The classes of a scenario.
    pub fn from_scenario(s: &crate::sim::simulation::Scenario) -> Self {
        ClassLibrary {
            names: s.classes.iter().map(|c| c.name.clone()).collect(),
            priors: s.classes.iter().map(|c| c.prior).collect(),
            gamma: s.gamma,
        }
    }

    /// Number of classes.
    pub fn len(&self) -> usize {
        self.priors.len()
    }

    /// Whether there are no classes.
    pub fn is_empty(&self) -> bool {
        self.priors.is_empty()
    }
}

/// What a classifier sees of one object: its acceleration series, the noise variance of every
/// sample, and the EM fit of every channel.
#[derive(Clone, Debug)]
pub struct ObjectEvidence {
    /// The series.
    pub series: AccelerationSeries,
    /// Noise variance per sample, per channel.
    pub noise: [Vec<f64>; 3],
    /// EM fit per channel (`None` when too short).
    pub fits: [Option<ChannelFit>; 3],
}

impl ObjectEvidence {
    /// Samples of one channel.
    pub fn samples(&self, c: Channel) -> &[f64] {
        match c {
            Channel::Speed => &self.series.speed,
            Channel::Heading => &self.series.heading,
            Channel::Vertical => &self.series.vertical,
        }
    }
}

/// Noise variances per sample and EM fits for a series (Step 2 output to Step 3 input).
pub fn object_evidence(
    series: AccelerationSeries,
    noise: &EstimationNoise,
    options: &FitOptions,
) -> ObjectEvidence {
    let [speed, heading, vertical] = noise_variances(&series, noise);
    let fits = [
        fit_channel(&series.speed, &speed, options),
        fit_channel(&series.heading, &heading, options),
        fit_channel(&series.vertical, &vertical, options),
    ];
    ObjectEvidence {
        series,
        noise: [speed, heading, vertical],
        fits,
    }
}

/// A stage-swappable classifier.
pub trait ClassScorer: Send + Sync {
    /// `ln p(evidence | c)` for every class of the library (up to a common constant).
    fn log_likelihoods(&self, object: &ObjectEvidence) -> Vec<f64>;
}

/// `P(c | evidence)` from log-likelihoods with the uniform prior `P(c) = 1/C`.
pub fn posterior(log_likelihoods: &[f64]) -> Vec<f64> {
    let max = log_likelihoods
        .iter()
        .copied()
        .fold(f64::NEG_INFINITY, f64::max);
    if !max.is_finite() {
        return vec![1.0 / log_likelihoods.len() as f64; log_likelihoods.len()];
    }
    let w: Vec<f64> = log_likelihoods.iter().map(|l| (l - max).exp()).collect();
    let s: f64 = w.iter().sum();
    w.into_iter().map(|x| x / s).collect()
}

/// The most probable class (eq. 8).
pub fn argmax(values: &[f64]) -> usize {
    values
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(b.1))
        .map_or(0, |(i, _)| i)
}

/// `ln P(λ, μ, σ² | Ψ)` of eq. (4) with the prior on the precision τ = 1/σ² (no Jacobian:
/// it is the same for every class).
pub fn ln_profile_prior(
    p: &ChannelProfile,
    prior: &ChannelPrior,
    gamma: GammaParameterisation,
) -> f64 {
    let (a, b) = (prior.beta[0], prior.beta[1]);
    let lam = p.rate;
    let ln_beta_pdf = (a - 1.0) * lam.ln() + (b - 1.0) * (1.0 - lam).ln() - ln_beta(a, b);
    let shape = prior.gamma[0];
    let scale = gamma.scale(prior.gamma[1]);
    let tau = 1.0 / p.variance;
    let ln_gamma_pdf =
        (shape - 1.0) * tau.ln() - tau / scale - shape * scale.ln() - ln_gamma(shape);
    let var_mu = p.variance / prior.shrinkage;
    let d = p.mean - prior.mean;
    let ln_normal_pdf = -0.5 * ((std::f64::consts::TAU * var_mu).ln() + d * d / var_mu);
    ln_beta_pdf + ln_gamma_pdf + ln_normal_pdf
}

/// The paper's classifier, eqs. (7)–(8), on the chosen channels.
#[derive(Clone, Debug)]
pub struct ProfileBayes {
    /// The classes.
    pub library: ClassLibrary,
    /// Channels used.
    pub channels: Vec<Channel>,
}

impl ClassScorer for ProfileBayes {
    fn log_likelihoods(&self, object: &ObjectEvidence) -> Vec<f64> {
        self.library
            .priors
            .iter()
            .map(|prior| {
                self.channels
                    .iter()
                    .filter_map(|&ch| {
                        object.fits[ch.index()].map(|f| {
                            ln_profile_prior(&f.profile, ch.prior(prior), self.library.gamma)
                        })
                    })
                    .sum()
            })
            .collect()
    }
}

/// The class-marginal likelihood of the acceleration sequence, by Monte Carlo.
#[derive(Clone, Debug)]
pub struct MarginalLikelihood {
    /// Channels used.
    pub channels: Vec<Channel>,
    /// `draws[class][channel]`: the Monte Carlo draws of that channel's profile.
    draws: Vec<[Vec<ChannelProfile>; 3]>,
}

impl MarginalLikelihood {
    /// Draw `draws` profiles per class and channel from the library's priors (seeded).
    pub fn new(library: &ClassLibrary, channels: Vec<Channel>, draws: usize, seed: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let draws = library
            .priors
            .iter()
            .map(|prior| {
                Channel::ALL.map(|ch| {
                    (0..draws)
                        .map(|_| {
                            let mut p = ch.prior(prior).sample(library.gamma, &mut rng);
                            p.rate = p.rate.clamp(1e-12, 1.0 - 1e-12);
                            p
                        })
                        .collect()
                })
            })
            .collect();
        MarginalLikelihood { channels, draws }
    }
}

/// `ln p(a | Θ_m)` for every draw `Θ_m` (less a constant of the data), one channel.
pub fn draw_log_likelihoods(a: &[f64], noise: &[f64], draws: &[ChannelProfile]) -> Vec<f64> {
    let half_sq: Vec<f64> = a
        .iter()
        .zip(noise)
        .map(|(&x, &n)| x * x / (2.0 * n))
        .collect();
    let homoscedastic = noise.windows(2).all(|w| w[0] == w[1]);
    draws
        .iter()
        .map(|p| excess_log_likelihood(a, noise, &half_sq, homoscedastic, p))
        .collect()
}

/// `ln ∫ p(a | Θ) dP(Θ)` over equally weighted draws, for one channel (less a constant of the
/// data common to every class).
fn ln_marginal(a: &[f64], noise: &[f64], draws: &[ChannelProfile]) -> f64 {
    let acc = draw_log_likelihoods(a, noise, draws)
        .into_iter()
        .fold(f64::NEG_INFINITY, log_add);
    acc - (draws.len() as f64).ln()
}

impl ClassScorer for MarginalLikelihood {
    fn log_likelihoods(&self, object: &ObjectEvidence) -> Vec<f64> {
        self.draws
            .iter()
            .map(|per_channel| {
                self.channels
                    .iter()
                    .map(|&ch| {
                        ln_marginal(
                            object.samples(ch),
                            &object.noise[ch.index()],
                            &per_channel[ch.index()],
                        )
                    })
                    .sum()
            })
            .collect()
    }
}

/// A product of experts: the sum of several scorers' log-likelihoods. When the experts look at
/// the same data this counts it more than once, so the posterior is overconfident; its argmax
/// is still a sound decision rule when the experts err on different objects.
pub struct ProductOfExperts(pub Vec<Box<dyn ClassScorer>>);

impl ClassScorer for ProductOfExperts {
    fn log_likelihoods(&self, object: &ObjectEvidence) -> Vec<f64> {
        let mut total: Vec<f64> = Vec::new();
        for expert in &self.0 {
            let l = expert.log_likelihoods(object);
            if total.is_empty() {
                total = l;
            } else {
                total.iter_mut().zip(l).for_each(|(t, x)| *t += x);
            }
        }
        total
    }
}

/// Features of the EM profiles: `(logit λ̂, μ̂, ln σ̂²)` per channel.
pub fn profile_features(object: &ObjectEvidence, channels: &[Channel]) -> Option<Vec<f64>> {
    let mut f = Vec::with_capacity(3 * channels.len());
    for ch in channels {
        let fit = object.fits[ch.index()]?;
        let p = fit.profile;
        f.push((p.rate / (1.0 - p.rate)).ln());
        f.push(p.mean);
        f.push(p.variance.ln());
    }
    Some(f)
}

/// Gaussian class-conditional densities of feature vectors (the model of quadratic
/// discriminant analysis; Hastie, Tibshirani & Friedman 2009, sec. 4.3).
#[derive(Clone, Debug)]
pub struct GaussianDiscriminant {
    means: Vec<DVector<f64>>,
    /// Inverse covariances and `ln det` per class.
    precisions: Vec<(DMatrix<f64>, f64)>,
}

impl GaussianDiscriminant {
    /// Fit class means and covariances on labelled feature vectors (`labels[i]` in `0..C`, all
    /// vectors of one length). Covariances are shrunk by 1% towards their diagonal, which keeps
    /// them invertible with ~100 objects per class and 9 features.
    pub fn fit(features: &[Vec<f64>], labels: &[usize], classes: usize) -> Self {
        let d = features.first().map_or(0, Vec::len);
        let mut means = Vec::new();
        let mut precisions = Vec::new();
        for c in 0..classes {
            let feats: Vec<DVector<f64>> = features
                .iter()
                .zip(labels)
                .filter(|(_, &l)| l == c)
                .map(|(f, _)| DVector::from_column_slice(f))
                .collect();
            let n = feats.len().max(1) as f64;
            let mean = feats.iter().fold(DVector::zeros(d), |acc, f| acc + f) / n;
            let mut cov = feats.iter().fold(DMatrix::zeros(d, d), |acc, f| {
                let e = f - &mean;
                acc + &e * e.transpose()
            }) / (n - 1.0).max(1.0);
            let diag = DMatrix::from_diagonal(&cov.diagonal());
            cov = cov * 0.99 + diag * 0.01 + DMatrix::identity(d, d) * 1e-9;
            let chol = cov
                .cholesky()
                .expect("shrunk covariance is positive definite");
            let ln_det = 2.0 * chol.l().diagonal().iter().map(|x| x.ln()).sum::<f64>();
            precisions.push((chol.inverse(), ln_det));
            means.push(mean);
        }
        GaussianDiscriminant { means, precisions }
    }

    /// `ln p(f | c)` for every class, less `d/2 · ln 2π`.
    pub fn log_likelihoods(&self, f: &[f64]) -> Vec<f64> {
        let f = DVector::from_column_slice(f);
        self.means
            .iter()
            .zip(&self.precisions)
            .map(|(m, (p, ln_det))| {
                let e = &f - m;
                -0.5 * (ln_det + (e.transpose() * p * &e)[(0, 0)])
            })
            .collect()
    }
}

/// Quadratic discriminant analysis on [`profile_features`].
#[derive(Clone, Debug)]
pub struct Qda {
    /// Channels used.
    pub channels: Vec<Channel>,
    model: GaussianDiscriminant,
}

impl Qda {
    /// Fit on labelled training objects (`labels[i]` in `0..C`); objects without a fit on
    /// every channel are left out.
    pub fn train(
        objects: &[ObjectEvidence],
        labels: &[usize],
        classes: usize,
        channels: Vec<Channel>,
    ) -> Self {
        let (features, labels): (Vec<Vec<f64>>, Vec<usize>) = objects
            .iter()
            .zip(labels)
            .filter_map(|(o, &l)| profile_features(o, &channels).map(|f| (f, l)))
            .unzip();
        Qda {
            model: GaussianDiscriminant::fit(&features, &labels, classes),
            channels,
        }
    }
}

impl ClassScorer for Qda {
    fn log_likelihoods(&self, object: &ObjectEvidence) -> Vec<f64> {
        match profile_features(object, &self.channels) {
            Some(f) => self.model.log_likelihoods(&f),
            None => vec![0.0; self.model.means.len()],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::mobility::table1_classes;

    #[test]
    fn posterior_sums_to_one_and_survives_huge_logs() {
        let p = posterior(&[-1e6, -1e6 + 2.0, -1e300]);
        assert!((p.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        assert!(p[1] > p[0] && p[2] == 0.0);
        assert_eq!(argmax(&p), 1);
    }

    /// The true profile's own class scores best under eq. (8) for typical draws of each class.
    #[test]
    fn prior_density_prefers_the_generating_class_on_average() {
        let classes = table1_classes();
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let mut correct = 0;
        let n = 300;
        for (c, prior) in classes.iter().enumerate() {
            for _ in 0..n {
                let p = prior
                    .heading
                    .sample(GammaParameterisation::ShapeScale, &mut rng);
                let scores: Vec<f64> = classes
                    .iter()
                    .map(|q| ln_profile_prior(&p, &q.heading, GammaParameterisation::ShapeScale))
                    .collect();
                correct += usize::from(argmax(&scores) == c);
            }
        }
        // With the true Θ the notes' upper bound is 1.00; allow a few overlaps of the priors.
        assert!(correct as f64 / (3 * n) as f64 > 0.97, "{correct}");
    }
}
