//! `jmpp mobility`: tracks as a mobility trace for network simulators: an ns-2 movement file
//! (which ns-3's `Ns2MobilityHelper` reads) or BonnMotion's native format
//! ([`jmpp_io::mobility_trace`]), of the observed positions or of the filtered estimates,
//! optionally extended by predictions.

use crate::input::InputArgs;
use clap::{Args, ValueEnum};
use jmpp_args::model::ModelArgs;
use jmpp_args::output::create_file;
use jmpp_core::filter::kalman::Filter;
use jmpp_core::filter::tracking::{estimate_track, predictor_for};
use jmpp_core::model::observation::ObservedAxes;
use jmpp_io::mobility_trace::{
    ns2_position_at, write_bonnmotion, write_ns2, NodeTrajectory, TraceFrame,
};
use std::io::Write;
use std::path::PathBuf;

/// Trace formats.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum TraceFormat {
    /// ns-2 movement file (`setdest`), read by ns-3's `Ns2MobilityHelper`.
    Ns2,
    /// BonnMotion native format: `OUT.movements.gz` and `OUT.params`.
    Bonnmotion,
}

/// Which positions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum TracePositions {
    /// The measured positions (rows with a full 3D measurement).
    Observed,
    /// The filtered estimates at every row from the first measurement on.
    Estimated,
}

/// Arguments of `jmpp mobility`.
#[derive(Args, Debug)]
pub struct MobilityArgs {
    #[command(flatten)]
    pub input: InputArgs,
    /// Trace format.
    #[arg(long, value_enum, default_value_t = TraceFormat::Ns2)]
    pub trace: TraceFormat,
    /// Positions written.
    #[arg(long, value_enum, default_value_t = TracePositions::Estimated)]
    pub positions: TracePositions,
    /// With estimated positions: extend each track past its last estimate by this many
    /// seconds of predicted means, one a second.
    #[arg(long, default_value_t = 0.0)]
    pub predict: f64,
    /// Output: the ns-2 file, or the BonnMotion base name (`.movements.gz`, `.params` added).
    #[arg(long, short)]
    pub out: PathBuf,
    /// Also write the positions the trace gives at each sample and midway to the next
    /// (`node,t,x,y,z`, shifted frame, nodes numbered as in the trace): what a simulator
    /// replaying it must report at those times.
    #[arg(long)]
    pub positions_csv: Option<PathBuf>,
    #[command(flatten)]
    pub model: ModelArgs,
}

pub fn run(args: MobilityArgs) -> anyhow::Result<()> {
    let model = args.model.model()?;
    anyhow::ensure!(
        args.predict.is_finite() && (0.0..=86_400.0).contains(&args.predict),
        "--predict must be 0 to 86400 s, got {}",
        args.predict
    );
    anyhow::ensure!(
        args.predict == 0.0 || args.positions == TracePositions::Estimated,
        "--predict extends estimated positions: give --positions estimated"
    );
    let outputs: Vec<PathBuf> = match args.trace {
        TraceFormat::Ns2 => vec![args.out.clone()],
        TraceFormat::Bonnmotion => vec![
            suffixed(&args.out, ".movements.gz"),
            suffixed(&args.out, ".params"),
        ],
    };
    let mut named: Vec<(&str, &std::path::Path)> =
        outputs.iter().map(|p| ("--out", p.as_path())).collect();
    if let Some(p) = &args.positions_csv {
        named.push(("--positions-csv", p.as_path()));
    }
    jmpp_args::output::check_outputs(&args.input.files, &named)?;
    let busy = jmpp_args::output::working("mobility: filtering and writing");
    let input = args.input.read_clean()?;
    let predictor = predictor_for(&model);
    let mut nodes = Vec::with_capacity(input.tracks.len());
    let mut skipped_horizontal = 0usize;
    for t in &input.tracks {
        let mut samples: Vec<(f64, [f64; 3])> = Vec::new();
        match args.positions {
            TracePositions::Observed => {
                for r in &t.rows {
                    match &r.measurement {
                        Some(m) if m.axes == ObservedAxes::All => {
                            samples.push((r.t, [m.position.x, m.position.y, m.position.z]))
                        }
                        Some(_) => skipped_horizontal += 1,
                        None => {}
                    }
                }
            }
            TracePositions::Estimated => {
                let e = estimate_track(&model, &t.rows, false)?;
                for (i, g) in &e.states {
                    samples.push((t.rows[*i].t, [g.mean[0], g.mean[1], g.mean[2]]));
                }
                if let (Some(&(i, last)), true) = (e.states.last(), args.predict > 0.0) {
                    let t0 = t.rows[i].t;
                    let mut g = last;
                    let mut k = 1.0;
                    while k <= args.predict {
                        predictor.predict(&mut g, 1.0);
                        samples.push((t0 + k, [g.mean[0], g.mean[1], g.mean[2]]));
                        k += 1.0;
                    }
                }
            }
        }
        nodes.push(NodeTrajectory {
            name: t.id.clone(),
            samples,
        });
    }
    nodes.retain(|n| !n.samples.is_empty());
    let frame = TraceFrame::of(&nodes).ok_or_else(|| anyhow::anyhow!("no position to write"))?;
    match args.trace {
        TraceFormat::Ns2 => {
            let mut out = create_file(&outputs[0])?;
            write_ns2(&mut out, &nodes, &frame)?;
            out.finish()?;
        }
        TraceFormat::Bonnmotion => {
            let mut movements = create_file(&outputs[0])?;
            let mut gz =
                flate2::write::GzEncoder::new(&mut movements, flate2::Compression::default());
            let mut params = create_file(&outputs[1])?;
            write_bonnmotion(&mut gz, &mut params, &nodes, &frame)?;
            gz.finish()?.flush()?;
            movements.finish()?;
            params.finish()?;
        }
    }
    if let Some(p) = &args.positions_csv {
        let mut out = create_file(p)?;
        writeln!(out, "node,t,x,y,z")?;
        for (i, n) in nodes.iter().enumerate() {
            // Each sample and the midpoint to the next.
            let times = n.samples.iter().enumerate().flat_map(|(k, (t, _))| {
                let next = n.samples.get(k + 1).map(|(t1, _)| 0.5 * (t + t1));
                std::iter::once(*t).chain(next)
            });
            for t in times {
                let t = t - frame.time_offset;
                let q = ns2_position_at(n, &frame, t).expect("within the trace");
                writeln!(out, "{i},{t:?},{:?},{:?},{:?}", q[0], q[1], q[2])?;
            }
        }
        out.finish()?;
    }
    busy.finish_and_clear();
    eprintln!(
        "{} nodes, {} positions, {:.1} s, shifted by ({:.3}, {:.3}, {:.3}) m{}: {}",
        nodes.len(),
        nodes.iter().map(|n| n.samples.len()).sum::<usize>(),
        frame.duration,
        frame.offset[0],
        frame.offset[1],
        frame.offset[2],
        if skipped_horizontal > 0 {
            format!("; {skipped_horizontal} horizontal-only measurements left out")
        } else {
            String::new()
        },
        outputs
            .iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    );
    Ok(())
}

fn suffixed(base: &std::path::Path, suffix: &str) -> PathBuf {
    let mut s = base.as_os_str().to_owned();
    s.push(suffix);
    PathBuf::from(s)
}
