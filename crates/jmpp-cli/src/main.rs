//! `jmpp`: joint mobility prediction and profiling from the command line.
//!
//! The CLI only wires sources, stages and sinks together; the computation lives in
//! `jmpp-core`, the file formats in `jmpp-io`, the figures in `jmpp-plot`.

mod discover;
mod input;
mod learned_settings;
mod live;
mod live_http;
mod map;
mod mobility;
mod online_profile;
mod profile;
mod simulate;
mod topology;
mod track;
mod wording;

use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};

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
    Demo(jmpp_paper::demo::DemoArgs),
    /// Simulate a scenario (the built-in `paper` one or a TOML file) into observations + truth.
    Simulate(simulate::SimulateArgs),
    /// Kalman-filter an observations CSV (intermittent observations), optionally smooth and predict.
    Track(track::TrackArgs),
    /// Motion profile Θ̂, class posterior and class of every track of observation files.
    Profile(profile::ProfileArgs),
    /// Stream sources through the online engine: states, predictions, profiles, classes and
    /// discovered classes as events, as observations arrive.
    Live(live::LiveArgs),
    /// A recording replayed through the engine into the live map's page, as one HTML file.
    Map(map::MapArgs),
    /// The predicted neighbour graph of the tracks: link probabilities at each horizon, LET,
    /// components and the probability of staying connected.
    Topology(topology::TopologyArgs),
    /// Write tracks as a mobility trace for network simulators: ns-2 (ns-3) or BonnMotion.
    Mobility(mobility::MobilityArgs),
    /// Reproduce a figure or table of the paper.
    Reproduce(jmpp_paper::ReproduceArgs),
    /// Benchmarks: filter throughput, live ingest and loopback latency (use a release build).
    Bench(jmpp_paper::bench::BenchArgs),
}

/// Let a closed pipe end the process quietly (status 141 in a shell), as Unix tools do, instead
/// of every write to standard output failing with `EPIPE` and `println!` panicking. Rust
/// ignores `SIGPIPE` by default; this restores the default action.
fn restore_default_sigpipe() {
    #[cfg(unix)]
    // SAFETY: `signal` with `SIG_DFL` only resets the disposition of SIGPIPE, before any thread
    // is started.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
}

fn main() {
    restore_default_sigpipe();
    let matches = Cli::command().get_matches();
    let cli = Cli::from_arg_matches(&matches).unwrap_or_else(|e| e.exit());
    // Which options the user gave (not left at their defaults): a saved class library's
    // settings replace only those left out.
    let given = learned_settings::GivenOptions::of(matches.subcommand().map(|(_, m)| m));
    let result = match cli.command {
        Command::Demo(a) => jmpp_paper::demo::run(a),
        Command::Simulate(a) => simulate::run(a),
        Command::Track(a) => track::run(a),
        Command::Profile(mut a) => {
            a.given = given;
            profile::run(a)
        }
        Command::Live(mut a) => {
            a.given = given;
            live::run(a)
        }
        Command::Map(mut a) => {
            a.given = given;
            map::run(a)
        }
        Command::Topology(a) => topology::run(a),
        Command::Mobility(a) => mobility::run(a),
        Command::Reproduce(a) => jmpp_paper::run(a),
        Command::Bench(a) => jmpp_paper::bench::run(a),
    };
    if let Err(e) = result {
        eprintln!("jmpp: error: {e:#}");
        std::process::exit(1);
    }
}
