//! `jmpp bench filter`: throughput of Step 1 on the CV-3D workload (dt 1, Q = I6, R = I3, 20%
//! of observations missing at random, random initial velocity).

use clap::{Args, Subcommand, ValueEnum};
use jmpp_args::output::{create_file, print_json, Format};
use jmpp_core::filter::kalman::{AxisKalman, DenseKalman, Filter};
use jmpp_core::sim::cv3d::{cv3d_model, cv3d_workload, filter_final_states, Workload};
use jmpp_io::observations::{read_observations, write_observations};
use jmpp_io::read_report::BadRows;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Arguments of `jmpp bench`.
#[derive(Args, Debug)]
pub struct BenchArgs {
    #[command(subcommand)]
    pub target: BenchTarget,
}

/// What to measure.
#[derive(Subcommand, Debug)]
pub enum BenchTarget {
    /// Kalman filter track-updates per second.
    Filter(FilterBenchArgs),
    /// Write the CV-3D workload as an observations CSV (for the side-by-side with peers).
    Workload(WorkloadArgs),
    /// A Beast recording through `jmpp live`'s path against `jmpp track`'s, one core.
    Ingest(crate::bench_live::IngestArgs),
    /// Latency from a loopback TCP feed to `jmpp live`'s state events, at a fixed rate.
    Latency(crate::bench_live::LatencyArgs),
}

/// Arguments of `jmpp bench workload`.
#[derive(Args, Debug)]
pub struct WorkloadArgs {
    /// Number of tracks.
    #[arg(long, default_value_t = 10_000)]
    pub tracks: usize,
    /// Rows per track.
    #[arg(long, default_value_t = 100)]
    pub steps: usize,
    /// Fraction of observations missing.
    #[arg(long, default_value_t = 0.2)]
    pub missing: f64,
    /// Workload seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Observations CSV to write.
    #[arg(long, short)]
    pub out: PathBuf,
}

/// Which implementation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Implementation {
    /// The axis-separated filter (what jmpp uses for this model).
    Axis,
    /// The dense textbook filter.
    Dense,
}

/// Arguments of `jmpp bench filter`.
#[derive(Args, Debug)]
pub struct FilterBenchArgs {
    /// Number of tracks.
    #[arg(long, default_value_t = 10_000)]
    pub tracks: usize,
    /// Rows per track.
    #[arg(long, default_value_t = 100)]
    pub steps: usize,
    /// Worker threads (rayon) across tracks.
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
    /// Timed repetitions; the best is reported (least disturbed by other load).
    #[arg(long, default_value_t = 5)]
    pub repeat: usize,
    /// Fraction of observations missing.
    #[arg(long, default_value_t = 0.2)]
    pub missing: f64,
    /// Workload seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Time the filter on this observations CSV (every track the same length, as written by
    /// `jmpp bench workload`) instead of generating the workload.
    #[arg(long)]
    pub input: Option<PathBuf>,
    /// Implementation to time.
    #[arg(long, value_enum, default_value_t = Implementation::Axis)]
    pub filter: Implementation,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    pub format: Format,
}

fn time_best<F: Filter>(
    filter: &F,
    w: &Workload,
    pool: &rayon::ThreadPool,
    repeat: usize,
) -> (f64, f64) {
    let mut best = f64::INFINITY;
    let mut checksum = 0.0;
    for _ in 0..repeat.max(1) {
        let start = Instant::now();
        let states = pool.install(|| filter_final_states(filter, w));
        let secs = start.elapsed().as_secs_f64();
        best = best.min(secs);
        checksum = states
            .iter()
            .flatten()
            .map(|s| filter.gaussian(s).mean[0])
            .sum::<f64>();
    }
    (best, checksum)
}

pub fn run(args: BenchArgs) -> anyhow::Result<()> {
    match args.target {
        BenchTarget::Filter(a) => run_filter(a),
        BenchTarget::Ingest(a) => crate::bench_live::run_ingest(a),
        BenchTarget::Latency(a) => crate::bench_live::run_latency(a),
        BenchTarget::Workload(a) => {
            anyhow::ensure!(
                a.tracks > 0 && a.steps > 0,
                "--tracks and --steps must be positive"
            );
            anyhow::ensure!(
                (0.0..1.0).contains(&a.missing),
                "--missing must be in [0, 1)"
            );
            let w = cv3d_workload(a.tracks, a.steps, a.missing, a.seed);
            let ids: Vec<String> = (0..w.tracks).map(|i| i.to_string()).collect();
            let mut out = create_file(&a.out)?;
            write_observations(
                &mut out,
                ids.iter()
                    .enumerate()
                    .map(|(i, id)| (id.as_str(), w.track(i))),
            )?;
            out.finish()
        }
    }
}

/// Read a workload back from an observations CSV: every track must have the same length.
fn read_workload(path: &Path) -> anyhow::Result<Workload> {
    let (tracks, _) = read_observations(path, BadRows::Fail)?;
    let steps = tracks.first().map_or(0, |t| t.rows.len());
    anyhow::ensure!(steps > 0, "{}: no rows", path.display());
    anyhow::ensure!(
        tracks.iter().all(|t| t.rows.len() == steps),
        "{}: tracks differ in length; the benchmark needs equal lengths",
        path.display()
    );
    Ok(Workload {
        tracks: tracks.len(),
        steps,
        rows: tracks.into_iter().flat_map(|t| t.rows).collect(),
    })
}

fn run_filter(mut a: FilterBenchArgs) -> anyhow::Result<()> {
    anyhow::ensure!(
        a.tracks > 0 && a.steps > 0,
        "--tracks and --steps must be positive"
    );
    anyhow::ensure!(a.threads > 0, "--threads must be positive");
    anyhow::ensure!(
        (0.0..1.0).contains(&a.missing),
        "--missing must be in [0, 1)"
    );
    let w = match &a.input {
        Some(path) => read_workload(path)?,
        None => cv3d_workload(a.tracks, a.steps, a.missing, a.seed),
    };
    (a.tracks, a.steps) = (w.tracks, w.steps);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(a.threads)
        .build()?;
    let model = cv3d_model();
    let (secs, checksum) = match a.filter {
        Implementation::Axis => time_best(
            &AxisKalman::new(model).expect("separable"),
            &w,
            &pool,
            a.repeat,
        ),
        Implementation::Dense => time_best(&DenseKalman::new(model), &w, &pool, a.repeat),
    };
    let updates = (a.tracks * a.steps) as f64;
    let rate = updates / secs;
    let state_bytes = match a.filter {
        Implementation::Axis => std::mem::size_of::<<AxisKalman as Filter>::State>(),
        Implementation::Dense => std::mem::size_of::<<DenseKalman as Filter>::State>(),
    };
    match a.format {
        Format::Json => print_json(&serde_json::json!({
            "track_updates_per_s": rate,
            "seconds": secs,
            "tracks": a.tracks, "steps": a.steps, "threads": a.threads,
            "filter": format!("{:?}", a.filter).to_lowercase(),
            "state_bytes_per_track": state_bytes,
            "checksum": checksum,
        })),
        Format::Table => {
            println!(
                "{} tracks × {} steps, {} thread(s), {:?} filter: {:.1} M track-updates/s (best of {}, {:.4} s; {} bytes of state per track)",
                a.tracks, a.steps, a.threads, a.filter, rate / 1e6, a.repeat, secs, state_bytes
            );
        }
    }
    Ok(())
}
