//! `jmpp-fuzz`: run fuzz targets, each in a worker process of its own (so that an abort or a
//! hang is caught too), and report executions and failures per target.
//!
//! ```text
//! jmpp-fuzz all --seconds 600            # every target for 10 minutes
//! jmpp-fuzz csv sbs --seconds 5 --seed 2 # two targets briefly
//! jmpp-fuzz sbs --replay fuzz-out/sbs-failure-1.bin
//! ```

use clap::Parser;
use jmpp_fuzz::driver::{fuzz, replay, Failure, FuzzReport};
use jmpp_fuzz::targets::Target;
use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

#[derive(Parser, Debug)]
#[command(
    name = "jmpp-fuzz",
    about = "Seeded mutation fuzzing of jmpp's readers and settings"
)]
struct Args {
    /// Targets to run (`all` for every one).
    #[arg(required = true)]
    targets: Vec<String>,
    /// Seconds per target.
    #[arg(long, default_value_t = 10.0)]
    seconds: f64,
    /// Seed of the mutations (the same seed gives the same inputs).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Directory for failing inputs.
    #[arg(long, default_value = "fuzz-out")]
    out: PathBuf,
    /// `table` or `json`.
    #[arg(long, default_value = "table")]
    format: String,
    /// Run the input saved in this file once (one target) and print the outcome.
    #[arg(long)]
    replay: Option<PathBuf>,
    /// Run one target in this process (what the supervisor starts).
    #[arg(long, hide = true)]
    worker: bool,
}

fn jmpp_binary() -> Option<PathBuf> {
    if let Some(p) = std::env::var_os("JMPP") {
        return Some(PathBuf::from(p));
    }
    let me = std::env::current_exe().ok()?;
    let sibling = me.parent()?.join("jmpp");
    sibling.exists().then_some(sibling)
}

fn parse_targets(names: &[String]) -> anyhow::Result<Vec<Target>> {
    let mut out = Vec::new();
    for n in names {
        if n == "all" {
            out.extend(Target::ALL);
        } else {
            let t = Target::ALL
                .into_iter()
                .find(|t| t.name() == n)
                .ok_or_else(|| {
                    let names: Vec<_> = Target::ALL.iter().map(|t| t.name()).collect();
                    anyhow::anyhow!("unknown target '{n}' (targets: {}, all)", names.join(", "))
                })?;
            out.push(t);
        }
    }
    Ok(out)
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
    anyhow::ensure!(
        args.seconds > 0.0 && args.seconds <= 86_400.0,
        "--seconds must be within (0, 86400]"
    );
    let targets = parse_targets(&args.targets)?;
    if let Some(path) = &args.replay {
        anyhow::ensure!(targets.len() == 1, "--replay takes one target");
        println!("{}", replay(targets[0], path, jmpp_binary())?);
        return Ok(());
    }
    if args.worker {
        anyhow::ensure!(targets.len() == 1, "a worker runs one target");
        let report = fuzz(
            targets[0],
            args.seconds,
            args.seed,
            &args.out,
            jmpp_binary(),
        )?;
        println!("{}", serde_json::to_string(&report)?);
        return Ok(());
    }
    let me = std::env::current_exe()?;
    let mut reports = Vec::new();
    for target in targets {
        let mut child = Command::new(&me)
            .arg(target.name())
            .args(["--worker", "--seconds", &args.seconds.to_string()])
            .args(["--seed", &args.seed.to_string()])
            .arg("--out")
            .arg(&args.out)
            .stdout(Stdio::piped())
            .spawn()?;
        let limit = Duration::from_secs_f64(args.seconds + 120.0);
        let start = Instant::now();
        let status = loop {
            if let Some(s) = child.try_wait()? {
                break Some(s);
            }
            if start.elapsed() > limit {
                let _ = child.kill();
                let _ = child.wait();
                break None;
            }
            std::thread::sleep(Duration::from_millis(50));
        };
        let mut stdout = String::new();
        if let Some(mut o) = child.stdout.take() {
            use std::io::Read;
            o.read_to_string(&mut stdout)?;
        }
        let current = args.out.join(format!("{}.current", target.name()));
        let report = match status {
            Some(s) if s.success() => serde_json::from_str::<FuzzReport>(stdout.trim())?,
            other => FuzzReport {
                target: target.name().into(),
                seconds: start.elapsed().as_secs_f64(),
                failures: vec![Failure {
                    what: match other {
                        Some(s) => {
                            format!("the worker ended with {s} (an abort, or out of memory)")
                        }
                        None => "the worker hung".into(),
                    },
                    input: current.display().to_string(),
                }],
                ..FuzzReport::default()
            },
        };
        reports.push(report);
    }
    if args.format == "json" {
        println!("{}", serde_json::to_string_pretty(&reports)?);
    } else {
        println!(
            "{:<14} {:>10} {:>8} {:>9} {:>8} {:>11} {:>9}",
            "target", "execs", "seconds", "execs/s", "corpus", "slowest ms", "failures"
        );
        for r in &reports {
            println!(
                "{:<14} {:>10} {:>8.1} {:>9.0} {:>8} {:>11.1} {:>9}",
                r.target,
                r.execs,
                r.seconds,
                r.execs as f64 / r.seconds.max(1e-9),
                r.corpus,
                r.slowest_ms,
                r.failures.len()
            );
        }
        for r in &reports {
            for f in &r.failures {
                println!("{}: {} (input {})", r.target, f.what, f.input);
            }
        }
    }
    if reports.iter().any(|r| !r.failures.is_empty()) {
        std::process::exit(1);
    }
    Ok(())
}
