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

/// Slow straight ships and fast planes circling in bursts, alternately; with `circlers`, a
/// third kind in every third track: 20 m/s, turning 0.1 rad/s all the time.
fn write_movers(path: &std::path::Path, circlers: bool, seed: u64) {
    let mut text = String::from("track_id,t,lat,lon,alt_m,label\n");
    let mut noise = Noise(seed);
    let metre_lat = 1.0 / 111_320.0;
    let metre_lon = metre_lat / 47f64.to_radians().cos();
    for k in 0..24 {
        let (label, speed, turn) = if circlers && k % 3 == 2 {
            ("circler", 20.0, 0.1)
        } else if k % 2 == 0 {
            ("ship", 5.0, 0.0)
        } else {
            ("plane", 60.0, 0.05)
        };
        let (mut x, mut y, mut heading) = (k as f64 * 500.0, 0.0, noise.uniform() * 6.0);
        for i in 0..400 {
            // Planes turn in bursts (20 s of turn every 60 s), circlers always.
            let turning = turn > 0.0 && (label == "circler" || (i % 60) < 20);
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

/// `jmpp profile DATA --discover` scored against the `label` column, JSON summary, in `dir`.
fn discover(data: &std::path::Path, dir: &std::path::Path, extra: &[&str]) -> serde_json::Value {
    let mut args = vec![
        "profile",
        data.to_str().unwrap(),
        "--discover",
        "--truth-column",
        "label",
        "--measurement-noise",
        "9",
        "--format",
        "json",
    ];
    args.extend_from_slice(extra);
    stdout_json(&jmpp(&args, dir))
}

#[test]
fn discovers_two_movers_and_saves_a_library_that_loads() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("movers.csv");
    write_movers(&data, false, 7);
    let v = discover(
        &data,
        dir.path(),
        &[
            "--save-classes",
            "lib.json",
            "--map",
            "map.svg",
            "--scatter",
            "scatter.svg",
        ],
    );
    assert_eq!(v["scored_tracks"], 24);
    assert!(v["purity"].as_f64().unwrap() >= 0.95, "{v}");
    assert!(v["ari"].as_f64().unwrap() >= 0.9, "{v}");
    // Two kinds, 12 tracks each, all with an altitude: one class for all scores purity 1/2
    // and ARI 0, and so does the air/surface split; each kind is whole in one class.
    let baselines = v["baselines"].as_array().unwrap();
    assert_eq!(baselines.len(), 2);
    for b in baselines {
        assert_eq!(b["purity"].as_f64().unwrap(), 0.5, "{b}");
        assert!(b["ari"].as_f64().unwrap().abs() < 1e-12, "{b}");
    }
    for (kind, c) in v["completeness"].as_object().unwrap() {
        assert_eq!(c.as_f64().unwrap(), 1.0, "{kind}");
    }
    let classes = v["classes"].as_array().unwrap();
    assert!(classes.len() >= 2);
    // How the mixture's components made the classes: every class has a component, and two
    // components share a class exactly when a chain of pairs at or above the cutoff joins
    // them (pairs of different classes are all below it).
    let names: std::collections::BTreeSet<&str> = classes
        .iter()
        .map(|c| c["name"].as_str().unwrap())
        .collect();
    let mut seen = std::collections::BTreeSet::new();
    for group in v["modes"].as_array().unwrap() {
        let cutoff = group["cutoff"].as_f64().unwrap();
        let components = group["components"].as_array().unwrap();
        let class = |k: &serde_json::Value| {
            components[k.as_u64().unwrap() as usize]["class"]
                .as_str()
                .unwrap()
        };
        for c in components {
            seen.insert(c["class"].as_str().unwrap());
        }
        for r in group["ridgeline_ratios"].as_array().unwrap() {
            let ratio = r["ratio"].as_f64().unwrap();
            assert!((0.0..=1.0).contains(&ratio), "{r}");
            if class(&r["a"]) != class(&r["b"]) {
                assert!(ratio < cutoff, "{r}");
            }
        }
    }
    assert_eq!(seen, names);
    // Each class holds one kind and is named after it ("ship", "plane", then "ship 2", …).
    for c in classes {
        let members = c["members"].as_object().unwrap();
        assert!(members.len() == 1, "{c}");
        let kind = members.keys().next().unwrap();
        assert!(
            c["name"].as_str().unwrap().starts_with(kind.as_str()),
            "{c}"
        );
    }
    for svg in ["map.svg", "scatter.svg"] {
        assert!(std::fs::read_to_string(dir.path().join(svg))
            .unwrap()
            .contains("<svg"));
    }
    // The saved library classifies new data of the same kinds (another seed): each track in
    // the class whose members are of its kind, by the nearest discovery centre.
    let fresh = dir.path().join("fresh.csv");
    write_movers(&fresh, false, 8);
    let out = jmpp(
        &[
            "profile",
            fresh.to_str().unwrap(),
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
    assert_eq!(v["rule"], "nearest discovery centre");
    let kind_of = |name: &str| -> String {
        let c = classes.iter().find(|c| c["name"] == name).unwrap();
        c["members"]
            .as_object()
            .unwrap()
            .keys()
            .next()
            .unwrap()
            .clone()
    };
    let tracks = v["tracks"].as_array().unwrap();
    assert_eq!(tracks.len(), 24);
    for t in tracks {
        let id = t["track_id"].as_str().unwrap();
        let class = t["class"].as_str().unwrap_or_else(|| panic!("{t}"));
        assert!(id.starts_with(&kind_of(class)), "{id} in {class}");
    }
}

/// A saved library records the settings it was learned with (`learned_with`) and classifies
/// under them: with no options, every track of the discovery's own data gets the class the
/// discovery gave it, and its features are the discovery's; an option given with another value
/// is an error naming it; and the command line's defaults (measurement noise 1, no gate) would
/// have given other features.
#[test]
fn a_saved_library_classifies_under_the_settings_it_was_learned_with() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("movers.csv");
    write_movers(&data, false, 7);
    let found = discover(
        &data,
        dir.path(),
        &[
            "--save-classes",
            "lib.json",
            "--gate",
            "0.001",
            "--seed",
            "3",
        ],
    );
    let lib: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("lib.json")).unwrap())
            .unwrap();
    let learned = &lib["discovery"]["learned_with"];
    assert_eq!(learned["measurement_noise"], 9.0, "{learned}");
    assert_eq!(learned["gate"], 0.001, "{learned}");
    assert_eq!(learned["seed"], 3, "{learned}");
    let classify = |extra: &[&str]| {
        let mut args = vec![
            "profile",
            data.to_str().unwrap(),
            "--classes",
            "lib.json",
            "--format",
            "json",
        ];
        args.extend_from_slice(extra);
        jmpp(&args, dir.path())
    };
    let names: Vec<&str> = found["classes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["name"].as_str().unwrap())
        .collect();
    let v = stdout_json(&classify(&[]));
    let tracks = v["tracks"].as_array().unwrap();
    let discovered = found["tracks"].as_array().unwrap();
    assert_eq!(tracks.len(), discovered.len());
    for (t, d) in tracks.iter().zip(discovered) {
        assert_eq!(t["track_id"], d["track_id"]);
        let class = d["class"].as_u64().unwrap() as usize;
        assert_eq!(t["class"], names[class - 1], "{t} against {d}");
    }
    // The same value given again is no conflict; another one is.
    let again = stdout_json(&classify(&["--measurement-noise", "9"]));
    assert_eq!(again["tracks"], v["tracks"]);
    let out = classify(&["--measurement-noise", "1"]);
    assert!(!out.status.success());
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(
        e.contains("--measurement-noise: 1 conflicts with lib.json") && e.contains("with 9"),
        "{e}"
    );
    let out = classify(&["--seed", "1"]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("--seed: 1 conflicts"));
    // Without the record (a version-2 file) the defaults apply, said on stderr, and the
    // features differ: what classifying under the wrong settings silently did.
    let mut old = lib.clone();
    old["version"] = 2.into();
    old["discovery"]
        .as_object_mut()
        .unwrap()
        .remove("learned_with");
    std::fs::write(dir.path().join("lib.json"), old.to_string()).unwrap();
    let out = classify(&[]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("does not record the settings"));
    let unrecorded = stdout_json(&out);
    assert_ne!(
        unrecorded["tracks"][0]["features"],
        v["tracks"][0]["features"]
    );
}

/// Discovery from a saved library: on new data with the library's two kinds and a third one,
/// the two keep their library names and the third is born as a new class; the saved library
/// then holds all three with the member counts added up.
#[test]
fn discovery_starts_from_a_saved_library_and_births_the_new_kind() {
    let dir = tempfile::tempdir().unwrap();
    let (old, new) = (dir.path().join("old.csv"), dir.path().join("new.csv"));
    write_movers(&old, false, 7);
    write_movers(&new, true, 11);
    let first = discover(&old, dir.path(), &["--save-classes", "lib.json"]);
    let first_classes = first["classes"].as_array().unwrap().clone();
    assert_eq!(first_classes.len(), 2, "{first}");
    let name_of = |classes: &[serde_json::Value], label: &str| -> String {
        classes
            .iter()
            .find(|c| c["members"].get(label).is_some())
            .map(|c| c["name"].as_str().unwrap().to_string())
            .unwrap_or_else(|| panic!("no class holds {label}"))
    };
    let v = discover(
        &new,
        dir.path(),
        &[
            "--classes",
            "lib.json",
            "--save-classes",
            "lib2.json",
            "--score-labels",
            "ship,circler",
        ],
    );
    let classes = v["classes"].as_array().unwrap();
    assert_eq!(classes.len(), 3, "{v}");
    assert!(v["purity"].as_f64().unwrap() >= 0.95, "{v}");
    // The second score, over the ships and circlers only (k % 3 == 2 circles, the rest of the
    // even k are ships: 8 + 8 of the 24).
    let subset = &v["labelled_subset"];
    assert_eq!(subset["tracks"], 16, "{subset}");
    assert_eq!(subset["labels"], serde_json::json!(["ship", "circler"]));
    assert!(subset["purity"].as_f64().unwrap() >= 0.95, "{subset}");
    for label in ["ship", "plane"] {
        assert_eq!(name_of(classes, label), name_of(&first_classes, label));
    }
    let circler = classes
        .iter()
        .find(|c| c["members"].get("circler").is_some())
        .unwrap();
    assert_eq!(circler["from_library"], false, "{circler}");
    assert_eq!(v["library_classes_unseen"].as_array().unwrap().len(), 0);
    // The saved library: the two old classes first, with their counts added, then the new one.
    let lib: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("lib2.json")).unwrap())
            .unwrap();
    assert_eq!(lib["version"], 4);
    let members: Vec<u64> = lib["discovery"]["members"]
        .as_array()
        .unwrap()
        .iter()
        .map(|m| m.as_u64().unwrap())
        .collect();
    assert_eq!(members.len(), 3);
    assert_eq!(members.iter().sum::<u64>(), 24 + 24);
    assert_eq!(members[2], circler["size"].as_u64().unwrap());
    // A library without a discovery record cannot start a discovery.
    let out = jmpp(&["profile", "--print-classes"], dir.path());
    std::fs::write(dir.path().join("paper.json"), &out.stdout).unwrap();
    let out = jmpp(
        &[
            "profile",
            new.to_str().unwrap(),
            "--discover",
            "--classes",
            "paper.json",
        ],
        dir.path(),
    );
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("no discovery record"));
}

/// Air and surface movers are clustered apart: the same slow straight motion recorded with an
/// altitude (`hover`) and without one (`ship`, as AIS gives it) makes two classes, each pure,
/// and the saved library marks the surface class.
#[test]
fn movers_with_and_without_altitude_never_share_a_class() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("mixed.csv");
    let mut text = String::from("track_id,t,lat,lon,alt_m,label\n");
    let mut noise = Noise(3);
    let metre_lat = 1.0 / 111_320.0;
    let metre_lon = metre_lat / 47f64.to_radians().cos();
    for k in 0..16 {
        let label = if k % 2 == 0 { "ship" } else { "hover" };
        let heading = noise.uniform() * 6.0;
        for i in 0..400 {
            let (e, n) = (
                k as f64 * 500.0 + 5.0 * i as f64 * heading.cos() + 3.0 * noise.normal(),
                5.0 * i as f64 * heading.sin() + 3.0 * noise.normal(),
            );
            let alt = if label == "ship" {
                String::new()
            } else {
                format!("{:.1}", 50.0 + 3.0 * noise.normal())
            };
            let _ = writeln!(
                text,
                "{label}{k},{i},{:.7},{:.7},{alt},{label}",
                47.0 + n * metre_lat,
                8.0 + e * metre_lon,
            );
        }
    }
    std::fs::write(&data, text).unwrap();
    let v = discover(&data, dir.path(), &["--save-classes", "lib.json"]);
    assert_eq!(v["scored_tracks"], 16, "{v}");
    assert_eq!(v["purity"].as_f64().unwrap(), 1.0, "{v}");
    let classes = v["classes"].as_array().unwrap();
    for c in classes {
        let members = c["members"].as_object().unwrap();
        assert_eq!(members.len(), 1, "{c}");
        assert_eq!(c["surface"], members.contains_key("ship"), "{c}");
    }
    let lib: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("lib.json")).unwrap())
            .unwrap();
    let surface = lib["discovery"]["surface"].as_array().unwrap();
    assert_eq!(surface.len(), classes.len());
    assert!(surface.iter().any(|s| s == true) && surface.iter().any(|s| s == false));
}

/// `--gate` rejects altitude spikes as outliers and says how many: 20 rows of the movers'
/// file get an altitude 10 km off, and at least those 20 are rejected (JSON `gate`).
#[test]
fn the_gate_rejects_altitude_spikes_and_counts_them() {
    let dir = tempfile::tempdir().unwrap();
    let data = dir.path().join("movers.csv");
    write_movers(&data, false, 7);
    let text = std::fs::read_to_string(&data).unwrap();
    let mut spiked = String::new();
    for (i, line) in text.lines().enumerate() {
        if i > 0 && i % 480 == 100 {
            // track_id,t,lat,lon,alt_m,label: the altitude 10 km up.
            let mut f: Vec<String> = line.split(',').map(str::to_string).collect();
            f[4] = format!("{:.1}", f[4].parse::<f64>().unwrap() + 10_000.0);
            spiked.push_str(&f.join(","));
        } else {
            spiked.push_str(line);
        }
        spiked.push('\n');
    }
    let spikes = text
        .lines()
        .enumerate()
        .filter(|(i, _)| *i > 0 && i % 480 == 100)
        .count();
    assert_eq!(spikes, 20);
    std::fs::write(&data, spiked).unwrap();
    let v = discover(&data, dir.path(), &["--gate", "0.001"]);
    let gate = &v["gate"];
    assert_eq!(gate["tail"], 0.001, "{v}");
    assert!(
        gate["rejected"].as_u64().unwrap() >= spikes as u64,
        "{gate}"
    );
    let plain = discover(&data, dir.path(), &[]);
    assert!(plain["gate"].is_null(), "{plain}");
}
