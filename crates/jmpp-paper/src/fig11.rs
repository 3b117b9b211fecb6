//! Fig. 11: recognising a new class online. Start from 4 classes of 100 objects (the world the
//! system knows), then add objects of an unseen 5th class one at a time, re-clustering after
//! each; over repetitions, the probability that the system reports 5 classes after n new
//! objects, and the false-birth rate (5 or more classes before any new object). 2D, as the
//! paper's figure. The paper does not give classes 4 and 5; `scenarios/fig11.toml` defines them.

use clap::{Args, ValueEnum};
use jmpp_args::output::{create_dir, create_file, print_json, progress, Format};
use jmpp_core::discover::class_mixture::{MixtureRecognizer, MixtureSettings, Population};
use jmpp_core::discover::novelty_test::{self, ln_ratio, new_class_statistic};
use jmpp_core::discover::recognition::{
    natural_features, Criterion, RecognitionSettings, Recognizer,
};
use jmpp_core::filter::tracking::estimate_track;
use jmpp_core::model::linear::{LinearModel, MeasurementNoise};
use jmpp_core::model::mobility::{ChannelProfile, MotionProfile};
use jmpp_core::profile::acceleration::extract;
use jmpp_core::profile::batch::START_UP_STATES;
use jmpp_core::profile::channel_profiler::{ChannelProfiler, EmProfiler, PosteriorMeanProfiler};
use jmpp_core::profile::fit::FitOptions;
use jmpp_core::profile::posterior::{grid_likelihood, GridLikelihood, PriorOnGrid, SampleDensity};
use jmpp_core::sim::calibration::calibrate;
use jmpp_core::sim::simulation::{simulate, Scenario};
use jmpp_plot::{line_chart, Chart, Series, Style};
use rayon::prelude::*;
use std::io::Write;
use std::path::PathBuf;

/// The shipped scenario (also in `scenarios/fig11.toml`).
pub const FIG11_SCENARIO: &str = include_str!("../../../scenarios/fig11.toml");

/// Which cluster-count criterion.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum CriterionArg {
    /// A mixture of the paper's class priors (Beta on λ, Gamma on the precision) over each
    /// object's grid likelihood of its heading changes, fitted by EM; a class is born when a
    /// likelihood-ratio test with the current classes held beats the BIC's price of its 5
    /// parameters (`jmpp_core::discover::class_mixture`); no free scale. Heading law: angular unless
    /// `--heading-density` says otherwise.
    ClassMixture,
    /// BIC over full-covariance Gaussian mixtures with a uniform background component, on
    /// posterior-mean heading profiles (`jmpp_core::profile::posterior`); no free scale.
    BicBackground,
    /// BIC over full-covariance Gaussian mixtures on the EM profiles.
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
    #[arg(long, value_enum, default_value_t = CriterionArg::ClassMixture)]
    pub criterion: CriterionArg,
    /// Diagnostic: cluster the true profiles Θ_i of the simulated objects instead of their
    /// estimates (the criterion's ceiling when Steps 1–2 are exact). Point-profile criteria
    /// only (`bic-background`, `bic`, `paper`).
    #[arg(long)]
    pub true_profiles: bool,
    /// Evidence (in units of 2 ln B ≈ ΔBIC) a change of the class count needs: the count stays
    /// at the previous round's unless another count's BIC is lower by more than this (0: the
    /// lowest BIC every round). Kass & Raftery (1995): 6 "strong", 10 "very strong".
    /// Point-profile criteria only; the default's births have their own price.
    #[arg(long, default_value_t = 0.0)]
    pub evidence: f64,
    /// Also write every repetition's clustering features, object by object, to
    /// `OUT/fig11_features.csv` (repetition, seed, object, true class, then the features the
    /// criterion clusters: `logit λ` and `ln σ²` of the heading profile, `ln(σ² + 0.01)` for
    /// `bic` and `paper`; for `default`, the posterior means its first round splits), for
    /// study of the criterion outside this command.
    #[arg(long)]
    pub save_features: bool,
    /// Density of a heading change in the grid likelihoods (criteria `default`,
    /// `bic-background` and `--oracle`): `gaussian` (eq. 2 with Gaussian estimation noise) or
    /// `angular` (the projected normal law, which wraps and has the heavy tails of a heading
    /// measured at low speed; see `jmpp_core::profile::posterior::SampleDensity`). Unset:
    /// angular for `default`, Gaussian otherwise.
    #[arg(long, value_enum)]
    pub heading_density: Option<HeadingDensityArg>,
    /// The ceiling instead of a recogniser: the likelihood-ratio test for "a new class is
    /// present" told every class's true prior (`jmpp_core::discover::novelty_test`), on each object's
    /// grid likelihood of its heading changes (`--heading-density` applies); its threshold is
    /// the statistic's 95% point over the repetitions before any new object, so its false-birth
    /// rate is at most 5% by construction. Writes `OUT/fig11_oracle.csv` (the statistic per
    /// repetition and n) instead of `fig11_counts.csv`.
    #[arg(long, conflicts_with_all = ["true_profiles", "save_features"])]
    pub oracle: bool,
    /// Scenario file: the last class is the new one (default: the shipped fig11 scenario).
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    #[command(flatten)]
    pub output: crate::OutputArgs,
}

/// What one repetition gives.
struct Repetition {
    /// Its seed.
    seed: u64,
    /// Classes reported after 0, 1, .. new objects.
    counts: Vec<usize>,
    /// Every object's true class and profile (empty unless `--save-features`).
    objects: Vec<(usize, MotionProfile)>,
    /// Default criterion, after the last object: the share of the new objects assigned to a
    /// class born after the first round's fit, and the share of the new class's objects among that
    /// class's members (`None` if no class was born).
    composition: Option<(f64, Option<f64>)>,
}

/// Where each object's heading profile comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum ProfileSource {
    /// The simulator's true Θ_i (the `--true-profiles` diagnostic).
    Truth,
    /// The EM fit of Steps 1–2.
    Em,
    /// The grid posterior mean ([`PosteriorMeanProfiler`]) of the same acceleration series.
    PosteriorMean,
}

/// A track's heading changes and their noise variances (Steps 1–2), from the `skip`-th on.
fn heading_changes(
    model: &LinearModel,
    noise: &jmpp_core::profile::acceleration::EstimationNoise,
    rows: &[jmpp_core::model::observation::Observation],
    skip: usize,
) -> anyhow::Result<(Vec<f64>, Vec<f64>)> {
    let e = estimate_track(model, rows, false)?;
    let times: Vec<f64> = rows.iter().map(|r| r.t).collect();
    let a = extract(&e.states, &times);
    let first = skip.min(a.len());
    let n: Vec<f64> = (first..a.len())
        .map(|k| noise.heading(a.horizontal_speed[k], a.dt[k]))
        .collect();
    Ok((a.heading[first..].to_vec(), n))
}

/// A profile carrying `heading` on every channel: the clustering features read only the
/// heading channel.
fn heading_only(heading: ChannelProfile) -> MotionProfile {
    MotionProfile {
        speed: heading,
        heading,
        vertical: heading,
    }
}

/// The heading profile of every track, from `source` (the clustering features use only it).
fn profiles(
    scenario: &Scenario,
    model: &LinearModel,
    noise: &jmpp_core::profile::acceleration::EstimationNoise,
    seed: u64,
    source: ProfileSource,
    density: SampleDensity,
) -> anyhow::Result<Vec<(usize, MotionProfile)>> {
    let tracks = simulate(scenario, seed)?;
    let em = EmProfiler(FitOptions::default());
    let posterior = PosteriorMeanProfiler(density);
    tracks
        .par_iter()
        .map(|t| {
            let h = if source == ProfileSource::Truth {
                t.profile.heading
            } else {
                // The EM fit sees the start-up samples too.
                let (profiler, skip): (&dyn ChannelProfiler, usize) = match source {
                    ProfileSource::Em => (&em, 0),
                    _ => (&posterior, START_UP_STATES),
                };
                let (a, n) = heading_changes(model, noise, &t.rows, skip)?;
                let fit = profiler.profile(&a, &n);
                fit.ok_or_else(|| anyhow::anyhow!("track {} too short to profile", t.id))?
            };
            Ok((t.class, heading_only(h)))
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
    let noise = calibrate(&scenario, &model, false, args.seed);
    let mixture = args.criterion == CriterionArg::ClassMixture && !args.oracle;
    anyhow::ensure!(
        !(mixture && args.true_profiles),
        "--true-profiles needs a criterion on point profiles (bic-background, bic, paper): the default clusters grid likelihoods"
    );
    let source = match (args.true_profiles, args.criterion) {
        (true, _) => ProfileSource::Truth,
        (false, CriterionArg::ClassMixture | CriterionArg::BicBackground) => {
            ProfileSource::PosteriorMean
        }
        (false, _) => ProfileSource::Em,
    };
    let criterion = match args.criterion {
        CriterionArg::ClassMixture | CriterionArg::BicBackground => Criterion::BicWithBackground,
        CriterionArg::Bic => Criterion::Bic,
        CriterionArg::Paper => Criterion::PAPER,
    };
    let density = match heading_density(&args) {
        HeadingDensityArg::Gaussian => SampleDensity::Gaussian,
        HeadingDensityArg::Angular => SampleDensity::Angular { dt: scenario.dt },
    };
    if args.oracle {
        return run_oracle(&args, &scenario, &model, &noise, density);
    }
    let bar = progress(args.repetitions as u64, "fig11");
    let runs: Vec<Repetition> = if mixture {
        (0..args.repetitions)
            .into_par_iter()
            .map(|rep| {
                let seed = args.seed.wrapping_add(rep as u64);
                let r = mixture_repetition(&scenario, &model, &noise, seed, density, &args);
                bar.inc(1);
                r
            })
            .collect::<anyhow::Result<_>>()?
    } else {
        (0..args.repetitions)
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
                    composition: None,
                })
            })
            .collect::<anyhow::Result<_>>()?
    };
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
        f.finish()?;
    }
    let mut f = create_file(&args.output.out.join("fig11_counts.csv"))?;
    writeln!(f, "repetition,seed,n_new,classes")?;
    for (rep, r) in runs.iter().enumerate() {
        for (n, k) in r.counts.iter().enumerate() {
            writeln!(f, "{rep},{},{n},{k}", r.seed)?;
        }
    }
    f.finish()?;
    let composition: Vec<(f64, Option<f64>)> = runs.iter().filter_map(|r| r.composition).collect();
    let mean = |x: Vec<f64>| (!x.is_empty()).then(|| x.iter().sum::<f64>() / x.len() as f64);
    let new_assigned = mean(composition.iter().map(|c| c.0).collect());
    let purity = mean(composition.iter().filter_map(|c| c.1).collect());
    // counts[rep][n] = classes reported after n new objects (n = 0 before any).
    let counts: Vec<Vec<usize>> = runs.into_iter().map(|r| r.counts).collect();
    let reps = counts.len() as f64;
    let target = scenario.classes.len();
    let p_detect: Vec<f64> = (1..=max_new)
        .map(|n| counts.iter().filter(|c| c[n] == target).count() as f64 / reps)
        .collect();
    let false_birth = counts.iter().filter(|c| c[0] >= target).count() as f64 / reps;
    let name = match args.criterion {
        CriterionArg::ClassMixture => "class-mixture",
        CriterionArg::BicBackground => "bic-background",
        CriterionArg::Bic => "bic",
        CriterionArg::Paper => "paper",
    };
    report(
        &args,
        Curve {
            name,
            repetitions: counts.len(),
            p_detect,
            false_birth,
        },
        serde_json::json!({
            "true_profiles": args.true_profiles,
            "evidence": args.evidence,
            "new_objects_in_born_classes": new_assigned,
            "born_class_purity": purity,
        }),
    )?;
    if args.output.format == Format::Table {
        if let (Some(a), Some(p)) = (new_assigned, purity) {
            println!(
                "after the last object: {:.1}% of the new objects are in a class born after the first round's fit, whose members are {:.1}% new objects (means over repetitions)",
                100.0 * a,
                100.0 * p
            );
        }
    }
    Ok(())
}

/// A detection curve to report.
struct Curve {
    /// Criterion name (`default`, `bic`, `paper`, `oracle`).
    name: &'static str,
    repetitions: usize,
    /// P(new class reported) after 1, 2, .. new objects.
    p_detect: Vec<f64>,
    false_birth: f64,
}

/// Write `fig11.csv` and `fig11.svg` and print the table or JSON (with `extra`'s fields).
fn report(args: &Fig11Args, curve: Curve, extra: serde_json::Value) -> anyhow::Result<()> {
    let Curve {
        name,
        repetitions,
        p_detect,
        false_birth,
    } = curve;
    let max_new = p_detect.len();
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
    csv.finish()?;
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
            name: format!("{name} criterion, {repetitions} repetitions"),
            points: n_new
                .iter()
                .zip(&p_detect)
                .map(|(&n, &p)| (n as f64, p))
                .collect(),
            style: Style::LinePoints,
            colour: 0,
        }],
    )?;
    let per_repetition = if name == "oracle" {
        "fig11_oracle.csv"
    } else {
        "fig11_counts.csv"
    };
    match args.output.format {
        Format::Json => {
            let mut json = serde_json::json!({
                "criterion": name,
                "heading_density": format!("{:?}", heading_density(args)).to_lowercase(),
                "repetitions": repetitions,
                "n_new": n_new,
                "p_detect": p_detect,
                "false_birth_rate": false_birth,
            });
            if let (Some(j), serde_json::Value::Object(e)) = (json.as_object_mut(), extra) {
                j.extend(e);
            }
            print_json(&json)
        }
        Format::Table => {
            println!(
                "Fig. 11 ({name} criterion, {repetitions} repetitions from seed {}): P(5 classes) after n new objects",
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
            let out = args.output.out.display();
            println!("files: {out}/fig11.csv, {out}/{per_repetition}, {out}/fig11.svg");
        }
    }
    Ok(())
}

/// The heading law: `--heading-density`, else angular for the default criterion (not with
/// `--oracle`) and Gaussian for the others.
fn heading_density(args: &Fig11Args) -> HeadingDensityArg {
    args.heading_density.unwrap_or(
        if args.criterion == CriterionArg::ClassMixture && !args.oracle {
            HeadingDensityArg::Angular
        } else {
            HeadingDensityArg::Gaussian
        },
    )
}

/// Every simulated track's class and grid likelihood of its heading changes (Steps 1–2), in
/// track order.
fn heading_grids(
    scenario: &Scenario,
    model: &LinearModel,
    noise: &jmpp_core::profile::acceleration::EstimationNoise,
    seed: u64,
    density: SampleDensity,
) -> anyhow::Result<Vec<(usize, GridLikelihood)>> {
    simulate(scenario, seed)?
        .par_iter()
        .map(|t| {
            let (a, n) = heading_changes(model, noise, &t.rows, START_UP_STATES)?;
            let g = grid_likelihood(&a, &n, density)
                .ok_or_else(|| anyhow::anyhow!("track {} too short to profile", t.id))?;
            Ok((t.class, g))
        })
        .collect()
}

/// One repetition of the default criterion: every object's grid likelihood of its heading
/// changes; the known objects first (the first round), then one new object per round, each
/// round a [`MixtureRecognizer::round`].
fn mixture_repetition(
    scenario: &Scenario,
    model: &LinearModel,
    noise: &jmpp_core::profile::acceleration::EstimationNoise,
    seed: u64,
    density: SampleDensity,
    args: &Fig11Args,
) -> anyhow::Result<Repetition> {
    let new_class = scenario.classes.len() - 1;
    let grids = heading_grids(scenario, model, noise, seed, density)?;
    let profiles: Vec<(usize, MotionProfile)> = grids
        .iter()
        .map(|(c, g)| (*c, heading_only(g.posterior_mean())))
        .collect();
    // The known objects in track order, then the new ones; `order` holds their true classes.
    let mut pop = Population::new();
    let mut start = Vec::new();
    let mut order = Vec::with_capacity(grids.len());
    for ((c, g), (_, p)) in grids.iter().zip(&profiles) {
        if *c != new_class {
            pop.push(g);
            start.push(natural_features(p).to_vec());
            order.push(*c);
        }
    }
    let mut r = MixtureRecognizer::new(MixtureSettings {
        initial_classes: new_class,
        gamma: scenario.gamma,
        seed,
    });
    let mut counts = vec![r.round(&pop, &start)];
    // The classes of the first round's fit: held, with ids 0 .. (a birth at that round is
    // the youngest, not held).
    let fitted = r.held.len();
    for (c, g) in grids.iter().filter(|(c, _)| *c == new_class) {
        pop.push(g);
        order.push(*c);
        counts.push(r.round(&pop, &start));
    }
    // Which objects the classes born after the first fit hold.
    let (mut new_in_born, mut born_members, mut new_objects) = (0usize, 0usize, 0usize);
    for (c, k) in r.assignment(&pop).into_iter().zip(&order) {
        let born_later = r.ids[c] >= fitted;
        new_objects += usize::from(*k == new_class);
        born_members += usize::from(born_later);
        new_in_born += usize::from(born_later && *k == new_class);
    }
    let composition = Some((
        new_in_born as f64 / new_objects.max(1) as f64,
        (born_members > 0).then(|| new_in_born as f64 / born_members as f64),
    ));
    Ok(Repetition {
        seed,
        counts,
        objects: if args.save_features {
            profiles
        } else {
            Vec::new()
        },
        composition,
    })
}

/// `--oracle`: the likelihood-ratio test of [`jmpp_core::discover::novelty_test`] with every class's
/// true heading prior, over the same repetitions, tracks and Steps 1–2 as the recognisers.
fn run_oracle(
    args: &Fig11Args,
    scenario: &Scenario,
    model: &LinearModel,
    noise: &jmpp_core::profile::acceleration::EstimationNoise,
    density: SampleDensity,
) -> anyhow::Result<()> {
    let new_class = scenario.classes.len() - 1;
    let max_new = scenario.classes[new_class].objects;
    let priors: Vec<PriorOnGrid> = scenario
        .classes
        .iter()
        .map(|c| PriorOnGrid::new(&c.prior.heading, scenario.gamma))
        .collect();
    let known_total: usize = scenario.classes[..new_class]
        .iter()
        .map(|c| c.objects)
        .sum();
    let weights: Vec<f64> = scenario.classes[..new_class]
        .iter()
        .map(|c| c.objects as f64 / known_total as f64)
        .collect();
    let bar = progress(args.repetitions as u64, "fig11 oracle");
    // statistics[rep][n]: T after n new objects.
    let statistics: Vec<(u64, Vec<f64>)> = (0..args.repetitions)
        .into_par_iter()
        .map(|rep| {
            let seed = args.seed.wrapping_add(rep as u64);
            let ratios: Vec<(usize, f64)> = heading_grids(scenario, model, noise, seed, density)?
                .par_iter()
                .map(|(c, g)| {
                    let known: Vec<(f64, f64)> = weights
                        .iter()
                        .zip(&priors)
                        .map(|(&w, p)| (w, g.ln_marginal(p)))
                        .collect();
                    (*c, ln_ratio(g.ln_marginal(&priors[new_class]), &known))
                })
                .collect();
            let mut pool: Vec<f64> = ratios
                .iter()
                .filter(|(c, _)| *c != new_class)
                .map(|&(_, r)| r)
                .collect();
            let mut out = Vec::with_capacity(max_new + 1);
            out.push(new_class_statistic(&pool).0);
            for &(_, r) in ratios.iter().filter(|(c, _)| *c == new_class) {
                pool.push(r);
                out.push(new_class_statistic(&pool).0);
            }
            bar.inc(1);
            Ok((seed, out))
        })
        .collect::<anyhow::Result<_>>()?;
    bar.finish_and_clear();
    create_dir(&args.output.out)?;
    let mut f = create_file(&args.output.out.join("fig11_oracle.csv"))?;
    writeln!(f, "repetition,seed,n_new,statistic")?;
    for (rep, (seed, t)) in statistics.iter().enumerate() {
        for (n, x) in t.iter().enumerate() {
            writeln!(f, "{rep},{seed},{n},{x}")?;
        }
    }
    f.finish()?;
    let null: Vec<f64> = statistics.iter().map(|(_, t)| t[0]).collect();
    let threshold = novelty_test::threshold(&null, ORACLE_FALSE_ALARM)
        .ok_or_else(|| anyhow::anyhow!("--oracle needs at least one repetition"))?;
    let reps = statistics.len() as f64;
    let p_detect: Vec<f64> = (1..=max_new)
        .map(|n| statistics.iter().filter(|(_, t)| t[n] > threshold).count() as f64 / reps)
        .collect();
    let false_birth = null.iter().filter(|&&t| t > threshold).count() as f64 / reps;
    if args.output.format == Format::Table {
        println!(
            "oracle: likelihood-ratio statistic's threshold {threshold:.2} (its 95% point before any new object)"
        );
    }
    report(
        args,
        Curve {
            name: "oracle",
            repetitions: statistics.len(),
            p_detect,
            false_birth,
        },
        serde_json::json!({
            "threshold": threshold,
            "false_alarm_target": ORACLE_FALSE_ALARM,
        }),
    )
}

/// The oracle's false-alarm rate: the false-birth target.
const ORACLE_FALSE_ALARM: f64 = 0.05;
