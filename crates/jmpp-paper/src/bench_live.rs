//! `jmpp bench ingest`: a recorded Beast stream through decode, Step 1 and predictions, the
//! streaming path (`jmpp live`: [`StreamDecoder`] into the engine) against the batch path
//! (`jmpp track`: read the file, clean, filter, predict), in one run on one core.
//!
//! `jmpp bench latency`: from an observation written to a loopback TCP feed to its `state`
//! event on `jmpp live`'s standard output, at a fixed rate.
//!
//! The recording is made here: aircraft flying straight at 230 m/s and 35,000 ft, each
//! sending airborne positions (DF 17, even and odd CPR frames alternately) at a fixed rate,
//! their frames interleaved in time, as Beast records with 12 MHz timestamps.

use clap::Args;
use jmpp_args::output::{print_json, Format};
use jmpp_core::filter::kalman::AxisKalman;
use jmpp_core::filter::track_cleaning::{clean_track, CleaningSettings};
use jmpp_core::filter::tracking::{estimate_track, predict_ahead, predictor_for};
use jmpp_core::model::geodesy::{EnuFrame, Geodetic};
use jmpp_core::model::linear::LinearModel;
use jmpp_core::model::observation::Observation;
use jmpp_engine::{Engine, EngineSettings, PredictionSettings};
use jmpp_io::adsb::beast::encode_frame;
use jmpp_io::adsb::encode::airborne_position_frame;
use jmpp_io::adsb::AdsbOptions;
use jmpp_io::read_report::BadRows;
use jmpp_io::stream::{FixPosition, StreamDecoder, StreamFix};
use jmpp_io::tracks::{geodetic_measurement, read_tracks, ReadOptions};
use rand::{Rng, SeedableRng};
use std::io::{BufRead, BufReader, Write};
use std::time::{Duration, Instant};

/// Arguments of `jmpp bench ingest`.
#[derive(Args, Debug)]
pub struct IngestArgs {
    /// Aircraft in the recording.
    #[arg(long, default_value_t = 1000)]
    pub aircraft: usize,
    /// Seconds recorded.
    #[arg(long, default_value_t = 600)]
    pub seconds: usize,
    /// Position messages per aircraft per second.
    #[arg(long, default_value_t = 2)]
    pub rate: usize,
    /// Prediction steps (1 s each) from every state.
    #[arg(long, default_value_t = 5)]
    pub horizon: usize,
    /// Timed repetitions; the best of each path is reported.
    #[arg(long, default_value_t = 3)]
    pub repeat: usize,
    /// Recording seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    pub format: Format,
}

/// The recording: Beast bytes, and the number of position frames in it.
pub fn beast_recording(
    aircraft: usize,
    seconds: usize,
    rate: usize,
    seed: u64,
) -> (Vec<u8>, usize) {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let planes: Vec<(f64, f64, f64)> = (0..aircraft)
        .map(|_| {
            (
                rng.gen_range(50.0..54.0),
                rng.gen_range(2.0..8.0),
                rng.gen_range(0.0..std::f64::consts::TAU),
            )
        })
        .collect();
    let per_second = rate as f64;
    let mut out = Vec::with_capacity(aircraft * seconds * rate * 24);
    let mut frames = 0;
    for k in 0..seconds * rate {
        for (i, &(lat0, lon0, heading)) in planes.iter().enumerate() {
            let t = k as f64 / per_second + i as f64 * 1e-4;
            let d = 230.0 * t;
            let lat = lat0 + d * heading.cos() / 111_320.0;
            let lon = lon0 + d * heading.sin() / (111_320.0 * lat0.to_radians().cos());
            let frame =
                airborne_position_frame(0x400000 + i as u32, lat, lon, 35_000.0, k % 2 == 1);
            let ticks = (1u64 << 40) + (t * 12e6).round() as u64;
            out.extend(encode_frame(ticks, 0x40, &frame));
            frames += 1;
        }
    }
    (out, frames)
}

/// One measured path.
#[derive(Clone, Copy, Debug, serde::Serialize)]
struct Path {
    seconds: f64,
    observations: usize,
    per_second: f64,
}

fn best(mut f: impl FnMut() -> usize, repeat: usize) -> Path {
    let mut best = f64::INFINITY;
    let mut observations = 0;
    for _ in 0..repeat.max(1) {
        let start = Instant::now();
        observations = f();
        best = best.min(start.elapsed().as_secs_f64());
    }
    Path {
        seconds: best,
        observations,
        per_second: observations as f64 / best,
    }
}

/// Decode `bytes` in 64 KiB chunks; every fix to `each`.
fn decode(bytes: &[u8], mut each: impl FnMut(&StreamFix)) -> usize {
    let options = AdsbOptions {
        start_time: Some(1_700_000_000.0),
        ..Default::default()
    };
    let mut decoder = StreamDecoder::new(None, &options, false);
    let mut fixes = Vec::new();
    let mut n = 0;
    for chunk in bytes.chunks(64 * 1024) {
        decoder.push(chunk, &mut fixes);
        n += fixes.len();
        fixes.iter().for_each(&mut each);
        fixes.clear();
    }
    decoder.finish(&mut fixes);
    n + fixes.len()
}

/// `jmpp bench ingest`.
pub fn run_ingest(a: IngestArgs) -> anyhow::Result<()> {
    anyhow::ensure!(
        a.aircraft > 0 && a.seconds > 0 && a.rate > 0,
        "--aircraft, --seconds and --rate must be positive"
    );
    let (bytes, frames) = beast_recording(a.aircraft, a.seconds, a.rate, a.seed);
    let dir = std::env::temp_dir().join(format!("jmpp-bench-ingest-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let file = dir.join("recording.beast");
    std::fs::write(&file, &bytes)?;
    let model = LinearModel::paper(10.0);
    let horizon = a.horizon;
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build()?;

    // The batch path, as `jmpp track --horizon H --step 1` computes (CSV writing aside).
    let track = pool.install(|| {
        best(
            || {
                let set = read_tracks(
                    std::slice::from_ref(&file),
                    &ReadOptions {
                        bad_rows: BadRows::Skip,
                        adsb: AdsbOptions {
                            start_time: Some(1_700_000_000.0),
                            ..Default::default()
                        },
                        ..Default::default()
                    },
                )
                .expect("the recording reads");
                let predictor = predictor_for(&model);
                let mut buffer = Vec::new();
                let mut used = 0;
                let mut sum = 0.0;
                for t in &set.tracks {
                    let (pieces, _) = clean_track(&t.rows, &CleaningSettings::default());
                    for rows in pieces {
                        used += rows.len();
                        let e = estimate_track(&model, &rows, false).expect("folded input");
                        for (_, g) in &e.states {
                            if horizon > 0 {
                                predict_ahead(&predictor, g, 1.0, horizon, &mut buffer);
                                sum += buffer[horizon - 1].mean[0];
                            }
                        }
                    }
                }
                std::hint::black_box(sum);
                used
            },
            a.repeat,
        )
    });

    // Decoding alone.
    let decode_only = best(
        || {
            decode(&bytes, |f| {
                std::hint::black_box(f);
            })
        },
        a.repeat,
    );

    // The streaming path: decode, ENU, the engine with predictions; events counted, or also
    // written as JSON lines (into a sink that discards them).
    let settings = EngineSettings {
        prediction: (horizon > 0).then_some(PredictionSettings {
            step: 1.0,
            steps: horizon,
        }),
        ..EngineSettings::new(model)
    };
    let filter = AxisKalman::new(model).expect("the paper's model separates by axis");
    let stream = |json: bool| {
        best(
            || {
                let mut engine = Engine::new(filter, settings.clone()).expect("valid settings");
                let mut events = Vec::new();
                let mut frame: Option<EnuFrame> = None;
                let mut sink = std::io::BufWriter::new(std::io::sink());
                let mut count = 0usize;
                decode(&bytes, |f| {
                    let measurement = match f.position {
                        FixPosition::Geodetic { lat, lon, alt } => {
                            let frame = frame.get_or_insert_with(|| {
                                EnuFrame::new(Geodetic { lat, lon, alt: 0.0 })
                            });
                            Some(geodetic_measurement(frame, lat, lon, alt))
                        }
                        _ => None,
                    };
                    engine.push(
                        "beast",
                        &f.track,
                        &Observation {
                            t: f.t,
                            measurement,
                        },
                        &mut events,
                    );
                    count += events.len();
                    if json {
                        for e in &events {
                            serde_json::to_writer(&mut sink, e).expect("a sink");
                            sink.write_all(b"\n").expect("a sink");
                        }
                    }
                    events.clear();
                });
                engine.finish(&mut events);
                std::hint::black_box(count);
                engine.stats().observations as usize
            },
            a.repeat,
        )
    };
    let live = stream(false);
    let live_json = stream(true);
    let _ = std::fs::remove_dir_all(&dir);
    let ratio = live.per_second / track.per_second;
    match a.format {
        Format::Json => print_json(&serde_json::json!({
            "aircraft": a.aircraft,
            "seconds": a.seconds,
            "rate": a.rate,
            "horizon": horizon,
            "frames": frames,
            "bytes": bytes.len(),
            "track": track,
            "decode": decode_only,
            "live": live,
            "live_json": live_json,
            "live_over_track": ratio,
        })),
        Format::Table => {
            println!(
                "{} Beast position frames ({:.1} MB) of {} aircraft, predictions {} s ahead, one core:",
                frames,
                bytes.len() as f64 / 1e6,
                a.aircraft,
                horizon
            );
            for (name, p) in [
                ("jmpp track path (read, clean, filter, predict)", track),
                ("decode only (StreamDecoder)", decode_only),
                ("jmpp live path (decode, engine, events)", live),
                ("jmpp live path, events as JSON lines", live_json),
            ] {
                println!(
                    "  {name:<48} {:>10.0} obs/s  ({:.2} s, {} obs)",
                    p.per_second, p.seconds, p.observations
                );
            }
            println!("  live / track: {ratio:.2}");
        }
    }
    Ok(())
}

/// Arguments of `jmpp bench latency`.
#[derive(Args, Debug)]
pub struct LatencyArgs {
    /// Observations per second sent.
    #[arg(long, default_value_t = 50_000)]
    pub rate: usize,
    /// Seconds of sending.
    #[arg(long, default_value_t = 10)]
    pub seconds: usize,
    /// Tracks the observations are spread over.
    #[arg(long, default_value_t = 1000)]
    pub tracks: usize,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    pub format: Format,
}

/// `jmpp bench latency`: a loopback TCP server sends CSV observations (`track_id,t,x,y,z`) at
/// a fixed rate in 1 ms batches to `jmpp live tcp://…` (this binary, a child process); the
/// time from writing each observation to reading its `state` event on the child's standard
/// output, per observation.
pub fn run_latency(a: LatencyArgs) -> anyhow::Result<()> {
    anyhow::ensure!(
        a.rate > 0 && a.seconds > 0 && a.tracks > 0,
        "positive arguments"
    );
    let listener = std::net::TcpListener::bind("127.0.0.1:0")?;
    let address = listener.local_addr()?;
    let mut child = std::process::Command::new(std::env::current_exe()?)
        .args(["live", &format!("tcp://{address}"), "--no-reconnect"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::null())
        .spawn()?;
    let stdout = child.stdout.take().expect("piped");
    let total = a.rate * a.seconds;
    let per_ms = (a.rate as f64 / 1000.0).max(1.0);
    let sent_at: std::sync::Arc<Vec<std::sync::atomic::AtomicU64>> = std::sync::Arc::new(
        (0..total)
            .map(|_| std::sync::atomic::AtomicU64::new(0))
            .collect(),
    );
    let origin = Instant::now();
    let tracks = a.tracks;
    let sender = {
        let sent_at = sent_at.clone();
        std::thread::spawn(move || -> std::io::Result<()> {
            let (mut socket, _) = listener.accept()?;
            socket.set_nodelay(true)?;
            socket.write_all(b"track_id,t,x,y,z\n")?;
            let mut line = Vec::with_capacity(64 * 1024);
            let mut k = 0usize;
            let mut batch = 0u64;
            while k < total {
                batch += 1;
                let due = Duration::from_micros(batch * 1000);
                if let Some(wait) = due.checked_sub(origin.elapsed()) {
                    std::thread::sleep(wait);
                }
                let until = ((batch as f64 * per_ms) as usize).min(total);
                line.clear();
                let first = k;
                while k < until {
                    // Observation k: track k % tracks, its (k / tracks)-th row, 0.01 s apart.
                    let row = k / tracks;
                    let t = row as f64 * 0.01;
                    writeln!(line, "{},{t},{},0,100", k % tracks, t * 50.0)?;
                    k += 1;
                }
                let now = origin.elapsed().as_nanos() as u64;
                for s in &sent_at[first..k] {
                    s.store(now, std::sync::atomic::Ordering::Relaxed);
                }
                socket.write_all(&line)?;
            }
            Ok(())
        })
    };
    let mut latencies = Vec::with_capacity(total);
    let reader = BufReader::new(stdout);
    for line in reader.lines() {
        let line = line?;
        let received = origin.elapsed().as_nanos() as u64;
        // The event's time and track, read off the line without a JSON parse (the reader
        // must not become the bottleneck it measures).
        if !line.contains("\"kind\":\"state\"") {
            continue;
        }
        let field = |name: &str| -> Option<&str> {
            let start = line.find(name)? + name.len();
            let rest = &line[start..];
            let end = rest.find([',', '"'])?;
            Some(&rest[..end])
        };
        let (Some(t), Some(track)) = (field("\"t\":"), field("\"track\":\"")) else {
            continue;
        };
        let t: f64 = t.parse()?;
        let track: usize = track.parse()?;
        let k = (t / 0.01).round() as usize * tracks + track;
        if let Some(s) = sent_at.get(k) {
            latencies.push(received.saturating_sub(s.load(std::sync::atomic::Ordering::Relaxed)));
        }
        if latencies.len() == total {
            break;
        }
    }
    let _ = child.kill();
    let _ = child.wait();
    sender
        .join()
        .map_err(|_| anyhow::anyhow!("the sender panicked"))??;
    anyhow::ensure!(!latencies.is_empty(), "no state events came back");
    latencies.sort_unstable();
    let q = |p: f64| latencies[((latencies.len() - 1) as f64 * p).round() as usize] as f64 / 1e6;
    let elapsed = origin.elapsed().as_secs_f64();
    match a.format {
        Format::Json => print_json(&serde_json::json!({
            "rate": a.rate,
            "seconds": a.seconds,
            "tracks": a.tracks,
            "states": latencies.len(),
            "sent": total,
            "latency_ms": { "p50": q(0.5), "p99": q(0.99), "p999": q(0.999), "max": q(1.0) },
            "wall_seconds": elapsed,
        })),
        Format::Table => {
            println!(
                "{} observations at {} /s over loopback TCP to jmpp live, {} state events back:",
                total,
                a.rate,
                latencies.len()
            );
            println!(
                "  latency p50 {:.3} ms, p99 {:.3} ms, p99.9 {:.3} ms, max {:.3} ms",
                q(0.5),
                q(0.99),
                q(0.999),
                q(1.0)
            );
        }
    }
    Ok(())
}
