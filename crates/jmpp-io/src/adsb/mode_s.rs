//! Mode S frames to aircraft positions with `rs1090`: the frame is decoded
//! (`rs1090::decode::Message`, which checks the parity), and airborne and surface positions of
//! ADS-B (DF 17) and TIS-B (DF 18) extended squitters are resolved by
//! `rs1090::decode::cpr::decode_position`: globally from an even/odd pair less than 30 s
//! apart, else locally against the aircraft's last position; failing both, airborne positions
//! are resolved locally against the receiver reference when one is given
//! (`airborne_position_with_reference`, valid within 180 NM). Identification messages give
//! the callsign.

use super::{AircraftFix, AltitudeSource, FOOT};
use crate::error::Problem;
use crate::read_report::ReadReport;
use rs1090::decode::bds::bds05::Source;
use rs1090::decode::cpr::{
    airborne_position_with_reference, decode_position, AircraftState, Position,
};
use rs1090::decode::{adsb::ME, Message, DF, ICAO};
use std::collections::BTreeMap;

/// What one frame gave.
pub(crate) enum Decoded {
    /// A position (not yet counted as used: the caller decides).
    Fix(AircraftFix),
    /// An identification: the aircraft's callsign.
    Callsign(u32, String),
    /// Nothing (counted in the report).
    Nothing,
}

/// Decodes frames in time order, counting each frame that gives no position.
pub(crate) struct ModeSDecoder {
    aircraft: BTreeMap<ICAO, AircraftState>,
    receiver: Option<Position>,
    reference: Option<Position>,
    pub(crate) report: ReadReport,
}

impl ModeSDecoder {
    /// A decoder; `reference`: receiver latitude and longitude, degrees.
    pub(crate) fn new(reference: Option<(f64, f64)>) -> Self {
        let receiver = reference.map(|(latitude, longitude)| Position {
            latitude,
            longitude,
        });
        ModeSDecoder {
            aircraft: BTreeMap::new(),
            receiver,
            reference: receiver,
            report: ReadReport::default(),
        }
    }

    /// One frame (7 or 14 bytes) received at Unix time `t`.
    pub(crate) fn frame(&mut self, t: f64, bytes: &[u8]) -> Decoded {
        let Ok(mut message) = Message::try_from(bytes) else {
            self.report.count(Problem::Undecodable);
            return Decoded::Nothing;
        };
        let (me, icao) = match &mut message.df {
            DF::ExtendedSquitterADSB(adsb) => (&mut adsb.message, adsb.icao24),
            DF::ExtendedSquitterTisB { cf, .. } => (&mut cf.me, cf.aa),
            _ => {
                self.report.count(Problem::NotPosition);
                return Decoded::Nothing;
            }
        };
        let is_position = matches!(me, ME::BDS05 { .. } | ME::BDS06 { .. });
        if is_position {
            decode_position(me, t, &icao, &mut self.aircraft, &mut self.reference, &None);
        }
        let fix = match me {
            ME::BDS05 { inner, .. } => {
                let position = match (inner.latitude, inner.longitude) {
                    (Some(lat), Some(lon)) => Some((lat, lon)),
                    _ => self.receiver.and_then(|r| {
                        airborne_position_with_reference(inner, r.latitude, r.longitude)
                            .map(|p| (p.latitude, p.longitude))
                    }),
                };
                let source = match inner.source {
                    Source::Barometric => AltitudeSource::Barometric,
                    Source::Gnss => AltitudeSource::Gnss,
                };
                position.map(|(lat, lon)| {
                    (lat, lon, inner.alt.map(|ft| (f64::from(ft) * FOOT, source)))
                })
            }
            ME::BDS06 { inner, .. } => inner
                .latitude
                .zip(inner.longitude)
                .map(|(lat, lon)| (lat, lon, None)),
            ME::BDS08 { inner, .. } => {
                self.report.count(Problem::NotPosition);
                return Decoded::Callsign(icao.0, inner.callsign.clone());
            }
            _ => None,
        };
        match fix {
            Some((lat, lon, altitude)) => Decoded::Fix(AircraftFix {
                icao24: icao.0,
                t,
                lat,
                lon,
                altitude,
            }),
            None => {
                let problem = if is_position {
                    Problem::PositionUnresolved
                } else {
                    Problem::NotPosition
                };
                self.report.count(problem);
                Decoded::Nothing
            }
        }
    }
}

/// Frames into tracks: a decoder and the tracks it builds (the batch readers' use).
pub(crate) struct DecodeToTracks {
    pub(crate) decoder: ModeSDecoder,
    tracks: super::AircraftTracks,
}

impl DecodeToTracks {
    pub(crate) fn new(reference: Option<(f64, f64)>) -> Self {
        DecodeToTracks {
            decoder: ModeSDecoder::new(reference),
            tracks: super::AircraftTracks::default(),
        }
    }

    /// One frame received at `t`.
    pub(crate) fn frame(&mut self, t: f64, bytes: &[u8]) {
        match self.decoder.frame(t, bytes) {
            Decoded::Fix(fix) => self.tracks.add(fix, &mut self.decoder.report),
            Decoded::Callsign(icao, c) => self.tracks.callsign(icao, &c),
            Decoded::Nothing => {}
        }
    }

    /// The tracks and the counts.
    pub(crate) fn finish(self) -> (Vec<crate::geodetic_rows::GeodeticTrack>, ReadReport) {
        (self.tracks.finish(), self.decoder.report)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hex(s: &str) -> Vec<u8> {
        crate::adsb::frame_from_hex(s).unwrap()
    }

    /// The worked example of Sun, *The 1090 MHz Riddle* (2nd ed., ch. "Airborne position"):
    /// even frame 8D40621D58C382D690C8AC2863A7 at t = 1457996402, odd frame
    /// 8D40621D58C386435CC412692AD6 at t = 1457996400 decode globally to
    /// lat 52.25720°, lon 3.91937°, altitude 38,000 ft.
    #[test]
    fn published_airborne_pair_decodes_to_its_position() {
        let mut d = DecodeToTracks::new(None);
        d.frame(1_457_996_400.0, &hex("8D40621D58C386435CC412692AD6"));
        d.frame(1_457_996_402.0, &hex("8D40621D58C382D690C8AC2863A7"));
        let (tracks, report) = d.finish();
        assert_eq!(report.skipped.get(&Problem::PositionUnresolved), Some(&1));
        assert_eq!(report.used, 1);
        let (lat, lon, alt) = tracks[0].rows[0].position.unwrap();
        assert!((lat - 52.25720).abs() < 1e-5, "{lat}");
        assert!((lon - 3.91937).abs() < 1e-5, "{lon}");
        assert!((alt.unwrap() - 38_000.0 * FOOT).abs() < 1e-9);
        assert_eq!(tracks[0].id, "40621d");
    }

    /// The book's local-decoding example: the even frame alone with reference
    /// (52.258°, 3.918°) gives the same position.
    #[test]
    fn published_frame_decodes_locally_against_a_reference() {
        let mut d = DecodeToTracks::new(Some((52.258, 3.918)));
        d.frame(0.0, &hex("8D40621D58C382D690C8AC2863A7"));
        let (tracks, report) = d.finish();
        assert_eq!(report.used, 1);
        let (lat, lon, _) = tracks[0].rows[0].position.unwrap();
        assert!(
            (lat - 52.25720).abs() < 1e-5 && (lon - 3.91937).abs() < 1e-5,
            "{lat} {lon}"
        );
    }

    /// pyModeS's test pair (tests/test_adsb.py): 8D40058B58C901375147EFD09357 and
    /// 8D40058B58C904A87F402D3B8C59 → (49.81755, 6.08442); the identification frame
    /// 8D4840D6202CC371C32CE0576098 (the book's example) → callsign KLM1023; a frame with a
    /// broken parity is counted as undecodable.
    #[test]
    fn second_published_pair_identification_and_parity() {
        let mut d = DecodeToTracks::new(None);
        d.frame(0.0, &hex("8D40058B58C901375147EFD09357"));
        d.frame(1.0, &hex("8D40058B58C904A87F402D3B8C59"));
        d.frame(2.0, &hex("8D4840D6202CC371C32CE0576098"));
        d.frame(3.0, &hex("8D4840D6202CC371C32CE0576099"));
        let (tracks, report) = d.finish();
        let (lat, lon, _) = tracks[0].rows[0].position.unwrap();
        assert!(
            (lat - 49.81755).abs() < 1e-5 && (lon - 6.08442).abs() < 1e-5,
            "{lat} {lon}"
        );
        assert_eq!(report.skipped.get(&Problem::Undecodable), Some(&1));
        assert_eq!(report.skipped.get(&Problem::NotPosition), Some(&1));
        assert_eq!(tracks.len(), 1, "the KLM1023 aircraft has no position");
    }
}
