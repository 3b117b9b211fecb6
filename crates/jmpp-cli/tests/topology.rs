//! `jmpp topology` end to end.

mod common;
use common::{jmpp, stdout_json};

/// Two nodes 100 m apart, parting at 10 m/s along x, a third far away: with a 300 m range the
/// pair's link probability falls as the horizon grows, is near ½ at the LET of 20 s, its LET
/// in the links file is 20 s (to the filter's velocity error after 11 fixes), the far node is
/// in no link, and the most likely graph has two components at every horizon.
#[test]
fn two_parting_nodes_and_a_far_one() {
    let dir = tempfile::tempdir().unwrap();
    let mut csv = String::from("track_id,t,x,y,z\n");
    for k in 0..120 {
        let t = k as f64;
        csv += &format!("a,{t},{},0,100\n", -5.0 * t);
        csv += &format!("b,{t},{},0,100\n", 5.0 * t);
        csv += &format!("far,{t},50000,{},100\n", 3.0 * t);
    }
    // At t = 119 they are 1190 m apart; the snapshot is set where they are 100 m apart.
    std::fs::write(dir.path().join("obs.csv"), csv).unwrap();
    // Tracks of their first 11 s only: 100 m apart at t = 10.
    let text = std::fs::read_to_string(dir.path().join("obs.csv")).unwrap();
    let early: String = text
        .lines()
        .filter(|l| {
            l.starts_with("track_id")
                || l.split(',')
                    .nth(1)
                    .is_some_and(|t| t.parse::<f64>().is_ok_and(|t| t <= 10.0))
        })
        .map(|l| format!("{l}\n"))
        .collect();
    std::fs::write(dir.path().join("early.csv"), early).unwrap();
    let out = jmpp(
        &[
            "topology",
            "early.csv",
            "--range",
            "300",
            "--horizon",
            "0,10,20,30",
            "--format",
            "json",
            "--draws",
            "2000",
        ],
        dir.path(),
    );
    let v = stdout_json(&out);
    assert_eq!(v["snapshot_time"], 10.0);
    let horizons = v["horizons"].as_array().unwrap();
    let p: Vec<f64> = horizons
        .iter()
        .map(|h| {
            let links = h["links"].as_array().unwrap();
            assert!(
                links.iter().all(|l| l["a"] != "far" && l["b"] != "far"),
                "{links:?}"
            );
            links
                .first()
                .map_or(0.0, |l| l["probability"].as_f64().unwrap())
        })
        .collect();
    // Certain now, likely in 10 s, about even at the LET (a little under: in 3D more of a
    // Gaussian centred on the sphere lies outside it), unlikely 10 s later.
    assert!(p[0] > 0.999 && p[1] > 0.9, "{p:?}");
    assert!((0.2..0.5).contains(&p[2]) && p[3] < 0.3, "{p:?}");
    for w in p.windows(2) {
        assert!(w[1] <= w[0] + 1e-9, "{p:?}");
    }
    for h in horizons {
        assert!(h["components"].as_array().unwrap().len() >= 2);
        assert!(h["p_connected"].as_f64().unwrap() < 0.01);
    }
    let links = std::fs::read_to_string(dir.path().join("links.csv")).unwrap();
    let first = links.lines().nth(1).unwrap();
    let let_s: f64 = first.rsplit(',').next().unwrap().parse().unwrap();
    assert!((let_s - 20.0).abs() < 1.0, "{first}");
    // The one link up now: its 90% interval holds the LET of 20 s; its median is shorter (the
    // first exit of noisy paths comes before the straight line's), yet over 10 s.
    let live = v["lifetimes"]["links"].as_array().unwrap();
    assert_eq!(live.len(), 1, "{live:?}");
    let median = live[0]["median_s"].as_f64().unwrap();
    let interval: Vec<f64> = live[0]["interval_s"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert!((10.0..=21.0).contains(&median), "{live:?}");
    assert!(interval[0] <= median && median <= interval[1] && interval[0] < interval[1]);
    assert!(interval[0] < 20.0 && 20.0 < interval[1], "{live:?}");
    let file = std::fs::read_to_string(dir.path().join("lifetimes.csv")).unwrap();
    assert_eq!(file.lines().count(), 2, "{file}");
    assert!(file.lines().nth(1).unwrap().starts_with("a,b,"));
}

/// A link model is required, and one only; bad horizons and ranges are refused.
#[test]
fn settings_are_checked() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("o.csv"), "track_id,t,x,y,z\na,0,0,0,0\n").unwrap();
    for (args, message) in [
        (&["topology", "o.csv"][..], "give a link model"),
        (
            &[
                "topology",
                "o.csv",
                "--range",
                "1",
                "--path-loss",
                "20,-95,10,40,1,3,6",
            ],
            "give one",
        ),
        (&["topology", "o.csv", "--range=-1"], "--range must be"),
        (
            &[
                "topology",
                "o.csv",
                "--range",
                "10",
                "--lifetime-samples",
                "3",
            ],
            "--lifetime-samples",
        ),
        (
            &["topology", "o.csv", "--range", "10", "--horizon", "1e9"],
            "--horizon values",
        ),
        (
            &["topology", "o.csv", "--path-loss", "20,-95,10,40,0,3,6"],
            "reference distance",
        ),
    ] {
        let out = jmpp(args, dir.path());
        let err = String::from_utf8_lossy(&out.stderr);
        assert_ne!(out.status.code(), Some(0), "{args:?}");
        assert!(err.contains(message), "{args:?}: {err}");
    }
}

/// `jmpp live --topology-range`: a pair parting at 10 m/s from 10 m apart comes up, is
/// predicted to break, and goes down near t = 29, as events among the states.
#[test]
fn live_topology_events() {
    let dir = tempfile::tempdir().unwrap();
    let mut csv = String::from("track_id,t,x,y,z\n");
    for k in 0..60 {
        let t = k as f64;
        csv += &format!("a,{t},{},0,100\n", -5.0 - 5.0 * t);
        csv += &format!("b,{t},{},0,100\n", 5.0 + 5.0 * t);
    }
    std::fs::write(dir.path().join("obs.csv"), csv).unwrap();
    let out = jmpp(
        &[
            "live",
            "obs.csv",
            "--horizon",
            "0",
            "--topology-range",
            "300",
            "--csv-dir",
            "live",
        ],
        dir.path(),
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let kinds: Vec<(String, f64)> = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str::<serde_json::Value>(l).unwrap())
        .filter(|v| v["kind"].as_str().unwrap().starts_with("link"))
        .map(|v| {
            (
                v["kind"].as_str().unwrap().to_string(),
                v["t"].as_f64().unwrap(),
            )
        })
        .collect();
    assert_eq!(kinds.first().unwrap().0, "link_up", "{kinds:?}");
    assert!(kinds.iter().any(|k| k.0 == "link_break_predicted"));
    let (kind, t) = kinds.last().unwrap();
    assert!(kind == "link_down" && (t - 29.0).abs() <= 1.5, "{kinds:?}");
    // The same events, a row each, in live/links.csv.
    let rows = std::fs::read_to_string(dir.path().join("live/links.csv")).unwrap();
    let csv_kinds: Vec<&str> = rows
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(1).unwrap())
        .collect();
    assert_eq!(
        csv_kinds,
        kinds.iter().map(|k| k.0.as_str()).collect::<Vec<_>>()
    );
}
