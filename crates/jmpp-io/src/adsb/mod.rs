//! Aircraft positions from ADS-B receivers, one track per ICAO 24-bit address:
//!
//! * **SBS-1 BaseStation** text (port 30003 of dump1090 and readsb): plain CSV, no decoder
//!   needed ([`sbs`]); always built.
//! * **Beast binary** (port 30005) and **AVR raw hex** (`*8D…;` and the timestamped `@…;`,
//!   port 30002): Mode S frames decoded with the `rs1090` crate, CPR positions resolved from
//!   even/odd pairs (global) or against the aircraft's last position or a receiver
//!   `reference` (local) ([`mode_s`], [`beast`], [`avr`]); behind the `adsb` cargo feature.
//!
//! **Altitude** is what the aircraft reports: barometric (pressure altitude, standard
//! atmosphere: ADS-B type codes 9–18 and SBS-1) or GNSS height (type codes 20–22), feet
//! converted to metres. Each track says which in its `altitude` attribute (`barometric`,
//! `gnss`, `mixed` or `none`); jmpp uses either as the up coordinate without converting
//! pressure altitude to geometric height (the difference is a slowly varying offset of up to a
//! few hundred metres, which the filter sees as a bias, not as motion). Surface positions have
//! no altitude and become horizontal-only rows.
//!
//! **Time.** SBS-1 lines carry a UTC date and time (taken as UTC). Beast frames and `@` AVR
//! lines carry a 12 MHz receiver counter with an arbitrary zero: times are
//! `start_time + (ticks − first ticks) / 12 MHz`, with `start_time` given (`--start-time`), or
//! the wall clock at the first frame of a live stream, or 0 (relative seconds) for a file. Plain
//! `*…;` AVR lines carry no time: on a live stream they are stamped on receipt; in a file they
//! are bad frames.
//!
//! Every line or frame is counted in the [`ReadReport`]: used (a position), or skipped as
//! `bad_frame`, `undecodable`, `not_position`, `position_unresolved` or
//! `time_not_increasing`. Only `bad_frame` is a bad row (an error unless bad rows are
//! skipped); the others are what a receiver normally hears.

#[cfg(feature = "adsb")]
pub mod avr;
#[cfg(feature = "adsb")]
pub mod beast;
#[cfg(feature = "adsb")]
pub mod encode;
#[cfg(feature = "adsb")]
pub mod mode_s;
pub mod sbs;

use crate::error::{InputError, Problem};
use crate::geodetic_rows::{GeodeticRow, GeodeticTrack};
use crate::read_report::{BadRows, ReadReport};
use crate::received::Received;
use std::collections::HashMap;
use std::path::Path;
use std::sync::Arc;

/// The Beast framing byte.
pub(crate) const BEAST_ESCAPE: u8 = 0x1a;

/// Payload length (timestamp, signal, frame) of a Beast frame type: `'1'` Mode A/C, `'2'`
/// Mode S short, `'3'` Mode S long, `'4'` status.
pub(crate) fn payload_len(kind: u8) -> Option<usize> {
    match kind {
        b'1' => Some(6 + 1 + 2),
        b'2' => Some(6 + 1 + 7),
        b'3' | b'4' => Some(6 + 1 + 14),
        _ => None,
    }
}

/// Feet to metres.
pub(crate) const FOOT: f64 = 0.3048;

/// Options of the ADS-B readers.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct AdsbOptions {
    /// Receiver position (latitude, longitude in degrees) for local CPR decoding of surface
    /// positions, and of airborne positions without a partner where that is valid
    /// (`mode_s`'s rules).
    pub reference: Option<(f64, f64)>,
    /// Unix time of the first frame, for receiver-counter timestamps.
    pub start_time: Option<f64>,
    /// Seconds between untimed AVR lines in a file, counted from `start_time` (the user's
    /// assumption: such lines carry no time). `None`: they are bad frames.
    pub untimed_interval: Option<f64>,
}

/// Where the altitude of a position came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(not(feature = "adsb"), allow(dead_code))] // GNSS heights come from Mode S only
pub(crate) enum AltitudeSource {
    Barometric,
    Gnss,
}

/// One position of one aircraft.
pub(crate) struct AircraftFix {
    pub(crate) icao24: u32,
    pub(crate) t: f64,
    pub(crate) lat: f64,
    pub(crate) lon: f64,
    /// Altitude in metres and its source; `None` on the surface or when not reported.
    pub(crate) altitude: Option<(f64, AltitudeSource)>,
}

struct Aircraft {
    track: GeodeticTrack,
    callsign: Option<String>,
    barometric: usize,
    gnss: usize,
}

/// Tracks being built from positions per ICAO address, in order of first appearance.
#[derive(Default)]
pub(crate) struct AircraftTracks {
    aircraft: Vec<Aircraft>,
    index: HashMap<u32, usize>,
    /// Where the running counts go while a live source is read.
    received: Option<Arc<Received>>,
}

impl AircraftTracks {
    /// No tracks yet; the counts of frames and positions go to `received` as they grow.
    pub(crate) fn counting(received: Option<Arc<Received>>) -> Self {
        AircraftTracks {
            received,
            ..Default::default()
        }
    }

    /// Pass the report's running counts (frames read, positions used) on to `received`.
    pub(crate) fn tally(&self, report: &ReadReport) {
        if let Some(r) = &self.received {
            r.set_counts(report.rows as u64, report.used as u64);
        }
    }

    fn entry(&mut self, icao24: u32) -> &mut Aircraft {
        let i = *self.index.entry(icao24).or_insert_with(|| {
            self.aircraft.push(Aircraft {
                track: GeodeticTrack {
                    id: format!("{icao24:06x}"),
                    rows: Vec::new(),
                    attributes: Vec::new(),
                },
                callsign: None,
                barometric: 0,
                gnss: 0,
            });
            self.aircraft.len() - 1
        });
        &mut self.aircraft[i]
    }

    /// Note an aircraft's callsign (the first one heard is kept).
    pub(crate) fn callsign(&mut self, icao24: u32, callsign: &str) {
        let a = self.entry(icao24);
        let c = callsign.trim().trim_end_matches('_').trim();
        if a.callsign.is_none() && !c.is_empty() {
            a.callsign = Some(c.to_string());
        }
    }

    /// Add a position; a time before the aircraft's last one is counted, not used.
    pub(crate) fn add(&mut self, fix: AircraftFix, report: &mut ReadReport) {
        let a = self.entry(fix.icao24);
        if a.track.rows.last().is_some_and(|r| fix.t < r.t) {
            *report
                .skipped
                .entry(Problem::TimeNotIncreasing)
                .or_default() += 1;
            return;
        }
        match fix.altitude {
            Some((_, AltitudeSource::Barometric)) => a.barometric += 1,
            Some((_, AltitudeSource::Gnss)) => a.gnss += 1,
            None => {}
        }
        a.track.rows.push(GeodeticRow {
            t: fix.t,
            position: Some((fix.lat, fix.lon, fix.altitude.map(|(h, _)| h))),
        });
        report.used += 1;
        self.tally(report);
    }

    /// The tracks that have positions, with attributes `icao24`, `callsign`, `altitude`.
    pub(crate) fn finish(self) -> Vec<GeodeticTrack> {
        self.aircraft
            .into_iter()
            .filter(|a| !a.track.rows.is_empty())
            .map(|mut a| {
                let altitude = match (a.barometric > 0, a.gnss > 0) {
                    (true, true) => "mixed",
                    (true, false) => "barometric",
                    (false, true) => "gnss",
                    (false, false) => "none",
                };
                a.track.attributes = vec![
                    ("icao24".into(), a.track.id.clone()),
                    ("callsign".into(), a.callsign.unwrap_or_default()),
                    ("altitude".into(), altitude.into()),
                ];
                a.track
            })
            .collect()
    }
}

/// Decode hex digits into `out` (cleared first), as AVR lines and test frames write them.
pub fn decode_hex(hex: &str, out: &mut Vec<u8>) -> Result<(), String> {
    out.clear();
    if !hex.len().is_multiple_of(2) {
        return Err(format!(
            "'{}' has an odd number of hex digits",
            crate::byte_lines::quote(hex)
        ));
    }
    for i in (0..hex.len()).step_by(2) {
        let b = hex
            .get(i..i + 2)
            .and_then(|h| u8::from_str_radix(h, 16).ok())
            .ok_or_else(|| format!("'{}' is not hex", crate::byte_lines::quote(hex)))?;
        out.push(b);
    }
    Ok(())
}

/// Hex digits as bytes (allocating [`decode_hex`]).
pub fn frame_from_hex(hex: &str) -> Result<Vec<u8>, String> {
    let mut out = Vec::with_capacity(hex.len() / 2);
    decode_hex(hex, &mut out)?;
    Ok(out)
}

/// Receiver-counter timestamps (Beast, `@` AVR) and untimed frames to Unix seconds.
#[cfg(feature = "adsb")]
pub(crate) struct FrameClock {
    start: Option<f64>,
    live: bool,
    /// Seconds between untimed frames in a file, and how many were timed so.
    untimed: Option<(f64, u64)>,
    /// The first stamped frame's ticks and the Unix time given to them.
    first: Option<(u64, f64)>,
}

/// Receiver-counter ticks per second (Beast and `@` AVR timestamps).
pub const TICKS_PER_SECOND: f64 = 12e6;

#[cfg(feature = "adsb")]
impl FrameClock {
    /// `start`: Unix time of the first stamped frame (default: the wall clock when `live`,
    /// else 0); `live`: frames arrive now.
    pub(crate) fn new(start: Option<f64>, live: bool) -> Self {
        FrameClock {
            start,
            live,
            untimed: None,
            first: None,
        }
    }

    /// Untimed frames of a file are `interval` seconds apart from `start` (else unknown).
    pub(crate) fn assume_interval(mut self, interval: Option<f64>) -> Self {
        self.untimed = interval.map(|i| (i, 0));
        self
    }

    /// The time of a frame stamped `ticks` (`start + (ticks − first ticks) / 12 MHz`), or of an
    /// untimed frame (`None`: the wall clock when live, else `start + n · interval` for the
    /// n-th untimed frame when an interval is assumed, else unknown).
    pub(crate) fn time(&mut self, ticks: Option<u64>) -> Option<f64> {
        let Some(ticks) = ticks else {
            if self.live {
                return Some(wall_clock());
            }
            let (interval, n) = self.untimed.as_mut()?;
            let t = self.start.unwrap_or(0.0) + *n as f64 * *interval;
            *n += 1;
            return Some(t);
        };
        let (start, live) = (self.start, self.live);
        let (first_ticks, first_time) = *self.first.get_or_insert_with(|| {
            (
                ticks,
                start.unwrap_or_else(|| if live { wall_clock() } else { 0.0 }),
            )
        });
        Some(first_time + (ticks as f64 - first_ticks as f64) / TICKS_PER_SECOND)
    }
}

/// The ADS-B input formats, told apart by their first bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AdsbFormat {
    /// Beast binary frames (`0x1a` escapes).
    Beast,
    /// AVR raw hex lines (`*…;` or `@…;`).
    Avr,
    /// SBS-1 BaseStation text (`MSG,…`).
    Sbs,
}

impl AdsbFormat {
    /// The format whose data starts with `head`, if any: Beast by its first byte; AVR or
    /// SBS-1 by the first line that is not a `#` comment, or, when that line is neither (a
    /// capture cut mid-line), by the line after it.
    pub fn sniff(head: &[u8]) -> Option<AdsbFormat> {
        if head.first() == Some(&0x1a) {
            return Some(AdsbFormat::Beast);
        }
        let mut lines = head
            .split(|&b| b == b'\n')
            .map(<[u8]>::trim_ascii)
            .filter(|l| !l.is_empty() && !l.starts_with(b"#"));
        let first = lines.next()?;
        Self::sniff_line(first).or_else(|| lines.next().and_then(Self::sniff_line))
    }

    fn sniff_line(text: &[u8]) -> Option<AdsbFormat> {
        match text.first() {
            Some(b'*') | Some(b'@') => Some(AdsbFormat::Avr),
            _ if ["MSG,", "SEL,", "ID,", "AIR,", "STA,", "CLK,"]
                .iter()
                .any(|p| text.starts_with(p.as_bytes())) =>
            {
                Some(AdsbFormat::Sbs)
            }
            _ => None,
        }
    }

    /// Its name.
    pub fn name(&self) -> &'static str {
        match self {
            AdsbFormat::Beast => "beast",
            AdsbFormat::Avr => "avr",
            AdsbFormat::Sbs => "sbs",
        }
    }
}

/// Read ADS-B data of `format` from `reader` into geodetic tracks. `live`: the data is a
/// stream arriving now (stamp untimed frames on receipt).
pub(crate) fn read_adsb(
    format: AdsbFormat,
    reader: impl std::io::BufRead,
    path: &Path,
    bad_rows: BadRows,
    options: &AdsbOptions,
    live: bool,
    received: Option<Arc<Received>>,
) -> Result<(Vec<GeodeticTrack>, ReadReport), InputError> {
    match format {
        AdsbFormat::Sbs => sbs::read_sbs(reader, path, bad_rows, received),
        #[cfg(feature = "adsb")]
        AdsbFormat::Beast => beast::read_beast(reader, path, bad_rows, options, live, received),
        #[cfg(feature = "adsb")]
        AdsbFormat::Avr => avr::read_avr(reader, path, bad_rows, options, live, received),
        #[cfg(not(feature = "adsb"))]
        other => {
            let _ = (options, live, received);
            Err(InputError::new(
                path,
                None,
                None,
                Problem::BadFrame,
                format!(
                    "{} input needs the Mode S decoder: build with the `adsb` feature",
                    other.name()
                ),
            ))
        }
    }
}

/// Wall-clock Unix seconds.
#[cfg(feature = "adsb")]
pub(crate) fn wall_clock() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs_f64())
        .unwrap_or(0.0)
}
