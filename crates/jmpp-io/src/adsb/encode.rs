//! ADS-B airborne positions encoded as Mode S frames (DF 17, type code 11: barometric
//! altitude, 25 ft steps), with CPR latitude and longitude (Sun, *The 1090 MHz Riddle*, 2nd
//! ed., ch. "Airborne position"; ICAO Doc 9871): for tests, benchmarks and tools that make
//! recordings. The decoder's round trip is checked in the tests.

use std::f64::consts::PI;

/// Latitude zones per hemisphere quarter (NZ).
const NZ: f64 = 15.0;

/// The number of longitude zones at latitude `lat` (degrees).
fn nl(lat: f64) -> f64 {
    let lat = lat.abs();
    if lat < 1e-9 {
        return 59.0;
    }
    if (lat - 87.0).abs() < 1e-9 {
        return 2.0;
    }
    if lat > 87.0 {
        return 1.0;
    }
    let a = 1.0 - (PI / (2.0 * NZ)).cos();
    let b = (PI / 180.0 * lat).cos().powi(2);
    (2.0 * PI / (1.0 - a / b).acos()).floor()
}

/// CPR-encoded (latitude, longitude), 17 bits each, of frame parity `odd`.
pub fn cpr_encode(lat: f64, lon: f64, odd: bool) -> (u32, u32) {
    let i = if odd { 1.0 } else { 0.0 };
    let scale = 131_072.0; // 2^17
    let dlat = 360.0 / (4.0 * NZ - i);
    let yz = (scale * lat.rem_euclid(dlat) / dlat + 0.5).floor();
    let rlat = dlat * (yz / scale + (lat / dlat).floor());
    let dlon = 360.0 / (nl(rlat) - i).max(1.0);
    let xz = (scale * lon.rem_euclid(dlon) / dlon + 0.5).floor();
    ((yz as u32) & 0x1_ffff, (xz as u32) & 0x1_ffff)
}

/// A DF 17 airborne position frame of aircraft `icao` at (`lat`, `lon`) degrees and
/// barometric altitude `alt_ft` (−1000 to 50,175 ft), CPR parity `odd`, with its CRC.
pub fn airborne_position_frame(icao: u32, lat: f64, lon: f64, alt_ft: f64, odd: bool) -> [u8; 14] {
    let (yz, xz) = cpr_encode(lat, lon, odd);
    // 12-bit altitude: N = (alt + 1000) / 25 in 11 bits, with the Q bit (1) inserted as the
    // 8th bit from the left.
    let n = (((alt_ft + 1000.0) / 25.0).round().clamp(0.0, 2047.0)) as u64;
    let alt = ((n >> 4) << 5) | (1 << 4) | (n & 0xf);
    let tc = 11u64;
    let me: u64 =
        (tc << 51) | (alt << 36) | (u64::from(odd) << 34) | (u64::from(yz) << 17) | u64::from(xz);
    let mut frame = [0u8; 14];
    frame[0] = (17 << 3) | 5;
    frame[1..4].copy_from_slice(&(icao & 0xff_ffff).to_be_bytes()[1..]);
    frame[4..11].copy_from_slice(&me.to_be_bytes()[1..]);
    let crc = rs1090::decode::crc::modes_checksum(&frame, 112).expect("14 bytes");
    frame[11..14].copy_from_slice(&crc.to_be_bytes()[1..]);
    frame
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::adsb::mode_s::DecodeToTracks;

    /// The book's example position encodes to the book's frames' CPR fields.
    #[test]
    fn the_books_position_encodes_to_its_cpr_fields() {
        // Even frame 8D40621D58C382D690C8AC2863A7: lat-cpr 93000, lon-cpr 51372.
        let (yz, xz) = cpr_encode(52.2572021484375, 3.91937255859375, false);
        assert!(
            (yz as i64 - 93000).abs() <= 1 && (xz as i64 - 51372).abs() <= 1,
            "{yz} {xz}"
        );
    }

    /// Pairs of frames decode back to their positions (within CPR's 5 m resolution) and
    /// altitudes, across latitudes and both hemispheres.
    #[test]
    fn frames_decode_back_to_their_positions() {
        for (k, (lat, lon)) in [(52.25, 3.9), (-33.9, 151.2), (64.1, -21.9), (0.5, -0.5)]
            .into_iter()
            .enumerate()
        {
            let mut d = DecodeToTracks::new(None);
            let icao = 0x400000 + k as u32;
            d.frame(
                0.0,
                &airborne_position_frame(icao, lat, lon, 35_000.0, false),
            );
            d.frame(
                1.0,
                &airborne_position_frame(icao, lat + 1e-4, lon, 35_000.0, true),
            );
            let (tracks, report) = d.finish();
            assert_eq!(report.used, 1, "{report:?}");
            let (la, lo, alt) = tracks[0].rows[0].position.unwrap();
            assert!(
                (la - (lat + 1e-4)).abs() < 1e-4 && (lo - lon).abs() < 1e-4,
                "{la} {lo}"
            );
            assert!((alt.unwrap() - 35_000.0 * crate::adsb::FOOT).abs() < 1e-6);
        }
    }

    /// A receiver 300 NM from the aircraft: local decoding against it would land a whole
    /// latitude zone off (about 360 NM) and look plausible. Lone frames of an aircraft never
    /// placed give nothing; pairs decode globally; every position given is right to CPR's
    /// resolution, and a corrupt-looking jump is counted as an impossible speed.
    #[test]
    fn a_receiver_300_nm_away_decodes_nothing_wrong() {
        let reference = (52.0, 4.0);
        let mut d = DecodeToTracks::new(Some(reference));
        // Aircraft A: 300 NM north of the receiver, flying east at 250 m/s, both parities.
        let truth = |t: f64| {
            (
                57.0,
                4.0 + 250.0 * t / (111_320.0 * 57f64.to_radians().cos()),
            )
        };
        // Aircraft B: 300 NM north too, even frames only (never a pair).
        for k in 0..120 {
            let t = 0.5 * k as f64;
            let (lat, lon) = truth(t);
            d.frame(
                t,
                &airborne_position_frame(0xA00001, lat, lon, 36_000.0, k % 2 == 1),
            );
            d.frame(
                t,
                &airborne_position_frame(0xB00002, 57.0, 5.0, 36_000.0, false),
            );
        }
        // A corrupt frame's position (valid parity, 2° off) between good ones.
        let (lat, lon) = truth(60.0);
        d.frame(
            60.0,
            &airborne_position_frame(0xA00001, lat + 2.0, lon, 36_000.0, true),
        );
        let (tracks, report) = d.finish();
        assert_eq!(
            tracks.len(),
            1,
            "only the aircraft heard in pairs is placed"
        );
        let rows = &tracks[0].rows;
        assert!(rows.len() >= 118, "{} positions of 120 frames", rows.len());
        for r in rows {
            let (la, lo, _) = r.position.unwrap();
            let (tl, tn) = truth(r.t);
            let err = crate::adsb::mode_s::distance_m((la, lo), (tl, tn));
            assert!(err < 20.0, "{err} m off at t = {}", r.t);
        }
        assert!(report.skipped[&crate::error::Problem::PositionUnresolved] >= 120);
        let jumps = report
            .skipped
            .get(&crate::error::Problem::ImpossibleSpeed)
            .copied();
        let rejected_by_rs1090 = report.skipped[&crate::error::Problem::PositionUnresolved] > 121;
        assert!(jumps == Some(1) || rejected_by_rs1090, "{report:?}");
    }
}
