//! `jmpp`: joint mobility prediction and profiling from the command line.
//!
//! The CLI only wires sources, stages and sinks together; the computation lives in
//! `jmpp-core`, the file formats in `jmpp-io`, the figures in `jmpp-plot`.

mod bench;
mod demo;
mod discover;
mod input;
mod model_args;
mod online_profile;
mod profile;
mod report;
mod reproduce;
mod simulate;
mod track;

use clap::{Parser, Subcommand};

/// Joint mobility prediction and profiling of flying objects (Peng, Razi, Afghah & Ashdown).
#[derive(Parser, Debug)]
#[command(name = "jmpp", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Simulate the paper's Table 1 scenario, track it, predict, and write plots and CSVs.
    Demo(demo::DemoArgs),
    /// Simulate a scenario (the built-in `paper` one or a TOML file) into observations + truth.
    Simulate(simulate::SimulateArgs),
    /// Kalman-filter an observations CSV (intermittent observations), optionally smooth and predict.
    Track(track::TrackArgs),
    /// Motion profile Θ̂, class posterior and class of every track of observation files.
    Profile(profile::ProfileArgs),
    /// Reproduce a figure or table of the paper.
    Reproduce(reproduce::ReproduceArgs),
    /// Measure filter throughput.
    Bench(bench::BenchArgs),
}

fn main() {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Demo(a) => demo::run(a),
        Command::Simulate(a) => simulate::run(a),
        Command::Track(a) => track::run(a),
        Command::Profile(a) => profile::run(a),
        Command::Reproduce(a) => reproduce::run(a),
        Command::Bench(a) => bench::run(a),
    };
    if let Err(e) = result {
        eprintln!("jmpp: error: {e:#}");
        std::process::exit(1);
    }
}
