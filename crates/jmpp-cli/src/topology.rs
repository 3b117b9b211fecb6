//! `jmpp topology`: the predicted neighbour graph of the tracks at a snapshot time, at each
//! horizon: links with their probability under a link model, the link expiration time (LET)
//! beside each, expected degrees, components and the probability that the graph stays
//! connected; and for each link up at the snapshot its residual lifetime (median and 90%
//! interval from sampled trajectories) beside its LET. Predictions are class-blind, or with
//! `--classes` class-aware for every track that gets a class.

use crate::input::{CleanInput, InputArgs};
use clap::Args;
use jmpp_args::model::ModelArgs;
use jmpp_args::output::{create_file, print_json, Format};
use jmpp_core::classify::recorded::{classify_tracks, RecordedMethod};
use jmpp_core::classify::scorer::ClassLibrary;
use jmpp_core::filter::kalman::{Filter, Gaussian};
use jmpp_core::filter::tracking::{estimate_track, predictor_for};
use jmpp_core::model::linear::LinearModel;
use jmpp_core::predict::class_aware::{InputMoments, ProfileAwareKalman};
use jmpp_core::sim::simulation::Scenario;
use jmpp_core::topology::forecast::{position_of, predict_to, velocity_of};
use jmpp_core::topology::link_expiration::link_expiration_time;
use jmpp_core::topology::link_lifetime::{
    link_lifetime, sample_paths, sample_paths_with, LifetimeSettings, LinkLifetime, SampledPaths,
};
use jmpp_core::topology::link_model::{LinkModel, PathLoss};
use jmpp_core::topology::link_probability::LinkQuadrature;
use jmpp_core::topology::motion_sampler::SpikeAndSlabSteps;
use jmpp_core::topology::neighbour_graph::{model_reach, predicted_graph, PredictedGraph};
use jmpp_io::csv_text::report_field;
use jmpp_io::tracks::FramePolicy;
use rand::SeedableRng;
use rayon::prelude::*;
use std::io::Write;
use std::path::PathBuf;

/// Arguments of `jmpp topology`.
#[derive(Args, Debug)]
pub struct TopologyArgs {
    #[command(flatten)]
    pub input: InputArgs,
    /// Disk link model: nodes within this many metres (3D) are linked.
    #[arg(long)]
    pub range: Option<f64>,
    /// Path-loss link model instead of --range: `TX_DBM,NOISE_DBM,SNR_DB,PL0_DB,D0_M,N,SIGMA_DB`
    /// (transmit power, noise power, least SNR, path loss at the reference distance, reference
    /// distance, exponent, shadowing spread; Rappaport §4.9).
    #[arg(long, value_parser = parse_path_loss)]
    pub path_loss: Option<PathLoss>,
    /// Horizons (s) after the snapshot time, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "1,5,10,30")]
    pub horizon: Vec<f64>,
    /// Snapshot time (s, the data's clock); default: the latest filtered state of any track.
    /// Each track is predicted from its last state at or before it; later rows are not used.
    #[arg(long)]
    pub at: Option<f64>,
    /// Leave out tracks whose last state is older than this at the snapshot (s).
    #[arg(long, default_value_t = 60.0)]
    pub max_age: f64,
    /// Joint draws for the probability that the graph is connected.
    #[arg(long, default_value_t = 1000)]
    pub draws: usize,
    /// Seed of the draws.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Where to write every link at every horizon (CSV).
    #[arg(long, short, default_value = "links.csv")]
    pub out: PathBuf,
    /// Where to write the residual lifetime of every link up at the snapshot (CSV): median,
    /// 90% interval and LET.
    #[arg(long, default_value = "lifetimes.csv")]
    pub lifetimes: PathBuf,
    /// Trajectories sampled per node for the lifetimes (0: no lifetimes).
    #[arg(long, default_value_t = 300)]
    pub lifetime_samples: usize,
    /// Longest lifetime resolved (s); longer ones are reported as beyond it.
    #[arg(long, default_value_t = 60.0)]
    pub lifetime_horizon: f64,
    /// Class-aware predictions: `paper`, or a per-step class library file (as `jmpp profile
    /// --print-classes` writes). Each track is classified as `jmpp profile --classes` does
    /// (`jmpp-rate-aware`, each track in a frame of its own). A classified track's links come
    /// from its class's predictive Gaussian (the input moments of its Ψ_c, in 1 s steps from
    /// the class-blind state at the snapshot) and its lifetimes from trajectories of its
    /// class's motion model; a track left without a class is predicted class-blind.
    #[arg(long, value_name = "LIBRARY")]
    pub classes: Option<String>,
    /// Output format of the summary.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    pub format: Format,
    #[command(flatten)]
    pub model: ModelArgs,
}

fn parse_path_loss(s: &str) -> Result<PathLoss, String> {
    let v = crate::input::parse_numbers(s)?;
    let [transmit_power, noise_power, snr_min, reference_loss, reference_distance, exponent, shadowing] =
        v[..]
    else {
        return Err("expected TX_DBM,NOISE_DBM,SNR_DB,PL0_DB,D0_M,N,SIGMA_DB".into());
    };
    let p = PathLoss {
        transmit_power,
        noise_power,
        snr_min,
        reference_loss,
        reference_distance,
        exponent,
        shadowing,
    };
    p.validate()?;
    Ok(p)
}

/// Most tracks in one snapshot: the pairs grow as n², and each link's probability is a
/// quadrature.
const MAX_NODES: usize = 100_000;

pub fn run(args: TopologyArgs) -> anyhow::Result<()> {
    let model = args.model.model()?;
    let link = match (args.range, args.path_loss) {
        (Some(r), None) => {
            anyhow::ensure!(
                r.is_finite() && r > 0.0 && r <= 1e7,
                "--range must be within (0, 1e7] m, got {r}"
            );
            LinkModel::Disk { range: r }
        }
        (None, Some(p)) => LinkModel::PathLoss(p),
        (None, None) => anyhow::bail!("give a link model: --range METRES or --path-loss …"),
        (Some(_), Some(_)) => {
            anyhow::bail!("--range and --path-loss are two link models: give one")
        }
    };
    anyhow::ensure!(
        model_reach(&link).is_finite() && model_reach(&link) <= 1e8,
        "the path-loss settings give a range beyond 100,000 km"
    );
    anyhow::ensure!(
        !args.horizon.is_empty(),
        "--horizon needs at least one value"
    );
    for &h in &args.horizon {
        anyhow::ensure!(
            h.is_finite() && (0.0..=86_400.0).contains(&h),
            "--horizon values must be 0 to 86400 s, got {h}"
        );
    }
    anyhow::ensure!(
        args.max_age.is_finite() && args.max_age >= 0.0,
        "--max-age must be a non-negative number of seconds"
    );
    anyhow::ensure!(args.draws <= 1_000_000, "--draws must be at most 1,000,000");
    let lifetime = LifetimeSettings {
        samples: args.lifetime_samples.max(10),
        step: 1.0,
        horizon: args.lifetime_horizon,
    };
    lifetime
        .validate()
        .map_err(|e| anyhow::anyhow!("--lifetime-samples / --lifetime-horizon: {e}"))?;
    anyhow::ensure!(
        args.lifetime_samples == 0 || args.lifetime_samples >= 10,
        "--lifetime-samples must be 0 (none) or at least 10"
    );
    jmpp_args::output::check_outputs(
        &args.input.files,
        &[
            ("--out", args.out.as_path()),
            ("--lifetimes", args.lifetimes.as_path()),
        ],
    )?;
    let library = args
        .classes
        .as_deref()
        .map(|c| class_library(c, &args.input))
        .transpose()?;
    let busy = jmpp_args::output::working("topology: predicting links");
    let input = args.input.read_clean()?;
    let classes = library
        .map(|l| ClassAware::new(l, &args, &model, &input))
        .transpose()?;
    let class_of = |i: usize| classes.as_ref().and_then(|c| c.class_of[i]);
    anyhow::ensure!(
        args.at.is_none_or(f64::is_finite),
        "--at must be a finite time"
    );
    // Each track's last filtered state, and its last at or before --at where one is given
    // (the data after the snapshot is not used): (time, state) each.
    type Timed = Option<(f64, Gaussian)>;
    let states: Vec<(Timed, Timed)> = input
        .tracks
        .par_iter()
        .map(|t| {
            let e = estimate_track(&model, &t.rows, false)?;
            let timed = |k: usize| e.states.get(k).map(|&(i, g)| (t.rows[i].t, g));
            let last = e.states.len().checked_sub(1).and_then(timed);
            let at_snapshot = match args.at {
                None => last,
                Some(at) => e
                    .states
                    .partition_point(|&(i, _)| t.rows[i].t <= at)
                    .checked_sub(1)
                    .and_then(timed),
            };
            Ok((last, at_snapshot))
        })
        .collect::<Result<_, jmpp_core::filter::tracking::EstimationError>>()?;
    let latest = states
        .iter()
        .filter_map(|(last, _)| last.map(|(t, _)| t))
        .fold(f64::NEG_INFINITY, f64::max);
    anyhow::ensure!(latest.is_finite(), "no track has a filtered state");
    let at = args.at.unwrap_or(latest);
    let nodes: Vec<(usize, f64, Gaussian)> = states
        .iter()
        .enumerate()
        .filter_map(|(i, (_, s))| s.map(|(t, g)| (i, t, g)))
        .filter(|&(_, t, _)| at - t <= args.max_age)
        .collect();
    anyhow::ensure!(
        nodes.len() <= MAX_NODES,
        "{} tracks at the snapshot; at most {MAX_NODES}",
        nodes.len()
    );
    let quadrature = LinkQuadrature::new();
    let now: Vec<_> = nodes
        .iter()
        .map(|(_, t, g)| predict_to(&model, g, *t, at))
        .collect();
    let range_for_let = match link {
        LinkModel::Disk { range } => range,
        LinkModel::PathLoss(p) => p.range_at(0.0),
    };
    let mut graphs: Vec<(f64, PredictedGraph)> = Vec::new();
    for (k, &h) in args.horizon.iter().enumerate() {
        let forecasts: Vec<_> = nodes
            .iter()
            .zip(&now)
            .map(|(&(i, t, g), g_now)| match (&classes, class_of(i)) {
                (Some(ca), Some(c)) => {
                    position_of(&class_forecast(&ca.aware[c], &model, g_now, at, h))
                }
                _ => position_of(&predict_to(&model, &g, t, at + h)),
            })
            .collect();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(args.seed);
        rng.set_stream(k as u64);
        graphs.push((
            h,
            predicted_graph(&forecasts, &link, &quadrature, args.draws, &mut rng),
        ));
    }
    let id = |n: usize| input.tracks[nodes[n].0].id.as_str();
    let class_name =
        |i: usize| class_of(i).and_then(|c| classes.as_ref().map(|l| l.library.names[c].clone()));
    let let_of = |a: usize, b: usize| {
        let dp = position_of(&now[a]).mean - position_of(&now[b]).mean;
        let dv = velocity_of(&now[a]) - velocity_of(&now[b]);
        link_expiration_time(&dp, &dv, range_for_let)
    };
    // Lifetimes of the links up now (P ≥ ½ at the snapshot), by sampled trajectories of the
    // class-blind model.
    let live_links: Vec<(usize, usize, f64, LinkLifetime)> = if args.lifetime_samples > 0 {
        let present: Vec<_> = now.iter().map(position_of).collect();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(args.seed);
        rng.set_stream(u64::MAX);
        let graph = predicted_graph(&present, &link, &quadrature, 0, &mut rng);
        let live: Vec<(usize, usize, f64)> = graph
            .links
            .iter()
            .filter(|l| l.probability >= 0.5)
            .map(|l| (l.a, l.b, l.probability))
            .collect();
        let mut needed = vec![false; nodes.len()];
        for &(a, b, _) in &live {
            needed[a] = true;
            needed[b] = true;
        }
        let predictor = predictor_for(&model);
        let paths: Vec<Option<SampledPaths>> = needed
            .par_iter()
            .enumerate()
            .map(|(i, &need)| {
                need.then(|| {
                    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(args.seed);
                    rng.set_stream(1 << 32 | i as u64);
                    match (&classes, class_of(nodes[i].0)) {
                        (Some(ca), Some(c)) => {
                            sample_paths_with(&ca.motion[c], &now[i], &lifetime, &mut rng)
                        }
                        _ => sample_paths(&predictor, &now[i], &lifetime, &mut rng),
                    }
                })
            })
            .collect();
        live.into_iter()
            .filter_map(|(a, b, p)| {
                let (pa, pb) = (paths[a].as_ref()?, paths[b].as_ref()?);
                link_lifetime(pa, pb, range_for_let, &lifetime).map(|l| (a, b, p, l))
            })
            .collect()
    } else {
        Vec::new()
    };
    let mut out = create_file(&args.lifetimes)?;
    writeln!(out, "a,b,p_up_now,median_s,low_5_s,high_95_s,let_s")?;
    for (a, b, p, l) in &live_links {
        writeln!(
            out,
            "{},{},{p:?},{},{},{},{}",
            report_field(id(*a)),
            report_field(id(*b)),
            l.median,
            l.interval.0,
            l.interval.1,
            let_of(*a, *b)
        )?;
    }
    out.finish()?;
    let mut out = create_file(&args.out)?;
    writeln!(out, "horizon_s,a,b,probability,let_s")?;
    for (h, g) in &graphs {
        for l in &g.links {
            writeln!(
                out,
                "{h},{},{},{:?},{}",
                report_field(id(l.a)),
                report_field(id(l.b)),
                l.probability,
                let_of(l.a, l.b)
            )?;
        }
    }
    out.finish()?;
    let se = |p: f64, n: usize| (p * (1.0 - p) / n.max(1) as f64).sqrt();
    busy.finish_and_clear();
    match args.format {
        Format::Json => print_json(&serde_json::json!({
            "snapshot_time": at,
            "nodes": nodes.iter().map(|&(i, t, _)| serde_json::json!({"track_id": input.tracks[i].id, "last_state_t": t, "class": class_name(i)})).collect::<Vec<_>>(),
            "classes": args.classes,
            "predictions": if classes.is_some() { "class-aware where a track has a class, class-blind otherwise" } else { "class-blind" },
            "link_model": link,
            "independence": "node predictions independent; shadowing independent per pair and horizon",
            "horizons": graphs.iter().map(|(h, g)| serde_json::json!({
                "horizon_s": h,
                "links": g.links.iter().map(|l| serde_json::json!({"a": id(l.a), "b": id(l.b), "probability": l.probability, "let_s": let_of(l.a, l.b)})).collect::<Vec<_>>(),
                "expected_links": g.links.iter().map(|l| l.probability).sum::<f64>(),
                "expected_degree": g.expected_degree,
                "components": g.components.iter().map(|c| c.iter().map(|&n| id(n)).collect::<Vec<_>>()).collect::<Vec<_>>(),
                "p_connected": g.connected,
                "p_connected_se": se(g.connected, g.draws),
                "pairs_evaluated": g.pairs_evaluated,
            })).collect::<Vec<_>>(),
            "links_file": args.out,
            "lifetimes": {
                "model": if classes.is_some() { "trajectories sampled from each track's class's motion model (class-blind where it has none)" } else { "class-blind trajectories, sampled" },
                "samples": args.lifetime_samples,
                "horizon_s": args.lifetime_horizon,
                "links": live_links.iter().map(|(a, b, p, l)| serde_json::json!({"a": id(*a), "b": id(*b), "p_up_now": p, "median_s": finite(l.median), "interval_s": [finite(l.interval.0), finite(l.interval.1)], "let_s": finite(let_of(*a, *b))})).collect::<Vec<_>>(),
                "file": args.lifetimes,
            },
        })),
        Format::Table => {
            println!(
                "{} nodes at t = {at} (tracks with a state within {} s); link model: {}",
                nodes.len(),
                args.max_age,
                match link {
                    LinkModel::Disk { range } => format!("disk of {range} m"),
                    LinkModel::PathLoss(p) => format!(
                        "path loss, median range {:.0} m, shadowing {} dB",
                        p.range_at(0.0),
                        p.shadowing
                    ),
                }
            );
            if let Some(ClassAware { library, .. }) = &classes {
                let mut counts = vec![0usize; library.len()];
                for &(i, _, _) in &nodes {
                    if let Some(c) = class_of(i) {
                        counts[c] += 1;
                    }
                }
                let classified: usize = counts.iter().sum();
                println!(
                    "class-aware predictions for {classified} of {} nodes ({}): {}",
                    nodes.len(),
                    args.classes.as_deref().unwrap_or_default(),
                    library
                        .names
                        .iter()
                        .zip(&counts)
                        .map(|(n, k)| format!("{n} {k}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                );
            }
            println!(
                "{:>9} {:>7} {:>10} {:>11} {:>15}",
                "horizon", "links", "E[links]", "components", "P(connected)"
            );
            for (h, g) in &graphs {
                println!(
                    "{:>7} s {:>7} {:>10.2} {:>11} {:>8.3} ± {:.3}",
                    h,
                    g.links.len(),
                    g.links.iter().map(|l| l.probability).sum::<f64>(),
                    g.components.len(),
                    g.connected,
                    se(g.connected, g.draws)
                );
            }
            if !live_links.is_empty() {
                let mut medians: Vec<f64> = live_links.iter().map(|l| l.3.median).collect();
                medians.sort_by(f64::total_cmp);
                println!(
                    "{} links up now; median residual lifetime {} s (of their medians; beyond {} s is inf)",
                    live_links.len(),
                    medians[medians.len() / 2],
                    args.lifetime_horizon
                );
            }
            println!(
                "every link at every horizon, with its LET: {}; lifetimes: {}",
                args.out.display(),
                args.lifetimes.display()
            );
        }
    }
    Ok(())
}

/// The library `--classes` names, checked: `paper` or a per-step library file; and the input
/// must be files, which `--classes` reads twice.
fn class_library(classes: &str, input: &InputArgs) -> anyhow::Result<ClassLibrary> {
    if let Some(feed) = input
        .files
        .iter()
        .find(|p| p.to_str().is_some_and(|p| p.starts_with("tcp://")))
    {
        anyhow::bail!(
            "--classes reads the input twice (each track is classified in a frame of its \
             own); {} is a live feed: record it to a file first (`jmpp live` follows feeds)",
            feed.display()
        );
    }
    if classes == "paper" {
        return Ok(ClassLibrary::from_scenario(&Scenario::paper()));
    }
    let (library, record) = jmpp_io::library::read_library_file(std::path::Path::new(classes))?;
    anyhow::ensure!(
        record.is_none(),
        "{classes}: its classes were learned by --discover from rate-invariant profiles \
         (velocity changes over windows of at least {} s), not per-step ones, so their Ψ_c do \
         not give per-step input moments; --classes takes `paper` or a per-step library (one \
         written with `jmpp profile --print-classes`)",
        jmpp_core::profile::reference_step::PROFILE_SPACING
    );
    Ok(library)
}

/// What `--classes` adds: each track's class, and per class the time update of its
/// predictive Gaussian and its motion model, in steps of [`CLASS_STEP`].
struct ClassAware {
    library: ClassLibrary,
    /// The class of every input track (`None`: too short to classify).
    class_of: Vec<Option<usize>>,
    aware: Vec<ProfileAwareKalman>,
    motion: Vec<SpikeAndSlabSteps>,
}

impl ClassAware {
    /// Classify the tracks of `input` (read again, each in a frame of its own, as `jmpp
    /// profile` classifies them) and set up each class's predictors.
    fn new(
        library: ClassLibrary,
        args: &TopologyArgs,
        model: &LinearModel,
        input: &CleanInput,
    ) -> anyhow::Result<Self> {
        let mut own = args.input.clone();
        own.frame = FramePolicy::PerTrack;
        let own = own.read_clean()?;
        anyhow::ensure!(
            own.tracks.len() == input.tracks.len()
                && own
                    .tracks
                    .iter()
                    .zip(&input.tracks)
                    .all(|(a, b)| a.id == b.id),
            "the tracks read in their own frames are not those read in the common frame"
        );
        let classified = classify_tracks(
            &own.tracks,
            model,
            &library,
            RecordedMethod::RateAware,
            args.seed,
        )?;
        // A track too short for a profile has no class (and is predicted class-blind).
        let class_of = classified
            .tracks
            .iter()
            .map(|c| {
                let p = c.posterior.as_ref()?;
                (0..p.len())
                    .filter(|&c| p[c].is_finite())
                    .max_by(|&a, &b| p[a].total_cmp(&p[b]))
            })
            .collect();
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(args.seed);
        rng.set_stream(u64::MAX - 1);
        let (aware, motion) = library
            .priors
            .iter()
            .map(|p| {
                let m = InputMoments::of_class(p, library.gamma, CLASS_STEP, 4000, &mut rng);
                (
                    ProfileAwareKalman::new(model, m, CLASS_STEP),
                    SpikeAndSlabSteps::new(*p, library.gamma, model, CLASS_STEP),
                )
            })
            .unzip();
        Ok(ClassAware {
            library,
            class_of,
            aware,
            motion,
        })
    }
}

/// The step of the class-aware predictions and trajectories (s): the paper's, which its
/// classes' Ψ_c describe.
const CLASS_STEP: f64 = 1.0;

/// The class-aware predictive Gaussian `h` seconds after the snapshot `at`, from the
/// class-blind state `now` at `at`: whole steps of [`CLASS_STEP`] by the class's time update,
/// and what is left of `h` by the class-blind model (the class's moments are for one step).
fn class_forecast(
    aware: &ProfileAwareKalman,
    model: &LinearModel,
    now: &Gaussian,
    at: f64,
    h: f64,
) -> Gaussian {
    let steps = (h / CLASS_STEP + 1e-9).floor();
    let mut g = *now;
    for _ in 0..steps as u64 {
        aware.predict(&mut g, CLASS_STEP);
    }
    let done = steps * CLASS_STEP;
    predict_to(model, &g, at + done, at + h)
}

/// A number for JSON: infinite values (a lifetime beyond the horizon, a LET that never ends)
/// as null.
fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}
