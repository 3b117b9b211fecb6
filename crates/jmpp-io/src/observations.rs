//! The local-frame observations CSV: `track_id,t,x,y,z` (m, s), one row per observation
//! attempt. `x`, `y` and `z` are all empty where the observation is missing; `z` alone is
//! empty for a horizontal-only measurement (2D scenarios, AIS). Extra columns are ignored.
//! Tracks may be interleaved; within a track time must increase.

use crate::csv_records::{column, for_each_row, number, open_csv, time, track_id};
use crate::csv_text::csv_field;
use crate::error::{InputError, Problem};
use crate::read_report::{BadRows, ReadReport};
use jmpp_core::model::observation::{Measurement, Observation, Track};
use std::collections::HashMap;
use std::io::Write;
use std::path::Path;

/// Read an observations CSV. With [`BadRows::Skip`] bad rows are counted in the report and
/// left out; otherwise the first bad row is an error.
pub fn read_observations(
    path: &Path,
    bad_rows: BadRows,
) -> Result<(Vec<Track>, ReadReport), InputError> {
    let file = std::fs::File::open(path)
        .map_err(|e| InputError::new(path, None, None, Problem::Io, format!("cannot open: {e}")))?;
    read_observations_from(std::io::BufReader::new(file), path, bad_rows)
}

/// [`read_observations`] from any reader; `path` names the source in errors.
pub fn read_observations_from(
    reader: impl std::io::Read,
    path: &Path,
    bad_rows: BadRows,
) -> Result<(Vec<Track>, ReadReport), InputError> {
    let (mut csv, headers) = open_csv(reader, path)?;
    let cols = local_columns(&headers, path)?;
    let mut tracks: Vec<Track> = Vec::new();
    let mut index: HashMap<String, usize> = HashMap::new();
    let mut report = ReadReport::default();
    for_each_row(
        &mut csv,
        &headers,
        path,
        bad_rows,
        &mut report,
        |record, line| {
            let previous = index.get(record.get(cols[0]).unwrap_or("").trim());
            let previous = previous.and_then(|&i| tracks[i].rows.last());
            let (id, obs) = parse_row(record, &cols, path, line, previous)?;
            let i = *index.entry(id.to_string()).or_insert_with(|| {
                tracks.push(Track {
                    id: id.to_string(),
                    rows: Vec::new(),
                    attributes: Vec::new(),
                    frame_origin: None,
                });
                tracks.len() - 1
            });
            tracks[i].rows.push(obs);
            Ok(true)
        },
    )?;
    Ok((tracks, report))
}

/// The columns `track_id,t,x,y,z` of a local observations file.
pub(crate) fn local_columns(
    headers: &csv::StringRecord,
    path: &Path,
) -> Result<[usize; 5], InputError> {
    let col = |name: &str| column(headers, name, path, "track_id,t,x,y,z");
    Ok([col("track_id")?, col("t")?, col("x")?, col("y")?, col("z")?])
}

/// One row of a local observations file; `previous` is the row before it of the same track,
/// if any (a duplicate of it, or a time not after it, is an error).
pub(crate) fn parse_row<'r>(
    record: &'r csv::StringRecord,
    cols: &[usize; 5],
    path: &Path,
    line: u64,
    previous: Option<&Observation>,
) -> Result<(&'r str, Observation), InputError> {
    let id = track_id(record, cols[0], path, line)?;
    let t = time(record, cols[1], "t", path, line)?;
    let x = number(record, cols[2], "x", path, line)?;
    let y = number(record, cols[3], "y", path, line)?;
    let z = number(record, cols[4], "z", path, line)?;
    let measurement = match (x, y, z) {
        (Some(x), Some(y), Some(z)) => Some(Measurement::full(x, y, z)),
        (Some(x), Some(y), None) => Some(Measurement::horizontal(x, y)),
        (None, None, None) => None,
        _ => {
            let field = if x.is_none() { "x" } else { "y" };
            return Err(InputError::new(
                path,
                Some(line),
                Some(field),
                Problem::PartialPosition,
                "position partly given: x and y must both be present or all of x, y, z empty",
            ));
        }
    };
    let obs = Observation { t, measurement };
    {
        if let Some(last) = previous {
            if *last == obs {
                return Err(InputError::new(
                    path,
                    Some(line),
                    None,
                    Problem::DuplicateRow,
                    format!(
                        "duplicate of an earlier row of track '{}' at t = {t}",
                        crate::byte_lines::quote(id)
                    ),
                ));
            }
            if t <= last.t {
                return Err(InputError::new(
                    path,
                    Some(line),
                    Some("t"),
                    Problem::TimeNotIncreasing,
                    format!(
                        "time {t} does not increase within track '{}' (previous row: t = {})",
                        crate::byte_lines::quote(id),
                        last.t
                    ),
                ));
            }
        }
    }
    Ok((id, obs))
}

/// Write observations as `track_id,t,x,y,z` with empty fields for what is missing.
pub fn write_observations<'a, W: Write>(
    out: W,
    tracks: impl IntoIterator<Item = (&'a str, &'a [Observation])>,
) -> std::io::Result<()> {
    let mut w = std::io::BufWriter::new(out);
    writeln!(w, "track_id,t,x,y,z")?;
    for (id, rows) in tracks {
        let id = csv_field(id);
        for r in rows {
            match &r.measurement {
                None => writeln!(w, "{id},{},,,", r.t)?,
                Some(m) => match m.axes {
                    jmpp_core::model::observation::ObservedAxes::All => writeln!(
                        w,
                        "{id},{},{},{},{}",
                        r.t, m.position.x, m.position.y, m.position.z
                    )?,
                    jmpp_core::model::observation::ObservedAxes::Horizontal => {
                        writeln!(w, "{id},{},{},{},", r.t, m.position.x, m.position.y)?
                    }
                },
            }
        }
    }
    w.flush()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(text: &str, bad: BadRows) -> Result<(Vec<Track>, ReadReport), InputError> {
        read_observations_from(text.as_bytes(), Path::new("obs.csv"), bad)
    }

    #[test]
    fn reads_missing_and_horizontal_rows() {
        let (tracks, report) = read(
            "track_id,t,x,y,z\na,0,1,2,3\nb,0,5,6,\na,1,,,\n",
            BadRows::Fail,
        )
        .unwrap();
        assert_eq!(report.used, 3);
        assert_eq!(tracks.len(), 2);
        assert_eq!(tracks[0].rows[1].measurement, None);
        assert_eq!(
            tracks[1].rows[0].measurement,
            Some(Measurement::horizontal(5.0, 6.0))
        );
    }

    #[test]
    fn errors_name_file_line_and_field() {
        let cases = [
            ("track_id,t,x,y\na,0,1,2\n", "obs.csv:1: field 'z': missing column 'z'"),
            ("track_id,t,x,y,z\na,0,1,two,3\n", "obs.csv:2: field 'y': 'two' is not a number"),
            ("track_id,t,x,y,z\na,0,1,2,NaN\n", "obs.csv:2: field 'z': 'NaN' is not finite"),
            ("track_id,t,x,y,z\na,0,1,2,inf\n", "obs.csv:2: field 'z': 'inf' is not finite"),
            (
                "track_id,t,x,y,z\na,1,1,2,3\na,0,1,2,3\n",
                "obs.csv:3: field 't': time 0 does not increase within track 'a' (previous row: t = 1)",
            ),
            (
                "track_id,t,x,y,z\na,1,1,2,3\na,1,1,2,3\n",
                "obs.csv:3: duplicate of an earlier row of track 'a' at t = 1",
            ),
            ("track_id,t,x,y,z\na,1,1,2,3,4\n", "obs.csv:2: 6 fields where the header has 5"),
            ("track_id,t,x,y,z\na,1,,2,3\n", "obs.csv:2: field 'x': position partly given"),
        ];
        for (text, expected) in cases {
            let e = read(text, BadRows::Fail).unwrap_err().to_string();
            assert!(
                e.starts_with(expected),
                "{e:?} should start with {expected:?}"
            );
        }
    }

    #[test]
    fn skip_bad_counts_each_kind() {
        let text = "track_id,t,x,y,z\na,0,1,2,3\na,0,1,2,3\na,1,x,2,3\na,2,1,2,nan\nb,5,1,1,1\nb,4,1,1,1\na,3,1,1,1\n";
        let (tracks, report) = read(text, BadRows::Skip).unwrap();
        assert_eq!(report.rows, 7);
        assert_eq!(report.used, 3);
        assert_eq!(report.skipped[&Problem::DuplicateRow], 1);
        assert_eq!(report.skipped[&Problem::NotNumeric], 1);
        assert_eq!(report.skipped[&Problem::NotFinite], 1);
        assert_eq!(report.skipped[&Problem::TimeNotIncreasing], 1);
        assert_eq!(report.used + report.skipped_total(), report.rows);
        assert_eq!(tracks[0].rows.len(), 2);
    }

    /// An endless line is one bad row: counted under `--skip-bad` (with the rows around it
    /// read), an error naming its line otherwise, and the message quotes none of it. A digit
    /// string that parses to infinity is quoted short.
    #[test]
    fn endless_lines_are_one_bad_row() {
        let long = "9".repeat(3 * crate::byte_lines::MAX_LINE);
        let text = format!("track_id,t,x,y,z\na,0,1,2,3\na,1,1,2,{long}\na,2,1,2,3\n");
        let (tracks, report) = read(&text, BadRows::Skip).unwrap();
        assert_eq!(report.rows, 3);
        assert_eq!(report.used, 2);
        assert_eq!(report.skipped[&Problem::LineTooLong], 1);
        assert_eq!(tracks[0].rows.len(), 2);
        let e = read(&text, BadRows::Fail).unwrap_err().to_string();
        assert!(
            e.starts_with("obs.csv:3: a line longer than 65536 bytes"),
            "{e}"
        );
        assert!(e.len() < 200, "{e}");
        let header = format!("track_id,t,x,y,z{long}\na,0,1,2,3\n");
        let e = read(&header, BadRows::Skip).unwrap_err().to_string();
        assert!(e.starts_with("obs.csv:1: the header line is longer"), "{e}");
        let inf = format!("track_id,t,x,y,z\na,0,1,2,1{}\n", "0".repeat(400));
        let e = read(&inf, BadRows::Fail).unwrap_err().to_string();
        assert!(e.contains("is not finite") && e.len() < 200, "{e}");
    }

    /// A long track id is quoted short in the errors that name it.
    #[test]
    fn long_track_ids_are_quoted_short() {
        let id = "k".repeat(5000);
        for rows in [
            format!("{id},1,1,2,3\n{id},0,1,2,3\n"),
            format!("{id},1,1,2,3\n{id},1,1,2,3\n"),
        ] {
            let e = read(&format!("track_id,t,x,y,z\n{rows}"), BadRows::Fail)
                .unwrap_err()
                .to_string();
            assert!(e.len() < 300, "{} bytes: {e}", e.len());
        }
    }

    #[test]
    fn write_then_read_round_trips() {
        let rows = vec![
            Observation {
                t: 0.0,
                measurement: Some(Measurement::full(1.5, -2.25, 3.0)),
            },
            Observation {
                t: 1.0,
                measurement: None,
            },
            Observation {
                t: 2.0,
                measurement: Some(Measurement::horizontal(0.1, 0.2)),
            },
        ];
        let mut buf = Vec::new();
        write_observations(&mut buf, [("7", rows.as_slice())]).unwrap();
        let (tracks, _) =
            read_observations_from(buf.as_slice(), Path::new("mem"), BadRows::Fail).unwrap();
        assert_eq!(tracks[0].rows, rows);
        // Ids that need quoting read back as written.
        for id in ["a,b", "say \"x\"", "=1+1"] {
            let mut buf = Vec::new();
            write_observations(&mut buf, [(id, rows.as_slice())]).unwrap();
            let (tracks, _) =
                read_observations_from(buf.as_slice(), Path::new("mem"), BadRows::Fail).unwrap();
            assert_eq!(tracks[0].id, id);
        }
    }
}
