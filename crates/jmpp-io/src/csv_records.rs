//! The record loop and typed fields shared by the CSV readers: every row read is counted, used
//! or skipped under a [`Problem`], and every error names file, line and field.

use crate::byte_lines::{BoundedReader, MAX_LINE};
use crate::error::{InputError, Problem};
use crate::read_report::{BadRows, ReadReport};
use std::io::BufReader;
use std::path::Path;

/// The CSV reader of [`open_csv`]: lines longer than [`MAX_LINE`] never reach the parser.
pub(crate) type CsvReader<R> = csv::Reader<BoundedReader<BufReader<R>>>;

/// A CSV reader (header row, flexible field counts: checked per row) and its header. Lines
/// are bounded ([`BoundedReader`]): an endless line costs [`MAX_LINE`] bytes of memory and is
/// one bad row ([`for_each_row`]); an endless header line is an error.
pub(crate) fn open_csv<R: std::io::Read>(
    reader: R,
    path: &Path,
) -> Result<(CsvReader<R>, csv::StringRecord), InputError> {
    let mut csv = csv::ReaderBuilder::new()
        .has_headers(true)
        .flexible(true)
        .from_reader(BoundedReader::new(BufReader::new(reader)));
    let headers = csv
        .headers()
        .map_err(|e| InputError::new(path, Some(1), None, Problem::Io, e.to_string()))?
        .clone();
    let after_header = csv.position().line() + 1;
    if let Some(line) = csv.get_mut().take_overlong_before(after_header) {
        return Err(InputError::new(
            path,
            Some(line),
            None,
            Problem::LineTooLong,
            format!("the header line is longer than {MAX_LINE} bytes"),
        ));
    }
    Ok((csv, headers))
}

/// An overlong line, as the bad row it is.
fn overlong_line(path: &Path, line: u64) -> InputError {
    InputError::new(
        path,
        Some(line),
        None,
        Problem::LineTooLong,
        format!("a line longer than {MAX_LINE} bytes"),
    )
}

/// What jmpp reads, for errors on a file it cannot.
pub const READABLE: &str = "jmpp reads observation CSV (track_id,t,x,y,z in a local \
     East-North-Up frame); geodetic CSV (WGS-84) as track_id,t,lat,lon[,alt_m], OpenSky state \
     vectors (time,icao24,lat,lon,…), the traffic library's columns (timestamp,icao24,latitude,\
     longitude,altitude) or MarineCadastre AIS (MMSI,BaseDateTime,LAT,LON,…), and Parquet \
     files of the same columns; readsb trace JSON (trace_full) and jet1090 JSON lines; ADS-B as SBS-1, AVR or Beast; and MAVLink .tlog \
     logs; each gzipped or not, told apart by content";

/// The index of column `name`; `expected` describes the format in the error.
pub(crate) fn column(
    headers: &csv::StringRecord,
    name: &str,
    path: &Path,
    expected: &str,
) -> Result<usize, InputError> {
    headers
        .iter()
        .position(|h| h.trim() == name)
        .ok_or_else(|| {
            InputError::new(
                path,
                Some(1),
                Some(name),
                Problem::MissingColumn,
                format!(
                    "missing column '{name}' (header is '{}'; expected {expected}). {READABLE}",
                    crate::byte_lines::quote(&headers.iter().collect::<Vec<_>>().join(","))
                ),
            )
        })
}

/// Call `row(record, line)` for every data row, until it returns `Ok(false)`. A row with the
/// wrong number of fields, or one `row` rejects, stops the read ([`BadRows::Fail`]) or is
/// counted in `report` ([`BadRows::Skip`]); read errors always stop it.
pub(crate) fn for_each_row<R: std::io::Read>(
    csv: &mut CsvReader<R>,
    headers: &csv::StringRecord,
    path: &Path,
    bad_rows: BadRows,
    report: &mut ReadReport,
    mut row: impl FnMut(&csv::StringRecord, u64) -> Result<bool, InputError>,
) -> Result<(), InputError> {
    // Read as bytes, then checked as UTF-8 row by row: an invalid byte is one bad row
    // (`not_utf8`), not the end of the read. The buffers pass back and forth, so a row
    // allocates nothing once they have grown.
    let mut bytes = csv::ByteRecord::new();
    loop {
        let line = csv.position().line();
        let more = csv.read_byte_record(&mut bytes);
        // Overlong lines reach the parser as empty lines, which it skips: each is counted
        // here, in line order, before the record that follows it.
        let before = match more {
            Ok(true) => bytes.position().map_or(line, |p| p.line()),
            _ => u64::MAX,
        };
        while let Some(long) = csv.get_mut().take_overlong_before(before) {
            report.rows += 1;
            bad_rows.reject(report, overlong_line(path, long))?;
        }
        match more {
            Ok(false) => return Ok(()),
            Ok(true) => {}
            Err(e) => {
                return Err(InputError::new(
                    path,
                    Some(line),
                    None,
                    Problem::Io,
                    e.to_string(),
                ))
            }
        }
        let line = bytes.position().map_or(line, |p| p.line());
        report.rows += 1;
        let record = match csv::StringRecord::from_byte_record(std::mem::take(&mut bytes)) {
            Ok(r) => r,
            Err(e) => {
                let field = e.utf8_error().field();
                let name = headers.get(field).map(str::trim);
                let error = InputError::new(
                    path,
                    Some(line),
                    name,
                    Problem::NotUtf8,
                    format!(
                        "byte {} of the field is not UTF-8",
                        e.utf8_error().valid_up_to() + 1
                    ),
                );
                bytes = e.into_byte_record();
                bad_rows.reject(report, error)?;
                continue;
            }
        };
        let result = if record.len() != headers.len() {
            Err(InputError::new(
                path,
                Some(line),
                None,
                Problem::FieldCount,
                format!(
                    "{} fields where the header has {}",
                    record.len(),
                    headers.len()
                ),
            ))
        } else {
            row(&record, line)
        };
        bytes = record.into_byte_record();
        match result {
            Ok(true) => report.used += 1,
            Ok(false) => {
                // The row was not read: it is not counted.
                report.rows -= 1;
                return Ok(());
            }
            Err(e) => bad_rows.reject(report, e)?,
        }
    }
}

/// The non-empty track id in column `index`.
pub(crate) fn track_id<'r>(
    record: &'r csv::StringRecord,
    index: usize,
    path: &Path,
    line: u64,
) -> Result<&'r str, InputError> {
    let id = record.get(index).unwrap_or("").trim();
    if id.is_empty() {
        return Err(InputError::new(
            path,
            Some(line),
            Some("track_id"),
            Problem::NotNumeric,
            "empty track id",
        ));
    }
    Ok(id)
}

/// The largest magnitude a number field may have: 10¹² (m, or s: Unix times are about
/// 1.7 × 10⁹). Beyond it, squares in the filter would lose all precision or overflow (±1e308
/// gave infinite states).
pub(crate) const MAX_MAGNITUDE: f64 = 1e12;

/// A finite number of magnitude at most [`MAX_MAGNITUDE`] in column `index`, `None` when the
/// field is empty.
pub(crate) fn number(
    record: &csv::StringRecord,
    index: usize,
    name: &str,
    path: &Path,
    line: u64,
) -> Result<Option<f64>, InputError> {
    let raw = record.get(index).unwrap_or("").trim();
    if raw.is_empty() {
        return Ok(None);
    }
    let v: f64 = raw.parse().map_err(|_| {
        InputError::new(
            path,
            Some(line),
            Some(name),
            Problem::NotNumeric,
            format!("'{}' is not a number", crate::byte_lines::quote(raw)),
        )
    })?;
    if !v.is_finite() {
        return Err(InputError::new(
            path,
            Some(line),
            Some(name),
            Problem::NotFinite,
            format!("'{}' is not finite", crate::byte_lines::quote(raw)),
        ));
    }
    if v.abs() > MAX_MAGNITUDE {
        return Err(InputError::new(
            path,
            Some(line),
            Some(name),
            Problem::OutOfRange,
            format!("{v:e} is beyond ±1e12"),
        ));
    }
    Ok(Some(v))
}

/// The time in column `index`, named `name`, which must be given.
pub(crate) fn time(
    record: &csv::StringRecord,
    index: usize,
    name: &str,
    path: &Path,
    line: u64,
) -> Result<f64, InputError> {
    number(record, index, name, path, line)?.ok_or_else(|| {
        InputError::new(
            path,
            Some(line),
            Some(name),
            Problem::NotNumeric,
            "empty time",
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A header line of 5,000 bytes without the needed columns is quoted short in the error
    /// (it was echoed whole), and hex of 5,000 characters likewise.
    #[test]
    fn long_headers_and_hex_are_quoted_short() {
        let text = format!("{}\n1,2\n", "h".repeat(5000));
        let (_, headers) = open_csv(text.as_bytes(), Path::new("x.csv")).unwrap();
        let e = column(&headers, "t", Path::new("x.csv"), "track_id,t").unwrap_err();
        // The quoted header is short; the list of formats jmpp reads follows it.
        assert!(e.to_string().len() < 300 + READABLE.len(), "{e}");
        let mut out = Vec::new();
        for hex in ["z".repeat(5000), "a".repeat(5001)] {
            let e = crate::adsb::decode_hex(&hex, &mut out).unwrap_err();
            assert!(e.len() < 300, "{e}");
        }
    }
}
