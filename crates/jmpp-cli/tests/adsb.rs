//! ADS-B input end to end: AVR and SBS-1 files, and Beast from a live TCP source, through
//! `jmpp track`, every line or frame counted.

mod common;
use common::{data, jmpp, stdout_json};
use std::io::Write;

fn hex(s: &str) -> Vec<u8> {
    jmpp_io::adsb::frame_from_hex(s).unwrap()
}

/// Sun's worked example as `@`-timestamped AVR lines: one position resolved from the pair,
/// the identification and a parity-broken copy, a Mode A/C reply; times from --start-time.
#[test]
fn avr_file_with_start_time() {
    let dir = tempfile::tempdir().unwrap();
    let path = data("adsb/riddle.avr");
    let out = jmpp(
        &[
            "track",
            path.to_str().unwrap(),
            "--start-time",
            "2016-03-14T23:00:00Z",
            "--origin",
            "52.25,3.92",
            "--format",
            "json",
        ],
        dir.path(),
    );
    let v = stdout_json(&out);
    assert_eq!(v["rows"], 5);
    assert_eq!(v["rows_used"], 1);
    assert_eq!(v["rows_skipped"]["position_unresolved"], 1);
    assert_eq!(v["rows_skipped"]["not_position"], 2);
    assert_eq!(v["rows_skipped"]["undecodable"], 1);
    assert_eq!(v["tracks"], 1);
    let states = std::fs::read_to_string(dir.path().join("states.csv")).unwrap();
    let row: Vec<&str> = states.lines().nth(1).unwrap().split(',').collect();
    assert_eq!(row[0], "40621d");
    // 2016-03-14T23:00:00Z = 1457996400; the resolved (even) frame is 2 s later.
    assert_eq!(row[1].parse::<f64>().unwrap(), 1_457_996_402.0);
}

#[test]
fn sbs_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = data("adsb/two_aircraft.sbs");
    let out = jmpp(
        &["track", path.to_str().unwrap(), "--format", "json"],
        dir.path(),
    );
    let v = stdout_json(&out);
    assert_eq!(v["rows"], 7);
    assert_eq!(v["rows_used"], 4);
    assert_eq!(v["rows_skipped"]["not_position"], 3);
    assert_eq!(v["tracks"], 2);
}

/// A feed read whole by a batch command needs `--listen`: without it the command is refused
/// before it connects (a silent source would hang it for ever).
#[test]
fn a_tcp_source_without_listen_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = jmpp(&["track", "tcp://127.0.0.1:9"], dir.path());
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("tcp://127.0.0.1:9") && err.contains("--listen"),
        "{err}"
    );
    // Out of range, before connecting (these panicked in the deadline's arithmetic).
    for bad in ["-1", "nan", "inf", "1e20"] {
        let out = jmpp(
            &["track", "tcp://127.0.0.1:9", &format!("--listen={bad}")],
            dir.path(),
        );
        assert_eq!(out.status.code(), Some(1), "--listen {bad}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains("--listen must be 0 to 1e9 seconds"), "{err}");
    }
}

/// A Beast feed served on a loopback port, as readsb serves port 30005, read with
/// `tcp://HOST:PORT` until the peer closes.
#[test]
fn beast_from_a_live_tcp_source() {
    let listener = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let address = listener.local_addr().unwrap();
    let server = std::thread::spawn(move || {
        let (mut socket, _) = listener.accept().unwrap();
        let t0 = 1u64 << 40;
        let mut data =
            jmpp_io::adsb::beast::encode_frame(t0, 0x30, &hex("8D40621D58C386435CC412692AD6"));
        data.extend(jmpp_io::adsb::beast::encode_frame(
            t0 + 24_000_000,
            0x30,
            &hex("8D40621D58C382D690C8AC2863A7"),
        ));
        socket.write_all(&data).unwrap();
    });
    let dir = tempfile::tempdir().unwrap();
    let source = format!("tcp://{address}");
    let out = jmpp(
        &[
            "track",
            &source,
            "--listen",
            "30",
            "--start-time",
            "1457996400",
            "--format",
            "json",
        ],
        dir.path(),
    );
    server.join().unwrap();
    let v = stdout_json(&out);
    assert_eq!(v["rows"], 2);
    assert_eq!(v["rows_used"], 1);
    let states = std::fs::read_to_string(dir.path().join("states.csv")).unwrap();
    assert!(
        states
            .lines()
            .nth(1)
            .unwrap()
            .starts_with("40621d,1457996402"),
        "{states}"
    );
}

/// AVR and SBS-1 files are split into lines as bytes: an invalid UTF-8 byte and a line of
/// 200 KB are one bad row each (counted under --skip-bad; without it, an error naming the
/// line and quoting at most 100 bytes), and the good lines around them are used.
#[test]
fn invalid_bytes_and_endless_lines_in_text_files_are_bad_rows() {
    let dir = tempfile::tempdir().unwrap();
    let sbs = "MSG,3,1,1,4CA2D6,1,2016/03/14,23:00:0S.000,2016/03/14,23:00:0S.000,,35000,,,52.1,4.1,,,,,,0\n";
    let mut data = Vec::new();
    for s in 0..4 {
        data.extend(sbs.replace("0S", &format!("0{s}")).into_bytes());
        if s == 1 {
            data.extend(b"MSG,3,1,1,4CA2D6,1,2016/03/14,\xff\xfe\n");
            data.extend(std::iter::repeat_n(b'7', 200_000));
            data.push(b'\n');
        }
    }
    std::fs::write(dir.path().join("feed.sbs"), &data).unwrap();
    let out = jmpp(
        &["track", "feed.sbs", "--skip-bad", "--format", "json"],
        dir.path(),
    );
    let v = stdout_json(&out);
    assert_eq!(v["rows"], 6);
    assert_eq!(v["rows_used"], 4);
    assert_eq!(v["rows_skipped"]["not_utf8"], 1);
    assert_eq!(v["rows_skipped"]["line_too_long"], 1);
    let out = jmpp(&["track", "feed.sbs"], dir.path());
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("feed.sbs:3") && err.contains("not UTF-8"),
        "{err}"
    );
    // AVR: a line of 100 KB that is not a frame is quoted in at most 100 bytes.
    let mut avr = b"@0000000000008D40621D58C382D690C8AC2863A7;\n".to_vec();
    avr.extend(b"@".iter().chain(std::iter::repeat_n(&b'A', 60_000)));
    avr.extend(b";\n@00000000000\xff8D40621D58C382D690C8AC2863A7;\n");
    std::fs::write(dir.path().join("feed.avr"), &avr).unwrap();
    let out = jmpp(
        &["track", "feed.avr", "--start-time", "1457996400"],
        dir.path(),
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("feed.avr:2") && err.len() < 400, "{err}");
    let out = jmpp(
        &[
            "track",
            "feed.avr",
            "--start-time",
            "1457996400",
            "--skip-bad",
            "--format",
            "json",
        ],
        dir.path(),
    );
    let v = stdout_json(&out);
    assert_eq!(v["rows"], 3);
    assert_eq!(v["rows_skipped"]["not_utf8"], 1);
    assert_eq!(v["rows_skipped"]["bad_frame"], 1);
}
