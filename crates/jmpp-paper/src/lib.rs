//! # jmpp-paper
//!
//! The paper's experiments, one module per figure or table, each reading like the experiment
//! it reproduces: [`fig7`] (state estimation), [`fig8`] (prediction against the observation
//! rate), [`table2`] and [`table3`] (classification, with the baselines), [`fig9`] (against
//! the measurement noise), [`fig10`] and [`fig11`] (online learning of hyper-parameters and of
//! new classes), and [`topology`] (predicted links against the truth, the paper's purpose); [`classes`] is the labelled-set experiment behind Tables 2–3 and Fig. 9. Beside
//! them: the [`demo`] that tours the pipeline on the Table 1 scenario, and the filter
//! throughput [`bench`](mod@bench). `jmpp reproduce`, `jmpp demo` and `jmpp bench` call this crate; no
//! product command (`simulate`, `track`, `profile`) depends on it, so a change made for a
//! figure cannot change what jmpp writes on a user's data.

pub mod bench;
pub mod bench_live;
pub mod classes;
pub mod demo;
pub mod fig10;
pub mod fig11;
pub mod fig7;
pub mod fig8;
pub mod fig9;
pub mod table2;
pub mod table3;
pub mod topology;
pub mod topology_real;

use clap::{Args, Subcommand};

/// Where and how an experiment reports: `--out DIR` for its CSV and SVG files, `--format`.
#[derive(Args, Debug, Clone)]
pub struct OutputArgs {
    /// Directory for the experiment's CSV and SVG files.
    #[arg(long, default_value = "jmpp-reproduce")]
    pub out: std::path::PathBuf,
    /// Output format on standard output.
    #[arg(long, value_enum, default_value_t = jmpp_args::output::Format::Table)]
    pub format: jmpp_args::output::Format,
}

/// `--seed N` or `--seeds A..B` (inclusive) for experiments reported as mean ± std over seeds.
#[derive(Args, Debug, Clone)]
pub struct SeedArgs {
    /// Random seed of a single run.
    #[arg(long, default_value_t = 1, conflicts_with = "seeds")]
    pub seed: u64,
    /// An inclusive range of seeds, `A..B`: every figure is then mean ± std over them.
    #[arg(long, value_parser = parse_seed_range)]
    pub seeds: Option<(u64, u64)>,
}

impl SeedArgs {
    /// The seeds to run.
    pub fn list(&self) -> Vec<u64> {
        match self.seeds {
            Some((a, b)) => (a..=b).collect(),
            None => vec![self.seed],
        }
    }
}

pub(crate) fn parse_seed_range(s: &str) -> Result<(u64, u64), String> {
    let (a, b) = s
        .split_once("..")
        .ok_or_else(|| format!("'{s}' is not a range A..B (one seed: --seed {s})"))?;
    let a: u64 = a
        .trim()
        .parse()
        .map_err(|_| format!("'{a}' is not a seed"))?;
    let b: u64 = b
        .trim()
        .trim_start_matches('=')
        .parse()
        .map_err(|_| format!("'{b}' is not a seed"))?;
    if b < a {
        return Err(format!("empty range {s}"));
    }
    Ok((a, b))
}

/// Mean and sample standard deviation (0 for one value).
pub fn mean_std(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let var = if v.len() > 1 {
        v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)
    } else {
        0.0
    };
    (mean, var.sqrt())
}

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
    /// Table 3: classification success rate of every method, baselines included.
    Table3(table3::Table3Args),
    /// Fig. 9: classification success rate against the measurement-noise level (2D).
    Fig9(fig9::Fig9Args),
    /// Fig. 10: MSE ratio of the learned hyper-parameters against the segments received.
    Fig10(fig10::Fig10Args),
    /// Fig. 11: probability of recognising a new class after n objects of it.
    Fig11(fig11::Fig11Args),
    /// Predicted link states and lifetimes on simulated swarms, against LET and "persists".
    Topology(topology::TopologyArgs),
    /// Predicted link states against a recording's positions, against LET and "persists".
    TopologyReal(topology_real::TopologyRealArgs),
}

pub fn run(args: ReproduceArgs) -> anyhow::Result<()> {
    match args.target {
        Target::Fig7(a) => fig7::run(a),
        Target::Fig8(a) => fig8::run(a),
        Target::Table2(a) => table2::run(a),
        Target::Table3(a) => table3::run(a),
        Target::Fig9(a) => fig9::run(a),
        Target::Fig10(a) => fig10::run(a),
        Target::Fig11(a) => fig11::run(a),
        Target::Topology(a) => topology::run(a),
        Target::TopologyReal(a) => topology_real::run(a),
    }
}
