//! Fig. 8's class-aware prediction over seeds 1–5, in a test binary of its own: the longest
//! statistical check of the suite (about 100 s on 2 cores), run beside the others.

mod common;
use common::{jmpp, stdout_json as json};

/// The target as stated (mean over seeds 1–5): the calibrated class-aware predictor's
/// 95% ellipsoids cover 93–97% for every class, horizon and rate, and class-aware RMSE is no
/// worse than class-blind anywhere.
#[test]
fn fig8_class_aware_coverage_over_seeds_1_to_5() {
    let dir = tempfile::tempdir().unwrap();
    let v = json(&jmpp(
        &[
            "reproduce",
            "fig8",
            "--class-aware",
            "--seeds",
            "1..5",
            "--format",
            "json",
        ],
        dir.path(),
    ));
    let rows = v["rows"].as_array().unwrap();
    // 4 rates × 5 predictors × 3 horizons × 3 classes.
    assert_eq!(rows.len(), 4 * 5 * 3 * 3);
    let calibrated: Vec<_> = rows
        .iter()
        .filter(|r| r["predictor"] == "class-aware-calibrated")
        .collect();
    assert_eq!(calibrated.len(), 36);
    for r in calibrated {
        assert_eq!(r["seeds"], 5);
        let cov = r["coverage95"].as_f64().unwrap();
        assert!((0.93..=0.97).contains(&cov), "{r}");
    }
    for blind in rows.iter().filter(|r| r["predictor"] == "class-blind") {
        for name in [
            "class-aware",
            "class-aware-mixture",
            "class-aware-calibrated",
        ] {
            let aware = rows
                .iter()
                .find(|r| {
                    r["predictor"] == name
                        && r["rate"] == blind["rate"]
                        && r["class"] == blind["class"]
                        && r["horizon"] == blind["horizon"]
                })
                .unwrap();
            assert!(
                aware["rmse"].as_f64().unwrap() <= blind["rmse"].as_f64().unwrap() * 1.01,
                "{aware} vs {blind}"
            );
        }
    }
    let accuracy = v["class_accuracy"].as_array().unwrap();
    assert_eq!(accuracy.len(), 4);
    assert_eq!(v["region_scales"].as_array().unwrap().len(), 5 * 4 * 3 * 3);
}
