//! `jmpp reproduce`: the paper's figures and tables, one file per experiment.

pub mod classes;
pub mod fig7;
pub mod fig8;
pub mod table2;

use clap::{Args, Subcommand};

/// Arguments of `jmpp reproduce`.
#[derive(Args, Debug)]
pub struct ReproduceArgs {
    #[command(subcommand)]
    pub target: Target,
}

/// Which figure or table.
#[derive(Subcommand, Debug)]
pub enum Target {
    /// Fig. 7: truth against estimate for two objects of different classes, with MSE ratios.
    Fig7(fig7::Fig7Args),
    /// Fig. 8: position RMSE of 1-, 5- and 10-step predictions against the observation rate r.
    Fig8(fig8::Fig8Args),
    /// Table 2: confusion matrix of the paper's pipeline on the Table 1 scenario.
    Table2(table2::Table2Args),
}

pub fn run(args: ReproduceArgs) -> anyhow::Result<()> {
    match args.target {
        Target::Fig7(a) => fig7::run(a),
        Target::Fig8(a) => fig8::run(a),
        Target::Table2(a) => table2::run(a),
    }
}
