//! `jmpp track`: Step 1 on an observations CSV.

use crate::input::InputArgs;
use anyhow::Context;
use clap::Args;
use jmpp_args::model::ModelArgs;
use jmpp_args::output::{create_file, print_json, Format};
use jmpp_core::filter::tracking::{
    estimate_track, estimate_track_gated, predict_ahead, predictor_for, GateReport,
};
use jmpp_core::model::linear::InputTreatment;
use jmpp_core::model::observation::median_interval;
use jmpp_io::csv_text::report_field;
use jmpp_io::states::{write_prediction_row, write_state_row, PREDICTIONS_HEADER, STATES_HEADER};
use rayon::prelude::*;
use std::io::Write;
use std::path::PathBuf;

/// Arguments of `jmpp track`.
#[derive(Args, Debug)]
pub struct TrackArgs {
    #[command(flatten)]
    pub input: InputArgs,
    /// Innovation gate: reject measurements whose normalised innovation squared is beyond the
    /// chi-square quantile of this upper-tail probability (e.g. 0.001); off by default.
    #[arg(long)]
    pub gate: Option<f64>,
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
    /// Output format of the summary.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    pub format: Format,
    #[command(flatten)]
    pub model: ModelArgs,
}

pub fn run(args: TrackArgs) -> anyhow::Result<()> {
    let model = args.model.model()?;
    if let Some(step) = args.step {
        anyhow::ensure!(
            step.is_finite() && step > 0.0,
            "--step must be positive, got {step}"
        );
    }
    let gate = jmpp_args::model::gate_from_tail(args.gate)?;
    anyhow::ensure!(
        gate.is_none() || !args.smooth,
        "--gate and --smooth cannot be combined yet"
    );
    anyhow::ensure!(
        args.inputs.is_none() || matches!(model.input, InputTreatment::Estimated { .. }),
        "--inputs needs --unknown-input estimated"
    );
    anyhow::ensure!(
        args.horizon <= 10_000,
        "--horizon must be at most 10000 steps, got {}",
        args.horizon
    );
    let mut outputs = vec![("--out", args.out.as_path())];
    if args.horizon > 0 {
        outputs.push(("--predictions", args.predictions.as_path()));
    }
    if let Some(p) = &args.inputs {
        outputs.push(("--inputs", p.as_path()));
    }
    jmpp_args::output::check_outputs(&args.input.files, &outputs)?;
    let busy = jmpp_args::output::working("track: filtering");
    let run = TrackRun {
        args: &args,
        model: &model,
        gate: gate.as_ref(),
    };
    // Track by track where the files allow it (memory bounded by the largest track), else
    // every track in memory; the outputs are the same bytes.
    let mut writer = run.writer()?;
    let streamed = args
        .input
        .for_each_clean_track(true, |_, t| writer.push(t))?;
    let by_track = streamed.is_some();
    let (input, writer) = match streamed {
        Some(input) => (input, writer),
        None => {
            drop(writer);
            let mut writer = run.writer()?;
            let mut input = args.input.read_clean()?;
            for t in std::mem::take(&mut input.tracks) {
                writer.push(t)?;
            }
            (input, writer)
        }
    };
    let Totals {
        tracks,
        states,
        predictions: prediction_rows,
        unestimated,
        gated,
    } = writer.finish()?;
    let accounting = input.accounting(&args.input);
    busy.finish_and_clear();
    match args.format {
        Format::Json => print_json(&accounting.beside(serde_json::json!({
            "read": if by_track { "by_track" } else { "whole" },
            "tracks": tracks,
            "gate": {
                "rejected": gated.rejected,
                "restarts": gated.restarts,
            },
            "rows_before_first_measurement": unestimated,
            "process_noise": process_noise_json(&model),
            "states": states,
            "states_file": args.out,
            "smoothed": args.smooth,
            "predictions": prediction_rows,
            "predictions_file": (args.horizon > 0).then_some(&args.predictions),
            "inputs_file": args.inputs,
        }))),
        Format::Table => {
            let row = |label: &str, value: &dyn std::fmt::Display| println!("{label:<31}{value}");
            row("tracks", &tracks);
            accounting.print();
            if gate.is_some() {
                row(
                    "gated outliers / restarts",
                    &format!("{} / {}", gated.rejected, gated.restarts),
                );
            }
            row("rows before first measurement", &unestimated);
            row(
                if args.smooth {
                    "smoothed states written"
                } else {
                    "states written"
                },
                &format!("{states} -> {}", args.out.display()),
            );
            if args.horizon > 0 {
                row(
                    "predictions written",
                    &format!("{prediction_rows} -> {}", args.predictions.display()),
                );
            }
            if let Some(p) = &args.inputs {
                row("input estimates written", &format!("-> {}", p.display()));
            }
        }
    }
    Ok(())
}

/// The process noise the filter adds over one second, with the folded input in it: `Q` of the
/// model plus the input's velocity random walk (`--input-variance`), as a 6×6 matrix.
fn process_noise_json(model: &jmpp_core::model::linear::LinearModel) -> serde_json::Value {
    let input = model.input.folded_variance();
    let q = model.process.matrix(1.0, input);
    serde_json::json!({
        "dt": 1.0,
        "folded_input_variance": input,
        "effective_q": (0..6).map(|i| (0..6).map(|j| q[(i, j)]).collect::<Vec<f64>>()).collect::<Vec<_>>(),
        "prior": model.initiation.prior,
    })
}

/// What `jmpp track` writes each track with.
struct TrackRun<'a> {
    args: &'a TrackArgs,
    model: &'a jmpp_core::model::linear::LinearModel,
    gate: Option<&'a jmpp_core::filter::tracking::Gate>,
}

/// Rows of tracks filtered together (in parallel) before they are written: bounds the
/// states held at once (about 340 bytes each) without starving the threads.
const BATCH_ROWS: usize = 200_000;

impl TrackRun<'_> {
    /// Filter (and smooth, gate, predict) one track and write its rows as text.
    fn track_text(&self, t: &jmpp_core::model::observation::Track) -> anyhow::Result<TrackText> {
        let TrackRun { args, model, gate } = *self;
        let (e, gated) = match gate {
            Some(g) => estimate_track_gated(model, &t.rows, g)?,
            None => (
                estimate_track(model, &t.rows, args.smooth)?,
                GateReport::default(),
            ),
        };
        let mut text = TrackText {
            states: Vec::with_capacity(e.states.len() * 200),
            predictions: Vec::new(),
            inputs: Vec::new(),
            states_written: e.states.len(),
            predictions_written: 0,
            unestimated: e.rows_before_first_measurement,
            gated,
            deferred: None,
        };
        for (i, g) in &e.states {
            let row = &t.rows[*i];
            write_state_row(&mut text.states, &t.id, row.t, row.measurement.is_some(), g)?;
        }
        // A track with more prediction rows than a batch holds (a long track, a long
        // horizon) has them written straight to the file, keeping memory bounded.
        let defer = e.states.len() * args.horizon > BATCH_ROWS;
        if args.horizon > 0 && !defer {
            text.predictions_written =
                self.write_predictions(&mut text.predictions, t, &e.states)?;
        }
        if args.inputs.is_some() {
            let Some(inputs) = &e.inputs else {
                anyhow::bail!("--inputs needs --unknown-input estimated");
            };
            for ((i, _), a) in e.states.iter().zip(inputs) {
                writeln!(
                    text.inputs,
                    "{},{},{},{},{},{},{},{},{}",
                    report_field(&t.id),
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
        if defer {
            text.deferred = Some(e.states);
        }
        Ok(text)
    }

    /// Write the `--horizon` predictions from every state of track `t`; how many rows.
    fn write_predictions(
        &self,
        out: &mut impl Write,
        t: &jmpp_core::model::observation::Track,
        states: &[(usize, jmpp_core::filter::kalman::Gaussian)],
    ) -> anyhow::Result<usize> {
        let args = self.args;
        let predictor = predictor_for(self.model);
        let step = args.step.unwrap_or_else(|| median_interval(&t.rows));
        let mut ahead = Vec::with_capacity(args.horizon);
        let mut written = 0;
        for (i, g) in states {
            let t0 = t.rows[*i].t;
            predict_ahead(&predictor, g, step, args.horizon, &mut ahead);
            for (k, p) in ahead.iter().enumerate() {
                let h = k + 1;
                write_prediction_row(out, &t.id, t0, h, t0 + h as f64 * step, p)?;
            }
            written += ahead.len();
        }
        Ok(written)
    }

    fn writer(&self) -> anyhow::Result<TrackWriter<'_>> {
        let args = self.args;
        let mut states = create_file(&args.out)?;
        writeln!(states, "{STATES_HEADER}")?;
        let predictions = if args.horizon > 0 {
            let mut out = create_file(&args.predictions)?;
            writeln!(out, "{PREDICTIONS_HEADER}")?;
            Some(out)
        } else {
            None
        };
        let inputs = match &args.inputs {
            Some(path) => {
                let mut out = create_file(path)?;
                writeln!(out, "track_id,t,estimated,ax,ay,az,var_ax,var_ay,var_az")?;
                Some(out)
            }
            None => None,
        };
        Ok(TrackWriter {
            run: self,
            batch: Vec::new(),
            batch_rows: 0,
            states,
            predictions,
            inputs,
            totals: Totals::default(),
        })
    }
}

/// Counts of a `jmpp track` run.
#[derive(Default)]
struct Totals {
    tracks: usize,
    states: usize,
    predictions: usize,
    unestimated: usize,
    gated: GateReport,
}

/// Filters tracks in batches and writes their states, predictions and inputs in track order.
struct TrackWriter<'a> {
    run: &'a TrackRun<'a>,
    batch: Vec<jmpp_core::model::observation::Track>,
    batch_rows: usize,
    states: jmpp_args::output::OutputFile,
    predictions: Option<jmpp_args::output::OutputFile>,
    inputs: Option<jmpp_args::output::OutputFile>,
    totals: Totals,
}

/// One track filtered, its output rows as text.
struct TrackText {
    states: Vec<u8>,
    predictions: Vec<u8>,
    inputs: Vec<u8>,
    states_written: usize,
    predictions_written: usize,
    unestimated: usize,
    gated: GateReport,
    /// The states whose predictions are too many to hold as text: predicted and written
    /// when the batch is.
    deferred: Option<Vec<(usize, jmpp_core::filter::kalman::Gaussian)>>,
}

impl TrackWriter<'_> {
    fn push(&mut self, t: jmpp_core::model::observation::Track) -> anyhow::Result<()> {
        // Text of a state and of each of its predictions is held until the batch is written.
        self.batch_rows += t.rows.len() * (1 + self.run.args.horizon);
        self.batch.push(t);
        if self.batch_rows >= BATCH_ROWS {
            self.flush()?;
        }
        Ok(())
    }

    fn flush(&mut self) -> anyhow::Result<()> {
        let run = self.run;
        // Filter and format the tracks in parallel, then write their text in track order.
        let results: Vec<TrackText> = self
            .batch
            .par_iter()
            .map(|t| run.track_text(t))
            .collect::<anyhow::Result<_>>()?;
        for (t, text) in self.batch.iter().zip(results) {
            self.totals.tracks += 1;
            self.totals.gated.add(&text.gated);
            self.totals.states += text.states_written;
            self.totals.predictions += text.predictions_written;
            self.totals.unestimated += text.unestimated;
            self.states.write_all(&text.states)?;
            if let Some(out) = self.predictions.as_mut() {
                out.write_all(&text.predictions)?;
                if let Some(states) = &text.deferred {
                    self.totals.predictions += run.write_predictions(out, t, states)?;
                }
            }
            if let Some(out) = self.inputs.as_mut() {
                out.write_all(&text.inputs)?;
            }
        }
        self.batch.clear();
        self.batch_rows = 0;
        Ok(())
    }

    /// Write what is left and close every file.
    fn finish(mut self) -> anyhow::Result<Totals> {
        self.flush()?;
        let args = self.run.args;
        self.states
            .finish()
            .with_context(|| format!("writing {}", args.out.display()))?;
        if let Some(out) = self.predictions {
            out.finish()
                .with_context(|| format!("writing {}", args.predictions.display()))?;
        }
        if let Some(out) = self.inputs {
            out.finish()?;
        }
        Ok(self.totals)
    }
}
