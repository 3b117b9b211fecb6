//! The fuzz targets: one per reader (local and geodetic CSV, SBS-1, AVR, Beast, gzip, MAVLink
//! `.tlog`, the live stream decoder) and per settings format (scenario TOML, class library
//! JSON, command-line values). Each runs what a user's command runs on such input (read with
//! and without `--skip-bad`, clean, filter every track; parse, validate and simulate a
//! scenario; read a library and classify with it; run `jmpp` itself) and checks more than
//! "no panic": every row read is used or counted, every error message is short (it quotes at
//! most ~100 bytes of the input), and no filtered state is non-finite.

use jmpp_core::classify::scorer::{object_evidence, Channel, ClassScorer, MarginalLikelihood};
use jmpp_core::filter::track_cleaning::{clean_track, CleaningSettings};
use jmpp_core::filter::tracking::estimate_track;
use jmpp_core::model::linear::LinearModel;
use jmpp_core::profile::acceleration::{extract, EstimationNoise};
use jmpp_core::profile::fit::FitOptions;
use jmpp_core::sim::simulation::{simulate, Scenario};
use jmpp_io::adsb::AdsbOptions;
use jmpp_io::read_report::{BadRows, ReadReport};
use jmpp_io::tracks::{read_tracks, ReadOptions};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// A fuzz target.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Target {
    /// Local observations CSV (`track_id,t,x,y,z`).
    Observations,
    /// Geodetic CSV (`track_id,t,lat,lon,alt_m`).
    Geodetic,
    /// SBS-1 (BaseStation) text.
    Sbs,
    /// AVR hex frames.
    Avr,
    /// Beast binary frames.
    Beast,
    /// A gzip-compressed CSV.
    Gzip,
    /// A MAVLink telemetry log.
    Tlog,
    /// The live stream decoder (any format, bytes in arbitrary chunks).
    Stream,
    /// Scenario TOML.
    Scenario,
    /// Class library JSON.
    Library,
    /// Command-line values of `jmpp` (runs the binary).
    Args,
}

impl Target {
    /// Every target, in order.
    pub const ALL: [Target; 11] = [
        Target::Observations,
        Target::Geodetic,
        Target::Sbs,
        Target::Avr,
        Target::Beast,
        Target::Gzip,
        Target::Tlog,
        Target::Stream,
        Target::Scenario,
        Target::Library,
        Target::Args,
    ];

    /// Its name on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Target::Observations => "observations",
            Target::Geodetic => "geodetic",
            Target::Sbs => "sbs",
            Target::Avr => "avr",
            Target::Beast => "beast",
            Target::Gzip => "gzip",
            Target::Tlog => "tlog",
            Target::Stream => "stream",
            Target::Scenario => "scenario",
            Target::Library => "library",
            Target::Args => "args",
        }
    }
}

/// What a target needs between runs: a scratch directory, a model, an object to classify.
pub struct Context {
    dir: PathBuf,
    model: LinearModel,
    evidence: jmpp_core::classify::scorer::ObjectEvidence,
    jmpp: Option<PathBuf>,
}

impl Context {
    /// A context with scratch space in `dir`; `jmpp` is the binary the `args` target runs.
    pub fn new(dir: &Path, jmpp: Option<PathBuf>) -> anyhow::Result<Self> {
        std::fs::create_dir_all(dir)?;
        let model = LinearModel::paper(1.0);
        let scenario = small_scenario();
        let track = &simulate(&scenario, 1)?[0];
        let rows = track.rows.clone();
        let e = estimate_track(&model, &rows, false)?;
        let times: Vec<f64> = rows.iter().map(|r| r.t).collect();
        let noise = EstimationNoise {
            speed: 4.2,
            heading_coefficient: 4.9,
            vertical: 4.4,
            min_speed: 2.0,
        };
        let evidence = object_evidence(extract(&e.states, &times), &noise, &FitOptions::default());
        let ctx = Context {
            dir: dir.to_path_buf(),
            model,
            evidence,
            jmpp,
        };
        std::fs::write(ctx.dir.join("obs.csv"), observations_seed())?;
        Ok(ctx)
    }
}

fn small_scenario() -> Scenario {
    let mut s = Scenario::paper();
    for c in &mut s.classes {
        c.objects = 2;
    }
    s.steps = 60;
    s
}

/// The seeds of a target: committed fixtures and inputs the code makes.
pub fn seeds(target: Target) -> Vec<Vec<u8>> {
    let fixture = |bytes: &[u8]| bytes.to_vec();
    match target {
        Target::Observations => vec![
            observations_seed(),
            fixture(include_bytes!("../../jmpp-cli/tests/data/mixed.csv")),
            fixture(include_bytes!(
                "../../jmpp-cli/tests/data/bad/duplicate_row.csv"
            )),
            fixture(include_bytes!(
                "../../jmpp-cli/tests/data/bad/time_not_increasing.csv"
            )),
        ],
        // jmpp's layout and the recorded ones read as geodetic (told apart by content).
        Target::Geodetic => [vec![geodetic_seed()], recorded_layout_seeds()].concat(),
        Target::Sbs => vec![fixture(include_bytes!(
            "../../jmpp-cli/tests/data/adsb/two_aircraft.sbs"
        ))],
        Target::Avr => vec![fixture(include_bytes!(
            "../../jmpp-cli/tests/data/adsb/riddle.avr"
        ))],
        Target::Beast => vec![beast_seed()],
        Target::Gzip => vec![gzip(&observations_seed()), gzip(&geodetic_seed())],
        Target::Tlog => vec![fixture(include_bytes!(
            "../../jmpp-cli/tests/data/mavlink/flight.tlog"
        ))],
        Target::Stream => vec![
            observations_seed(),
            geodetic_seed(),
            beast_seed(),
            fixture(include_bytes!(
                "../../jmpp-cli/tests/data/adsb/two_aircraft.sbs"
            )),
            fixture(include_bytes!("../../jmpp-cli/tests/data/adsb/riddle.avr")),
        ],
        Target::Scenario => vec![
            jmpp_io::scenario::scenario_to_toml(&small_scenario()).into_bytes(),
            fixture(include_bytes!(
                "../../jmpp-cli/tests/data/small_scenario.toml"
            )),
            fixture(include_bytes!("../../../scenarios/fig11.toml")),
        ],
        Target::Library => vec![library_seed()],
        Target::Args => ARGS_SEEDS
            .iter()
            .map(|args| args.join("\0").into_bytes())
            .collect(),
    }
}

/// Command lines the `args` target starts from (NUL-separated once mutated).
const ARGS_SEEDS: &[&[&str]] = &[
    &[
        "track",
        "obs.csv",
        "--horizon",
        "5",
        "--max-gap",
        "600",
        "-o",
        "s.csv",
    ],
    &[
        "track",
        "obs.csv",
        "--skip-bad",
        "--predictions",
        "p.csv",
        "--format",
        "json",
    ],
    &[
        "simulate",
        "--objects",
        "3",
        "--steps",
        "50",
        "--rate",
        "0.8",
        "--seed",
        "7",
    ],
    &[
        "profile",
        "obs.csv",
        "--classes",
        "paper",
        "--seed",
        "3",
        "-o",
        "pr.csv",
    ],
    &["profile", "obs.csv", "--online", "30", "-o", "on.csv"],
    &[
        "live",
        "obs.csv",
        "--horizon",
        "3",
        "--max-delay",
        "2",
        "--idle-timeout",
        "60",
    ],
    &[
        "live",
        "obs.csv",
        "--max-tracks",
        "2",
        "--classes",
        "paper",
        "--classify-every",
        "10",
    ],
    &[
        "reproduce",
        "table2",
        "--seeds",
        "1..1",
        "--objects",
        "5",
        "--format",
        "json",
    ],
];

fn observations_seed() -> Vec<u8> {
    let mut out = Vec::new();
    let tracks = simulate(&small_scenario(), 3).expect("the small scenario is valid");
    let ids: Vec<String> = tracks.iter().map(|t| format!("o{}", t.id)).collect();
    jmpp_io::observations::write_observations(
        &mut out,
        ids.iter()
            .zip(&tracks)
            .map(|(id, t)| (id.as_str(), t.rows.as_slice())),
    )
    .expect("write to memory");
    out
}

fn geodetic_seed() -> Vec<u8> {
    let mut s = String::from("track_id,t,lat,lon,alt_m,label,source\n");
    for i in 0..60 {
        let t = 1.7e9 + i as f64;
        s += &format!(
            "a,{t},{},{},{},airliner,adsb\n",
            52.0 + i as f64 * 1e-3,
            4.5,
            10000.0
        );
        s += &format!("b,{t},{},{},,ship,ais\n", 51.9, 4.4 + i as f64 * 1e-5);
    }
    s.into_bytes()
}

/// One small file of each recorded layout: OpenSky state vectors, the traffic library's
/// columns, MarineCadastre AIS, a readsb trace and jet1090 lines.
fn recorded_layout_seeds() -> Vec<Vec<u8>> {
    let mut opensky = String::from(
        "time,icao24,lat,lon,velocity,heading,vertrate,callsign,onground,alert,spi,squawk,\
         baroaltitude,geoaltitude,lastposupdate,lastcontact\n",
    );
    let mut traffic = String::from("timestamp,icao24,callsign,latitude,longitude,altitude\n");
    let mut ais = String::from("MMSI,BaseDateTime,LAT,LON,SOG,COG,Heading,VesselName\n");
    let mut trace = String::from(r#"{"icao":"3c4b26","timestamp":1663275600,"trace":["#);
    let mut jet = String::new();
    for i in 0..30 {
        let t = 1_700_000_000 + i;
        let lat = 52.0 + f64::from(i) * 1e-3;
        opensky += &format!(
            "{t},3c6444,{lat},4.0,200,0,0,DLH4,False,False,False,1000,10000,10100,{t},{t}\n"
        );
        traffic += &format!(
            "2023-11-14 22:13:{:02}+00:00,39b415,AFR1,{lat},2.0,30000\n",
            20 + i
        );
        ais += &format!(
            "367000001,2023-01-01T00:{:02}:00,40.7,{},5,90,90,TUG\n",
            30 - i,
            -74.0 + f64::from(i) * 1e-4
        );
        trace += &format!(
            "{}[{i},{lat},4.5,35000,450,90,{},0,null,\"adsb_icao\",35100]",
            if i == 0 { "" } else { "," },
            i % 7 / 6
        );
        jet += &format!("{{\"timestamp\":{t},\"icao24\":\"4ca7b4\",\"latitude\":{lat},\"longitude\":3.9,\"altitude\":38000}}\n");
    }
    trace += "]}";
    vec![opensky, traffic, ais, trace, jet]
        .into_iter()
        .map(String::into_bytes)
        .collect()
}

fn beast_seed() -> Vec<u8> {
    use jmpp_io::adsb::{beast::encode_frame, encode::airborne_position_frame};
    let mut out = Vec::new();
    for i in 0..40u64 {
        let frame =
            airborne_position_frame(0x4ca7b1, 52.0 + i as f64 * 1e-3, 4.5, 30000.0, i % 2 == 1);
        out.extend(encode_frame(i * 6_000_000, 0x1a, &frame));
    }
    out
}

fn library_seed() -> Vec<u8> {
    let library = jmpp_core::classify::scorer::ClassLibrary::from_scenario(&Scenario::paper());
    jmpp_io::library::library_to_json(&library, None).into_bytes()
}

fn gzip(data: &[u8]) -> Vec<u8> {
    use std::io::Write;
    let mut gz = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::fast());
    gz.write_all(data).expect("write to memory");
    gz.finish().expect("write to memory")
}

/// The longest error message accepted (bytes): a path, a line, a field and at most ~100
/// bytes quoted from the input.
const MAX_MESSAGE: usize = 1000;

/// Run `target` on `input`: `Ok` with a short outcome (which feeds the corpus), `Err` with
/// what went wrong when an invariant fails. A panic is caught by the driver.
pub fn run(target: Target, ctx: &mut Context, input: &[u8]) -> Result<String, String> {
    match target {
        Target::Observations | Target::Geodetic | Target::Sbs | Target::Avr => {
            let ext = match target {
                Target::Sbs => "sbs",
                Target::Avr => "avr",
                _ => "csv",
            };
            read_file(ctx, input, ext)
        }
        Target::Beast => read_file(ctx, input, "bin"),
        Target::Gzip => read_file(ctx, input, "csv.gz"),
        Target::Tlog => read_file(ctx, input, "tlog"),
        Target::Stream => stream(input),
        Target::Scenario => scenario(input),
        Target::Library => library(ctx, input),
        Target::Args => args(ctx, input),
    }
}

fn short(message: String) -> Result<String, String> {
    if message.len() > MAX_MESSAGE {
        Err(format!(
            "an error message of {} bytes: {}",
            message.len(),
            jmpp_io::stream::quote(&message)
        ))
    } else {
        Ok(message)
    }
}

fn counted(report: &ReadReport) -> Result<(), String> {
    if report.used + report.skipped_total() != report.rows {
        return Err(format!(
            "rows read {} ≠ used {} + skipped {}",
            report.rows,
            report.used,
            report.skipped_total()
        ));
    }
    Ok(())
}

fn read_file(ctx: &mut Context, input: &[u8], ext: &str) -> Result<String, String> {
    let path = ctx.dir.join(format!("input.{ext}"));
    std::fs::write(&path, input).map_err(|e| format!("scratch file: {e}"))?;
    let mut outcome = String::new();
    for bad_rows in [BadRows::Fail, BadRows::Skip] {
        let options = ReadOptions {
            bad_rows,
            origin: None,
            adsb: AdsbOptions::default(),
            ..Default::default()
        };
        match read_tracks(std::slice::from_ref(&path), &options) {
            Err(e) => {
                let message = short(e.to_string())?;
                outcome += message.split(':').nth(2).unwrap_or("error").trim();
            }
            Ok(set) => {
                for (_, r) in &set.files {
                    if bad_rows == BadRows::Skip {
                        counted(r)?;
                    }
                    outcome += &format!("ok{}:{:?};", set.tracks.len(), r.skipped.keys());
                }
                for t in &set.tracks {
                    filter(&ctx.model, &t.rows, &t.id)?;
                }
                by_track_as_whole(&path, &options, &set)?;
            }
        }
    }
    Ok(outcome)
}

/// Reading track by track ([`jmpp_io::grouped`]) gives what reading whole gave, or leaves the
/// file to the whole read.
fn by_track_as_whole(
    path: &Path,
    options: &ReadOptions,
    whole: &jmpp_io::tracks::TrackSet,
) -> Result<(), String> {
    use jmpp_io::grouped::{for_each_track, Grouped};
    let mut got = Vec::new();
    let grouped = for_each_track(
        std::slice::from_ref(&path.to_path_buf()),
        options,
        |_, t| {
            got.push(t);
            Ok::<_, jmpp_io::error::InputError>(())
        },
    )
    .map_err(|e| format!("by track: an error where the whole read had none: {e}"))?;
    if let Grouped::Done { files, origin } = grouped {
        let same_reports = files
            .iter()
            .zip(&whole.files)
            .all(|((_, a), (_, b))| a.rows == b.rows && a.used == b.used && a.skipped == b.skipped);
        let same_tracks = got.len() == whole.tracks.len()
            && got
                .iter()
                .zip(&whole.tracks)
                .all(|(a, b)| a.id == b.id && a.rows == b.rows && a.attributes == b.attributes);
        if !same_reports || !same_tracks || origin != whole.origin {
            return Err(format!(
                "by track differs from whole: reports {same_reports}, tracks {same_tracks} \
                 ({} against {}), origin {origin:?} against {:?}",
                got.len(),
                whole.tracks.len(),
                whole.origin
            ));
        }
    }
    Ok(())
}

/// Clean and filter a track; every state must be finite.
fn filter(
    model: &LinearModel,
    rows: &[jmpp_core::model::observation::Observation],
    id: &str,
) -> Result<(), String> {
    let (pieces, _) = clean_track(&rows[..rows.len().min(5000)], &CleaningSettings::default());
    for piece in pieces {
        let e = estimate_track(model, &piece, false).map_err(|e| e.to_string())?;
        if let Some((k, _)) = e
            .states
            .iter()
            .find(|(_, g)| g.mean.iter().any(|v| !v.is_finite()))
        {
            return Err(format!(
                "track {id}: a non-finite state at t = {} from row {:?}",
                piece[*k].t, piece[*k]
            ));
        }
    }
    Ok(())
}

fn stream(input: &[u8]) -> Result<String, String> {
    use jmpp_io::stream::StreamDecoder;
    let mut decoder = StreamDecoder::new(None, &AdsbOptions::default(), false);
    let mut fixes = Vec::new();
    // Chunk sizes from the input itself, so that a saved input replays exactly.
    let mut rest = input;
    let mut k = 0usize;
    while !rest.is_empty() {
        let n = (1 + (rest[0] as usize * 7 + k) % 97).min(rest.len());
        decoder.push(&rest[..n], &mut fixes);
        rest = &rest[n..];
        k += 1;
    }
    decoder.finish(&mut fixes);
    for s in decoder.samples() {
        short(format!("{s:?}"))?;
    }
    let report = decoder.report();
    Ok(format!(
        "{:?}:{}:{:?}",
        decoder.format(),
        fixes.len().min(3),
        report.skipped.keys()
    ))
}

fn scenario(input: &[u8]) -> Result<String, String> {
    let Ok(text) = std::str::from_utf8(input) else {
        return Ok("not utf-8".into());
    };
    match jmpp_io::scenario::parse_scenario(text, Path::new("fuzz.toml")) {
        Err(e) => short(e.to_string()).map(|m| m.chars().take(40).collect()),
        Ok(s) => {
            let objects: usize = s.classes.iter().map(|c| c.objects).sum();
            let rows = objects.saturating_mul(s.steps);
            if rows <= 20_000 {
                let tracks = simulate(&s, 1).map_err(|e| format!("valid but: {e}"))?;
                for t in &tracks {
                    if t.rows.iter().any(|o| {
                        !o.t.is_finite()
                            || o.measurement
                                .is_some_and(|m| m.position.iter().any(|v| !v.is_finite()))
                    }) {
                        return Err(format!("a non-finite simulated row in track {}", t.id));
                    }
                }
            }
            Ok(format!("ok {}", rows.min(20_001)))
        }
    }
}

fn library(ctx: &mut Context, input: &[u8]) -> Result<String, String> {
    let path = ctx.dir.join("library.json");
    std::fs::write(&path, input).map_err(|e| format!("scratch file: {e}"))?;
    match jmpp_io::library::read_library_file(&path) {
        Err(e) => short(e.to_string()).map(|m| m.chars().take(60).collect()),
        Ok((library, record)) => {
            let scorer = MarginalLikelihood::new(&library, Channel::ALL.to_vec(), 20, 1);
            let ll = scorer.log_likelihoods(&ctx.evidence);
            if ll.iter().any(|v| v.is_nan()) {
                return Err(format!("a NaN class log-likelihood: {ll:?}"));
            }
            if let Some(record) = record {
                let saved = record.saved_classes();
                let features = vec![0.5; saved.features.len()];
                let _ = saved.nearest(&features, false);
            }
            Ok(format!("ok {}", library.len()))
        }
    }
}

/// Longest a `jmpp` run may take before it counts as a hang.
const ARGS_TIMEOUT: Duration = Duration::from_secs(30);

fn args(ctx: &mut Context, input: &[u8]) -> Result<String, String> {
    use std::os::unix::ffi::OsStrExt;
    let Some(jmpp) = &ctx.jmpp else {
        return Err("no jmpp binary (set JMPP or build it beside jmpp-fuzz)".into());
    };
    let args: Vec<&std::ffi::OsStr> = input
        .split(|&b| b == 0)
        .map(std::ffi::OsStr::from_bytes)
        .collect();
    let mut child = std::process::Command::new(jmpp)
        .args(&args)
        .current_dir(&ctx.dir)
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .map_err(|e| format!("cannot run {}: {e}", jmpp.display()))?;
    // Standard error is drained while the command runs: an error that echoes a long
    // argument can fill the pipe, and a child blocked on a full pipe is no hang of jmpp's.
    let reader = child.stderr.take().map(|mut e| {
        std::thread::spawn(move || {
            use std::io::Read;
            let mut bytes = Vec::new();
            let _ = e.read_to_end(&mut bytes);
            String::from_utf8_lossy(&bytes).into_owned()
        })
    });
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().map_err(|e| e.to_string())? {
            break status;
        }
        if start.elapsed() > ARGS_TIMEOUT {
            let _ = child.kill();
            let _ = child.wait();
            return Err(format!(
                "no end after {} s: {args:?}",
                ARGS_TIMEOUT.as_secs()
            ));
        }
        std::thread::sleep(Duration::from_millis(2));
    };
    let stderr = reader.and_then(|r| r.join().ok()).unwrap_or_default();
    // Leave only the input behind for the next run.
    if let Ok(entries) = std::fs::read_dir(&ctx.dir) {
        for entry in entries.flatten() {
            let keep = entry.file_name() == "obs.csv";
            if !keep {
                let p = entry.path();
                let _ = if p.is_dir() {
                    std::fs::remove_dir_all(&p)
                } else {
                    std::fs::remove_file(&p)
                };
            }
        }
    }
    match status.code() {
        Some(0) => Ok("exit 0".into()),
        Some(1 | 2) => {
            // Command-line errors may echo what was typed (clap does): only the first line
            // of the message feeds the corpus.
            let first = stderr.lines().next().unwrap_or("").to_string();
            Ok(format!(
                "exit {}: {}",
                status.code().unwrap_or(0),
                first.chars().take(30).collect::<String>()
            ))
        }
        code => Err(format!(
            "exit {code:?} ({}): {args:?}",
            stderr
                .lines()
                .find(|l| l.contains("panicked"))
                .unwrap_or("killed by a signal")
        )),
    }
}
