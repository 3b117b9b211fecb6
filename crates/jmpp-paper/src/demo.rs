//! `jmpp demo`: the main job on built-in data. Simulates the paper's Table 1 scenario, tracks
//! every object, predicts 10 s ahead from the last estimate of each, profiles and classifies
//! every object (Steps 2–3), reproduces Figs. 7 and 8, and writes everything into one
//! directory.

use crate::{fig7, fig8};
use clap::Args;
use jmpp_args::model::ModelArgs;
use jmpp_args::output::{create_dir, create_file, print_json, Format};
use jmpp_core::classify::scorer::{
    argmax, object_evidence, Channel, ClassLibrary, ClassScorer, ProfileBayes,
};
use jmpp_core::filter::tracking::{estimate_track, predict_ahead, predictor_for};
use jmpp_core::profile::acceleration::extract;
use jmpp_core::profile::batch::Confusion;
use jmpp_core::profile::fit::FitOptions;
use jmpp_core::sim::calibration::calibrate;
use jmpp_core::sim::simulation::{simulate, Scenario};
use jmpp_io::states::write_simulation;
use jmpp_io::states::{write_prediction_row, write_state_row, PREDICTIONS_HEADER, STATES_HEADER};
use rayon::prelude::*;
use std::io::Write;
use std::path::PathBuf;

/// Arguments of `jmpp demo`.
#[derive(Args, Debug)]
pub struct DemoArgs {
    /// Output directory.
    #[arg(long, default_value = "jmpp-demo")]
    pub out: PathBuf,
    /// Random seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Prediction horizon (steps) from each track's last estimate.
    #[arg(long, default_value_t = 10)]
    pub horizon: usize,
    /// Output format of the summary.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    pub format: Format,
    #[command(flatten)]
    pub model: ModelArgs,
}

pub fn run(args: DemoArgs) -> anyhow::Result<()> {
    let model = args.model.model()?;
    let dir = &args.out;
    create_dir(dir)?;
    let scenario = Scenario::paper();
    let tracks = simulate(&scenario, args.seed)?;
    write_simulation(
        &scenario,
        args.seed,
        &tracks,
        &dir.join("observations.csv"),
        &dir.join("truth.csv"),
        &dir.join("truth.json"),
        None,
    )?;

    // Step 1 on every track, then predictions from each track's last estimate.
    let estimates = tracks
        .par_iter()
        .map(|t| estimate_track(&model, &t.rows, false))
        .collect::<Result<Vec<_>, _>>()?;
    let mut states = create_file(&dir.join("states.csv"))?;
    writeln!(states, "{STATES_HEADER}")?;
    let mut predictions = create_file(&dir.join("predictions.csv"))?;
    writeln!(predictions, "{PREDICTIONS_HEADER}")?;
    let predictor = predictor_for(&model);
    let mut buffer = Vec::new();
    for (t, e) in tracks.iter().zip(&estimates) {
        let id = t.id.to_string();
        for (k, g) in &e.states {
            let row = &t.rows[*k];
            write_state_row(&mut states, &id, row.t, row.measurement.is_some(), g)?;
        }
        if let Some((k, g)) = e.states.last() {
            let t0 = t.rows[*k].t;
            predict_ahead(&predictor, g, scenario.dt, args.horizon, &mut buffer);
            for (i, p) in buffer.iter().enumerate() {
                let h = i + 1;
                write_prediction_row(&mut predictions, &id, t0, h, t0 + h as f64 * scenario.dt, p)?;
            }
        }
    }
    states.finish()?;
    predictions.finish()?;

    // Steps 2–3: profile every track and classify it with the paper's pipeline.
    let noise = calibrate(&scenario, &model, false, args.seed);
    let times: Vec<Vec<f64>> = tracks
        .iter()
        .map(|t| t.rows.iter().map(|r| r.t).collect())
        .collect();
    let library = ClassLibrary::from_scenario(&scenario);
    let scorer = ProfileBayes {
        library: library.clone(),
        channels: vec![Channel::Heading],
    };
    let decided: Vec<usize> = estimates
        .par_iter()
        .zip(&times)
        .map(|(e, t)| {
            let o = object_evidence(extract(&e.states, t), &noise, &FitOptions::default());
            argmax(&scorer.log_likelihoods(&o))
        })
        .collect();
    let labels: Vec<usize> = tracks.iter().map(|t| t.class).collect();
    let confusion = Confusion::new(&decided, &labels, library.len());
    let mut classes_csv = create_file(&dir.join("classes.csv"))?;
    writeln!(classes_csv, "track_id,true_class,class")?;
    for (t, c) in tracks.iter().zip(&decided) {
        writeln!(classes_csv, "{},{},{}", t.id, t.class + 1, c + 1)?;
    }
    classes_csv.finish()?;

    let f7 = fig7::compute(args.seed, &model, args.model.input_variance)?;
    fig7::plot(&f7, 0, dir)?;
    let f8 = fig8::summarise(&[fig8::compute(
        &scenario,
        &model,
        args.seed,
        false,
        &fig8::RATES,
    )?]);
    fig8::write(&f8, dir, "Fig. 8: prediction RMSE against update rate r")?;

    let files = [
        "observations.csv",
        "truth.csv",
        "truth.json",
        "states.csv",
        "predictions.csv",
        "fig7.svg",
        "fig7-altitude.svg",
        "fig8.csv",
        "fig8.svg",
        "classes.csv",
    ];
    let folded = &f7.methods[0];
    let estimated = &f7.methods[1];
    match args.format {
        Format::Json => print_json(&serde_json::json!({
            "scenario": scenario.name,
            "seed": args.seed,
            "tracks": tracks.len(),
            "steps": scenario.steps,
            "fig7": {
                "folded": {"mse_ratio_state": folded.total.state(), "mse_ratio_position": folded.total.position()},
                "estimated": {"mse_ratio_state": estimated.total.state(), "mse_ratio_position": estimated.total.position()},
            },
            "fig8": fig8::to_json(&f8),
            "classification": {"method": "jmpp", "csr": confusion.csr(), "confusion": confusion.counts},
            "out": dir,
            "files": files,
        })),
        Format::Table => {
            println!(
                "jmpp demo: paper Table 1 scenario, {} objects × {} steps of {} s, seed {}",
                tracks.len(),
                scenario.steps,
                scenario.dt,
                args.seed
            );
            println!(
                "Step 1 (Kalman filter, input folded as q = {}): {} states estimated",
                args.model.input_variance,
                estimates.iter().map(|e| e.states.len()).sum::<usize>()
            );
            println!(
                "Fig. 7 MSE ratio (paper < 1%): folded {:.2e} state / {:.2e} position; estimated input {:.2e} / {:.2e}",
                folded.total.state(),
                folded.total.position(),
                estimated.total.state(),
                estimated.total.position()
            );
            println!("Fig. 8 position RMSE (m) of k-step predictions:");
            fig8::print_table(&f8);
            println!(
                "Steps 2-3 (EM profiles, Bayes classification under Table 1, heading channel): CSR {:.3} (paper: 0.91)",
                confusion.csr()
            );
            println!("wrote {} into {}/", files.join(", "), dir.display());
        }
    }
    Ok(())
}
