//! `jmpp live`: the same answers as the batch commands, checkpoints that survive SIGKILL, and
//! feeds that are messy.

mod common;

use common::jmpp;
use std::collections::HashMap;
use std::io::Write;
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn simulate(dir: &Path, seed: &str, steps: &str) {
    let out = jmpp(&["simulate", "--seed", seed, "--steps", steps], dir);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn run_ok(args: &[&str], dir: &Path) -> Vec<u8> {
    let out = jmpp(args, dir);
    assert!(
        out.status.success(),
        "jmpp {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout
}

/// Rows of a CSV keyed by the given columns, every other column as a number.
fn numeric_rows(path: &Path, key: &[&str]) -> HashMap<Vec<String>, Vec<(String, f64)>> {
    let mut r = csv::Reader::from_path(path).unwrap();
    let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    let mut out = HashMap::new();
    for rec in r.records() {
        let rec = rec.unwrap();
        let k: Vec<String> = key
            .iter()
            .map(|c| rec[header.iter().position(|h| h == c).unwrap()].to_string())
            .collect();
        let v = header
            .iter()
            .zip(rec.iter())
            .filter(|(h, _)| !key.contains(&h.as_str()))
            .filter_map(|(h, x)| x.parse::<f64>().ok().map(|x| (h.clone(), x)))
            .collect();
        assert!(out.insert(k, v).is_none(), "one row per key");
    }
    out
}

fn assert_close(
    a: &HashMap<Vec<String>, Vec<(String, f64)>>,
    b: &HashMap<Vec<String>, Vec<(String, f64)>>,
    columns: &[&str],
) {
    assert_eq!(a.len(), b.len());
    assert!(!a.is_empty());
    for (k, row) in a {
        let other: HashMap<&str, f64> = b[k].iter().map(|(h, x)| (h.as_str(), *x)).collect();
        for (h, x) in row.iter().filter(|(h, _)| columns.contains(&h.as_str())) {
            let y = other[h.as_str()];
            // 1e-9 relative, and absolute below 1 (m, m/s, m², a probability): a track
            // filtered in a frame of its own and moved into the run's differs by rounding.
            assert!(
                (x - y).abs() <= 1e-9 * x.abs().max(1.0),
                "{k:?} {h}: {x} against {y}"
            );
        }
    }
}

/// A file replayed through `jmpp live` gives the states and predictions of `jmpp track`, and
/// the class posteriors of `jmpp profile --online`, to 1e-9 (relative, absolute below 1).
#[test]
fn a_replay_gives_the_batch_states_and_online_classes() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    simulate(d, "5", "240");
    run_ok(
        &["track", "observations.csv", "--horizon", "2", "--step", "1"],
        d,
    );
    run_ok(
        &[
            "live",
            "observations.csv",
            "--horizon",
            "2",
            "--csv-dir",
            "live",
            "--classes",
            "paper",
            "--segment",
            "80",
            "-o",
            "events.jsonl",
        ],
        d,
    );
    let cols = [
        "x", "y", "z", "vx", "vy", "vz", "var_x", "var_y", "var_z", "var_vx", "var_vy", "var_vz",
    ];
    assert_close(
        &numeric_rows(&d.join("states.csv"), &["track_id", "t"]),
        &numeric_rows(&d.join("live/states.csv"), &["track_id", "t"]),
        &cols,
    );
    assert_close(
        &numeric_rows(&d.join("predictions.csv"), &["track_id", "t", "horizon"]),
        &numeric_rows(
            &d.join("live/predictions.csv"),
            &["track_id", "t", "horizon"],
        ),
        &cols,
    );
    run_ok(
        &[
            "profile",
            "observations.csv",
            "--online",
            "80",
            "--out",
            "segments.csv",
        ],
        d,
    );
    let batch = numeric_rows(&d.join("segments.csv"), &["track_id", "segment", "class"]);
    let live = numeric_rows(
        &d.join("live/classes.csv"),
        &["track_id", "segment", "class"],
    );
    assert_close(&batch, &live, &["p[class 1]", "p[class 2]", "p[class 3]"]);
    // Every event line carries the schema version and consecutive sequence numbers.
    let events = std::fs::read_to_string(d.join("events.jsonl")).unwrap();
    for (k, line) in events.lines().enumerate() {
        let v: serde_json::Value = serde_json::from_str(line).unwrap();
        assert_eq!(v["v"], 1);
        assert_eq!(v["seq"], k as u64);
    }
}

/// Wait (bounded) until `path` exists.
fn wait_for(path: &Path) {
    let until = Instant::now() + Duration::from_secs(120);
    while !path.exists() {
        assert!(Instant::now() < until, "{} never appeared", path.display());
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn live_args(extra: &[&str]) -> Vec<String> {
    let mut a: Vec<String> = [
        "live",
        "observations.csv",
        "--classes",
        "paper",
        "--segment",
        "80",
        "--horizon",
        "2",
        "--max-delay",
        "1",
        "--stats-every",
        "50",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    a.extend(extra.iter().map(|s| s.to_string()));
    a
}

/// Interrupted (SIGKILL half-way, or SIGTERM), then resumed from the last checkpoint: the
/// events after the checkpoint equal, byte for byte, those of an uninterrupted run. The
/// recording is geodetic, so the checkpoint carries each track's own frame, the output frame
/// and each track's sampling calibration.
#[test]
fn a_replay_killed_half_way_resumes_to_the_uninterrupted_events() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    run_ok(
        &[
            "simulate",
            "--seed",
            "3",
            "--steps",
            "300",
            "--origin",
            "52.3,4.76",
        ],
        d,
    );
    let whole = run_ok(
        &live_args(&[])
            .iter()
            .map(String::as_str)
            .collect::<Vec<_>>(),
        d,
    );
    let whole: Vec<&[u8]> = whole
        .split(|&b| b == b'\n')
        .filter(|l| !l.is_empty())
        .collect();
    for signal in ["KILL", "TERM"] {
        let checkpoint = d.join(format!("state-{signal}.ckpt"));
        let name = checkpoint
            .file_name()
            .unwrap()
            .to_str()
            .unwrap()
            .to_string();
        // 300 s of data at 30 times real time: 10 s, killed after the first checkpoint.
        let mut child = Command::new(env!("CARGO_BIN_EXE_jmpp"))
            .args(live_args(&[
                "--checkpoint",
                &name,
                "--checkpoint-every",
                "60",
                "--speed",
                "30",
                "-o",
                "part.jsonl",
            ]))
            .current_dir(d)
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        wait_for(&checkpoint);
        let status = Command::new("kill")
            .args([&format!("-{signal}"), &child.id().to_string()])
            .status()
            .unwrap();
        assert!(status.success());
        let exit = child.wait().unwrap();
        if signal == "TERM" {
            assert!(exit.success(), "SIGTERM ends cleanly: {exit:?}");
        } else {
            assert!(!exit.success());
        }
        let part = std::fs::read(d.join("part.jsonl")).unwrap();
        let part_lines = part
            .split(|&b| b == b'\n')
            .filter(|l| !l.is_empty())
            .count();
        assert!(part_lines < whole.len(), "interrupted before the end");
        let rest = run_ok(
            &live_args(&["--resume", &name])
                .iter()
                .map(String::as_str)
                .collect::<Vec<_>>(),
            d,
        );
        let rest: Vec<&[u8]> = rest
            .split(|&b| b == b'\n')
            .filter(|l| !l.is_empty())
            .collect();
        let first: serde_json::Value = serde_json::from_slice(rest[0]).unwrap();
        let k = first["seq"].as_u64().unwrap() as usize;
        assert!(k > 0 && k < whole.len());
        assert_eq!(&whole[k..], &rest[..], "{signal}: resumed events differ");
    }
}

/// SBS-1 position lines of one aircraft, one a second from `t0` (seconds after 10:00:00).
fn sbs_lines(icao: &str, t0: usize, n: usize) -> String {
    (t0..t0 + n)
        .map(|k| {
            format!(
                "MSG,3,1,1,{icao},1,2019/05/24,10:{:02}:{:02}.000,2019/05/24,10:{:02}:{:02}.000,,{},,,{:.5},{:.5},,,0,0,0,0\n",
                k / 60,
                k % 60,
                k / 60,
                k % 60,
                30000 + 10 * k,
                51.0 + 0.001 * k as f64,
                -0.1 + 0.0015 * k as f64
            )
        })
        .collect()
}

/// A TCP feed that floods random bytes, truncated Beast frames, an endless line and invalid
/// UTF-8, drops, and comes back: nothing crashes, every bad row is counted by kind, the feed
/// is reconnected and the gap reported, and the good positions are tracked.
#[test]
fn a_messy_feed_is_counted_reconnected_and_tracked() {
    let listener = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let address = listener.local_addr().unwrap();
    let server = std::thread::spawn(move || {
        // Connection 1: Beast with junk and a frame cut short between good frames.
        let (mut s, _) = listener.accept().unwrap();
        let hex = |h: &str| jmpp_io::adsb::frame_from_hex(h).unwrap();
        let t0 = 1u64 << 40;
        let mut data =
            jmpp_io::adsb::beast::encode_frame(t0, 0x30, &hex("8D40621D58C386435CC412692AD6"));
        let mut x: u64 = 12345;
        for _ in 0..200_000 {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            data.push((x >> 56) as u8);
        }
        data.extend(
            &jmpp_io::adsb::beast::encode_frame(t0 + 1, 0x30, &hex("8D40621D58C386435CC412692AD6"))
                [..9],
        );
        data.extend(jmpp_io::adsb::beast::encode_frame(
            t0 + 24_000_000,
            0x30,
            &hex("8D40621D58C382D690C8AC2863A7"),
        ));
        s.write_all(&data).unwrap();
        drop(s);
        // Connection 2, after the reconnect: SBS-1 with an endless line and invalid UTF-8.
        let (mut s, _) = listener.accept().unwrap();
        let mut text = sbs_lines("4CA2D6", 0, 30).into_bytes();
        text.extend(std::iter::repeat_n(b'M', 300_000));
        text.extend(b"\nMSG,3,\xff\xfe\n");
        text.extend(sbs_lines("4CA2D6", 30, 30).into_bytes());
        s.write_all(&text).unwrap();
    });
    let dir = tempfile::tempdir().unwrap();
    let source = format!("tcp://{address}");
    let out = jmpp(
        &[
            "live",
            &source,
            "--listen",
            "6",
            "--start-time",
            "1457996400",
            "--csv-dir",
            "out",
        ],
        dir.path(),
    );
    server.join().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(stderr.contains("reconnected after"), "{stderr}");
    let events: Vec<serde_json::Value> = out
        .stdout
        .split(|&b| b == b'\n')
        .filter(|l| !l.is_empty())
        .map(|l| serde_json::from_slice(l).unwrap())
        .collect();
    let stats = events.last().unwrap();
    assert_eq!(stats["kind"], "stats");
    let bad = &stats["skipped_input"];
    assert!(bad["bad_frame"].as_u64().unwrap() >= 2, "{bad}");
    assert_eq!(bad["line_too_long"], 1, "{bad}");
    assert_eq!(bad["not_utf8"], 1, "{bad}");
    assert!(stats["feeds"]["connected"].as_u64().unwrap() >= 2);
    let states = |icao: &str| {
        events
            .iter()
            .filter(|e| e["kind"] == "state" && e["track"] == icao)
            .count()
    };
    assert_eq!(states("40621d"), 1);
    assert_eq!(states("4ca2d6"), 60);
}

/// JSON lines on standard input, one observation a line, are tracked as they come.
#[test]
fn json_lines_on_standard_input() {
    let dir = tempfile::tempdir().unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_jmpp"))
        .args(["live", "-", "--horizon", "1"])
        .current_dir(dir.path())
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    {
        let mut stdin = child.stdin.take().unwrap();
        for k in 0..10 {
            writeln!(
                stdin,
                "{{\"track_id\":\"a\",\"t\":{k},\"x\":{},\"y\":0,\"z\":100}}",
                5 * k
            )
            .unwrap();
        }
        writeln!(stdin, "not json").unwrap();
    }
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    assert_eq!(text.matches("\"kind\":\"state\"").count(), 10);
    assert_eq!(text.matches("\"kind\":\"prediction\"").count(), 10);
    assert!(text.contains("\"bad_frame\":1"), "{text}");
}

/// The telemetry log `tests/data/mavlink/flight.tlog`, as this code writes it: vehicle 1
/// circling (GLOBAL_POSITION_INT at 4 Hz for 60 s), an aircraft it hears (ADSB_VEHICLE at
/// 1 Hz) and heartbeats.
fn flight_tlog() -> Vec<u8> {
    use jmpp_io::mavlink::{adsb_vehicle, global_position, write_tlog_record};
    let header = mavlink::MavHeader {
        system_id: 1,
        component_id: 1,
        sequence: 0,
    };
    let t0 = 1_700_000_000.0;
    let mut log = Vec::new();
    for k in 0..240u32 {
        let t = t0 + f64::from(k) * 0.25;
        let a = f64::from(k) * 0.25 * 0.1;
        let (lat, lon) = (47.397 + 0.0009 * a.sin(), 8.545 + 0.0013 * a.cos());
        write_tlog_record(
            &mut log,
            t,
            header,
            &global_position(k * 250, lat, lon, 520.0 + 0.1 * f64::from(k)),
        )
        .unwrap();
        if k % 4 == 0 {
            let s = f64::from(k / 4);
            write_tlog_record(
                &mut log,
                t + 0.1,
                header,
                &adsb_vehicle(0x4b1805, 47.30 + 0.002 * s, 8.40, 3000.0),
            )
            .unwrap();
            write_tlog_record(
                &mut log,
                t + 0.2,
                header,
                &mavlink::dialects::common::MavMessage::HEARTBEAT(
                    mavlink::dialects::common::HEARTBEAT_DATA::DEFAULT,
                ),
            )
            .unwrap();
        }
    }
    log
}

/// The committed log is what the code writes (`UPDATE_FIXTURES=1` rewrites it); `jmpp track`
/// and `jmpp live` read it: the vehicle and the traffic it heard, heartbeats counted.
#[test]
fn a_mavlink_telemetry_log_is_tracked() {
    let path = common::data("mavlink/flight.tlog");
    let log = flight_tlog();
    if std::env::var_os("UPDATE_FIXTURES").is_some() {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, &log).unwrap();
    }
    assert_eq!(
        std::fs::read(&path).unwrap(),
        log,
        "regenerate with UPDATE_FIXTURES=1"
    );
    let dir = tempfile::tempdir().unwrap();
    let p = path.to_str().unwrap();
    let v = common::stdout_json(&jmpp(&["track", p, "--format", "json"], dir.path()));
    assert_eq!(v["tracks"], 2);
    assert_eq!(v["rows"], 360);
    assert_eq!(v["rows_used"], 300);
    assert_eq!(v["rows_skipped"]["not_position"], 60);
    let events = run_ok(&["live", p], dir.path());
    let text = String::from_utf8(events).unwrap();
    assert_eq!(
        text.matches("\"track\":\"mav1\",\"observed\":true").count(),
        240
    );
    assert_eq!(
        text.matches("\"track\":\"4b1805\",\"observed\":true")
            .count(),
        60
    );
}

/// A MAVLink link on loopback UDP (`udpin:`): the vehicle's positions are tracked as they
/// arrive.
#[test]
fn a_mavlink_udp_link_is_tracked() {
    let port = std::net::UdpSocket::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let dir = tempfile::tempdir().unwrap();
    let child = Command::new(env!("CARGO_BIN_EXE_jmpp"))
        .args(["live", &format!("udpin:127.0.0.1:{port}"), "--listen", "4"])
        .current_dir(dir.path())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let sender = std::net::UdpSocket::bind("127.0.0.1:0").unwrap();
    let header = mavlink::MavHeader {
        system_id: 3,
        component_id: 1,
        sequence: 0,
    };
    // Sent for 3 s, 20 a second: the first ones may arrive before jmpp listens.
    for k in 0..60u32 {
        let mut frame = Vec::new();
        let msg = jmpp_io::mavlink::global_position(k * 50, 47.0 + 1e-5 * f64::from(k), 8.0, 400.0);
        mavlink::write_versioned_msg(&mut frame, mavlink::MavlinkVersion::V2, header, &msg)
            .unwrap();
        let _ = sender.send_to(&frame, ("127.0.0.1", port));
        std::thread::sleep(Duration::from_millis(50));
    }
    let out = child.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    let states = text.matches("\"track\":\"mav3\",\"observed\":true").count();
    assert!(
        states >= 10,
        "{states} states: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// With a library that `jmpp profile --discover` saved, each track's last `centres` class
/// event of a replay equals what `jmpp profile --classes LIB` gives for the whole track
/// (class, samples and every squared distance, printed the same); `--save-classes` writes
/// the library in use, and with `--discover` the classes found online, which `--classes`
/// reads back.
#[test]
fn a_discovered_library_classifies_a_replay_as_the_batch_command() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    simulate(d, "5", "400");
    run_ok(
        &[
            "profile",
            "observations.csv",
            "--discover",
            "--save-classes",
            "lib.json",
        ],
        d,
    );
    run_ok(
        &[
            "profile",
            "observations.csv",
            "--classes",
            "lib.json",
            "--out",
            "batch.csv",
        ],
        d,
    );
    run_ok(
        &[
            "live",
            "observations.csv",
            "--classes",
            "lib.json",
            "--csv-dir",
            "live",
            "-o",
            "events.jsonl",
            "--save-classes",
            "saved.json",
        ],
        d,
    );
    let mut last: HashMap<String, csv::StringRecord> = HashMap::new();
    let mut r = csv::Reader::from_path(d.join("live/classes.csv")).unwrap();
    let live_header = r.headers().unwrap().clone();
    for rec in r.records() {
        let rec = rec.unwrap();
        assert_eq!(&rec[3], "centres");
        last.insert(rec[2].to_string(), rec);
    }
    let mut r = csv::Reader::from_path(d.join("batch.csv")).unwrap();
    let header = r.headers().unwrap().clone();
    let mut classified = 0;
    for rec in r.records() {
        let rec = rec.unwrap();
        let track = &rec[1];
        if rec[4].is_empty() {
            assert!(
                !last.contains_key(track),
                "track {track}: no class in batch"
            );
            continue;
        }
        classified += 1;
        let live = &last[track];
        assert_eq!(&live[5], &rec[4], "track {track}: class");
        assert_eq!(&live[4], &rec[3], "track {track}: samples");
        for (h, x) in header
            .iter()
            .zip(rec.iter())
            .filter(|(h, _)| h.starts_with("d2["))
        {
            let k = live_header.iter().position(|l| l == h).unwrap();
            assert_eq!(&live[k], x, "track {track}: {h}");
        }
    }
    assert!(classified >= 100, "{classified} tracks classified");
    assert_eq!(
        std::fs::read_to_string(d.join("saved.json"))
            .unwrap()
            .trim_end(),
        std::fs::read_to_string(d.join("lib.json"))
            .unwrap()
            .trim_end()
    );
    // Classes found online, saved, and read back as a library.
    run_ok(
        &[
            "live",
            "observations.csv",
            "--discover",
            "--segment",
            "60",
            "-o",
            "discovered.jsonl",
            "--save-classes",
            "online.json",
        ],
        d,
    );
    let events = std::fs::read_to_string(d.join("discovered.jsonl")).unwrap();
    let births = events
        .lines()
        .filter(|l| l.contains(r#""kind":"class_birth""#))
        .count();
    let library: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("online.json")).unwrap()).unwrap();
    let names = library["names"].as_array().unwrap();
    assert!(
        births >= names.len() && !names.is_empty(),
        "{births} births, {names:?}"
    );
    run_ok(
        &[
            "live",
            "observations.csv",
            "--classes",
            "online.json",
            "--segment",
            "60",
            "-o",
            "reclassified.jsonl",
        ],
        d,
    );
    let reclassified = std::fs::read_to_string(d.join("reclassified.jsonl")).unwrap();
    assert!(reclassified.contains(r#""by":"library""#));
}

/// A real flight as MAVLink telemetry: the development set's ArduCopter log
/// (`../shared/data/real/drone.csv`, not part of the repository, and its source states no
/// licence, so no converted copy is shipped) written as a `.tlog` of GLOBAL_POSITION_INT
/// messages (1e-7 degrees and millimetres, the log's own resolution), replayed by `jmpp live`:
/// the same states as `jmpp track` on the CSV. Reported as ignored, with the reason, without
/// the development set.
#[test]
#[cfg_attr(
    not(shared_real_data),
    ignore = "../shared/data/real was absent when the tests were built (development data, not in the repo)"
)]
fn a_real_flight_converted_to_a_tlog_gives_the_csv_states() {
    let csv_path = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/data/real/drone.csv");
    use jmpp_io::mavlink::{global_position, write_tlog_record};
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let mut r = csv::Reader::from_path(&csv_path).unwrap();
    let mut csv_out = String::from("track_id,t,lat,lon,alt_m\n");
    let mut log = Vec::new();
    let header = mavlink::MavHeader {
        system_id: 1,
        component_id: 1,
        sequence: 0,
    };
    let mut t0 = None;
    for rec in r.records() {
        let rec = rec.unwrap();
        let (t, lat, lon, alt): (f64, f64, f64, f64) = (
            rec[1].parse().unwrap(),
            rec[2].parse().unwrap(),
            rec[3].parse().unwrap(),
            rec[4].parse().unwrap(),
        );
        let t0 = *t0.get_or_insert(t);
        csv_out += &format!("mav1,{},{},{},{}\n", &rec[1], &rec[2], &rec[3], &rec[4]);
        let boot_ms = ((t - t0) * 1e3).round() as u32;
        write_tlog_record(
            &mut log,
            t,
            header,
            &global_position(boot_ms, lat, lon, alt),
        )
        .unwrap();
    }
    std::fs::write(d.join("flight.csv"), csv_out).unwrap();
    std::fs::write(d.join("flight.tlog"), &log).unwrap();
    run_ok(&["track", "flight.csv", "--out", "states.csv"], d);
    run_ok(
        &[
            "live",
            "flight.tlog",
            "--csv-dir",
            "live",
            "-o",
            "/dev/null",
        ],
        d,
    );
    let cols = ["x", "y", "z", "vx", "vy", "vz", "var_x", "var_vx"];
    let batch = numeric_rows(&d.join("states.csv"), &["track_id", "t"]);
    assert!(batch.len() > 1000, "{} states", batch.len());
    assert_close(
        &batch,
        &numeric_rows(&d.join("live/states.csv"), &["track_id", "t"]),
        &cols,
    );
}

/// The events of one source in a `jmpp live` events file, by kind, in order.
fn events_of(path: &Path, source: &str, kind: &str) -> Vec<serde_json::Value> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap())
        .filter(|e| e["source"] == source && e["kind"] == kind)
        .collect()
}

/// Every number in a JSON value, in order.
fn numbers(v: &serde_json::Value, out: &mut Vec<f64>) {
    match v {
        serde_json::Value::Number(n) => out.push(n.as_f64().unwrap()),
        serde_json::Value::Array(a) => a.iter().for_each(|x| numbers(x, out)),
        serde_json::Value::Object(o) => o.values().for_each(|x| numbers(x, out)),
        _ => {}
    }
}

/// A replayed track's profiles, classes and state uncertainty do not depend on the other files
/// in the run: recordings 3,300 km apart (the Netherlands and Egypt), the second with 30 % of
/// its rows missing, replayed alone and together, give the first file's tracks the same
/// profile and class events to 1e-9, and state events with the same speed and velocity
/// variance (rotation invariants: the output frame moves with the run's centroid, and says
/// so). Each track is filtered in a frame of its own and profiled at its own sampling.
#[test]
fn a_replayed_track_does_not_depend_on_the_other_files_in_the_run() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    common::two_far_recordings(d, 3, "170");
    let live = |inputs: &[&str], out: &str| {
        let mut args = vec!["live"];
        args.extend(inputs);
        args.extend(["--classes", "paper", "--segment", "80", "-o", out]);
        run_ok(&args, d);
    };
    live(&["a.csv"], "alone.jsonl");
    live(&["a.csv", "b.csv"], "both.jsonl");
    let close = |x: f64, y: f64, what: &str| {
        assert!(
            (x - y).abs() <= 1e-9 * x.abs().max(y.abs()).max(1e-300),
            "{what}: {x} alone, {y} with b.csv"
        )
    };
    for kind in ["profile", "class"] {
        let alone = events_of(&d.join("alone.jsonl"), "a.csv", kind);
        let both = events_of(&d.join("both.jsonl"), "a.csv", kind);
        assert_eq!(alone.len(), both.len(), "{kind} events");
        assert!(alone.len() >= 9, "{kind}: {} events", alone.len());
        for (a, b) in alone.iter().zip(&both) {
            assert_eq!((&a["track"], &a["class"]), (&b["track"], &b["class"]));
            let (mut x, mut y) = (Vec::new(), Vec::new());
            numbers(&a["profile"], &mut x);
            numbers(&a["posterior"], &mut x);
            numbers(&b["profile"], &mut y);
            numbers(&b["posterior"], &mut y);
            assert_eq!(x.len(), y.len());
            for (x, y) in x.into_iter().zip(y) {
                close(x, y, &format!("{kind} of track {}", a["track"]));
            }
        }
    }
    let alone = events_of(&d.join("alone.jsonl"), "a.csv", "state");
    let both = events_of(&d.join("both.jsonl"), "a.csv", "state");
    assert_eq!(alone.len(), 9 * 170);
    assert_eq!(alone.len(), both.len());
    let invariants = |e: &serde_json::Value| {
        let m = |i: usize| e["mean"][i].as_f64().unwrap();
        let c = |i: usize| e["cov"][i][i].as_f64().unwrap();
        (
            (m(3).powi(2) + m(4).powi(2) + m(5).powi(2)).sqrt(),
            c(0) + c(1) + c(2),
            c(3) + c(4) + c(5),
        )
    };
    for (a, b) in alone.iter().zip(&both) {
        let ((s, p, v), (s2, p2, v2)) = (invariants(a), invariants(b));
        close(s, s2, "speed");
        close(p, p2, "position variance");
        close(v, v2, "velocity variance");
    }
}
