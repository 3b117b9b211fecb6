//! AVR raw hex lines, as dump1090 serves them on port 30002: `*<frame hex>;` (no time) or,
//! with receiver timestamps (dump1090 `--mlat`, readsb), `@<12 hex digits: 12 MHz
//! counter><frame hex>;`. Frames are 7 or 14 bytes (Mode A/C lines of 2 bytes are counted as
//! `not_position`). An untimed line is stamped on receipt on a live stream; in a file it is a
//! `bad_frame`, since its time is unknown.

use super::mode_s::DecodeToTracks;
use super::{decode_hex, AdsbOptions, FrameClock};
use crate::byte_lines::quote;
use crate::error::{InputError, Problem};
use crate::geodetic_rows::GeodeticTrack;
use crate::read_report::{BadRows, ReadReport};
use std::io::BufRead;
use std::path::Path;

/// A parsed line: receiver ticks (if stamped) and the frame bytes.
pub(crate) fn parse_line(text: &str, frame: &mut Vec<u8>) -> Result<Option<u64>, String> {
    let body = text
        .strip_suffix(';')
        .ok_or_else(|| format!("'{}' does not end with ';'", quote(text)))?;
    let (ticks, hex) = if let Some(rest) = body.strip_prefix('@') {
        let ticks = rest
            .get(..12)
            .and_then(|stamp| u64::from_str_radix(stamp, 16).ok())
            .ok_or_else(|| format!("'{}': '@' needs 12 hex digits of timestamp", quote(text)))?;
        (Some(ticks), &rest[12..])
    } else if let Some(rest) = body.strip_prefix('*') {
        (None, rest)
    } else {
        return Err(format!("'{}' starts with neither '*' nor '@'", quote(text)));
    };
    if !matches!(hex.len(), 4 | 14 | 28) {
        return Err(format!(
            "frame of {} hex digits (4, 14 or 28 expected)",
            hex.len()
        ));
    }
    decode_hex(hex, frame)?;
    Ok(ticks)
}

/// Read AVR lines into tracks.
pub(crate) fn read_avr(
    reader: impl BufRead,
    path: &Path,
    bad_rows: BadRows,
    options: &AdsbOptions,
    live: bool,
    received: Option<std::sync::Arc<crate::received::Received>>,
) -> Result<(Vec<GeodeticTrack>, ReadReport), InputError> {
    let mut decoder = DecodeToTracks::new(options.reference).counting(received);
    let mut clock =
        FrameClock::new(options.start_time, live).assume_interval(options.untimed_interval);
    let mut frame = Vec::with_capacity(14);
    let mut lines = crate::byte_lines::ByteLines::new(reader);
    while let Some((line_no, line)) = lines
        .next_line()
        .map_err(|e| InputError::new(path, None, None, Problem::Io, e.to_string()))?
    {
        let text = match line {
            Ok(text) => text.trim(),
            Err((problem, message)) => {
                decoder.decoder.report.rows += 1;
                let error = InputError::new(path, Some(line_no), None, problem, message);
                bad_rows.reject(&mut decoder.decoder.report, error)?;
                continue;
            }
        };
        if text.is_empty() {
            continue;
        }
        decoder.decoder.report.rows += 1;
        let bad = |message: String| {
            InputError::new(path, Some(line_no), None, Problem::BadFrame, message)
        };
        let ticks = match parse_line(text, &mut frame) {
            Ok(t) => t,
            Err(message) => {
                bad_rows.reject(&mut decoder.decoder.report, bad(message))?;
                continue;
            }
        };
        let Some(t) = clock.time(ticks) else {
            let message = format!(
                "'{}' has no timestamp: a file needs the '@' form (receiver timestamps), or \
                 --assume-rate FRAMES_PER_S (with --start-time) to space untimed lines evenly",
                quote(text)
            );
            bad_rows.reject(&mut decoder.decoder.report, bad(message))?;
            continue;
        };
        if frame.len() == 2 {
            decoder.decoder.report.count(Problem::NotPosition);
            continue;
        }
        decoder.frame(t, &frame);
    }
    Ok(decoder.finish())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A multi-byte character where the timestamp should be is a bad frame, not a panic.
    #[test]
    fn non_ascii_timestamp_is_a_bad_frame() {
        let mut frame = Vec::new();
        assert!(parse_line("@00000000000é8D40621D58C382D690C8AC2863A7;", &mut frame).is_err());
        assert!(parse_line("*8D40621D58C382D690C8AC2863Aé;", &mut frame).is_err());
    }

    /// `text` read as the file `r.avr`.
    fn read_file(
        text: &str,
        bad_rows: BadRows,
        options: &AdsbOptions,
    ) -> Result<(Vec<GeodeticTrack>, ReadReport), InputError> {
        read_avr(
            text.as_bytes(),
            Path::new("r.avr"),
            bad_rows,
            options,
            false,
            None,
        )
    }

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
        let err = read_file(text, BadRows::Fail, &options).unwrap_err();
        assert_eq!(err.line, Some(3), "{err}");
        assert!(err.to_string().contains("r.avr:3"), "{err}");
        let (tracks, report) = read_file(text, BadRows::Skip, &options).unwrap();
        assert_eq!((report.rows, report.used), (4, 1));
        assert_eq!(report.skipped.get(&Problem::BadFrame), Some(&2));
        let row = &tracks[0].rows[0];
        assert_eq!(row.t, 1_457_996_402.0);
        let (lat, lon, _) = row.position.unwrap();
        assert!((lat - 52.25720).abs() < 1e-5 && (lon - 3.91937).abs() < 1e-5);
    }

    /// With `--assume-rate`, untimed lines in a file are spaced evenly from the start time.
    #[test]
    fn untimed_lines_take_the_assumed_rate() {
        let text = "*8D40621D58C386435CC412692AD6;\n*8D40621D58C382D690C8AC2863A7;\n";
        let options = AdsbOptions {
            start_time: Some(1_457_996_400.0),
            untimed_interval: Some(0.5),
            ..Default::default()
        };
        let (tracks, report) = read_file(text, BadRows::Fail, &options).unwrap();
        assert_eq!((report.rows, report.used), (2, 1));
        assert_eq!(tracks[0].rows[0].t, 1_457_996_400.5);
    }
}
