//! Mode S frames to aircraft positions with `rs1090`: the frame is decoded
//! (`rs1090::decode::Message`, which checks the parity), and airborne and surface positions of
//! ADS-B (DF 17) and TIS-B (DF 18) extended squitters are resolved by
//! `rs1090::decode::cpr::decode_position`: globally from an even/odd pair less than 30 s
//! apart, else locally against the aircraft's last position (both refused above 1200 km/h
//! from the last position). Failing both, an airborne position is resolved locally against the
//! receiver reference only where that is valid. Local decoding always lands within half a zone
//! (180 NM) of its reference, and is right only if the aircraft is within that half zone: a
//! frame of an aircraft 300 NM from the receiver decodes a whole zone (about 360 NM) off, 60 NM
//! on the other side, and looks plausible. So the receiver is used when the aircraft's last
//! known position, moved at [`MAX_SPEED`] for the time since, is still within
//! [`LOCAL_VALIDITY`] of it; or, for an aircraft not yet placed, when the result lies within
//! [`LONE_FRAME_RANGE`] (30 NM) of the receiver, since a wrong zone would then put the aircraft
//! at least 330 NM away, beyond the radio horizon of a receiver near the ground for aircraft
//! up to FL450 (297 NM with refraction, receiver at 300 m). Other lone frames are not decoded
//! (`position_unresolved`). Surface positions are resolved against the
//! receiver by `rs1090` (valid within 45 NM). A position that implies more than [`MAX_SPEED`]
//! from the aircraft's last one is rejected and counted (`impossible_speed`). Identification
//! messages give the callsign.

use super::{AircraftFix, AltitudeSource, FOOT};
use crate::error::Problem;
use crate::read_report::ReadReport;
use rs1090::decode::bds::bds05::Source;
use rs1090::decode::cpr::{
    airborne_position_with_reference, decode_position, AircraftState, Position,
};
use rs1090::decode::{adsb::ME, Message, DF, ICAO};
use std::collections::{BTreeMap, HashMap};

/// Seconds without a position message after which an aircraft's CPR state is forgotten.
const FORGET_AFTER: f64 = 60.0;

/// The fastest an aircraft is taken to move (m/s): 1200 km/h, `rs1090`'s own bound.
pub const MAX_SPEED: f64 = 1200.0 / 3.6;

/// How far from its reference local CPR decoding of an airborne position is valid (m): half a
/// latitude zone, 180 NM.
pub const LOCAL_VALIDITY: f64 = 180.0 * 1852.0;

/// How close to the receiver a lone frame's receiver-local position must be to be trusted (m):
/// 30 NM (see the module documentation).
pub const LONE_FRAME_RANGE: f64 = 30.0 * 1852.0;

/// Great-circle distance (m) between two WGS-84 points in degrees, on the mean sphere
/// (haversine; the CPR bounds it is compared with are far coarser than its 0.5 % error).
pub(crate) fn distance_m(a: (f64, f64), b: (f64, f64)) -> f64 {
    const R: f64 = 6_371_008.8;
    let (p1, p2) = (a.0.to_radians(), b.0.to_radians());
    let dp = p2 - p1;
    let dl = (b.1 - a.1).to_radians();
    let h = (dp / 2.0).sin().powi(2) + p1.cos() * p2.cos() * (dl / 2.0).sin().powi(2);
    2.0 * R * h.sqrt().min(1.0).asin()
}

/// What was last heard of one aircraft.
#[derive(Clone, Copy, Debug)]
struct Heard {
    /// Time of its last position message, for [`ModeSDecoder::forget_silent`].
    message: f64,
    /// Its last accepted fix: time, latitude, longitude (degrees), for the speed check and
    /// the validity of receiver-local decoding.
    fix: Option<(f64, f64, f64)>,
}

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
    /// What was last heard of each aircraft sending positions.
    heard: HashMap<u32, Heard>,
    /// When the silent aircraft are next forgotten.
    next_forget: f64,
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
            heard: HashMap::new(),
            next_forget: f64::NEG_INFINITY,
            receiver,
            reference: receiver,
            report: ReadReport::default(),
        }
    }

    /// One frame (7 or 14 bytes) received at Unix time `t`.
    pub(crate) fn frame(&mut self, t: f64, bytes: &[u8]) -> Decoded {
        if let Some((icao, mut me)) = airborne_position(bytes) {
            return self.message(t, icao, &mut me);
        }
        let Ok(mut message) = Message::try_from(bytes) else {
            self.report.count(Problem::Undecodable);
            return Decoded::Nothing;
        };
        let crc = message.crc;
        let (me, icao) = match &mut message.df {
            DF::ExtendedSquitterADSB(adsb) => (&mut adsb.message, adsb.icao24),
            // rs1090 checks the parity of DF 17 only; a DF 18 frame's parity field has no
            // address in it either, so anything but 0 is a corrupt frame (random bytes would
            // otherwise give TIS-B positions of random addresses).
            DF::ExtendedSquitterTisB { .. } if crc != 0 => {
                self.report.count(Problem::Undecodable);
                return Decoded::Nothing;
            }
            DF::ExtendedSquitterTisB { cf, .. } => (&mut cf.me, cf.aa),
            _ => {
                self.report.count(Problem::NotPosition);
                return Decoded::Nothing;
            }
        };
        self.message(t, icao, me)
    }

    /// Every [`FORGET_AFTER`] seconds, forget the CPR state of aircraft without a position
    /// message for that long, so that a feed that runs for days (or one full of corrupt
    /// frames) holds the aircraft of the last minute, not every one ever heard. A forgotten
    /// aircraft that comes back needs a new even/odd pair (or the reference), as it would
    /// after 10 s anyway.
    fn forget_silent(&mut self, t: f64) {
        if t < self.next_forget {
            return;
        }
        self.next_forget = t + FORGET_AFTER;
        let heard = &mut self.heard;
        heard.retain(|_, h| t - h.message <= FORGET_AFTER);
        self.aircraft.retain(|icao, _| heard.contains_key(&icao.0));
    }

    /// An extended squitter's message field, decoded.
    fn message(&mut self, t: f64, icao: ICAO, me: &mut ME) -> Decoded {
        let is_position = matches!(me, ME::BDS05 { .. } | ME::BDS06 { .. });
        let mut last_fix = None;
        if is_position {
            self.forget_silent(t);
            let heard = self.heard.entry(icao.0).or_insert(Heard {
                message: t,
                fix: None,
            });
            heard.message = t;
            last_fix = heard.fix;
            decode_position(me, t, &icao, &mut self.aircraft, &mut self.reference, &None);
        }
        // Decoding against the receiver is valid for an aircraft whose last fix, moved at
        // MAX_SPEED since, cannot have left LOCAL_VALIDITY of it; for one never placed, only
        // within LONE_FRAME_RANGE (the module documentation gives why).
        let receiver_local_is_valid = |r: &Position, p: (f64, f64)| match last_fix {
            Some((t0, lat, lon)) => {
                distance_m((r.latitude, r.longitude), (lat, lon)) + MAX_SPEED * (t - t0).abs()
                    < LOCAL_VALIDITY
            }
            None => distance_m((r.latitude, r.longitude), p) <= LONE_FRAME_RANGE,
        };
        let fix = match me {
            ME::BDS05 { inner, .. } => {
                let position = match (inner.latitude, inner.longitude) {
                    (Some(lat), Some(lon)) => Some((lat, lon)),
                    _ => self.receiver.and_then(|r| {
                        let p = airborne_position_with_reference(inner, r.latitude, r.longitude)?;
                        let p = (p.latitude, p.longitude);
                        receiver_local_is_valid(&r, p).then_some(p)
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
        if let Some((lat, lon, _)) = fix {
            if let Some((t0, lat0, lon0)) = last_fix {
                let dt = (t - t0).abs();
                // CPR's resolution (about 5 m airborne) is allowed for besides the speed.
                if distance_m((lat0, lon0), (lat, lon)) > MAX_SPEED * dt + 50.0 {
                    self.report.count(Problem::ImpossibleSpeed);
                    return Decoded::Nothing;
                }
            }
            if let Some(h) = self.heard.get_mut(&icao.0) {
                h.fix = Some((t, lat, lon));
            }
        }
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

/// The most common frame, an ADS-B airborne position with barometric altitude in 25 ft steps
/// (DF 17, type codes 9–18, Q bit set), parsed by hand into the `rs1090` message it decodes
/// to: `rs1090`'s general decoder reads bit by bit and took 85% of the time of a Beast
/// recording's ingest (`jmpp bench ingest`); this reads the fixed fields with shifts. The
/// parity is checked with `rs1090`'s CRC; everything else (other type codes, Gillham
/// altitudes, DF 18) goes through the general decoder, and CPR decoding is `rs1090`'s either
/// way. A test checks that both give the same message.
fn airborne_position(bytes: &[u8]) -> Option<(ICAO, ME)> {
    use rs1090::decode::bds::bds05::{AirbornePosition, SurveillanceStatus};
    use rs1090::decode::cpr::CPRFormat;
    if bytes.len() != 14 || bytes[0] >> 3 != 17 {
        return None;
    }
    let me = u64::from_be_bytes([
        0, bytes[4], bytes[5], bytes[6], bytes[7], bytes[8], bytes[9], bytes[10],
    ]);
    let tc = (me >> 51) as u8;
    let alt12 = ((me >> 36) & 0xfff) as u16;
    if !(9..=18).contains(&tc) || alt12 & 0x10 == 0 {
        return None;
    }
    if rs1090::decode::crc::modes_checksum(bytes, 112).ok()? != 0 {
        return None;
    }
    let n = ((alt12 & 0x0fe0) >> 1) | (alt12 & 0x000f);
    let inner = AirbornePosition {
        nuc_p: 18 - tc,
        ss: match (me >> 49) & 0b11 {
            0 => SurveillanceStatus::NoCondition,
            1 => SurveillanceStatus::PermanentAlert,
            2 => SurveillanceStatus::TemporaryAlert,
            _ => SurveillanceStatus::SPICondition,
        },
        saf_or_nicb: Some(((me >> 48) & 1) as u8),
        alt: Some(i32::from(n) * 25 - 1000),
        source: Source::Barometric,
        time_sync: (me >> 35) & 1 == 1,
        parity: if (me >> 34) & 1 == 1 {
            CPRFormat::Odd
        } else {
            CPRFormat::Even
        },
        lat_cpr: ((me >> 17) & 0x1_ffff) as u32,
        lon_cpr: (me & 0x1_ffff) as u32,
        latitude: None,
        longitude: None,
    };
    let icao = ICAO(u32::from_be_bytes([0, bytes[1], bytes[2], bytes[3]]));
    Some((icao, ME::BDS05 { tc, inner }))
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

    /// Pass the running counts of frames and positions on to `received` as they grow.
    pub(crate) fn counting(
        mut self,
        received: Option<std::sync::Arc<crate::received::Received>>,
    ) -> Self {
        self.tracks = super::AircraftTracks::counting(received);
        self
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
        self.tracks.tally(&self.decoder.report);
        (self.tracks.finish(), self.decoder.report)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn hex(s: &str) -> Vec<u8> {
        crate::adsb::frame_from_hex(s).unwrap()
    }

    /// The hand-parsed airborne position is the message the general decoder gives, for
    /// every type code, surveillance status, parity and altitude it handles.
    #[test]
    fn the_fast_airborne_position_equals_the_general_decoder() {
        let mut checked = 0;
        for (k, alt) in [-1000.0, 0.0, 12_325.0, 35_000.0, 50_150.0]
            .into_iter()
            .enumerate()
        {
            for odd in [false, true] {
                let mut frame = crate::adsb::encode::airborne_position_frame(
                    0xa0_0000 + k as u32,
                    52.3 - k as f64,
                    4.9 + k as f64,
                    alt,
                    odd,
                );
                for tc in 9..=18u8 {
                    for ss in 0..4u8 {
                        frame[4] = (tc << 3) | (ss << 1) | (frame[4] & 1);
                        frame[11..].fill(0);
                        let crc = rs1090::decode::crc::modes_checksum(&frame, 112).unwrap();
                        frame[11..].copy_from_slice(&crc.to_be_bytes()[1..]);
                        let (icao, fast) = airborne_position(&frame).expect("a fast frame");
                        let general = Message::try_from(&frame[..]).unwrap();
                        let DF::ExtendedSquitterADSB(adsb) = general.df else {
                            panic!("DF 17")
                        };
                        assert_eq!(icao, adsb.icao24);
                        assert_eq!(format!("{fast:?}"), format!("{:?}", adsb.message));
                        checked += 1;
                    }
                }
            }
        }
        assert_eq!(checked, 400);
        // A broken parity is left to the general decoder (which counts it undecodable).
        let mut frame = crate::adsb::encode::airborne_position_frame(1, 50.0, 5.0, 1000.0, false);
        frame[13] ^= 1;
        assert!(airborne_position(&frame).is_none());
    }

    /// A DF 18 (TIS-B) airborne position decodes with a good parity and is counted
    /// undecodable with a broken one (rs1090 checks DF 17's parity only): random bytes give
    /// no positions.
    #[test]
    fn a_tis_b_frame_with_a_broken_parity_gives_no_position() {
        let mut frame =
            crate::adsb::encode::airborne_position_frame(0x40621d, 52.25, 3.92, 38_000.0, false);
        frame[0] = 0x90; // DF 18, CF 0: ADS-B from a non-transponder device
        frame[11..].fill(0);
        let crc = rs1090::decode::crc::modes_checksum(&frame, 112).unwrap();
        frame[11..].copy_from_slice(&crc.to_be_bytes()[1..]);
        let mut d = DecodeToTracks::new(Some((52.258, 3.918)));
        d.frame(0.0, &frame);
        frame[13] ^= 1;
        d.frame(1.0, &frame);
        let (tracks, report) = d.finish();
        assert_eq!(report.used, 1);
        assert_eq!(tracks[0].rows.len(), 1);
        assert_eq!(report.skipped.get(&Problem::Undecodable), Some(&1));
        // Random long frames against a reference: none gives a position.
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let mut d = DecodeToTracks::new(Some((52.258, 3.918)));
        for k in 0..200_000 {
            let mut bytes = [0u8; 14];
            rng.fill(&mut bytes[..]);
            bytes[0] = (bytes[0] & 0x07) | [0x88, 0x90][k % 2]; // DF 17 or 18
            d.frame(k as f64 * 1e-3, &bytes);
        }
        let (tracks, report) = d.finish();
        assert_eq!(report.used, 0, "{:?}", report.skipped);
        assert!(tracks.is_empty());
    }

    /// An aircraft silent for a minute is forgotten; one still heard is kept.
    #[test]
    fn silent_aircraft_are_forgotten() {
        let mut d = ModeSDecoder::new(None);
        for (k, icao) in [0xa00001u32, 0xa00002].into_iter().enumerate() {
            let f = crate::adsb::encode::airborne_position_frame(
                icao,
                52.0,
                4.0 + k as f64,
                1000.0,
                false,
            );
            d.frame(0.0, &f);
        }
        assert_eq!(d.aircraft.len(), 2);
        let keep = crate::adsb::encode::airborne_position_frame(0xa00002, 52.0, 5.0, 1000.0, true);
        d.frame(50.0, &keep);
        d.frame(100.0, &keep);
        assert_eq!(d.aircraft.len(), 1);
        assert_eq!(d.heard.len(), 1);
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
