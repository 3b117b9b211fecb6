//! Fig. 8: "The impact of measurement update rate (r) on the accuracy of motion trajectory
//! prediction". The Table 1 scenario simulated at r ∈ {1, 0.8, 0.5, 0.2} with the same seed (so
//! the same true trajectories; the observations present at a lower rate are a subset of those
//! at a higher one), Step 1 on every track, and the position RMSE of the 1-, 5- and 10-step
//! predictions made from every estimated row, per class.

use clap::Args;
use jmpp_args::model::ModelArgs;
use jmpp_args::output::{create_dir, create_file, print_json, progress, Format};
use jmpp_core::classify::rate_aware::RateAwareClassifier;
use jmpp_core::classify::registry::{channels, TRAINING_SEED_OFFSET};
use jmpp_core::classify::scorer::ClassLibrary;
use jmpp_core::eval::metrics::{mahalanobis_squared, PredictionScore};
use jmpp_core::eval::prediction::{for_each_prediction, prediction_errors, region_scale};
use jmpp_core::filter::kalman::Gaussian;
use jmpp_core::filter::tracking::filter_track;
use jmpp_core::filter::tracking::{estimate_track, predictor_for};
use jmpp_core::model::linear::LinearModel;
use jmpp_core::predict::class_aware::{
    predict_mixture, FilterBank, InputMoments, ProfileAwareKalman,
};
use jmpp_core::sim::calibration::calibrate;
use jmpp_core::sim::simulation::{simulate, Scenario, SimulatedTrack};
use jmpp_plot::{line_chart, Chart, Series, Style};
use nalgebra::Matrix3;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use std::io::Write;
use std::path::Path;

/// The rates of the figure.
pub const RATES: [f64; 4] = [1.0, 0.8, 0.5, 0.2];
/// The horizons of the figure (steps).
pub const HORIZONS: [usize; 3] = [1, 5, 10];

/// Arguments of `jmpp reproduce fig8`.
#[derive(Args, Debug)]
pub struct Fig8Args {
    #[command(flatten)]
    pub seeds: crate::SeedArgs,
    /// Add class-aware predictors beside the class-blind one, with the coverage of the 95%
    /// prediction ellipsoids: with the class estimated from the track (single filter, mixture,
    /// calibrated mixture) and with the true class.
    #[arg(long)]
    pub class_aware: bool,
    /// Observation rates r to run, each in (0, 1] (default: the figure's 1, 0.8, 0.5, 0.2).
    /// Each rate's results do not depend on which other rates are run.
    #[arg(long, value_delimiter = ',', default_values_t = RATES)]
    pub rates: Vec<f64>,
    #[command(flatten)]
    pub output: crate::OutputArgs,
    #[command(flatten)]
    pub model: ModelArgs,
}

/// The predictors compared.
pub const CLASS_BLIND: &str = "class-blind";
/// Class-aware with the class estimated from the track.
pub const CLASS_AWARE: &str = "class-aware";
/// Class-aware filter with the estimated class, predicting with the mixture over the class's
/// profiles (see `jmpp_core::predict::class_aware::predict_mixture`).
pub const CLASS_AWARE_MIXTURE: &str = "class-aware-mixture";
/// [`CLASS_AWARE_MIXTURE`] with its covariances scaled, per estimated class and horizon, so that
/// its 95% ellipsoids hold 95% of the predictions on a separate simulated calibration set at
/// the same rate (see [`jmpp_core::eval::prediction::region_scale`]).
pub const CLASS_AWARE_CALIBRATED: &str = "class-aware-calibrated";
/// Profiles drawn per class for the mixture predictor.
pub const MIXTURE_DRAWS: usize = 32;
/// Class-aware with the true class (the oracle).
pub const CLASS_AWARE_TRUE: &str = "class-aware-true-class";

/// One cell of the figure.
#[derive(Clone, Copy, Debug)]
pub struct Fig8Row {
    pub rate: f64,
    pub horizon: usize,
    /// Class number (1-based).
    pub class: usize,
    pub predictor: &'static str,
    pub score: PredictionScore,
}

type Scores = [PredictionScore; 3];
/// Per test track: its class, the class-aware estimate of it, and every predictor's scores.
type TrackScores = (usize, Option<usize>, Vec<(&'static str, Scores)>);

/// One cell over one or more seeds.
#[derive(Clone, Debug)]
pub struct Fig8Cell {
    pub rate: f64,
    pub horizon: usize,
    pub class: usize,
    pub predictor: &'static str,
    /// RMSE of each seed.
    pub rmse: Vec<f64>,
    /// 95% coverage of each seed.
    pub coverage: Vec<f64>,
    /// Predictions over all seeds.
    pub predictions: usize,
}

impl Fig8Cell {
    /// Mean and std of the RMSE over seeds.
    pub fn rmse(&self) -> (f64, f64) {
        crate::mean_std(&self.rmse)
    }
    /// Mean and std of the coverage over seeds.
    pub fn coverage(&self) -> (f64, f64) {
        crate::mean_std(&self.coverage)
    }
}

/// Collect the rows of several seeds into cells.
pub fn summarise(per_seed: &[Fig8Run]) -> Vec<Fig8Cell> {
    let mut cells: Vec<Fig8Cell> = Vec::new();
    for run in per_seed {
        for r in &run.rows {
            let i = cells.iter().position(|c| {
                c.rate == r.rate
                    && c.horizon == r.horizon
                    && c.class == r.class
                    && c.predictor == r.predictor
            });
            let i = i.unwrap_or_else(|| {
                cells.push(Fig8Cell {
                    rate: r.rate,
                    horizon: r.horizon,
                    class: r.class,
                    predictor: r.predictor,
                    rmse: vec![],
                    coverage: vec![],
                    predictions: 0,
                });
                cells.len() - 1
            });
            cells[i].rmse.push(r.score.rmse.value());
            cells[i].coverage.push(r.score.coverage());
            cells[i].predictions += r.score.rmse.count();
        }
    }
    cells
}

/// What one seed gives: the cells, and per rate how often the class-aware predictors' class
/// estimate was right and the region scales of the calibrated predictor.
#[derive(Clone, Debug, Default)]
pub struct Fig8Run {
    pub rows: Vec<Fig8Row>,
    /// `(rate, fraction of test tracks whose estimated class is the true one)`.
    pub class_accuracy: Vec<(f64, f64)>,
    /// `(rate, estimated class (1-based), horizon, κ)` of [`CLASS_AWARE_CALIBRATED`].
    pub region_scales: Vec<(f64, usize, usize, f64)>,
}

/// Run the experiment on `scenario`, its rate replaced by each of `rates` in turn (the figure's
/// are [`RATES`]); a rate's results do not depend on the others.
pub fn compute(
    scenario: &Scenario,
    model: &LinearModel,
    seed: u64,
    class_aware: bool,
    rates: &[f64],
) -> anyhow::Result<Fig8Run> {
    if let Some(r) = rates.iter().find(|r| !(**r > 0.0 && **r <= 1.0)) {
        anyhow::bail!("--rates: each rate must be in (0, 1], got {r}");
    }
    let predictor = predictor_for(model);
    let classes = scenario.classes.len();
    let library = ClassLibrary::from_scenario(scenario);
    let mut rng = ChaCha8Rng::seed_from_u64(seed.wrapping_add(CLASS_MOMENTS_SEED_OFFSET));
    let moments: Vec<InputMoments> = library
        .priors
        .iter()
        .map(|p| InputMoments::of_class(p, library.gamma, scenario.dt, 4000, &mut rng))
        .collect();
    let mixtures = InputMoments::class_draws(
        &library.priors,
        library.gamma,
        scenario.dt,
        MIXTURE_DRAWS,
        &mut rng,
    );
    let bar = progress(rates.len() as u64, "fig8");
    let mut run = Fig8Run::default();
    for &rate in rates {
        let mut s = scenario.clone();
        s.observation_rate = rate;
        let tracks = simulate(&s, seed)?;
        let aware = if class_aware {
            Some(ClassAwareSetup::new(
                &s, model, &library, &moments, &mixtures, seed,
            )?)
        } else {
            None
        };
        let per_track: Vec<TrackScores> = tracks
            .par_iter()
            .map(|t| {
                let mut out = Vec::new();
                let e = estimate_track(model, &t.rows, false)?;
                let mut acc = Scores::default();
                prediction_errors(&predictor, &e.states, &t.truth, s.dt, &HORIZONS, &mut acc);
                out.push((CLASS_BLIND, acc));
                let Some(aware) = &aware else {
                    return Ok((t.class, None, out));
                };
                let estimated = aware.classifier.estimate(&t.rows)?;
                for (name, c) in [(CLASS_AWARE, estimated), (CLASS_AWARE_TRUE, t.class)] {
                    let f = aware.filter(c);
                    let states = filter_track(&f, &t.rows);
                    let mut acc = Scores::default();
                    prediction_errors(&f, &states, &t.truth, s.dt, &HORIZONS, &mut acc);
                    out.push((name, acc));
                    if name == CLASS_AWARE {
                        // One set of mixture predictions, scored as they are and with the
                        // calibrated covariances.
                        let (mut mixture, mut calibrated) = (Scores::default(), Scores::default());
                        let scale = &aware.scales[c];
                        aware.mixture_predictions(&states, t, c, |i, e, p| {
                            mixture[i].add(e, p);
                            calibrated[i].add(e, &(p * scale[i]));
                        });
                        out.push((CLASS_AWARE_MIXTURE, mixture));
                        out.push((CLASS_AWARE_CALIBRATED, calibrated));
                    }
                }
                Ok((t.class, Some(estimated), out))
            })
            .collect::<anyhow::Result<_>>()?;
        if let Some(aware) = &aware {
            let right = per_track.iter().filter(|(c, e, _)| Some(*c) == *e).count();
            run.class_accuracy
                .push((rate, right as f64 / per_track.len() as f64));
            for (c, scales) in aware.scales.iter().enumerate() {
                for (h, k) in HORIZONS.iter().zip(scales) {
                    run.region_scales.push((rate, c + 1, *h, *k));
                }
            }
        }
        let predictors: Vec<&'static str> = per_track[0].2.iter().map(|(n, _)| *n).collect();
        for (pi, &name) in predictors.iter().enumerate() {
            for (hi, &horizon) in HORIZONS.iter().enumerate() {
                for class in 0..classes {
                    let mut score = PredictionScore::default();
                    for (_, _, acc) in per_track.iter().filter(|(c, _, _)| *c == class) {
                        score.merge(&acc[pi].1[hi]);
                    }
                    run.rows.push(Fig8Row {
                        rate,
                        horizon,
                        class: class + 1,
                        predictor: name,
                        score,
                    });
                }
            }
        }
        bar.inc(1);
    }
    bar.finish_and_clear();
    Ok(run)
}

/// What the class-aware predictors need at one rate: the class estimate
/// ([`RateAwareClassifier`], trained at this rate) and the region scales, each from simulated
/// sets of their own (never the test set).
struct ClassAwareSetup<'a> {
    model: &'a LinearModel,
    dt: f64,
    classifier: RateAwareClassifier,
    moments: &'a [InputMoments],
    mixtures: &'a [Vec<InputMoments>],
    /// `scales[estimated class][horizon index]`: κ of [`region_scale`].
    scales: Vec<[f64; HORIZONS.len()]>,
}

impl<'a> ClassAwareSetup<'a> {
    /// Train the class estimate on [`SIDE_SET_OBJECTS_PER_CLASS`] simulated objects per class
    /// at this rate (the filter bank over the mixture predictor's profiles, the estimation
    /// noise of smoothed states calibrated at this rate); then on a second simulated set,
    /// estimate each object's class, predict with the mixture predictor, and take per
    /// estimated class and horizon the covariance scale that makes its 95% ellipsoids hold
    /// 95% of that set's predictions.
    fn new(
        s: &Scenario,
        model: &'a LinearModel,
        library: &ClassLibrary,
        moments: &'a [InputMoments],
        mixtures: &'a [Vec<InputMoments>],
        seed: u64,
    ) -> anyhow::Result<Self> {
        let side_set = |offset: u64| {
            let mut side = s.clone();
            for c in &mut side.classes {
                c.objects = SIDE_SET_OBJECTS_PER_CLASS;
            }
            simulate(&side, seed.wrapping_add(offset))
        };
        let mut classifier = RateAwareClassifier::new(
            model,
            calibrate(s, model, true, seed),
            channels(s.dimensions),
            FilterBank::new(model, mixtures.to_vec(), s.dt),
        );
        classifier.train_on_simulated(
            s,
            SIDE_SET_OBJECTS_PER_CLASS,
            seed.wrapping_add(TRAINING_SEED_OFFSET),
        )?;
        let mut setup = ClassAwareSetup {
            model,
            dt: s.dt,
            classifier,
            moments,
            mixtures,
            scales: vec![[1.0; HORIZONS.len()]; library.len()],
        };
        let held_out = side_set(REGION_SEED_OFFSET)?;
        let distances: Vec<(usize, [Vec<f64>; HORIZONS.len()])> = held_out
            .par_iter()
            .map(|t| {
                let c = setup.classifier.estimate(&t.rows)?;
                let states = filter_track(&setup.filter(c), &t.rows);
                let mut d: [Vec<f64>; HORIZONS.len()] = Default::default();
                setup.mixture_predictions(&states, t, c, |i, e, p| {
                    d[i].push(mahalanobis_squared(e, p))
                });
                Ok((c, d))
            })
            .collect::<anyhow::Result<_>>()?;
        for (c, scales) in setup.scales.iter_mut().enumerate() {
            for (i, k) in scales.iter_mut().enumerate() {
                let mut pooled: Vec<f64> = distances
                    .iter()
                    .filter(|(e, _)| *e == c)
                    .flat_map(|(_, d)| d[i].iter().copied())
                    .collect();
                *k = region_scale(&mut pooled).unwrap_or(1.0);
            }
        }
        Ok(setup)
    }

    /// The class-aware filter of class `c`.
    fn filter(&self, c: usize) -> ProfileAwareKalman {
        ProfileAwareKalman::new(self.model, self.moments[c], self.dt)
    }

    /// The mixture predictions of class `c` from every filtered state, each visited as in
    /// [`for_each_prediction`].
    fn mixture_predictions(
        &self,
        states: &[(usize, Gaussian)],
        t: &SimulatedTrack,
        c: usize,
        visit: impl FnMut(usize, [f64; 3], &Matrix3<f64>),
    ) {
        let mut scratch = Vec::new();
        for_each_prediction(
            |g, reach, buf| {
                predict_mixture(
                    self.model,
                    &self.mixtures[c],
                    g,
                    self.dt,
                    reach,
                    buf,
                    &mut scratch,
                )
            },
            states,
            &t.truth,
            &HORIZONS,
            visit,
        );
    }
}

/// Objects per class in each simulated side set of the class-aware predictors (the class
/// estimator's training set and the region calibration set).
pub const SIDE_SET_OBJECTS_PER_CLASS: usize = 100;
/// Seed offset of the region calibration set.
const REGION_SEED_OFFSET: u64 = 4_000_037;

/// Seed offset of the Monte Carlo draws behind the class moments.
const CLASS_MOMENTS_SEED_OFFSET: u64 = 3_000_017;

/// Write fig8.csv and fig8.svg into `dir`.
pub fn write(rows: &[Fig8Cell], dir: &Path, title: &str) -> anyhow::Result<()> {
    let mut csv = create_file(&dir.join("fig8.csv"))?;
    writeln!(
        csv,
        "predictor,rate,horizon,class,rmse,rmse_std,coverage95,coverage95_std,seeds,predictions"
    )?;
    for r in rows {
        writeln!(
            csv,
            "{},{},{},{},{},{},{},{},{},{}",
            r.predictor,
            r.rate,
            r.horizon,
            r.class,
            r.rmse().0,
            r.rmse().1,
            r.coverage().0,
            r.coverage().1,
            r.rmse.len(),
            r.predictions
        )?;
    }
    csv.finish()?;
    let classes = rows.iter().map(|r| r.class).max().unwrap_or(0);
    let mut series = Vec::new();
    for class in 1..=classes {
        for (hi, &h) in HORIZONS.iter().enumerate() {
            series.push(Series {
                name: format!("class {class}, {h}-step (class-blind)"),
                points: rows
                    .iter()
                    .filter(|r| r.class == class && r.horizon == h && r.predictor == CLASS_BLIND)
                    .map(|r| (r.rate, r.rmse().0))
                    .collect(),
                style: [Style::LinePoints, Style::Dashed, Style::Line][hi],
                colour: class - 1,
            });
            let aware: Vec<(f64, f64)> = rows
                .iter()
                .filter(|r| r.class == class && r.horizon == h && r.predictor == CLASS_AWARE)
                .map(|r| (r.rate, r.rmse().0))
                .collect();
            if !aware.is_empty() && h == 1 {
                series.push(Series {
                    name: format!("class {class}, 1-step (class-aware)"),
                    points: aware,
                    style: Style::Points,
                    colour: class + 2,
                });
            }
        }
    }
    line_chart(
        &dir.join("fig8.svg"),
        &Chart {
            title,
            x_label: "measurement update rate r",
            y_label: "position RMSE (m)",
            log_y: true,
            equal_aspect: false,
            legend_outside: true,
        },
        &series,
    )?;
    Ok(())
}

/// The JSON of the figure: `{"rows": [{"rate", "horizon", "class", "rmse"}]}`.
pub fn to_json(rows: &[Fig8Cell]) -> serde_json::Value {
    serde_json::json!({
        "rows": rows.iter().map(|r| serde_json::json!({
            "rate": r.rate, "horizon": r.horizon, "class": r.class, "predictor": r.predictor,
            "rmse": r.rmse().0, "rmse_std": r.rmse().1,
            "coverage95": r.coverage().0, "coverage95_std": r.coverage().1,
            "seeds": r.rmse.len(), "predictions": r.predictions,
        })).collect::<Vec<_>>(),
    })
}

/// Print the figure as a table: one line per (predictor, rate, horizon), one column per
/// class; with class-aware rows, the 95% coverage beside each RMSE.
pub fn print_table(rows: &[Fig8Cell]) {
    let classes = rows.iter().map(|r| r.class).max().unwrap_or(0);
    let mut predictors: Vec<&str> = Vec::new();
    for r in rows {
        if !predictors.contains(&r.predictor) {
            predictors.push(r.predictor);
        }
    }
    let with_coverage = predictors.len() > 1;
    print!("{:<24} {:>5} {:>3}", "predictor", "rate", "h");
    for c in 1..=classes {
        print!(
            " {:>16}",
            if with_coverage {
                format!("class {c} rmse/cov")
            } else {
                format!("class {c}")
            }
        );
    }
    println!();
    let rates = distinct_rates(rows.iter().map(|r| r.rate));
    for p in &predictors {
        for &rate in &rates {
            for h in HORIZONS {
                print!("{p:<24} {rate:>5} {h:>3}");
                for c in 1..=classes {
                    let r = rows
                        .iter()
                        .find(|r| {
                            r.predictor == *p && r.rate == rate && r.horizon == h && r.class == c
                        })
                        .expect("every cell computed");
                    if with_coverage {
                        print!(
                            " {:>16}",
                            format!("{:.2} / {:.3}", r.rmse().0, r.coverage().0)
                        );
                    } else {
                        print!(" {:>16.2}", r.rmse().0);
                    }
                }
                println!();
            }
        }
    }
}

/// The distinct rates of `rates`, in their first order.
fn distinct_rates(rates: impl Iterator<Item = f64>) -> Vec<f64> {
    let mut out: Vec<f64> = Vec::new();
    for r in rates {
        if !out.contains(&r) {
            out.push(r);
        }
    }
    out
}

/// Per rate, mean and std over seeds of the class estimate's accuracy.
pub fn class_accuracy(per_seed: &[Fig8Run]) -> Vec<(f64, (f64, f64))> {
    let accuracies = || per_seed.iter().flat_map(|run| &run.class_accuracy);
    distinct_rates(accuracies().map(|(r, _)| *r))
        .into_iter()
        .map(|rate| {
            let v: Vec<f64> = accuracies()
                .filter(|(r, _)| *r == rate)
                .map(|(_, a)| *a)
                .collect();
            (rate, crate::mean_std(&v))
        })
        .collect()
}

pub fn run(args: Fig8Args) -> anyhow::Result<()> {
    let model = args.model.model()?;
    let seeds = args.seeds.list();
    let per_seed = seeds
        .iter()
        .map(|&seed| {
            compute(
                &Scenario::paper(),
                &model,
                seed,
                args.class_aware,
                &args.rates,
            )
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    let rows = summarise(&per_seed);
    create_dir(&args.output.out)?;
    write(
        &rows,
        &args.output.out,
        "Fig. 8: prediction RMSE against update rate r",
    )?;
    match args.output.format {
        Format::Json => {
            let mut json = to_json(&rows);
            json["class_accuracy"] = class_accuracy(&per_seed)
                .iter()
                .map(|(rate, (m, sd))| serde_json::json!({"rate": rate, "accuracy": m, "accuracy_std": sd}))
                .collect();
            json["region_scales"] = per_seed
                .iter()
                .zip(&seeds)
                .flat_map(|(run, seed)| {
                    run.region_scales.iter().map(move |(rate, class, h, k)| {
                        serde_json::json!({"seed": seed, "rate": rate, "estimated_class": class,
                            "horizon": h, "scale": k})
                    })
                })
                .collect();
            print_json(&json)
        }
        Format::Table => {
            println!(
                "Fig. 8 (seeds {seeds:?}): position RMSE (m) of k-step predictions, mean over seeds"
            );
            print_table(&rows);
            for (rate, (m, sd)) in class_accuracy(&per_seed) {
                println!("class estimate of the class-aware predictors at r = {rate}: {m:.3} ± {sd:.3} right");
            }
            println!(
                "files: {0}/fig8.csv, {0}/fig8.svg",
                args.output.out.display()
            );
        }
    }
    Ok(())
}
