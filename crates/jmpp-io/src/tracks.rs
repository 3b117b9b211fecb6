//! Recorded tracks from one or more files, whatever their frame:
//!
//! * the **geodetic** CSV `track_id,t,lat,lon[,alt_m][,more columns]` (WGS-84 degrees, metres,
//!   seconds), converted to a local East-North-Up frame about a given origin or the data's own
//!   centroid. An empty `alt_m` (AIS has none) makes a horizontal-only measurement: such rows
//!   are tracked in 2D, not given a guessed height. Empty `lat` and `lon` make a missing
//!   observation. Extra columns (e.g. `label`, `source`) are carried as the track's
//!   attributes, from its first row.
//! * the **local-frame** CSV `track_id,t,x,y,z` ([`crate::observations`]).
//!
//! * **ADS-B**: SBS-1 text, Beast binary and AVR hex ([`crate::adsb`]), one track per aircraft,
//!   from a file or a live `tcp://HOST:PORT` source.
//!
//! The first bytes and the header tell them apart; a gzip file (by its magic bytes, whatever its name) is
//! decompressed on the fly. In geodetic files rows of one track must not go back in time;
//! equal times and duplicates are left for [`jmpp_core::filter::track_cleaning`] to count.

use crate::adsb::{read_adsb, AdsbFormat, AdsbOptions};
use crate::csv_records::{column, for_each_row, number, open_csv, time, track_id};
use crate::error::{InputError, Problem};
use crate::geodetic_rows::{GeodeticRow, GeodeticTrack};
use crate::observations::read_observations_from;
use crate::read_report::{BadRows, ReadReport};
use jmpp_core::model::geodesy::{EnuFrame, Geodetic};
use jmpp_core::model::observation::Track;
use jmpp_core::model::observation::{Measurement, Observation};
use std::collections::HashMap;
use std::io::{BufRead, BufReader, Read};
use std::path::{Path, PathBuf};

/// Which East-North-Up frame geodetic tracks are converted to.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum FramePolicy {
    /// One frame for every track, about [`ReadOptions::origin`] or the centroid of all
    /// geodetic rows: what maps, topology and state outputs need.
    #[default]
    Common,
    /// Each track in a frame of its own, about the centre of its own positions
    /// ([`jmpp_core::model::geodesy::centre_of`]; `ReadOptions::origin` is not used): its
    /// speeds, headings and profile then do not depend on which other tracks or files are read
    /// with it, where a common frame far from a track tilts its local horizontal.
    PerTrack,
}

/// How to read.
#[derive(Clone, Debug, Default)]
pub struct ReadOptions {
    /// Bad rows: fail (default) or skip and count.
    pub bad_rows: BadRows,
    /// Origin of the ENU frame for geodetic files; `None`: the centroid of all geodetic rows
    /// (mean latitude and longitude, height 0).
    pub origin: Option<Geodetic>,
    /// One frame for all geodetic tracks, or one each.
    pub frame: FramePolicy,
    /// ADS-B decoding: receiver reference and start time.
    pub adsb: AdsbOptions,
    /// How long to listen to a live `tcp://HOST:PORT` source (seconds), or until the peer
    /// closes the connection if sooner; required for such a source.
    pub listen: Option<f64>,
    /// What `tcp://` sources have delivered so far (bytes; frames and positions of ADS-B
    /// layouts), for a progress display while listening.
    pub received: Option<std::sync::Arc<crate::received::Received>>,
}

/// Tracks read from several files.
#[derive(Clone, Debug, Default)]
pub struct TrackSet {
    /// Every track, in file order, then in order of first appearance.
    pub tracks: Vec<Track>,
    /// The file each track came from (index into `files`).
    pub track_file: Vec<usize>,
    /// The files with their read reports.
    pub files: Vec<(PathBuf, ReadReport)>,
    /// The ENU origin used, when any file was geodetic and the frame is common.
    pub origin: Option<Geodetic>,
    /// The origin of the common frame ([`ReadOptions::origin`] or the rows' centroid), when any
    /// file was geodetic, whatever the frame policy: with [`FramePolicy::PerTrack`], the frame
    /// outputs in one frame (maps, topology) use.
    pub common_origin: Option<Geodetic>,
}

/// Open a file, decompressing gzip transparently.
pub fn open_input(path: &Path) -> Result<Box<dyn Read>, InputError> {
    let file = std::fs::File::open(path)
        .map_err(|e| InputError::new(path, None, None, Problem::Io, format!("cannot open: {e}")))?;
    let mut reader = BufReader::new(file);
    let magic = reader
        .fill_buf()
        .map_err(|e| InputError::new(path, None, None, Problem::Io, e.to_string()))?;
    if magic.starts_with(&[0x1f, 0x8b]) {
        Ok(Box::new(flate2::read::MultiGzDecoder::new(reader)))
    } else {
        Ok(Box::new(reader))
    }
}

/// A live TCP source (`tcp://HOST:PORT`, as dump1090 and readsb serve Beast on 30005, AVR on
/// 30002 and SBS-1 on 30003), read until the peer closes or `listen` seconds have passed.
/// A feed does not end by itself, so reading one whole needs `listen` (else an error, before
/// connecting: a silent source would hang the command for ever).
fn connect(
    path: &Path,
    address: &str,
    listen: Option<f64>,
    received: Option<std::sync::Arc<crate::received::Received>>,
) -> Result<Box<dyn Read>, InputError> {
    if listen.is_none() {
        return Err(InputError::new(
            path,
            None,
            None,
            Problem::Io,
            "a live feed does not end by itself: give --listen SECONDS, or follow it as it \
             arrives with `jmpp live`"
                .to_string(),
        ));
    }
    if let Some(s) = listen.filter(|s| !(0.0..=1e9).contains(s)) {
        return Err(InputError::new(
            path,
            None,
            None,
            Problem::OutOfRange,
            format!("--listen must be 0 to 1e9 seconds, got {s}"),
        ));
    }
    let stream = std::net::TcpStream::connect(address).map_err(|e| {
        InputError::new(
            path,
            None,
            None,
            Problem::Io,
            format!("cannot connect: {e}"),
        )
    })?;
    let deadline =
        listen.map(|s| std::time::Instant::now() + std::time::Duration::from_secs_f64(s));
    Ok(Box::new(ListenFor {
        stream,
        deadline,
        received,
    }))
}

/// A TCP stream that ends (reads as end of input) at a deadline, counting what it receives.
struct ListenFor {
    stream: std::net::TcpStream,
    deadline: Option<std::time::Instant>,
    received: Option<std::sync::Arc<crate::received::Received>>,
}

impl Read for ListenFor {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.read_before_deadline(buf)?;
        if let Some(counter) = &self.received {
            counter.add_bytes(n as u64);
        }
        Ok(n)
    }
}

impl ListenFor {
    fn read_before_deadline(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let Some(deadline) = self.deadline else {
            return self.stream.read(buf);
        };
        loop {
            let left = deadline.saturating_duration_since(std::time::Instant::now());
            if left.is_zero() {
                return Ok(0);
            }
            self.stream.set_read_timeout(Some(left))?;
            match self.stream.read(buf) {
                Err(e)
                    if matches!(
                        e.kind(),
                        std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                    ) => {}
                other => return other,
            }
        }
    }
}

#[cfg(feature = "mavlink")]
use crate::mavlink::read_tlog;

/// Without the `mavlink` feature, a telemetry log is refused with the reason.
#[cfg(not(feature = "mavlink"))]
fn read_tlog(
    _reader: impl Read,
    path: &Path,
    _bad_rows: BadRows,
) -> Result<(Vec<Track>, Vec<GeodeticTrack>, ReadReport), InputError> {
    Err(InputError::new(
        path,
        None,
        None,
        Problem::BadFrame,
        "MAVLink telemetry logs need the `mavlink` feature".to_string(),
    ))
}

/// Whether a file is a MAVLink telemetry log (`.tlog`, as QGroundControl and MAVProxy write).
fn is_tlog(path: &Path) -> bool {
    path.extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("tlog"))
}

/// Whether a CSV header line (`first`) is that of a geodetic file: one of the [`CsvLayout`]s,
/// or a header with a `lat` or a `lon` column.
pub(crate) fn is_geodetic_header(first: &str) -> bool {
    let names: Vec<&str> = first
        .trim_end()
        .split(',')
        .map(|h| h.trim().trim_matches('"'))
        .collect();
    CsvLayout::of(&names).is_some()
}

/// A geodetic position as a measurement in `frame`: full with a height, horizontal-only
/// without (the height then does not enter the filter).
pub fn geodetic_measurement(frame: &EnuFrame, lat: f64, lon: f64, alt: Option<f64>) -> Measurement {
    let e = frame.to_enu(&Geodetic {
        lat,
        lon,
        alt: alt.unwrap_or(0.0),
    });
    match alt {
        Some(_) => Measurement::full(e[0], e[1], e[2]),
        None => Measurement::horizontal(e[0], e[1]),
    }
}

/// What one file gave: local tracks, and geodetic ones to convert once the origin is known.
#[derive(Default)]
struct FileTracks {
    local: Vec<Track>,
    geodetic: Vec<GeodeticTrack>,
    /// The file holds geodetic positions (even if none were usable).
    is_geodetic: bool,
}

impl FileTracks {
    fn local(local: Vec<Track>) -> Self {
        FileTracks {
            local,
            ..Default::default()
        }
    }
    fn geodetic(geodetic: Vec<GeodeticTrack>) -> Self {
        FileTracks {
            geodetic,
            is_geodetic: true,
            ..Default::default()
        }
    }
}

/// Read every file into one set of tracks in a common frame.
pub fn read_tracks(paths: &[PathBuf], options: &ReadOptions) -> Result<TrackSet, InputError> {
    let mut set = TrackSet::default();
    // Per file, in order: local tracks, or geodetic rows to convert once the origin is known.
    let mut per_file: Vec<FileTracks> = Vec::new();
    for path in paths {
        let live = path.to_str().and_then(|p| p.strip_prefix("tcp://"));
        let mut reader = match live {
            Some(address) => BufReader::new(connect(
                path,
                address,
                options.listen,
                options.received.clone(),
            )?),
            None => BufReader::new(open_input(path)?),
        };
        if live.is_none() && is_tlog(path) {
            let (local, geodetic, report) = read_tlog(reader, path, options.bad_rows)?;
            set.files.push((path.clone(), report));
            per_file.push(FileTracks {
                is_geodetic: !geodetic.is_empty(),
                local,
                geodetic,
            });
            continue;
        }
        let head = reader
            .fill_buf()
            .map_err(|e| InputError::new(path, None, None, Problem::Io, e.to_string()))?;
        if let Some(format) = AdsbFormat::sniff(head) {
            let (raw, report) = read_adsb(
                format,
                reader,
                path,
                options.bad_rows,
                &options.adsb,
                live.is_some(),
                options.received.clone().filter(|_| live.is_some()),
            )?;
            set.files.push((path.clone(), report));
            per_file.push(FileTracks::geodetic(raw));
            continue;
        }
        if crate::parquet_tracks::looks_like_parquet(head) {
            let text = crate::parquet_tracks::parquet_as_csv(path)?;
            let (raw, report) = read_geodetic(std::io::Cursor::new(text), path, options.bad_rows)?;
            set.files.push((path.clone(), report));
            per_file.push(FileTracks::geodetic(raw));
            continue;
        }
        if crate::json_tracks::looks_like_json(head) {
            let mut text = String::new();
            reader
                .read_to_string(&mut text)
                .map_err(|e| InputError::new(path, None, None, Problem::Io, e.to_string()))?;
            let (raw, report) =
                crate::json_tracks::read_json_tracks(&text, path, options.bad_rows)?;
            set.files.push((path.clone(), report));
            per_file.push(FileTracks::geodetic(raw));
            continue;
        }
        let mut first = String::new();
        reader
            .read_line(&mut first)
            .map_err(|e| InputError::new(path, Some(1), None, Problem::Io, e.to_string()))?;
        let geodetic = is_geodetic_header(&first);
        let chained = std::io::Cursor::new(first.into_bytes()).chain(reader);
        if geodetic {
            let (raw, report) = read_geodetic(chained, path, options.bad_rows)?;
            set.files.push((path.clone(), report));
            per_file.push(FileTracks::geodetic(raw));
        } else {
            let (tracks, report) = read_observations_from(chained, path, options.bad_rows)?;
            set.files.push((path.clone(), report));
            per_file.push(FileTracks::local(tracks));
        }
    }
    let geodetic: Vec<&Vec<GeodeticTrack>> = per_file
        .iter()
        .filter(|f| f.is_geodetic)
        .map(|f| &f.geodetic)
        .collect();
    let origin = options.origin.unwrap_or_else(|| {
        let (mut lat, mut lon, mut n) = (0.0, 0.0, 0usize);
        for tracks in &geodetic {
            for r in tracks.iter().flat_map(|t| &t.rows) {
                if let Some((la, lo, _)) = r.position {
                    lat += la;
                    lon += lo;
                    n += 1;
                }
            }
        }
        let n = n.max(1) as f64;
        Geodetic {
            lat: lat / n,
            lon: lon / n,
            alt: 0.0,
        }
    });
    let frame = EnuFrame::new(origin);
    if !geodetic.is_empty() {
        set.common_origin = Some(origin);
        if options.frame == FramePolicy::Common {
            set.origin = Some(origin);
        }
    }
    for (fi, file) in per_file.into_iter().enumerate() {
        set.track_file
            .extend(std::iter::repeat_n(fi, file.local.len()));
        set.tracks.extend(file.local);
        for t in file.geodetic {
            set.tracks.push(to_local_track(t, &frame, options.frame));
            set.track_file.push(fi);
        }
    }
    Ok(set)
}

/// A geodetic track in `common` or, with [`FramePolicy::PerTrack`], in the frame about the
/// centre of its own positions.
pub(crate) fn to_local_track(t: GeodeticTrack, common: &EnuFrame, policy: FramePolicy) -> Track {
    let own = match policy {
        FramePolicy::Common => None,
        FramePolicy::PerTrack => jmpp_core::model::geodesy::centre_of(
            t.rows
                .iter()
                .filter_map(|r| r.position.map(|(lat, lon, _)| (lat, lon))),
        )
        .map(EnuFrame::new),
    };
    let frame = own.as_ref().unwrap_or(common);
    // A track without a position has no frame of its own (nor needs one).
    let frame_origin = match policy {
        FramePolicy::Common => Some(common.origin),
        FramePolicy::PerTrack => own.as_ref().map(|f| f.origin),
    };
    let rows = t
        .rows
        .iter()
        .map(|r| Observation {
            t: r.t,
            measurement: r
                .position
                .map(|(lat, lon, alt)| geodetic_measurement(frame, lat, lon, alt)),
        })
        .collect();
    Track {
        id: t.id,
        rows,
        attributes: t.attributes,
        frame_origin,
    }
}

/// A number in column `index` within `±range`, `None` when empty.
fn bounded_number(
    record: &csv::StringRecord,
    index: usize,
    name: &str,
    path: &Path,
    line: u64,
    range: f64,
) -> Result<Option<f64>, InputError> {
    let v = number(record, index, name, path, line)?;
    match v {
        Some(v) if v.abs() > range => Err(InputError::new(
            path,
            Some(line),
            Some(name),
            Problem::OutOfRange,
            format!("{v} is outside ±{range}"),
        )),
        _ => Ok(v),
    }
}

/// The geodetic CSV layouts jmpp reads, told apart by their header.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum CsvLayout {
    /// jmpp's own: `track_id,t,lat,lon[,alt_m][,more]`, times in seconds, heights in metres;
    /// every other column is a track attribute.
    Jmpp,
    /// OpenSky Network state vectors (`time,icao24,lat,lon,velocity,heading,vertrate,callsign,
    /// onground,…,baroaltitude,geoaltitude,lastposupdate,lastcontact`): one track per `icao24`,
    /// the time of the position `lastposupdate` (else `time`), Unix seconds; the height
    /// `geoaltitude` (m, GNSS) when the column is there, else `baroaltitude` (m).
    OpenSky,
    /// The `traffic` library's columns (`timestamp,icao24,latitude,longitude,altitude,…`, as
    /// its CSV and Parquet exports write them): one track per `flight_id` when there is one,
    /// else per `icao24`; `timestamp` an ISO 8601 time (an offset such as `+00:00` allowed) or
    /// Unix seconds; the height `geoaltitude`, else `altitude`, both in feet.
    Traffic,
    /// The U.S. MarineCadastre AIS CSV (`MMSI,BaseDateTime,LAT,LON,SOG,COG,…`): one track per
    /// `MMSI`, `BaseDateTime` in UTC, no height (horizontal-only rows). Its rows are in time
    /// order across vessels, not necessarily per vessel: each track's rows are sorted by time.
    MarineCadastre,
}

impl CsvLayout {
    /// The layout a header names, if any (`None`: not a geodetic CSV jmpp reads).
    pub(crate) fn of(headers: &[&str]) -> Option<CsvLayout> {
        let has = |n: &str| headers.iter().any(|h| h.trim() == n);
        if has("lat") && has("lon") && has("track_id") {
            Some(CsvLayout::Jmpp)
        } else if has("icao24") && has("time") && has("lat") && has("lon") {
            Some(CsvLayout::OpenSky)
        } else if has("timestamp") && has("latitude") && has("longitude") {
            Some(CsvLayout::Traffic)
        } else if has("MMSI") && has("BaseDateTime") && has("LAT") && has("LON") {
            Some(CsvLayout::MarineCadastre)
        } else if has("lat") || has("lon") {
            // jmpp's layout with a column missing: its error names the column.
            Some(CsvLayout::Jmpp)
        } else {
            None
        }
    }

    fn source(self) -> Option<&'static str> {
        match self {
            CsvLayout::Jmpp => None,
            CsvLayout::OpenSky => Some("opensky"),
            CsvLayout::Traffic => Some("traffic"),
            CsvLayout::MarineCadastre => Some("marinecadastre"),
        }
    }
}

/// The columns of a geodetic file in one of the [`CsvLayout`]s.
pub(crate) struct GeodeticColumns {
    layout: CsvLayout,
    /// The header, for the names errors give.
    headers: csv::StringRecord,
    id: usize,
    t: usize,
    /// OpenSky: `time`, the time of a row without `lastposupdate`.
    t_fallback: Option<usize>,
    lat: usize,
    lon: usize,
    alt: Option<usize>,
    /// Metres per unit of the height column.
    alt_unit: f64,
    /// Columns carried as attributes (jmpp: every other column).
    extra: Vec<usize>,
}

impl GeodeticColumns {
    pub(crate) fn of(headers: &csv::StringRecord, path: &Path) -> Result<Self, InputError> {
        let names: Vec<&str> = headers.iter().collect();
        let layout = CsvLayout::of(&names).unwrap_or(CsvLayout::Jmpp);
        let find = |n: &str| headers.iter().position(|h| h.trim() == n);
        let (expected, id, t, lat, lon) = match layout {
            CsvLayout::Jmpp => ("track_id,t,lat,lon[,alt_m]", "track_id", "t", "lat", "lon"),
            CsvLayout::OpenSky => ("time,icao24,lat,lon", "icao24", "time", "lat", "lon"),
            CsvLayout::Traffic => (
                "timestamp,icao24,latitude,longitude",
                if find("flight_id").is_some() {
                    "flight_id"
                } else {
                    "icao24"
                },
                "timestamp",
                "latitude",
                "longitude",
            ),
            CsvLayout::MarineCadastre => (
                "MMSI,BaseDateTime,LAT,LON",
                "MMSI",
                "BaseDateTime",
                "LAT",
                "LON",
            ),
        };
        let col = |name: &str| column(headers, name, path, expected);
        let (id, mut t, lat, lon) = (col(id)?, col(t)?, col(lat)?, col(lon)?);
        let mut t_fallback = None;
        if layout == CsvLayout::OpenSky {
            if let Some(p) = find("lastposupdate") {
                t_fallback = Some(t);
                t = p;
            }
        }
        let (alt, alt_unit) = match layout {
            CsvLayout::Jmpp => (find("alt_m"), 1.0),
            CsvLayout::OpenSky => (find("geoaltitude").or(find("baroaltitude")), 1.0),
            CsvLayout::Traffic => (find("geoaltitude").or(find("altitude")), 0.3048),
            CsvLayout::MarineCadastre => (None, 1.0),
        };
        let extra: Vec<usize> = match layout {
            CsvLayout::Jmpp => (0..headers.len())
                .filter(|i| ![Some(id), Some(t), Some(lat), Some(lon), alt].contains(&Some(*i)))
                .collect(),
            CsvLayout::OpenSky | CsvLayout::Traffic => ["callsign", "typecode"]
                .iter()
                .filter_map(|n| find(n))
                .collect(),
            CsvLayout::MarineCadastre => ["VesselName", "VesselType"]
                .iter()
                .filter_map(|n| find(n))
                .collect(),
        };
        Ok(GeodeticColumns {
            layout,
            headers: headers.clone(),
            id,
            t,
            t_fallback,
            lat,
            lon,
            alt,
            alt_unit,
            extra,
        })
    }

    /// Whether each track's rows come in time order (else they are sorted after reading).
    pub(crate) fn ordered(&self) -> bool {
        self.layout != CsvLayout::MarineCadastre
    }

    /// The track id of a row, as [`GeodeticColumns::parse`] reads it.
    pub(crate) fn id_of<'r>(&self, record: &'r csv::StringRecord) -> &'r str {
        record.get(self.id).unwrap_or("").trim()
    }

    /// The time of a row: seconds, or (traffic, MarineCadastre) a UTC time.
    fn time_of(
        &self,
        record: &csv::StringRecord,
        path: &Path,
        line: u64,
    ) -> Result<f64, InputError> {
        let column = match self.t_fallback {
            Some(f) if record.get(self.t).is_none_or(|v| v.trim().is_empty()) => f,
            _ => self.t,
        };
        let name = self.headers[column].trim();
        match self.layout {
            CsvLayout::Jmpp | CsvLayout::OpenSky => time(record, column, name, path, line),
            CsvLayout::Traffic | CsvLayout::MarineCadastre => {
                let raw = record.get(column).unwrap_or("").trim();
                crate::utc_time::parse_timestamp(raw).ok_or_else(|| {
                    InputError::new(
                        path,
                        Some(line),
                        Some(name),
                        Problem::NotNumeric,
                        format!(
                            "'{}' is neither a UTC time (YYYY-MM-DDTHH:MM:SS[.fff][Z|±HH:MM]) nor Unix seconds",
                            crate::byte_lines::quote(raw)
                        ),
                    )
                })
            }
        }
    }

    /// One row; `previous` is the row before it of the same track, if any (a time before it is
    /// an error, in the layouts whose tracks are in time order).
    pub(crate) fn parse<'r>(
        &self,
        record: &'r csv::StringRecord,
        path: &Path,
        line: u64,
        previous: Option<&GeodeticRow>,
    ) -> Result<(&'r str, GeodeticRow), InputError> {
        let id = track_id(record, self.id, path, line)?;
        let t = self.time_of(record, path, line)?;
        let name = |c: usize| self.headers[c].trim();
        let lat = bounded_number(record, self.lat, name(self.lat), path, line, 90.0)?;
        let lon = bounded_number(record, self.lon, name(self.lon), path, line, 180.0)?;
        let alt = match self.alt {
            // Above 1000 km is not a height of anything this reads.
            Some(c) => bounded_number(record, c, name(c), path, line, 1e6 / self.alt_unit)?
                .map(|h| h * self.alt_unit),
            None => None,
        };
        let position = match (lat, lon) {
            (Some(la), Some(lo)) => Some((la, lo, alt)),
            (None, None) => None,
            (None, _) | (_, None) => {
                return Err(InputError::new(
                    path,
                    Some(line),
                    Some(name(if lat.is_none() { self.lat } else { self.lon })),
                    Problem::PartialPosition,
                    format!(
                        "{} and {} must both be given or both be empty",
                        name(self.lat),
                        name(self.lon)
                    ),
                ))
            }
        };
        if let Some(last) = previous.filter(|_| self.ordered()) {
            if t < last.t {
                return Err(InputError::new(
                    path,
                    Some(line),
                    Some(name(self.t)),
                    Problem::TimeNotIncreasing,
                    format!(
                        "time {t} goes back within track '{}' (previous row: t = {})",
                        crate::byte_lines::quote(id),
                        last.t
                    ),
                ));
            }
        }
        Ok((id, GeodeticRow { t, position }))
    }

    /// The attributes of a track from its first row: every extra column's name and value.
    pub(crate) fn attributes(
        &self,
        headers: &csv::StringRecord,
        record: &csv::StringRecord,
    ) -> Vec<(String, String)> {
        let mut attributes: Vec<(String, String)> = self
            .extra
            .iter()
            .map(|&c| {
                (
                    headers[c].trim().to_string(),
                    record.get(c).unwrap_or("").trim().to_string(),
                )
            })
            .collect();
        if let Some(source) = self.layout.source() {
            attributes.push(("source".into(), source.into()));
        }
        attributes
    }
}

fn read_geodetic(
    reader: impl Read,
    path: &Path,
    bad_rows: BadRows,
) -> Result<(Vec<GeodeticTrack>, ReadReport), InputError> {
    let (mut csv, headers) = open_csv(reader, path)?;
    let cols = GeodeticColumns::of(&headers, path)?;
    let mut tracks: Vec<GeodeticTrack> = Vec::new();
    let mut index: HashMap<String, usize> = HashMap::new();
    let mut report = ReadReport::default();
    for_each_row(
        &mut csv,
        &headers,
        path,
        bad_rows,
        &mut report,
        |record, line| {
            let previous = index.get(cols.id_of(record));
            let previous = previous.and_then(|&i| tracks[i].rows.last());
            let (id, row) = cols.parse(record, path, line, previous)?;
            let i = *index.entry(id.to_string()).or_insert_with(|| {
                tracks.push(GeodeticTrack {
                    id: id.to_string(),
                    rows: Vec::new(),
                    attributes: cols.attributes(&headers, record),
                });
                tracks.len() - 1
            });
            tracks[i].rows.push(row);
            Ok(true)
        },
    )?;
    if !cols.ordered() {
        for t in &mut tracks {
            t.rows.sort_by(|a, b| a.t.total_cmp(&b.t));
        }
    }
    Ok((tracks, report))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io::Write;

    fn write(dir: &Path, name: &str, text: &str, gz: bool) -> PathBuf {
        let p = dir.join(name);
        let f = std::fs::File::create(&p).unwrap();
        if gz {
            let mut e = flate2::write::GzEncoder::new(f, flate2::Compression::default());
            e.write_all(text.as_bytes()).unwrap();
            e.finish().unwrap();
        } else {
            let mut f = f;
            f.write_all(text.as_bytes()).unwrap();
        }
        p
    }

    const GEO: &str = "track_id,t,lat,lon,alt_m,label,source\n\
        a,0,47.0,8.0,500,glider,x\n\
        a,1,47.0001,8.0,510,glider,x\n\
        s,0,47.0,8.001,,ship,y\n\
        s,10,,,,ship,y\n";

    /// `tcp://` sources read with counters: every byte the loopback server sent is counted
    /// (what `--listen`'s progress shows); a CSV feed's rows are read as from a file, and an
    /// SBS-1 feed's lines and positions are counted as well.
    #[test]
    fn a_live_source_counts_what_it_receives() {
        fn serve(text: &'static str) -> (String, std::thread::JoinHandle<()>) {
            let listener = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
            let address = listener.local_addr().unwrap();
            let server = std::thread::spawn(move || {
                let (mut socket, _) = listener.accept().unwrap();
                socket.write_all(text.as_bytes()).unwrap();
            });
            (format!("tcp://{address}"), server)
        }
        let read = |source: String| {
            let received = std::sync::Arc::new(crate::received::Received::default());
            let set = read_tracks(
                &[PathBuf::from(source)],
                &ReadOptions {
                    listen: Some(30.0),
                    received: Some(received.clone()),
                    ..Default::default()
                },
            )
            .unwrap();
            (set, received)
        };
        let csv = "track_id,t,x,y,z\na,0,1,2,3\na,1,2,3,4\n";
        let (source, server) = serve(csv);
        let (set, received) = read(source);
        server.join().unwrap();
        assert_eq!(set.tracks.len(), 1);
        assert_eq!(set.tracks[0].rows.len(), 2);
        assert_eq!(received.bytes(), csv.len() as u64);
        assert_eq!(received.frames(), 0, "CSV rows are not counted as frames");

        // Three position lines of two aircraft, one identification and one status line.
        let sbs = "\
MSG,1,1,1,4CA2D6,1,2019/05/24,10:00:00.000,2019/05/24,10:00:00.000,RYR1AB  ,,,,,,,,,,,0
MSG,3,1,1,4CA2D6,1,2019/05/24,10:00:01.500,2019/05/24,10:00:01.520,,37000,,,51.12345,-0.12345,,,0,0,0,0
MSG,3,1,1,4CA2D6,1,2019/05/24,10:00:03.000,2019/05/24,10:00:03.000,,37025,,,51.12400,-0.12000,,,0,0,0,0
MSG,2,1,1,40621D,1,2019/05/24,10:00:03.000,2019/05/24,10:00:03.000,,,10,180,51.47000,-0.45000,,,,,,-1
STA,,5,179,400AE7,10103,2019/05/24,10:00:03.000,2019/05/24,10:00:03.000,RM
";
        let (source, server) = serve(sbs);
        let (set, received) = read(source);
        server.join().unwrap();
        assert_eq!(set.tracks.len(), 2);
        assert_eq!(received.bytes(), sbs.len() as u64);
        assert_eq!(received.frames(), 5);
        assert_eq!(received.positions(), 3);
    }

    /// Geodetic (plain and gzip) and local files in one call: shared origin, ENU positions,
    /// 2D rows where the altitude is empty, missing rows, attributes carried.
    #[test]
    fn reads_geodetic_gzip_and_local_files_together() {
        let dir = tempfile::tempdir().unwrap();
        let a = write(dir.path(), "a.csv", GEO, false);
        let b = write(dir.path(), "b.csv.gz", GEO, true);
        let c = write(dir.path(), "c.csv", "track_id,t,x,y,z\nq,0,1,2,3\n", false);
        let origin = Geodetic {
            lat: 47.0,
            lon: 8.0,
            alt: 0.0,
        };
        let set = read_tracks(
            &[a, b, c],
            &ReadOptions {
                origin: Some(origin),
                ..Default::default()
            },
        )
        .unwrap();
        assert_eq!(set.tracks.len(), 5);
        assert_eq!(set.files.iter().map(|(_, r)| r.rows).sum::<usize>(), 9);
        let glider = &set.tracks[0];
        assert_eq!(glider.id, "a");
        assert_eq!(
            glider.attributes,
            vec![
                ("label".into(), "glider".into()),
                ("source".into(), "x".into())
            ]
        );
        let z0 = glider.rows[0].measurement.unwrap();
        assert!(z0.position.x.abs() < 1e-6 && (z0.position.z - 500.0).abs() < 1e-6);
        let z1 = glider.rows[1].measurement.unwrap();
        assert!((z1.position.y - 11.12).abs() < 0.05, "{z1:?}");
        let ship = &set.tracks[1];
        assert_eq!(ship.rows[0].measurement.unwrap().observed_axis_count(), 2);
        assert!(ship.rows[1].measurement.is_none());
        assert_eq!(set.track_file, vec![0, 0, 1, 1, 2]);
    }

    /// Bad values name file, line and field; with skipping they are counted.
    #[test]
    fn bad_geodetic_rows() {
        let dir = tempfile::tempdir().unwrap();
        let p = write(
            dir.path(),
            "bad.csv",
            "track_id,t,lat,lon,alt_m\na,0,95,8,1\na,1,47,,1\na,2,47,8,x\na,1.5,47,8,1\n",
            false,
        );
        let err = read_tracks(std::slice::from_ref(&p), &ReadOptions::default()).unwrap_err();
        let text = err.to_string();
        assert!(text.contains("bad.csv:2") && text.contains("lat"), "{text}");
        let set = read_tracks(
            &[p],
            &ReadOptions {
                bad_rows: BadRows::Skip,
                ..Default::default()
            },
        )
        .unwrap();
        let r = &set.files[0].1;
        assert_eq!(r.rows, 4);
        assert_eq!(r.used + r.skipped_total(), 4);
        assert_eq!(r.skipped.get(&Problem::OutOfRange), Some(&1));
        assert_eq!(r.skipped.get(&Problem::PartialPosition), Some(&1));
        assert_eq!(r.skipped.get(&Problem::NotNumeric), Some(&1));
    }

    /// A Parquet file and the CSV of the same table give the same tracks, bit for bit; bytes
    /// that only start like Parquet are an error naming the file.
    #[cfg(feature = "parquet")]
    #[test]
    fn a_parquet_table_reads_as_its_csv() {
        use crate::parquet_tracks::tests::{write_traffic_parquet, TRAFFIC_CSV};
        let dir = tempfile::tempdir().unwrap();
        let parquet = dir.path().join("flights.parquet");
        write_traffic_parquet(&parquet);
        let csv = dir.path().join("flights.csv");
        std::fs::write(&csv, TRAFFIC_CSV).unwrap();
        let from_parquet = read_tracks(&[parquet], &ReadOptions::default()).unwrap();
        let from_csv = read_tracks(&[csv], &ReadOptions::default()).unwrap();
        assert_eq!(from_parquet.tracks, from_csv.tracks);
        assert_eq!(from_parquet.tracks.len(), 2);
        assert_eq!(from_parquet.tracks[1].rows[1].t, 1_656_676_802.0);
        let broken = dir.path().join("broken.parquet");
        std::fs::write(&broken, b"PAR1 and nothing else").unwrap();
        let e = read_tracks(&[broken], &ReadOptions::default())
            .unwrap_err()
            .to_string();
        assert!(e.contains("broken.parquet") && e.contains("Parquet"), "{e}");
    }

    /// The recorded layouts people have read as jmpp's own: OpenSky state vectors (position
    /// time `lastposupdate`, GNSS height in metres), the traffic library's columns (ISO times
    /// with an offset, feet, `flight_id` as the track), MarineCadastre AIS (per-vessel rows
    /// out of time order sorted, no height), a readsb trace gzipped, and jet1090 lines.
    #[test]
    fn recorded_layouts_read_as_tracks() {
        let dir = tempfile::tempdir().unwrap();
        let opensky = write(
            dir.path(),
            "states.csv",
            "time,icao24,lat,lon,velocity,heading,vertrate,callsign,onground,alert,spi,squawk,baroaltitude,geoaltitude,lastposupdate,lastcontact\n\
             1500000010,3c6444,52.0,4.0,200,90,0,DLH400  ,False,False,False,1000,10000,10100,1500000009.5,1500000010\n\
             1500000010,4ca7b4,53.0,5.0,200,90,0,,False,False,False,1000,9000,,1500000008.0,1500000010\n\
             1500000020,3c6444,52.0,4.03,200,90,0,DLH400  ,False,False,False,1000,10000,10100,,1500000020\n",
            false,
        );
        let traffic = write(
            dir.path(),
            "traffic.csv",
            "timestamp,flight_id,icao24,callsign,latitude,longitude,altitude,groundspeed\n\
             2022-07-01 12:00:00+00:00,AFR1_1,39b415,AFR1,48.0,2.0,10000,300\n\
             2022-07-01 14:00:01+02:00,AFR1_1,39b415,AFR1,48.001,2.0,10025,300\n",
            false,
        );
        let ais = write(
            dir.path(),
            "AIS_2023_01_01.csv",
            "MMSI,BaseDateTime,LAT,LON,SOG,COG,Heading,VesselName,IMO,CallSign,VesselType,Status,Length,Width,Draft,Cargo,TransceiverClass\n\
             367000001,2023-01-01T00:00:10,40.70,-74.00,5.0,90,90,TUG ONE,,,31,0,20,8,3,,A\n\
             367000001,2023-01-01T00:00:00,40.69,-74.00,5.0,90,90,TUG ONE,,,31,0,20,8,3,,A\n",
            false,
        );
        let trace = write(
            dir.path(),
            "trace_full_3c4b26.json",
            r#"{"icao":"3c4b26","timestamp":1663275600,"trace":[[0,52.1,4.5,35000,450,90,0,0,null,"adsb_icao",null],[1,52.1,4.51,35000,450,90,0,0,null,"adsb_icao",null]]}"#,
            true,
        );
        let jet = write(
            dir.path(),
            "jet1090.jsonl",
            "{\"timestamp\":1700000000,\"icao24\":\"4ca7b4\",\"latitude\":52.25,\"longitude\":3.92,\"altitude\":38000}\n",
            false,
        );
        let set = read_tracks(
            &[opensky, traffic, ais, trace, jet],
            &ReadOptions::default(),
        )
        .unwrap();
        let by_id = |id: &str| set.tracks.iter().find(|t| t.id == id).unwrap();
        let attribute = |t: &Track, k: &str| {
            t.attributes
                .iter()
                .find(|(a, _)| a == k)
                .map(|(_, v)| v.clone())
        };
        let lufthansa = by_id("3c6444");
        assert_eq!(
            lufthansa.rows[0].t, 1_500_000_009.5,
            "lastposupdate is the position's time"
        );
        assert_eq!(
            lufthansa.rows[1].t, 1_500_000_020.0,
            "time where lastposupdate is empty"
        );
        assert_eq!(attribute(lufthansa, "callsign").as_deref(), Some("DLH400"));
        assert_eq!(attribute(lufthansa, "source").as_deref(), Some("opensky"));
        let air_france = by_id("AFR1_1");
        assert_eq!(air_france.rows[0].t, 1_656_676_800.0);
        assert_eq!(
            air_france.rows[1].t, 1_656_676_801.0,
            "the +02:00 offset applied"
        );
        let vessel = by_id("367000001");
        assert!(vessel.rows[0].t < vessel.rows[1].t, "sorted by time");
        assert!(vessel.is_horizontal_only());
        assert_eq!(attribute(vessel, "VesselName").as_deref(), Some("TUG ONE"));
        assert_eq!(by_id("3c4b26").rows.len(), 2);
        assert_eq!(
            attribute(by_id("4ca7b4"), "source").as_deref(),
            Some("opensky")
        );
        assert_eq!(
            set.files.iter().map(|(_, r)| r.used).sum::<usize>(),
            3 + 2 + 2 + 2 + 1
        );
        // The heights: OpenSky's geoaltitude in metres, traffic's altitude in feet.
        let frame = EnuFrame::new(set.origin.unwrap());
        let up = |t: &Track| {
            let m = t.rows[0].measurement.unwrap().position;
            frame.to_geodetic(&[m.x, m.y, m.z]).alt
        };
        assert!((up(lufthansa) - 10_100.0).abs() < 1e-3);
        assert!((up(air_france) - 3048.0).abs() < 1e-3);
    }
}
