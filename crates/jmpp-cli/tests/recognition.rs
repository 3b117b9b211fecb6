//! End-to-end runs of the online-recognition figures (Figs. 10 and 11): every documented
//! output is there and well formed. The figures' values are measured and discussed in
//! docs/REPRODUCING.md; neither meets the paper's figure yet, so these tests check shape and
//! ranges, not targets.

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
            "mse_ratio_true_membership",
            "mse_ratio_true_profiles",
        ] {
            let m = r[key].as_f64().unwrap();
            assert!(m.is_finite() && m >= 0.0, "{r}");
        }
        assert!(r["classes_found"].as_f64().unwrap() >= 1.0);
        // The floor uses the objects' true profiles: the same whatever the segments.
        assert_eq!(
            r["mse_ratio_true_profiles"],
            rows[0]["mse_ratio_true_profiles"]
        );
    }
    assert_eq!(v["channels"].as_array().unwrap().len(), 3);
    for f in ["fig10.csv", "fig10.svg"] {
        assert!(dir.path().join("jmpp-reproduce").join(f).exists());
    }
}

#[test]
fn fig11_reports_detection_curve_and_false_births_for_every_criterion() {
    let dir = tempfile::tempdir().unwrap();
    for criterion in ["default", "bic", "paper"] {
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
