//! Table 2: the confusion matrix of the paper's pipeline (300 objects, 100 per class, 3D).

use super::classes::{
    calibration, jmpp_methods, labelled_set, TRAINING_OBJECTS_PER_CLASS, TRAINING_SEED_OFFSET,
};
use crate::report::{print_json, Format};
use clap::Args;
use jmpp_core::model::LinearModel;
use jmpp_core::simulation::Scenario;

/// Arguments of `jmpp reproduce table2`.
#[derive(Args, Debug)]
pub struct Table2Args {
    /// Random seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    pub format: Format,
}

pub fn run(args: Table2Args) -> anyhow::Result<()> {
    let scenario = Scenario::paper();
    let model = LinearModel::paper(10.0);
    let noise = calibration(&scenario, &model, args.seed);
    let test = labelled_set(&scenario, &model, &noise, args.seed)?;
    let mut training = scenario.clone();
    for c in &mut training.classes {
        c.objects = TRAINING_OBJECTS_PER_CLASS;
    }
    let train = labelled_set(&training, &model, &noise, args.seed + TRAINING_SEED_OFFSET)?;
    let methods = jmpp_methods(&scenario, &test, &train, args.seed);
    match args.format {
        Format::Json => print_json(&serde_json::json!({
            "confusion": methods[0].confusion.counts,
            "csr": methods[0].confusion.csr(),
        })),
        Format::Table => {
            println!("noise: {noise:?}");
            for m in &methods {
                println!(
                    "{:<20} csr {:.3}  {:?}",
                    m.name,
                    m.confusion.csr(),
                    m.confusion.counts
                );
            }
        }
    }
    Ok(())
}
