//! The development set of recorded tracks in `../shared/data/real/` (not part of the
//! repository): every row of every file is used or counted under a named reason. Reported as
//! ignored, with the reason, where the folder was absent when the tests were built (as on a
//! user's machine; `build.rs` looks).

mod common;
use common::{jmpp, stdout_json};
use std::path::PathBuf;

fn dev_files() -> Option<Vec<PathBuf>> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/real");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .ok()?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.extension().is_some_and(|x| x == "csv")
                && !p.to_string_lossy().ends_with("_vessels.csv")
        })
        .collect();
    files.sort();
    (!files.is_empty()).then_some(files)
}

#[test]
#[cfg_attr(
    not(shared_real_data),
    ignore = "../shared/data/real was absent when the tests were built (development data, not in the repo)"
)]
fn every_dev_set_row_is_used_or_counted() {
    let files = dev_files().expect("the development set (cfg(shared_real_data) said it is there)");
    let dir = tempfile::tempdir().unwrap();
    for file in &files {
        let out = jmpp(
            &[
                "track",
                file.to_str().unwrap(),
                "--skip-bad",
                "--gate",
                "0.001",
                "--measurement-noise",
                "100",
                "--format",
                "json",
                "-o",
                "states.csv",
            ],
            dir.path(),
        );
        let v = stdout_json(&out);
        let n = |k: &str| v[k].as_u64().unwrap();
        let c = |k: &str| v["cleaning"][k].as_u64().unwrap();
        let skipped: u64 = v["rows_skipped"]
            .as_object()
            .unwrap()
            .values()
            .map(|x| x.as_u64().unwrap())
            .sum();
        let lines = std::fs::read_to_string(file).unwrap().lines().count() as u64 - 1;
        assert_eq!(n("rows"), lines, "{}", file.display());
        assert_eq!(n("rows_used") + skipped, lines, "{}", file.display());
        // Each used row is a state, dropped as a duplicate, or before its piece's first fix.
        assert_eq!(
            n("states")
                + c("exact_duplicates")
                + c("duplicate_times")
                + n("rows_before_first_measurement"),
            n("rows_used"),
            "{}: {v}",
            file.display()
        );
    }
}

/// Discovery on the development set separates the named kinds: over their tracks with at
/// least 100 rows the ARI is at least 0.8 and every kind has at least 0.8 of its tracks in
/// one class (docs/REAL_DATA.md gives the table), well above the trivial answers' ARI of 0.
#[test]
#[cfg_attr(
    not(shared_real_data),
    ignore = "../shared/data/real was absent when the tests were built (development data, not in the repo)"
)]
fn discovery_on_the_dev_set_separates_the_kinds() {
    let files = dev_files().expect("the development set (cfg(shared_real_data) said it is there)");
    let dir = tempfile::tempdir().unwrap();
    let mut args: Vec<&str> = vec!["profile"];
    args.extend(files.iter().map(|f| f.to_str().unwrap()));
    let kinds = [
        "airliner",
        "glider",
        "helicopter",
        "drone",
        "fixed_wing_uav",
    ];
    let labels = kinds.join(",");
    args.extend([
        "--discover",
        "--truth-column",
        "label",
        "--score-labels",
        &labels,
        "--measurement-noise",
        "100",
        "--format",
        "json",
        "-o",
        "profiles.csv",
    ]);
    let v = stdout_json(&jmpp(&args, dir.path()));
    let subset = &v["labelled_subset"];
    assert!(subset["tracks"].as_u64().unwrap() >= 70, "{subset}");
    assert!(subset["ari"].as_f64().unwrap() >= 0.8, "{subset}");
    for kind in kinds {
        let c = v["completeness"][kind].as_f64().unwrap();
        assert!(c >= 0.8, "{kind}: completeness {c}");
    }
    for b in v["baselines"].as_array().unwrap() {
        assert!(b["labelled_subset"]["ari"].as_f64().unwrap() < 0.1, "{b}");
    }
}
