//! Fig. 8: "The impact of measurement update rate (r) on the accuracy of motion trajectory
//! prediction". The Table 1 scenario simulated at r ∈ {1, 0.8, 0.5, 0.2} with the same seed (so
//! the same true trajectories; the observations present at a lower rate are a subset of those
//! at a higher one), Step 1 on every track, and the position RMSE of the 1-, 5- and 10-step
//! predictions made from every estimated row, per class.

use crate::model_args::ModelArgs;
use crate::report::{create_dir, create_file, print_json, progress, Format};
use clap::Args;
use jmpp_core::evaluation::prediction_errors;
use jmpp_core::metrics::PositionRmse;
use jmpp_core::model::LinearModel;
use jmpp_core::simulation::{simulate, Scenario};
use jmpp_core::tracking::{estimate_track, predictor_for};
use jmpp_plot::{line_chart, Chart, Series, Style};
use rayon::prelude::*;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The rates of the figure.
pub const RATES: [f64; 4] = [1.0, 0.8, 0.5, 0.2];
/// The horizons of the figure (steps).
pub const HORIZONS: [usize; 3] = [1, 5, 10];

/// Arguments of `jmpp reproduce fig8`.
#[derive(Args, Debug)]
pub struct Fig8Args {
    /// Random seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Directory for fig8.csv and fig8.svg.
    #[arg(long, default_value = "jmpp-reproduce")]
    pub out: PathBuf,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    pub format: Format,
    #[command(flatten)]
    pub model: ModelArgs,
}

/// One cell of the figure.
#[derive(Clone, Copy, Debug)]
pub struct Fig8Row {
    pub rate: f64,
    pub horizon: usize,
    /// Class number (1-based).
    pub class: usize,
    pub rmse: PositionRmse,
}

/// Run the experiment on `scenario` (its rate is replaced by each of [`RATES`]).
pub fn compute(
    scenario: &Scenario,
    model: &LinearModel,
    seed: u64,
) -> anyhow::Result<Vec<Fig8Row>> {
    let predictor = predictor_for(model);
    let classes = scenario.classes.len();
    let bar = progress(RATES.len() as u64, "fig8");
    let mut rows = Vec::new();
    for rate in RATES {
        let mut s = scenario.clone();
        s.observation_rate = rate;
        let tracks = simulate(&s, seed)?;
        let per_track: Vec<(usize, [PositionRmse; 3])> = tracks
            .par_iter()
            .map(|t| {
                let mut acc = [PositionRmse::default(); 3];
                let e = estimate_track(model, &t.rows, false)?;
                prediction_errors(&predictor, &e.states, &t.truth, s.dt, &HORIZONS, &mut acc);
                Ok((t.class, acc))
            })
            .collect::<anyhow::Result<_>>()?;
        for (hi, &horizon) in HORIZONS.iter().enumerate() {
            for class in 0..classes {
                let mut rmse = PositionRmse::default();
                for (_, acc) in per_track.iter().filter(|(c, _)| *c == class) {
                    rmse.merge(&acc[hi]);
                }
                rows.push(Fig8Row {
                    rate,
                    horizon,
                    class: class + 1,
                    rmse,
                });
            }
        }
        bar.inc(1);
    }
    bar.finish_and_clear();
    Ok(rows)
}

/// Write fig8.csv and fig8.svg into `dir`.
pub fn write(rows: &[Fig8Row], dir: &Path, title: &str) -> anyhow::Result<()> {
    let mut csv = create_file(&dir.join("fig8.csv"))?;
    writeln!(csv, "rate,horizon,class,rmse,predictions")?;
    for r in rows {
        writeln!(
            csv,
            "{},{},{},{},{}",
            r.rate,
            r.horizon,
            r.class,
            r.rmse.value(),
            r.rmse.count()
        )?;
    }
    csv.flush()?;
    let classes = rows.iter().map(|r| r.class).max().unwrap_or(0);
    let mut series = Vec::new();
    for class in 1..=classes {
        for (hi, &h) in HORIZONS.iter().enumerate() {
            series.push(Series {
                name: format!("class {class}, {h}-step"),
                points: rows
                    .iter()
                    .filter(|r| r.class == class && r.horizon == h)
                    .map(|r| (r.rate, r.rmse.value()))
                    .collect(),
                style: [Style::LinePoints, Style::Dashed, Style::Line][hi],
                colour: class - 1,
            });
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
pub fn to_json(rows: &[Fig8Row]) -> serde_json::Value {
    serde_json::json!({
        "rows": rows.iter().map(|r| serde_json::json!({
            "rate": r.rate, "horizon": r.horizon, "class": r.class,
            "rmse": r.rmse.value(), "predictions": r.rmse.count(),
        })).collect::<Vec<_>>(),
    })
}

/// Print the figure as a table: one line per (rate, horizon), one column per class.
pub fn print_table(rows: &[Fig8Row]) {
    let classes = rows.iter().map(|r| r.class).max().unwrap_or(0);
    print!("{:>6} {:>8}", "rate", "horizon");
    for c in 1..=classes {
        print!(" {:>12}", format!("class {c}"));
    }
    println!();
    for rate in RATES {
        for h in HORIZONS {
            print!("{rate:>6} {h:>8}");
            for c in 1..=classes {
                let r = rows
                    .iter()
                    .find(|r| r.rate == rate && r.horizon == h && r.class == c)
                    .expect("every cell computed");
                print!(" {:>12.2}", r.rmse.value());
            }
            println!();
        }
    }
}

pub fn run(args: Fig8Args) -> anyhow::Result<()> {
    let model = args.model.model()?;
    let rows = compute(&Scenario::paper(), &model, args.seed)?;
    create_dir(&args.out)?;
    write(
        &rows,
        &args.out,
        "Fig. 8: prediction RMSE against update rate r",
    )?;
    match args.format {
        Format::Json => print_json(&to_json(&rows)),
        Format::Table => {
            println!(
                "Fig. 8 (seed {}): position RMSE (m) of k-step predictions",
                args.seed
            );
            print_table(&rows);
            println!("files: {0}/fig8.csv, {0}/fig8.svg", args.out.display());
        }
    }
    Ok(())
}
