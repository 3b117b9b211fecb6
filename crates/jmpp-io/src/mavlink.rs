//! MAVLink telemetry (feature `mavlink`, with the `mavlink` crate's `common` dialect):
//!
//! * `GLOBAL_POSITION_INT`: the sending vehicle itself, one track per system id (`mav<ID>`),
//!   WGS-84 latitude and longitude, altitude above mean sea level;
//! * `ADSB_VEHICLE`: traffic the vehicle hears, one track per ICAO address (hex, as the ADS-B
//!   readers name them), when its coordinates are flagged valid (altitude when flagged valid);
//! * `LOCAL_POSITION_NED`: a vehicle's position in its own local frame (north, east, down
//!   about its EKF origin), used as local East-North-Up only for a system that has sent no
//!   `GLOBAL_POSITION_INT`; its frame is the vehicle's, so it agrees with the ENU frame only
//!   when the origins do.
//!
//! Every other message is counted as `not_position`; a frame that does not parse (a CRC
//! failure, a message outside the dialect) as `undecodable`.
//!
//! **Telemetry logs** (`.tlog`, as QGroundControl and MAVProxy write them): each record is an
//! 8-byte big-endian timestamp in microseconds since the Unix epoch followed by one MAVLink v1
//! (`0xFE`) or v2 (`0xFD`) frame; the timestamp is the event time. **Live links**
//! (`udpin:`, `udpout:`, `tcpout:` addresses, as the `mavlink` crate connects) carry no time:
//! messages are stamped on receipt.

use crate::error::{InputError, Problem};
use crate::geodetic_rows::{GeodeticRow, GeodeticTrack};
use crate::read_report::{BadRows, ReadReport};
use crate::stream::{FixPosition, StreamFix};
use ::mavlink::dialects::common::{AdsbFlags, MavMessage};
use ::mavlink::{MavHeader, MavlinkVersion};
use jmpp_core::model::observation::{Measurement, Observation, Track};
use std::collections::{BTreeMap, BTreeSet, HashMap};
use std::io::{Read, Write};
use std::path::Path;

/// Turns messages into fixes, remembering which systems report a global position.
#[derive(Default)]
pub struct MavlinkDecoder {
    global: BTreeSet<u32>,
    /// Counts: used, and skipped by kind.
    pub report: ReadReport,
}

impl MavlinkDecoder {
    /// A decoder.
    pub fn new() -> Self {
        Self::default()
    }

    /// The fix a message received at `t` gives, if any (counted either way).
    pub fn message(
        &mut self,
        t: f64,
        header: &MavHeader,
        message: &MavMessage,
    ) -> Option<StreamFix> {
        self.report.rows += 1;
        let fix = match message {
            // Integers are divided by their scale (not multiplied by its inverse), so that
            // 1e-7 degrees and millimetres read as the nearest f64 to the decimal value, the
            // same number a CSV of those decimals gives.
            MavMessage::GLOBAL_POSITION_INT(d) => {
                self.global.insert(header.system_id);
                Some(StreamFix {
                    track: format!("mav{}", header.system_id),
                    t,
                    position: FixPosition::Geodetic {
                        lat: f64::from(d.lat) / 1e7,
                        lon: f64::from(d.lon) / 1e7,
                        alt: Some(f64::from(d.alt) / 1e3),
                    },
                })
            }
            MavMessage::ADSB_VEHICLE(d) if d.flags.contains(AdsbFlags::ADSB_FLAGS_VALID_COORDS) => {
                Some(StreamFix {
                    track: format!("{:06x}", d.ICAO_address & 0xff_ffff),
                    t,
                    position: FixPosition::Geodetic {
                        lat: f64::from(d.lat) / 1e7,
                        lon: f64::from(d.lon) / 1e7,
                        alt: d
                            .flags
                            .contains(AdsbFlags::ADSB_FLAGS_VALID_ALTITUDE)
                            .then(|| f64::from(d.altitude) / 1e3),
                    },
                })
            }
            MavMessage::LOCAL_POSITION_NED(d) if !self.global.contains(&header.system_id) => {
                let finite = [d.x, d.y, d.z].iter().all(|v| v.is_finite());
                finite.then(|| StreamFix {
                    track: format!("mav{}", header.system_id),
                    t,
                    position: FixPosition::Local {
                        x: f64::from(d.y),
                        y: f64::from(d.x),
                        z: Some(-f64::from(d.z)),
                    },
                })
            }
            _ => None,
        };
        let plausible = fix.as_ref().is_none_or(|f| match f.position {
            FixPosition::Geodetic { lat, lon, .. } => lat.abs() <= 90.0 && lon.abs() <= 180.0,
            _ => true,
        });
        match fix {
            Some(f) if plausible => {
                self.report.used += 1;
                Some(f)
            }
            Some(_) => {
                self.report.count(Problem::OutOfRange);
                None
            }
            None => {
                self.report.count(Problem::NotPosition);
                None
            }
        }
    }
}

/// Write one `.tlog` record: `t` (Unix seconds) as big-endian microseconds, then `message` as
/// a MAVLink 2 frame.
pub fn write_tlog_record(
    out: &mut impl Write,
    t: f64,
    header: MavHeader,
    message: &MavMessage,
) -> std::io::Result<()> {
    let micros = (t * 1e6).round() as u64;
    out.write_all(&micros.to_be_bytes())?;
    ::mavlink::write_versioned_msg(out, MavlinkVersion::V2, header, message)
        .map_err(|e| std::io::Error::other(format!("{e:?}")))?;
    Ok(())
}

/// The length of the MAVLink frame that starts with `head` (`magic`, payload length, and for
/// v2 the incompatibility flags), or `None` when `head[0]` is no frame start.
fn frame_len(head: &[u8; 3]) -> Option<usize> {
    match head[0] {
        0xFE => Some(6 + usize::from(head[1]) + 2),
        0xFD => {
            let signed = head[2] & 1 == 1;
            Some(10 + usize::from(head[1]) + 2 + if signed { 13 } else { 0 })
        }
        _ => None,
    }
}

/// Read a telemetry log into tracks: geodetic (`GLOBAL_POSITION_INT`, `ADSB_VEHICLE`) and
/// local (`LOCAL_POSITION_NED` of systems without a global position), in order of first
/// appearance, with the counts. A record whose frame does not start where it should is a
/// bad row (reading stops there: the log's framing is lost).
pub(crate) fn read_tlog(
    mut reader: impl Read,
    path: &Path,
    bad_rows: BadRows,
) -> Result<(Vec<Track>, Vec<GeodeticTrack>, ReadReport), InputError> {
    let mut decoder = MavlinkDecoder::new();
    let mut geodetic: Vec<GeodeticTrack> = Vec::new();
    let mut local: Vec<Track> = Vec::new();
    let mut index: HashMap<String, (bool, usize)> = HashMap::new();
    let mut offset = 0u64;
    let mut frame = Vec::with_capacity(280);
    let mut time_going_back: BTreeMap<String, f64> = BTreeMap::new();
    loop {
        let mut stamp = [0u8; 8];
        match read_full(&mut reader, &mut stamp) {
            Ok(0) => break,
            Ok(8) => {}
            Ok(_) => {
                decoder.report.rows += 1;
                let e = bad(path, offset, "a record cut short at the end of the log");
                bad_rows.reject(&mut decoder.report, e)?;
                break;
            }
            Err(e) => {
                return Err(InputError::new(
                    path,
                    None,
                    None,
                    Problem::Io,
                    e.to_string(),
                ))
            }
        }
        let t = u64::from_be_bytes(stamp) as f64 / 1e6;
        let mut head = [0u8; 3];
        let got = read_full(&mut reader, &mut head)
            .map_err(|e| InputError::new(path, None, None, Problem::Io, e.to_string()))?;
        let Some(len) = (got == 3).then(|| frame_len(&head)).flatten() else {
            decoder.report.rows += 1;
            let e = bad(
                path,
                offset + 8,
                "no MAVLink frame after the record's timestamp",
            );
            bad_rows.reject(&mut decoder.report, e)?;
            break;
        };
        frame.clear();
        frame.extend_from_slice(&head);
        frame.resize(len, 0);
        let got = read_full(&mut reader, &mut frame[3..])
            .map_err(|e| InputError::new(path, None, None, Problem::Io, e.to_string()))?;
        offset += 8 + len as u64;
        if got < len - 3 {
            decoder.report.rows += 1;
            let e = bad(path, offset, "a frame cut short at the end of the log");
            bad_rows.reject(&mut decoder.report, e)?;
            break;
        }
        let mut one = ::mavlink::MavlinkReader::new(&frame[..]);
        let Ok((header, message)) = one.read_any_message::<MavMessage>() else {
            decoder.report.rows += 1;
            decoder.report.count(Problem::Undecodable);
            continue;
        };
        let Some(fix) = decoder.message(t, &header, &message) else {
            continue;
        };
        if time_going_back
            .get(&fix.track)
            .is_some_and(|&last| fix.t < last)
        {
            decoder.report.used -= 1;
            decoder.report.count(Problem::TimeNotIncreasing);
            continue;
        }
        time_going_back.insert(fix.track.clone(), fix.t);
        let is_local = matches!(fix.position, FixPosition::Local { .. });
        let next = if is_local {
            local.len()
        } else {
            geodetic.len()
        };
        let (_, i) = *index
            .entry(fix.track.clone())
            .or_insert_with(|| (is_local, next));
        match fix.position {
            FixPosition::Geodetic { lat, lon, alt } => {
                if i == geodetic.len() {
                    geodetic.push(GeodeticTrack {
                        id: fix.track.clone(),
                        rows: Vec::new(),
                        attributes: vec![("source".into(), "mavlink".into())],
                    });
                }
                geodetic[i].rows.push(GeodeticRow {
                    t: fix.t,
                    position: Some((lat, lon, alt)),
                });
            }
            FixPosition::Local { x, y, z } => {
                if i == local.len() {
                    local.push(Track {
                        id: fix.track.clone(),
                        rows: Vec::new(),
                        attributes: vec![("source".into(), "mavlink-local".into())],
                        frame_origin: None,
                    });
                }
                local[i].rows.push(Observation {
                    t: fix.t,
                    measurement: Some(Measurement::full(x, y, z.unwrap_or(0.0))),
                });
            }
            FixPosition::Missing => {}
        }
    }
    Ok((local, geodetic, decoder.report))
}

fn bad(path: &Path, offset: u64, what: &str) -> InputError {
    InputError::new(
        path,
        None,
        None,
        Problem::BadFrame,
        format!("byte {offset}: {what}"),
    )
}

/// Read until `buf` is full or the input ends; the bytes read.
fn read_full(reader: &mut impl Read, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut n = 0;
    while n < buf.len() {
        match reader.read(&mut buf[n..]) {
            Ok(0) => break,
            Ok(k) => n += k,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(n)
}

/// A GLOBAL_POSITION_INT message (for tests and tools that make telemetry).
pub fn global_position(time_boot_ms: u32, lat: f64, lon: f64, alt_m: f64) -> MavMessage {
    MavMessage::GLOBAL_POSITION_INT(::mavlink::dialects::common::GLOBAL_POSITION_INT_DATA {
        time_boot_ms,
        lat: (lat * 1e7).round() as i32,
        lon: (lon * 1e7).round() as i32,
        alt: (alt_m * 1e3).round() as i32,
        relative_alt: 0,
        vx: 0,
        vy: 0,
        vz: 0,
        hdg: u16::MAX,
    })
}

/// An ADSB_VEHICLE message with valid coordinates and altitude.
pub fn adsb_vehicle(icao: u32, lat: f64, lon: f64, alt_m: f64) -> MavMessage {
    MavMessage::ADSB_VEHICLE(::mavlink::dialects::common::ADSB_VEHICLE_DATA {
        ICAO_address: icao,
        lat: (lat * 1e7).round() as i32,
        lon: (lon * 1e7).round() as i32,
        altitude: (alt_m * 1e3).round() as i32,
        flags: AdsbFlags::ADSB_FLAGS_VALID_COORDS | AdsbFlags::ADSB_FLAGS_VALID_ALTITUDE,
        ..::mavlink::dialects::common::ADSB_VEHICLE_DATA::DEFAULT
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A log written record by record reads back: the vehicle, the traffic it heard, a
    /// heartbeat counted, a damaged frame counted.
    #[test]
    fn a_written_log_reads_back() {
        let mut log = Vec::new();
        let me = MavHeader {
            system_id: 7,
            component_id: 1,
            sequence: 0,
        };
        for k in 0..5 {
            let t = 1_700_000_000.0 + k as f64;
            write_tlog_record(
                &mut log,
                t,
                me,
                &global_position(k * 1000, 47.0 + 1e-4 * k as f64, 8.0, 500.0),
            )
            .unwrap();
            write_tlog_record(
                &mut log,
                t + 0.5,
                me,
                &adsb_vehicle(0x4ca2d6, 47.1, 8.1, 3000.0),
            )
            .unwrap();
        }
        write_tlog_record(
            &mut log,
            1_700_000_010.0,
            me,
            &MavMessage::HEARTBEAT(::mavlink::dialects::common::HEARTBEAT_DATA::DEFAULT),
        )
        .unwrap();
        let n = log.len();
        let mut damaged = log.clone();
        damaged[n - 3] ^= 0xff; // the heartbeat's CRC
        let (local, geodetic, report) =
            read_tlog(&damaged[..], Path::new("x.tlog"), BadRows::Fail).unwrap();
        assert!(local.is_empty());
        assert_eq!(geodetic.len(), 2);
        assert_eq!(geodetic[0].id, "mav7");
        assert_eq!(geodetic[1].id, "4ca2d6");
        assert_eq!(geodetic[0].rows.len(), 5);
        let (lat, lon, alt) = geodetic[0].rows[1].position.unwrap();
        assert!((lat - 47.0001).abs() < 1e-7 && (lon - 8.0).abs() < 1e-7);
        assert_eq!(alt, Some(500.0));
        assert_eq!(geodetic[0].rows[1].t, 1_700_000_001.0);
        assert_eq!(report.skipped.get(&Problem::Undecodable), Some(&1));
        assert_eq!(report.rows, 11);
        assert_eq!(report.used, 10);
        // Cut short: an error naming the byte, or a counted bad row.
        let err = read_tlog(&log[..n - 5], Path::new("x.tlog"), BadRows::Fail).unwrap_err();
        assert!(err.to_string().contains("cut short"), "{err}");
        let (_, _, r) = read_tlog(&log[..n - 5], Path::new("x.tlog"), BadRows::Skip).unwrap();
        assert_eq!(r.skipped.get(&Problem::BadFrame), Some(&1));
    }
}
