//! Fig. 9: "Classification success rate for object profiling based on 2D motion patterns
//! versus signal to measurement noise level". The Table 1 classes in 2D (v_z = 0, z not
//! observed) at measurement-noise standard deviations of 0.5 to 8 m; at each level the filter
//! uses the true R and the estimation noise is calibrated anew. The paper's figure has no
//! numbers on its axis; we report CSR against the noise standard deviation σ_R (m).

use crate::classes::all_methods;
use crate::{mean_std, SeedArgs};
use clap::Args;
use jmpp_args::output::{create_dir, create_file, print_json, progress, Format};
use jmpp_core::model::linear::{LinearModel, MeasurementNoise};
use jmpp_core::sim::simulation::{Dimensions, Scenario};
use jmpp_plot::{line_chart, Chart, Series, Style};
use std::io::Write;

/// Measurement-noise standard deviations (m).
pub const NOISE_SD: [f64; 5] = [0.5, 1.0, 2.0, 4.0, 8.0];

/// Arguments of `jmpp reproduce fig9`.
#[derive(Args, Debug)]
pub struct Fig9Args {
    #[command(flatten)]
    pub seeds: SeedArgs,
    #[command(flatten)]
    pub output: crate::OutputArgs,
}

pub fn run(args: Fig9Args) -> anyhow::Result<()> {
    let seeds = args.seeds.list();
    let mut rows: Vec<(f64, String, Vec<f64>)> = Vec::new();
    let bar = progress((NOISE_SD.len() * seeds.len()) as u64, "fig9");
    for sd in NOISE_SD {
        let mut scenario = Scenario::paper();
        scenario.dimensions = Dimensions::Planar;
        scenario.measurement_noise = sd * sd;
        let model = LinearModel {
            measurement: MeasurementNoise::Isotropic(sd * sd),
            ..LinearModel::paper(10.0)
        };
        for &seed in &seeds {
            for m in all_methods(
                &scenario,
                &model,
                seed,
                &jmpp_args::output::ProgressBar::hidden(),
            )? {
                match rows
                    .iter_mut()
                    .find(|(n, name, _)| *n == sd && *name == m.name)
                {
                    Some(r) => r.2.push(m.confusion.csr()),
                    None => rows.push((sd, m.name.clone(), vec![m.confusion.csr()])),
                }
            }
            bar.inc(1);
        }
    }
    bar.finish_and_clear();
    create_dir(&args.output.out)?;
    let mut csv = create_file(&args.output.out.join("fig9.csv"))?;
    writeln!(csv, "noise_sd,method,csr,csr_std,seeds")?;
    for (sd, name, v) in &rows {
        let (m, s) = mean_std(v);
        writeln!(csv, "{sd},{name},{m},{s},{}", v.len())?;
    }
    csv.finish()?;
    let mut names: Vec<&String> = rows.iter().map(|r| &r.1).collect();
    names.dedup();
    names.sort();
    names.dedup();
    let series: Vec<Series> = names
        .iter()
        .enumerate()
        .map(|(i, name)| Series {
            name: name.to_string(),
            points: rows
                .iter()
                .filter(|r| &r.1 == *name)
                .map(|r| (r.0.log2(), mean_std(&r.2).0))
                .collect(),
            style: if name.starts_with("jmpp") {
                Style::LinePoints
            } else {
                Style::Dashed
            },
            colour: i,
        })
        .collect();
    line_chart(
        &args.output.out.join("fig9.svg"),
        &Chart {
            title: "Fig. 9: CSR against measurement noise (2D)",
            x_label: "log2 of measurement-noise standard deviation (m)",
            y_label: "classification success rate",
            log_y: false,
            equal_aspect: false,
            legend_outside: true,
        },
        &series,
    )?;
    match args.output.format {
        Format::Json => print_json(&serde_json::json!({
            "seeds": seeds,
            "rows": rows.iter().map(|(sd, name, v)| {
                let (m, s) = mean_std(v);
                serde_json::json!({"noise": sd, "method": name, "csr": m, "csr_std": s})
            }).collect::<Vec<_>>(),
        })),
        Format::Table => {
            println!("Fig. 9 (seeds {seeds:?}): CSR against measurement-noise sd (m), 2D");
            print!("{:<18}", "method");
            for sd in NOISE_SD {
                print!(" {:>7}", format!("σ={sd}"));
            }
            println!();
            for name in &names {
                print!("{name:<18}");
                for sd in NOISE_SD {
                    let r = rows
                        .iter()
                        .find(|r| r.0 == sd && &&r.1 == name)
                        .expect("cell");
                    print!(" {:>7.3}", mean_std(&r.2).0);
                }
                println!();
            }
            println!(
                "files: {0}/fig9.csv, {0}/fig9.svg",
                args.output.out.display()
            );
        }
    }
    Ok(())
}
