//! Fig. 10: learning the classes' hyper-parameters online. The scenario (Table 1 unless
//! `--scenario` says otherwise) is fed to the online profiler
//! ([`jmpp_core::profile::online::OnlineProfiler`]) one time step at a time, every track interleaved;
//! each track is cut into segments of `L` points and its running profile updated by eq. (9)
//! from the newest segment alone, and, beside it, its running grid likelihood per channel
//! (the sum of its segments' log-likelihoods of `(logit λ, ln σ²)`, with the pulse mean μ as a
//! third axis: [`jmpp_core::profile::pulse_mean`]). After every segment round
//! the objects are grouped into classes again and each class's Ψ_c refitted on its members;
//! the figure is the MSE ratio `|Ψ − Ψ'|² / |Ψ|²` of the learned against the true
//! hyper-parameters against the number of segments received, for several `L`.
//!
//! **The classes** (`--classes-by`). `recognizer` (the default): the running point profiles
//! re-clustered by [`jmpp_core::discover::recognition::Recognizer`] (plain BIC, C(1) = 3, ΔC = 3).
//! `mixture`: Fig. 11's class-prior mixture ([`jmpp_core::discover::class_mixture`]) on the running
//! heading grid likelihoods, fitted by EM from the last round's classes (the first round from
//! a split of the posterior means into C(1) = 3 groups), then one birth test with the fitted
//! classes held. `membership_ari` scores either against the true classes.
//!
//! **The refit** (`--refit`). `marginal` (the default): each channel's whole prior, Beta,
//! Gamma, class mean μ_c and shrinkage n, by marginal likelihood of the members' mean-aware
//! grid likelihoods ([`jmpp_core::discover::mean_prior_fit::fit_channel_prior`], heading
//! changes under the projected normal law; EM from the same class's fit of the round before).
//! `profiles`: everything by maximum likelihood on the point profiles
//! ([`jmpp_core::discover::hyper_fit::fit_class_prior`]), the paper's wording.
//!
//! **Ψ, the vector.** Per class and channel `(a, b)` of the Beta prior, `(α, β)` of the Gamma
//! prior, the class mean `μ_c` and the shrinkage `n`: 6 × 3 channels × 3 classes = 54 numbers.
//! Learned classes are matched to the true ones by the Hungarian method on `|Ψ_c − Ψ'_c'|²`;
//! a true class with no learned match contributes `|Ψ_c|²` (as if learned as zero), a learned
//! class with no true match adds nothing (the clustering's error shows in the classes count).
//!
//! **Beside it, three references:**
//! - `mse_ratio_true_membership`: the same refit with the true memberships (the error of the
//!   profiles and of the refit alone);
//! - `mse_ratio_true_profiles`: Ψ refitted by maximum likelihood on each class's **true**
//!   profiles Θ_i (the same at every segment count), the sampling error of Ψ itself with this
//!   many objects per class;
//! - `mse_ratio_true_states`: the marginal refit, true memberships, on the changes of the
//!   **true** states (no tracking error; only the simulator's process noise, whose variance
//!   the fit is told), segment by segment: what the trajectories themselves say about Ψ.
//!
//! **Identified components.** Every fitted channel prior is judged by the data alone
//! ([`jmpp_core::discover::mean_prior_fit::identification`]: identified when, to second order,
//! the members' profile log-likelihood falls by 1.92 nats before any of its six parameters
//! doubles or halves). `mse_ratio_identified` is the learned ratio over the identified channel
//! priors of the matched classes only (mean over the seeds with at least one),
//! `identified_priors` their number (of 9, mean over all seeds);
//! `mse_ratio_true_states_identified` the same for the true-states fit.
//!
//! At the last segment the JSON's `components` give, per class and channel, the truth, the
//! true-states fit, the true-membership fit, and `ln_likelihood_gap`, the true states' log
//! marginal likelihood under the true-states fit minus under the truth: a gap near 0 with
//! numbers far apart means the data cannot tell the two priors apart (docs/REPRODUCING.md).

use clap::Args;
use jmpp_args::model::ModelArgs;
use jmpp_args::output::{create_dir, create_file, print_json, progress, Format};
use jmpp_core::discover::class_mixture::{
    birth_test, fit_mixture, ln_mixture_density, MixtureClass, Population,
};
use jmpp_core::discover::hyper_fit::fit_class_prior;
use jmpp_core::discover::mean_prior_fit::{
    fit_channel_prior, identification, ln_marginal_likelihood, MeanPopulation, MAX_ITERATIONS,
};
use jmpp_core::discover::recognition::{
    match_identities, natural_features, score_counts, Criterion, RecognitionSettings, Recognizer,
};
use jmpp_core::eval::cluster_agreement::adjusted_rand_index;
use jmpp_core::filter::kalman::Gaussian;
use jmpp_core::filter::tracking::predictor_for;
use jmpp_core::model::linear::LinearModel;
use jmpp_core::model::mobility::GammaParameterisation;
use jmpp_core::model::mobility::{ChannelPrior, ClassPrior, MotionProfile};
use jmpp_core::numeric::kmeans::dist2;
use jmpp_core::profile::acceleration::{
    extract, noise_variances, AccelerationSeries, EstimationNoise,
};
use jmpp_core::profile::fit::FitOptions;
use jmpp_core::profile::online::{OnlineProfiler, OnlineSettings};
use jmpp_core::profile::posterior::{GridLikelihood, SampleDensity};
use jmpp_core::profile::pulse_mean::{accumulate_mean_grids, MeanGridLikelihood};
use jmpp_core::sim::calibration::calibrate;
use jmpp_core::sim::simulation::{simulate, Scenario};
use jmpp_plot::{line_chart, Chart, Series, Style};
use rayon::prelude::*;
use std::collections::HashMap;
use std::io::Write;

/// Arguments of `jmpp reproduce fig10`.
#[derive(Args, Debug)]
pub struct Fig10Args {
    #[command(flatten)]
    pub seeds: crate::SeedArgs,
    /// Segment lengths L (points per segment).
    #[arg(long, value_delimiter = ',', default_value = "20,40,80")]
    pub segment_lengths: Vec<usize>,
    /// Segments per track.
    #[arg(long, default_value_t = 15)]
    pub segments: usize,
    /// The scenario: `paper` (Table 1, the paper's noises) or a scenario TOML file (`jmpp
    /// simulate --print-scenario` gives a template). Its `steps` are replaced by
    /// `L × segments + 1`.
    #[arg(long, default_value = "paper")]
    pub scenario: String,
    /// Channels whose hyper-parameters make up Ψ (the paper: all).
    #[arg(long, value_delimiter = ',', default_value = "speed,heading,vertical")]
    pub channels: Vec<ChannelArg>,
    /// How each class's prior is refitted: by marginal likelihood of its members' data
    /// (`marginal`, μ_c and n included), or by maximum likelihood on their point profiles
    /// (`profiles`, the paper's wording).
    #[arg(long, value_enum, default_value_t = RefitArg::Marginal)]
    pub refit: RefitArg,
    /// How the objects are grouped into classes each round: by the recognizer on the running
    /// point profiles (`recognizer`, BIC over Gaussian mixtures), or by the class-prior
    /// mixture on the running heading grid likelihoods (`mixture`, Fig. 11's model, refitted
    /// every round from the last round's classes, with one birth test a round; needs `--refit
    /// marginal`): it finds the 3 classes with a higher agreement, but its misassigned
    /// objects make the Ψ refit worse (docs/REPRODUCING.md).
    #[arg(long, value_enum, default_value_t = ClassesBy::Recognizer)]
    pub classes_by: ClassesBy,
    #[command(flatten)]
    pub output: crate::OutputArgs,
    #[command(flatten)]
    pub model: ModelArgs,
}

/// A channel of Ψ.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ChannelArg {
    Speed,
    Heading,
    Vertical,
}

impl ChannelArg {
    fn prior(self, p: &ClassPrior) -> &ChannelPrior {
        match self {
            ChannelArg::Speed => &p.speed,
            ChannelArg::Heading => &p.heading,
            ChannelArg::Vertical => &p.vertical,
        }
    }
}

/// How a class's hyper-parameters are refitted.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum RefitArg {
    /// Type-II maximum likelihood of the whole channel prior (μ_c and n included) on the
    /// members' running mean-aware grid likelihoods
    /// (`jmpp_core::discover::mean_prior_fit::fit_channel_prior`).
    Marginal,
    /// Maximum likelihood on the members' running point profiles
    /// (`jmpp_core::discover::hyper_fit::fit_class_prior`).
    Profiles,
}

/// How objects are grouped into classes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ClassesBy {
    /// [`Recognizer`] on the running point profiles.
    Recognizer,
    /// The class-prior mixture on the running heading grid likelihoods.
    Mixture,
}

/// The class-prior mixture's grouping of one round: EM from `previous` (or, at the first
/// round, from a split of the objects' posterior means into `initial` groups), then one birth
/// test with the fitted classes held; a born class is then refitted with the rest. Returns
/// each object's class.
fn mixture_classes(
    pop: &Population,
    start: &[Vec<f64>],
    previous: Option<&[usize]>,
    initial: usize,
    gamma: GammaParameterisation,
    seed: u64,
) -> Vec<usize> {
    let labels = match previous {
        Some(p) if p.len() == pop.len() => p.to_vec(),
        _ => score_counts(start, initial..=initial, Criterion::BicWithBackground, seed)
            .pop()
            .map(|(_, c)| c.assignment)
            .filter(|a| a.len() == pop.len())
            .unwrap_or_else(|| vec![0; pop.len()]),
    };
    let k = labels.iter().max().map_or(1, |m| m + 1);
    let fit = fit_mixture(pop, &labels, k, gamma);
    let known = ln_mixture_density(pop, &fit.classes, gamma);
    match birth_test(pop, &known, gamma) {
        Some(b) if b.born => {
            let extra = ln_mixture_density(
                pop,
                &[MixtureClass {
                    prior: b.class.prior,
                    weight: 1.0,
                }],
                gamma,
            );
            let pi = b.class.weight;
            let labels: Vec<usize> = fit
                .assignment
                .iter()
                .zip(known.iter().zip(&extra))
                .map(|(&a, (&kn, &ex))| {
                    if pi.ln() + ex > (1.0 - pi).ln() + kn {
                        fit.classes.len()
                    } else {
                        a
                    }
                })
                .collect();
            fit_mixture(pop, &labels, fit.classes.len() + 1, gamma).assignment
        }
        _ => fit.assignment,
    }
}

/// One point of the figure, for one seed.
#[derive(Clone, Copy, Debug)]
pub struct Fig10Row {
    pub segment_length: usize,
    pub segments: usize,
    pub mse_ratio: f64,
    pub mse_ratio_true_membership: f64,
    pub mse_ratio_true_profiles: f64,
    pub mse_ratio_true_states: f64,
    /// The learned ratio over the identified channel priors only ([`mse_ratio_identified`]).
    pub mse_ratio_identified: (f64, usize),
    /// The true-states ratio over its identified channel priors only.
    pub mse_ratio_true_states_identified: (f64, usize),
    pub classes_found: usize,
    /// Adjusted Rand index of the round's classes against the true ones.
    pub membership_ari: f64,
}

/// What one segment length and seed give: the curve, and at the last segment the
/// per-class, per-channel breakdown.
#[derive(Clone, Debug)]
pub struct Fig10Run {
    pub rows: Vec<Fig10Row>,
    pub components: Vec<Component>,
}

/// One class's prior on one channel after the last segment: the truth, the marginal fit on
/// the true states, the refit with the true memberships, and how far apart the truth and the
/// true-states fit are in the data's eyes: `ln L(fit) − ln L(truth)`, the log marginal
/// likelihood of the true states' mean-aware grid likelihoods under each. A gap of a few
/// nats means the data cannot tell the two priors apart, however far apart their numbers are.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Component {
    pub seed: u64,
    pub segment_length: usize,
    pub class: usize,
    pub channel: &'static str,
    /// `[a, b, α, β, μ_c, n]`.
    pub truth: [f64; 6],
    /// The true-states fit.
    pub true_states: [f64; 6],
    pub true_membership: [f64; 6],
    pub ln_likelihood_gap: f64,
    /// Whether the true states identify the true-states fit (the data-only rule of
    /// [`jmpp_core::discover::mean_prior_fit::identification`]).
    pub identified: bool,
}

/// The channels by name.
const CHANNELS: [(&str, ChannelArg); 3] = [
    ("speed", ChannelArg::Speed),
    ("heading", ChannelArg::Heading),
    ("vertical", ChannelArg::Vertical),
];

/// The 6 numbers of one channel's prior.
fn channel_vector(p: &ChannelPrior) -> [f64; 6] {
    [
        p.beta[0],
        p.beta[1],
        p.gamma[0],
        p.gamma[1],
        p.mean,
        p.shrinkage,
    ]
}

/// Ψ_c as 6 numbers per channel of `channels`.
pub fn psi_vector(p: &ClassPrior, channels: &[ChannelArg]) -> Vec<f64> {
    channels
        .iter()
        .flat_map(|c| channel_vector(c.prior(p)))
        .collect()
}

/// The learned classes' priors.
fn priors(refits: &[Refit]) -> Vec<ClassPrior> {
    refits.iter().map(|r| r.prior).collect()
}

/// [`mse_ratio`] over the identified channel priors only: learned classes matched to true
/// ones as there, and of each matched pair only the channels whose learned prior the data
/// identify ([`identification`]) counted, in both the error and `|Ψ|²`; with the number of
/// channel priors counted (NaN when none is).
pub fn mse_ratio_identified(
    truth: &[ClassPrior],
    learned: &[Refit],
    channels: &[ChannelArg],
    gamma: GammaParameterisation,
) -> (f64, usize) {
    let t: Vec<Vec<f64>> = truth.iter().map(|p| psi_vector(p, channels)).collect();
    let l: Vec<Vec<f64>> = learned
        .iter()
        .map(|r| psi_vector(&r.prior, channels))
        .collect();
    let (mut err, mut norm, mut counted) = (0.0, 0.0, 0);
    for (j, i) in match_identities(&l, &t).into_iter().enumerate() {
        let Some(i) = i else { continue };
        for ch in channels {
            let k = CHANNELS.iter().position(|(_, c)| c == ch).unwrap_or(0);
            if !learned[j].identified(k, gamma) {
                continue;
            }
            let (a, b) = (
                channel_vector(ch.prior(&learned[j].prior)),
                channel_vector(ch.prior(&truth[i])),
            );
            err += dist2(&a, &b);
            norm += b.iter().map(|x| x * x).sum::<f64>();
            counted += 1;
        }
    }
    (if counted == 0 { f64::NAN } else { err / norm }, counted)
}

/// `|Ψ − Ψ'|² / |Ψ|²` with learned classes matched to true ones by the Hungarian method (the
/// recognizer's identity rule, [`match_identities`]); a true class that no learned one matches
/// counts in full.
pub fn mse_ratio(truth: &[ClassPrior], learned: &[ClassPrior], channels: &[ChannelArg]) -> f64 {
    let t: Vec<Vec<f64>> = truth.iter().map(|p| psi_vector(p, channels)).collect();
    let l: Vec<Vec<f64>> = learned.iter().map(|p| psi_vector(p, channels)).collect();
    let squared = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>();
    let mut matched = vec![false; t.len()];
    let mut err = 0.0;
    for (j, i) in match_identities(&l, &t).into_iter().enumerate() {
        if let Some(i) = i {
            err += dist2(&l[j], &t[i]);
            matched[i] = true;
        }
    }
    for (v, m) in t.iter().zip(&matched) {
        if !m {
            err += squared(v);
        }
    }
    err / t.iter().map(|v| squared(v)).sum::<f64>()
}

/// The noise in the changes of the **true** velocities: the simulator's process noise alone
/// (variance `q_v` per axis per step, so `q_v / dt²` on a change per second, and `/ v²` on a
/// heading change at speed `v`, capped below a speed of `√q_v`).
fn process_noise_only(scenario: &Scenario) -> EstimationNoise {
    let v = scenario.process_noise_velocity / (scenario.dt * scenario.dt);
    EstimationNoise {
        speed: v,
        heading_coefficient: v,
        vertical: v,
        min_speed: scenario.process_noise_velocity.sqrt(),
    }
}

/// Per channel, one [`MeanPopulation`] of the given objects' mean-aware grids.
fn populations<'a>(
    grids: impl Iterator<Item = [&'a MeanGridLikelihood; 3]>,
) -> [MeanPopulation; 3] {
    let mut pops = [
        MeanPopulation::new(),
        MeanPopulation::new(),
        MeanPopulation::new(),
    ];
    for g in grids {
        for (p, g) in pops.iter_mut().zip(g) {
            p.push(g);
        }
    }
    pops
}

/// EM iterations of a refit started from the round before's fit, at most.
const ONLINE_ITERATIONS: usize = 5;

/// A class prior refitted by marginal likelihood, with the members' data it was fitted to
/// (to judge its identification where it is needed).
#[derive(Clone, Debug)]
pub struct Refit {
    pub prior: ClassPrior,
    /// Per channel (speed, heading, vertical), whether it was fitted (not `fallback`'s).
    pub fitted: [bool; 3],
    pops: Option<[MeanPopulation; 3]>,
}

impl Refit {
    /// A prior that was not refitted by marginal likelihood.
    fn unfitted(prior: ClassPrior) -> Self {
        Refit {
            prior,
            fitted: [false; 3],
            pops: None,
        }
    }

    /// Whether the members' data identify channel `k`'s fit ([`identification`]).
    fn identified(&self, k: usize, gamma: GammaParameterisation) -> bool {
        let prior = [self.prior.speed, self.prior.heading, self.prior.vertical][k];
        self.fitted[k]
            && self
                .pops
                .as_ref()
                .is_some_and(|p| identification(&p[k], &prior, gamma).identified)
    }
}

/// `fallback` with each channel's prior, μ_c and n included, refitted by marginal likelihood
/// on `pops` ([`fit_channel_prior`]); a channel with no fit keeps `fallback`'s.
///
/// EM starts from `start` (the same class's fit of the round before, or for a class new this
/// round its members' point-profile fit) and then runs at most [`ONLINE_ITERATIONS`]
/// iterations: EM goes on next round where it stopped. Without a start (the true states'
/// first round) it starts from a flat prior and runs to convergence.
fn marginal_prior(
    pops: [MeanPopulation; 3],
    fallback: ClassPrior,
    start: Option<&ClassPrior>,
    gamma: GammaParameterisation,
) -> Refit {
    let mut p = fallback;
    let mut fitted = [false; 3];
    let starts = start.map(|s| [s.speed, s.heading, s.vertical]);
    for (k, ((channel, pop), f)) in [&mut p.speed, &mut p.heading, &mut p.vertical]
        .into_iter()
        .zip(&pops)
        .zip(&mut fitted)
        .enumerate()
    {
        let start = starts.map(|s| s[k]);
        let iterations = if start.is_some() {
            ONLINE_ITERATIONS
        } else {
            MAX_ITERATIONS
        };
        if let Some(fit) = fit_channel_prior(pop, start, iterations, gamma) {
            *channel = fit;
            *f = true;
        }
    }
    Refit {
        prior: p,
        fitted,
        pops: Some(pops),
    }
}

/// What one curve is learned with.
#[derive(Clone, Copy, Debug)]
pub struct Learning<'a> {
    /// Channels whose hyper-parameters make up Ψ.
    pub channels: &'a [ChannelArg],
    /// How Ψ_c is refitted.
    pub refit: RefitArg,
    /// How objects are grouped into classes.
    pub classes_by: ClassesBy,
}

/// The curve for one segment length and seed.
pub fn compute(
    scenario: &Scenario,
    model: &LinearModel,
    segment_length: usize,
    segments: usize,
    learning: Learning,
    seed: u64,
) -> anyhow::Result<Fig10Run> {
    let Learning {
        channels,
        refit,
        classes_by,
    } = learning;
    let mut s = scenario.clone();
    s.steps = segment_length * segments + 1;
    let tracks = simulate(&s, seed)?;
    let truth: Vec<ClassPrior> = s.classes.iter().map(|c| c.prior).collect();
    // Heading changes under the projected normal law, as Fig. 11's default.
    let laws = SampleDensity::channel_laws(s.dt);
    // The sampling floor: Ψ refitted on each class's true Θ_i.
    let oracle: Vec<ClassPrior> = (0..truth.len())
        .map(|c| {
            let members: Vec<MotionProfile> = tracks
                .iter()
                .filter(|t| t.class == c)
                .map(|t| t.profile)
                .collect();
            fit_class_prior(&members, s.gamma)
        })
        .collect();
    let oracle_ratio = mse_ratio(&truth, &oracle, channels);
    // The information floor's inputs: the changes of every track's true states, cut into the
    // same segments, and their running grid likelihoods.
    let truth_noise = process_noise_only(&s);
    let truth_series: Vec<(AccelerationSeries, [Vec<f64>; 3])> = tracks
        .iter()
        .map(|t| {
            let states: Vec<(usize, Gaussian)> = t
                .truth
                .iter()
                .enumerate()
                .map(|(k, x)| {
                    (
                        k,
                        Gaussian {
                            mean: *x,
                            cov: Default::default(),
                        },
                    )
                })
                .collect();
            let times: Vec<f64> = t.rows.iter().map(|r| r.t).collect();
            let series = extract(&states, &times);
            let noise = noise_variances(&series, &truth_noise);
            (series, noise)
        })
        .collect();
    let mut truth_grids: Vec<[Option<MeanGridLikelihood>; 3]> =
        vec![[None, None, None]; tracks.len()];
    let settings = OnlineSettings {
        segment_duration: segment_length as f64 * s.dt,
        noise: calibrate(&s, model, false, seed),
        fit: FitOptions::default(),
        grid_laws: if refit == RefitArg::Marginal {
            laws.map(Some)
        } else {
            [None; 3]
        },
        grid_pulse_means: refit == RefitArg::Marginal,
    };
    let mut profiler = OnlineProfiler::new(predictor_for(model), settings);
    let mut recognizer = Recognizer::new(RecognitionSettings {
        criterion: Criterion::Bic,
        delta: 3,
        initial_classes: truth.len(),
        gamma: s.gamma,
        seed,
        evidence: 0.0,
    });
    let mut rows = Vec::with_capacity(segments);
    let mut components = Vec::new();
    let mut mixture_labels: Option<Vec<usize>> = None;
    let mut round = 0;
    // Each fit of the round before, the start of this round's EM: keyed by what it fits
    // (0 true states, 1 a recognizer class, 2 a mixture class, 3 true memberships) and class.
    let mut previous: HashMap<(u8, usize), ClassPrior> = HashMap::new();
    for k in 0..s.steps {
        let mut closed = 0;
        for t in &tracks {
            closed += usize::from(profiler.push(&t.id, &t.rows[k]).is_some());
        }
        if closed == 0 {
            continue;
        }
        round += 1;
        let mut next = HashMap::new();
        // The true states' newest segment: samples (round − 1)·L .. round·L.
        let (a, b) = ((round - 1) * segment_length, round * segment_length);
        for ((series, noise), running) in truth_series.iter().zip(truth_grids.iter_mut()) {
            accumulate_mean_grids(
                running,
                [
                    &series.speed[a..b],
                    &series.heading[a..b],
                    &series.vertical[a..b],
                ],
                [&noise[0][a..b], &noise[1][a..b], &noise[2][a..b]],
                laws.map(Some),
            );
        }
        let truth_pops = |c: usize| {
            populations(
                tracks
                    .iter()
                    .zip(&truth_grids)
                    .filter(|(t, _)| t.class == c)
                    .filter_map(|(_, g)| Some([g[0].as_ref()?, g[1].as_ref()?, g[2].as_ref()?])),
            )
        };
        let states_floor: Vec<Refit> = (0..truth.len())
            .map(|c| marginal_prior(truth_pops(c), oracle[c], previous.get(&(0, c)), s.gamma))
            .collect();
        for (c, r) in states_floor.iter().enumerate() {
            next.insert((0, c), r.prior);
        }
        let with_profile: Vec<(usize, usize, MotionProfile)> = tracks
            .iter()
            .filter_map(|t| profiler.profile(&t.id).map(|p| (t.id, t.class, p)))
            .collect();
        let profiles: Vec<MotionProfile> = with_profile.iter().map(|(_, _, p)| *p).collect();
        let ids = recognizer.recluster(&profiles);
        let by_truth_profiles: Vec<ClassPrior> = (0..truth.len())
            .map(|c| {
                let members: Vec<MotionProfile> = with_profile
                    .iter()
                    .filter(|(_, l, _)| *l == c)
                    .map(|(_, _, p)| *p)
                    .collect();
                fit_class_prior(&members, s.gamma)
            })
            .collect();
        let (learned, by_truth): (Vec<Refit>, Vec<ClassPrior>) = match refit {
            RefitArg::Profiles => (
                recognizer
                    .classes
                    .iter()
                    .map(|c| Refit::unfitted(c.prior))
                    .collect(),
                by_truth_profiles,
            ),
            RefitArg::Marginal => {
                let grids_of = |keep: &dyn Fn(usize) -> bool| {
                    populations(
                        with_profile
                            .iter()
                            .enumerate()
                            .filter(|&(i, _)| keep(i))
                            .filter_map(|(_, (id, _, _))| profiler.mean_grids(id)),
                    )
                };
                let learned = match classes_by {
                    ClassesBy::Recognizer => {
                        let learned: Vec<Refit> = recognizer
                            .classes
                            .iter()
                            .map(|c| {
                                marginal_prior(
                                    grids_of(&|i| ids[i] == c.id),
                                    c.prior,
                                    previous.get(&(1, c.id)).or(Some(&c.prior)),
                                    s.gamma,
                                )
                            })
                            .collect();
                        for (c, r) in recognizer.classes.iter().zip(&learned) {
                            next.insert((1, c.id), r.prior);
                        }
                        learned
                    }
                    ClassesBy::Mixture => {
                        let heading: Vec<&GridLikelihood> = with_profile
                            .iter()
                            .map(|(id, _, _)| profiler.heading_grid(id).expect("a heading grid"))
                            .collect();
                        let mut pop = Population::new();
                        for g in &heading {
                            pop.push(g);
                        }
                        let start: Vec<Vec<f64>> = heading
                            .iter()
                            .map(|g| {
                                let h = g.posterior_mean();
                                natural_features(&MotionProfile {
                                    speed: h,
                                    heading: h,
                                    vertical: h,
                                })
                                .to_vec()
                            })
                            .collect();
                        let labels = mixture_classes(
                            &pop,
                            &start,
                            mixture_labels.as_deref(),
                            truth.len(),
                            s.gamma,
                            seed,
                        );
                        let k = labels.iter().max().map_or(0, |m| m + 1);
                        let learned = (0..k)
                            .filter(|c| labels.contains(c))
                            .map(|c| {
                                let members: Vec<MotionProfile> = with_profile
                                    .iter()
                                    .zip(&labels)
                                    .filter(|(_, &l)| l == c)
                                    .map(|((_, _, p), _)| *p)
                                    .collect();
                                (c, {
                                    let profiles = fit_class_prior(&members, s.gamma);
                                    marginal_prior(
                                        grids_of(&|i| labels[i] == c),
                                        profiles,
                                        previous.get(&(2, c)).or(Some(&profiles)),
                                        s.gamma,
                                    )
                                })
                            })
                            .collect::<Vec<_>>();
                        for (c, r) in &learned {
                            next.insert((2, *c), r.prior);
                        }
                        let learned: Vec<Refit> = learned.into_iter().map(|(_, r)| r).collect();
                        mixture_labels = Some(labels);
                        learned
                    }
                };
                (
                    learned,
                    (0..truth.len())
                        .map(|c| {
                            let pops = grids_of(&|i| with_profile[i].1 == c);
                            let r = marginal_prior(
                                pops,
                                by_truth_profiles[c],
                                previous.get(&(3, c)).or(Some(&by_truth_profiles[c])),
                                s.gamma,
                            );
                            next.insert((3, c), r.prior);
                            r.prior
                        })
                        .collect(),
                )
            }
        };
        // How well the round's classes agree with the true ones (adjusted Rand index).
        let groups = match classes_by {
            ClassesBy::Recognizer => ids.clone(),
            ClassesBy::Mixture => mixture_labels.clone().unwrap_or_default(),
        };
        let true_names: Vec<String> = with_profile.iter().map(|(_, c, _)| c.to_string()).collect();
        let true_names: Vec<&str> = true_names.iter().map(String::as_str).collect();
        let membership_ari = adjusted_rand_index(&groups, &true_names).unwrap_or(f64::NAN);
        if round == segments {
            for c in 0..truth.len() {
                let pops = truth_pops(c);
                for (k, (name, ch)) in CHANNELS.iter().enumerate() {
                    let t = ch.prior(&truth[c]);
                    let states = ch.prior(&states_floor[c].prior);
                    let ln_l = |p: &ChannelPrior| ln_marginal_likelihood(&pops[k], p, s.gamma);
                    components.push(Component {
                        seed,
                        segment_length,
                        class: c,
                        channel: name,
                        truth: channel_vector(t),
                        true_states: channel_vector(states),
                        true_membership: channel_vector(ch.prior(&by_truth[c])),
                        ln_likelihood_gap: ln_l(states) - ln_l(t),
                        identified: states_floor[c].identified(k, s.gamma),
                    });
                }
            }
        }
        previous = next;
        rows.push(Fig10Row {
            segment_length,
            segments: round,
            mse_ratio: mse_ratio(&truth, &priors(&learned), channels),
            mse_ratio_identified: mse_ratio_identified(&truth, &learned, channels, s.gamma),
            mse_ratio_true_states_identified: mse_ratio_identified(
                &truth,
                &states_floor,
                channels,
                s.gamma,
            ),
            mse_ratio_true_membership: mse_ratio(&truth, &by_truth, channels),
            mse_ratio_true_profiles: oracle_ratio,
            mse_ratio_true_states: mse_ratio(&truth, &priors(&states_floor), channels),
            classes_found: learned.len(),
            membership_ari,
        });
    }
    Ok(Fig10Run { rows, components })
}

/// A ratio over the identified priors and their number, for the table: `none (0)` when no
/// prior is identified.
fn ratio_of_identified(ratio: f64, count: f64) -> String {
    if ratio.is_finite() {
        format!("{ratio:.4} ({count:.0})")
    } else {
        format!("none ({count:.0})")
    }
}

/// The median (the mean of the middle two for an even count; NaN when empty).
fn median(v: &[f64]) -> f64 {
    jmpp_core::numeric::median::median(v).unwrap_or(f64::NAN)
}

/// One point over seeds.
struct Cell {
    segment_length: usize,
    segments: usize,
    mse: Vec<f64>,
    mse_true: Vec<f64>,
    mse_floor: Vec<f64>,
    mse_states: Vec<f64>,
    mse_identified: Vec<f64>,
    identified: Vec<f64>,
    mse_states_identified: Vec<f64>,
    states_identified: Vec<f64>,
    classes: Vec<f64>,
    ari: Vec<f64>,
}

pub fn run(args: Fig10Args) -> anyhow::Result<()> {
    let model = args.model.model()?;
    let scenario = jmpp_io::scenario::load_scenario(&args.scenario)?;
    let classes_by = args.classes_by;
    anyhow::ensure!(
        classes_by == ClassesBy::Recognizer || args.refit == RefitArg::Marginal,
        "--classes-by mixture needs --refit marginal (the grid likelihoods)"
    );
    let seeds = args.seeds.list();
    anyhow::ensure!(
        args.segment_lengths.iter().all(|&l| l >= 10),
        "segment lengths must be at least 10 points (the EM needs 10 samples)"
    );
    let jobs: Vec<(usize, u64)> = args
        .segment_lengths
        .iter()
        .flat_map(|&l| seeds.iter().map(move |&s| (l, s)))
        .collect();
    let bar = progress(jobs.len() as u64, "fig10");
    let runs: Vec<Fig10Run> = jobs
        .par_iter()
        .map(|&(l, seed)| {
            let r = compute(
                &scenario,
                &model,
                l,
                args.segments,
                Learning {
                    channels: &args.channels,
                    refit: args.refit,
                    classes_by,
                },
                seed,
            );
            bar.inc(1);
            r
        })
        .collect::<anyhow::Result<_>>()?;
    bar.finish_and_clear();
    let mut cells: Vec<Cell> = Vec::new();
    for r in runs.iter().flat_map(|r| &r.rows) {
        let i = cells
            .iter()
            .position(|c| c.segment_length == r.segment_length && c.segments == r.segments)
            .unwrap_or_else(|| {
                cells.push(Cell {
                    segment_length: r.segment_length,
                    segments: r.segments,
                    mse: vec![],
                    mse_true: vec![],
                    mse_floor: vec![],
                    mse_states: vec![],
                    mse_identified: vec![],
                    identified: vec![],
                    mse_states_identified: vec![],
                    states_identified: vec![],
                    classes: vec![],
                    ari: vec![],
                });
                cells.len() - 1
            });
        cells[i].mse.push(r.mse_ratio);
        cells[i].mse_true.push(r.mse_ratio_true_membership);
        cells[i].mse_floor.push(r.mse_ratio_true_profiles);
        cells[i].mse_states.push(r.mse_ratio_true_states);
        // Over the seeds with at least one identified prior.
        if r.mse_ratio_identified.0.is_finite() {
            cells[i].mse_identified.push(r.mse_ratio_identified.0);
        }
        cells[i].identified.push(r.mse_ratio_identified.1 as f64);
        if r.mse_ratio_true_states_identified.0.is_finite() {
            cells[i]
                .mse_states_identified
                .push(r.mse_ratio_true_states_identified.0);
        }
        cells[i]
            .states_identified
            .push(r.mse_ratio_true_states_identified.1 as f64);
        cells[i].classes.push(r.classes_found as f64);
        cells[i].ari.push(r.membership_ari);
    }
    create_dir(&args.output.out)?;
    let mut csv = create_file(&args.output.out.join("fig10.csv"))?;
    writeln!(
        csv,
        "segment_length,segments,mse_ratio,mse_ratio_std,mse_ratio_true_membership,mse_ratio_true_profiles,mse_ratio_true_states,mse_ratio_identified,identified_priors,mse_ratio_true_states_identified,true_states_identified_priors,classes_found,membership_ari,seeds"
    )?;
    for c in &cells {
        writeln!(
            csv,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            c.segment_length,
            c.segments,
            crate::mean_std(&c.mse).0,
            crate::mean_std(&c.mse).1,
            crate::mean_std(&c.mse_true).0,
            crate::mean_std(&c.mse_floor).0,
            crate::mean_std(&c.mse_states).0,
            crate::mean_std(&c.mse_identified).0,
            crate::mean_std(&c.identified).0,
            crate::mean_std(&c.mse_states_identified).0,
            crate::mean_std(&c.states_identified).0,
            crate::mean_std(&c.classes).0,
            crate::mean_std(&c.ari).0,
            c.mse.len()
        )?;
    }
    csv.finish()?;
    let mut series = Vec::new();
    for (i, &l) in args.segment_lengths.iter().enumerate() {
        let points = |f: fn(&Cell) -> &Vec<f64>| -> Vec<(f64, f64)> {
            cells
                .iter()
                .filter(|c| c.segment_length == l)
                .map(|c| (c.segments as f64, crate::mean_std(f(c)).0))
                .collect()
        };
        series.push(Series {
            name: format!("L = {l} points"),
            points: points(|c| &c.mse),
            style: Style::LinePoints,
            colour: i,
        });
        series.push(Series {
            name: format!("L = {l}, true memberships"),
            points: points(|c| &c.mse_true),
            style: Style::Dashed,
            colour: i,
        });
        series.push(Series {
            name: format!("L = {l}, from the true states"),
            points: points(|c| &c.mse_states),
            style: Style::Dashed,
            colour: i,
        });
    }
    if let Some(&l) = args.segment_lengths.first() {
        series.push(Series {
            name: "Ψ from the true Θ_i (the floor)".into(),
            points: cells
                .iter()
                .filter(|c| c.segment_length == l)
                .map(|c| (c.segments as f64, crate::mean_std(&c.mse_floor).0))
                .collect(),
            style: Style::Dashed,
            colour: args.segment_lengths.len(),
        });
    }
    line_chart(
        &args.output.out.join("fig10.svg"),
        &Chart {
            title: "Fig. 10: MSE ratio of the learned hyper-parameters",
            x_label: "segments received",
            y_label: "|Ψ − Ψ'|² / |Ψ|²",
            log_y: true,
            equal_aspect: false,
            legend_outside: true,
        },
        &series,
    )?;
    match args.output.format {
        Format::Json => print_json(&serde_json::json!({
            "seeds": seeds,
            "refit": format!("{:?}", args.refit).to_lowercase(),
            "classes_by": format!("{classes_by:?}").to_lowercase(),
            "channels": args.channels.iter().map(|c| format!("{c:?}").to_lowercase()).collect::<Vec<_>>(),
            "rows": cells.iter().map(|c| serde_json::json!({
                "segment_length": c.segment_length, "segments": c.segments,
                "mse_ratio": crate::mean_std(&c.mse).0, "mse_ratio_std": crate::mean_std(&c.mse).1,
                "mse_ratio_true_membership": crate::mean_std(&c.mse_true).0,
                "mse_ratio_true_profiles": crate::mean_std(&c.mse_floor).0,
                "mse_ratio_true_profiles_std": crate::mean_std(&c.mse_floor).1,
                "mse_ratio_true_states": crate::mean_std(&c.mse_states).0,
                "mse_ratio_true_states_std": crate::mean_std(&c.mse_states).1,
                "mse_ratio_median": median(&c.mse),
                "mse_ratio_true_states_median": median(&c.mse_states),
                "mse_ratio_identified": crate::mean_std(&c.mse_identified).0,
                "mse_ratio_identified_std": crate::mean_std(&c.mse_identified).1,
                "identified_priors": crate::mean_std(&c.identified).0,
                "mse_ratio_true_states_identified": crate::mean_std(&c.mse_states_identified).0,
                "true_states_identified_priors": crate::mean_std(&c.states_identified).0,
                "classes_found": crate::mean_std(&c.classes).0,
                "membership_ari": crate::mean_std(&c.ari).0,
            })).collect::<Vec<_>>(),
            "components": runs.iter().flat_map(|r| &r.components).collect::<Vec<_>>(),
        })),
        Format::Table => {
            println!(
                "Fig. 10 (seeds {seeds:?}): MSE ratio |Ψ − Ψ'|²/|Ψ|² of the learned hyper-parameters, \
                 median over seeds (a seed's ratio can be huge when a class is lost; the CSV and \
                 JSON have every seed)"
            );
            println!(
                "{:>4} {:>9} {:>10} {:>18} {:>16} {:>14} {:>12} {:>20} {:>8} {:>6}",
                "L",
                "segments",
                "mse ratio",
                "identified (of 9)",
                "true membership",
                "true profiles",
                "true states",
                "states identified",
                "classes",
                "ARI"
            );
            for c in &cells {
                println!(
                    "{:>4} {:>9} {:>10.4} {:>18} {:>16.4} {:>14.4} {:>12.4} {:>20} {:>8.1} {:>6.3}",
                    c.segment_length,
                    c.segments,
                    median(&c.mse),
                    ratio_of_identified(median(&c.mse_identified), median(&c.identified)),
                    median(&c.mse_true),
                    median(&c.mse_floor),
                    median(&c.mse_states),
                    ratio_of_identified(
                        median(&c.mse_states_identified),
                        median(&c.states_identified)
                    ),
                    median(&c.classes),
                    median(&c.ari)
                );
            }
            println!(
                "identified: the ratio over the channel priors the members' data identify (the \
                 profile likelihood falls by 1.92 nats before any parameter doubles or halves), \
                 with their number"
            );
            println!(
                "files: {0}/fig10.csv, {0}/fig10.svg",
                args.output.out.display()
            );
        }
    }
    Ok(())
}
