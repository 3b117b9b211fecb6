//! Run one target for a while: mutate, run, catch panics, keep what fails.

use crate::mutation::mutate;
use crate::targets::{run, seeds, Context, Target};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::HashSet;
use std::path::Path;
use std::time::{Duration, Instant};

/// Most distinct failures kept per run.
const MAX_FAILURES: usize = 20;
/// Most inputs the corpus grows to.
const MAX_CORPUS: usize = 2000;
/// A run slower than this is recorded as slow (with its input), but for `args`, whose runs are
/// whole commands and fail only at their own time limit.
const SLOW: Duration = Duration::from_secs(5);

/// One failing input.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct Failure {
    /// What failed: the panic message and place, or the broken invariant.
    pub what: String,
    /// Where the input is saved.
    pub input: String,
}

/// What a run found.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct FuzzReport {
    /// Target name.
    pub target: String,
    /// Inputs run.
    pub execs: u64,
    /// Seconds spent.
    pub seconds: f64,
    /// Distinct outcomes seen (the corpus grows by one input per new outcome).
    pub outcomes: usize,
    /// Corpus size at the end (seeds included).
    pub corpus: usize,
    /// Slowest input (ms).
    pub slowest_ms: f64,
    /// Distinct failures (panics, broken invariants, slow inputs).
    pub failures: Vec<Failure>,
}

/// Fuzz `target` for `seconds` from `seed`, saving failing inputs (and the input being run,
/// as `TARGET.current`, for a crash that ends the process) under `out`.
pub fn fuzz(
    target: Target,
    seconds: f64,
    seed: u64,
    out: &Path,
    jmpp: Option<std::path::PathBuf>,
) -> anyhow::Result<FuzzReport> {
    std::fs::create_dir_all(out)?;
    let scratch = out.join(format!("{}.scratch", target.name()));
    let mut ctx = Context::new(&scratch, jmpp)?;
    let mut corpus = seeds(target);
    let seed_count = corpus.len();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut input = Vec::new();
    let mut outcomes: HashSet<String> = HashSet::new();
    let mut failed: HashSet<String> = HashSet::new();
    let mut report = FuzzReport {
        target: target.name().into(),
        ..FuzzReport::default()
    };
    let current = out.join(format!("{}.current", target.name()));
    // Panics are caught and recorded; the default hook would print every one.
    let message = std::sync::Arc::new(std::sync::Mutex::new(String::new()));
    {
        let message = message.clone();
        std::panic::set_hook(Box::new(move |info| {
            *message.lock().unwrap() = info.to_string();
        }));
    }
    let start = Instant::now();
    // The seeds themselves first, then mutations.
    let mut next_seed = 0;
    while start.elapsed().as_secs_f64() < seconds && report.failures.len() < MAX_FAILURES {
        if next_seed < seed_count {
            input.clone_from(&corpus[next_seed]);
            next_seed += 1;
        } else {
            let a = rng.gen_range(0..corpus.len());
            let b = rng.gen_range(0..corpus.len());
            let (seed_input, other) = (&corpus[a], &corpus[b]);
            mutate(&mut rng, seed_input, other, &mut input);
        }
        std::fs::write(&current, &input)?;
        let t0 = Instant::now();
        let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            run(target, &mut ctx, &input)
        }));
        let took = t0.elapsed();
        report.execs += 1;
        report.slowest_ms = report.slowest_ms.max(took.as_secs_f64() * 1e3);
        let failure = match result {
            Ok(Ok(outcome)) => {
                if outcomes.insert(outcome) && corpus.len() < MAX_CORPUS {
                    corpus.push(input.clone());
                }
                // A command line may ask for real work (`reproduce table2` takes seconds):
                // for `args` only the hang limit of the target counts.
                (took > SLOW && target != Target::Args)
                    .then(|| format!("slow: {:.1} s", took.as_secs_f64()))
            }
            Ok(Err(broken)) => Some(broken),
            Err(_) => Some(format!("panic: {}", message.lock().unwrap())),
        };
        if let Some(mut what) = failure {
            if what.len() > 400 {
                let mut end = 400;
                while !what.is_char_boundary(end) {
                    end -= 1;
                }
                what.truncate(end);
                what.push('…');
            }
            // One saved input per distinct failure (its first line, numbers left out).
            let key: String = what
                .lines()
                .next()
                .unwrap_or("")
                .chars()
                .filter(|c| !c.is_ascii_digit())
                .take(60)
                .collect();
            if failed.insert(key) {
                let path = out.join(format!("{}-failure-{}.bin", target.name(), failed.len()));
                std::fs::write(&path, &input)?;
                report.failures.push(Failure {
                    what,
                    input: path.display().to_string(),
                });
            }
        }
    }
    let _ = std::panic::take_hook();
    let _ = std::fs::remove_file(&current);
    let _ = std::fs::remove_dir_all(&scratch);
    report.seconds = start.elapsed().as_secs_f64();
    report.outcomes = outcomes.len();
    report.corpus = corpus.len();
    Ok(report)
}

/// Run `target` once on the input saved at `path` (to replay a failure).
pub fn replay(
    target: Target,
    path: &Path,
    jmpp: Option<std::path::PathBuf>,
) -> anyhow::Result<String> {
    let input = std::fs::read(path)?;
    let scratch = std::env::temp_dir().join(format!("jmpp-fuzz-replay-{}", std::process::id()));
    let mut ctx = Context::new(&scratch, jmpp)?;
    let result = run(target, &mut ctx, &input);
    let _ = std::fs::remove_dir_all(&scratch);
    result.map_err(|e| anyhow::anyhow!(e))
}
