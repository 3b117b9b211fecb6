//! Table 2: the confusion matrix of the paper's pipeline ("jmpp": EM with the noise component
//! held at its calibrated level, heading channel, Bayes classification under the Table 1
//! priors) on 300 objects, 100 per class, 3D. Rows predicted, columns actual, as the paper.

use crate::classes::all_methods;
use crate::{mean_std, SeedArgs};
use clap::Args;
use jmpp_args::output::{create_dir, create_file, print_json, Format};
use jmpp_core::model::linear::LinearModel;
use jmpp_core::sim::simulation::Scenario;
use std::io::Write;

/// Arguments of `jmpp reproduce table2`.
#[derive(Args, Debug)]
pub struct Table2Args {
    #[command(flatten)]
    pub seeds: SeedArgs,
    /// Method whose confusion matrix is shown (any of `reproduce table3`'s). The default is
    /// the paper's pipeline, the one its Table 2 shows; `jmpp profile` defaults to
    /// `jmpp-rate-aware`, the product's classifier.
    #[arg(long, default_value = "jmpp")]
    pub method: String,
    #[command(flatten)]
    pub output: crate::OutputArgs,
}

pub fn run(args: Table2Args) -> anyhow::Result<()> {
    let scenario = Scenario::paper();
    let model = LinearModel::paper(10.0);
    let classes = scenario.classes.len();
    let mut total = vec![vec![0usize; classes]; classes];
    let mut csrs = Vec::new();
    let seeds = args.seeds.list();
    let bar = jmpp_args::output::progress(
        seeds.len() as u64 * crate::classes::ALL_METHODS_STEPS,
        "table2",
    );
    for &seed in &seeds {
        let methods = all_methods(&scenario, &model, seed, &bar)?;
        let m = methods
            .iter()
            .find(|m| m.name == args.method)
            .ok_or_else(|| anyhow::anyhow!("unknown method '{}'", args.method))?;
        for (t, row) in total.iter_mut().zip(&m.confusion.counts) {
            for (a, b) in t.iter_mut().zip(row) {
                *a += b;
            }
        }
        csrs.push(m.confusion.csr());
    }
    let (mean, std) = mean_std(&csrs);
    bar.finish_and_clear();
    create_dir(&args.output.out)?;
    let mut csv = create_file(&args.output.out.join("table2.csv"))?;
    writeln!(csv, "predicted,actual,count")?;
    for (p, row) in total.iter().enumerate() {
        for (a, n) in row.iter().enumerate() {
            writeln!(csv, "{},{},{n}", p + 1, a + 1)?;
        }
    }
    csv.finish()?;
    match args.output.format {
        Format::Json => print_json(&serde_json::json!({
            "method": args.method,
            "confusion": total,
            "csr": mean,
            "csr_std": std,
            "seeds": seeds,
            "csr_per_seed": csrs,
        })),
        Format::Table => {
            println!(
                "Table 2 ({}, seeds {:?}): rows predicted, columns actual (summed over seeds)",
                args.method, seeds
            );
            print!("{:>10}", "");
            for a in 1..=classes {
                print!(" {:>6}", format!("C{a}"));
            }
            println!();
            for (p, row) in total.iter().enumerate() {
                print!("{:>10}", format!("C{}", p + 1));
                for n in row {
                    print!(" {n:>6}");
                }
                println!();
            }
            println!("CSR {mean:.3} ± {std:.3} (paper: 0.91)");
        }
    }
    Ok(())
}
