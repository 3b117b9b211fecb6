//! End-to-end tests of the `jmpp` binary on real files.

mod common;
use common::{data, jmpp, stdout_json};

#[test]
fn bad_observation_files_fail_with_file_line_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        ("missing_column.csv", ":1: field 'z': missing column 'z'"),
        ("non_numeric.csv", ":3: field 'y': 'abc' is not a number"),
        ("nan.csv", ":3: field 'z': 'NaN' is not finite"),
        ("infinite.csv", ":3: field 'z': '-inf' is not finite"),
        (
            "time_not_increasing.csv",
            ":4: field 't': time 1 does not increase within track 'a'",
        ),
        (
            "duplicate_row.csv",
            ":4: duplicate of an earlier row of track 'a'",
        ),
    ];
    for (file, expected) in cases {
        let path = data(&format!("bad/{file}"));
        let out = jmpp(&["track", path.to_str().unwrap()], dir.path());
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{file}: {stderr}");
        assert!(
            stderr.contains(&format!("{}{expected}", path.display())),
            "{file}: {stderr}"
        );
        assert!(!stderr.contains("panicked"), "{file}: {stderr}");
    }
}

#[test]
fn skip_bad_counts_every_skipped_row_by_kind() {
    let dir = tempfile::tempdir().unwrap();
    let path = data("mixed.csv");
    let out = jmpp(
        &[
            "track",
            path.to_str().unwrap(),
            "--skip-bad",
            "--format",
            "json",
        ],
        dir.path(),
    );
    let v = stdout_json(&out);
    assert_eq!(v["rows"], 12);
    assert_eq!(v["rows_used"], 8);
    let skipped = &v["rows_skipped"];
    assert_eq!(skipped["duplicate_row"], 1);
    assert_eq!(skipped["not_numeric"], 1);
    assert_eq!(skipped["time_not_increasing"], 1);
    assert_eq!(skipped["not_finite"], 1);
    assert_eq!(v["tracks"], 2);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("4 skipped"), "{stderr}");
    // One state per used row: every used row follows its track's first measurement here.
    let states = std::fs::read_to_string(dir.path().join("states.csv")).unwrap();
    assert_eq!(states.lines().count(), 1 + 8);
}

#[test]
fn scenario_with_unknown_key_fails_naming_key_and_line() {
    let dir = tempfile::tempdir().unwrap();
    let path = data("bad/unknown_key.toml");
    let out = jmpp(
        &["simulate", "--scenario", path.to_str().unwrap()],
        dir.path(),
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains(&format!("{}:12: field 'wind_speed'", path.display())),
        "{stderr}"
    );
}

#[test]
fn simulate_is_bit_for_bit_reproducible_and_tracks_back() {
    let dir = tempfile::tempdir().unwrap();
    let scenario = data("small_scenario.toml");
    let s = scenario.to_str().unwrap();
    for name in ["a", "b"] {
        let out = jmpp(
            &[
                "simulate",
                "--scenario",
                s,
                "--seed",
                "42",
                "--out",
                &format!("{name}.csv"),
                "--truth",
                &format!("{name}-truth.csv"),
                "--profiles",
                &format!("{name}.json"),
            ],
            dir.path(),
        );
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let read = |f: &str| std::fs::read(dir.path().join(f)).unwrap();
    assert_eq!(read("a.csv"), read("b.csv"));
    assert_eq!(read("a-truth.csv"), read("b-truth.csv"));
    assert_eq!(read("a.json"), read("b.json"));
    // 2 objects × 20 steps.
    let obs = String::from_utf8(read("a.csv")).unwrap();
    assert_eq!(obs.lines().count(), 1 + 40);

    let out = jmpp(
        &[
            "track",
            "a.csv",
            "--smooth",
            "--horizon",
            "3",
            "--format",
            "json",
        ],
        dir.path(),
    );
    let v = stdout_json(&out);
    assert_eq!(v["tracks"], 2);
    let preds = std::fs::read_to_string(dir.path().join("predictions.csv")).unwrap();
    assert_eq!(
        preds.lines().count(),
        1 + 3 * v["states"].as_u64().unwrap() as usize
    );

    let out = jmpp(
        &[
            "track",
            "a.csv",
            "--unknown-input",
            "estimated",
            "--inputs",
            "inputs.csv",
            "--format",
            "json",
        ],
        dir.path(),
    );
    let v2 = stdout_json(&out);
    assert_eq!(v2["states"], v["states"]);
    let inputs = std::fs::read_to_string(dir.path().join("inputs.csv")).unwrap();
    assert_eq!(
        inputs.lines().count(),
        1 + v["states"].as_u64().unwrap() as usize
    );
}

#[test]
fn fig7_meets_the_paper_and_fig8_has_every_cell() {
    let dir = tempfile::tempdir().unwrap();
    let v = stdout_json(&jmpp(
        &["reproduce", "fig7", "--format", "json"],
        dir.path(),
    ));
    let pos = v["mse_ratio_position"].as_f64().unwrap();
    let state = v["mse_ratio_state"].as_f64().unwrap();
    assert!(pos > 0.0 && pos < 0.01, "position MSE ratio {pos}");
    assert!(state > 0.0 && state < 0.01, "state MSE ratio {state}");
    let svg = std::fs::read_to_string(dir.path().join("jmpp-reproduce/fig7.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));

    let v = stdout_json(&jmpp(
        &["reproduce", "fig8", "--format", "json"],
        dir.path(),
    ));
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 4 * 3 * 3);
    for rate in [1.0, 0.8, 0.5, 0.2] {
        for h in [1, 5, 10] {
            let cells: Vec<_> = rows
                .iter()
                .filter(|r| r["rate"] == rate && r["horizon"] == h)
                .collect();
            assert_eq!(cells.len(), 3);
            assert!(cells.iter().all(|c| c["rmse"].as_f64().unwrap() > 0.0));
        }
    }
    assert!(dir.path().join("jmpp-reproduce/fig8.svg").exists());
    assert!(dir.path().join("jmpp-reproduce/fig8.csv").exists());
}

#[test]
fn bench_filter_reports_json() {
    let dir = tempfile::tempdir().unwrap();
    let v = stdout_json(&jmpp(
        &[
            "bench", "filter", "--tracks", "100", "--steps", "20", "--repeat", "1", "--format",
            "json",
        ],
        dir.path(),
    ));
    assert!(v["track_updates_per_s"].as_f64().unwrap() > 0.0);
    assert!(v["state_bytes_per_track"].as_u64().unwrap() <= 400);
}

#[test]
fn missing_file_is_an_error_not_a_panic() {
    let dir = tempfile::tempdir().unwrap();
    let out = jmpp(&["track", "no-such-file.csv"], dir.path());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1));
    assert!(stderr.contains("no-such-file.csv: cannot open"), "{stderr}");
}

/// An invalid UTF-8 byte in a CSV field is one bad row: an error naming file, line and field,
/// or counted as `not_utf8` under --skip-bad with the other rows used (it ended the read,
/// even with --skip-bad). Local and geodetic CSV alike.
#[test]
fn invalid_utf8_in_a_csv_is_one_bad_row() {
    let dir = tempfile::tempdir().unwrap();
    let local = b"track_id,t,x,y,z\na,0,0,0,0\na,1,1,0,0\n\xffb,2,2,0,0\na,3,3,0,0\n";
    let geodetic = b"track_id,t,lat,lon,alt_m\na,0,52.0,4.0,100\na,1,52.001,4.0,100\na,2,52.002,4.0\xfe,100\na,3,52.003,4.0,100\n";
    for (name, data, field) in [
        ("local.csv", local.as_slice(), "track_id"),
        ("geo.csv", geodetic.as_slice(), "lon"),
    ] {
        std::fs::write(dir.path().join(name), data).unwrap();
        let out = jmpp(&["track", name, "-o", "s.csv"], dir.path());
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{err}");
        assert!(
            err.contains(&format!("{name}:4")) && err.contains(&format!("field '{field}'")),
            "{err}"
        );
        let out = jmpp(
            &[
                "track",
                name,
                "--skip-bad",
                "--format",
                "json",
                "-o",
                "s.csv",
            ],
            dir.path(),
        );
        let v = stdout_json(&out);
        assert_eq!(v["rows"], 4, "{name}");
        assert_eq!(v["rows_used"], 3, "{name}");
        assert_eq!(v["rows_skipped"]["not_utf8"], 1, "{name}");
    }
}

/// Numbers beyond ±1e12 are out of range, a bad row naming the field (1e308 gave infinite
/// states).
#[test]
fn huge_coordinates_are_out_of_range() {
    let dir = tempfile::tempdir().unwrap();
    let data =
        "track_id,t,x,y,z\na,0,0,0,0\na,1,1e308,0,0\na,2,2,0,0\na,1e300,3,0,0\na,4,4,0,-1e13\n";
    std::fs::write(dir.path().join("big.csv"), data).unwrap();
    let out = jmpp(&["track", "big.csv", "-o", "s.csv"], dir.path());
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("big.csv:3") && err.contains("field 'x'"),
        "{err}"
    );
    let out = jmpp(
        &[
            "track",
            "big.csv",
            "--skip-bad",
            "--format",
            "json",
            "-o",
            "s.csv",
        ],
        dir.path(),
    );
    let v = stdout_json(&out);
    assert_eq!(v["rows_used"], 2);
    assert_eq!(v["rows_skipped"]["out_of_range"], 3);
}

/// Rows less than 1 ms after the row kept before are duplicate times, dropped and counted,
/// whether the whole track is 1e-200 s apart (its calibration made a training set of
/// non-finite features and panicked) or a few such rows sit between 1 s fixes (a profile
/// speed mean of 1.3e9 m/s² before); a track left without an acceleration sample is
/// unclassified, not the prior's argmax. An `--interval` outside 1 ms to 1 h is refused.
#[test]
fn degenerate_time_steps_are_counted_not_classified() {
    let dir = tempfile::tempdir().unwrap();
    let mut tiny = String::from("track_id,t,x,y,z\n");
    for i in 0..300 {
        tiny += &format!("a,{},{i},0,0\n", i as f64 * 1e-200);
    }
    std::fs::write(dir.path().join("tiny.csv"), tiny).unwrap();
    let (mut clean, mut mixed) = (String::new(), String::new());
    for text in [&mut clean, &mut mixed] {
        *text += "track_id,t,x,y,z\n";
    }
    for i in 0..400 {
        let t = 1000.0 + i as f64;
        let row = format!("a,{t},{},{},100\n", i as f64 * 10.0, i as f64 * 0.5);
        clean.push_str(&row);
        mixed.push_str(&row);
        if i % 50 == 10 {
            mixed += &format!(
                "a,{},{},{},100\n",
                t + 1e-9,
                i as f64 * 10.0 + 5.0,
                i as f64 * 0.5
            );
        }
    }
    std::fs::write(dir.path().join("clean.csv"), clean).unwrap();
    std::fs::write(dir.path().join("mixed.csv"), mixed).unwrap();

    let out = jmpp(
        &["track", "tiny.csv", "--format", "json", "-o", "s.csv"],
        dir.path(),
    );
    assert_eq!(stdout_json(&out)["cleaning"]["duplicate_times"], 299);
    let out = jmpp(
        &["track", "mixed.csv", "--format", "json", "-o", "s.csv"],
        dir.path(),
    );
    assert_eq!(stdout_json(&out)["cleaning"]["duplicate_times"], 8);

    let out = jmpp(
        &[
            "profile",
            "tiny.csv",
            "--classes",
            "paper",
            "--format",
            "json",
            "-o",
            "p.csv",
        ],
        dir.path(),
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains("299 duplicate times"));
    let v = stdout_json(&out);
    assert_eq!(v["tracks"][0]["samples"], 0);
    assert!(v["tracks"][0]["class"].is_null(), "{v}");
    let profile = |name: &str| {
        let out = jmpp(
            &[
                "profile",
                name,
                "--classes",
                "paper",
                "--format",
                "json",
                "-o",
                "p.csv",
            ],
            dir.path(),
        );
        stdout_json(&out)["tracks"][0]["profile"].clone()
    };
    assert_eq!(profile("mixed.csv"), profile("clean.csv"));

    let mut slow = String::from("track_id,t,x,y,z\n");
    for i in 0..300 {
        slow += &format!("a,{},{},0,0\n", i as f64 * 7200.0, i as f64 * 1e4);
    }
    std::fs::write(dir.path().join("slow.csv"), slow).unwrap();
    let out = jmpp(
        &[
            "profile",
            "slow.csv",
            "--classes",
            "paper",
            "--max-gap",
            "1e6",
            "-o",
            "p.csv",
        ],
        dir.path(),
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("1 ms to 1 h"), "{err}");
}

/// A prediction horizon beyond 10,000 steps is refused before any file is read or written
/// (`usize::MAX` panicked with "capacity overflow", 1e8 aborted on a 33 GB allocation).
#[test]
fn an_absurd_horizon_is_an_error_not_a_panic() {
    let dir = tempfile::tempdir().unwrap();
    for h in ["18446744073709551615", "100000000", "10001"] {
        let out = jmpp(&["track", "no-such-file.csv", "--horizon", h], dir.path());
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{stderr}");
        assert!(
            stderr.contains("--horizon must be at most 10000 steps"),
            "{stderr}"
        );
    }
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        0,
        "nothing written"
    );
}

/// `jmpp … | head`: when the reader closes the pipe early, jmpp ends quietly (killed by
/// SIGPIPE, or exit 0), never with a panic. The output (every segment event of 300 tracks,
/// about a megabyte) is far larger than a pipe's buffer, so jmpp is still writing when the
/// pipe closes.
#[cfg(unix)]
#[test]
fn a_closed_pipe_ends_quietly() {
    use std::io::Read;
    use std::os::unix::process::ExitStatusExt;
    use std::process::{Command, Stdio};
    let dir = tempfile::tempdir().unwrap();
    let sim = jmpp(&["simulate", "--steps", "200", "--seed", "3"], dir.path());
    assert!(sim.status.success());
    let mut child = Command::new(env!("CARGO_BIN_EXE_jmpp"))
        .args([
            "profile",
            "observations.csv",
            "--online",
            "20",
            "--format",
            "json",
        ])
        .current_dir(dir.path())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Read one byte, then close the pipe before the rest is written.
    let mut stdout = child.stdout.take().unwrap();
    let mut byte = [0u8; 1];
    stdout.read_exact(&mut byte).unwrap();
    drop(stdout);
    let mut stderr = String::new();
    child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut stderr)
        .unwrap();
    let status = child.wait().unwrap();
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(
        status.success() || status.signal() == Some(SIGPIPE),
        "{status:?}: {stderr}"
    );
}

/// The signal number of SIGPIPE on Linux and the BSDs.
#[cfg(unix)]
const SIGPIPE: i32 = 13;

/// An output that is also an input, or two outputs with one path, is refused before anything
/// is written; `--inputs` without the estimated input too. The input file is left as it was,
/// and no output (nor a temporary file) is left behind.
#[test]
fn outputs_never_overwrite_inputs_or_each_other() {
    let dir = tempfile::tempdir().unwrap();
    let sim = jmpp(&["simulate", "--steps", "50", "--seed", "2"], dir.path());
    assert!(sim.status.success());
    let obs = dir.path().join("observations.csv");
    let before = std::fs::read(&obs).unwrap();
    let listing = |dir: &std::path::Path| {
        let mut names: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    };
    let files_before = listing(dir.path());
    let cases: [(&[&str], &str); 4] = [
        (
            &["track", "observations.csv", "-o", "observations.csv"],
            "also an input",
        ),
        (
            &["track", "observations.csv", "-o", "./observations.csv"],
            "also an input",
        ),
        (
            &[
                "track",
                "observations.csv",
                "--horizon",
                "3",
                "-o",
                "a.csv",
                "--predictions",
                "./a.csv",
            ],
            "--predictions and --out both name",
        ),
        (
            &[
                "track",
                "observations.csv",
                "--inputs",
                "in.csv",
                "-o",
                "s.csv",
            ],
            "--inputs needs --unknown-input estimated",
        ),
    ];
    for (args, message) in cases {
        let out = jmpp(args, dir.path());
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {stderr}");
        assert!(stderr.contains(message), "{args:?}: {stderr}");
        assert_eq!(std::fs::read(&obs).unwrap(), before, "{args:?}");
        assert_eq!(listing(dir.path()), files_before, "{args:?}");
    }
    let out = jmpp(
        &[
            "profile",
            "observations.csv",
            "--method",
            "jmpp",
            "-o",
            "observations.csv",
        ],
        dir.path(),
    );
    assert_eq!(out.status.code(), Some(1));
    assert_eq!(std::fs::read(&obs).unwrap(), before);
}

/// A CSV output that replaces a file of another layout says so (here `profile --online`
/// onto the per-track `profiles.csv` of a batch run); rewriting the same layout says nothing.
#[test]
fn replacing_a_file_of_another_layout_is_said() {
    let dir = tempfile::tempdir().unwrap();
    let sim = jmpp(&["simulate", "--steps", "100", "--seed", "2"], dir.path());
    assert!(sim.status.success());
    let batch = ["profile", "observations.csv", "--method", "jmpp"];
    assert!(jmpp(&batch, dir.path()).status.success());
    let again = jmpp(&batch, dir.path());
    assert!(again.status.success());
    assert!(
        !String::from_utf8_lossy(&again.stderr).contains("replaced"),
        "{}",
        String::from_utf8_lossy(&again.stderr)
    );
    let online = jmpp(
        &["profile", "observations.csv", "--online", "50"],
        dir.path(),
    );
    assert!(online.status.success());
    let stderr = String::from_utf8_lossy(&online.stderr);
    assert!(
        stderr.contains("replaced profiles.csv, which held another layout")
            && stderr.contains("file,track_id,samples,class"),
        "{stderr}"
    );
}

/// An output replaces a symlink at its path instead of writing through it into the file the
/// link points to.
#[cfg(unix)]
#[test]
fn an_output_replaces_a_symlink_and_does_not_follow_it() {
    let dir = tempfile::tempdir().unwrap();
    assert!(
        jmpp(&["simulate", "--steps", "50", "--seed", "2"], dir.path())
            .status
            .success()
    );
    std::fs::write(dir.path().join("precious.txt"), "keep me").unwrap();
    std::os::unix::fs::symlink("precious.txt", dir.path().join("states.csv")).unwrap();
    let out = jmpp(
        &["track", "observations.csv", "-o", "states.csv"],
        dir.path(),
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(
        std::fs::read_to_string(dir.path().join("precious.txt")).unwrap(),
        "keep me"
    );
    let states = std::fs::read_to_string(dir.path().join("states.csv")).unwrap();
    assert!(
        states.starts_with("track_id,t,observed"),
        "{}",
        &states[..40]
    );
}

/// Track ids are written as RFC 4180 fields, and what a spreadsheet would run as a formula is
/// neutralised: an id `a,b` reads back as one field, `=HYPERLINK(…)` as the text `'=HYPERLINK(…)`.
#[test]
fn track_ids_are_quoted_and_formulas_neutralised() {
    let dir = tempfile::tempdir().unwrap();
    let mut text = String::from("track_id,t,x,y,z\n");
    for id in ["\"a,b\"", "\"=HYPERLINK(\"\"http://x\"\")\"", "-7"] {
        for k in 0..5 {
            text += &format!("{id},{k},{},0,0\n", k * 3);
        }
    }
    std::fs::write(dir.path().join("ids.csv"), text).unwrap();
    let out = jmpp(&["track", "ids.csv", "--horizon", "1"], dir.path());
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for file in ["states.csv", "predictions.csv"] {
        let mut reader = csv::Reader::from_path(dir.path().join(file)).unwrap();
        let mut ids: Vec<String> = reader
            .records()
            .map(|r| r.unwrap()[0].to_string())
            .collect();
        ids.dedup();
        assert_eq!(ids, ["a,b", "'=HYPERLINK(\"http://x\")", "-7"], "{file}");
    }
}

/// A gzip file holding one 32 MB line (a 306 KB gzip of a 300 MB line took 2.8 GB and echoed
/// 314 MB into the error): the line is one bad row, its error quotes none of it, and with
/// --skip-bad the rows around it are used.
#[test]
fn an_endless_line_in_a_gzip_is_one_bad_row() {
    use flate2::write::GzEncoder;
    use std::io::Write;
    let dir = tempfile::tempdir().unwrap();
    let mut gz = GzEncoder::new(Vec::new(), flate2::Compression::default());
    gz.write_all(b"track_id,t,x,y,z\na,0,0,0,0\na,1,1,0,0\na,2,")
        .unwrap();
    let chunk = vec![b'7'; 1 << 20];
    for _ in 0..32 {
        gz.write_all(&chunk).unwrap();
    }
    gz.write_all(b",0,0\na,3,3,0,0\n").unwrap();
    std::fs::write(dir.path().join("long.csv.gz"), gz.finish().unwrap()).unwrap();
    let out = jmpp(&["track", "long.csv.gz", "-o", "s.csv"], dir.path());
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("long.csv.gz:4") && err.contains("longer than 65536 bytes"),
        "{err}"
    );
    assert!(
        err.len() < 500,
        "the error quotes the line: {} bytes",
        err.len()
    );
    let out = jmpp(
        &[
            "track",
            "long.csv.gz",
            "--skip-bad",
            "--format",
            "json",
            "-o",
            "s.csv",
        ],
        dir.path(),
    );
    let v = stdout_json(&out);
    assert_eq!(v["rows"], 4);
    assert_eq!(v["rows_used"], 3);
    assert_eq!(v["rows_skipped"]["line_too_long"], 1);
}

/// A file grouped by track is read one track at a time (memory bounded by the largest track)
/// and an interleaved one whole; both give the same bytes: states, predictions and profiles,
/// local and geodetic (the ENU origin from the first of two reads), bad rows skipped alike.
#[test]
fn grouped_and_interleaved_files_give_the_same_outputs() {
    let dir = tempfile::tempdir().unwrap();
    let out = jmpp(
        &[
            "simulate", "--seed", "4", "--steps", "120", "--rate", "0.8", "--out", "obs.csv",
        ],
        dir.path(),
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(dir.path().join("obs.csv")).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap();
    let rows: Vec<&str> = lines.collect();
    // Interleave: every track's k-th row together (tracks keep their first-appearance order).
    let mut by_track: Vec<Vec<&str>> = Vec::new();
    for r in &rows {
        let id = r.split(',').next().unwrap();
        match by_track
            .iter_mut()
            .find(|t| t[0].split(',').next() == Some(id))
        {
            Some(t) => t.push(r),
            None => by_track.push(vec![r]),
        }
    }
    let longest = by_track.iter().map(Vec::len).max().unwrap();
    let mut mixed = format!("{header}\n");
    for k in 0..longest {
        for t in &by_track {
            if let Some(r) = t.get(k) {
                mixed += r;
                mixed.push('\n');
            }
        }
    }
    // One bad row in each, skipped.
    let grouped = format!("{header}\n{}\nzz,1e300,1,1,1\n", rows.join("\n"));
    mixed += "zz,1e300,1,1,1\n";
    std::fs::write(dir.path().join("grouped.csv"), grouped).unwrap();
    std::fs::write(dir.path().join("mixed.csv"), mixed).unwrap();
    let outputs = |name: &str| {
        let args = [
            "track",
            name,
            "--skip-bad",
            "--horizon",
            "3",
            "-o",
            "s.csv",
            "--predictions",
            "p.csv",
        ];
        let out = jmpp(&args, dir.path());
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let args = [
            "profile",
            name,
            "--skip-bad",
            "--classes",
            "paper",
            "-o",
            "c.csv",
        ];
        let out = jmpp(&args, dir.path());
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let read = |f: &str| std::fs::read_to_string(dir.path().join(f)).unwrap();
        (
            read("s.csv"),
            read("p.csv"),
            read("c.csv").replace(name, "FILE"),
        )
    };
    let (a, b) = (outputs("grouped.csv"), outputs("mixed.csv"));
    assert!(a.0.lines().count() > 1000);
    assert!(a.0 == b.0, "states differ");
    assert!(a.1 == b.1, "predictions differ");
    assert!(a.2 == b.2, "profiles differ");
}

/// Every value of `file`'s rows in a `jmpp profile` CSV, by track id.
fn profile_rows(
    path: &std::path::Path,
    file: &str,
) -> std::collections::BTreeMap<String, Vec<String>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut rows = std::collections::BTreeMap::new();
    for line in text.lines().skip(1) {
        let fields: Vec<String> = line.split(',').map(str::to_string).collect();
        if fields[0] == file {
            rows.insert(fields[1].clone(), fields[2..].to_vec());
        }
    }
    rows
}

/// A track's profile and class do not depend on which other files are read with it: two
/// simulated recordings 3,300 km apart (the Netherlands and Egypt), the second with 30 % of
/// its rows missing, profiled alone and together, give the same values to 1e-9 for every
/// track. (With one ENU frame about the centroid of all rows, 63 of 300 tracks changed class
/// this way; one calibration for the run at its overall observation rate changed every
/// profile of the first file: CHANGELOG.md.)
#[test]
fn profiles_do_not_depend_on_the_other_files_in_the_run() {
    let dir = tempfile::tempdir().unwrap();
    common::two_far_recordings(dir.path(), 8, "150");
    for (inputs, out) in [
        (vec!["a.csv"], "alone.csv"),
        (vec!["a.csv", "b.csv"], "both.csv"),
    ] {
        let mut args = vec!["profile"];
        args.extend(inputs);
        args.extend(["-o", out]);
        let run = jmpp(&args, dir.path());
        assert!(
            run.status.success(),
            "{}",
            String::from_utf8_lossy(&run.stderr)
        );
    }
    let alone = profile_rows(&dir.path().join("alone.csv"), "a.csv");
    let both = profile_rows(&dir.path().join("both.csv"), "a.csv");
    assert_eq!(alone.len(), 24);
    assert_eq!(
        alone.keys().collect::<Vec<_>>(),
        both.keys().collect::<Vec<_>>()
    );
    for (id, a) in &alone {
        for (x, y) in a.iter().zip(&both[id]) {
            match (x.parse::<f64>(), y.parse::<f64>()) {
                (Ok(x), Ok(y)) => assert!(
                    (x - y).abs() <= 1e-9 * x.abs().max(y.abs()).max(1e-300),
                    "track {id}: {x} alone, {y} with b.csv"
                ),
                _ => assert_eq!(x, y, "track {id}"),
            }
        }
    }
    // --origin has no meaning where every track has its own frame.
    let refused = jmpp(&["profile", "a.csv", "--origin", "52,4"], dir.path());
    assert!(!refused.status.success());
    assert!(String::from_utf8_lossy(&refused.stderr).contains("frame of its own"));
}

/// Every mode of `jmpp profile` accounts for its input, in JSON (`input`) and in the table:
/// rows read and used, rows skipped by reason, rows dropped by cleaning, and the tracks too
/// short to be profiled, in words that agree with their numbers.
#[test]
fn every_profile_mode_accounts_for_every_row() {
    let dir = tempfile::tempdir().unwrap();
    let mut text = String::from("track_id,t,x,y,z\n");
    for k in 0..4 {
        let (speed, turn) = if k % 2 == 0 { (5.0, 0.0) } else { (40.0, 0.05) };
        let (mut x, mut y, mut heading) = (k as f64 * 1000.0, 0.0, k as f64);
        for i in 0..400 {
            heading += if (i % 60) < 20 { turn } else { 0.0 };
            x += speed * f64::cos(heading);
            y += speed * f64::sin(heading);
            // A deterministic wobble of a few metres (no two fixes repeat).
            let wobble = 3.0 * f64::sin(i as f64 * 1.7 + k as f64);
            text += &format!(
                "m{k},{i},{:.2},{:.2},{:.2}\n",
                x + wobble,
                y - wobble,
                100.0 + wobble
            );
            if k == 0 && i == 100 {
                text += &format!("m{k},{i}.0000001,{:.2},{:.2},{:.2}\n", x, y, 100.0);
                text += "m0,oops,1,2,3\n";
            }
        }
    }
    // A track of three rows: too short for any profile.
    text += "short,0,0,0,0\nshort,1,1,0,0\nshort,2,2,0,0\n";
    std::fs::write(dir.path().join("obs.csv"), text).unwrap();
    let read = 4 * 400 + 2 + 3;
    let profile = |extra: &[&str], json: bool| {
        let mut args = vec!["profile", "obs.csv", "--skip-bad", "-o", "p.csv"];
        if json {
            args.extend_from_slice(&["--format", "json"]);
        }
        args.extend_from_slice(extra);
        let out = jmpp(&args, dir.path());
        assert!(
            out.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        out
    };
    let modes: [&[&str]; 4] = [
        &["--classes", "paper"],
        &["--online", "60"],
        &["--discover", "--save-classes", "lib.json"],
        &["--classes", "lib.json"],
    ];
    for mode in modes {
        let v = stdout_json(&profile(mode, true));
        let input = &v["input"];
        assert_eq!(input["rows"], read, "{mode:?}: {input}");
        assert_eq!(input["rows_used"], read - 1, "{mode:?}: {input}");
        assert_eq!(input["rows_skipped"]["not_numeric"], 1, "{mode:?}: {input}");
        assert_eq!(input["cleaning"]["duplicate_times"], 1, "{mode:?}: {input}");
        let too_short = if mode[0] == "--online" {
            &v["tracks_unclassified"]
        } else {
            &v["tracks_too_short"]
        };
        assert_eq!(*too_short, 1, "{mode:?}: {v}");
        let table = String::from_utf8(profile(mode, false).stdout).unwrap();
        assert!(
            table.contains(&format!(
                "rows read / used               {read} / {}",
                read - 1
            )) && table.contains("rows skipped (not_numeric)     1")
                && table.contains("dropped: duplicate times       1"),
            "{mode:?}: {table}"
        );
        for wrong in ["1 tracks", "1 classes", "1 segments", "1 samples"] {
            assert!(!table.contains(wrong), "{mode:?}: '{wrong}' in {table}");
        }
    }
}

/// A track whose predictions are more than a batch holds (300 states × 700 steps) has them
/// written straight to the file: the same rows as those held in memory (horizon 600, each
/// step's prediction independent of the horizon).
#[test]
fn predictions_written_straight_to_the_file_are_those_held_in_memory() {
    let dir = tempfile::tempdir().unwrap();
    let mut text = String::from("track_id,t,x,y,z\n");
    for i in 0..300 {
        text += &format!("a,{i},{},{},100\n", i as f64 * 10.0, (i as f64 * 0.1).sin());
    }
    std::fs::write(dir.path().join("obs.csv"), text).unwrap();
    let predict = |horizon: &str, out: &str| {
        let o = jmpp(
            &[
                "track",
                "obs.csv",
                "--horizon",
                horizon,
                "--predictions",
                out,
            ],
            dir.path(),
        );
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        std::fs::read_to_string(dir.path().join(out)).unwrap()
    };
    let held = predict("600", "p600.csv");
    let straight = predict("700", "p700.csv");
    assert_eq!(straight.lines().count(), 1 + 300 * 700);
    let cut: Vec<&str> = straight
        .lines()
        .filter(|l| {
            l.split(',')
                .nth(2)
                .is_none_or(|h| h.parse::<usize>().is_ok_and(|h| h <= 600) || h == "horizon")
        })
        .collect();
    assert_eq!(cut, held.lines().collect::<Vec<_>>());
}
