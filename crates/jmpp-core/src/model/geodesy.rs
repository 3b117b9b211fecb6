//! WGS-84 geodetic coordinates and a local East-North-Up (ENU) frame.
//!
//! Geodetic `(φ, λ, h)` → Earth-centred Earth-fixed (ECEF) by the closed form
//! `X = (N + h) cos φ cos λ`, `Y = (N + h) cos φ sin λ`, `Z = (N (1 − e²) + h) sin φ` with
//! `N = a / √(1 − e² sin² φ)`; ECEF → geodetic by Bowring's method iterated to convergence
//! (a few iterations reach 10⁻¹² rad for any height on or near the Earth); ECEF ↔ ENU by the
//! rotation about the origin (e.g. Hofmann-Wellenhof, Lichtenegger & Wasle, *GNSS*, 2008,
//! sec. 10.2). Constants are the WGS-84 defining parameters (NIMA TR8350.2).

use serde::{Deserialize, Serialize};

/// WGS-84 semi-major axis a (m).
pub const WGS84_A: f64 = 6_378_137.0;
/// WGS-84 flattening f.
pub const WGS84_F: f64 = 1.0 / 298.257_223_563;
/// First eccentricity squared e² = f (2 − f).
pub const WGS84_E2: f64 = WGS84_F * (2.0 - WGS84_F);
/// Semi-minor axis b = a (1 − f) (m).
pub const WGS84_B: f64 = WGS84_A * (1.0 - WGS84_F);

/// A WGS-84 position: latitude and longitude in degrees, height above the ellipsoid in m.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Geodetic {
    /// Latitude (deg, north positive).
    pub lat: f64,
    /// Longitude (deg, east positive).
    pub lon: f64,
    /// Height (m).
    pub alt: f64,
}

/// The centre of a set of positions on the sphere: the direction of the mean of their unit
/// vectors, as latitude and longitude (degrees), height 0; `None` for no positions or
/// positions that cancel out (antipodes). Unlike the mean of latitudes and longitudes it does
/// not break across the antimeridian. It depends on the positions alone, so a frame about it is
/// the same whatever else is read with them.
pub fn centre_of(positions: impl Iterator<Item = (f64, f64)>) -> Option<Geodetic> {
    let mut s = [0.0f64; 3];
    for (lat, lon) in positions {
        let (sp, cp) = lat.to_radians().sin_cos();
        let (sl, cl) = lon.to_radians().sin_cos();
        s[0] += cp * cl;
        s[1] += cp * sl;
        s[2] += sp;
    }
    let n = (s[0] * s[0] + s[1] * s[1] + s[2] * s[2]).sqrt();
    (n > 1e-9).then(|| Geodetic {
        lat: (s[2] / n).clamp(-1.0, 1.0).asin().to_degrees(),
        lon: s[1].atan2(s[0]).to_degrees(),
        alt: 0.0,
    })
}

/// Geodetic to ECEF (m).
pub fn geodetic_to_ecef(p: &Geodetic) -> [f64; 3] {
    let (phi, lam) = (p.lat.to_radians(), p.lon.to_radians());
    let (sp, cp) = phi.sin_cos();
    let n = WGS84_A / (1.0 - WGS84_E2 * sp * sp).sqrt();
    [
        (n + p.alt) * cp * lam.cos(),
        (n + p.alt) * cp * lam.sin(),
        (n * (1.0 - WGS84_E2) + p.alt) * sp,
    ]
}

/// ECEF (m) to geodetic, by Bowring's iteration.
pub fn ecef_to_geodetic(x: &[f64; 3]) -> Geodetic {
    let p = x[0].hypot(x[1]);
    let lon = x[1].atan2(x[0]);
    let ep2 = WGS84_E2 / (1.0 - WGS84_E2);
    // Bowring's start: parametric latitude from the ratio of axes.
    let mut beta = (x[2] * WGS84_A).atan2(p * WGS84_B);
    let mut phi = 0.0;
    for _ in 0..10 {
        let (sb, cb) = beta.sin_cos();
        let next =
            (x[2] + ep2 * WGS84_B * sb * sb * sb).atan2(p - WGS84_E2 * WGS84_A * cb * cb * cb);
        let done = (next - phi).abs() < 1e-14;
        phi = next;
        beta = ((1.0 - WGS84_F) * phi.sin()).atan2(phi.cos());
        if done {
            break;
        }
    }
    let (sp, cp) = phi.sin_cos();
    let n = WGS84_A / (1.0 - WGS84_E2 * sp * sp).sqrt();
    // Height from whichever of p and z is better conditioned.
    let alt = if cp.abs() > 1e-3 {
        p / cp - n
    } else {
        x[2] / sp - n * (1.0 - WGS84_E2)
    };
    Geodetic {
        lat: phi.to_degrees(),
        lon: lon.to_degrees(),
        alt,
    }
}

/// A local East-North-Up frame about an origin on or near the ellipsoid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EnuFrame {
    /// The origin.
    pub origin: Geodetic,
    origin_ecef: [f64; 3],
    /// Rows: east, north, up unit vectors in ECEF.
    rotation: [[f64; 3]; 3],
}

impl EnuFrame {
    /// The frame about `origin`.
    pub fn new(origin: Geodetic) -> Self {
        let (sp, cp) = origin.lat.to_radians().sin_cos();
        let (sl, cl) = origin.lon.to_radians().sin_cos();
        EnuFrame {
            origin,
            origin_ecef: geodetic_to_ecef(&origin),
            rotation: [
                [-sl, cl, 0.0],
                [-sp * cl, -sp * sl, cp],
                [cp * cl, cp * sl, sp],
            ],
        }
    }

    /// East, north, up (m) of a geodetic position.
    pub fn to_enu(&self, p: &Geodetic) -> [f64; 3] {
        let x = geodetic_to_ecef(p);
        let d = [
            x[0] - self.origin_ecef[0],
            x[1] - self.origin_ecef[1],
            x[2] - self.origin_ecef[2],
        ];
        self.rotation
            .map(|r| r[0] * d[0] + r[1] * d[1] + r[2] * d[2])
    }

    /// The change from this frame's coordinates to `to`'s: ENU is an affine image of ECEF,
    /// so the change is exact, a rotation and an offset (no geodetic round trip).
    pub fn change_to(&self, to: &EnuFrame) -> FrameChange {
        // p_to = R_to (R_fromᵀ p + o_from − o_to).
        let rotation = std::array::from_fn(|i| {
            std::array::from_fn(|j| {
                (0..3)
                    .map(|k| to.rotation[i][k] * self.rotation[j][k])
                    .sum()
            })
        });
        let d: [f64; 3] = std::array::from_fn(|k| self.origin_ecef[k] - to.origin_ecef[k]);
        let offset = to.rotation.map(|r| r[0] * d[0] + r[1] * d[1] + r[2] * d[2]);
        FrameChange { rotation, offset }
    }

    /// The geodetic position of an ENU point.
    pub fn to_geodetic(&self, enu: &[f64; 3]) -> Geodetic {
        let r = &self.rotation;
        let x: [f64; 3] = std::array::from_fn(|i| {
            self.origin_ecef[i] + r[0][i] * enu[0] + r[1][i] * enu[1] + r[2][i] * enu[2]
        });
        ecef_to_geodetic(&x)
    }
}

/// The exact change between two ENU frames ([`EnuFrame::change_to`]): `p' = R p + o` for
/// positions, `v' = R v` for velocities.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FrameChange {
    /// Rotation R (row-major).
    pub rotation: [[f64; 3]; 3],
    /// Offset o (m): the source frame's origin in the target frame.
    pub offset: [f64; 3],
}

impl FrameChange {
    /// A position in the target frame.
    pub fn position(&self, p: &[f64; 3]) -> [f64; 3] {
        let v = self.direction(p);
        std::array::from_fn(|i| v[i] + self.offset[i])
    }

    /// A direction (velocity, displacement) in the target frame.
    pub fn direction(&self, v: &[f64; 3]) -> [f64; 3] {
        self.rotation
            .map(|r| r[0] * v[0] + r[1] * v[1] + r[2] * v[2])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Published values: the equator–Greenwich point is (a, 0, 0); the north pole is
    /// (0, 0, b) with b = 6 356 752.3142 m (NIMA TR8350.2, table 3.1); and the ECEF position
    /// of a point at 45° N, 45° E, 0 m follows from N(45°) = a / √(1 − e²/2).
    #[test]
    fn matches_reference_coordinates() {
        let eq = geodetic_to_ecef(&Geodetic {
            lat: 0.0,
            lon: 0.0,
            alt: 0.0,
        });
        assert!((eq[0] - 6_378_137.0).abs() < 1e-6 && eq[1].abs() < 1e-6 && eq[2].abs() < 1e-6);
        let pole = geodetic_to_ecef(&Geodetic {
            lat: 90.0,
            lon: 0.0,
            alt: 0.0,
        });
        assert!((pole[2] - 6_356_752.314_2).abs() < 1e-4, "{pole:?}");
        let p = geodetic_to_ecef(&Geodetic {
            lat: 45.0,
            lon: 45.0,
            alt: 1000.0,
        });
        // N(45°) = 6 388 838.2901 m: X = Y = (N + h)/2, Z = (N (1 − e²) + h)/√2.
        assert!((p[0] - 3_194_919.145_0).abs() < 1e-3, "{p:?}");
        assert!((p[1] - 3_194_919.145_0).abs() < 1e-3);
        assert!((p[2] - 4_488_055.515_8).abs() < 1e-3, "{p:?}");
    }

    /// Geodetic → ENU → geodetic returns within 1 mm (and 1e-9° ≈ 0.1 mm) for points from the
    /// ground to airliner heights, tens to hundreds of km from the origin, at several
    /// latitudes including near a pole.
    /// A point and a velocity carried from one frame to another, 3,000 km apart, by the
    /// change agree with the geodetic round trip and with the difference of two positions.
    #[test]
    fn frame_change_matches_the_geodetic_round_trip() {
        let from = EnuFrame::new(Geodetic {
            lat: 52.0,
            lon: 4.0,
            alt: 0.0,
        });
        let to = EnuFrame::new(Geodetic {
            lat: 40.0,
            lon: 35.0,
            alt: 0.0,
        });
        let change = from.change_to(&to);
        let p = [1_200.0, -3_400.0, 9_000.0];
        let v = [150.0, -40.0, 5.0];
        let moved = change.position(&p);
        let via = to.to_enu(&from.to_geodetic(&p));
        for i in 0..3 {
            assert!((moved[i] - via[i]).abs() < 1e-6, "{moved:?} {via:?}");
        }
        // A velocity is the difference of two positions a second apart.
        let later = change.position(&std::array::from_fn(|i| p[i] + v[i]));
        let w = change.direction(&v);
        for i in 0..3 {
            assert!((later[i] - moved[i] - w[i]).abs() < 1e-6);
        }
        // The rotation is orthonormal, and a frame's change to itself is the identity.
        let r = change.rotation;
        for i in 0..3 {
            for j in 0..3 {
                let dot: f64 = (0..3).map(|k| r[i][k] * r[j][k]).sum();
                assert!((dot - f64::from(u8::from(i == j))).abs() < 1e-12);
            }
        }
        let same = from.change_to(&from);
        assert!(same.offset.iter().all(|o| o.abs() < 1e-9));
    }

    #[test]
    fn round_trip_within_a_millimetre() {
        for &(lat0, lon0) in &[(48.0, 2.5), (-33.9, 151.2), (40.67, -74.14), (89.5, 10.0)] {
            let frame = EnuFrame::new(Geodetic {
                lat: lat0,
                lon: lon0,
                alt: 100.0,
            });
            for &(dlat, dlon, alt) in &[
                (0.0, 0.0, 0.0),
                (0.3, -0.2, 11_000.0),
                (-1.5, 2.0, 500.0),
                (0.01, 0.01, -50.0),
            ] {
                let p = Geodetic {
                    lat: lat0 + dlat,
                    lon: lon0 + dlon,
                    alt,
                };
                let enu = frame.to_enu(&p);
                let back = frame.to_geodetic(&enu);
                let again = frame.to_enu(&back);
                let d = (0..3)
                    .map(|i| (again[i] - enu[i]).powi(2))
                    .sum::<f64>()
                    .sqrt();
                assert!(d < 1e-3, "{p:?}: {d} m");
                assert!((back.lat - p.lat).abs() < 1e-9 && (back.lon - p.lon).abs() < 1e-9);
                assert!((back.alt - p.alt).abs() < 1e-3);
            }
        }
    }

    /// Near the origin the frame is the tangent plane: 1 km east is x ≈ 1000, 1° of latitude
    /// north is about 111 km, straight up is z.
    #[test]
    fn axes_point_east_north_up() {
        let o = Geodetic {
            lat: 47.0,
            lon: 8.0,
            alt: 0.0,
        };
        let frame = EnuFrame::new(o);
        let up = frame.to_enu(&Geodetic { alt: 100.0, ..o });
        assert!(up[0].abs() < 1e-6 && up[1].abs() < 1e-6 && (up[2] - 100.0).abs() < 1e-6);
        let north = frame.to_enu(&Geodetic { lat: 48.0, ..o });
        assert!(
            north[0].abs() < 1e-6 && (north[1] - 111_200.0).abs() < 200.0,
            "{north:?}"
        );
        let east = frame.to_enu(&Geodetic { lon: 8.01, ..o });
        assert!(east[0] > 700.0 && east[1].abs() < 1.0, "{east:?}");
    }
}
