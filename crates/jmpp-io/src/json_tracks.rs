//! ADS-B tracks in JSON, as two decoders people run write them:
//!
//! * **readsb / tar1090 traces** (`trace_full_<hex>.json`, usually gzipped): one object per
//!   aircraft, `{"icao": "3c4b26", "timestamp": 1663275624.1, "trace": [[dt, lat, lon, alt,
//!   gs, track, flags, rate, details, type, alt_geom, …], …]}`, each point `dt` seconds after
//!   `timestamp` (readsb's README-json). The height is `alt_geom` (feet, GNSS) for a trace that
//!   has any, else the barometric `alt` (feet); `"ground"` makes a horizontal-only row. A point
//!   whose flags say its position is stale (bit 0) repeats the last position: it is counted as
//!   `not_position` and skipped.
//! * **jet1090 JSON lines** (`jet1090 --output FILE.jsonl`): one decoded message per line,
//!   `{"timestamp": …, "icao24": "…", …}`; those with `latitude` and `longitude` are positions
//!   (height `altitude`, feet, when given), every other message counts as `not_position`.
//!
//! A file is one or the other by content: one JSON value with a `trace` array, or lines of
//! objects. Malformed JSON is a bad row (`not_json`), named by line.

use crate::error::{InputError, Problem};
use crate::geodetic_rows::{GeodeticRow, GeodeticTrack};
use crate::read_report::{BadRows, ReadReport};
use serde_json::Value;
use std::collections::HashMap;
use std::path::Path;

/// Feet to metres.
const FOOT: f64 = 0.3048;

/// Whether a file's first bytes look like JSON (an object first, after white space).
pub(crate) fn looks_like_json(head: &[u8]) -> bool {
    head.iter()
        .find(|b| !b.is_ascii_whitespace())
        .is_some_and(|&b| b == b'{')
}

/// Read a JSON file of either kind.
pub(crate) fn read_json_tracks(
    text: &str,
    path: &Path,
    bad_rows: BadRows,
) -> Result<(Vec<GeodeticTrack>, ReadReport), InputError> {
    if let Ok(value) = serde_json::from_str::<Value>(text) {
        if value.get("trace").is_some() {
            return read_trace(&value, path);
        }
    }
    read_json_lines(text, path, bad_rows)
}

fn coordinate(v: Option<&Value>, bound: f64) -> Option<f64> {
    v.and_then(Value::as_f64)
        .filter(|x| x.is_finite() && x.abs() <= bound)
}

/// A readsb trace (one aircraft).
fn read_trace(value: &Value, path: &Path) -> Result<(Vec<GeodeticTrack>, ReadReport), InputError> {
    let bad = |field: &str, message: &str| {
        InputError::new(
            path,
            None,
            Some(field),
            Problem::NotNumeric,
            message.to_string(),
        )
    };
    let icao = value
        .get("icao")
        .and_then(Value::as_str)
        .ok_or_else(|| bad("icao", "a readsb trace needs its aircraft's \"icao\""))?;
    let start = value
        .get("timestamp")
        .and_then(Value::as_f64)
        .filter(|t| t.is_finite())
        .ok_or_else(|| bad("timestamp", "a readsb trace needs a numeric \"timestamp\""))?;
    let points = value
        .get("trace")
        .and_then(Value::as_array)
        .ok_or_else(|| bad("trace", "\"trace\" must be an array of points"))?;
    let mut report = ReadReport::default();
    let geometric = points
        .iter()
        .any(|p| p.get(10).and_then(Value::as_f64).is_some());
    let mut rows: Vec<GeodeticRow> = Vec::with_capacity(points.len());
    for p in points {
        report.rows += 1;
        let (Some(dt), Some(lat), Some(lon)) = (
            p.get(0).and_then(Value::as_f64).filter(|x| x.is_finite()),
            coordinate(p.get(1), 90.0),
            coordinate(p.get(2), 180.0),
        ) else {
            report.count(Problem::NotNumeric);
            continue;
        };
        let flags = p.get(6).and_then(Value::as_u64).unwrap_or(0);
        if flags & 1 == 1 {
            report.count(Problem::NotPosition);
            continue;
        }
        let t = start + dt;
        if rows.last().is_some_and(|r| t < r.t) {
            report.count(Problem::TimeNotIncreasing);
            continue;
        }
        let on_ground = p.get(3).and_then(Value::as_str) == Some("ground");
        let alt = if on_ground {
            None
        } else if geometric {
            p.get(10).and_then(Value::as_f64)
        } else {
            p.get(3).and_then(Value::as_f64)
        }
        .filter(|h| h.is_finite() && h.abs() < 1e6)
        .map(|ft| ft * FOOT);
        rows.push(GeodeticRow {
            t,
            position: Some((lat, lon, alt)),
        });
        report.used += 1;
    }
    let track = GeodeticTrack {
        id: icao.to_string(),
        rows,
        attributes: vec![
            ("icao24".into(), icao.to_string()),
            (
                "altitude".into(),
                if geometric { "gnss" } else { "barometric" }.into(),
            ),
            ("source".into(), "readsb".into()),
        ],
    };
    Ok((vec![track], report))
}

/// jet1090's JSON lines (every aircraft of a recording).
fn read_json_lines(
    text: &str,
    path: &Path,
    bad_rows: BadRows,
) -> Result<(Vec<GeodeticTrack>, ReadReport), InputError> {
    let mut report = ReadReport::default();
    let mut tracks: Vec<GeodeticTrack> = Vec::new();
    let mut index: HashMap<String, usize> = HashMap::new();
    for (n, line) in text.lines().enumerate() {
        let line_no = n as u64 + 1;
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        report.rows += 1;
        let message: Value = match serde_json::from_str(line) {
            Ok(v @ Value::Object(_)) => v,
            Ok(_) | Err(_) => {
                let error = InputError::new(
                    path,
                    Some(line_no),
                    None,
                    Problem::NotJson,
                    format!(
                        "'{}' is not a JSON object (jet1090 writes one message per line)",
                        crate::byte_lines::quote(line)
                    ),
                );
                bad_rows.reject(&mut report, error)?;
                continue;
            }
        };
        let (Some(lat), Some(lon)) = (
            coordinate(message.get("latitude"), 90.0),
            coordinate(message.get("longitude"), 180.0),
        ) else {
            report.count(Problem::NotPosition);
            continue;
        };
        let field = |name: &'static str, problem: Problem, message: String| {
            InputError::new(path, Some(line_no), Some(name), problem, message)
        };
        let Some(t) = message
            .get("timestamp")
            .and_then(Value::as_f64)
            .filter(|t| t.is_finite())
        else {
            let e = field(
                "timestamp",
                Problem::NotNumeric,
                "no numeric timestamp".into(),
            );
            bad_rows.reject(&mut report, e)?;
            continue;
        };
        let Some(icao) = message.get("icao24").and_then(Value::as_str) else {
            let e = field("icao24", Problem::NotNumeric, "no icao24".into());
            bad_rows.reject(&mut report, e)?;
            continue;
        };
        let i = *index.entry(icao.to_string()).or_insert_with(|| {
            tracks.push(GeodeticTrack {
                id: icao.to_string(),
                rows: Vec::new(),
                attributes: vec![
                    ("icao24".into(), icao.to_string()),
                    ("source".into(), "jet1090".into()),
                ],
            });
            tracks.len() - 1
        });
        if let Some(last) = tracks[i].rows.last() {
            if t < last.t {
                let e = field(
                    "timestamp",
                    Problem::TimeNotIncreasing,
                    format!(
                        "time {t} goes back within aircraft {icao} (previous: {})",
                        last.t
                    ),
                );
                bad_rows.reject(&mut report, e)?;
                continue;
            }
        }
        let alt = message
            .get("altitude")
            .and_then(Value::as_f64)
            .filter(|h| h.is_finite() && h.abs() < 1e6)
            .map(|ft| ft * FOOT);
        tracks[i].rows.push(GeodeticRow {
            t,
            position: Some((lat, lon, alt)),
        });
        report.used += 1;
    }
    Ok((tracks, report))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A readsb trace: points placed after its timestamp, heights from `alt_geom` in feet,
    /// ground points horizontal-only, stale points counted and skipped.
    #[test]
    fn a_readsb_trace_reads_as_one_track() {
        let text = r#"{"icao":"3c4b26","timestamp":1663275600.5,"trace":[
            [0.0,52.1,4.5,35000,450.1,90.0,0,0,null,"adsb_icao",35100,0],
            [1.0,52.1,4.51,35000,450.1,90.0,1,0,null,"adsb_icao",35100,0],
            [2.0,52.1,4.52,35025,450.1,90.0,0,64,null,"adsb_icao",35125,64],
            [3.0,52.1,4.53,"ground",10,90.0,0,null,null,"adsb_icao",null,null]]}"#;
        let (tracks, report) = read_json_tracks(text, Path::new("t.json"), BadRows::Fail).unwrap();
        assert_eq!((report.rows, report.used), (4, 3));
        assert_eq!(report.skipped.get(&Problem::NotPosition), Some(&1));
        let rows = &tracks[0].rows;
        assert_eq!(tracks[0].id, "3c4b26");
        assert_eq!(rows[1].t, 1663275602.5);
        let (_, lon, alt) = rows[1].position.unwrap();
        assert_eq!(lon, 4.52);
        assert!((alt.unwrap() - 35125.0 * FOOT).abs() < 1e-9);
        assert_eq!(rows[2].position.unwrap().2, None);
    }

    /// jet1090 lines: positions per aircraft, other messages counted, a broken line named.
    #[test]
    fn jet1090_lines_read_per_aircraft() {
        let text = "{\"timestamp\":1700000000.25,\"icao24\":\"4ca7b4\",\"bds\":\"05\",\"altitude\":38000,\"latitude\":52.25,\"longitude\":3.92}\n\
                    {\"timestamp\":1700000000.5,\"icao24\":\"4ca7b4\",\"bds\":\"09\",\"groundspeed\":450}\n\
                    {\"timestamp\":1700000001.0,\"icao24\":\"4ca7b4\",\"bds\":\"06\",\"latitude\":52.26,\"longitude\":3.93}\n\
                    not json\n";
        let err = read_json_tracks(text, Path::new("m.jsonl"), BadRows::Fail).unwrap_err();
        assert_eq!(err.line, Some(4));
        assert!(err.to_string().contains("m.jsonl:4"), "{err}");
        let (tracks, report) = read_json_tracks(text, Path::new("m.jsonl"), BadRows::Skip).unwrap();
        assert_eq!((report.rows, report.used), (4, 2));
        assert_eq!(report.skipped.get(&Problem::NotPosition), Some(&1));
        assert_eq!(report.skipped.get(&Problem::NotJson), Some(&1));
        assert_eq!(tracks.len(), 1);
        let (lat, _, alt) = tracks[0].rows[0].position.unwrap();
        assert_eq!(lat, 52.25);
        assert!((alt.unwrap() - 38000.0 * FOOT).abs() < 1e-9);
        assert_eq!(tracks[0].rows[1].position.unwrap().2, None);
    }
}
