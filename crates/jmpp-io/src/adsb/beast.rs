//! Beast binary framing, as dump1090, readsb and the Mode-S Beast serve it on port 30005:
//! `0x1a`, a type byte (`'1'` Mode A/C, 2 bytes; `'2'` Mode S short, 7 bytes; `'3'` Mode S
//! long, 14 bytes; `'4'` status, 14 bytes), a 6-byte big-endian 12 MHz counter, a signal-level
//! byte and the frame; a `0x1a` inside is sent twice. Mode A/C and status frames are counted as
//! `not_position`; a frame cut short by a lone `0x1a`, or an unknown type, is a `bad_frame`
//! and reading resynchronises at that escape.

use super::mode_s::DecodeToTracks;
use super::{AdsbOptions, FrameClock};
use crate::error::{InputError, Problem};
use crate::geodetic_rows::GeodeticTrack;
use crate::read_report::{BadRows, ReadReport};
use std::io::{BufRead, ErrorKind};
use std::path::Path;

use super::{payload_len, BEAST_ESCAPE as ESCAPE};

/// Byte source that un-escapes and keeps the frame offset for errors.
struct Bytes<R> {
    inner: R,
    offset: u64,
}

impl<R: BufRead> Bytes<R> {
    fn next(&mut self) -> Result<Option<u8>, std::io::Error> {
        loop {
            let buf = match self.inner.fill_buf() {
                Ok(b) => b,
                Err(e) if e.kind() == ErrorKind::Interrupted => continue,
                Err(e) => return Err(e),
            };
            let Some(&b) = buf.first() else {
                return Ok(None);
            };
            self.inner.consume(1);
            self.offset += 1;
            return Ok(Some(b));
        }
    }
}

/// Write `frame` (7 or 14 bytes) as one Beast record stamped `ticks`, escaping `0x1a`: for
/// tests and for tools that make Beast files.
pub fn encode_frame(ticks: u64, signal: u8, frame: &[u8]) -> Vec<u8> {
    let kind = if frame.len() == 7 { b'2' } else { b'3' };
    let mut out = vec![ESCAPE, kind];
    let stamp = ticks.to_be_bytes();
    for &b in stamp[2..].iter().chain([signal].iter()).chain(frame) {
        out.push(b);
        if b == ESCAPE {
            out.push(ESCAPE);
        }
    }
    out
}

/// Read Beast records into tracks.
pub(crate) fn read_beast(
    reader: impl BufRead,
    path: &Path,
    bad_rows: BadRows,
    options: &AdsbOptions,
    live: bool,
    received: Option<std::sync::Arc<crate::received::Received>>,
) -> Result<(Vec<GeodeticTrack>, ReadReport), InputError> {
    let io = |e: std::io::Error| InputError::new(path, None, None, Problem::Io, e.to_string());
    let bad = |offset: u64, what: &str| {
        InputError::new(
            path,
            None,
            None,
            Problem::BadFrame,
            format!("byte {offset}: {what}"),
        )
    };
    let mut bytes = Bytes {
        inner: reader,
        offset: 0,
    };
    let mut decoder = DecodeToTracks::new(options.reference).counting(received);
    let mut clock = FrameClock::new(options.start_time, live);
    let mut payload = Vec::with_capacity(21);
    // The byte after a frame that ended early at a lone escape: the next frame's type.
    let mut pending_type: Option<u8> = None;
    loop {
        let kind = match pending_type.take() {
            Some(k) => k,
            None => {
                let Some(b) = bytes.next().map_err(io)? else {
                    break;
                };
                if b != ESCAPE {
                    // Bytes outside a frame: one bad frame, up to the next escape.
                    decoder.decoder.report.rows += 1;
                    let error = bad(bytes.offset, &format!("0x{b:02x} outside a Beast frame"));
                    bad_rows.reject(&mut decoder.decoder.report, error)?;
                    loop {
                        match bytes.next().map_err(io)? {
                            Some(ESCAPE) => break,
                            Some(_) => {}
                            None => return Ok(decoder.finish()),
                        }
                    }
                }
                match bytes.next().map_err(io)? {
                    Some(k) => k,
                    None => {
                        // A lone escape at the very end: a frame that never started.
                        decoder.decoder.report.rows += 1;
                        let error = bad(bytes.offset, "a lone escape byte at the end");
                        bad_rows.reject(&mut decoder.decoder.report, error)?;
                        break;
                    }
                }
            }
        };
        decoder.decoder.report.rows += 1;
        let Some(len) = payload_len(kind) else {
            let error = bad(
                bytes.offset,
                &format!("unknown Beast frame type 0x{kind:02x}"),
            );
            bad_rows.reject(&mut decoder.decoder.report, error)?;
            continue;
        };
        payload.clear();
        while payload.len() < len {
            match bytes.next().map_err(io)? {
                Some(ESCAPE) => match bytes.next().map_err(io)? {
                    Some(ESCAPE) => payload.push(ESCAPE),
                    other => {
                        pending_type = other;
                        break;
                    }
                },
                Some(b) => payload.push(b),
                None => break,
            }
        }
        if payload.len() < len {
            bad_rows.reject(
                &mut decoder.decoder.report,
                bad(bytes.offset, "Beast frame cut short"),
            )?;
            continue;
        }
        if kind == b'1' || kind == b'4' {
            decoder.decoder.report.count(Problem::NotPosition);
            continue;
        }
        let ticks = payload[..6]
            .iter()
            .fold(0u64, |acc, &b| (acc << 8) | u64::from(b));
        // A live feed without timestamps (all zero) is stamped on receipt.
        let stamp = (ticks != 0 || !live).then_some(ticks);
        let t = clock.time(stamp).expect("stamped, or live");
        decoder.frame(t, &payload[7..]);
    }
    Ok(decoder.finish())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hex(s: &str) -> Vec<u8> {
        crate::adsb::frame_from_hex(s).unwrap()
    }

    /// The book's pair as Beast records 2 s apart (24 M ticks; one stamp contains 0x1a, so
    /// escaping is exercised), with a Mode A/C record and junk between them.
    /// Every byte is in a counted row: a lone escape at the end is one bad frame, and bytes
    /// outside a frame that run to the end are one.
    #[test]
    fn a_lone_escape_at_the_end_is_counted() {
        let frame = encode_frame(
            1,
            0x30,
            &crate::adsb::frame_from_hex("8D40621D58C382D690C8AC2863A7").unwrap(),
        );
        let read = |data: &[u8]| {
            read_beast(
                data,
                Path::new("t.beast"),
                BadRows::Skip,
                &AdsbOptions::default(),
                false,
                None,
            )
            .unwrap()
            .1
        };
        let whole = read(&frame);
        let escaped = read(&[frame.as_slice(), &[ESCAPE]].concat());
        assert_eq!(escaped.rows, whole.rows + 1);
        assert_eq!(escaped.skipped.get(&Problem::BadFrame), Some(&1));
        let trailing = read(&[frame.as_slice(), b"xyz"].concat());
        assert_eq!(trailing.rows, whole.rows + 1);
        assert_eq!(trailing.skipped.get(&Problem::BadFrame), Some(&1));
        let e = read_beast(
            &[frame.as_slice(), &[ESCAPE]].concat()[..],
            Path::new("t.beast"),
            BadRows::Fail,
            &AdsbOptions::default(),
            false,
            None,
        )
        .unwrap_err();
        assert!(e.to_string().contains("lone escape"), "{e}");
    }

    #[test]
    fn beast_records_decode_with_counter_time() {
        let t0: u64 = 0x1a_0000_0000;
        let mut data = encode_frame(t0, 0x1a, &hex("8D40621D58C386435CC412692AD6"));
        data.extend([ESCAPE, b'1', 0, 0, 0, 0, 0, 1, 9, 0x12, 0x34]);
        data.extend([0x55, 0x66]);
        data.extend(encode_frame(
            t0 + 24_000_000,
            0x40,
            &hex("8D40621D58C382D690C8AC2863A7"),
        ));
        let options = AdsbOptions {
            start_time: Some(1_457_996_400.0),
            ..Default::default()
        };
        let err = read_beast(
            &data[..],
            Path::new("x.bin"),
            BadRows::Fail,
            &options,
            false,
            None,
        );
        assert!(err.is_err(), "junk between frames is a bad frame");
        let (tracks, report) = read_beast(
            &data[..],
            Path::new("x.bin"),
            BadRows::Skip,
            &options,
            false,
            None,
        )
        .unwrap();
        assert_eq!(report.rows, 4);
        assert_eq!(report.used, 1);
        assert_eq!(report.used + report.skipped_total(), report.rows);
        assert_eq!(report.skipped.get(&Problem::BadFrame), Some(&1));
        let row = &tracks[0].rows[0];
        assert_eq!(row.t, 1_457_996_402.0);
        let (lat, lon, _) = row.position.unwrap();
        assert!((lat - 52.25720).abs() < 1e-5 && (lon - 3.91937).abs() < 1e-5);
    }
}
