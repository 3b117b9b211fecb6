//! End-to-end tests of the profiling and classification commands (Tables 2–3, Figs. 8–9,
//! `jmpp profile`). Seeds are fixed, so each figure is a deterministic regression check; the
//! thresholds are the targets less three binomial standard errors of a CSR on 300
//! objects (√(0.9·0.1/300) ≈ 0.017), so they fail on a real regression, not on noise.

mod common;
use common::{jmpp, stdout_json as json};

/// The `truth.json` that `jmpp simulate` wrote in `dir`.
fn simulated_truth(dir: &std::path::Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("truth.json")).unwrap()).unwrap()
}

/// How many of the 300 tracks `jmpp profile --format json` printed (`v`) got the class that
/// `jmpp simulate` gave them in `dir`.
fn correctly_classified(v: &serde_json::Value, dir: &std::path::Path) -> usize {
    let truth = simulated_truth(dir);
    let tracks = v["tracks"].as_array().unwrap();
    assert_eq!(tracks.len(), 300);
    tracks
        .iter()
        .zip(truth["tracks"].as_array().unwrap())
        .filter(|(p, t)| p["class"] == format!("class {}", t["class"]))
        .count()
}

#[test]
fn table3_has_every_method_and_jmpp_beats_the_paper() {
    let dir = tempfile::tempdir().unwrap();
    let v = json(&jmpp(
        &["reproduce", "table3", "--format", "json"],
        dir.path(),
    ));
    let m = &v["methods"];
    for name in [
        "kmeans",
        "fcm",
        "mpo",
        "gp",
        "jmpp",
        "jmpp-marginal",
        "jmpp-qda",
        "jmpp-ensemble",
    ] {
        let csr = m[name]["csr"]
            .as_f64()
            .unwrap_or_else(|| panic!("{name} missing"));
        assert!((0.0..=1.0).contains(&csr));
    }
    assert!(m["jmpp"]["csr"].as_f64().unwrap() >= 0.91 - 0.05);
    assert!(m["jmpp-ensemble"]["csr"].as_f64().unwrap() >= 0.98 - 0.05);
    // Unsupervised baselines on pooled points stay far below the profile methods.
    assert!(m["kmeans"]["csr"].as_f64().unwrap() < 0.6);
    let csv = std::fs::read_to_string(dir.path().join("jmpp-reproduce/table3.csv")).unwrap();
    assert!(csv.starts_with("method,seed,csr\n"));
}

#[test]
fn table2_confusion_counts_every_object_once() {
    let dir = tempfile::tempdir().unwrap();
    let v = json(&jmpp(
        &["reproduce", "table2", "--format", "json"],
        dir.path(),
    ));
    let c = v["confusion"].as_array().unwrap();
    assert_eq!(c.len(), 3);
    let mut column_sums = [0u64; 3];
    let mut diagonal = 0;
    for (p, row) in c.iter().enumerate() {
        for (a, n) in row.as_array().unwrap().iter().enumerate() {
            column_sums[a] += n.as_u64().unwrap();
            if p == a {
                diagonal += n.as_u64().unwrap();
            }
        }
    }
    assert_eq!(column_sums, [100, 100, 100]);
    assert!((v["csr"].as_f64().unwrap() - diagonal as f64 / 300.0).abs() < 1e-12);
}

#[test]
fn profile_classifies_a_simulated_file_with_a_saved_library() {
    let dir = tempfile::tempdir().unwrap();
    let out = jmpp(&["simulate", "--seed", "5", "--steps", "200"], dir.path());
    assert!(out.status.success());
    // A library file written by hand from the built-in classes.
    let lib = json(&jmpp(
        &["profile", "--print-classes", "observations.csv"],
        dir.path(),
    ));
    std::fs::write(
        dir.path().join("lib.json"),
        serde_json::to_string(&lib).unwrap(),
    )
    .unwrap();
    let v = json(&jmpp(
        &[
            "profile",
            "observations.csv",
            "--classes",
            "lib.json",
            "--method",
            "jmpp",
            "--format",
            "json",
        ],
        dir.path(),
    ));
    let correct = correctly_classified(&v, dir.path());
    assert!(correct as f64 / 300.0 >= 0.86, "{correct} of 300");
    for t in v["tracks"].as_array().unwrap() {
        let p: f64 = t["posterior"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .sum();
        assert!((p - 1.0).abs() < 1e-9);
    }
    let csv = std::fs::read_to_string(dir.path().join("profiles.csv")).unwrap();
    assert_eq!(csv.lines().count(), 301);
}

/// `jmpp profile --classes paper` with rows missing keeps the accuracy of the rate-aware class
/// estimate behind Fig. 8: 0.937 ± 0.012 at r = 0.8 and 0.933 ± 0.024 at r = 0.5 (300 objects,
/// seeds 1–5, docs/REPRODUCING.md). The bound is the lower of those less three binomial
/// standard errors on 300 tracks (3·√(0.93·0.07/300) ≈ 0.044): 0.89. A classifier trained on
/// fully observed movers called 90 of 100 class-3 tracks class 2 at r = 0.8 (accuracy 0.70),
/// and `jmpp-ensemble` trained at the data's rate gets 0.86 at r = 0.8 and 0.66 at r = 0.5.
#[test]
fn profile_keeps_its_accuracy_when_rows_are_missing() {
    for rate in ["0.8", "0.5"] {
        let dir = tempfile::tempdir().unwrap();
        let out = jmpp(&["simulate", "--rate", rate, "--seed", "7"], dir.path());
        assert!(out.status.success());
        let v = json(&jmpp(
            &[
                "profile",
                "observations.csv",
                "--classes",
                "paper",
                "--format",
                "json",
            ],
            dir.path(),
        ));
        assert_eq!(v["method"], "jmpp-rate-aware");
        // Each track is calibrated at its own observation rate to a tenth: with 300 rows each
        // observed with probability r, the share is within 0.1 of r (over 4 standard errors
        // at r = 0.5), so every track's key is a neighbour of r.
        let asked: f64 = rate.parse().unwrap();
        let calibrations = v["calibrations"].as_array().unwrap();
        let mut tracks = 0;
        for c in calibrations {
            let observed = c["observation_rate"].as_f64().unwrap();
            assert!((observed - asked).abs() <= 0.1 + 1e-9, "{c}");
            assert_eq!(c["interval_s"], 1.0);
            tracks += c["tracks"].as_u64().unwrap();
        }
        assert_eq!(tracks, 300);
        let correct = correctly_classified(&v, dir.path());
        assert!(
            correct as f64 / 300.0 >= 0.89,
            "r = {rate}: {correct} of 300"
        );
    }
}

/// `profile --online`: the rows replayed in arrival order, one event per closed segment of
/// every track, each track's class settling from its history so far. On the paper's scenario
/// (seed 5, 400 steps, segments of 80 s: 4 per track) the class at the last segment was right
/// for 0.96 of the 300 tracks in development; the bound is that less three binomial standard
/// errors (√(0.96·0.04/300) ≈ 0.011), so it fails on a regression, not on noise.
#[test]
fn profile_online_classifies_every_segment_from_the_history_so_far() {
    let dir = tempfile::tempdir().unwrap();
    let out = jmpp(&["simulate", "--seed", "5", "--steps", "400"], dir.path());
    assert!(out.status.success());
    let v = json(&jmpp(
        &[
            "profile",
            "observations.csv",
            "--online",
            "80",
            "--format",
            "json",
        ],
        dir.path(),
    ));
    let truth = simulated_truth(dir.path());
    let class_of: std::collections::HashMap<String, String> = truth["tracks"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| {
            (
                t["track_id"].to_string().trim_matches('"').to_string(),
                format!("class {}", t["class"]),
            )
        })
        .collect();
    let events = v["events"].as_array().unwrap();
    assert_eq!(events.len(), 4 * 300);
    let mut last_t = f64::NEG_INFINITY;
    let mut right = [0usize; 4];
    for e in events {
        let t = e["t"].as_f64().unwrap();
        assert!(t >= last_t, "events in arrival order");
        last_t = t;
        for key in ["posterior", "posterior_profile"] {
            let p: f64 = e[key]
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .sum();
            assert!((p - 1.0).abs() < 1e-9, "{e}");
        }
        let s = e["segment"].as_u64().unwrap() as usize;
        right[s - 1] += usize::from(e["class"] == class_of[e["track_id"].as_str().unwrap()]);
    }
    println!("tracks classified right after segment 1, 2, 3, 4 (of 300): {right:?}");
    assert!(
        right[3] as f64 / 300.0 >= 0.96 - 3.0 * 0.011,
        "{right:?} of 300"
    );
    assert_eq!(v["tracks_unclassified"], 0);
    let csv = std::fs::read_to_string(dir.path().join("profiles.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 4 * 300);
    // A segment length that is not a positive number of seconds is an error, not a panic.
    let bad = jmpp(
        &["profile", "observations.csv", "--online", "0"],
        dir.path(),
    );
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--online"));
}
