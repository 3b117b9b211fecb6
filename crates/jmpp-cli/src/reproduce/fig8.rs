//! Fig. 8: "The impact of measurement update rate (r) on the accuracy of motion trajectory
//! prediction". The Table 1 scenario simulated at r ∈ {1, 0.8, 0.5, 0.2} with the same seed (so
//! the same true trajectories; the observations present at a lower rate are a subset of those
//! at a higher one), Step 1 on every track, and the position RMSE of the 1-, 5- and 10-step
//! predictions made from every estimated row, per class.

use super::classes::{calibration, MARGINAL_DRAWS};
use crate::model_args::ModelArgs;
use crate::report::{create_dir, create_file, print_json, progress, Format};
use clap::Args;
use jmpp_core::acceleration::extract;
use jmpp_core::class_aware::{predict_mixture, InputMoments, ProfileAwareKalman};
use jmpp_core::classify::{
    argmax, object_evidence, Channel, ClassLibrary, ClassScorer, MarginalLikelihood,
};
use jmpp_core::evaluation::{prediction_errors, score_predictions};
use jmpp_core::metrics::PredictionScore;
use jmpp_core::model::LinearModel;
use jmpp_core::profile_fit::FitOptions;
use jmpp_core::simulation::{simulate, Scenario};
use jmpp_core::tracking::filter_track;
use jmpp_core::tracking::{estimate_track, predictor_for};
use jmpp_plot::{line_chart, Chart, Series, Style};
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
    pub seeds: super::SeedArgs,
    /// Add class-aware predictors beside the class-blind one, with the coverage of the 95%
    /// prediction ellipsoids: the class estimated by `jmpp-marginal`, and the true class.
    #[arg(long)]
    pub class_aware: bool,
    #[command(flatten)]
    pub output: super::OutputArgs,
    #[command(flatten)]
    pub model: ModelArgs,
}

/// The predictors compared.
pub const CLASS_BLIND: &str = "class-blind";
/// Class-aware with the class estimated from the track.
pub const CLASS_AWARE: &str = "class-aware";
/// Class-aware filter with the estimated class, predicting with the mixture over the class's
/// profiles (see `jmpp_core::class_aware::predict_mixture`).
pub const CLASS_AWARE_MIXTURE: &str = "class-aware-mixture";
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
        super::mean_std(&self.rmse)
    }
    /// Mean and std of the coverage over seeds.
    pub fn coverage(&self) -> (f64, f64) {
        super::mean_std(&self.coverage)
    }
}

/// Collect the rows of several seeds into cells.
pub fn summarise(per_seed: &[Vec<Fig8Row>]) -> Vec<Fig8Cell> {
    let mut cells: Vec<Fig8Cell> = Vec::new();
    for rows in per_seed {
        for r in rows {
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

/// Run the experiment on `scenario` (its rate is replaced by each of [`RATES`]).
pub fn compute(
    scenario: &Scenario,
    model: &LinearModel,
    seed: u64,
    class_aware: bool,
) -> anyhow::Result<Vec<Fig8Row>> {
    let predictor = predictor_for(model);
    let classes = scenario.classes.len();
    let library = ClassLibrary::from_scenario(scenario);
    let mut rng = ChaCha8Rng::seed_from_u64(seed.wrapping_add(CLASS_MOMENTS_SEED_OFFSET));
    let moments: Vec<InputMoments> = library
        .priors
        .iter()
        .map(|p| InputMoments::of_class(p, library.gamma, scenario.dt, 4000, &mut rng))
        .collect();
    let mixtures: Vec<Vec<InputMoments>> = library
        .priors
        .iter()
        .map(|p| {
            (0..MIXTURE_DRAWS)
                .map(|_| InputMoments::of_profile(&p.sample(library.gamma, &mut rng), scenario.dt))
                .collect()
        })
        .collect();
    let classifier =
        MarginalLikelihood::new(&library, vec![Channel::Heading], MARGINAL_DRAWS, seed);
    let bar = progress(RATES.len() as u64, "fig8");
    let mut rows = Vec::new();
    for rate in RATES {
        let mut s = scenario.clone();
        s.observation_rate = rate;
        let tracks = simulate(&s, seed)?;
        // The class-aware predictor profiles RTS-smoothed states: with missing rows the filtered
        // velocity only changes at measured rows, which piles several steps' turns into one
        // sample; the smoother spreads them back.
        let noise = if class_aware {
            Some(calibration(&s, model, true, seed))
        } else {
            None
        };
        let per_track: Vec<(usize, Vec<(&'static str, Scores)>)> = tracks
            .par_iter()
            .map(|t| {
                let mut out = Vec::new();
                let e = estimate_track(model, &t.rows, false)?;
                let mut acc = Scores::default();
                prediction_errors(&predictor, &e.states, &t.truth, s.dt, &HORIZONS, &mut acc);
                out.push((CLASS_BLIND, acc));
                if let Some(noise) = &noise {
                    let times: Vec<f64> = t.rows.iter().map(|r| r.t).collect();
                    let smoothed = estimate_track(model, &t.rows, true)?.states;
                    let evidence =
                        object_evidence(extract(&smoothed, &times), noise, &FitOptions::default());
                    let estimated = argmax(&classifier.log_likelihoods(&evidence));
                    for (name, c) in [(CLASS_AWARE, estimated), (CLASS_AWARE_TRUE, t.class)] {
                        let f = ProfileAwareKalman::new(model, moments[c], s.dt);
                        let states = filter_track(&f, &t.rows);
                        let mut acc = Scores::default();
                        prediction_errors(&f, &states, &t.truth, s.dt, &HORIZONS, &mut acc);
                        out.push((name, acc));
                        if name == CLASS_AWARE {
                            let mut acc = Scores::default();
                            let mut scratch = Vec::new();
                            score_predictions(
                                |g, reach, buf| {
                                    predict_mixture(
                                        model,
                                        &mixtures[c],
                                        g,
                                        s.dt,
                                        reach,
                                        buf,
                                        &mut scratch,
                                    )
                                },
                                &states,
                                &t.truth,
                                &HORIZONS,
                                &mut acc,
                            );
                            out.push((CLASS_AWARE_MIXTURE, acc));
                        }
                    }
                }
                Ok((t.class, out))
            })
            .collect::<anyhow::Result<_>>()?;
        let predictors: Vec<&'static str> = per_track[0].1.iter().map(|(n, _)| *n).collect();
        for (pi, &name) in predictors.iter().enumerate() {
            for (hi, &horizon) in HORIZONS.iter().enumerate() {
                for class in 0..classes {
                    let mut score = PredictionScore::default();
                    for (_, acc) in per_track.iter().filter(|(c, _)| *c == class) {
                        score.merge(&acc[pi].1[hi]);
                    }
                    rows.push(Fig8Row {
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
    Ok(rows)
}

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
    csv.flush()?;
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
    for p in &predictors {
        for rate in RATES {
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

pub fn run(args: Fig8Args) -> anyhow::Result<()> {
    let model = args.model.model()?;
    let seeds = args.seeds.list();
    let per_seed = seeds
        .iter()
        .map(|&seed| compute(&Scenario::paper(), &model, seed, args.class_aware))
        .collect::<anyhow::Result<Vec<_>>>()?;
    let rows = summarise(&per_seed);
    create_dir(&args.output.out)?;
    write(
        &rows,
        &args.output.out,
        "Fig. 8: prediction RMSE against update rate r",
    )?;
    match args.output.format {
        Format::Json => print_json(&to_json(&rows)),
        Format::Table => {
            println!(
                "Fig. 8 (seeds {seeds:?}): position RMSE (m) of k-step predictions, mean over seeds"
            );
            print_table(&rows);
            println!(
                "files: {0}/fig8.csv, {0}/fig8.svg",
                args.output.out.display()
            );
        }
    }
    Ok(())
}
