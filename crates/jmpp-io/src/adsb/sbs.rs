//! SBS-1 BaseStation text, as dump1090 and readsb serve it on port 30003: one message per
//! line, `MSG,<type>,<session>,<aircraft>,<hex ident>,<flight>,<date gen>,<time gen>,
//! <date logged>,<time logged>,<callsign>,<altitude ft>,<ground speed>,<track>,<lat>,<lon>,
//! <vertical rate>,<squawk>,<alert>,<emergency>,<spi>,<on ground>`.
//!
//! Positions come from `MSG,3` (airborne: latitude, longitude, barometric altitude) and
//! `MSG,2` (surface: no altitude); `MSG,1` gives the callsign. The time is the message's
//! generated date and time (the logged one when those are empty), taken as UTC. Other lines
//! (`SEL`, `ID`, `AIR`, `STA`, `CLK`, other `MSG` types, positions without coordinates) are
//! counted as `not_position`.

use super::{AircraftFix, AircraftTracks, AltitudeSource, FOOT};
use crate::byte_lines::quote;
use crate::error::{InputError, Problem};
use crate::geodetic_rows::GeodeticTrack;
use crate::read_report::{BadRows, ReadReport};
use crate::utc_time::unix_seconds;
use std::io::BufRead;
use std::path::Path;

/// What one line is.
pub(crate) enum Line {
    Position(AircraftFix),
    Callsign(u32, String),
    Other,
}

pub(crate) fn parse_line(text: &str) -> Result<Line, (Option<&'static str>, String)> {
    let f: Vec<&str> = text.split(',').map(str::trim).collect();
    if f[0] != "MSG" {
        return Ok(Line::Other);
    }
    if f.len() < 16 {
        return Err((None, format!("{} fields, a MSG line has 22", f.len())));
    }
    let icao24 = u32::from_str_radix(f[4], 16)
        .ok()
        .filter(|v| f[4].len() <= 6 && *v <= 0xff_ffff)
        .ok_or((
            Some("hex_ident"),
            format!("'{}' is not an ICAO 24-bit address", quote(f[4])),
        ))?;
    match f[1] {
        "1" => return Ok(Line::Callsign(icao24, f[10].to_string())),
        "2" | "3" => {}
        _ => return Ok(Line::Other),
    }
    if f[14].is_empty() && f[15].is_empty() {
        return Ok(Line::Other);
    }
    let number =
        |i: usize, name: &'static str| -> Result<Option<f64>, (Option<&'static str>, String)> {
            if f[i].is_empty() {
                return Ok(None);
            }
            f[i].parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .map(Some)
                .ok_or((Some(name), format!("'{}' is not a number", quote(f[i]))))
        };
    let lat = number(14, "lat")?.ok_or((Some("lat"), "longitude without latitude".into()))?;
    let lon = number(15, "lon")?.ok_or((Some("lon"), "latitude without longitude".into()))?;
    if lat.abs() > 90.0 {
        return Err((Some("lat"), format!("{lat} is not a latitude (±90°)")));
    }
    if lon.abs() > 180.0 {
        return Err((Some("lon"), format!("{lon} is not a longitude (±180°)")));
    }
    let altitude = if f[1] == "3" {
        match number(11, "altitude")? {
            // Mode S reports −1,000 to 126,700 ft.
            Some(ft) if !(-2_000.0..=130_000.0).contains(&ft) => {
                return Err((
                    Some("altitude"),
                    format!("{ft} ft is not an altitude (-2000 to 130000 ft)"),
                ))
            }
            ft => ft.map(|ft| (ft * FOOT, AltitudeSource::Barometric)),
        }
    } else {
        None
    };
    let t = unix_seconds(f[6], f[7])
        .or_else(|| unix_seconds(f[8], f[9]))
        .ok_or((
            Some("time_generated"),
            format!("'{} {}' is not a date and time", quote(f[6]), quote(f[7])),
        ))?;
    Ok(Line::Position(AircraftFix {
        icao24,
        t,
        lat,
        lon,
        altitude,
    }))
}

/// Read SBS-1 lines into one track per aircraft.
pub(crate) fn read_sbs(
    reader: impl BufRead,
    path: &Path,
    bad_rows: BadRows,
    received: Option<std::sync::Arc<crate::received::Received>>,
) -> Result<(Vec<GeodeticTrack>, ReadReport), InputError> {
    let mut tracks = AircraftTracks::counting(received);
    let mut report = ReadReport::default();
    let mut lines = crate::byte_lines::ByteLines::new(reader);
    while let Some((line_no, line)) = lines
        .next_line()
        .map_err(|e| InputError::new(path, None, None, Problem::Io, e.to_string()))?
    {
        let text = match line {
            Ok(text) => text,
            Err((problem, message)) => {
                report.rows += 1;
                let error = InputError::new(path, Some(line_no), None, problem, message);
                bad_rows.reject(&mut report, error)?;
                continue;
            }
        };
        if text.trim().is_empty() {
            continue;
        }
        report.rows += 1;
        match parse_line(text) {
            Ok(Line::Position(fix)) => tracks.add(fix, &mut report),
            Ok(other) => {
                if let Line::Callsign(icao, c) = other {
                    tracks.callsign(icao, &c);
                }
                report.count(Problem::NotPosition);
            }
            Err((field, message)) => {
                let error = InputError::new(path, Some(line_no), field, Problem::BadFrame, message);
                bad_rows.reject(&mut report, error)?;
            }
        }
    }
    tracks.tally(&report);
    Ok((tracks.finish(), report))
}

#[cfg(test)]
mod tests {
    use super::*;

    const LINES: &str = "\
MSG,1,1,1,4CA2D6,1,2019/05/24,10:00:00.000,2019/05/24,10:00:00.000,RYR1AB  ,,,,,,,,,,,0
MSG,3,1,1,4CA2D6,1,2019/05/24,10:00:01.500,2019/05/24,10:00:01.520,,37000,,,51.12345,-0.12345,,,0,0,0,0
MSG,4,1,1,4CA2D6,1,2019/05/24,10:00:02.000,2019/05/24,10:00:02.000,,,450,90,,,0,,0,0,0,0
MSG,3,1,1,4CA2D6,1,2019/05/24,10:00:03.000,2019/05/24,10:00:03.000,,37025,,,51.12400,-0.12000,,,0,0,0,0
MSG,2,1,1,40621D,1,2019/05/24,10:00:03.000,2019/05/24,10:00:03.000,,,10,180,51.47000,-0.45000,,,,,,-1
STA,,5,179,400AE7,10103,2019/05/24,10:00:03.000,2019/05/24,10:00:03.000,RM
";

    /// An out-of-range coordinate is reported against its own field.
    #[test]
    fn a_bad_longitude_names_the_longitude() {
        let line = "MSG,3,1,1,4CA2D6,1,2016/03/14,23:00:00.000,2016/03/14,23:00:00.000,,35000,,,52.1,400,,,,,,0";
        let Err((field, message)) = parse_line(line) else {
            panic!("accepted")
        };
        assert_eq!(field, Some("lon"), "{message}");
        let line = line.replace("52.1,400", "-91,4");
        assert_eq!(parse_line(&line).err().unwrap().0, Some("lat"));
    }

    /// A corrupt year or altitude is a bad row naming its field, not a fix that drops the
    /// aircraft's next ones as older (year 99999) or a state of 1e307 m.
    #[test]
    fn absurd_years_and_altitudes_are_bad_rows() {
        let line = "MSG,3,1,1,4CA2D6,1,2016/03/14,23:00:00.000,2016/03/14,23:00:00.000,,35000,,,52.1,4.1,,,,,,0";
        assert!(matches!(parse_line(line), Ok(Line::Position(_))));
        let year = line.replace("2016/03/14", "99999/03/14");
        assert_eq!(parse_line(&year).err().unwrap().0, Some("time_generated"));
        for alt in ["1e308", "200000", "-5000"] {
            let bad = line.replace(",35000,", &format!(",{alt},"));
            assert_eq!(parse_line(&bad).err().unwrap().0, Some("altitude"), "{alt}");
        }
    }

    /// Files are told apart past leading `#` comments and a first line cut short.
    #[test]
    fn formats_are_sniffed_past_comments_and_a_partial_first_line() {
        use crate::adsb::AdsbFormat;
        let avr = b"*8D40621D58C382D690C8AC2863A7;\n";
        let sbs = LINES.as_bytes();
        assert_eq!(AdsbFormat::sniff(avr), Some(AdsbFormat::Avr));
        assert_eq!(
            AdsbFormat::sniff(&[b"# a capture\n".as_slice(), avr].concat()),
            Some(AdsbFormat::Avr)
        );
        assert_eq!(
            AdsbFormat::sniff(&[b"0D690C8AC2863A7;\n".as_slice(), avr].concat()),
            Some(AdsbFormat::Avr)
        );
        assert_eq!(
            AdsbFormat::sniff(&[b"0:00.000,,,,,,,,,,0\n".as_slice(), sbs].concat()),
            Some(AdsbFormat::Sbs)
        );
        // A CSV is none of them, header or not.
        assert_eq!(AdsbFormat::sniff(b"track_id,t,x,y,z\n0,0,1,2,3\n"), None);
        assert_eq!(AdsbFormat::sniff(b"0,0,1,2,3\n0,1,1,2,3\n"), None);
    }

    #[test]
    fn positions_per_aircraft_with_callsign_time_and_altitude() {
        let (tracks, report) =
            read_sbs(LINES.as_bytes(), Path::new("t.sbs"), BadRows::Fail, None).unwrap();
        assert_eq!(report.rows, 6);
        assert_eq!(report.used, 3);
        assert_eq!(report.skipped.get(&Problem::NotPosition), Some(&3));
        assert_eq!(tracks.len(), 2);
        let a = &tracks[0];
        assert_eq!(a.id, "4ca2d6");
        assert!(a.attributes.contains(&("callsign".into(), "RYR1AB".into())));
        assert!(a
            .attributes
            .contains(&("altitude".into(), "barometric".into())));
        // 2019-05-24T10:00:01.5Z = 1558692001.5 (`date -u -d 2019-05-24T10:00:01Z +%s`).
        assert_eq!(a.rows[0].t, 1_558_692_001.5);
        assert_eq!(
            a.rows[0].position,
            Some((51.12345, -0.12345, Some(37000.0 * FOOT)))
        );
        let surface = &tracks[1];
        assert_eq!(surface.rows[0].position, Some((51.47, -0.45, None)));
        assert!(surface
            .attributes
            .contains(&("altitude".into(), "none".into())));
    }

    #[test]
    fn bad_lines_name_line_and_field() {
        let bad = "MSG,3,1,1,4CA2D6,1,2019/05/24,10:00:01.500,,,,37000,,,51.1x,-0.1,,,0,0,0,0\n";
        let err = read_sbs(bad.as_bytes(), Path::new("t.sbs"), BadRows::Fail, None).unwrap_err();
        assert_eq!(err.line, Some(1));
        assert_eq!(err.field.as_deref(), Some("lat"));
        let (_, report) =
            read_sbs(bad.as_bytes(), Path::new("t.sbs"), BadRows::Skip, None).unwrap();
        assert_eq!(report.skipped.get(&Problem::BadFrame), Some(&1));
    }
}
