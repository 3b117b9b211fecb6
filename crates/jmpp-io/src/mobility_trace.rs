//! Trajectories as mobility traces for network simulators.
//!
//! * **ns-2 movement file** (the ns-2 manual, ch. 16 "Mobile networking in ns", `setdest`),
//!   which ns-3 reads with `Ns2MobilityHelper`: each node's first position by
//!   `$node_(i) set X_ …`/`Y_`/`Z_`, then for each later sample a
//!   `$ns_ at t "$node_(i) setdest x y speed"` issued at the previous sample's time with the
//!   horizontal speed that arrives at `t`, so the node moves in straight lines between
//!   samples and is at each sample at its time. ns-2's `setdest` is horizontal; the altitude
//!   is set at each sample's time (a step, not a ramp). Each sample sets all three
//!   coordinates at its time (`$ns_ at t "$node_(i) set X_ x"`, then `Y_`, `Z_`), the
//!   horizontal ones at the point the node arrives at anyway: ns-3's helper (3.37) schedules
//!   a timed `set` with the other coordinates as they stood when the file was read, so a lone
//!   `set Z_` would send the node back to its first x and y. A node that does not move
//!   between two samples gets `setdest` with speed 0 (stop).
//! * **BonnMotion native format** (BonnMotion documentation, "Native format"): a gzip'd
//!   `.movements.gz` with one line per node of `t x y z` waypoints (3D, `J=3D` in the
//!   parameters), and a `.params` file with the scenario's extent, duration and node count.
//!
//! Both want positions in a box from the origin, so every position is shifted by the least
//! coordinate of the run (written as `offset` in the BonnMotion parameters and as a comment
//! in the ns-2 file), and times start at the first sample of the run (`time_offset`).

use std::io::{self, Write};

/// One node's trajectory: samples `(t, [x, y, z])` in time order.
#[derive(Clone, Debug, PartialEq)]
pub struct NodeTrajectory {
    /// Name (written as a comment; nodes are numbered in order).
    pub name: String,
    /// Samples, strictly increasing in time.
    pub samples: Vec<(f64, [f64; 3])>,
}

/// The shift that puts every sample in the box from the origin, and the first time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TraceFrame {
    /// Subtracted from every position (m).
    pub offset: [f64; 3],
    /// Subtracted from every time (s).
    pub time_offset: f64,
    /// Extent of the shifted positions (m).
    pub extent: [f64; 3],
    /// Last shifted time (s).
    pub duration: f64,
}

impl TraceFrame {
    /// The frame of `nodes`; `None` when there is no sample.
    pub fn of(nodes: &[NodeTrajectory]) -> Option<TraceFrame> {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        let (mut t0, mut t1) = (f64::INFINITY, f64::NEG_INFINITY);
        for (t, p) in nodes.iter().flat_map(|n| &n.samples) {
            t0 = t0.min(*t);
            t1 = t1.max(*t);
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        t0.is_finite().then(|| TraceFrame {
            offset: lo,
            time_offset: t0,
            extent: [hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]],
            duration: t1 - t0,
        })
    }
}

/// Write `nodes` as an ns-2 movement file (shifted by `frame`).
pub fn write_ns2(
    out: &mut impl Write,
    nodes: &[NodeTrajectory],
    frame: &TraceFrame,
) -> io::Result<()> {
    writeln!(
        out,
        "# jmpp mobility trace: positions shifted by ({}, {}, {}) m, times by {} s",
        frame.offset[0], frame.offset[1], frame.offset[2], frame.time_offset
    )?;
    for (i, node) in nodes.iter().enumerate() {
        let shift = |(t, p): &(f64, [f64; 3])| {
            (
                t - frame.time_offset,
                [
                    p[0] - frame.offset[0],
                    p[1] - frame.offset[1],
                    p[2] - frame.offset[2],
                ],
            )
        };
        let Some(first) = node.samples.first().map(shift) else {
            continue;
        };
        writeln!(out, "# node {i}: {}", node.name.replace(['\n', '\r'], " "))?;
        let (_, p) = first;
        writeln!(out, "$node_({i}) set X_ {:?}", p[0])?;
        writeln!(out, "$node_({i}) set Y_ {:?}", p[1])?;
        writeln!(out, "$node_({i}) set Z_ {:?}", p[2])?;
        let shifted: Vec<(f64, [f64; 3])> = node.samples.iter().map(shift).collect();
        for (k, &(t, p)) in shifted.iter().enumerate() {
            for (axis, v) in ["X_", "Y_", "Z_"].iter().zip(p) {
                writeln!(out, "$ns_ at {t:?} \"$node_({i}) set {axis} {v:?}\"")?;
            }
            if let Some(&(t1, p1)) = shifted.get(k + 1) {
                let horizontal = (p1[0] - p[0]).hypot(p1[1] - p[1]);
                let speed = if horizontal > 0.0 {
                    horizontal / (t1 - t)
                } else {
                    0.0
                };
                writeln!(
                    out,
                    "$ns_ at {t:?} \"$node_({i}) setdest {:?} {:?} {speed:?}\"",
                    p1[0], p1[1]
                )?;
            }
        }
    }
    Ok(())
}

/// Write `nodes` in BonnMotion's native format: the movements (to be gzip'd by the caller)
/// and the parameters.
pub fn write_bonnmotion(
    movements: &mut impl Write,
    params: &mut impl Write,
    nodes: &[NodeTrajectory],
    frame: &TraceFrame,
) -> io::Result<()> {
    for node in nodes {
        let mut first = true;
        for (t, p) in &node.samples {
            if !first {
                write!(movements, " ")?;
            }
            first = false;
            write!(
                movements,
                "{:?} {:?} {:?} {:?}",
                t - frame.time_offset,
                p[0] - frame.offset[0],
                p[1] - frame.offset[1],
                p[2] - frame.offset[2]
            )?;
        }
        writeln!(movements)?;
    }
    writeln!(params, "model=jmpp")?;
    writeln!(params, "ignore=0.0")?;
    writeln!(params, "x={:?}", frame.extent[0])?;
    writeln!(params, "y={:?}", frame.extent[1])?;
    writeln!(params, "z={:?}", frame.extent[2])?;
    writeln!(params, "duration={:?}", frame.duration)?;
    writeln!(params, "nn={}", nodes.len())?;
    writeln!(params, "circular=false")?;
    writeln!(params, "J=3D")?;
    writeln!(
        params,
        "offset={:?},{:?},{:?},{:?}",
        frame.offset[0], frame.offset[1], frame.offset[2], frame.time_offset
    )?;
    Ok(())
}

/// The position of a trace at time `t` (shifted frame) as a simulator replaying the ns-2 file
/// has it: horizontal by linear interpolation between samples, altitude held from the last
/// sample at or before `t`.
pub fn ns2_position_at(node: &NodeTrajectory, frame: &TraceFrame, t: f64) -> Option<[f64; 3]> {
    let s = &node.samples;
    let t = t + frame.time_offset;
    let k = s.partition_point(|(ts, _)| *ts <= t);
    if k == 0 {
        return None;
    }
    let (t0, p0) = s[k - 1];
    let mut p = p0;
    if let Some(&(t1, p1)) = s.get(k) {
        let f = (t - t0) / (t1 - t0);
        p[0] = p0[0] + f * (p1[0] - p0[0]);
        p[1] = p0[1] + f * (p1[1] - p0[1]);
    }
    Some([
        p[0] - frame.offset[0],
        p[1] - frame.offset[1],
        p[2] - frame.offset[2],
    ])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn nodes() -> Vec<NodeTrajectory> {
        vec![
            NodeTrajectory {
                name: "a".into(),
                samples: vec![
                    (10.0, [0.0, 0.0, 100.0]),
                    (11.0, [3.0, 4.0, 101.0]),
                    (13.0, [3.0, 4.0, 101.0]),
                ],
            },
            NodeTrajectory {
                name: "b".into(),
                samples: vec![(10.5, [-5.0, 2.0, 90.0]), (12.5, [-1.0, 2.0, 90.0])],
            },
        ]
    }

    #[test]
    fn ns2_lines_arrive_at_each_sample() {
        let n = nodes();
        let frame = TraceFrame::of(&n).unwrap();
        assert_eq!(frame.offset, [-5.0, 0.0, 90.0]);
        assert_eq!(frame.time_offset, 10.0);
        let mut out = Vec::new();
        write_ns2(&mut out, &n, &frame).unwrap();
        let text = String::from_utf8(out).unwrap();
        assert!(text.contains("$node_(0) set X_ 5.0\n$node_(0) set Y_ 0.0\n$node_(0) set Z_ 10.0"));
        // 5 m in 1 s from t = 0, then a stop, and the altitude set at t = 1.
        assert!(
            text.contains("$ns_ at 0.0 \"$node_(0) setdest 8.0 4.0 5.0\""),
            "{text}"
        );
        assert!(text.contains(
            "$ns_ at 1.0 \"$node_(0) set X_ 8.0\"\n$ns_ at 1.0 \"$node_(0) set Y_ 4.0\"\n\
             $ns_ at 1.0 \"$node_(0) set Z_ 11.0\"\n$ns_ at 1.0 \"$node_(0) setdest 8.0 4.0 0.0\""
        ));
        assert!(text.contains("$ns_ at 0.5 \"$node_(1) setdest 4.0 2.0 2.0\""));
        let p = ns2_position_at(&n[0], &frame, 0.5).unwrap();
        assert_eq!(p, [6.5, 2.0, 10.0]);
    }

    #[test]
    fn bonnmotion_lines_hold_every_waypoint() {
        let n = nodes();
        let frame = TraceFrame::of(&n).unwrap();
        let (mut m, mut p) = (Vec::new(), Vec::new());
        write_bonnmotion(&mut m, &mut p, &n, &frame).unwrap();
        let m = String::from_utf8(m).unwrap();
        let lines: Vec<&str> = m.lines().collect();
        assert_eq!(lines.len(), 2);
        assert_eq!(lines[1], "0.5 0.0 2.0 0.0 2.5 4.0 2.0 0.0");
        let p = String::from_utf8(p).unwrap();
        assert!(p.contains("nn=2\n") && p.contains("duration=3.0\n") && p.contains("J=3D\n"));
    }
}
