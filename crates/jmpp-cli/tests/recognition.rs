//! End-to-end runs of the online-recognition figures (Figs. 10 and 11): every documented
//! output is there and well formed. The figures' values are measured and discussed in
//! docs/REPRODUCING.md; Fig. 10 cannot meet the paper's figure (the data do not identify
//! every hyper-parameter), so its test checks shape and ranges, not targets.

mod common;
use common::{jmpp, stdout_json as json};

#[test]
fn fig10_reports_every_segment_of_every_length() {
    let dir = tempfile::tempdir().unwrap();
    let v = json(&jmpp(
        &[
            "reproduce",
            "fig10",
            "--segment-lengths",
            "20,40",
            "--segments",
            "3",
            "--format",
            "json",
        ],
        dir.path(),
    ));
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 2 * 3, "{v}");
    for r in rows {
        assert!([20, 40].contains(&r["segment_length"].as_u64().unwrap()));
        assert!((1..=3).contains(&r["segments"].as_u64().unwrap()));
        for key in [
            "mse_ratio",
            "mse_ratio_median",
            "mse_ratio_true_membership",
            "mse_ratio_true_profiles",
            "mse_ratio_true_states",
        ] {
            let m = r[key].as_f64().unwrap();
            assert!(m.is_finite() && m >= 0.0, "{r}");
        }
        assert!(r["classes_found"].as_f64().unwrap() >= 1.0);
        // Beside the ratio: how many channel priors the data identify (of at most 9), and the
        // ratio over those alone (null when none is).
        for (ratio, count) in [
            ("mse_ratio_identified", "identified_priors"),
            (
                "mse_ratio_true_states_identified",
                "true_states_identified_priors",
            ),
        ] {
            let k = r[count].as_f64().unwrap();
            assert!((0.0..=9.0).contains(&k), "{r}");
            assert!(
                r[ratio].is_null() || r[ratio].as_f64().unwrap() >= 0.0,
                "{r}"
            );
        }
        // The floor uses the objects' true profiles: the same whatever the segments.
        assert_eq!(
            r["mse_ratio_true_profiles"],
            rows[0]["mse_ratio_true_profiles"]
        );
    }
    assert_eq!(v["channels"].as_array().unwrap().len(), 3);
    assert_eq!(v["refit"], "marginal");
    assert_eq!(v["classes_by"], "recognizer");
    for r in rows {
        let ari = r["membership_ari"].as_f64().unwrap();
        assert!((-1.0..=1.0).contains(&ari), "{r}");
    }
    // The breakdown at the last segment: 3 classes × 3 channels per segment length and seed.
    let components = v["components"].as_array().unwrap();
    assert_eq!(components.len(), 2 * 9, "{v}");
    for c in components {
        assert_eq!(c["truth"].as_array().unwrap().len(), 6);
        assert!(c["ln_likelihood_gap"].as_f64().unwrap().is_finite(), "{c}");
        assert!(c["identified"].is_boolean(), "{c}");
    }
    for f in ["fig10.csv", "fig10.svg"] {
        assert!(dir.path().join("jmpp-reproduce").join(f).exists());
    }
}

#[test]
fn fig11_reports_detection_curve_and_false_births_for_every_criterion() {
    let dir = tempfile::tempdir().unwrap();
    for criterion in ["class-mixture", "bic-background", "bic", "paper"] {
        let v = json(&jmpp(
            &[
                "reproduce",
                "fig11",
                "--repetitions",
                "2",
                "--criterion",
                criterion,
                "--format",
                "json",
            ],
            dir.path(),
        ));
        assert_eq!(v["criterion"], criterion);
        let n_new = v["n_new"].as_array().unwrap();
        let p = v["p_detect"].as_array().unwrap();
        assert_eq!(n_new.len(), p.len());
        assert_eq!(
            n_new.len(),
            60,
            "the shipped scenario adds 60 objects of class 5"
        );
        for x in p {
            assert!((0.0..=1.0).contains(&x.as_f64().unwrap()));
        }
        let fb = v["false_birth_rate"].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&fb));
    }
}

/// The per-repetition files: `fig11_counts.csv` holds the class count after every new object
/// and agrees with the JSON curve; `--save-features` writes every object's two clustering
/// features with its true class (4 × 100 known objects and 60 new ones); the same seed gives
/// the same bytes; the angular heading law and the evidence margin are echoed in the JSON.
#[test]
fn fig11_writes_counts_and_features_per_repetition() {
    let dir = tempfile::tempdir().unwrap();
    let args = [
        "reproduce",
        "fig11",
        "--repetitions",
        "1",
        "--seed",
        "3",
        "--heading-density",
        "angular",
        "--evidence",
        "6",
        "--save-features",
        "--format",
        "json",
    ];
    let v = json(&jmpp(&args, dir.path()));
    assert_eq!(v["heading_density"], "angular");
    assert_eq!(v["evidence"], 6.0);
    let out = dir.path().join("jmpp-reproduce");
    let counts = std::fs::read_to_string(out.join("fig11_counts.csv")).unwrap();
    let rows: Vec<Vec<&str>> = counts
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert_eq!(rows.len(), 61);
    let p = v["p_detect"].as_array().unwrap();
    for (n, r) in rows.iter().enumerate() {
        assert_eq!(r[..3], ["0", "3", &n.to_string()]);
        if n > 0 {
            let five = r[3] == "5";
            assert_eq!(p[n - 1].as_f64().unwrap(), if five { 1.0 } else { 0.0 });
        }
    }
    let features = std::fs::read_to_string(out.join("fig11_features.csv")).unwrap();
    let mut per_class = [0usize; 5];
    for line in features.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        per_class[f[3].parse::<usize>().unwrap()] += 1;
        for x in &f[4..6] {
            assert!(x.parse::<f64>().unwrap().is_finite(), "{line}");
        }
    }
    assert_eq!(per_class, [100, 100, 100, 100, 60]);
    jmpp(&args, dir.path());
    assert_eq!(
        std::fs::read_to_string(out.join("fig11_features.csv")).unwrap(),
        features
    );
    assert_eq!(
        std::fs::read_to_string(out.join("fig11_counts.csv")).unwrap(),
        counts
    );
}

/// `--oracle`: the likelihood-ratio ceiling. Its threshold is the largest statistic before any
/// new object when 5% of 10 repetitions rounds down to none, so no repetition false-births;
/// with 60 new objects every repetition detects (over 100 repetitions the statistic after 60
/// objects is at least 72.8 and before any at most 23.1, docs/REPRODUCING.md). The
/// per-repetition statistics are written, non-negative, one row per repetition and count.
#[test]
fn fig11_oracle_detects_within_its_false_alarm_rate() {
    let dir = tempfile::tempdir().unwrap();
    let v = json(&jmpp(
        &[
            "reproduce",
            "fig11",
            "--oracle",
            "--repetitions",
            "10",
            "--format",
            "json",
        ],
        dir.path(),
    ));
    assert_eq!(v["criterion"], "oracle");
    assert_eq!(v["false_birth_rate"], 0.0);
    let p = v["p_detect"].as_array().unwrap();
    assert_eq!(p.len(), 60);
    assert_eq!(p[59], 1.0, "{v}");
    let threshold = v["threshold"].as_f64().unwrap();
    let csv = std::fs::read_to_string(dir.path().join("jmpp-reproduce/fig11_oracle.csv")).unwrap();
    let rows: Vec<Vec<f64>> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 10 * 61);
    assert!(rows.iter().all(|r| r[3] >= 0.0));
    let null_max = rows
        .iter()
        .filter(|r| r[2] == 0.0)
        .map(|r| r[3])
        .fold(0.0, f64::max);
    // serde_json's parser may be one unit in the last place off.
    assert!(
        (threshold - null_max).abs() <= 1e-12 * null_max.abs(),
        "{threshold} vs {null_max}"
    );
}

/// The default criterion on seeds 1–3: no class before any new object, five classes after the
/// 60th, and the class born after the first round's fit holds mostly new objects. (Over 100
/// repetitions, docs/REPRODUCING.md: false births 0, P(5 classes) 1.00 from n = 44 on, 95.4%
/// of the new objects in the born class and 93.9% of its members new.)
#[test]
fn fig11_default_births_a_class_of_the_new_objects() {
    let dir = tempfile::tempdir().unwrap();
    let v = json(&jmpp(
        &[
            "reproduce",
            "fig11",
            "--repetitions",
            "3",
            "--format",
            "json",
        ],
        dir.path(),
    ));
    assert_eq!(v["criterion"], "class-mixture");
    assert_eq!(v["heading_density"], "angular");
    assert_eq!(v["false_birth_rate"], 0.0);
    assert_eq!(v["p_detect"][59], 1.0, "{v}");
    assert!(
        v["new_objects_in_born_classes"].as_f64().unwrap() > 0.8,
        "{v}"
    );
    assert!(v["born_class_purity"].as_f64().unwrap() > 0.8, "{v}");
}
