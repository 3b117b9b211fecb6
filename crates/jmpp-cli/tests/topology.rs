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
    // The whole recording with the snapshot at t = 10 is the recording cut there: the rows
    // after the snapshot are not used (they used to leave every track out, each track's
    // last state being after it).
    let cut = |name: &str, at: Option<&str>| {
        let mut a = vec![
            "topology",
            name,
            "--range",
            "300",
            "--horizon",
            "0,10,20,30",
            "--draws",
            "2000",
            "--out",
            "cut-links.csv",
            "--lifetimes",
            "cut-life.csv",
            "--format",
            "json",
        ];
        if let Some(at) = at {
            a.extend(["--at", at]);
        }
        let v = stdout_json(&jmpp(&a, dir.path()));
        let files = ["cut-links.csv", "cut-life.csv"]
            .map(|f| std::fs::read_to_string(dir.path().join(f)).unwrap());
        (v["horizons"].clone(), files)
    };
    let whole = cut("obs.csv", Some("10"));
    assert_eq!(whole, cut("early.csv", None));
    assert_eq!(whole.0.as_array().unwrap().len(), 4);
    assert!(whole.1[0].lines().count() > 1, "{}", whole.1[0]);
}

/// With `--classes paper` on the paper's three classes, most tracks get their true class and
/// the class-aware link probabilities score a lower Brier score against the true positions
/// than the class-blind ones at 5 and 10 s (pairs that either method lists, a pair not listed
/// counting as probability 0).
#[test]
fn class_aware_links_beat_class_blind_ones_on_the_papers_classes() {
    let dir = tempfile::tempdir().unwrap();
    let out = jmpp(&["simulate", "--seed", "3", "--steps", "200"], dir.path());
    assert!(out.status.success());
    let run = |extra: &[&str], links: &str| {
        let mut a = vec![
            "topology",
            "observations.csv",
            "--range",
            "300",
            "--at",
            "150",
            "--horizon",
            "5,10,30",
            "--lifetime-samples",
            "0",
            "--draws",
            "0",
            "--format",
            "json",
            "--out",
            links,
        ];
        a.extend(extra);
        stdout_json(&jmpp(&a, dir.path()))
    };
    let blind = run(&[], "blind.csv");
    let aware = run(&["--classes", "paper"], "aware.csv");
    assert_eq!(blind["predictions"], "class-blind");
    let truth_text = std::fs::read_to_string(dir.path().join("truth.csv")).unwrap();
    let mut truth = std::collections::HashMap::new();
    let mut class = std::collections::HashMap::new();
    for l in truth_text.lines().skip(1) {
        let f: Vec<&str> = l.split(',').collect();
        let p: Vec<f64> = f[3..6].iter().map(|x| x.parse().unwrap()).collect();
        truth.insert((f[0].to_string(), f[2].parse::<f64>().unwrap() as i64), p);
        class.insert(f[0].to_string(), format!("class {}", f[1]));
    }
    let nodes = aware["nodes"].as_array().unwrap();
    assert_eq!(nodes.len(), 300);
    let right = nodes
        .iter()
        .filter(|n| n["class"].as_str() == Some(class[n["track_id"].as_str().unwrap()].as_str()))
        .count();
    println!("{right} of 300 tracks in their true class");
    assert!(right >= 255, "{right} of 300 in their true class");
    let read = |name: &str| {
        let mut by = std::collections::HashMap::new();
        for l in std::fs::read_to_string(dir.path().join(name))
            .unwrap()
            .lines()
            .skip(1)
        {
            let f: Vec<&str> = l.split(',').collect();
            by.insert(
                (f[0].to_string(), f[1].to_string(), f[2].to_string()),
                f[3].parse::<f64>().unwrap(),
            );
        }
        by
    };
    let (b, a) = (read("blind.csv"), read("aware.csv"));
    for h in ["5", "10", "30"] {
        let pairs: std::collections::BTreeSet<_> = b
            .keys()
            .chain(a.keys())
            .filter(|k| k.0 == h)
            .cloned()
            .collect();
        let t = 150 + h.parse::<i64>().unwrap();
        let (mut sb, mut sa) = (0.0, 0.0);
        for k in &pairs {
            let (p, q) = (&truth[&(k.1.clone(), t)], &truth[&(k.2.clone(), t)]);
            let d = ((p[0] - q[0]).powi(2) + (p[1] - q[1]).powi(2) + (p[2] - q[2]).powi(2)).sqrt();
            let up = if d <= 300.0 { 1.0 } else { 0.0 };
            sb += (b.get(k).copied().unwrap_or(0.0) - up).powi(2);
            sa += (a.get(k).copied().unwrap_or(0.0) - up).powi(2);
        }
        let n = pairs.len() as f64;
        println!(
            "h = {h} s: {n} pairs, Brier class-aware {:.4}, class-blind {:.4}",
            sa / n,
            sb / n
        );
        assert!(n > 100.0, "{n} pairs at {h} s");
        if h == "30" {
            continue;
        }
        assert!(
            sa / n < sb / n,
            "at {h} s: class-aware Brier {} against class-blind {}",
            sa / n,
            sb / n
        );
    }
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
        (
            &[
                "topology",
                "tcp://127.0.0.1:1",
                "--range",
                "10",
                "--classes",
                "paper",
            ],
            "is a live feed",
        ),
        (
            &[
                "topology",
                "o.csv",
                "--range",
                "10",
                "--classes",
                "lib.json",
            ],
            "lib.json",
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
