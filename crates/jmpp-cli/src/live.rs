//! `jmpp live`: sources into the streaming engine (`jmpp-engine`), its events out as they
//! happen: JSON lines, and CSV files per event kind.
//!
//! Files (any format `jmpp track` reads) are read, then replayed in arrival order (by time,
//! tracks interleaved) as fast as possible or at `--speed`; standard input (`-`) and TCP feeds
//! (`tcp://HOST:PORT`) are read on threads as they arrive. Checkpoints (`--checkpoint`) hold
//! the engine's whole state and how far a file replay got; `--resume` continues from one.

use anyhow::Context;
use clap::Args;
use jmpp_args::model::ModelArgs;
use jmpp_core::classify::online::online_settings;
use jmpp_core::classify::recorded::{calibration_scenario_at, SamplingKey};
use jmpp_core::classify::scorer::ClassLibrary;
use jmpp_core::discover::recognition::{Criterion, RecognitionSettings};
use jmpp_core::filter::kalman::{Filter, KalmanFilter};
use jmpp_core::model::geodesy::{EnuFrame, Geodetic};
use jmpp_core::model::linear::InputTreatment;
use jmpp_core::model::observation::{Measurement, Observation, Track};
use jmpp_core::sim::calibration::{calibrate, scenario_for_model};
use jmpp_core::sim::simulation::Scenario;
use jmpp_engine::event::{ClassEvent, EventBody};
use jmpp_engine::{
    CentreSettings, DiscoverySettings, Engine, EngineSettings, EngineState, Event,
    PredictionSettings, TopologySettings,
};
use jmpp_io::csv_text::report_field;
use jmpp_io::feeds::{spawn_stdin, spawn_tcp, FeedMessage, FeedOptions};
use jmpp_io::read_report::BadRows;
use jmpp_io::states::{write_prediction_row, write_state_row, PREDICTIONS_HEADER, STATES_HEADER};
use jmpp_io::stream::FixPosition;
use jmpp_io::tracks::{geodetic_measurement, read_tracks, FramePolicy, ReadOptions};
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// The checkpoint format's version.
const CHECKPOINT_VERSION: u32 = 1;

/// Arguments of `jmpp live`.
#[derive(Args, Debug, Clone)]
pub struct LiveArgs {
    /// Sources: observation files of any format `jmpp track` reads, MAVLink `.tlog` included
    /// (replayed in time order); `-` for standard input (CSV, JSON lines, SBS-1, AVR or Beast,
    /// told apart by their first bytes); `tcp://HOST:PORT` (a dump1090/readsb feed: Beast
    /// 30005, AVR 30002, SBS-1 30003; reconnected when lost); a MAVLink link `udpin:HOST:PORT`,
    /// `udpout:HOST:PORT` or `tcpout:HOST:PORT` (the vehicle's GLOBAL_POSITION_INT and the
    /// ADSB_VEHICLE traffic it hears). Files cannot be mixed with live feeds.
    #[arg(required = true)]
    pub sources: Vec<String>,
    /// Also predict this many steps ahead of every state.
    #[arg(long, default_value_t = 0)]
    pub horizon: usize,
    /// Prediction step (s).
    #[arg(long, default_value_t = 1.0)]
    pub step: f64,
    /// Classify each track under this class library: `paper` (Table 1) or a library JSON
    /// written by `jmpp profile --print-classes` (each track's posterior as its segments
    /// close); or one written by `jmpp profile --discover --save-classes` (each track's
    /// nearest class centre by its rate-invariant profile, as `jmpp profile --classes` gives
    /// it, once it has --min-samples samples, every --classify-every samples after, and at
    /// its end).
    #[arg(long)]
    pub classes: Option<String>,
    /// A discovered library: least acceleration samples (one per 10 s of track) for a class.
    #[arg(long, default_value_t = 3)]
    pub min_samples: usize,
    /// A discovered library: acceleration samples between class events.
    #[arg(long, default_value_t = 6)]
    pub classify_every: usize,
    /// Write the class library in use (with --discover, the classes discovered so far) to
    /// this JSON file at every checkpoint and on exit; `--classes` reads it back.
    #[arg(long)]
    pub save_classes: Option<PathBuf>,
    /// Discover classes online from the tracks' running profiles (births and deaths).
    #[arg(long)]
    pub discover: bool,
    /// Profile segment duration (s), with --classes or --discover.
    #[arg(long, default_value_t = 60.0)]
    pub segment: f64,
    /// Seconds of event time between discovery rounds.
    #[arg(long, default_value_t = 60.0)]
    pub discover_every: f64,
    /// Live feeds: the data's typical sample interval (s), for the estimation-noise
    /// calibration of --classes and --discover (files: each track's own, measured).
    #[arg(long, default_value_t = 1.0)]
    pub interval: f64,
    /// Reorder window (s): observations are held this long (in event time) and released in
    /// time order; later ones are counted as late.
    #[arg(long, default_value_t = 0.0)]
    pub max_delay: f64,
    /// A track silent for this long (s of event time) ends and is freed.
    #[arg(long, default_value_t = 600.0)]
    pub idle_timeout: f64,
    /// The most live tracks; beyond it the track silent longest is evicted (counted).
    #[arg(long, default_value_t = 100_000)]
    pub max_tracks: usize,
    /// A `stats` event every this many seconds of event time (always one at the end).
    #[arg(long)]
    pub stats_every: Option<f64>,
    /// Topology events under a disk of this range (m): `link_up`, `link_down` and
    /// `link_break_predicted` between live tracks.
    #[arg(long)]
    pub topology_range: Option<f64>,
    /// Seconds of event time between topology rounds.
    #[arg(long, default_value_t = 1.0)]
    pub topology_every: f64,
    /// Look-ahead of `link_break_predicted` (s).
    #[arg(long, default_value_t = 10.0)]
    pub topology_horizon: f64,
    /// Where the events go, one JSON document a line (`-`: standard output, the default
    /// without --http; with --http, only when asked).
    #[arg(long, short)]
    pub out: Option<PathBuf>,
    /// Serve the live map and the HTTP API on this address (`127.0.0.1:8080`; port 0 picks a
    /// free one). A file replay keeps serving after its input ends, until SIGINT/SIGTERM.
    /// docs/API.md lists the endpoints.
    #[arg(long, value_name = "ADDRESS", value_parser = parse_http_address)]
    pub http: Option<std::net::SocketAddr>,
    /// With --http: a GeoJSON file (coastlines, airspace) the map draws under the tracks.
    #[arg(long, requires = "http")]
    pub basemap: Option<PathBuf>,
    /// With --http: events kept for event-stream clients that reconnect with Last-Event-ID.
    #[arg(long, default_value_t = 16_384, requires = "http")]
    pub http_replay: usize,
    /// With --http: events queued per event-stream client; one that falls further behind
    /// loses the oldest (counted in /metrics), and ingest never waits for it.
    #[arg(long, default_value_t = 4096, requires = "http")]
    pub http_client_queue: usize,
    /// Also write CSV files per event kind into this directory: states.csv and
    /// predictions.csv (the layouts of `jmpp track`), classes.csv, track_ends.csv, and
    /// links.csv with `--topology-range`.
    #[arg(long)]
    pub csv_dir: Option<PathBuf>,
    /// Write the engine's whole state to this file (atomically) every --checkpoint-every
    /// seconds of event time, and on SIGINT/SIGTERM.
    #[arg(long)]
    pub checkpoint: Option<PathBuf>,
    /// Seconds of event time between checkpoints.
    #[arg(long, default_value_t = 60.0)]
    pub checkpoint_every: f64,
    /// Continue from a checkpoint: its settings are used (model, classes, windows), and a file
    /// replay goes on after the last observation it had taken.
    #[arg(long)]
    pub resume: Option<PathBuf>,
    /// Files: replay at this many times real time (default: as fast as possible).
    #[arg(long)]
    pub speed: Option<f64>,
    /// Live feeds: stop after this many seconds of wall-clock time (default: when every
    /// feed has ended, or on SIGINT/SIGTERM).
    #[arg(long)]
    pub listen: Option<f64>,
    /// TCP feeds: end a feed when its connection is lost instead of reconnecting.
    #[arg(long)]
    pub no_reconnect: bool,
    /// Origin `LAT,LON[,ALT]` of the ENU frame of the outputs (default: files, their centroid;
    /// feeds, the first position). Each track is filtered in a frame of its own.
    #[arg(long, value_parser = crate::input::parse_origin)]
    pub origin: Option<Geodetic>,
    /// ADS-B: receiver position `LAT,LON` for local CPR decoding (where valid; `jmpp help
    /// track`).
    #[arg(long, value_parser = crate::input::parse_origin)]
    pub reference: Option<Geodetic>,
    /// ADS-B: time of the first Beast/AVR frame (Unix seconds or `YYYY-MM-DDTHH:MM:SSZ`).
    #[arg(long, value_parser = jmpp_io::parse_start_time)]
    pub start_time: Option<f64>,
    /// ADS-B: untimed AVR lines (`*…;`) in a file are taken to arrive at this many frames per
    /// second from `--start-time` (their times are otherwise unknown, and they are bad frames).
    #[arg(long)]
    pub assume_rate: Option<f64>,
    /// Split a track where consecutive rows are more than this many seconds apart.
    #[arg(long, default_value_t = 600.0)]
    pub max_gap: f64,
    /// Keep rows that repeat the previous fix's position as fixes.
    #[arg(long)]
    pub keep_repeated: bool,
    /// Files: skip bad rows (counted and reported) instead of stopping at the first. Feeds
    /// always skip and count them.
    #[arg(long)]
    pub skip_bad: bool,
    /// Seed of the estimation-noise calibration and of discovery.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    #[command(flatten)]
    pub model: ModelArgs,
    /// The options given on the command line, which a discovered library's settings must not
    /// contradict.
    #[arg(skip)]
    pub given: crate::learned_settings::GivenOptions,
}

/// `--http`: `HOST:PORT`, or `:PORT` / `PORT` for 127.0.0.1 (loopback unless an address is
/// named).
fn parse_http_address(s: &str) -> Result<std::net::SocketAddr, String> {
    let s = s.trim();
    let text = if let Some(port) = s.strip_prefix(':') {
        format!("127.0.0.1:{port}")
    } else if s.bytes().all(|b| b.is_ascii_digit()) && !s.is_empty() {
        format!("127.0.0.1:{s}")
    } else {
        s.to_string()
    };
    use std::net::ToSocketAddrs;
    text.to_socket_addrs()
        .map_err(|e| format!("{s:?} is not HOST:PORT ({e})"))?
        .next()
        .ok_or_else(|| format!("{s:?} names no address"))
}

impl LiveArgs {
    /// Where the JSON lines go: `-` for standard output, `None` for nowhere (with --http
    /// and no --out).
    fn events_out(&self) -> Option<&Path> {
        match (&self.out, self.http) {
            (Some(p), _) => Some(p),
            (None, None) => Some(Path::new("-")),
            (None, Some(_)) => None,
        }
    }
}

/// What a checkpoint holds.
#[derive(Serialize, Deserialize)]
struct Checkpoint<S> {
    /// The sources, as given.
    sources: Vec<String>,
    /// Observations a file replay had taken.
    replayed: u64,
    /// The ENU origin in use.
    origin: Option<[f64; 3]>,
    engine: EngineState<S>,
}

/// Where events go.
struct Sinks {
    json: std::io::BufWriter<Box<dyn Write>>,
    states: Option<std::io::BufWriter<std::fs::File>>,
    predictions: Option<std::io::BufWriter<std::fs::File>>,
    classes: Option<std::io::BufWriter<std::fs::File>>,
    ends: Option<std::io::BufWriter<std::fs::File>>,
    links: Option<std::io::BufWriter<std::fs::File>>,
    /// Class names of the library, for classes.csv.
    names: Vec<String>,
    /// Class names of a discovered library, for classes.csv.
    centre_names: Vec<String>,
    events: u64,
}

fn create(
    dir: &Path,
    name: &str,
    header: &str,
) -> anyhow::Result<std::io::BufWriter<std::fs::File>> {
    let path = dir.join(name);
    let file =
        std::fs::File::create(&path).with_context(|| format!("creating {}", path.display()))?;
    let mut w = std::io::BufWriter::new(file);
    writeln!(w, "{header}")?;
    Ok(w)
}

impl Sinks {
    fn new(
        args: &LiveArgs,
        names: Vec<String>,
        centre_names: Vec<String>,
        resumed: bool,
    ) -> anyhow::Result<Self> {
        let json: Box<dyn Write> = match args.events_out() {
            None => Box::new(std::io::sink()),
            Some(out) if out.as_os_str() == "-" => Box::new(std::io::stdout()),
            Some(out) => {
                let file = if resumed {
                    std::fs::OpenOptions::new()
                        .append(true)
                        .create(true)
                        .open(out)
                } else {
                    std::fs::File::create(out)
                };
                Box::new(file.with_context(|| format!("opening {}", out.display()))?)
            }
        };
        let mut sinks = Sinks {
            json: std::io::BufWriter::new(json),
            states: None,
            predictions: None,
            classes: None,
            ends: None,
            links: None,
            names,
            centre_names,
            events: 0,
        };
        if let Some(dir) = &args.csv_dir {
            std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
            sinks.states = Some(create(dir, "states.csv", STATES_HEADER)?);
            if args.horizon > 0 {
                sinks.predictions = Some(create(dir, "predictions.csv", PREDICTIONS_HEADER)?);
            }
            let mut header = "t,source,track_id,by,segment,class".to_string();
            for n in &sinks.names {
                header += &format!(",{}", report_field(&format!("p[{n}]")));
            }
            for n in &sinks.centre_names {
                header += &format!(",{}", report_field(&format!("d2[{n}]")));
            }
            sinks.classes = Some(create(dir, "classes.csv", &header)?);
            sinks.ends = Some(create(
                dir,
                "track_ends.csv",
                "t,source,track_id,reason,rows,states",
            )?);
            if args.topology_range.is_some() {
                sinks.links = Some(create(
                    dir,
                    "links.csv",
                    "t,kind,source_a,track_a,source_b,track_b,probability,probability_at_horizon,break_in_s",
                )?);
            }
        }
        Ok(sinks)
    }

    fn send(&mut self, e: &Event) -> anyhow::Result<()> {
        self.events += 1;
        serde_json::to_writer(&mut self.json, e)?;
        self.json.write_all(b"\n")?;
        match &e.body {
            EventBody::State(s) => {
                if let Some(w) = &mut self.states {
                    write_state_row(w, &s.name.track, e.t, s.observed, &gaussian(&s.estimate))?;
                }
            }
            EventBody::Prediction(p) => {
                if let Some(w) = &mut self.predictions {
                    for k in &p.predictions {
                        write_prediction_row(
                            w,
                            &p.name.track,
                            e.t,
                            k.horizon,
                            k.t,
                            &gaussian(&k.estimate),
                        )?;
                    }
                }
            }
            EventBody::Class(c) => {
                if let Some(w) = &mut self.classes {
                    write_class_row(w, e.t, c)?;
                }
            }
            EventBody::TrackEnd(end) => {
                if let Some(w) = &mut self.ends {
                    writeln!(
                        w,
                        "{},{},{},{},{},{}",
                        e.t,
                        report_field(&end.name.source),
                        report_field(&end.name.track),
                        serde_json::to_value(end.reason)?.as_str().unwrap_or(""),
                        end.rows,
                        end.states
                    )?;
                }
            }
            EventBody::LinkUp(l) | EventBody::LinkBreakPredicted(l) | EventBody::LinkDown(l) => {
                if let Some(w) = &mut self.links {
                    let kind = match &e.body {
                        EventBody::LinkUp(_) => "link_up",
                        EventBody::LinkBreakPredicted(_) => "link_break_predicted",
                        _ => "link_down",
                    };
                    let optional = |x: Option<f64>| x.map_or(String::new(), |x| x.to_string());
                    writeln!(
                        w,
                        "{},{kind},{},{},{},{},{},{},{}",
                        e.t,
                        report_field(&l.a.source),
                        report_field(&l.a.track),
                        report_field(&l.b.source),
                        report_field(&l.b.track),
                        l.probability,
                        optional(l.probability_at_horizon),
                        optional(l.break_in_s)
                    )?;
                }
            }
            _ => {}
        }
        Ok(())
    }

    fn flush(&mut self) -> anyhow::Result<()> {
        self.json.flush()?;
        for w in [
            &mut self.states,
            &mut self.predictions,
            &mut self.classes,
            &mut self.ends,
            &mut self.links,
        ]
        .into_iter()
        .flatten()
        {
            w.flush()?;
        }
        Ok(())
    }
}

fn write_class_row(w: &mut impl Write, t: f64, c: &ClassEvent) -> std::io::Result<()> {
    write!(
        w,
        "{t},{},{},{},{},{}",
        report_field(&c.name.source),
        report_field(&c.name.track),
        match c.by {
            jmpp_engine::event::ClassBy::Library => "library",
            jmpp_engine::event::ClassBy::Discovery => "discovery",
            jmpp_engine::event::ClassBy::Centres => "centres",
        },
        c.segment,
        report_field(c.class.as_deref().unwrap_or(""))
    )?;
    for p in &c.posterior {
        write!(w, ",{p:?}")?;
    }
    for d in &c.squared_distances {
        match d {
            Some(d) => write!(w, ",{d:?}")?,
            None => write!(w, ",")?,
        }
    }
    writeln!(w)
}

fn gaussian(e: &jmpp_engine::event::Estimate) -> jmpp_core::filter::kalman::Gaussian {
    let mut g = jmpp_core::filter::kalman::Gaussian {
        mean: Default::default(),
        cov: Default::default(),
    };
    for i in 0..6 {
        g.mean[i] = e.mean[i];
        for j in 0..6 {
            g.cov[(i, j)] = e.cov[i][j];
        }
    }
    g
}

/// The inputs: files read whole, or live feeds.
enum Inputs {
    Files {
        tracks: Vec<Track>,
        track_file: Vec<usize>,
        files: Vec<String>,
        origin: Option<Geodetic>,
    },
    Feeds,
}

fn is_feed(s: &str) -> bool {
    s == "-"
        || ["tcp://", "udpin:", "udpout:", "tcpout:"]
            .iter()
            .any(|p| s.starts_with(p))
}

pub fn run(args: LiveArgs) -> anyhow::Result<()> {
    let feeds = args.sources.iter().filter(|s| is_feed(s)).count();
    anyhow::ensure!(
        feeds == 0 || feeds == args.sources.len(),
        "files cannot be mixed with live feeds (- or tcp://) in one run"
    );
    anyhow::ensure!(
        args.sources.iter().filter(|s| *s == "-").count() <= 1,
        "standard input (-) can be given once"
    );
    for (name, v) in [
        ("--checkpoint-every", args.checkpoint_every),
        ("--segment", args.segment),
    ] {
        anyhow::ensure!(
            v.is_finite() && v > 0.0,
            "{name} must be a positive number of seconds, got {v}"
        );
    }
    if let Some(s) = args.speed {
        anyhow::ensure!(
            s.is_finite() && s > 0.0,
            "--speed must be positive, got {s}"
        );
    }
    if let Some(s) = args.listen {
        anyhow::ensure!(
            s.is_finite() && (0.0..=1e9).contains(&s),
            "--listen must be 0 to 1e9 seconds, got {s}"
        );
    }
    anyhow::ensure!(
        args.interval.is_finite() && args.interval > 0.0,
        "--interval must be a positive number of seconds, got {}",
        args.interval
    );
    let file_inputs: Vec<PathBuf> = if feeds == 0 {
        args.sources.iter().map(PathBuf::from).collect()
    } else {
        Vec::new()
    };
    let mut outputs = Vec::new();
    if let Some(out) = args.events_out().filter(|o| o.as_os_str() != "-") {
        outputs.push(("--out", out));
    }
    if let Some(c) = &args.checkpoint {
        outputs.push(("--checkpoint", c.as_path()));
    }
    if let Some(c) = &args.save_classes {
        anyhow::ensure!(
            args.classes.is_some() || args.discover,
            "--save-classes needs --classes or --discover"
        );
        outputs.push(("--save-classes", c.as_path()));
    }
    jmpp_args::output::check_outputs(&file_inputs, &outputs)?;
    // The basemap is checked before anything is read or written (and read again to serve).
    if let Some(b) = &args.basemap {
        crate::live_http::read_basemap(b)?;
    }

    let inputs = if feeds == 0 {
        read_files(&args, &file_inputs)?
    } else {
        Inputs::Feeds
    };
    // The settings: from the checkpoint when resuming, else from the arguments.
    let settings = match &args.resume {
        Some(path) => read_settings(path)?,
        None => settings_from(&args, &inputs)?,
    };
    match KalmanFilter::for_model(settings.model) {
        KalmanFilter::Axis(f) => run_with(f, settings, &args, inputs),
        KalmanFilter::Dense(f) => run_with(f, settings, &args, inputs),
    }
}

/// Read the files of a replay (reports on stderr).
fn read_files(args: &LiveArgs, paths: &[PathBuf]) -> anyhow::Result<Inputs> {
    let set = read_tracks(
        paths,
        &ReadOptions {
            bad_rows: BadRows::skip_if(args.skip_bad),
            origin: args.origin,
            // Each track filtered in a frame of its own; outputs in the common one.
            frame: FramePolicy::PerTrack,
            adsb: crate::input::adsb_options(args.reference, args.start_time, args.assume_rate)?,
            ..Default::default()
        },
    )?;
    crate::input::report_reads(&set.files, args.skip_bad);
    Ok(Inputs::Files {
        files: set
            .files
            .iter()
            .map(|(p, _)| p.display().to_string())
            .collect(),
        tracks: set.tracks,
        track_file: set.track_file,
        origin: set.common_origin,
    })
}

/// `jmpp map`: the files replayed through the engine as `jmpp live` would (its settings
/// from `args`), up to event time `at` (all of them when `None`), into the map's view.
#[cfg(feature = "http")]
pub fn replay_view(args: &LiveArgs, at: Option<f64>) -> anyhow::Result<jmpp_serve::view::LiveView> {
    let paths: Vec<PathBuf> = args.sources.iter().map(PathBuf::from).collect();
    let inputs = read_files(args, &paths)?;
    let settings = settings_from(args, &inputs)?;
    match KalmanFilter::for_model(settings.model) {
        KalmanFilter::Axis(f) => replay_view_with(f, settings, inputs, at),
        KalmanFilter::Dense(f) => replay_view_with(f, settings, inputs, at),
    }
}

#[cfg(feature = "http")]
fn replay_view_with<F: Filter>(
    filter: F,
    settings: EngineSettings,
    inputs: Inputs,
    at: Option<f64>,
) -> anyhow::Result<jmpp_serve::view::LiveView>
where
    F::State: Serialize + for<'de> Deserialize<'de>,
{
    use jmpp_serve::view::{LiveView, ViewSettings};
    let Inputs::Files {
        tracks,
        track_file,
        files,
        origin,
    } = inputs
    else {
        anyhow::bail!("jmpp map reads files, not live feeds");
    };
    let names = settings
        .library
        .as_ref()
        .map(|l| l.names.clone())
        .unwrap_or_default();
    let mut engine = Engine::new(filter, settings).map_err(|e| anyhow::anyhow!(e))?;
    if let Some(o) = origin {
        engine
            .set_output_origin(o)
            .map_err(|e| anyhow::anyhow!(e))?;
    }
    for (t, &f) in tracks.iter().zip(&track_file) {
        engine.set_track_sampling(&files[f], &t.id, SamplingKey::of(t));
    }
    let mut view = LiveView::new(ViewSettings::default(), files.clone(), origin, names);
    let bar = jmpp_args::output::progress(
        tracks.iter().map(|t| t.rows.len() as u64).sum(),
        "map: observations replayed",
    );
    let mut events = Vec::new();
    for (i, a) in jmpp_io::source::TrackReplay::new(&tracks).enumerate() {
        if at.is_some_and(|at| a.observation.t > at) {
            break;
        }
        if i.is_multiple_of(1024) {
            bar.set_position(i as u64);
        }
        let (source, track) = (&files[track_file[a.track]], &tracks[a.track]);
        match track.frame_origin {
            Some(frame) => {
                engine.push_in_frame(source, &track.id, &a.observation, frame, &mut events)
            }
            None => engine.push(source, &track.id, &a.observation, &mut events),
        }
        for e in events.drain(..) {
            view.apply(&e);
        }
    }
    bar.finish_and_clear();
    view.set_stats(engine.stats());
    Ok(view)
}

/// The engine settings a checkpoint was made under (the filter's state type does not matter
/// for reading them).
fn read_settings(path: &Path) -> anyhow::Result<EngineSettings> {
    #[derive(Deserialize)]
    struct Head {
        engine: SettingsOnly,
    }
    #[derive(Deserialize)]
    struct SettingsOnly {
        settings: EngineSettings,
    }
    let head: Head = jmpp_io::checkpoint::read_checkpoint(path, CHECKPOINT_VERSION)
        .map_err(|e| anyhow::anyhow!(e))?;
    Ok(head.engine.settings)
}

fn settings_from(args: &LiveArgs, inputs: &Inputs) -> anyhow::Result<EngineSettings> {
    let library_file = match args.classes.as_deref() {
        None | Some("paper") => None,
        Some(path) => Some(jmpp_io::library::read_library_file(Path::new(path))?),
    };
    // A discovered library classifies under the settings it was learned with.
    let mut applied = args.clone();
    if let (Some(path), Some((_, Some(record)))) = (&args.classes, &library_file) {
        crate::learned_settings::apply_record(
            record.learned_with.as_ref(),
            path,
            &args.given,
            crate::learned_settings::RunSettingsMut {
                model: &mut applied.model,
                gate: None,
                min_samples: &mut applied.min_samples,
                max_gap: &mut applied.max_gap,
                keep_repeated: &mut applied.keep_repeated,
                seed: &mut applied.seed,
            },
        )?;
    }
    let args = &applied;
    let model = args.model.model()?;
    anyhow::ensure!(
        !matches!(model.input, InputTreatment::Estimated { .. }),
        "jmpp live filters with the folded input; --unknown-input estimated is for jmpp track"
    );
    let cleaning = crate::input::cleaning_settings(args.max_gap, args.keep_repeated)?;
    let (library, centres) = match args.classes.as_deref() {
        None => (None, None),
        Some("paper") => (Some(ClassLibrary::from_scenario(&Scenario::paper())), None),
        Some(_) => match library_file.expect("read above") {
            (library, None) => (Some(library), None),
            (library, Some(record)) => {
                anyhow::ensure!(
                    args.min_samples > 0 && args.classify_every > 0,
                    "--min-samples and --classify-every must be at least 1"
                );
                let centres = CentreSettings {
                    saved: record.saved_classes(),
                    names: library.names.clone(),
                    base: scenario_for_model(&model)?,
                    seed: args.seed,
                    min_samples: args.min_samples,
                    every: args.classify_every,
                };
                (None, Some(centres))
            }
        },
    };
    let template = library
        .clone()
        .unwrap_or_else(|| ClassLibrary::from_scenario(&Scenario::paper()));
    // A replayed file's track is profiled at its own sampling, a feed's at `--interval`.
    let profiles = library.is_some() || args.discover;
    let profiling_by_sampling = match inputs {
        Inputs::Files { tracks, .. } if profiles => crate::online_profile::profiling_by_sampling(
            tracks,
            &model,
            &template,
            args.segment,
            args.seed,
        )?,
        _ => Vec::new(),
    };
    let profiling = if profiles && profiling_by_sampling.is_empty() {
        let scenario = calibration_scenario_at(&model, &template, args.interval, 1.0, false)?;
        let noise = calibrate(&scenario, &model, false, args.seed);
        Some(online_settings(noise, args.segment, scenario.dt))
    } else {
        None
    };
    Ok(EngineSettings {
        model,
        cleaning,
        prediction: (args.horizon > 0).then_some(PredictionSettings {
            step: args.step,
            steps: args.horizon,
        }),
        max_delay: args.max_delay,
        idle_timeout: args.idle_timeout,
        max_tracks: args.max_tracks,
        stats_every: args.stats_every,
        profiling,
        profiling_by_sampling,
        library,
        centres,
        topology: args.topology_range.map(|range| TopologySettings {
            link: jmpp_core::topology::link_model::LinkModel::Disk { range },
            every: args.topology_every,
            horizon: args.topology_horizon,
        }),
        discovery: args.discover.then_some(DiscoverySettings {
            recognition: RecognitionSettings {
                criterion: Criterion::BicWithBackground,
                delta: 3,
                initial_classes: 1,
                gamma: template.gamma,
                seed: args.seed,
                evidence: 10.0,
            },
            every: args.discover_every,
        }),
    })
}

#[cfg(feature = "mavlink")]
fn mavlink_feed(
    feed: usize,
    address: &str,
    tx: std::sync::mpsc::SyncSender<FeedMessage>,
    stop: Arc<AtomicBool>,
) -> anyhow::Result<std::thread::JoinHandle<()>> {
    Ok(jmpp_io::feeds::spawn_mavlink(
        feed,
        address.to_string(),
        tx,
        stop,
    ))
}

#[cfg(not(feature = "mavlink"))]
fn mavlink_feed(
    _feed: usize,
    address: &str,
    _tx: std::sync::mpsc::SyncSender<FeedMessage>,
    _stop: Arc<AtomicBool>,
) -> anyhow::Result<std::thread::JoinHandle<()>> {
    anyhow::bail!("{address}: MAVLink links need the `mavlink` feature")
}

/// Stop when asked (SIGINT, SIGTERM).
fn stop_flag() -> anyhow::Result<Arc<AtomicBool>> {
    let stop = Arc::new(AtomicBool::new(false));
    for signal in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(signal, stop.clone())?;
    }
    Ok(stop)
}

/// The next multiple of `every` after `t`.
fn next_multiple(t: f64, every: f64) -> f64 {
    ((t / every).floor() + 1.0) * every
}

struct Run<'a, F: Filter> {
    engine: Engine<F>,
    sinks: Sinks,
    args: &'a LiveArgs,
    events: Vec<Event>,
    next_checkpoint: Option<f64>,
    origin: Option<Geodetic>,
    replayed: u64,
    /// The class library file's text when it does not change (no discovery).
    fixed_classes: Option<String>,
    /// `--http`: the map and API.
    http: Option<crate::live_http::Http>,
}

impl<F: Filter> Run<'_, F>
where
    F::State: Serialize + for<'de> Deserialize<'de>,
{
    /// Push a row whose position is in the frame about `frame` (`None`: the output frame).
    fn push(
        &mut self,
        source: &str,
        track: &str,
        row: &Observation,
        frame: Option<Geodetic>,
    ) -> anyhow::Result<()> {
        // The clock is read only for the map's latency histogram.
        let arrived = self.http.as_ref().map(|_| Instant::now());
        match frame {
            Some(frame) => self
                .engine
                .push_in_frame(source, track, row, frame, &mut self.events),
            None => self.engine.push(source, track, row, &mut self.events),
        }
        self.drain_at(arrived, false)?;
        if let (Some(path), Some(t)) = (&self.args.checkpoint, self.engine.newest()) {
            let every = self.args.checkpoint_every;
            let next = *self
                .next_checkpoint
                .get_or_insert_with(|| next_multiple(t, every));
            if t >= next {
                let path = path.clone();
                self.checkpoint(&path)?;
                self.next_checkpoint = Some(next_multiple(t, every));
            }
        }
        Ok(())
    }

    fn drain(&mut self) -> anyhow::Result<()> {
        self.drain_at(None, true)
    }

    /// Send the events made since the last call; `arrived`: when their observation came
    /// (the map's latency histogram; `None` for events no observation brought, and without
    /// --http); `force`: give the map the engine's counters now.
    fn drain_at(&mut self, arrived: Option<Instant>, force: bool) -> anyhow::Result<()> {
        for e in &self.events {
            self.sinks.send(e)?;
        }
        if let Some(http) = &mut self.http {
            let engine = &self.engine;
            http.publish(&self.events, || engine.stats(), arrived, force);
        }
        self.events.clear();
        Ok(())
    }

    /// `--http` after a file replay's input ended: serve until SIGINT or SIGTERM.
    fn serve_until_stopped(&mut self, stop: &AtomicBool) -> anyhow::Result<()> {
        if self.http.is_none() {
            return Ok(());
        }
        self.drain()?;
        self.sinks.flush()?;
        let s = self.engine.stats();
        eprintln!(
            "input ended: {} observations, {} live tracks; serving until interrupted (Ctrl-C)",
            s.observations, s.live_tracks
        );
        while !stop.load(Ordering::Relaxed) {
            std::thread::sleep(Duration::from_millis(50));
        }
        stop.store(false, Ordering::Relaxed);
        Ok(())
    }

    fn checkpoint(&mut self, path: &Path) -> anyhow::Result<()> {
        // What the checkpoint continues after is written out first.
        self.sinks.flush()?;
        let c = Checkpoint {
            sources: self.args.sources.clone(),
            replayed: self.replayed,
            origin: self.origin.map(|o| [o.lat, o.lon, o.alt]),
            engine: self.engine.state(),
        };
        jmpp_io::checkpoint::write_checkpoint(path, CHECKPOINT_VERSION, &c)
            .map_err(|e| anyhow::anyhow!(e))?;
        self.save_classes()
    }

    /// `--save-classes`: the library in use, written whole or not at all.
    fn save_classes(&self) -> anyhow::Result<()> {
        let Some(path) = &self.args.save_classes else {
            return Ok(());
        };
        let text = match self.engine.discovered_library() {
            Some(library) => jmpp_io::library::library_to_json(&library, None),
            None => match &self.fixed_classes {
                Some(t) => t.clone(),
                None => return Ok(()),
            },
        };
        let mut file = jmpp_args::output::create_file(path)?;
        writeln!(file, "{text}")?;
        file.finish()
    }

    /// End: with a checkpoint and a stop signal, save and leave the tracks live; else end
    /// every track and emit the final stats.
    fn end(&mut self, stopped: bool) -> anyhow::Result<()> {
        match (&self.args.checkpoint, stopped) {
            (Some(path), true) => {
                let path = path.clone();
                self.checkpoint(&path)?;
                eprintln!("stopped; state saved to {}", path.display());
            }
            _ => {
                self.engine.finish(&mut self.events);
                self.drain()?;
                match &self.args.checkpoint {
                    Some(path) => {
                        let path = path.clone();
                        self.checkpoint(&path)?;
                    }
                    None => self.save_classes()?,
                }
            }
        }
        self.sinks.flush()?;
        let s = self.engine.stats();
        eprintln!(
            "{} observations: {} states of {} tracks; late {}, duplicates {}, non-finite {}, \
             evicted tracks {}; {} events",
            s.observations,
            s.states,
            s.tracks_started,
            s.late,
            s.exact_duplicates + s.duplicate_times,
            s.non_finite,
            s.tracks_evicted,
            self.sinks.events
        );
        if !s.skipped_input.is_empty() {
            let parts: Vec<String> = s
                .skipped_input
                .iter()
                .map(|(k, v)| format!("{v} {k}"))
                .collect();
            eprintln!("skipped input: {}", parts.join(", "));
        }
        Ok(())
    }
}

/// The text `--save-classes` writes when the classes do not change: the library given with
/// `--classes` (a discovered one with its centres).
fn fixed_classes(args: &LiveArgs, settings: &EngineSettings) -> anyhow::Result<Option<String>> {
    if args.save_classes.is_none() || settings.discovery.is_some() {
        return Ok(None);
    }
    Ok(match args.classes.as_deref() {
        None => None,
        Some("paper") => settings
            .library
            .as_ref()
            .map(|l| jmpp_io::library::library_to_json(l, None)),
        // As read (its numbers are not parsed and printed again).
        Some(path) => Some(
            std::fs::read_to_string(path)
                .with_context(|| format!("reading {path}"))?
                .trim_end()
                .to_string(),
        ),
    })
}

fn run_with<F: Filter>(
    filter: F,
    settings: EngineSettings,
    args: &LiveArgs,
    inputs: Inputs,
) -> anyhow::Result<()>
where
    F::State: Serialize + for<'de> Deserialize<'de>,
{
    let stop = stop_flag()?;
    let (engine, replayed, origin) = match &args.resume {
        Some(path) => {
            let c: Checkpoint<F::State> =
                jmpp_io::checkpoint::read_checkpoint(path, CHECKPOINT_VERSION)
                    .map_err(|e| anyhow::anyhow!(e))?;
            anyhow::ensure!(
                c.sources == args.sources,
                "{}: made from the sources {:?}, not {:?}",
                path.display(),
                c.sources,
                args.sources
            );
            let origin = c.origin.map(|[lat, lon, alt]| Geodetic { lat, lon, alt });
            (Engine::from_state(filter, c.engine), c.replayed, origin)
        }
        None => (
            Engine::new(filter, settings.clone()).map_err(|e| anyhow::anyhow!(e))?,
            0,
            args.origin,
        ),
    };
    let names = settings
        .library
        .as_ref()
        .map(|l| l.names.clone())
        .unwrap_or_default();
    let centre_names = settings
        .centres
        .as_ref()
        .map(|c| c.names.clone())
        .unwrap_or_default();
    let mut run = Run {
        engine,
        sinks: Sinks::new(args, names.clone(), centre_names, args.resume.is_some())?,
        args,
        events: Vec::new(),
        next_checkpoint: None,
        origin,
        replayed,
        fixed_classes: fixed_classes(args, &settings)?,
        http: None,
    };
    if let Some(address) = args.http {
        let (file_origin, sources) = match &inputs {
            Inputs::Files { origin, files, .. } => (*origin, files.clone()),
            Inputs::Feeds => (None, args.sources.clone()),
        };
        run.http = Some(crate::live_http::Http::start(
            crate::live_http::HttpSettings {
                address,
                basemap: args.basemap.as_deref(),
                replay: args.http_replay,
                client_queue: args.http_client_queue,
                sources,
                origin: run.origin.or(file_origin),
                library: names.clone(),
            },
        )?);
    }
    match inputs {
        Inputs::Files {
            tracks,
            track_file,
            files,
            origin,
        } => {
            if run.origin.is_none() {
                run.origin = origin;
            }
            if let Some(o) = run.origin {
                run.engine
                    .set_output_origin(o)
                    .map_err(|e| anyhow::anyhow!(e))?;
            }
            for (t, &f) in tracks.iter().zip(&track_file) {
                run.engine
                    .set_track_sampling(&files[f], &t.id, SamplingKey::of(t));
            }
            if let Some(http) = &run.http {
                for (t, &f) in tracks.iter().zip(&track_file) {
                    if let Some((_, c)) = t.attributes.iter().find(|(k, _)| k == "callsign") {
                        if !c.is_empty() {
                            http.set_callsign(&files[f], &t.id, c);
                        }
                    }
                }
            }
            let start = Instant::now();
            let mut first_t = None;
            let skip = run.replayed as usize;
            let bar = replay_progress(args, &tracks, skip);
            for a in jmpp_io::source::TrackReplay::new(&tracks).skip(skip) {
                if stop.load(Ordering::Relaxed) {
                    bar.finish_and_clear();
                    return run.end(true);
                }
                if run.replayed.is_multiple_of(1024) {
                    bar.set_position(run.replayed);
                }
                if let Some(speed) = args.speed {
                    let t0 = *first_t.get_or_insert(a.observation.t);
                    let due =
                        start + Duration::from_secs_f64(((a.observation.t - t0) / speed).max(0.0));
                    if let Some(wait) = due.checked_duration_since(Instant::now()) {
                        std::thread::sleep(wait);
                    }
                }
                run.replayed += 1;
                let (source, track) = (&files[track_file[a.track]], &tracks[a.track]);
                run.push(source, &track.id, &a.observation, track.frame_origin)?;
            }
            bar.finish_and_clear();
            run.serve_until_stopped(&stop)?;
            run.end(false)
        }
        Inputs::Feeds => feeds(run, args, stop),
    }
}

/// A bar of the observations replayed from files, on a terminal's stderr while the events go
/// elsewhere (`--out FILE`, or standard output redirected); hidden otherwise, so that it never
/// mixes with events on the terminal.
fn replay_progress(
    args: &LiveArgs,
    tracks: &[jmpp_core::model::observation::Track],
    done: usize,
) -> jmpp_args::output::ProgressBar {
    use std::io::IsTerminal;
    let events_on_terminal =
        args.events_out() == Some(Path::new("-")) && std::io::stdout().is_terminal();
    if events_on_terminal {
        return jmpp_args::output::ProgressBar::hidden();
    }
    let total: usize = tracks.iter().map(|t| t.rows.len()).sum();
    let bar = jmpp_args::output::progress(total as u64, "live: observations replayed");
    bar.set_position(done as u64);
    bar
}

fn feeds<F: Filter>(
    mut run: Run<'_, F>,
    args: &LiveArgs,
    stop: Arc<AtomicBool>,
) -> anyhow::Result<()>
where
    F::State: Serialize + for<'de> Deserialize<'de>,
{
    let options = FeedOptions {
        adsb: crate::input::adsb_options(args.reference, args.start_time, args.assume_rate)?,
        reconnect: !args.no_reconnect,
        ..FeedOptions::default()
    };
    let (tx, rx) = std::sync::mpsc::sync_channel(256);
    let feed_stop = Arc::new(AtomicBool::new(false));
    let mut threads = Vec::new();
    for (i, s) in args.sources.iter().enumerate() {
        threads.push(if let Some(address) = s.strip_prefix("tcp://") {
            spawn_tcp(
                i,
                address.to_string(),
                options,
                tx.clone(),
                feed_stop.clone(),
            )
        } else if s == "-" {
            spawn_stdin(i, options, tx.clone(), feed_stop.clone())
        } else {
            mavlink_feed(i, s, tx.clone(), feed_stop.clone())?
        });
    }
    drop(tx);
    let deadline = args
        .listen
        .map(|s| Instant::now() + Duration::from_secs_f64(s));
    if let Some(o) = run.origin {
        run.engine
            .set_output_origin(o)
            .map_err(|e| anyhow::anyhow!(e))?;
    }
    let (bar, received) = feed_progress(args);
    let (mut frames, mut positions) = (0u64, 0u64);
    let mut lost_at: Vec<Option<Instant>> = vec![None; args.sources.len()];
    let mut ended = 0;
    let mut stopped = false;
    while ended < args.sources.len() {
        if stop.load(Ordering::Relaxed) {
            stopped = true;
            break;
        }
        if deadline.is_some_and(|d| Instant::now() >= d) {
            break;
        }
        let message = match rx.recv_timeout(Duration::from_millis(50)) {
            Ok(m) => m,
            Err(std::sync::mpsc::RecvTimeoutError::Timeout) => continue,
            Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => break,
        };
        match message {
            FeedMessage::Fixes {
                feed,
                fixes,
                skipped,
            } => {
                frames += fixes.len() as u64;
                for (p, n) in skipped {
                    frames += n;
                    run.engine.count_skipped(p.name(), n);
                }
                positions += fixes
                    .iter()
                    .filter(|f| !matches!(f.position, FixPosition::Missing))
                    .count() as u64;
                received.set_counts(frames, positions);
                let source = &args.sources[feed];
                for f in fixes {
                    // A geodetic fix goes into its track's own frame: about the track's
                    // first position.
                    let (measurement, frame) = match f.position {
                        FixPosition::Missing => (None, run.engine.track_frame(source, &f.track)),
                        FixPosition::Local { x, y, z } => (
                            Some(match z {
                                Some(z) => Measurement::full(x, y, z),
                                None => Measurement::horizontal(x, y),
                            }),
                            None,
                        ),
                        FixPosition::Geodetic { lat, lon, alt } => {
                            let own = run
                                .engine
                                .track_frame(source, &f.track)
                                .unwrap_or(Geodetic { lat, lon, alt: 0.0 });
                            let m = geodetic_measurement(&EnuFrame::new(own), lat, lon, alt);
                            (Some(m), Some(own))
                        }
                    };
                    run.push(
                        source,
                        &f.track,
                        &Observation {
                            t: f.t,
                            measurement,
                        },
                        frame,
                    )?;
                    if run.origin.is_none() {
                        if let Some(o) = run.engine.output_origin() {
                            run.origin = Some(o);
                            if let Some(http) = &run.http {
                                http.set_origin(o);
                            }
                            eprintln!("ENU origin {:.6}, {:.6} (the first position)", o.lat, o.lon);
                        }
                    }
                }
                run.sinks.flush()?;
            }
            FeedMessage::Connected { feed } => {
                run.engine.count_feed("connected");
                match lost_at[feed].take() {
                    Some(at) => eprintln!(
                        "{}: reconnected after {:.2} s",
                        args.sources[feed],
                        at.elapsed().as_secs_f64()
                    ),
                    None => eprintln!("{}: connected", args.sources[feed]),
                }
            }
            FeedMessage::Disconnected { feed, reason } => {
                run.engine.count_feed("disconnected");
                lost_at[feed].get_or_insert_with(Instant::now);
                eprintln!("{}: {reason}", args.sources[feed]);
            }
            FeedMessage::Ended { .. } => ended += 1,
        }
    }
    feed_stop.store(true, Ordering::Relaxed);
    drop(rx);
    bar.finish_and_clear();
    run.end(stopped)
}

/// A spinner of the frames and positions received from the feeds, on a terminal's stderr
/// while the events go elsewhere (as [`replay_progress`]); hidden otherwise.
fn feed_progress(
    args: &LiveArgs,
) -> (
    jmpp_args::output::ProgressBar,
    Arc<jmpp_io::received::Received>,
) {
    use std::io::IsTerminal;
    let received = Arc::new(jmpp_io::received::Received::default());
    if args.events_out() == Some(Path::new("-")) && std::io::stdout().is_terminal() {
        return (jmpp_args::output::ProgressBar::hidden(), received);
    }
    let counts = received.clone();
    let how_long = match args.listen {
        Some(s) => format!(" for {s} s"),
        None => String::new(),
    };
    let bar = jmpp_args::output::receiving(
        &format!("live: listening to {}{how_long}:", args.sources.join(", ")),
        move || {
            format!(
                "{}, {} received",
                crate::wording::counted(counts.frames() as usize, "frame", "frames"),
                crate::wording::counted(counts.positions() as usize, "position", "positions"),
            )
        },
    );
    (bar, received)
}
