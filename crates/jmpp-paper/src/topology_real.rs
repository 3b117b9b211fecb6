//! `jmpp reproduce topology-real`: predicted link states against recorded positions.
//!
//! The tracks of a recording (any file `jmpp track` reads) are cleaned as `jmpp track` cleans
//! them and filtered class-blind. At snapshots every `--every` seconds, each track with a
//! state within 30 s is predicted `h` = 1, 5, 10, 30 s ahead. Every pair whose estimated
//! distance is within twice the range is scored against the recorded positions at `t + h`
//! (linear between the two fixes around it, when they are at most `--max-gap` seconds apart;
//! otherwise the pair is not scored at that horizon). Links are judged on the horizontal
//! distance: AIS has no altitude and many ADS-B and FLARM rows lack it, which leaves the
//! vertical separation unknown to the model. Methods as in
//! [`crate::topology`]: class-blind, LET, persists and the base rate (no class-aware
//! predictor: a recording's tracks have no class statistics).

use crate::topology::{LinkScore, HORIZONS};
use clap::Args;
use jmpp_args::model::ModelArgs;
use jmpp_args::output::{print_json, Format};
use jmpp_core::filter::track_cleaning::{clean_track, CleaningSettings};
use jmpp_core::filter::tracking::{filter_track, predictor_for};
use jmpp_core::model::observation::Observation;
use jmpp_core::topology::forecast::{position_of, predict_to, velocity_of};
use jmpp_core::topology::link_expiration::link_expiration_time;
use jmpp_core::topology::link_probability::LinkQuadrature;
use jmpp_io::read_report::BadRows;
use jmpp_io::tracks::{read_tracks, ReadOptions};
use nalgebra::{Matrix3, Vector3};
use rayon::prelude::*;
use std::path::PathBuf;

/// Arguments of `jmpp reproduce topology-real`.
#[derive(Args, Debug)]
pub struct TopologyRealArgs {
    /// Recordings (CSV local or geodetic, gzip, SBS-1, AVR, Beast, .tlog).
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Disk range (m).
    #[arg(long)]
    pub range: f64,
    /// Seconds between snapshots.
    #[arg(long, default_value_t = 30.0)]
    pub every: f64,
    /// Longest gap between the fixes a recorded position at `t + h` is interpolated from (s).
    #[arg(long, default_value_t = 20.0)]
    pub max_gap: f64,
    /// Output format.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    pub format: Format,
    #[command(flatten)]
    pub model: ModelArgs,
}

/// The horizontal part of a separation: the vertical mean and spread set to 0 (a point mass
/// at the rules' floor), so that the 3D disk is the horizontal one.
fn horizontal(mut mean: Vector3<f64>, mut cov: Matrix3<f64>) -> (Vector3<f64>, Matrix3<f64>) {
    mean.z = 0.0;
    for k in 0..3 {
        cov[(2, k)] = 0.0;
        cov[(k, 2)] = 0.0;
    }
    (mean, cov)
}

/// The recorded position at `t`, linear between the fixes around it (at most `max_gap` s
/// apart); `None` outside the track or across a longer gap.
fn recorded_at(rows: &[Observation], t: f64, max_gap: f64) -> Option<Vector3<f64>> {
    let k = rows.partition_point(|r| r.t <= t);
    let before = rows[..k]
        .iter()
        .rev()
        .find_map(|r| Some((r.t, r.measurement?.position)))?;
    if before.0 == t {
        return Some(before.1);
    }
    let after = rows[k..]
        .iter()
        .find_map(|r| Some((r.t, r.measurement?.position)))?;
    if after.0 - before.0 > max_gap {
        return None;
    }
    let f = (t - before.0) / (after.0 - before.0);
    Some(before.1 + (after.1 - before.1) * f)
}

/// Scores per method (class-blind, LET, persists, base rate) and horizon.
pub fn compute(args: &TopologyRealArgs) -> anyhow::Result<(usize, Vec<Vec<LinkScore>>)> {
    let model = args.model.model()?;
    anyhow::ensure!(
        args.range.is_finite() && args.range > 0.0,
        "--range must be positive"
    );
    anyhow::ensure!(
        args.every.is_finite() && args.every > 0.0,
        "--every must be positive"
    );
    let set = read_tracks(
        &args.files,
        &ReadOptions {
            bad_rows: BadRows::skip_if(true),
            ..Default::default()
        },
    )?;
    let cleaning = CleaningSettings::default();
    let tracks: Vec<Vec<Observation>> = set
        .tracks
        .iter()
        .flat_map(|t| clean_track(&t.rows, &cleaning).0)
        .filter(|rows| rows.len() >= 2)
        .collect();
    let predictor = predictor_for(&model);
    let states: Vec<_> = tracks
        .par_iter()
        .map(|rows| filter_track(&predictor, rows))
        .collect();
    let t0 = tracks.iter().map(|r| r[0].t).fold(f64::INFINITY, f64::min);
    let t1 = tracks
        .iter()
        .map(|r| r.last().unwrap().t)
        .fold(f64::NEG_INFINITY, f64::max);
    anyhow::ensure!(t0.is_finite(), "no track with two rows");
    let snapshots: Vec<f64> = (0..)
        .map(|k| t0 + 30.0 + k as f64 * args.every)
        .take_while(|&t| t <= t1)
        .collect();
    let quadrature = LinkQuadrature::new();
    let range = args.range;
    let per: Vec<Vec<Vec<LinkScore>>> = snapshots
        .par_iter()
        .map(|&t| {
            let mut scores = vec![vec![LinkScore::default(); HORIZONS.len()]; 4];
            // Each track's latest state at or before t, within 30 s.
            let live: Vec<(usize, jmpp_core::filter::kalman::Gaussian)> = states
                .iter()
                .enumerate()
                .filter_map(|(i, s)| {
                    let k = s.partition_point(|(row, _)| tracks[i][*row].t <= t);
                    let (row, g) = *s.get(k.checked_sub(1)?)?;
                    let at = tracks[i][row].t;
                    (t - at <= 30.0).then(|| (i, predict_to(&model, &g, at, t)))
                })
                .collect();
            for (a, (i, gi)) in live.iter().enumerate() {
                for (j, gj) in &live[a + 1..] {
                    let mut dp = position_of(gi).mean - position_of(gj).mean;
                    let mut dv = velocity_of(gi) - velocity_of(gj);
                    dp.z = 0.0;
                    dv.z = 0.0;
                    if dp.norm() > 2.0 * range {
                        continue;
                    }
                    let let_s = link_expiration_time(&dp, &dv, range);
                    for (hi, &h) in HORIZONS.iter().enumerate() {
                        let (Some(pi), Some(pj)) = (
                            recorded_at(&tracks[*i], t + h, args.max_gap),
                            recorded_at(&tracks[*j], t + h, args.max_gap),
                        ) else {
                            continue;
                        };
                        let up = (pi - pj).xy().norm() <= range;
                        let (fi, fj) = (
                            position_of(&predict_to(&model, gi, t, t + h)),
                            position_of(&predict_to(&model, gj, t, t + h)),
                        );
                        let (mean, cov) = horizontal(fi.mean - fj.mean, fi.cov + fj.cov);
                        let p = quadrature.disk(&mean, &cov, range);
                        scores[0][hi].add(p, up);
                        scores[1][hi].add(if let_s >= h { 1.0 } else { 0.0 }, up);
                        scores[2][hi].add(if dp.norm() <= range { 1.0 } else { 0.0 }, up);
                    }
                }
            }
            scores
        })
        .collect();
    let mut scores = vec![vec![LinkScore::default(); HORIZONS.len()]; 4];
    for s in &per {
        for (a, b) in scores.iter_mut().zip(s) {
            for (x, y) in a.iter_mut().zip(b) {
                x.merge(y);
            }
        }
    }
    let blind: Vec<(usize, usize)> = scores[0].iter().map(|s| (s.pairs, s.up)).collect();
    for (base, (n, up)) in scores[3].iter_mut().zip(blind) {
        *base = LinkScore::constant(n, up);
    }
    Ok((tracks.len(), scores))
}

/// The methods of [`compute`], in order.
pub const METHODS: [&str; 4] = ["class-blind", "LET", "persists", "base rate"];

pub fn run(args: TopologyRealArgs) -> anyhow::Result<()> {
    let (tracks, scores) = compute(&args)?;
    match args.format {
        Format::Json => print_json(&serde_json::json!({
            "files": args.files,
            "range_m": args.range,
            "tracks": tracks,
            "methods": METHODS.iter().zip(&scores).map(|(m, s)| serde_json::json!({
                "method": m,
                "horizons": HORIZONS.iter().zip(s).map(|(h, s)| serde_json::json!({
                    "horizon_s": h, "pairs": s.pairs, "up": s.up, "brier": s.brier(),
                    "log_loss": s.log_loss(), "worst_bin_100": s.worst_bin(),
                })).collect::<Vec<_>>(),
            })).collect::<Vec<_>>(),
        })),
        Format::Table => {
            println!("{tracks} track pieces, disk of {} m", args.range);
            println!(
                "{:>8} {:>8} {:>8} {:>12} {:>8} {:>9} {:>10}",
                "horizon", "pairs", "up", "class-blind", "LET", "persists", "base rate"
            );
            for (hi, h) in HORIZONS.iter().enumerate() {
                println!(
                    "{:>6} s {:>8} {:>8} {:>12.4} {:>8.4} {:>9.4} {:>10.4}   worst bin {:.3}",
                    h,
                    scores[0][hi].pairs,
                    scores[0][hi].up,
                    scores[0][hi].brier(),
                    scores[1][hi].brier(),
                    scores[2][hi].brier(),
                    scores[3][hi].brier(),
                    scores[0][hi].worst_bin()
                );
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(clap::Parser)]
    struct Defaults {
        #[command(flatten)]
        model: ModelArgs,
    }

    /// Two tracks recorded once a second, 100 m apart and parting at 10 m/s, under a 1 km
    /// disk (out of range at 90 s): every method scores the same pairs, the class-blind Brier score at 10 s is below
    /// the base rate's and that of "persists", and positions across a gap longer than
    /// `--max-gap` are not scored.
    #[test]
    fn a_recorded_parting_pair_is_scored() {
        let dir = std::env::temp_dir().join(format!("jmpp-topology-real-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("pair.csv");
        let mut csv = String::from("track_id,t,x,y,z\n");
        for k in 0..120 {
            if (60..70).contains(&k) {
                continue;
            }
            let t = k as f64;
            csv += &format!(
                "a,{t},{},0,100\nb,{t},{},0,100\n",
                -50.0 - 5.0 * t,
                50.0 + 5.0 * t
            );
        }
        std::fs::write(&path, csv).unwrap();
        let args = TopologyRealArgs {
            files: vec![path],
            range: 1000.0,
            every: 5.0,
            max_gap: 5.0,
            format: Format::Json,
            model: <Defaults as clap::Parser>::parse_from(["defaults"]).model,
        };
        let (tracks, scores) = compute(&args).unwrap();
        std::fs::remove_dir_all(&dir).ok();
        assert_eq!(tracks, 2);
        let ten = 2;
        let n = scores[0][ten].pairs;
        assert!(n >= 10, "{n}");
        assert!(scores.iter().all(|m| m[ten].pairs == n));
        assert!(scores[0][ten].brier() < scores[3][ten].brier());
        assert!(scores[0][ten].brier() < scores[2][ten].brier());
        // Snapshots every 5 s from 30 s to 115 s, but none whose t + h falls in the gap.
        assert!(n < 18, "{n}");
    }
}
