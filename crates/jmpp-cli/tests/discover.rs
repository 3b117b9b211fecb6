//! `jmpp profile --discover` end to end on a geodetic file written here: two kinds of mover
//! (slow and straight; fast and circling), labelled in a `label` column the discovery never
//! sees; the learned classes are saved and loaded back.

mod common;
use common::{jmpp, stdout_json};
use std::fmt::Write as _;

/// A deterministic pseudo-random normal (Box–Muller on a 64-bit LCG).
struct Noise(u64);
impl Noise {
    fn uniform(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        (-2.0 * self.uniform().ln()).sqrt() * (std::f64::consts::TAU * self.uniform()).cos()
    }
}

fn write_movers(path: &std::path::Path) {
    let mut text = String::from("track_id,t,lat,lon,alt_m,label\n");
    let mut noise = Noise(7);
    let metre_lat = 1.0 / 111_320.0;
    let metre_lon = metre_lat / 47f64.to_radians().cos();
    for k in 0..24 {
        let (label, speed, turn) = if k % 2 == 0 {
            ("ship", 5.0, 0.0)
        } else {
            ("plane", 60.0, 0.05)
        };
        let (mut x, mut y, mut heading) = (k as f64 * 500.0, 0.0, noise.uniform() * 6.0);
        for i in 0..400 {
            // Circling movers turn in bursts: 20 s of turn every 60 s.
            let turning = turn > 0.0 && (i % 60) < 20;
            heading += if turning { turn } else { 0.0 };
            x += speed * heading.cos();
            y += speed * heading.sin();
            let (e, n) = (x + 3.0 * noise.normal(), y + 3.0 * noise.normal());
            let _ = writeln!(
                text,
                "{label}{k},{i},{:.7},{:.7},{:.1},{label}",
                47.0 + n * metre_lat,
                8.0 + e * metre_lon,
                500.0 + 3.0 * noise.normal()
            );
        }
    }
    std::fs::write(path, text).unwrap();
}

#[test]
fn discovers_two_movers_and_saves_a_library_that_loads() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("movers.csv");
    write_movers(&data);
    let out = jmpp(
        &[
            "profile",
            data.to_str().unwrap(),
            "--discover",
            "--truth-column",
            "label",
            "--measurement-noise",
            "9",
            "--save-classes",
            "lib.json",
            "--map",
            "map.svg",
            "--scatter",
            "scatter.svg",
            "--format",
            "json",
        ],
        dir.path(),
    );
    let v = stdout_json(&out);
    assert_eq!(v["scored_tracks"], 24);
    assert!(v["purity"].as_f64().unwrap() >= 0.95, "{v}");
    assert!(v["ari"].as_f64().unwrap() >= 0.9, "{v}");
    let classes = v["classes"].as_array().unwrap();
    assert!(classes.len() >= 2);
    for c in classes {
        assert!(c["members"].as_object().unwrap().len() == 1, "{c}");
    }
    for svg in ["map.svg", "scatter.svg"] {
        assert!(std::fs::read_to_string(dir.path().join(svg))
            .unwrap()
            .contains("<svg"));
    }
    // The saved library classifies new data.
    let out = jmpp(
        &[
            "profile",
            data.to_str().unwrap(),
            "--classes",
            "lib.json",
            "--method",
            "jmpp",
            "--measurement-noise",
            "9",
            "--format",
            "json",
        ],
        dir.path(),
    );
    let v = stdout_json(&out);
    assert_eq!(v["classes"].as_array().unwrap().len(), classes.len(), "{v}");
}
