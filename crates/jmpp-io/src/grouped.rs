//! Tracks of CSV files one at a time, in memory bounded by one track: for files whose rows
//! are grouped by track (each track's rows together, as `jmpp simulate` writes them and as
//! most exports of recorded tracks come), where [`crate::tracks::read_tracks`] holds every
//! row of every file. The tracks, their order, their rows and every count are those
//! `read_tracks` gives; a file that is not grouped, not CSV (ADS-B, MAVLink, a live source),
//! or has a bad row without `--skip-bad`, is left to `read_tracks` ([`Grouped::Unsupported`]),
//! so that its result and its error are the same as ever.
//!
//! Geodetic files without a given origin are read twice: once for the centroid of their
//! positions (the ENU origin), then track by track.

use crate::csv_records::{for_each_row, open_csv};
use crate::error::InputError;
use crate::geodetic_rows::{GeodeticRow, GeodeticTrack};
use crate::observations::{local_columns, parse_row};
use crate::read_report::{BadRows, ReadReport};
use crate::tracks::{open_input, to_local_track, FramePolicy, GeodeticColumns, ReadOptions};
use jmpp_core::model::geodesy::{EnuFrame, Geodetic};
use jmpp_core::model::observation::Track;
use std::collections::HashSet;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};

/// What [`for_each_track`] did.
#[derive(Debug)]
pub enum Grouped {
    /// Every track was passed on: each file's read report, and the ENU origin when a file
    /// was geodetic.
    Done {
        /// Each file with its read report.
        files: Vec<(PathBuf, ReadReport)>,
        /// The ENU origin used, when any file was geodetic.
        origin: Option<Geodetic>,
    },
    /// The files cannot be read one track at a time (the reason); the tracks passed on so far
    /// are to be discarded.
    Unsupported(String),
}

/// Which CSV a file holds, or `None` when it is not a CSV file jmpp reads by track.
fn csv_kind(path: &Path) -> Result<Option<bool>, InputError> {
    let is_tlog = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("tlog"));
    if is_tlog || path.to_str().is_some_and(|p| p.starts_with("tcp://")) {
        return Ok(None);
    }
    let mut reader = BufReader::new(open_input(path)?);
    let head = reader
        .fill_buf()
        .map_err(|e| InputError::new(path, None, None, crate::error::Problem::Io, e.to_string()))?;
    if crate::adsb::AdsbFormat::sniff(head).is_some()
        || crate::json_tracks::looks_like_json(head)
        || crate::parquet_tracks::looks_like_parquet(head)
    {
        return Ok(None);
    }
    let end = head.iter().position(|&b| b == b'\n').unwrap_or(head.len());
    Ok(Some(crate::tracks::is_geodetic_header(
        &String::from_utf8_lossy(&head[..end]),
    )))
}

/// Pass every track of `paths` to `each(file_index, track)`, in the order
/// [`crate::tracks::read_tracks`] gives them, holding one track at a time. An error of `each`
/// ends the read and is returned.
pub fn for_each_track<E: From<InputError>>(
    paths: &[PathBuf],
    options: &ReadOptions,
    mut each: impl FnMut(usize, Track) -> Result<(), E>,
) -> Result<Grouped, E> {
    let mut kinds = Vec::with_capacity(paths.len());
    for path in paths {
        match csv_kind(path)? {
            Some(geodetic) => kinds.push(geodetic),
            None => {
                return Ok(Grouped::Unsupported(format!(
                    "{} is not a CSV file",
                    path.display()
                )))
            }
        }
    }
    let any_geodetic = kinds.contains(&true);
    let origin = match options.origin {
        Some(o) => o,
        // Each track's own frame needs no common origin (nor the pass that finds it).
        None if any_geodetic && options.frame == FramePolicy::Common => {
            match centroid(paths, &kinds, options.bad_rows)? {
                Some(o) => o,
                None => return Ok(Grouped::Unsupported("a bad row".into())),
            }
        }
        None => Geodetic {
            lat: 0.0,
            lon: 0.0,
            alt: 0.0,
        },
    };
    let frame = EnuFrame::new(origin);
    let mut files = Vec::with_capacity(paths.len());
    for (fi, (path, &geodetic)) in paths.iter().zip(&kinds).enumerate() {
        let mut failed: Option<E> = None;
        let mut emit = |track: Track| match each(fi, track) {
            Ok(()) => true,
            Err(e) => {
                failed = Some(e);
                false
            }
        };
        let read = if geodetic {
            stream_geodetic(path, options.bad_rows, &frame, options.frame, &mut emit)
        } else {
            stream_local(path, options.bad_rows, &mut emit)
        };
        if let Some(e) = failed {
            return Err(e);
        }
        match read {
            Ok(Some(report)) => files.push((path.clone(), report)),
            Ok(None) => {
                return Ok(Grouped::Unsupported(format!(
                    "{} is not grouped by track",
                    path.display()
                )))
            }
            // Without --skip-bad the first bad row is an error: read_tracks finds it, in its
            // order.
            Err(_) => return Ok(Grouped::Unsupported("a bad row".into())),
        }
    }
    Ok(Grouped::Done {
        files,
        origin: (any_geodetic && options.frame == FramePolicy::Common).then_some(origin),
    })
}

/// The centroid of every geodetic file's positions (mean latitude and longitude, height 0),
/// summed in the order `read_tracks` sums them when the files are grouped; `None` after a bad
/// row without `--skip-bad`, or in a file that is not grouped.
fn centroid(
    paths: &[PathBuf],
    kinds: &[bool],
    bad_rows: BadRows,
) -> Result<Option<Geodetic>, InputError> {
    let (mut lat, mut lon, mut n) = (0.0, 0.0, 0usize);
    for (path, _) in paths.iter().zip(kinds).filter(|(_, &g)| g) {
        let mut sum = |row: &GeodeticRow| {
            if let Some((la, lo, _)) = row.position {
                lat += la;
                lon += lo;
                n += 1;
            }
        };
        match geodetic_rows(path, bad_rows, &mut sum, None, &mut |_| true) {
            Ok(Some(_)) => {}
            Ok(None) | Err(_) => return Ok(None),
        }
    }
    let n = n.max(1) as f64;
    Ok(Some(Geodetic {
        lat: lat / n,
        lon: lon / n,
        alt: 0.0,
    }))
}

fn stream_geodetic(
    path: &Path,
    bad_rows: BadRows,
    frame: &EnuFrame,
    policy: FramePolicy,
    emit: &mut dyn FnMut(Track) -> bool,
) -> Result<Option<ReadReport>, InputError> {
    geodetic_rows(path, bad_rows, &mut |_| {}, Some((frame, policy)), emit)
}

/// Read a geodetic file by track: `each_row` sees every row used; with a `frame` (and its
/// policy), each track is converted and passed to `emit` when it ends. `Ok(None)` when the file is not grouped
/// (or `emit` stops).
fn geodetic_rows(
    path: &Path,
    bad_rows: BadRows,
    each_row: &mut dyn FnMut(&GeodeticRow),
    frame: Option<(&EnuFrame, FramePolicy)>,
    emit: &mut dyn FnMut(Track) -> bool,
) -> Result<Option<ReadReport>, InputError> {
    let (mut csv, headers) = open_csv(open_input(path)?, path)?;
    let mut emit_geodetic = |t: GeodeticTrack| match frame {
        Some((f, policy)) => emit(to_local_track(t, f, policy)),
        None => true,
    };
    let cols = GeodeticColumns::of(&headers, path)?;
    if !cols.ordered() {
        // Its rows are sorted per track after a whole read.
        return Ok(None);
    }
    let mut report = ReadReport::default();
    let mut done: HashSet<String> = HashSet::new();
    let mut current: Option<GeodeticTrack> = None;
    let mut last: Option<GeodeticRow> = None;
    let mut grouped = true;
    for_each_row(
        &mut csv,
        &headers,
        path,
        bad_rows,
        &mut report,
        |record, line| {
            let id = cols.id_of(record);
            let same = current.as_ref().is_some_and(|c| c.id == id);
            if !same && done.contains(id) {
                grouped = false;
                return Ok(false);
            }
            let previous = if same { last.as_ref() } else { None };
            let (id, row) = cols.parse(record, path, line, previous)?;
            each_row(&row);
            if !same {
                if let Some(t) = current.take() {
                    done.insert(t.id.clone());
                    if !emit_geodetic(t) {
                        grouped = false;
                        return Ok(false);
                    }
                }
                current = Some(GeodeticTrack {
                    id: id.to_string(),
                    rows: Vec::new(),
                    attributes: cols.attributes(&headers, record),
                });
            }
            if frame.is_some() {
                if let Some(t) = current.as_mut() {
                    t.rows.push(GeodeticRow {
                        t: row.t,
                        position: row.position,
                    });
                }
            }
            last = Some(row);
            Ok(true)
        },
    )?;
    if !grouped {
        return Ok(None);
    }
    if let Some(t) = current.take() {
        if !emit_geodetic(t) {
            return Ok(None);
        }
    }
    Ok(Some(report))
}

fn stream_local(
    path: &Path,
    bad_rows: BadRows,
    emit: &mut dyn FnMut(Track) -> bool,
) -> Result<Option<ReadReport>, InputError> {
    let (mut csv, headers) = open_csv(open_input(path)?, path)?;
    let cols = local_columns(&headers, path)?;
    let mut report = ReadReport::default();
    let mut done: HashSet<String> = HashSet::new();
    let mut current: Option<Track> = None;
    let mut grouped = true;
    for_each_row(
        &mut csv,
        &headers,
        path,
        bad_rows,
        &mut report,
        |record, line| {
            let id = record.get(cols[0]).unwrap_or("").trim();
            let same = current.as_ref().is_some_and(|c| c.id == id);
            if !same && done.contains(id) {
                grouped = false;
                return Ok(false);
            }
            let previous = if same {
                current.as_ref().and_then(|c| c.rows.last())
            } else {
                None
            };
            let (id, row) = parse_row(record, &cols, path, line, previous)?;
            if !same {
                if let Some(t) = current.take() {
                    done.insert(t.id.clone());
                    if !emit(t) {
                        grouped = false;
                        return Ok(false);
                    }
                }
                current = Some(Track {
                    id: id.to_string(),
                    rows: Vec::new(),
                    attributes: Vec::new(),
                    frame_origin: None,
                });
            }
            if let Some(t) = current.as_mut() {
                t.rows.push(row);
            }
            Ok(true)
        },
    )?;
    if !grouped {
        return Ok(None);
    }
    if let Some(t) = current.take() {
        if !emit(t) {
            return Ok(None);
        }
    }
    Ok(Some(report))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tracks::read_tracks;

    fn both(paths: &[PathBuf], bad_rows: BadRows) -> (Vec<(usize, Track)>, Grouped) {
        let options = ReadOptions {
            bad_rows,
            ..ReadOptions::default()
        };
        let mut got = Vec::new();
        let grouped = for_each_track(paths, &options, |f, t| {
            got.push((f, t));
            Ok::<_, InputError>(())
        })
        .unwrap();
        (got, grouped)
    }

    /// Track by track gives the tracks, rows, attributes, reports and origin that reading
    /// whole gives, for local and geodetic files, with bad rows skipped; a file that is not
    /// grouped, or a bad row without --skip-bad, is left to `read_tracks`.
    #[test]
    fn grouped_files_read_as_read_tracks_reads_them() {
        let dir = tempfile::tempdir().unwrap();
        let local = dir.path().join("local.csv");
        std::fs::write(
            &local,
            "track_id,t,x,y,z\na,0,1,2,3\na,1,2,2,3\na,1,2,2,3\nb,0,5,6,\nb,1,x,6,\nb,2,,,\n",
        )
        .unwrap();
        let geo = dir.path().join("geo.csv");
        std::fs::write(
            &geo,
            "track_id,t,lat,lon,alt_m,label\nk,0,52.0,4.0,100,ship\nk,1,52.001,4.0,,ship\nk,0.5,52,4,1,ship\nm,0,51.0,3.0,10,glider\nm,1,,,,glider\n",
        )
        .unwrap();
        let paths = vec![local.clone(), geo.clone()];
        let whole = read_tracks(
            &paths,
            &ReadOptions {
                bad_rows: BadRows::Skip,
                ..ReadOptions::default()
            },
        )
        .unwrap();
        let (got, grouped) = both(&paths, BadRows::Skip);
        let Grouped::Done { files, origin } = grouped else {
            panic!("{grouped:?}")
        };
        assert_eq!(origin, whole.origin);
        assert_eq!(files.len(), whole.files.len());
        for ((p, r), (q, s)) in files.iter().zip(&whole.files) {
            assert_eq!(p, q);
            assert_eq!(r.rows, s.rows);
            assert_eq!(r.used, s.used);
            assert_eq!(r.skipped, s.skipped);
        }
        assert_eq!(got.len(), whole.tracks.len());
        for ((f, t), (u, g)) in got.iter().zip(whole.tracks.iter().zip(&whole.track_file)) {
            assert_eq!(f, g);
            assert_eq!(t.id, u.id);
            assert_eq!(t.rows, u.rows);
            assert_eq!(t.attributes, u.attributes);
        }

        // Without --skip-bad the bad rows are left to read_tracks, which names the first.
        assert!(matches!(
            both(&paths, BadRows::Fail).1,
            Grouped::Unsupported(_)
        ));
        let mixed = dir.path().join("mixed.csv");
        std::fs::write(
            &mixed,
            "track_id,t,x,y,z\na,0,1,2,3\nb,0,5,6,7\na,1,2,2,3\n",
        )
        .unwrap();
        let (_, grouped) = both(&[mixed], BadRows::Skip);
        assert!(matches!(grouped, Grouped::Unsupported(ref why) if why.contains("not grouped")));
    }
}
