//! `jmpp track`: Step 1 on an observations CSV.

use crate::model_args::ModelArgs;
use crate::report::{create_file, print_json, Format};
use anyhow::Context;
use clap::Args;
use jmpp_core::observation::Observation;
use jmpp_core::tracking::{estimate_track, predict_ahead, predictor_for, TrackEstimates};
use jmpp_io::observations::{read_observations, BadRows, ReadReport, Track};
use jmpp_io::states::{write_prediction_row, write_state_row, PREDICTIONS_HEADER, STATES_HEADER};
use rayon::prelude::*;
use std::io::Write;
use std::path::PathBuf;

/// Arguments of `jmpp track`.
#[derive(Args, Debug)]
pub struct TrackArgs {
    /// Observations CSV (`track_id,t,x,y,z`; empty x,y,z where missing, empty z for 2D).
    pub file: PathBuf,
    /// Where to write the filtered states CSV.
    #[arg(long, short, default_value = "states.csv")]
    pub out: PathBuf,
    /// Run the Rauch–Tung–Striebel smoother after the filter (offline use).
    #[arg(long)]
    pub smooth: bool,
    /// Also write k-step predictions for k = 1..H from every estimated row.
    #[arg(long, default_value_t = 0)]
    pub horizon: usize,
    /// Where to write predictions (with --horizon).
    #[arg(long, default_value = "predictions.csv")]
    pub predictions: PathBuf,
    /// Prediction step (s); default: each track's median row interval.
    #[arg(long)]
    pub step: Option<f64>,
    /// Where to write input estimates (with --unknown-input estimated).
    #[arg(long)]
    pub inputs: Option<PathBuf>,
    /// Skip bad rows (counted and reported) instead of stopping at the first.
    #[arg(long)]
    pub skip_bad: bool,
    /// Output format of the summary.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    pub format: Format,
    #[command(flatten)]
    pub model: ModelArgs,
}

/// The median interval between consecutive rows (1 s for a track of one row).
pub fn median_step(rows: &[Observation]) -> f64 {
    let mut d: Vec<f64> = rows.windows(2).map(|w| w[1].t - w[0].t).collect();
    if d.is_empty() {
        return 1.0;
    }
    d.sort_by(f64::total_cmp);
    d[d.len() / 2]
}

pub fn run(args: TrackArgs) -> anyhow::Result<()> {
    let model = args.model.model()?;
    if let Some(step) = args.step {
        anyhow::ensure!(
            step.is_finite() && step > 0.0,
            "--step must be positive, got {step}"
        );
    }
    let bad = if args.skip_bad {
        BadRows::Skip
    } else {
        BadRows::Fail
    };
    let (tracks, report): (Vec<Track>, ReadReport) = read_observations(&args.file, bad)?;
    if args.skip_bad || report.skipped_total() > 0 {
        eprintln!("{}: {}", args.file.display(), report.summary());
    }
    let estimates: Vec<TrackEstimates> = tracks
        .par_iter()
        .map(|t| estimate_track(&model, &t.rows, args.smooth))
        .collect::<Result<_, _>>()?;

    let mut out = create_file(&args.out)?;
    writeln!(out, "{STATES_HEADER}")?;
    for (t, e) in tracks.iter().zip(&estimates) {
        for (i, g) in &e.states {
            let row = &t.rows[*i];
            write_state_row(&mut out, &t.id, row.t, row.measurement.is_some(), g)?;
        }
    }
    out.flush()
        .with_context(|| format!("writing {}", args.out.display()))?;

    let mut prediction_rows = 0usize;
    if args.horizon > 0 {
        let predictor = predictor_for(&model);
        let mut out = create_file(&args.predictions)?;
        writeln!(out, "{PREDICTIONS_HEADER}")?;
        let mut buffer = Vec::with_capacity(args.horizon);
        for (t, e) in tracks.iter().zip(&estimates) {
            let step = args.step.unwrap_or_else(|| median_step(&t.rows));
            for (i, g) in &e.states {
                let t0 = t.rows[*i].t;
                predict_ahead(&predictor, g, step, args.horizon, &mut buffer);
                for (k, p) in buffer.iter().enumerate() {
                    let h = k + 1;
                    write_prediction_row(&mut out, &t.id, t0, h, t0 + h as f64 * step, p)?;
                    prediction_rows += 1;
                }
            }
        }
        out.flush()
            .with_context(|| format!("writing {}", args.predictions.display()))?;
    }

    if let Some(path) = &args.inputs {
        let mut out = create_file(path)?;
        writeln!(out, "track_id,t,estimated,ax,ay,az,var_ax,var_ay,var_az")?;
        for (t, e) in tracks.iter().zip(&estimates) {
            let Some(inputs) = &e.inputs else {
                anyhow::bail!("--inputs needs --unknown-input estimated");
            };
            for ((i, _), a) in e.states.iter().zip(inputs) {
                writeln!(
                    out,
                    "{},{},{},{},{},{},{},{},{}",
                    t.id,
                    t.rows[*i].t,
                    u8::from(a.estimated),
                    a.input.x,
                    a.input.y,
                    a.input.z,
                    a.variance.x,
                    a.variance.y,
                    a.variance.z
                )?;
            }
        }
        out.flush()?;
    }

    let states: usize = estimates.iter().map(|e| e.states.len()).sum();
    let unestimated: usize = estimates
        .iter()
        .map(|e| e.rows_before_first_measurement)
        .sum();
    let skipped: serde_json::Map<String, serde_json::Value> = report
        .skipped
        .iter()
        .map(|(p, n)| (p.name().to_string(), (*n).into()))
        .collect();
    match args.format {
        Format::Json => print_json(&serde_json::json!({
            "file": args.file,
            "tracks": tracks.len(),
            "rows": report.rows,
            "rows_used": report.used,
            "rows_skipped": skipped,
            "rows_before_first_measurement": unestimated,
            "states": states,
            "states_file": args.out,
            "predictions": prediction_rows,
        })),
        Format::Table => {
            println!("tracks                         {}", tracks.len());
            println!(
                "rows read / used               {} / {}",
                report.rows, report.used
            );
            for (k, v) in &skipped {
                println!("rows skipped ({k:<17}) {v}");
            }
            println!("rows before first measurement  {unestimated}");
            println!(
                "states written                 {states} -> {}",
                args.out.display()
            );
            if args.horizon > 0 {
                println!(
                    "predictions written            {prediction_rows} -> {}",
                    args.predictions.display()
                );
            }
        }
    }
    Ok(())
}
