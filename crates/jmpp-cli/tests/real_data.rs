//! The development set of recorded tracks in `../shared/data/real/` (not part of the
//! repository): every row of every file is used or counted under a named reason. Skips, with a
//! printed reason, where the folder is absent (as on a user's machine).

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
fn every_dev_set_row_is_used_or_counted() {
    let Some(files) = dev_files() else {
        eprintln!("skipped: ../shared/data/real is absent (development data, not in the repo)");
        return;
    };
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
