//! Fig. 11: recognising a new class online. Start from 4 classes of 100 objects (the world the
//! system knows), then add objects of an unseen 5th class one at a time, re-clustering after
//! each; over repetitions, the probability that the system reports 5 classes after n new
//! objects, and the false-birth rate (5 or more classes before any new object). 2D, as the
//! paper's figure. The paper does not give classes 4 and 5; `scenarios/fig11.toml` defines them.

use super::classes::calibration;
use crate::report::{create_dir, create_file, print_json, progress, Format};
use clap::{Args, ValueEnum};
use jmpp_core::acceleration::extract;
use jmpp_core::mobility::MotionProfile;
use jmpp_core::model::{LinearModel, MeasurementNoise};
use jmpp_core::profile_fit::{fit_channel, FitOptions};
use jmpp_core::profile_posterior::{posterior_mean_profile_with, SampleDensity};
use jmpp_core::profiling::START_UP_STATES;
use jmpp_core::recognition::{Criterion, RecognitionSettings, Recognizer};
use jmpp_core::simulation::{simulate, Scenario};
use jmpp_core::tracking::estimate_track;
use jmpp_plot::{line_chart, Chart, Series, Style};
use rayon::prelude::*;
use std::io::Write;
use std::path::PathBuf;

/// The shipped scenario (also in `scenarios/fig11.toml`).
pub const FIG11_SCENARIO: &str = include_str!("../../../../scenarios/fig11.toml");

/// Which cluster-count criterion.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum CriterionArg {
    /// BIC over full-covariance Gaussian mixtures with a uniform background component, on
    /// posterior-mean heading profiles (`jmpp_core::profile_posterior`); no free scale.
    Default,
    /// BIC over full-covariance Gaussian mixtures on the EM profiles (session 3's default).
    Bic,
    /// The paper's α Σw + (1 − α) β n_C with α = 0.2, β = 10 and the notes' feature scale 35.
    Paper,
}

/// Which law a heading change follows in the posterior-mean profiles.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum HeadingDensityArg {
    /// Gaussian noise and slab (the paper's eq. 2).
    Gaussian,
    /// The projected normal law on the circle.
    Angular,
}

/// Arguments of `jmpp reproduce fig11`.
#[derive(Args, Debug)]
pub struct Fig11Args {
    /// Random seed of the first repetition (repetition i uses seed + i).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Repetitions.
    #[arg(long, default_value_t = 100)]
    pub repetitions: usize,
    /// Cluster-count criterion.
    #[arg(long, value_enum, default_value_t = CriterionArg::Default)]
    pub criterion: CriterionArg,
    /// Diagnostic: cluster the true profiles Θ_i of the simulated objects instead of their
    /// estimates (the criterion's ceiling when Steps 1–2 are exact).
    #[arg(long)]
    pub true_profiles: bool,
    /// Evidence (in units of 2 ln B ≈ ΔBIC) a change of the class count needs: the count stays
    /// at the previous round's unless another count's BIC is lower by more than this (0: the
    /// lowest BIC every round). Kass & Raftery (1995): 6 "strong", 10 "very strong".
    #[arg(long, default_value_t = 0.0)]
    pub evidence: f64,
    /// Also write every repetition's clustering features, object by object, to
    /// `OUT/fig11_features.csv` (repetition, seed, object, true class, then the features the
    /// criterion clusters: `logit λ` and `ln σ²` of the heading profile, `ln(σ² + 0.01)` for
    /// `bic` and `paper`), for study of the criterion outside this command.
    #[arg(long)]
    pub save_features: bool,
    /// Density of a heading change in the posterior-mean profiles of the default criterion:
    /// `gaussian` (eq. 2 with Gaussian estimation noise) or `angular` (the projected normal
    /// law, which wraps and has the heavy tails of a heading measured at low speed; see
    /// `jmpp_core::profile_posterior::SampleDensity`).
    #[arg(long, value_enum, default_value_t = HeadingDensityArg::Gaussian)]
    pub heading_density: HeadingDensityArg,
    /// Scenario file: the last class is the new one (default: the shipped fig11 scenario).
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    #[command(flatten)]
    pub output: super::OutputArgs,
}

/// What one repetition gives.
struct Repetition {
    /// Its seed.
    seed: u64,
    /// Classes reported after 0, 1, .. new objects.
    counts: Vec<usize>,
    /// Every object's true class and profile (empty unless `--save-features`).
    objects: Vec<(usize, MotionProfile)>,
}

/// Where each object's heading profile comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum ProfileSource {
    /// The simulator's true Θ_i (the `--true-profiles` diagnostic).
    Truth,
    /// The EM fit of Steps 1–2.
    Em,
    /// The posterior mean ([`posterior_mean_profile_with`]) of the same acceleration series.
    PosteriorMean,
}

/// The heading profile of every track, from `source` (the clustering features use only it).
fn profiles(
    scenario: &Scenario,
    model: &LinearModel,
    noise: &jmpp_core::acceleration::EstimationNoise,
    seed: u64,
    source: ProfileSource,
    density: SampleDensity,
) -> anyhow::Result<Vec<(usize, MotionProfile)>> {
    let tracks = simulate(scenario, seed)?;
    tracks
        .par_iter()
        .map(|t| {
            let h = if source == ProfileSource::Truth {
                t.profile.heading
            } else {
                let e = estimate_track(model, &t.rows, false)?;
                let times: Vec<f64> = t.rows.iter().map(|r| r.t).collect();
                let a = extract(&e.states, &times);
                let n: Vec<f64> = (0..a.len())
                    .map(|k| noise.heading(a.horizontal_speed[k], a.dt[k]))
                    .collect();
                let settled = START_UP_STATES.min(a.len());
                let fit = if source == ProfileSource::Em {
                    fit_channel(&a.heading, &n, &FitOptions::default()).map(|f| f.profile)
                } else {
                    posterior_mean_profile_with(&a.heading[settled..], &n[settled..], density)
                };
                fit.ok_or_else(|| anyhow::anyhow!("track {} too short to profile", t.id))?
            };
            Ok((
                t.class,
                MotionProfile {
                    speed: h,
                    heading: h,
                    vertical: h,
                },
            ))
        })
        .collect()
}

pub fn run(args: Fig11Args) -> anyhow::Result<()> {
    let scenario = match &args.scenario {
        Some(p) => jmpp_io::scenario::read_scenario(p)?,
        None => {
            jmpp_io::scenario::parse_scenario(FIG11_SCENARIO, std::path::Path::new("fig11.toml"))?
        }
    };
    anyhow::ensure!(
        scenario.classes.len() >= 2,
        "the scenario needs known classes and a new one"
    );
    let new_class = scenario.classes.len() - 1;
    let max_new = scenario.classes[new_class].objects;
    let model = LinearModel {
        measurement: MeasurementNoise::Isotropic(scenario.measurement_noise),
        ..LinearModel::paper(10.0)
    };
    let noise = calibration(&scenario, &model, false, args.seed);
    let source = match (args.true_profiles, args.criterion) {
        (true, _) => ProfileSource::Truth,
        (false, CriterionArg::Default) => ProfileSource::PosteriorMean,
        (false, _) => ProfileSource::Em,
    };
    let criterion = match args.criterion {
        CriterionArg::Default => Criterion::BicWithBackground,
        CriterionArg::Bic => Criterion::Bic,
        CriterionArg::Paper => Criterion::PAPER,
    };
    let density = match args.heading_density {
        HeadingDensityArg::Gaussian => SampleDensity::Gaussian,
        HeadingDensityArg::Angular => SampleDensity::Angular { dt: scenario.dt },
    };
    let bar = progress(args.repetitions as u64, "fig11");
    let runs: Vec<Repetition> = (0..args.repetitions)
        .into_par_iter()
        .map(|rep| {
            let seed = args.seed.wrapping_add(rep as u64);
            let all = profiles(&scenario, &model, &noise, seed, source, density)?;
            let known: Vec<MotionProfile> = all
                .iter()
                .filter(|(c, _)| *c != new_class)
                .map(|(_, p)| *p)
                .collect();
            let new: Vec<MotionProfile> = all
                .iter()
                .filter(|(c, _)| *c == new_class)
                .map(|(_, p)| *p)
                .collect();
            let mut r = Recognizer::new(RecognitionSettings {
                criterion,
                delta: 3,
                initial_classes: new_class,
                gamma: scenario.gamma,
                seed,
                evidence: args.evidence,
            });
            let mut seen = known.clone();
            let mut out = Vec::with_capacity(max_new + 1);
            r.recluster(&seen);
            out.push(r.classes.len());
            for p in &new {
                seen.push(*p);
                r.recluster(&seen);
                out.push(r.classes.len());
            }
            bar.inc(1);
            Ok(Repetition {
                seed,
                counts: out,
                objects: if args.save_features { all } else { Vec::new() },
            })
        })
        .collect::<anyhow::Result<_>>()?;
    bar.finish_and_clear();
    create_dir(&args.output.out)?;
    if args.save_features {
        let mut f = create_file(&args.output.out.join("fig11_features.csv"))?;
        writeln!(f, "repetition,seed,object,class,logit_rate,ln_variance")?;
        for (rep, r) in runs.iter().enumerate() {
            for (i, (c, p)) in r.objects.iter().enumerate() {
                let x = criterion.features_of(p);
                writeln!(f, "{rep},{},{i},{c},{},{}", r.seed, x[0], x[1])?;
            }
        }
        f.flush()?;
    }
    let mut f = create_file(&args.output.out.join("fig11_counts.csv"))?;
    writeln!(f, "repetition,seed,n_new,classes")?;
    for (rep, r) in runs.iter().enumerate() {
        for (n, k) in r.counts.iter().enumerate() {
            writeln!(f, "{rep},{},{n},{k}", r.seed)?;
        }
    }
    f.flush()?;
    // counts[rep][n] = classes reported after n new objects (n = 0 before any).
    let counts: Vec<Vec<usize>> = runs.into_iter().map(|r| r.counts).collect();
    let reps = counts.len() as f64;
    let target = scenario.classes.len();
    let p_detect: Vec<f64> = (1..=max_new)
        .map(|n| counts.iter().filter(|c| c[n] == target).count() as f64 / reps)
        .collect();
    let false_birth = counts.iter().filter(|c| c[0] >= target).count() as f64 / reps;
    let n_new: Vec<usize> = (1..=max_new).collect();
    let first_at = |p: f64| {
        n_new
            .iter()
            .zip(&p_detect)
            .find(|(_, &d)| d >= p)
            .map(|(n, _)| *n)
    };

    let mut csv = create_file(&args.output.out.join("fig11.csv"))?;
    writeln!(csv, "n_new,p_detect")?;
    for (n, p) in n_new.iter().zip(&p_detect) {
        writeln!(csv, "{n},{p}")?;
    }
    csv.flush()?;
    line_chart(
        &args.output.out.join("fig11.svg"),
        &Chart {
            title: "Fig. 11: probability of reporting the new class",
            x_label: "objects of the new class received",
            y_label: "P(5 classes reported)",
            log_y: false,
            equal_aspect: false,
            legend_outside: false,
        },
        &[Series {
            name: format!(
                "{:?} criterion, {} repetitions",
                args.criterion,
                counts.len()
            ),
            points: n_new
                .iter()
                .zip(&p_detect)
                .map(|(&n, &p)| (n as f64, p))
                .collect(),
            style: Style::LinePoints,
            colour: 0,
        }],
    )?;
    let name = match args.criterion {
        CriterionArg::Default => "default",
        CriterionArg::Bic => "bic",
        CriterionArg::Paper => "paper",
    };
    match args.output.format {
        Format::Json => print_json(&serde_json::json!({
            "criterion": name,
            "true_profiles": args.true_profiles,
            "heading_density": format!("{:?}", args.heading_density).to_lowercase(),
            "evidence": args.evidence,
            "repetitions": counts.len(),
            "n_new": n_new,
            "p_detect": p_detect,
            "false_birth_rate": false_birth,
        })),
        Format::Table => {
            println!(
                "Fig. 11 ({name} criterion, {} repetitions from seed {}): P(5 classes) after n new objects",
                counts.len(),
                args.seed
            );
            for n in [1, 5, 10, 15, 20, 25, 30, 40, 44, 50, 55, 60] {
                if n <= max_new {
                    println!("  n = {n:>2}: {:.2}", p_detect[n - 1]);
                }
            }
            println!("false-birth rate (≥ 5 classes before any new object): {false_birth:.2}");
            println!(
                "first n with P ≥ 0.8: {:?} (paper: 44); with P ≥ 0.99: {:?} (paper: ~55)",
                first_at(0.8),
                first_at(0.99)
            );
            println!(
                "files: {0}/fig11.csv, {0}/fig11_counts.csv, {0}/fig11.svg",
                args.output.out.display()
            );
        }
    }
    Ok(())
}
