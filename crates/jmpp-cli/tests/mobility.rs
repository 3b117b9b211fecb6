//! `jmpp mobility` end to end.

mod common;
use common::jmpp;
use std::io::Read;

fn two_tracks(dir: &std::path::Path) {
    let mut csv = String::from("track_id,t,x,y,z\n");
    for k in 0..20 {
        let t = k as f64;
        csv += &format!("a,{t},{},0,{}\n", 10.0 * t, 100.0 + t);
        if k >= 5 {
            csv += &format!("b,{t},-50,{},80\n", -3.0 * t);
        }
    }
    std::fs::write(dir.join("obs.csv"), csv).unwrap();
}

/// Observed positions as an ns-2 file: each node's first position, then at each sample the
/// three coordinates and a `setdest` to the next at the speed that arrives on time; the
/// positions file agrees with the samples, shifted to the box from the origin.
#[test]
fn observed_positions_become_an_ns2_trace() {
    let dir = tempfile::tempdir().unwrap();
    two_tracks(dir.path());
    let out = jmpp(
        &[
            "mobility",
            "obs.csv",
            "--positions",
            "observed",
            "-o",
            "trace.ns2",
            "--positions-csv",
            "positions.csv",
        ],
        dir.path(),
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(dir.path().join("trace.ns2")).unwrap();
    // Shifted by (-50, -57, 80): a starts at (50, 57, 20).
    assert!(text.contains("$node_(0) set X_ 50.0\n$node_(0) set Y_ 57.0\n$node_(0) set Z_ 20.0"));
    assert!(
        text.contains("$ns_ at 0.0 \"$node_(0) setdest 60.0 57.0 10.0\""),
        "{text}"
    );
    assert!(
        text.contains("$ns_ at 5.0 \"$node_(1) setdest 0.0 39.0 3.0\""),
        "{text}"
    );
    assert_eq!(text.matches("setdest").count(), 19 + 14);
    let positions = std::fs::read_to_string(dir.path().join("positions.csv")).unwrap();
    assert!(
        positions.contains("\n0,0.5,55.0,57.0,20.0\n"),
        "{positions}"
    );
    assert!(positions.contains("\n1,19.0,0.0,0.0,0.0\n"));
}

/// Estimated positions extended by 5 s of predictions, as BonnMotion: one gzip'd line per
/// node of `t x y z` waypoints and the parameters; an output over an input is refused.
#[test]
fn estimates_and_predictions_become_a_bonnmotion_scenario() {
    let dir = tempfile::tempdir().unwrap();
    two_tracks(dir.path());
    let out = jmpp(
        &[
            "mobility",
            "obs.csv",
            "--trace",
            "bonnmotion",
            "--predict",
            "5",
            "-o",
            "swarm",
        ],
        dir.path(),
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut lines = String::new();
    flate2::read::GzDecoder::new(
        std::fs::File::open(dir.path().join("swarm.movements.gz")).unwrap(),
    )
    .read_to_string(&mut lines)
    .unwrap();
    let lines: Vec<&str> = lines.lines().collect();
    assert_eq!(lines.len(), 2);
    assert_eq!(lines[0].split(' ').count(), 4 * (20 + 5));
    assert_eq!(lines[1].split(' ').count(), 4 * (15 + 5));
    let params = std::fs::read_to_string(dir.path().join("swarm.params")).unwrap();
    assert!(
        params.contains("nn=2\n") && params.contains("duration=24.0\n"),
        "{params}"
    );
    let refused = jmpp(&["mobility", "obs.csv", "-o", "obs.csv"], dir.path());
    assert_eq!(refused.status.code(), Some(1));
}
