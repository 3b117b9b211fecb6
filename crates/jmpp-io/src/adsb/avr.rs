//! AVR raw hex lines, as dump1090 serves them on port 30002: `*<frame hex>;` (no time) or,
//! with receiver timestamps (dump1090 `--mlat`, readsb), `@<12 hex digits: 12 MHz
//! counter><frame hex>;`. Frames are 7 or 14 bytes (Mode A/C lines of 2 bytes are counted as
//! `not_position`). An untimed line is stamped on receipt on a live stream; in a file it is a
//! `bad_frame`, since its time is unknown.

use super::mode_s::{CounterClock, ModeSDecoder};
use super::{skip, wall_clock, AdsbOptions};
use crate::error::{InputError, Problem};
use crate::observations::{BadRows, ReadReport};
use crate::tracks::GeodeticTrack;
use std::io::BufRead;
use std::path::Path;

/// A parsed line: receiver ticks (if stamped) and the frame bytes.
fn parse_line(text: &str, frame: &mut Vec<u8>) -> Result<Option<u64>, String> {
    let body = text
        .strip_suffix(';')
        .ok_or_else(|| format!("'{text}' does not end with ';'"))?;
    let (ticks, hex) = if let Some(rest) = body.strip_prefix('@') {
        if rest.len() < 12 {
            return Err(format!("'{text}': '@' needs 12 hex digits of timestamp"));
        }
        let ticks = u64::from_str_radix(&rest[..12], 16)
            .map_err(|_| format!("'{}' is not a hex timestamp", &rest[..12]))?;
        (Some(ticks), &rest[12..])
    } else if let Some(rest) = body.strip_prefix('*') {
        (None, rest)
    } else {
        return Err(format!("'{text}' starts with neither '*' nor '@'"));
    };
    if !matches!(hex.len(), 4 | 14 | 28) {
        return Err(format!(
            "frame of {} hex digits (4, 14 or 28 expected)",
            hex.len()
        ));
    }
    frame.clear();
    for i in (0..hex.len()).step_by(2) {
        let b = hex
            .get(i..i + 2)
            .and_then(|h| u8::from_str_radix(h, 16).ok())
            .ok_or_else(|| format!("'{hex}' is not hex"))?;
        frame.push(b);
    }
    Ok(ticks)
}

/// Read AVR lines into tracks.
pub(crate) fn read_avr(
    reader: impl BufRead,
    path: &Path,
    bad_rows: BadRows,
    options: &AdsbOptions,
    live: bool,
) -> Result<(Vec<GeodeticTrack>, ReadReport), InputError> {
    let mut decoder = ModeSDecoder::new(options.reference);
    let mut clock: Option<CounterClock> = None;
    let mut frame = Vec::with_capacity(14);
    for (i, line) in reader.lines().enumerate() {
        let line_no = i as u64 + 1;
        let text = line
            .map_err(|e| InputError::new(path, Some(line_no), None, Problem::Io, e.to_string()))?;
        let text = text.trim();
        if text.is_empty() {
            continue;
        }
        decoder.report.rows += 1;
        let ticks = match parse_line(text, &mut frame) {
            Ok(t) => t,
            Err(message) => {
                skip(
                    &mut decoder.report,
                    Problem::BadFrame,
                    bad_rows,
                    path,
                    Some(line_no),
                    || message,
                )?;
                continue;
            }
        };
        let t = match ticks {
            Some(ticks) => clock
                .get_or_insert_with(|| {
                    CounterClock::new(options.start_time.unwrap_or(if live {
                        wall_clock()
                    } else {
                        0.0
                    }))
                })
                .time(ticks),
            None if live => wall_clock(),
            None => {
                skip(
                    &mut decoder.report,
                    Problem::BadFrame,
                    bad_rows,
                    path,
                    Some(line_no),
                    || {
                        format!(
                            "'{text}' has no timestamp: a file needs the '@' form \
                         (receiver timestamps); untimed lines are only read from a live stream"
                        )
                    },
                )?;
                continue;
            }
        };
        if frame.len() == 2 {
            *decoder
                .report
                .skipped
                .entry(Problem::NotPosition)
                .or_default() += 1;
            continue;
        }
        decoder.frame(t, &frame);
    }
    Ok(decoder.finish())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn timestamped_lines_decode_and_untimed_lines_in_files_are_bad() {
        // 24,000,000 ticks = 0x16E3600 = 2 s.
        let text = "@0100000000008D40621D58C386435CC412692AD6;\n\
                    @0100016E36008D40621D58C382D690C8AC2863A7;\n\
                    *8D40621D58C382D690C8AC2863A7;\n\
                    @0100016E3600 junk;\n";
        let options = AdsbOptions {
            start_time: Some(1_457_996_400.0),
            ..Default::default()
        };
        let err = read_avr(
            text.as_bytes(),
            Path::new("r.avr"),
            BadRows::Fail,
            &options,
            false,
        )
        .unwrap_err();
        assert_eq!(err.line, Some(3), "{err}");
        assert!(err.to_string().contains("r.avr:3"), "{err}");
        let fixed = text;
        let (tracks, report) = read_avr(
            fixed.as_bytes(),
            Path::new("r.avr"),
            BadRows::Skip,
            &options,
            false,
        )
        .unwrap();
        assert_eq!((report.rows, report.used), (4, 1));
        assert_eq!(report.skipped.get(&Problem::BadFrame), Some(&2));
        let row = &tracks[0].rows[0];
        assert_eq!(row.t, 1_457_996_402.0);
        let (lat, lon, _) = row.position.unwrap();
        assert!((lat - 52.25720).abs() < 1e-5 && (lon - 3.91937).abs() < 1e-5);
    }
}
