//! Byte streams to fixes, incrementally: what a live source (a TCP feed, standard input) reads
//! arrives in chunks of any size, cut anywhere, and may hold anything. [`StreamDecoder::push`]
//! takes each chunk and yields the fixes it completes; [`StreamDecoder::finish`] ends the
//! stream. Nothing here stops on bad input: every line or frame is counted in the
//! [`ReadReport`] (used, or skipped by kind), and the first few problems are kept with their
//! line or byte offset ([`StreamDecoder::samples`]) quoting at most 100 bytes.
//!
//! The format is told from the first bytes, as the file readers do: Beast binary (`0x1a`, or
//! any byte that text does not have), AVR (`*…;`, `@…;`), SBS-1 (`MSG,…`), JSON lines (`{`), or
//! CSV with a header (`track_id,t,x,y,z` or `track_id,t,lat,lon[,alt_m]`). A stream joined in
//! mid-line (a receiver's feed) has a partial first line; up to three lines that tell nothing
//! are counted as bad and the next is tried.
//!
//! **Bounded.** Text is split into lines as bytes, at most [`MAX_LINE`] bytes each: an endless
//! line costs one bad row (`line_too_long`) and 64 KiB of memory, never more; a line that is
//! not UTF-8 is one bad row (`not_utf8`). Beast frames are at most 21 bytes.

#[cfg(feature = "adsb")]
use crate::adsb::FrameClock;
use crate::adsb::{payload_len, AdsbOptions, BEAST_ESCAPE as ESCAPE};
use crate::error::Problem;
use crate::read_report::ReadReport;

pub use crate::byte_lines::{quote, MAX_LINE};

/// Problems kept with their place, per stream.
const SAMPLES: usize = 5;

/// Where a fix is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FixPosition {
    /// Local East-North-Up metres (`z` `None`: horizontal only).
    Local {
        /// East.
        x: f64,
        /// North.
        y: f64,
        /// Up.
        z: Option<f64>,
    },
    /// WGS-84 degrees and metres (`alt` `None`: no height).
    Geodetic {
        /// Latitude.
        lat: f64,
        /// Longitude.
        lon: f64,
        /// Height.
        alt: Option<f64>,
    },
    /// A row with its position left empty: a missing observation.
    Missing,
}

/// One fix of one track.
#[derive(Clone, Debug, PartialEq)]
pub struct StreamFix {
    /// The track (for ADS-B, the ICAO address in hex).
    pub track: String,
    /// Time (s).
    pub t: f64,
    /// Where.
    pub position: FixPosition,
}

/// The formats a stream can carry.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StreamFormat {
    /// Beast binary.
    Beast,
    /// AVR hex lines.
    Avr,
    /// SBS-1 BaseStation lines.
    Sbs,
    /// JSON lines.
    JsonLines,
    /// CSV with a header.
    Csv,
}

impl StreamFormat {
    /// Its name.
    pub fn name(&self) -> &'static str {
        match self {
            StreamFormat::Beast => "beast",
            StreamFormat::Avr => "avr",
            StreamFormat::Sbs => "sbs",
            StreamFormat::JsonLines => "json-lines",
            StreamFormat::Csv => "csv",
        }
    }
}

/// A problem and where it was.
#[derive(Clone, Debug, PartialEq)]
pub struct ProblemSample {
    /// Line (text) or byte offset (Beast), 1-based for lines.
    pub at: u64,
    /// Whether `at` is a byte offset.
    pub byte_offset: bool,
    /// The kind.
    pub problem: Problem,
    /// What was wrong, quoting at most 100 bytes.
    pub message: String,
}

/// The CSV columns of a header.
#[derive(Clone, Debug, PartialEq)]
struct CsvColumns {
    track: usize,
    t: usize,
    /// (x, y, z) or (lat, lon, alt), the third optional.
    a: usize,
    b: usize,
    c: Option<usize>,
    geodetic: bool,
}

/// Beast framing state.
#[derive(Clone, Debug, Default)]
struct BeastState {
    /// After an escape outside a frame: the next byte is the type.
    after_escape: bool,
    /// Inside a frame: its type, payload length, the payload so far and whether the last
    /// payload byte was an escape.
    frame: Option<(u8, usize)>,
    payload: Vec<u8>,
    escape_in_payload: bool,
    /// In a run of bytes outside any frame (counted once).
    in_junk: bool,
}

/// Decodes one byte stream into fixes.
pub struct StreamDecoder {
    format: Option<StreamFormat>,
    /// Lines that told nothing about the format.
    unsniffed: usize,
    line: Vec<u8>,
    /// The current line overflowed: skip to its end.
    overflow: bool,
    line_no: u64,
    offset: u64,
    csv: Option<CsvColumns>,
    beast: BeastState,
    #[cfg(feature = "adsb")]
    live: bool,
    #[cfg(feature = "adsb")]
    clock: FrameClock,
    #[cfg(feature = "adsb")]
    decoder: crate::adsb::mode_s::ModeSDecoder,
    #[cfg(feature = "adsb")]
    frame: Vec<u8>,
    report: ReadReport,
    samples: Vec<ProblemSample>,
}

impl StreamDecoder {
    /// A decoder; `format`: the format when known (else sniffed); `live`: the stream arrives
    /// now (untimed ADS-B frames are stamped on receipt; Beast counters start at the wall
    /// clock unless `adsb.start_time` is given).
    pub fn new(format: Option<StreamFormat>, adsb: &AdsbOptions, live: bool) -> Self {
        #[cfg(not(feature = "adsb"))]
        let _ = (adsb, live);
        StreamDecoder {
            format,
            unsniffed: 0,
            line: Vec::new(),
            overflow: false,
            line_no: 0,
            offset: 0,
            csv: None,
            beast: BeastState::default(),
            #[cfg(feature = "adsb")]
            live,
            #[cfg(feature = "adsb")]
            clock: FrameClock::new(adsb.start_time, live).assume_interval(adsb.untimed_interval),
            #[cfg(feature = "adsb")]
            decoder: crate::adsb::mode_s::ModeSDecoder::new(adsb.reference),
            #[cfg(feature = "adsb")]
            frame: Vec::with_capacity(14),
            report: ReadReport::default(),
            samples: Vec::new(),
        }
    }

    /// The format, once known.
    pub fn format(&self) -> Option<StreamFormat> {
        self.format
    }

    /// What was read so far: rows (lines or frames), used, skipped by kind. The Mode S
    /// decoder's own counts (undecodable, not a position, unresolved) are included.
    pub fn report(&self) -> ReadReport {
        #[cfg(feature = "adsb")]
        {
            let mut r = self.report.clone();
            r.add(&self.decoder.report);
            r
        }
        #[cfg(not(feature = "adsb"))]
        self.report.clone()
    }

    /// The first problems, with their place.
    pub fn samples(&self) -> &[ProblemSample] {
        &self.samples
    }

    fn bad(&mut self, problem: Problem, message: String) {
        self.report.count(problem);
        if self.samples.len() < SAMPLES {
            let beast = self.format == Some(StreamFormat::Beast);
            self.samples.push(ProblemSample {
                at: if beast { self.offset } else { self.line_no },
                byte_offset: beast,
                problem,
                message,
            });
        }
    }

    /// Decode a chunk; completed fixes are appended to `out`.
    pub fn push(&mut self, bytes: &[u8], out: &mut Vec<StreamFix>) {
        if self.format.is_none() && self.line.is_empty() {
            if let Some(&b) = bytes.iter().find(|b| !b.is_ascii_whitespace()) {
                if b == ESCAPE || is_binary(bytes) {
                    self.format = Some(StreamFormat::Beast);
                }
            }
        }
        if self.format == Some(StreamFormat::Beast) {
            for &b in bytes {
                self.offset += 1;
                self.beast_byte(b, out);
            }
            return;
        }
        let mut rest = bytes;
        while !rest.is_empty() {
            match rest.iter().position(|&b| b == b'\n') {
                Some(i) => {
                    self.take_line_part(&rest[..i]);
                    rest = &rest[i + 1..];
                    self.end_line(out);
                }
                None => {
                    self.take_line_part(rest);
                    rest = &[];
                }
            }
        }
    }

    /// The stream ended: a last line without a newline is decoded; a Beast frame cut short is
    /// counted.
    pub fn finish(&mut self, out: &mut Vec<StreamFix>) {
        if self.format == Some(StreamFormat::Beast) {
            if self.beast.frame.is_some() || self.beast.after_escape || self.beast.escape_in_payload
            {
                self.report.rows += 1;
                self.bad(Problem::BadFrame, "Beast frame cut short at the end".into());
                self.beast = BeastState::default();
            }
            return;
        }
        if !self.line.is_empty() || self.overflow {
            self.end_line(out);
        }
    }

    fn take_line_part(&mut self, part: &[u8]) {
        if self.overflow {
            return;
        }
        if self.line.len() + part.len() > MAX_LINE {
            self.overflow = true;
            self.line.clear();
            self.line.shrink_to(MAX_LINE);
            return;
        }
        self.line.extend_from_slice(part);
    }

    fn end_line(&mut self, out: &mut Vec<StreamFix>) {
        self.line_no += 1;
        if std::mem::take(&mut self.overflow) {
            self.report.rows += 1;
            self.bad(
                Problem::LineTooLong,
                format!("a line longer than {MAX_LINE} bytes"),
            );
            return;
        }
        let line = std::mem::take(&mut self.line);
        match std::str::from_utf8(&line) {
            Ok(text) => {
                let text = text.trim();
                if !text.is_empty() {
                    self.text_line(text, out);
                }
            }
            Err(e) => {
                self.report.rows += 1;
                let at = e.valid_up_to();
                self.bad(
                    Problem::NotUtf8,
                    format!("byte {} of the line is not UTF-8", at + 1),
                );
            }
        }
        self.line = line;
        self.line.clear();
    }

    fn text_line(&mut self, text: &str, out: &mut Vec<StreamFix>) {
        if self.format.is_none() {
            match sniff_line(text) {
                Some(f) => self.format = Some(f),
                None => {
                    self.report.rows += 1;
                    self.unsniffed += 1;
                    let why = if self.unsniffed > 3 {
                        "not a line of any format jmpp reads (AVR, SBS-1, JSON lines, CSV with a \
                         track_id,t,x,y,z or track_id,t,lat,lon header)"
                    } else {
                        "a partial or unknown first line"
                    };
                    self.bad(Problem::BadFrame, format!("'{}': {why}", quote(text)));
                    return;
                }
            }
        }
        match self.format.expect("sniffed") {
            StreamFormat::Csv if self.csv.is_none() => {
                match csv_header(text) {
                    Ok(c) => self.csv = Some(c),
                    Err(m) => {
                        self.report.rows += 1;
                        self.bad(Problem::MissingColumn, m);
                    }
                }
                return;
            }
            _ => {}
        }
        self.report.rows += 1;
        match self.format.expect("sniffed") {
            StreamFormat::Csv => {
                let columns = self.csv.clone().expect("a header");
                match csv_row(text, &columns) {
                    Ok(fix) => {
                        self.report.used += 1;
                        out.push(fix);
                    }
                    Err((p, m)) => self.bad(p, format!("'{}': {m}", quote(text))),
                }
            }
            StreamFormat::JsonLines => match json_row(text) {
                Ok(fix) => {
                    self.report.used += 1;
                    out.push(fix);
                }
                Err((p, m)) => self.bad(p, format!("'{}': {m}", quote(text))),
            },
            StreamFormat::Sbs => match crate::adsb::sbs::parse_line(text) {
                Ok(crate::adsb::sbs::Line::Position(fix)) => {
                    self.report.used += 1;
                    out.push(adsb_fix(&fix));
                }
                Ok(_) => self.report.count(Problem::NotPosition),
                Err((_, m)) => self.bad(Problem::BadFrame, quote(&m)),
            },
            StreamFormat::Avr => self.avr_line(text, out),
            StreamFormat::Beast => unreachable!("Beast is not text"),
        }
    }

    #[cfg(feature = "adsb")]
    fn avr_line(&mut self, text: &str, out: &mut Vec<StreamFix>) {
        let mut frame = std::mem::take(&mut self.frame);
        match crate::adsb::avr::parse_line(text, &mut frame) {
            Ok(ticks) => match self.clock.time(ticks) {
                Some(_) if frame.len() == 2 => self.report.count(Problem::NotPosition),
                Some(t) => self.decoded(t, &frame, out),
                None => self.bad(
                    Problem::BadFrame,
                    format!(
                        "'{}' has no timestamp (--assume-rate spaces untimed lines evenly)",
                        quote(text)
                    ),
                ),
            },
            Err(m) => self.bad(Problem::BadFrame, quote(&m)),
        }
        self.frame = frame;
    }

    #[cfg(not(feature = "adsb"))]
    fn avr_line(&mut self, _text: &str, _out: &mut Vec<StreamFix>) {
        self.bad(
            Problem::BadFrame,
            "AVR input needs the Mode S decoder: build with the `adsb` feature".into(),
        );
    }

    #[cfg(feature = "adsb")]
    fn decoded(&mut self, t: f64, frame: &[u8], out: &mut Vec<StreamFix>) {
        if let crate::adsb::mode_s::Decoded::Fix(fix) = self.decoder.frame(t, frame) {
            self.report.used += 1;
            out.push(adsb_fix(&fix));
        }
    }

    fn beast_byte(&mut self, b: u8, out: &mut Vec<StreamFix>) {
        if let Some((kind, len)) = self.beast.frame {
            if self.beast.escape_in_payload {
                self.beast.escape_in_payload = false;
                if b == ESCAPE {
                    self.beast.payload.push(ESCAPE);
                } else {
                    // A lone escape: the frame was cut short, and `b` is the next one's type.
                    self.bad(Problem::BadFrame, "Beast frame cut short".into());
                    self.beast.frame = None;
                    self.beast.after_escape = true;
                    self.beast_byte(b, out);
                    return;
                }
            } else if b == ESCAPE {
                self.beast.escape_in_payload = true;
                return;
            } else {
                self.beast.payload.push(b);
            }
            if self.beast.payload.len() == len {
                self.beast.frame = None;
                self.beast_frame(kind, out);
            }
            return;
        }
        if self.beast.after_escape {
            self.beast.after_escape = false;
            self.report.rows += 1;
            match payload_len(b) {
                Some(len) => {
                    self.beast.frame = Some((b, len));
                    self.beast.payload.clear();
                }
                None => self.bad(
                    Problem::BadFrame,
                    format!("unknown Beast frame type 0x{b:02x}"),
                ),
            }
            return;
        }
        if b == ESCAPE {
            self.beast.after_escape = true;
            self.beast.in_junk = false;
        } else if !self.beast.in_junk {
            self.beast.in_junk = true;
            self.report.rows += 1;
            self.bad(
                Problem::BadFrame,
                format!("0x{b:02x} outside a Beast frame"),
            );
        }
    }

    #[cfg(feature = "adsb")]
    fn beast_frame(&mut self, kind: u8, out: &mut Vec<StreamFix>) {
        if kind == b'1' || kind == b'4' {
            self.report.count(Problem::NotPosition);
            return;
        }
        let payload = std::mem::take(&mut self.beast.payload);
        let ticks = payload[..6]
            .iter()
            .fold(0u64, |acc, &b| (acc << 8) | u64::from(b));
        // A live feed without timestamps (all zero) is stamped on receipt.
        let stamp = (ticks != 0 || !self.live).then_some(ticks);
        match self.clock.time(stamp) {
            Some(t) => self.decoded(t, &payload[7..], out),
            None => self.bad(Problem::BadFrame, "Beast frame without a timestamp".into()),
        }
        self.beast.payload = payload;
    }

    #[cfg(not(feature = "adsb"))]
    fn beast_frame(&mut self, _kind: u8, _out: &mut Vec<StreamFix>) {
        self.bad(
            Problem::BadFrame,
            "Beast input needs the Mode S decoder: build with the `adsb` feature".into(),
        );
    }
}

/// Whether a chunk holds bytes that text streams do not (so it is binary: Beast).
fn is_binary(bytes: &[u8]) -> bool {
    bytes
        .iter()
        .take(256)
        .any(|&b| b < 0x20 && !matches!(b, b'\n' | b'\r' | b'\t'))
}

fn sniff_line(text: &str) -> Option<StreamFormat> {
    match crate::adsb::AdsbFormat::sniff(text.as_bytes()) {
        Some(crate::adsb::AdsbFormat::Avr) => return Some(StreamFormat::Avr),
        Some(crate::adsb::AdsbFormat::Sbs) => return Some(StreamFormat::Sbs),
        _ => {}
    }
    if text.starts_with('{') {
        return Some(StreamFormat::JsonLines);
    }
    csv_header(text).ok().map(|_| StreamFormat::Csv)
}

fn csv_header(text: &str) -> Result<CsvColumns, String> {
    let names: Vec<&str> = text.split(',').map(str::trim).collect();
    let find = |n: &str| names.iter().position(|h| *h == n);
    let (Some(track), Some(t)) = (find("track_id"), find("t")) else {
        return Err(format!(
            "header '{}' lacks track_id and t (expected track_id,t,x,y,z or track_id,t,lat,lon[,alt_m])",
            quote(text)
        ));
    };
    if let (Some(a), Some(b)) = (find("lat"), find("lon")) {
        return Ok(CsvColumns {
            track,
            t,
            a,
            b,
            c: find("alt_m"),
            geodetic: true,
        });
    }
    match (find("x"), find("y")) {
        (Some(a), Some(b)) => Ok(CsvColumns {
            track,
            t,
            a,
            b,
            c: find("z"),
            geodetic: false,
        }),
        _ => Err(format!(
            "header '{}' has neither x,y nor lat,lon",
            quote(text)
        )),
    }
}

/// Split a CSV line into fields (RFC 4180 quotes).
fn csv_fields(text: &str) -> Vec<String> {
    if !text.contains('"') {
        return text.split(',').map(|f| f.trim().to_string()).collect();
    }
    let mut fields = Vec::new();
    let mut field = String::new();
    let mut quoted = false;
    let mut chars = text.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '"' if quoted && chars.peek() == Some(&'"') => {
                field.push('"');
                chars.next();
            }
            '"' => quoted = !quoted,
            ',' if !quoted => fields.push(std::mem::take(&mut field)),
            c => field.push(c),
        }
    }
    fields.push(field);
    fields
}

type RowError = (Problem, String);

fn number(field: Option<&str>, name: &str) -> Result<Option<f64>, RowError> {
    match field.map(str::trim) {
        None | Some("") => Ok(None),
        Some(f) => match f.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(Some(v)),
            Ok(_) => Err((
                Problem::NotFinite,
                format!("{name} '{}' is not finite", quote(f)),
            )),
            Err(_) => Err((
                Problem::NotNumeric,
                format!("{name} '{}' is not a number", quote(f)),
            )),
        },
    }
}

fn position(
    geodetic: bool,
    a: Option<f64>,
    b: Option<f64>,
    c: Option<f64>,
) -> Result<FixPosition, RowError> {
    match (a, b) {
        (None, None) => Ok(FixPosition::Missing),
        (Some(a), Some(b)) if geodetic => {
            if a.abs() > 90.0 || b.abs() > 180.0 {
                return Err((
                    Problem::OutOfRange,
                    format!("({a}, {b}) is not a latitude and longitude"),
                ));
            }
            Ok(FixPosition::Geodetic {
                lat: a,
                lon: b,
                alt: c,
            })
        }
        (Some(x), Some(y)) => Ok(FixPosition::Local { x, y, z: c }),
        _ => Err((Problem::PartialPosition, "a position half given".into())),
    }
}

fn csv_row(text: &str, c: &CsvColumns) -> Result<StreamFix, RowError> {
    let f = csv_fields(text);
    let get = |i: usize| f.get(i).map(String::as_str);
    let track = get(c.track)
        .filter(|s| !s.is_empty())
        .ok_or((Problem::FieldCount, "no track_id".to_string()))?;
    let t = number(get(c.t), "t")?.ok_or((Problem::NotNumeric, "no time".to_string()))?;
    let position = position(
        c.geodetic,
        number(get(c.a), if c.geodetic { "lat" } else { "x" })?,
        number(get(c.b), if c.geodetic { "lon" } else { "y" })?,
        match c.c {
            Some(i) => number(get(i), if c.geodetic { "alt_m" } else { "z" })?,
            None => None,
        },
    )?;
    Ok(StreamFix {
        track: track.to_string(),
        t,
        position,
    })
}

fn json_row(text: &str) -> Result<StreamFix, RowError> {
    let v: serde_json::Value =
        serde_json::from_str(text).map_err(|e| (Problem::BadFrame, format!("not JSON: {e}")))?;
    let field = |n: &str| v.get(n).filter(|x| !x.is_null());
    let track = match field("track_id") {
        Some(serde_json::Value::String(s)) => s.clone(),
        Some(serde_json::Value::Number(n)) => n.to_string(),
        _ => return Err((Problem::FieldCount, "no track_id".into())),
    };
    let num = |n: &str| -> Result<Option<f64>, RowError> {
        match field(n) {
            None => Ok(None),
            Some(x) => x
                .as_f64()
                .filter(|v| v.is_finite())
                .map(Some)
                .ok_or((Problem::NotNumeric, format!("{n} is not a finite number"))),
        }
    };
    let t = num("t")?.ok_or((Problem::NotNumeric, "no time".to_string()))?;
    let geodetic = field("lat").is_some() || field("lon").is_some();
    let position = if geodetic {
        position(true, num("lat")?, num("lon")?, num("alt_m")?)?
    } else {
        position(false, num("x")?, num("y")?, num("z")?)?
    };
    Ok(StreamFix { track, t, position })
}

fn adsb_fix(fix: &crate::adsb::AircraftFix) -> StreamFix {
    StreamFix {
        track: format!("{:06x}", fix.icao24),
        t: fix.t,
        position: FixPosition::Geodetic {
            lat: fix.lat,
            lon: fix.lon,
            alt: fix.altitude.map(|(h, _)| h),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn decode_in_chunks(data: &[u8], chunk: usize) -> (Vec<StreamFix>, ReadReport) {
        let mut d = StreamDecoder::new(None, &AdsbOptions::default(), false);
        let mut out = Vec::new();
        for c in data.chunks(chunk) {
            d.push(c, &mut out);
        }
        d.finish(&mut out);
        (out, d.report())
    }

    /// CSV and JSON lines give the same fixes whatever the chunking; quoted ids round-trip.
    #[test]
    fn text_rows_decode_whatever_the_chunks() {
        let csv = "track_id,t,x,y,z\n\"a,b\",0,1,2,3\nb,1,,,\nc,2,5,6,\n";
        for chunk in [1, 3, 7, 1000] {
            let (fixes, report) = decode_in_chunks(csv.as_bytes(), chunk);
            assert_eq!(report.rows, 3);
            assert_eq!(report.used, 3);
            assert_eq!(fixes[0].track, "a,b");
            assert_eq!(
                fixes[0].position,
                FixPosition::Local {
                    x: 1.0,
                    y: 2.0,
                    z: Some(3.0)
                }
            );
            assert_eq!(fixes[1].position, FixPosition::Missing);
            assert_eq!(
                fixes[2].position,
                FixPosition::Local {
                    x: 5.0,
                    y: 6.0,
                    z: None
                }
            );
        }
        let json = "{\"track_id\":7,\"t\":1.5,\"lat\":50,\"lon\":8,\"alt_m\":100}\n";
        let (fixes, _) = decode_in_chunks(json.as_bytes(), 4);
        assert_eq!(fixes[0].track, "7");
        assert_eq!(
            fixes[0].position,
            FixPosition::Geodetic {
                lat: 50.0,
                lon: 8.0,
                alt: Some(100.0)
            }
        );
    }

    /// An endless line, invalid UTF-8 and junk each cost one counted bad row, and decoding
    /// goes on after them.
    #[test]
    fn endless_lines_and_invalid_bytes_are_counted_and_skipped() {
        let mut data = b"track_id,t,x,y,z\n".to_vec();
        data.extend(std::iter::repeat_n(b'7', 3 * MAX_LINE));
        data.extend(b"\na,\xff\xfe,1,2,3\na,1,1,2,3\na,x,1,2,3\n");
        let (fixes, report) = decode_in_chunks(&data, 4096);
        assert_eq!(fixes.len(), 1);
        assert_eq!(report.skipped.get(&Problem::LineTooLong), Some(&1));
        assert_eq!(report.skipped.get(&Problem::NotUtf8), Some(&1));
        assert_eq!(report.skipped.get(&Problem::NotNumeric), Some(&1));
        assert_eq!(report.rows, report.used + report.skipped_total());
    }

    /// A stream joined mid-line: the partial first line is counted, the rest decodes.
    #[cfg(feature = "adsb")]
    #[test]
    fn avr_joined_mid_line_and_cut_at_the_end() {
        let data = b"C382D690C8AC2863A7;\n@0100000000008D40621D58C386435CC412692AD6;\n\
                     @0100016E36008D40621D58C382D690C8AC2863A7;\n@0100016E";
        for chunk in [1, 5, 100] {
            let (fixes, report) = decode_in_chunks(data, chunk);
            assert_eq!(fixes.len(), 1, "{report:?}");
            assert_eq!(report.skipped.get(&Problem::BadFrame), Some(&2));
            assert_eq!(report.rows, 4);
            assert_eq!(fixes[0].t, 2.0);
        }
    }

    /// Beast frames split anywhere decode; junk and a trailing lone escape are counted.
    #[cfg(feature = "adsb")]
    #[test]
    fn beast_frames_split_anywhere() {
        use crate::adsb::beast::encode_frame;
        use crate::adsb::frame_from_hex;
        let t0: u64 = 0x1a_0000_0000;
        let mut data = encode_frame(
            t0,
            0x1a,
            &frame_from_hex("8D40621D58C386435CC412692AD6").unwrap(),
        );
        data.extend([0x55, 0x66]);
        data.extend(encode_frame(
            t0 + 24_000_000,
            0x40,
            &frame_from_hex("8D40621D58C382D690C8AC2863A7").unwrap(),
        ));
        data.push(0x1a);
        for chunk in [1, 2, 3, 64] {
            let (fixes, report) = decode_in_chunks(&data, chunk);
            assert_eq!(fixes.len(), 1);
            assert_eq!(
                report.skipped.get(&Problem::BadFrame),
                Some(&2),
                "{report:?}"
            );
            assert_eq!(report.rows, report.used + report.skipped_total());
        }
    }

    /// A number too long to be finite is quoted short in the problem sample (the whole field
    /// was echoed).
    #[test]
    fn long_non_finite_numbers_are_quoted_short() {
        let text = format!("track_id,t,x,y,z\na,1{},1,2,3\n", "0".repeat(5000));
        let mut d = StreamDecoder::new(None, &AdsbOptions::default(), false);
        let mut out = Vec::new();
        d.push(text.as_bytes(), &mut out);
        d.finish(&mut out);
        let sample = &d.samples()[0];
        assert_eq!(sample.problem, Problem::NotFinite);
        assert!(sample.message.len() < 300, "{}", sample.message);
    }
}
