//! Table 3: the classification success rate of every method on the Table 1 scenario (3D,
//! 300 objects): the paper's baselines (K-means, FCM, MPO, GP), the paper's pipeline (jmpp)
//! and the stronger jmpp methods.

use crate::classes::all_methods;
use crate::{mean_std, SeedArgs};
use clap::Args;
use jmpp_args::output::{create_dir, create_file, print_json, Format};
use jmpp_core::model::linear::LinearModel;
use jmpp_core::sim::simulation::Scenario;
use std::io::Write;

/// Arguments of `jmpp reproduce table3`.
#[derive(Args, Debug)]
pub struct Table3Args {
    #[command(flatten)]
    pub seeds: SeedArgs,
    #[command(flatten)]
    pub output: crate::OutputArgs,
}

/// The paper's CSR per method, where it gives one.
pub fn paper_csr(method: &str) -> Option<f64> {
    match method {
        "kmeans" => Some(0.3833),
        "fcm" => Some(0.4133),
        "mpo" => Some(0.81),
        "gp" => Some(0.8033),
        "jmpp" => Some(0.91),
        _ => None,
    }
}

pub fn run(args: Table3Args) -> anyhow::Result<()> {
    let scenario = Scenario::paper();
    let model = LinearModel::paper(10.0);
    let seeds = args.seeds.list();
    let bar = jmpp_args::output::progress(
        seeds.len() as u64 * crate::classes::ALL_METHODS_STEPS,
        "table3",
    );
    let mut names: Vec<String> = Vec::new();
    let mut per_method: Vec<Vec<f64>> = Vec::new();
    for &seed in &seeds {
        for m in all_methods(&scenario, &model, seed, &bar)? {
            let i = match names.iter().position(|n| *n == m.name) {
                Some(i) => i,
                None => {
                    names.push(m.name.clone());
                    per_method.push(Vec::new());
                    names.len() - 1
                }
            };
            per_method[i].push(m.confusion.csr());
        }
    }
    bar.finish_and_clear();
    create_dir(&args.output.out)?;
    let mut csv = create_file(&args.output.out.join("table3.csv"))?;
    writeln!(csv, "method,seed,csr")?;
    for (name, v) in names.iter().zip(&per_method) {
        for (seed, csr) in seeds.iter().zip(v) {
            writeln!(csv, "{name},{seed},{csr}")?;
        }
    }
    csv.finish()?;
    match args.output.format {
        Format::Json => {
            let methods: serde_json::Map<String, serde_json::Value> = names
                .iter()
                .zip(&per_method)
                .map(|(name, v)| {
                    let (mean, std) = mean_std(v);
                    (
                        name.clone(),
                        serde_json::json!({"csr": mean, "csr_std": std, "csr_per_seed": v, "paper": paper_csr(name)}),
                    )
                })
                .collect();
            print_json(&serde_json::json!({"seeds": seeds, "methods": methods}))
        }
        Format::Table => {
            println!("Table 3 (seeds {seeds:?}): classification success rate, 3D, 300 objects");
            println!("{:<18} {:>16} {:>8}", "method", "CSR", "paper");
            for (name, v) in names.iter().zip(&per_method) {
                let (mean, std) = mean_std(v);
                let paper = paper_csr(name).map_or("—".to_string(), |p| format!("{p:.3}"));
                println!(
                    "{name:<18} {:>16} {paper:>8}",
                    format!("{mean:.3} ± {std:.3}")
                );
            }
        }
    }
    Ok(())
}
