//! The input side shared by `jmpp track` and `jmpp profile`: which files (or live sources) to
//! read, in which frame, and how to clean them; every row read is counted.

use clap::Args;
use jmpp_core::filter::track_cleaning::{
    clean_track, CleaningReport, CleaningSettings, RepeatedPositions,
};
use jmpp_core::model::geodesy::Geodetic;
use jmpp_core::model::observation::Track;
use jmpp_io::adsb::AdsbOptions;
use jmpp_io::read_report::{BadRows, ReadReport};
use jmpp_io::tracks::{read_tracks, FramePolicy, ReadOptions};
use std::path::PathBuf;

/// Input files and how to read and clean them.
#[derive(Args, Debug, Clone)]
pub struct InputArgs {
    /// Observation files, told apart by content, plain or gzip: local `track_id,t,x,y,z`
    /// (empty x,y,z where missing, empty z for 2D); geodetic CSV (WGS-84): jmpp's
    /// `track_id,t,lat,lon[,alt_m],...` (empty alt_m for 2D), OpenSky state vectors
    /// (`time,icao24,lat,lon,…,geoaltitude,lastposupdate`), the traffic library's columns
    /// (`timestamp,icao24,latitude,longitude,altitude`, feet) or MarineCadastre AIS
    /// (`MMSI,BaseDateTime,LAT,LON,…`), and Parquet files of those columns (the traffic
    /// library's format); readsb `trace_full` JSON; jet1090 JSON lines; ADS-B
    /// (SBS-1 text, Beast binary, AVR hex); MAVLink `.tlog`; or a live source
    /// `tcp://HOST:PORT` (dump1090/readsb: Beast 30005, AVR 30002, SBS-1 30003). Several
    /// inputs share one ENU frame (`jmpp profile`: each track has its own).
    pub files: Vec<PathBuf>,
    /// ENU origin `LAT,LON[,ALT]` for geodetic input (default: the data's centroid, height 0).
    #[arg(long, value_parser = parse_origin)]
    pub origin: Option<Geodetic>,
    /// ADS-B: receiver position `LAT,LON` for local CPR decoding of surface positions, and of
    /// single airborne frames where that is valid (the aircraft known to be within 180 NM, or
    /// the result within 30 NM).
    #[arg(long, value_parser = parse_origin)]
    pub reference: Option<Geodetic>,
    /// ADS-B: time of the first Beast/AVR frame, Unix seconds or `YYYY-MM-DDTHH:MM:SSZ`
    /// (receiver counters have no epoch; default: the wall clock for live sources, 0 for files).
    #[arg(long, value_parser = jmpp_io::parse_start_time)]
    pub start_time: Option<f64>,
    /// ADS-B: untimed AVR lines (`*…;`) in a file are taken to arrive at this many frames per
    /// second from `--start-time` (their times are otherwise unknown, and they are bad frames).
    #[arg(long)]
    pub assume_rate: Option<f64>,
    /// `tcp://` sources: listen for this many seconds (or until the peer closes); required
    /// with one, as a feed does not end by itself (`jmpp live` follows feeds as they arrive).
    #[arg(long)]
    pub listen: Option<f64>,
    /// Split a track where consecutive rows are more than this many seconds apart.
    #[arg(long, default_value_t = 600.0)]
    pub max_gap: f64,
    /// Keep rows that repeat the previous fix's position as fixes (default: filter them as
    /// missing observations: a stale position is not a new fix).
    #[arg(long)]
    pub keep_repeated: bool,
    /// Skip bad rows (counted and reported) instead of stopping at the first.
    #[arg(long)]
    pub skip_bad: bool,
    /// One ENU frame for all geodetic tracks (the default), or one per track, which a command
    /// that computes only per-track quantities sets (`jmpp profile`).
    #[arg(skip)]
    pub frame: FramePolicy,
}

/// ADS-B decoding options from `--reference`, `--start-time` and `--assume-rate` (shared with
/// `jmpp live`), checked.
pub fn adsb_options(
    reference: Option<Geodetic>,
    start_time: Option<f64>,
    assume_rate: Option<f64>,
) -> anyhow::Result<AdsbOptions> {
    if let Some(r) = assume_rate {
        anyhow::ensure!(
            r.is_finite() && r > 0.0 && r <= 1e7,
            "--assume-rate must be within (0, 1e7] frames per second, got {r}"
        );
    }
    Ok(AdsbOptions {
        reference: reference.map(|g| (g.lat, g.lon)),
        start_time,
        untimed_interval: assume_rate.map(|r| 1.0 / r),
    })
}

/// Cleaning settings from `--max-gap` and `--keep-repeated`, checked (shared with `jmpp
/// live`).
pub fn cleaning_settings(max_gap: f64, keep_repeated: bool) -> anyhow::Result<CleaningSettings> {
    anyhow::ensure!(max_gap > 0.0, "--max-gap must be positive, got {max_gap}");
    Ok(CleaningSettings {
        max_gap,
        repeated: if keep_repeated {
            RepeatedPositions::Keep
        } else {
            RepeatedPositions::Missing
        },
        ..CleaningSettings::default()
    })
}

/// Print each file's read report on stderr when it skipped rows (or `--skip-bad` asks).
pub fn report_reads(files: &[(PathBuf, ReadReport)], skip_bad: bool) {
    for (path, r) in files {
        if skip_bad || r.skipped_total() > 0 {
            eprintln!("{}: {}", path.display(), r.summary());
        }
    }
}

/// Cleaned tracks with what reading and cleaning did.
pub struct CleanInput {
    /// Tracks after cleaning; a track split at gaps gives pieces `id`, `id#1`, ….
    pub tracks: Vec<Track>,
    /// The file each track came from (index into `files`).
    pub track_file: Vec<usize>,
    /// Per file, its read report.
    pub files: Vec<(PathBuf, ReadReport)>,
    /// All files' counts together.
    pub report: ReadReport,
    /// What cleaning did.
    pub cleaning: CleaningReport,
    /// ENU origin, when any input was geodetic.
    pub origin: Option<Geodetic>,
}

impl InputArgs {
    /// A spinner while a `tcp://` source is listened to (on a terminal): which feeds, for how
    /// long, the bytes received so far (the counter the readers add to) and the time so far.
    /// Hidden, and no counter, when no source is live.
    fn listening(
        &self,
    ) -> (
        jmpp_args::output::ProgressBar,
        Option<std::sync::Arc<jmpp_io::received::Received>>,
    ) {
        let live: Vec<String> = self
            .files
            .iter()
            .filter_map(|p| p.to_str().filter(|p| p.starts_with("tcp://")))
            .map(str::to_string)
            .collect();
        match (live.is_empty(), self.listen) {
            (false, Some(seconds)) => {
                let received = std::sync::Arc::new(jmpp_io::received::Received::default());
                let counts = received.clone();
                let bar = jmpp_args::output::receiving(
                    &format!(
                        "listening to {} for {seconds} s (or until the feed closes):",
                        live.join(", ")
                    ),
                    move || received_text(&counts),
                );
                (bar, Some(received))
            }
            _ => (jmpp_args::output::ProgressBar::hidden(), None),
        }
    }

    /// Read every input, report skipped rows on stderr, and clean every track.
    pub fn read_clean(&self) -> anyhow::Result<CleanInput> {
        anyhow::ensure!(!self.files.is_empty(), "no input files given");
        let settings = cleaning_settings(self.max_gap, self.keep_repeated)?;
        let (listening, received) = self.listening();
        let set = read_tracks(
            &self.files,
            &ReadOptions {
                bad_rows: BadRows::skip_if(self.skip_bad),
                origin: self.origin,
                frame: self.frame,
                adsb: adsb_options(self.reference, self.start_time, self.assume_rate)?,
                listen: self.listen,
                received,
            },
        )?;
        listening.finish_and_clear();
        report_reads(&set.files, self.skip_bad);
        let mut report = ReadReport::default();
        for (_, r) in &set.files {
            report.add(r);
        }
        let mut cleaning = CleaningReport::default();
        let mut tracks = Vec::new();
        let mut track_file = Vec::new();
        for (t, file) in set.tracks.into_iter().zip(set.track_file) {
            for piece in clean_pieces(t, &settings, &mut cleaning) {
                tracks.push(piece);
                track_file.push(file);
            }
        }
        report_cleaning(&cleaning, &settings);
        Ok(CleanInput {
            tracks,
            track_file,
            files: set.files,
            report,
            cleaning,
            origin: set.origin,
        })
    }
}

impl InputArgs {
    /// [`InputArgs::read_clean`] one track at a time, in memory bounded by the largest track,
    /// where the files allow it ([`jmpp_io::grouped`]: CSV files grouped by track): every
    /// cleaned piece goes to `each(file_index, piece)` in the order `read_clean` gives, and
    /// the result holds the counts (its `tracks` empty). `None` when the files must be read
    /// whole: the pieces passed so far are to be discarded (only a file that is not grouped
    /// gets so far). `say`: report skipped rows and cleaning on stderr (once per run, for a
    /// command that reads twice).
    pub fn for_each_clean_track(
        &self,
        say: bool,
        mut each: impl FnMut(usize, Track) -> anyhow::Result<()>,
    ) -> anyhow::Result<Option<CleanInput>> {
        anyhow::ensure!(!self.files.is_empty(), "no input files given");
        let settings = cleaning_settings(self.max_gap, self.keep_repeated)?;
        let (listening, received) = self.listening();
        let options = ReadOptions {
            bad_rows: BadRows::skip_if(self.skip_bad),
            origin: self.origin,
            frame: self.frame,
            adsb: adsb_options(self.reference, self.start_time, self.assume_rate)?,
            listen: self.listen,
            received,
        };
        let mut cleaning = CleaningReport::default();
        let grouped = jmpp_io::grouped::for_each_track(&self.files, &options, |file, t| {
            for piece in clean_pieces(t, &settings, &mut cleaning) {
                each(file, piece)?;
            }
            Ok::<_, anyhow::Error>(())
        })?;
        listening.finish_and_clear();
        let jmpp_io::grouped::Grouped::Done { files, origin } = grouped else {
            return Ok(None);
        };
        if say {
            report_reads(&files, self.skip_bad);
            report_cleaning(&cleaning, &settings);
        }
        let mut report = ReadReport::default();
        for (_, r) in &files {
            report.add(r);
        }
        Ok(Some(CleanInput {
            tracks: Vec::new(),
            track_file: Vec::new(),
            files,
            report,
            cleaning,
            origin,
        }))
    }
}

/// A track cleaned ([`clean_track`]) into its pieces: `id`, then `id#1`, `id#2`, … after each
/// gap.
fn clean_pieces(
    t: Track,
    settings: &CleaningSettings,
    cleaning: &mut CleaningReport,
) -> impl Iterator<Item = Track> {
    let (pieces, r) = clean_track(&t.rows, settings);
    cleaning.add(&r);
    pieces.into_iter().enumerate().map(move |(k, rows)| Track {
        id: if k == 0 {
            t.id.clone()
        } else {
            format!("{}#{k}", t.id)
        },
        rows,
        attributes: t.attributes.clone(),
        frame_origin: t.frame_origin,
    })
}

/// Say on stderr what cleaning dropped, if anything.
fn report_cleaning(cleaning: &CleaningReport, settings: &CleaningSettings) {
    if cleaning.dropped() > 0 {
        eprintln!(
            "cleaning dropped {} of {} rows: {} exact duplicates, {} duplicate times \
             (within {} s of the row kept before)",
            cleaning.dropped(),
            cleaning.rows,
            cleaning.exact_duplicates,
            cleaning.duplicate_times,
            settings.min_step
        );
    }
}

/// What reading and cleaning did to the input, as every summary of `jmpp track` and `jmpp
/// profile` reports it: rows read and used, rows skipped by reason, the ENU origin when there
/// is one common frame, rows dropped by cleaning, repeated positions, splits at gaps.
pub struct Accounting {
    /// The table's rows: label and value.
    pub rows: Vec<(String, String)>,
    /// The same counts as JSON (`files`, `rows`, `rows_used`, `rows_skipped`, `cleaning`,
    /// `origin`).
    pub json: serde_json::Value,
}

impl Accounting {
    /// The JSON object `v` with the accounting's keys beside its own.
    pub fn beside(&self, mut v: serde_json::Value) -> serde_json::Value {
        if let (Some(v), serde_json::Value::Object(a)) = (v.as_object_mut(), &self.json) {
            for (k, x) in a {
                v.insert(k.clone(), x.clone());
            }
        }
        v
    }

    /// Print the rows, labels in a column of 31.
    pub fn print(&self) {
        for (label, value) in &self.rows {
            println!("{label:<31}{value}");
        }
    }
}

impl CleanInput {
    /// What reading and cleaning did, read with `args`.
    pub fn accounting(&self, args: &InputArgs) -> Accounting {
        let (report, cleaning) = (&self.report, &self.cleaning);
        let skipped = self.skipped_json();
        let mut rows = vec![(
            "rows read / used".to_string(),
            format!("{} / {}", report.rows, report.used),
        )];
        for (k, v) in &skipped {
            rows.push((format!("rows skipped ({k})"), v.to_string()));
        }
        if let Some(o) = self.origin {
            rows.push((
                "ENU origin".into(),
                format!("{:.6}, {:.6}, {:.1} m", o.lat, o.lon, o.alt),
            ));
        }
        rows.push((
            "dropped: exact duplicates".into(),
            cleaning.exact_duplicates.to_string(),
        ));
        rows.push((
            "dropped: duplicate times".into(),
            cleaning.duplicate_times.to_string(),
        ));
        rows.push((
            if args.keep_repeated {
                "repeated positions (kept)"
            } else {
                "repeated positions (missing)"
            }
            .into(),
            cleaning.repeated_positions.to_string(),
        ));
        rows.push((
            format!("splits at gaps > {} s", args.max_gap),
            cleaning.gap_splits.to_string(),
        ));
        Accounting {
            rows,
            json: serde_json::json!({
                "files": self.files_json(),
                "rows": report.rows,
                "rows_used": report.used,
                "rows_skipped": skipped,
                "cleaning": self.cleaning_json(),
                "origin": self.origin.map(|o| [o.lat, o.lon, o.alt]),
            }),
        }
    }

    /// Skipped rows per reason, for JSON.
    pub fn skipped_json(&self) -> serde_json::Map<String, serde_json::Value> {
        self.report
            .skipped
            .iter()
            .map(|(p, n)| (p.name().to_string(), (*n).into()))
            .collect()
    }

    /// Per file: its name, rows read and used, and skipped rows per reason, for JSON.
    pub fn files_json(&self) -> Vec<serde_json::Value> {
        self.files
            .iter()
            .map(|(path, r)| {
                let skipped: serde_json::Map<String, serde_json::Value> = r
                    .skipped
                    .iter()
                    .map(|(p, n)| (p.name().to_string(), (*n).into()))
                    .collect();
                serde_json::json!({"file": path, "rows": r.rows, "used": r.used, "skipped": skipped})
            })
            .collect()
    }

    /// The cleaning counts, for JSON.
    pub fn cleaning_json(&self) -> serde_json::Value {
        serde_json::json!({
            "exact_duplicates": self.cleaning.exact_duplicates,
            "duplicate_times": self.cleaning.duplicate_times,
            "repeated_positions": self.cleaning.repeated_positions,
            "gap_splits": self.cleaning.gap_splits,
        })
    }
}

/// Comma-separated numbers, as command-line values give them.
pub fn parse_numbers(s: &str) -> Result<Vec<f64>, String> {
    s.split(',')
        .map(|p| {
            p.trim()
                .parse::<f64>()
                .map_err(|_| format!("'{p}' is not a number"))
        })
        .collect()
}

/// Parse `LAT,LON[,ALT]`.
pub fn parse_origin(s: &str) -> Result<Geodetic, String> {
    let v = parse_numbers(s)?;
    let (lat, lon, alt) = match *v.as_slice() {
        [lat, lon] => (lat, lon, 0.0),
        [lat, lon, alt] => (lat, lon, alt),
        _ => return Err("expected LAT,LON or LAT,LON,ALT".into()),
    };
    if lat.abs() > 90.0 || lon.abs() > 180.0 {
        return Err("latitude must be within ±90 and longitude within ±180".into());
    }
    Ok(Geodetic { lat, lon, alt })
}

/// What a live feed has delivered, as `--listen`'s progress shows it: "1,204 frames, 310
/// positions, 12.30 KiB received" (bytes alone for a layout whose frames are not counted).
pub fn received_text(r: &jmpp_io::received::Received) -> String {
    let bytes = jmpp_args::output::bytes(r.bytes());
    match r.frames() {
        0 => format!("{bytes} received"),
        frames => format!(
            "{}, {}, {bytes} received",
            crate::wording::counted(frames as usize, "frame", "frames"),
            crate::wording::counted(r.positions() as usize, "position", "positions"),
        ),
    }
}
