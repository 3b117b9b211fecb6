//! Writers for filtered states, k-step predictions and simulation truth.
//!
//! Numbers are written in their shortest round-trip digits as Rust's `Display` writes them
//! ([`crate::float_text`]), so a file read back gives the same `f64` bit for bit, and the same
//! seed gives the same bytes.

use crate::csv_text::report_field;
use crate::float_text::{write_f64, write_u64};
use jmpp_core::filter::kalman::Gaussian;
use jmpp_core::sim::simulation::{Scenario, SimulatedTrack};
use std::io::{self, Write};

/// Header of the states CSV.
pub const STATES_HEADER: &str =
    "track_id,t,observed,x,y,z,vx,vy,vz,var_x,var_y,var_z,var_vx,var_vy,var_vz";
/// Header of the predictions CSV.
pub const PREDICTIONS_HEADER: &str =
    "track_id,t,horizon,t_pred,x,y,z,vx,vy,vz,var_x,var_y,var_z,var_vx,var_vy,var_vz";

fn write_gaussian(w: &mut impl Write, g: &Gaussian) -> io::Result<()> {
    for i in 0..6 {
        w.write_all(b",")?;
        write_f64(w, g.mean[i])?;
    }
    for i in 0..6 {
        w.write_all(b",")?;
        write_f64(w, g.cov[(i, i)])?;
    }
    w.write_all(b"\n")
}

/// The track id field, quoted and neutralised as [`report_field`] does, and the comma after it.
fn write_id(w: &mut impl Write, track_id: &str) -> io::Result<()> {
    w.write_all(report_field(track_id).as_bytes())?;
    w.write_all(b",")
}

/// Write one filtered (or smoothed) state row.
pub fn write_state_row(
    w: &mut impl Write,
    track_id: &str,
    t: f64,
    observed: bool,
    g: &Gaussian,
) -> io::Result<()> {
    write_id(w, track_id)?;
    write_f64(w, t)?;
    w.write_all(if observed { b",1" } else { b",0" })?;
    write_gaussian(w, g)
}

/// Write one prediction row: the estimate at `t` predicted `horizon` steps ahead to `t_pred`.
pub fn write_prediction_row(
    w: &mut impl Write,
    track_id: &str,
    t: f64,
    horizon: usize,
    t_pred: f64,
    g: &Gaussian,
) -> io::Result<()> {
    write_id(w, track_id)?;
    write_f64(w, t)?;
    w.write_all(b",")?;
    write_u64(w, horizon as u64)?;
    w.write_all(b",")?;
    write_f64(w, t_pred)?;
    write_gaussian(w, g)
}

/// Write the true states: `track_id,class,t,x,y,z,vx,vy,vz`.
pub fn write_truth_states(
    out: impl Write,
    scenario: &Scenario,
    tracks: &[SimulatedTrack],
) -> io::Result<()> {
    let mut w = io::BufWriter::new(out);
    writeln!(w, "track_id,class,t,x,y,z,vx,vy,vz")?;
    for tr in tracks {
        for (k, x) in tr.truth.iter().enumerate() {
            write!(w, "{},{},{}", tr.id, tr.class + 1, k as f64 * scenario.dt)?;
            for i in 0..6 {
                write!(w, ",{}", x[i])?;
            }
            writeln!(w)?;
        }
    }
    w.flush()
}

/// Write the true class and motion profile Θ of every track as JSON:
/// `{"scenario": .., "seed": .., "classes": [names], "tracks": [{"track_id", "class", "profile"}]}`
/// (classes numbered from 1 as in the paper).
pub fn write_truth_profiles(
    out: impl Write,
    scenario: &Scenario,
    seed: u64,
    tracks: &[SimulatedTrack],
) -> io::Result<()> {
    let value = serde_json::json!({
        "scenario": scenario.name,
        "seed": seed,
        "classes": scenario.classes.iter().map(|c| c.name.clone()).collect::<Vec<_>>(),
        "tracks": tracks.iter().map(|t| serde_json::json!({
            "track_id": t.id,
            "class": t.class + 1,
            "profile": t.profile,
        })).collect::<Vec<_>>(),
    });
    let mut w = io::BufWriter::new(out);
    serde_json::to_writer_pretty(&mut w, &value)?;
    writeln!(w)?;
    w.flush()
}

/// Create `path` for writing, the path in the error.
fn create(path: &std::path::Path) -> io::Result<std::fs::File> {
    std::fs::File::create(path)
        .map_err(|e| io::Error::new(e.kind(), format!("cannot create {}: {e}", path.display())))
}

/// Write a simulation's three files: the observations CSV, the true states
/// ([`write_truth_states`]) and the true classes and profiles ([`write_truth_profiles`]).
/// With `origin`, the observations are geodetic (`track_id,t,lat,lon,alt_m,label,source`,
/// the layout of recorded data, labelled with the true class), placed in the ENU frame about
/// it; the truth stays in that local frame.
pub fn write_simulation(
    scenario: &Scenario,
    seed: u64,
    tracks: &[SimulatedTrack],
    observations: &std::path::Path,
    truth: &std::path::Path,
    profiles: &std::path::Path,
    origin: Option<jmpp_core::model::geodesy::Geodetic>,
) -> io::Result<()> {
    let ids: Vec<String> = tracks.iter().map(|t| t.id.to_string()).collect();
    match origin {
        None => crate::observations::write_observations(
            create(observations)?,
            ids.iter()
                .zip(tracks)
                .map(|(id, t)| (id.as_str(), t.rows.as_slice())),
        )?,
        Some(origin) => write_geodetic_observations(
            create(observations)?,
            &jmpp_core::model::geodesy::EnuFrame::new(origin),
            scenario,
            tracks,
        )?,
    }
    write_truth_states(create(truth)?, scenario, tracks)?;
    write_truth_profiles(create(profiles)?, scenario, seed, tracks)?;
    Ok(())
}

/// Simulated observations as geodetic rows about `frame`'s origin, labelled with the true
/// class (`source` is `simulation`); a missing observation has empty coordinates, a
/// horizontal-only one an empty height.
pub fn write_geodetic_observations(
    out: impl Write,
    frame: &jmpp_core::model::geodesy::EnuFrame,
    scenario: &Scenario,
    tracks: &[SimulatedTrack],
) -> io::Result<()> {
    use jmpp_core::model::observation::ObservedAxes;
    let mut w = io::BufWriter::new(out);
    writeln!(w, "track_id,t,lat,lon,alt_m,label,source")?;
    for t in tracks {
        let label = crate::csv_text::report_field(&scenario.classes[t.class].name);
        for r in &t.rows {
            match &r.measurement {
                None => writeln!(w, "{},{},,,,{label},simulation", t.id, r.t)?,
                Some(m) => {
                    let p = &m.position;
                    let g = frame.to_geodetic(&[p.x, p.y, p.z]);
                    match m.axes {
                        ObservedAxes::All => writeln!(
                            w,
                            "{},{},{:.9},{:.9},{:.3},{label},simulation",
                            t.id, r.t, g.lat, g.lon, g.alt
                        )?,
                        ObservedAxes::Horizontal => {
                            let g = frame.to_geodetic(&[p.x, p.y, 0.0]);
                            writeln!(
                                w,
                                "{},{},{:.9},{:.9},,{label},simulation",
                                t.id, r.t, g.lat, g.lon
                            )?
                        }
                    }
                }
            }
        }
    }
    w.flush()
}
