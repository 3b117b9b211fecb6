//! Helpers shared by the end-to-end tests: run the `jmpp` binary, read its JSON.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Run `jmpp` with `args` in `dir`.
pub fn jmpp(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_jmpp"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run jmpp")
}

/// Two simulated geodetic recordings 3,300 km apart in `dir`, of the paper's classes with
/// `objects` objects each over `steps` steps: `a.csv` about the Netherlands (seed 3, every row
/// observed) and `b.csv` about Egypt (seed 4, 30 % of its rows missing).
pub fn two_far_recordings(dir: &Path, objects: usize, steps: &str) {
    let scenario = String::from_utf8(jmpp(&["simulate", "--print-scenario"], dir).stdout)
        .unwrap()
        .replace("objects = 100", &format!("objects = {objects}"));
    assert_eq!(
        scenario.matches(&format!("objects = {objects}")).count(),
        3,
        "{scenario}"
    );
    std::fs::write(dir.join("far.toml"), scenario).unwrap();
    for (name, origin, seed, rate) in [
        ("a.csv", "52.3,4.76", "3", "1"),
        ("b.csv", "25.0,33.0", "4", "0.7"),
    ] {
        let out = jmpp(
            &[
                "simulate",
                "--scenario",
                "far.toml",
                "--origin",
                origin,
                "--steps",
                steps,
                "--seed",
                seed,
                "--rate",
                rate,
                "-o",
                name,
            ],
            dir,
        );
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
}

/// A committed fixture under `tests/data/`.
pub fn data(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/data")
        .join(name)
}

/// The JSON jmpp printed, after checking it succeeded.
pub fn stdout_json(out: &Output) -> serde_json::Value {
    assert!(
        out.status.success(),
        "jmpp failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("JSON on stdout")
}

/// Fig. 8's target as stated, at the observation rates `rates` (comma-separated), mean over
/// seeds 1–5: the calibrated class-aware predictor's 95% ellipsoids cover 93–97% for every
/// class, horizon and rate, and class-aware RMSE is no worse than class-blind anywhere. Each
/// rate's results do not depend on the other rates run, so the figure's four rates are
/// checked in two test binaries (`fig8.rs`, `fig8_low_rates.rs`) that run one after another.
pub fn check_fig8_class_aware(rates: &str) {
    let dir = tempfile::tempdir().unwrap();
    let v = stdout_json(&jmpp(
        &[
            "reproduce",
            "fig8",
            "--class-aware",
            "--seeds",
            "1..5",
            "--rates",
            rates,
            "--format",
            "json",
        ],
        dir.path(),
    ));
    let rows = v["rows"].as_array().unwrap();
    let n = rates.split(',').count();
    // rates × 5 predictors × 3 horizons × 3 classes.
    assert_eq!(rows.len(), n * 5 * 3 * 3);
    let calibrated: Vec<_> = rows
        .iter()
        .filter(|r| r["predictor"] == "class-aware-calibrated")
        .collect();
    assert_eq!(calibrated.len(), n * 9);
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
    assert_eq!(accuracy.len(), n);
    assert_eq!(v["region_scales"].as_array().unwrap().len(), 5 * n * 3 * 3);
}
