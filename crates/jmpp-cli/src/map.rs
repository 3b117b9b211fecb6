//! `jmpp map`: a recording replayed through the engine, as `jmpp live` would, into the live
//! map's page as one self-contained HTML file (tracks with their recent paths, predictions
//! with their ellipses, classes), for a user without a live feed.

use clap::Args;
use jmpp_args::model::ModelArgs;
use jmpp_core::model::geodesy::Geodetic;
use std::path::PathBuf;

/// Arguments of `jmpp map`.
#[derive(Args, Debug)]
pub struct MapArgs {
    /// Observation files of any format `jmpp track` reads.
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// The HTML file to write.
    #[arg(long, short, default_value = "map.html")]
    pub out: PathBuf,
    /// Show the tracks live at this event time (s; default: the end of the recording), each
    /// with its state and predictions at its last observation before it.
    #[arg(long)]
    pub at: Option<f64>,
    /// Predict this many steps ahead of each track's state.
    #[arg(long, default_value_t = 10)]
    pub horizon: usize,
    /// Prediction step (s).
    #[arg(long, default_value_t = 1.0)]
    pub step: f64,
    /// Classify each track (as `jmpp live --classes`: `paper`, or a library JSON).
    #[arg(long)]
    pub classes: Option<String>,
    /// Discover classes online (as `jmpp live --discover`).
    #[arg(long)]
    pub discover: bool,
    /// Profile segment duration (s), with --classes or --discover.
    #[arg(long, default_value_t = 60.0)]
    pub segment: f64,
    /// A track silent for this long (s of event time) ends and leaves the map.
    #[arg(long, default_value_t = 600.0)]
    pub idle_timeout: f64,
    /// A GeoJSON file (coastlines, airspace) drawn under the tracks.
    #[arg(long)]
    pub basemap: Option<PathBuf>,
    /// The page's title (default: the files' names).
    #[arg(long)]
    pub title: Option<String>,
    /// ENU origin `LAT,LON[,ALT]` (default: the files' centroid).
    #[arg(long, value_parser = crate::input::parse_origin)]
    pub origin: Option<Geodetic>,
    /// ADS-B: receiver position `LAT,LON` for local CPR decoding.
    #[arg(long, value_parser = crate::input::parse_origin)]
    pub reference: Option<Geodetic>,
    /// ADS-B: time of the first Beast/AVR frame (Unix seconds or `YYYY-MM-DDTHH:MM:SSZ`).
    #[arg(long, value_parser = jmpp_io::parse_start_time)]
    pub start_time: Option<f64>,
    /// Skip bad rows (counted and reported) instead of stopping at the first.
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

/// `jmpp live`'s arguments with their defaults, for the files given.
fn live_defaults(files: &[PathBuf]) -> crate::live::LiveArgs {
    #[derive(clap::Parser)]
    struct Live {
        #[command(flatten)]
        live: crate::live::LiveArgs,
    }
    let args = std::iter::once(std::ffi::OsString::from("jmpp-live"))
        .chain(files.iter().map(|f| f.as_os_str().to_os_string()));
    <Live as clap::Parser>::parse_from(args).live
}

#[cfg(feature = "http")]
pub fn run(args: MapArgs) -> anyhow::Result<()> {
    anyhow::ensure!(
        args.step.is_finite() && args.step > 0.0,
        "--step must be a positive number of seconds, got {}",
        args.step
    );
    if let Some(at) = args.at {
        anyhow::ensure!(at.is_finite(), "--at must be a time in seconds, got {at}");
    }
    jmpp_args::output::check_outputs(&args.files, &[("--out", args.out.as_path())])?;
    let basemap = args
        .basemap
        .as_deref()
        .map(crate::live_http::read_basemap)
        .transpose()?;
    let title = args.title.clone().unwrap_or_else(|| {
        args.files
            .iter()
            .map(|f| {
                f.file_name()
                    .map_or_else(|| f.display().to_string(), |n| n.to_string_lossy().into())
            })
            .collect::<Vec<_>>()
            .join(", ")
    });
    let mut live = live_defaults(&args.files);
    live.horizon = args.horizon;
    live.step = args.step;
    live.classes = args.classes;
    live.discover = args.discover;
    live.segment = args.segment;
    live.idle_timeout = args.idle_timeout;
    live.origin = args.origin;
    live.reference = args.reference;
    live.start_time = args.start_time;
    live.skip_bad = args.skip_bad;
    live.seed = args.seed;
    live.model = args.model;
    live.given = args.given;
    let view = crate::live::replay_view(&live, args.at)?;
    let page = jmpp_serve::report::static_page(&view, &title, basemap.as_deref());
    let mut file = jmpp_args::output::create_file(&args.out)?;
    std::io::Write::write_all(&mut file, page.as_bytes())?;
    file.finish()?;
    let counts = view.class_counts();
    let classes: Vec<String> = counts.iter().map(|(c, n)| format!("{c} {n}")).collect();
    println!(
        "{}: {} at t = {} s ({}); {}",
        args.out.display(),
        crate::wording::counted(view.live_tracks(), "track", "tracks"),
        view.now().map_or("–".to_string(), |t| format!("{t:.1}")),
        if classes.is_empty() {
            "no classes".to_string()
        } else {
            classes.join(", ")
        },
        if view.live_tracks() > 0 {
            "open it in a browser"
        } else {
            "no track is live at that time"
        }
    );
    Ok(())
}

#[cfg(not(feature = "http"))]
pub fn run(args: MapArgs) -> anyhow::Result<()> {
    let _ = (args, live_defaults);
    anyhow::bail!("jmpp map needs jmpp built with the `http` feature")
}
