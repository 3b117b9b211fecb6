//! `jmpp live --http` and `jmpp map` end to end: a real server on 127.0.0.1 (port chosen by
//! the system), a real HTTP client on raw sockets, every wait bounded.
#![cfg(feature = "http")]

mod common;

use std::io::{BufRead, BufReader, Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::Duration;

/// Every wait of these tests ends after this long.
const BOUND: Duration = Duration::from_secs(120);

/// 300 tracks of 60 s of the paper's scenario, as geodetic rows about Amsterdam.
fn geodetic_recording(dir: &Path) {
    let out = common::jmpp(
        &[
            "simulate",
            "--steps",
            "60",
            "--origin",
            "52.3,4.76",
            "-o",
            "geo.csv",
            "--truth",
            "truth.csv",
            "--profiles",
            "truth.json",
        ],
        dir,
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// A `jmpp live --http` run: its address once its input has ended.
struct Served {
    child: Child,
    address: SocketAddr,
}

impl Served {
    /// `jmpp live geo.csv --http …` with the paper's classes and 5-step predictions.
    fn start(dir: &Path, extra: &[&str]) -> Served {
        let mut args = vec![
            "live",
            "geo.csv",
            "--http",
            "127.0.0.1:0",
            "--horizon",
            "5",
            "--classes",
            "paper",
            "--segment",
            "20",
            "-o",
            "events.jsonl",
        ];
        args.extend_from_slice(extra);
        Served::start_with(dir, &args)
    }

    /// `jmpp ARGS` (a `live --http` command), once it has said where it serves and that its
    /// input has ended.
    fn start_with(dir: &Path, args: &[&str]) -> Served {
        let mut child = Command::new(env!("CARGO_BIN_EXE_jmpp"))
            .args(args)
            .current_dir(dir)
            .stderr(Stdio::piped())
            .stdout(Stdio::null())
            .spawn()
            .expect("run jmpp");
        let stderr = child.stderr.take().unwrap();
        let (tx, rx) = mpsc::channel();
        std::thread::spawn(move || {
            for line in BufReader::new(stderr).lines() {
                let Ok(line) = line else { break };
                if tx.send(line).is_err() {
                    break;
                }
            }
        });
        let mut address = None;
        loop {
            let line = rx
                .recv_timeout(BOUND)
                .expect("jmpp live says where it serves");
            if let Some(a) = line.strip_prefix("serving the map on http://") {
                address = Some(a.trim_end_matches('/').parse().unwrap());
            }
            if line.starts_with("input ended") {
                break;
            }
        }
        Served {
            child,
            address: address.expect("an address"),
        }
    }

    /// SIGTERM; the run ends cleanly.
    fn stop(mut self) {
        let status = Command::new("kill")
            .args(["-TERM", &self.child.id().to_string()])
            .status()
            .unwrap();
        assert!(status.success());
        let (tx, rx) = mpsc::channel();
        let mut child = std::mem::replace(&mut self.child, Command::new("true").spawn().unwrap());
        std::thread::spawn(move || tx.send(child.wait()).unwrap());
        let exit = rx
            .recv_timeout(BOUND)
            .expect("jmpp live ends on SIGTERM")
            .unwrap();
        assert!(exit.success(), "{exit:?}");
    }
}

impl Drop for Served {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn connect(address: SocketAddr) -> TcpStream {
    let s = TcpStream::connect_timeout(&address, BOUND).unwrap();
    s.set_read_timeout(Some(BOUND)).unwrap();
    s.set_write_timeout(Some(BOUND)).unwrap();
    s
}

/// Send `request` as it is; the status and the body of the answer.
fn raw(address: SocketAddr, request: &[u8]) -> (u16, String) {
    let mut s = connect(address);
    s.write_all(request).unwrap();
    let mut answer = Vec::new();
    // The server may close before reading all of an oversized request.
    let _ = s.read_to_end(&mut answer);
    let text = String::from_utf8_lossy(&answer).to_string();
    let status = text
        .split(' ')
        .nth(1)
        .and_then(|c| c.parse().ok())
        .unwrap_or_else(|| panic!("no status in {text:?}"));
    let body = text
        .split_once("\r\n\r\n")
        .map_or(String::new(), |(_, b)| b.to_string());
    (status, body)
}

fn get(address: SocketAddr, path: &str) -> (u16, String) {
    raw(
        address,
        format!("GET {path} HTTP/1.1\r\nHost: localhost\r\nConnection: close\r\n\r\n").as_bytes(),
    )
}

fn get_json(address: SocketAddr, path: &str) -> serde_json::Value {
    let (status, body) = get(address, path);
    assert_eq!(status, 200, "{path}: {body}");
    serde_json::from_str(&body).unwrap_or_else(|e| panic!("{path}: {e}: {body}"))
}

/// One server-sent event: its `event`, `id` and `data` fields.
#[derive(Debug, Default, PartialEq)]
struct Sse {
    event: String,
    id: Option<u64>,
    data: String,
}

/// Open the event stream with `headers` and read `n` events.
fn sse(address: SocketAddr, path: &str, headers: &str, n: usize) -> Vec<Sse> {
    let mut s = connect(address);
    write!(s, "GET {path} HTTP/1.1\r\nHost: localhost\r\n{headers}\r\n").unwrap();
    let mut reader = BufReader::new(s);
    let mut line = String::new();
    reader.read_line(&mut line).unwrap();
    assert!(line.starts_with("HTTP/1.1 200"), "{line}");
    // Headers.
    loop {
        line.clear();
        reader.read_line(&mut line).unwrap();
        if line == "\r\n" {
            break;
        }
    }
    // The body is chunked: chunk sizes are lines of hex digits; events are `field: value`
    // lines ended by an empty line.
    let mut events = Vec::new();
    let mut current = Sse::default();
    while events.len() < n {
        line.clear();
        assert!(reader.read_line(&mut line).unwrap() > 0, "the stream ended");
        let l = line.trim_end_matches(['\r', '\n']);
        if let Some(v) = l
            .strip_prefix("event: ")
            .or_else(|| l.strip_prefix("event:"))
        {
            current.event = v.to_string();
        } else if let Some(v) = l.strip_prefix("id: ").or_else(|| l.strip_prefix("id:")) {
            current.id = Some(v.parse().unwrap());
        } else if let Some(v) = l.strip_prefix("data: ").or_else(|| l.strip_prefix("data:")) {
            current.data = v.to_string();
        } else if l.is_empty() && !current.event.is_empty() {
            events.push(std::mem::take(&mut current));
        }
    }
    events
}

/// The documents say what the engine has: as many aircraft as live tracks, each track's
/// newest state as in the events file, the class posterior per library class; the event
/// stream gives, after a Last-Event-ID, exactly the events that followed it, and tells a
/// client whose id is older than the replay buffer how many it missed; bad requests get 4xx
/// and change nothing; SIGTERM ends the run cleanly.
#[test]
fn the_http_api_serves_what_the_engine_has() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    geodetic_recording(d);
    let basemap = r#"{"type":"FeatureCollection","features":[{"type":"Feature","properties":{},
        "geometry":{"type":"LineString","coordinates":[[4.7,52.3],[4.8,52.31]]}}]}"#;
    std::fs::write(d.join("coast.geojson"), basemap).unwrap();
    let served = Served::start(d, &["--http-replay", "100", "--basemap", "coast.geojson"]);
    let a = served.address;

    let stats = get_json(a, "/api/stats");
    assert_eq!(stats["engine"]["observations"], 18_000);
    assert_eq!(stats["live_tracks"], 300);
    assert_eq!(stats["now"], 59.0);
    let aircraft = get_json(a, "/data/aircraft.json");
    assert_eq!(aircraft["now"], 59.0);
    assert_eq!(aircraft["messages"], 18_000);
    let list = aircraft["aircraft"].as_array().unwrap();
    assert_eq!(list.len(), 300);
    for ac in list {
        for field in [
            "hex", "lat", "lon", "alt_geom", "gs", "track", "seen", "seen_pos",
        ] {
            assert!(!ac[field].is_null(), "{field} in {ac}");
        }
        assert!((ac["lat"].as_f64().unwrap() - 52.3).abs() < 0.5, "{ac}");
        assert!(
            ac["hex"].as_str().unwrap().starts_with('~'),
            "simulated ids are not ICAO"
        );
    }

    // Track 0's state is the newest state event of track 0 in the events file.
    let events: Vec<serde_json::Value> = std::fs::read_to_string(d.join("events.jsonl"))
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let last_state = events
        .iter()
        .rev()
        .find(|e| e["kind"] == "state" && e["track"] == "0")
        .unwrap();
    let track = get_json(a, "/api/tracks/0");
    assert_eq!(track["t"], last_state["t"]);
    for i in 0..3 {
        assert_eq!(track["enu"][i], last_state["mean"][i]);
    }
    let posterior = track["posterior"].as_object().unwrap();
    assert_eq!(posterior.len(), 3);
    let total: f64 = posterior.values().map(|p| p.as_f64().unwrap()).sum();
    assert!((total - 1.0).abs() < 1e-9, "{posterior:?}");
    assert!(track["profile"].is_object(), "{track}");
    let (status, body) = get(a, "/api/tracks/no-such-track");
    assert_eq!(status, 404, "{body}");
    let classes = get_json(a, "/api/classes");
    let live_in_classes: u64 = classes["classes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["live_tracks"].as_u64().unwrap())
        .sum::<u64>()
        + classes["unclassified"].as_u64().unwrap();
    assert_eq!(live_in_classes, 300);

    // After Last-Event-ID N − 10: the last ten events, in order, as the events file has them.
    let last = stats["last_seq"].as_u64().unwrap();
    assert_eq!(last + 1, events.len() as u64);
    let tail = sse(
        a,
        "/api/events",
        &format!("Last-Event-ID: {}\r\n", last - 10),
        10,
    );
    for (k, e) in tail.iter().enumerate() {
        let seq = last - 9 + k as u64;
        assert_eq!(e.id, Some(seq));
        let expected = &events[seq as usize];
        assert_eq!(e.event, expected["kind"].as_str().unwrap());
        assert_eq!(
            serde_json::from_str::<serde_json::Value>(&e.data).unwrap(),
            *expected
        );
    }
    // Only state events, from the query (a first connection): the same as filtering the file.
    let from = last - 99;
    let state_events: Vec<&serde_json::Value> = events[from as usize + 1..]
        .iter()
        .filter(|e| e["kind"] == "state")
        .collect();
    assert!(!state_events.is_empty(), "the last 99 events hold states");
    let got = sse(
        a,
        &format!("/api/events?last_event_id={from}&kinds=state"),
        "",
        state_events.len(),
    );
    for (g, e) in got.iter().zip(&state_events) {
        assert_eq!(g.event, "state");
        assert_eq!(g.id, e["seq"].as_u64());
    }
    // Older than the 100 events kept: told how many are gone, then the oldest kept.
    let gone = sse(a, "/api/events", "Last-Event-ID: 0\r\n", 2);
    assert_eq!(gone[0].event, "resync");
    let missed: serde_json::Value = serde_json::from_str(&gone[0].data).unwrap();
    assert_eq!(missed["missed"], last - 100);
    assert_eq!(gone[1].id, Some(last - 99));

    // Bad requests: 4xx, and nothing changes.
    let before = get(a, "/api/stats").1;
    assert_eq!(raw(a, b"NONSENSE\r\n\r\n").0, 400);
    let huge = format!(
        "GET /api/stats HTTP/1.1\r\nHost: localhost\r\nX-Big: {}\r\n\r\n",
        "x".repeat(1 << 20)
    );
    let status = raw(a, huge.as_bytes()).0;
    assert!((400..500).contains(&status), "oversized headers: {status}");
    let post = raw(
        a,
        b"POST /api/stats HTTP/1.1\r\nHost: localhost\r\nContent-Length: 2\r\nConnection: close\r\n\r\n{}",
    );
    assert_eq!(post.0, 405);
    let bad_id = raw(
        a,
        b"GET /api/events HTTP/1.1\r\nHost: localhost\r\nLast-Event-ID: soon\r\nConnection: close\r\n\r\n",
    );
    assert_eq!(bad_id.0, 400, "{}", bad_id.1);
    assert_eq!(get(a, "/api/events?kinds=nonsense").0, 400);
    assert_eq!(get(a, "/api/tracks/%ZZ").0, 404);
    assert_eq!(get(a, "/nowhere").0, 404);
    assert_eq!(get(a, "/api/stats").1, before);
    let metrics = get(a, "/metrics").1;
    assert!(metrics.contains("jmpp_live_tracks 300\n"), "{metrics}");
    assert!(metrics.contains("jmpp_observations_total 18000\n"));
    let rejected: f64 = metrics
        .lines()
        .find_map(|l| l.strip_prefix("jmpp_http_rejected_total "))
        .unwrap()
        .parse()
        .unwrap();
    assert!(rejected >= 5.0, "{metrics}");
    assert_eq!(get(a, "/basemap.geojson"), (200, basemap.to_string()));
    let receiver = get_json(a, "/data/receiver.json");
    assert_eq!(receiver["refresh"], 1000);
    assert!(receiver["lat"].is_number() && receiver["lon"].is_number());
    let (status, page) = get(a, "/");
    assert_eq!(status, 200);
    assert!(page.contains("<canvas") && !page.contains("http://") && !page.contains("https://"));

    served.stop();
    // The run ended its tracks: the events file ends with their track ends.
    let after = std::fs::read_to_string(d.join("events.jsonl")).unwrap();
    let ends = after
        .lines()
        .filter(|l| l.contains("\"track_end\""))
        .count();
    assert_eq!(ends, 300);
}

/// `jmpp map` writes one HTML file with the view at the time asked inside it: the tracks live
/// then, each at its state at or before that time; it fetches nothing.
#[test]
fn jmpp_map_writes_a_self_contained_page() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    geodetic_recording(d);
    let out = common::jmpp(
        &[
            "map",
            "geo.csv",
            "--at",
            "30",
            "--horizon",
            "3",
            "--out",
            "m.html",
        ],
        d,
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let said = String::from_utf8_lossy(&out.stdout);
    assert!(said.contains("300 tracks at t = 30.0 s"), "{said}");
    let page = std::fs::read_to_string(d.join("m.html")).unwrap();
    assert!(!page.contains("http://") && !page.contains("https://"));
    let start = page.find("window.JMPP_SNAPSHOT = ").unwrap() + "window.JMPP_SNAPSHOT = ".len();
    let end = start + page[start..].find("};").unwrap() + 1;
    let snapshot: serde_json::Value = serde_json::from_str(&page[start..end]).unwrap();
    let tracks = snapshot["tracks"]["tracks"].as_array().unwrap();
    assert_eq!(tracks.len(), 300);
    for t in tracks {
        assert_eq!(t["t"], 30.0);
        assert_eq!(t["predictions"].as_array().unwrap().len(), 3);
        let key = t["key"].as_str().unwrap();
        assert_eq!(snapshot["details"][key]["t"], 30.0);
    }
    assert!(snapshot["tracks"]["origin"].is_array());
}

/// A basemap that is not GeoJSON is refused before anything is served or written, naming the
/// file and where it went wrong.
#[test]
fn a_bad_basemap_is_refused_with_its_line() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    geodetic_recording(d);
    std::fs::write(
        d.join("bad.geojson"),
        "{\"type\": \"FeatureCollection\",\n  \"features\": [,]}\n",
    )
    .unwrap();
    std::fs::write(d.join("list.geojson"), "[1, 2]\n").unwrap();
    for (file, says) in [("bad.geojson", "line 2"), ("list.geojson", "field type")] {
        let out = common::jmpp(
            &[
                "live",
                "geo.csv",
                "--http",
                "127.0.0.1:0",
                "--basemap",
                file,
                "-o",
                "e.jsonl",
            ],
            d,
        );
        assert!(!out.status.success());
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(file) && err.contains(says), "{err}");
        assert!(!err.contains("serving"), "{err}");
        assert!(!d.join("e.jsonl").exists(), "nothing written");
    }
}

/// ADS-B tracks are listed as readsb lists them: the ICAO address as `hex`, `adsb_icao`, and
/// the callsign the recording identified, padded to 8 characters, as `flight`.
#[test]
fn adsb_tracks_have_their_address_and_callsign() {
    let dir = tempfile::tempdir().unwrap();
    let sbs = common::data("adsb/two_aircraft.sbs");
    let served = Served::start_with(
        dir.path(),
        &["live", sbs.to_str().unwrap(), "--http", "127.0.0.1:0"],
    );
    let doc = get_json(served.address, "/data/aircraft.json");
    let mut seen: Vec<(String, Option<String>, String)> = doc["aircraft"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| {
            (
                a["hex"].as_str().unwrap().to_string(),
                a["flight"].as_str().map(str::to_string),
                a["type"].as_str().unwrap().to_string(),
            )
        })
        .collect();
    seen.sort();
    assert_eq!(
        seen,
        vec![
            ("40621d".into(), None, "adsb_icao".into()),
            ("4ca2d6".into(), Some("RYR1AB  ".into()), "adsb_icao".into()),
        ]
    );
    served.stop();
}
