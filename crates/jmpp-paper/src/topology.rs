//! `jmpp reproduce topology`: predicted link states and lifetimes against the truth, on
//! simulated swarms (`scenarios/topology-*.toml`).
//!
//! At snapshots every 10 s (from 20 s to 61 s before the end), each object's filtered state is
//! predicted to `t + h`, `h` = 1, 5, 10, 30 s, and every pair whose estimated distance at `t`
//! is within twice the range is scored (a selection made from the estimates, never from the
//! truth) by four methods:
//!
//! * **class-aware**: the link probability of the class-aware predictive Gaussians (the
//!   object's true class known; [`ProfileAwareKalman`] with the class's input moments);
//! * **class-sampled**: the fraction of trajectory pairs in range at `t + h`, each trajectory
//!   drawn from the paper's motion model itself (a profile from the true class's prior,
//!   spike-and-slab pulses; [`SpikeAndSlabSteps`]), started from a draw of the class-blind
//!   filtered state (the class-aware filter's moment-matched state is itself miscalibrated:
//!   its worst reliability bin at 1 s, where the state's error dominates, is 0.14 on the open
//!   swarm, against 0.03 for the class-blind state);
//! * **class-blind**: the same as class-aware, from the class-blind predictor;
//! * **LET**: up while the link expiration time of the estimated positions and velocities
//!   lasts (probability 1 or 0);
//! * **persists**: the link state at `t` by the estimates, unchanged;
//!
//! beside the **base rate** (the fraction of pairs up at `t + h`, the same for every pair),
//! the score that a constant answer gets. Brier score and log loss (probabilities clipped to
//! `[1e-4, 1 − 1e-4]`, so that 0/1 answers have a finite loss); reliability in ten bins.
//!
//! Lifetimes: for each pair in range at `t` in the truth, the true residual lifetime is the
//! first whole second at which it is out of range, capped at 61 s ("outlived the 60 s
//! horizon"); the predicted median and 90 % interval come from
//! [`jmpp_core::topology::link_lifetime`] (trajectories sampled by the class-aware and the
//! class-blind one-step Gaussians, and by the motion model), the LET rounded up to the second, and "persists" says 61 s.

use clap::Args;
use jmpp_args::model::ModelArgs;
use jmpp_args::output::{create_dir, create_file, print_json, progress, Format};
use jmpp_core::classify::scorer::ClassLibrary;
use jmpp_core::filter::kalman::{Filter, Gaussian};
use jmpp_core::filter::tracking::{filter_track, predictor_for};
use jmpp_core::model::linear::LinearModel;
use jmpp_core::predict::class_aware::{InputMoments, ProfileAwareKalman};
use jmpp_core::sim::simulation::{simulate, Scenario};
use jmpp_core::topology::forecast::{position_of, velocity_of};
use jmpp_core::topology::link_expiration::link_expiration_time;
use jmpp_core::topology::link_lifetime::{
    link_lifetime, sample_paths, sample_paths_with, sampled_link_probability, LifetimeSettings,
};
use jmpp_core::topology::link_probability::LinkQuadrature;
use jmpp_core::topology::motion_sampler::SpikeAndSlabSteps;
use jmpp_plot::{line_chart, Chart, Series, Style};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use std::io::Write;
use std::path::PathBuf;

/// The shipped scenarios.
pub const SCENARIOS: [(&str, &str); 4] = [
    (
        "topology-open.toml",
        include_str!("../../../scenarios/topology-open.toml"),
    ),
    (
        "topology-swarm.toml",
        include_str!("../../../scenarios/topology-swarm.toml"),
    ),
    (
        "topology-formation.toml",
        include_str!("../../../scenarios/topology-formation.toml"),
    ),
    (
        "topology-mixed.toml",
        include_str!("../../../scenarios/topology-mixed.toml"),
    ),
];

/// Horizons scored (s).
pub const HORIZONS: [f64; 4] = [1.0, 5.0, 10.0, 30.0];
/// The methods, in report order.
pub const METHODS: [&str; 6] = [
    "class-aware",
    "class-sampled",
    "class-blind",
    "LET",
    "persists",
    "base rate",
];
/// Index of each method in [`METHODS`] (and, but for the base rate, in the lifetimes).
const AWARE: usize = 0;
const SAMPLED: usize = 1;
const BLIND: usize = 2;
const LET: usize = 3;
const PERSISTS: usize = 4;
const BASE_RATE: usize = 5;
/// The methods with a predictive distribution: the reliability diagram's.
const PREDICTIVE: [usize; 3] = [AWARE, SAMPLED, BLIND];
/// Seconds between snapshots.
const SNAPSHOT_EVERY: usize = 10;
/// Lifetimes are resolved to this many seconds; a longer one is reported as one more.
const LIFETIME_HORIZON: f64 = 60.0;
/// Seed offset of the trajectory samples.
const LIFETIME_SEED_OFFSET: u64 = 5_000_011;
/// Seed offset of the trajectories of the motion model itself.
const MOTION_SEED_OFFSET: u64 = 7_000_003;
/// Seed offset of the Monte Carlo draws behind the class moments.
const CLASS_MOMENTS_SEED_OFFSET: u64 = 3_000_017;

/// Arguments of `jmpp reproduce topology`.
#[derive(Args, Debug)]
pub struct TopologyArgs {
    /// Scenario files (default: the four shipped `scenarios/topology-*.toml`).
    #[arg(long)]
    pub scenario: Vec<PathBuf>,
    /// Disk range (m).
    #[arg(long, default_value_t = 300.0)]
    pub range: f64,
    /// Trajectories per object for the lifetimes.
    #[arg(long, default_value_t = 300)]
    pub lifetime_samples: usize,
    /// Random seed of a single run (simulation and trajectory samples).
    #[arg(long, default_value_t = 1, conflicts_with = "seeds")]
    pub seed: u64,
    /// An inclusive range of seeds, `A..B`: the pair-instants and links of every seed are
    /// pooled into one set of scores (reliability bins fill up; a bin's error shrinks as
    /// 1/√n).
    #[arg(long, value_parser = crate::parse_seed_range)]
    pub seeds: Option<(u64, u64)>,
    #[command(flatten)]
    pub output: crate::OutputArgs,
    #[command(flatten)]
    pub model: ModelArgs,
}

/// Scores of one method at one horizon.
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct LinkScore {
    /// Pair-instants scored.
    pub pairs: usize,
    /// Of them up in the truth.
    pub up: usize,
    /// Sum of squared errors.
    brier_sum: f64,
    /// Sum of log losses.
    log_loss_sum: f64,
    /// Per bin of ten: count, sum of predictions, count up.
    bins: [(usize, f64, usize); 10],
}

impl LinkScore {
    /// Score a prediction `p` of a link that is `up` or not.
    pub fn add(&mut self, p: f64, up: bool) {
        let y = if up { 1.0 } else { 0.0 };
        self.pairs += 1;
        self.up += up as usize;
        self.brier_sum += (p - y) * (p - y);
        let q = p.clamp(1e-4, 1.0 - 1e-4);
        self.log_loss_sum -= if up { q.ln() } else { (1.0 - q).ln() };
        let b = ((p * 10.0) as usize).min(9);
        self.bins[b].0 += 1;
        self.bins[b].1 += p;
        self.bins[b].2 += up as usize;
    }

    /// Add another's counts.
    pub fn merge(&mut self, o: &LinkScore) {
        self.pairs += o.pairs;
        self.up += o.up;
        self.brier_sum += o.brier_sum;
        self.log_loss_sum += o.log_loss_sum;
        for (a, b) in self.bins.iter_mut().zip(&o.bins) {
            a.0 += b.0;
            a.1 += b.1;
            a.2 += b.2;
        }
    }

    /// The scores of one constant answer, the fraction up, over `n` pairs of which `up` are.
    pub fn constant(n: usize, up: usize) -> LinkScore {
        let rate = up as f64 / n.max(1) as f64;
        let mut s = LinkScore::default();
        for k in 0..n {
            s.add(rate, k < up);
        }
        s
    }

    /// Mean Brier score.
    pub fn brier(&self) -> f64 {
        self.brier_sum / self.pairs.max(1) as f64
    }

    /// Mean log loss (nats).
    pub fn log_loss(&self) -> f64 {
        self.log_loss_sum / self.pairs.max(1) as f64
    }

    /// Bins with their count, mean prediction and observed frequency.
    pub fn reliability(&self) -> Vec<(usize, f64, f64)> {
        self.bins
            .iter()
            .filter(|b| b.0 > 0)
            .map(|b| (b.0, b.1 / b.0 as f64, b.2 as f64 / b.0 as f64))
            .collect()
    }

    /// The largest |observed − predicted| over bins with at least 100 pair-instants.
    pub fn worst_bin(&self) -> f64 {
        self.worst_bin_detail().map_or(0.0, |w| w.0)
    }

    /// The bin of [`worst_bin`](Self::worst_bin): its |observed − predicted|, its count, and
    /// the binomial standard error `√(p(1 − p)/n)` of its observed frequency were the
    /// predictions calibrated (an independent-pairs figure: pairs that share a node are
    /// correlated, so the true error is larger).
    pub fn worst_bin_detail(&self) -> Option<(f64, usize, f64)> {
        self.reliability()
            .iter()
            .filter(|b| b.0 >= 100)
            .map(|&(n, p, o)| ((o - p).abs(), n, (p * (1.0 - p) / n as f64).sqrt()))
            .max_by(|a, b| a.0.total_cmp(&b.0))
    }
}

/// Lifetime errors of one method.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct LifetimeScore {
    /// Links scored.
    pub links: usize,
    /// Sum of |predicted median − true| (s).
    error_sum: f64,
    /// Links whose true lifetime is within the 90 % interval.
    covered: usize,
    /// Whether the method has an interval.
    has_interval: bool,
}

impl LifetimeScore {
    /// Mean absolute error of the median (s).
    pub fn mean_absolute_error(&self) -> f64 {
        self.error_sum / self.links.max(1) as f64
    }

    /// Coverage of the 90 % interval (NaN for a method without one).
    pub fn coverage(&self) -> f64 {
        if self.has_interval {
            self.covered as f64 / self.links.max(1) as f64
        } else {
            f64::NAN
        }
    }

    fn merge(&mut self, o: &LifetimeScore) {
        self.links += o.links;
        self.error_sum += o.error_sum;
        self.covered += o.covered;
        self.has_interval |= o.has_interval;
    }
}

/// The results on one scenario.
#[derive(Clone, Debug, serde::Serialize)]
pub struct ScenarioResult {
    /// Scenario name.
    pub scenario: String,
    /// `links[method][horizon]`.
    pub links: Vec<Vec<LinkScore>>,
    /// `lifetimes[method]` for every method but the base rate.
    pub lifetimes: Vec<LifetimeScore>,
}

impl ScenarioResult {
    /// No pair-instants nor links yet.
    fn empty(scenario: &str) -> Self {
        ScenarioResult {
            scenario: scenario.to_string(),
            links: vec![vec![LinkScore::default(); HORIZONS.len()]; METHODS.len()],
            lifetimes: vec![LifetimeScore::default(); BASE_RATE],
        }
    }

    /// Pool other pair-instants and links (another snapshot or seed) into these; the base rate
    /// is left to [`Self::score_base_rate`].
    pub fn merge(&mut self, links: &[Vec<LinkScore>], lifetimes: &[LifetimeScore]) {
        for (a, b) in self.links.iter_mut().zip(links).take(BASE_RATE) {
            for (x, y) in a.iter_mut().zip(b) {
                x.merge(y);
            }
        }
        for (a, b) in self.lifetimes.iter_mut().zip(lifetimes) {
            a.merge(b);
        }
    }

    /// The base rate: the fraction up over all pair-instants pooled, as one constant answer.
    pub fn score_base_rate(&mut self) {
        let counts: Vec<(usize, usize)> =
            self.links[BLIND].iter().map(|s| (s.pairs, s.up)).collect();
        for (base, (n, up)) in self.links[BASE_RATE].iter_mut().zip(counts) {
            *base = LinkScore::constant(n, up);
        }
    }
}

/// Run one scenario.
pub fn compute(
    scenario: &Scenario,
    model: &LinearModel,
    range: f64,
    lifetime_samples: usize,
    seed: u64,
) -> anyhow::Result<ScenarioResult> {
    let tracks = simulate(scenario, seed)?;
    let dt = scenario.dt;
    anyhow::ensure!(
        (dt - 1.0).abs() < 1e-12,
        "the topology experiment steps by 1 s; {} has dt = {dt}",
        scenario.name
    );
    let library = ClassLibrary::from_scenario(scenario);
    let mut rng = ChaCha8Rng::seed_from_u64(seed.wrapping_add(CLASS_MOMENTS_SEED_OFFSET));
    let aware: Vec<ProfileAwareKalman> = library
        .priors
        .iter()
        .map(|p| {
            let m = InputMoments::of_class(p, library.gamma, dt, 4000, &mut rng);
            ProfileAwareKalman::new(model, m, dt)
        })
        .collect();
    let blind = predictor_for(model);
    let motion: Vec<SpikeAndSlabSteps> = library
        .priors
        .iter()
        .map(|p| SpikeAndSlabSteps::new(*p, library.gamma, model, dt))
        .collect();
    // Filtered states by row, class-aware (true class) and class-blind.
    let states: Vec<[Vec<Option<Gaussian>>; 2]> = tracks
        .par_iter()
        .map(|t| {
            let by_row = |s: Vec<(usize, Gaussian)>| {
                let mut v = vec![None; t.rows.len()];
                for (i, g) in s {
                    v[i] = Some(g);
                }
                v
            };
            [
                by_row(filter_track(&aware[t.class], &t.rows)),
                by_row(filter_track(&blind, &t.rows)),
            ]
        })
        .collect();
    let steps = scenario.steps;
    let lifetime = LifetimeSettings {
        samples: lifetime_samples,
        step: dt,
        horizon: LIFETIME_HORIZON,
    };
    lifetime.validate().map_err(anyhow::Error::msg)?;
    let last_snapshot = steps.saturating_sub(LIFETIME_HORIZON as usize + 2);
    let snapshots: Vec<usize> = (20..=last_snapshot).step_by(SNAPSHOT_EVERY).collect();
    anyhow::ensure!(
        !snapshots.is_empty(),
        "{} is too short: the snapshots need at least 82 steps",
        scenario.name
    );
    let quadrature = LinkQuadrature::new();
    let cap = LIFETIME_HORIZON + dt;
    let bar = progress(snapshots.len() as u64, &scenario.name);
    let per_snapshot: Vec<(Vec<Vec<LinkScore>>, Vec<LifetimeScore>)> = snapshots
        .par_iter()
        .map(|&k| {
            let mut links = vec![vec![LinkScore::default(); HORIZONS.len()]; METHODS.len()];
            let mut lifetimes = vec![LifetimeScore::default(); BASE_RATE];
            for m in PREDICTIVE {
                lifetimes[m].has_interval = true;
            }
            let live: Vec<usize> = (0..tracks.len())
                .filter(|&i| states[i][0][k].is_some() && states[i][1][k].is_some())
                .collect();
            let now = |i: usize, m: usize| states[i][m][k].expect("live");
            // Predictive positions per method (0 aware, 1 blind) and horizon.
            let forecast: Vec<[[jmpp_core::topology::neighbour_graph::NodeForecast; 4]; 2]> = live
                .iter()
                .map(|&i| {
                    let mut out = [[position_of(&now(i, 0)); 4]; 2];
                    for (m, o) in out.iter_mut().enumerate() {
                        let mut g = now(i, m);
                        let mut at = 0.0;
                        for (hi, &h) in HORIZONS.iter().enumerate() {
                            while at < h - 1e-9 {
                                if m == 0 {
                                    aware[tracks[i].class].predict(&mut g, dt);
                                } else {
                                    blind.predict(&mut g, dt);
                                }
                                at += dt;
                            }
                            o[hi] = position_of(&g);
                        }
                    }
                    out
                })
                .collect();
            let mut sample_rng = ChaCha8Rng::seed_from_u64(seed.wrapping_add(LIFETIME_SEED_OFFSET));
            sample_rng.set_stream(k as u64);
            let mut motion_rng = ChaCha8Rng::seed_from_u64(seed.wrapping_add(MOTION_SEED_OFFSET));
            motion_rng.set_stream(k as u64);
            // Sampled trajectories per method, indexed as the methods are (aware, sampled,
            // blind).
            let paths: Vec<[_; 3]> = live
                .iter()
                .map(|&i| {
                    let aware_paths = sample_paths(
                        &aware[tracks[i].class],
                        &now(i, 0),
                        &lifetime,
                        &mut sample_rng,
                    );
                    let blind_paths = sample_paths(&blind, &now(i, 1), &lifetime, &mut sample_rng);
                    let motion_paths = sample_paths_with(
                        &motion[tracks[i].class],
                        &now(i, 1),
                        &lifetime,
                        &mut motion_rng,
                    );
                    [aware_paths, motion_paths, blind_paths]
                })
                .collect();
            let truth =
                |i: usize, step: usize| tracks[i].truth[step].fixed_rows::<3>(0).into_owned();
            for (a, &i) in live.iter().enumerate() {
                for (b, &j) in live.iter().enumerate().skip(a + 1) {
                    let (ga, gb) = (now(i, 1), now(j, 1));
                    let dp = position_of(&ga).mean - position_of(&gb).mean;
                    if dp.norm() > 2.0 * range {
                        continue;
                    }
                    let dv = velocity_of(&ga) - velocity_of(&gb);
                    let let_s = link_expiration_time(&dp, &dv, range);
                    let up_now = dp.norm() <= range;
                    for (hi, &h) in HORIZONS.iter().enumerate() {
                        let at = k + h as usize;
                        let up = (truth(i, at) - truth(j, at)).norm() <= range;
                        for (m, f) in [(AWARE, 0), (BLIND, 1)] {
                            let (fa, fb) = (&forecast[a][f][hi], &forecast[b][f][hi]);
                            let p =
                                quadrature.disk(&(fa.mean - fb.mean), &(fa.cov + fb.cov), range);
                            links[m][hi].add(p, up);
                        }
                        let step = (h / dt).round() as usize;
                        let p = sampled_link_probability(
                            &paths[a][SAMPLED],
                            &paths[b][SAMPLED],
                            range,
                            step,
                        );
                        links[SAMPLED][hi].add(p, up);
                        links[LET][hi].add(if let_s >= h { 1.0 } else { 0.0 }, up);
                        links[PERSISTS][hi].add(if up_now { 1.0 } else { 0.0 }, up);
                    }
                    // Lifetimes of pairs in range now in the truth.
                    if (truth(i, k) - truth(j, k)).norm() > range {
                        continue;
                    }
                    let true_life = (1..=LIFETIME_HORIZON as usize)
                        .find(|&s| (truth(i, k + s) - truth(j, k + s)).norm() > range)
                        .map_or(cap, |s| s as f64 * dt);
                    for m in PREDICTIVE {
                        let l = link_lifetime(&paths[a][m], &paths[b][m], range, &lifetime);
                        let (median, lo, hi) = match l {
                            Some(l) => (
                                l.median.min(cap),
                                l.interval.0.min(cap),
                                l.interval.1.min(cap),
                            ),
                            None => (0.0, 0.0, 0.0),
                        };
                        lifetimes[m].links += 1;
                        lifetimes[m].error_sum += (median - true_life).abs();
                        lifetimes[m].covered += (lo <= true_life && true_life <= hi) as usize;
                    }
                    let let_life = (let_s / dt).ceil().max(0.0) * dt;
                    for (m, predicted) in [(LET, let_life.min(cap)), (PERSISTS, cap)] {
                        lifetimes[m].links += 1;
                        lifetimes[m].error_sum += (predicted - true_life).abs();
                    }
                }
            }
            bar.inc(1);
            (links, lifetimes)
        })
        .collect();
    bar.finish_and_clear();
    let mut result = ScenarioResult::empty(&scenario.name);
    for (links, lifetimes) in &per_snapshot {
        result.merge(links, lifetimes);
    }
    result.score_base_rate();
    Ok(result)
}

pub fn run(args: TopologyArgs) -> anyhow::Result<()> {
    let model = args.model.model()?;
    let seeds = crate::SeedArgs {
        seed: args.seed,
        seeds: args.seeds,
    }
    .list();
    anyhow::ensure!(
        args.range.is_finite() && args.range > 0.0,
        "--range must be positive"
    );
    let scenarios: Vec<Scenario> = if args.scenario.is_empty() {
        SCENARIOS
            .iter()
            .map(|(name, text)| jmpp_io::scenario::parse_scenario(text, std::path::Path::new(name)))
            .collect::<Result<_, _>>()?
    } else {
        args.scenario
            .iter()
            .map(|p| jmpp_io::scenario::read_scenario(p))
            .collect::<Result<_, _>>()?
    };
    let results: Vec<ScenarioResult> = scenarios
        .iter()
        .map(|s| {
            let mut pooled = ScenarioResult::empty(&s.name);
            for &seed in &seeds {
                let r = compute(s, &model, args.range, args.lifetime_samples, seed)?;
                pooled.merge(&r.links, &r.lifetimes);
            }
            pooled.score_base_rate();
            Ok(pooled)
        })
        .collect::<anyhow::Result<_>>()?;
    let dir = &args.output.out;
    create_dir(dir)?;
    let mut csv = create_file(&dir.join("topology.csv"))?;
    writeln!(
        csv,
        "scenario,method,horizon_s,pairs,up,brier,log_loss,worst_bin_100"
    )?;
    let mut rel = create_file(&dir.join("topology-reliability.csv"))?;
    writeln!(
        rel,
        "scenario,method,horizon_s,count,mean_predicted,observed"
    )?;
    let mut life = create_file(&dir.join("topology-lifetime.csv"))?;
    writeln!(life, "scenario,method,links,median_abs_error_s,coverage90")?;
    for r in &results {
        for (m, name) in METHODS.iter().enumerate() {
            for (hi, h) in HORIZONS.iter().enumerate() {
                let s = &r.links[m][hi];
                writeln!(
                    csv,
                    "{},{name},{h},{},{},{},{},{}",
                    r.scenario,
                    s.pairs,
                    s.up,
                    s.brier(),
                    s.log_loss(),
                    s.worst_bin()
                )?;
                for (count, p, o) in s.reliability() {
                    writeln!(rel, "{},{name},{h},{count},{p},{o}", r.scenario)?;
                }
            }
        }
        for (m, s) in r.lifetimes.iter().enumerate() {
            writeln!(
                life,
                "{},{},{},{},{}",
                r.scenario,
                METHODS[m],
                s.links,
                s.mean_absolute_error(),
                s.coverage()
            )?;
        }
        let mut series = vec![Series {
            name: "perfectly calibrated".into(),
            points: vec![(0.0, 0.0), (1.0, 1.0)],
            style: Style::Dashed,
            colour: 8,
        }];
        for (hi, h) in HORIZONS.iter().enumerate() {
            for m in PREDICTIVE {
                series.push(Series {
                    name: format!("{}, {h} s", METHODS[m]),
                    points: r.links[m][hi]
                        .reliability()
                        .iter()
                        .filter(|b| b.0 >= 100)
                        .map(|b| (b.1, b.2))
                        .collect(),
                    style: match m {
                        SAMPLED => Style::LinePoints,
                        AWARE => Style::Points,
                        _ => Style::Dashed,
                    },
                    colour: hi,
                });
            }
        }
        line_chart(
            &dir.join(format!("{}-reliability.svg", r.scenario)),
            &Chart {
                title: &format!(
                    "{}: reliability of P(link up), bins with ≥ 100 pairs",
                    r.scenario
                ),
                x_label: "predicted P(link up at t + h)",
                y_label: "observed frequency",
                log_y: false,
                equal_aspect: true,
                legend_outside: true,
            },
            &series,
        )?;
    }
    csv.finish()?;
    rel.finish()?;
    life.finish()?;
    match args.output.format {
        Format::Json => print_json(&serde_json::json!({
            "range_m": args.range,
            "seeds": seeds,
            "scenarios": results.iter().map(|r| serde_json::json!({
                "scenario": r.scenario,
                "links": METHODS.iter().enumerate().map(|(m, name)| serde_json::json!({
                    "method": name,
                    "horizons": HORIZONS.iter().enumerate().map(|(hi, h)| {
                        let s = &r.links[m][hi];
                        serde_json::json!({"horizon_s": h, "pairs": s.pairs, "up": s.up, "brier": s.brier(), "log_loss": s.log_loss(), "worst_bin_100": s.worst_bin()})
                    }).collect::<Vec<_>>(),
                })).collect::<Vec<_>>(),
                "lifetimes": r.lifetimes.iter().enumerate().map(|(m, s)| serde_json::json!({
                    "method": METHODS[m], "links": s.links, "median_abs_error_s": s.mean_absolute_error(), "coverage90": s.coverage()
                })).collect::<Vec<_>>(),
            })).collect::<Vec<_>>(),
        })),
        Format::Table => {
            for r in &results {
                println!("{} (disk of {} m)", r.scenario, args.range);
                print!("{:>12} {:>8}", "Brier", "pairs");
                for name in METHODS {
                    print!(" {name:>13}");
                }
                println!();
                for (hi, h) in HORIZONS.iter().enumerate() {
                    print!("{:>10} s {:>8}", h, r.links[BLIND][hi].pairs);
                    for m in 0..METHODS.len() {
                        print!(" {:>13.4}", r.links[m][hi].brier());
                    }
                    println!();
                }
                for m in PREDICTIVE {
                    println!(
                        "  worst reliability bin (≥ 100 pairs; its count, binomial error), {}: {}",
                        METHODS[m],
                        HORIZONS
                            .iter()
                            .enumerate()
                            .map(|(hi, h)| match r.links[m][hi].worst_bin_detail() {
                                Some((d, n, se)) => format!("{h} s {d:.3} ({n}, {se:.3})"),
                                None => format!("{h} s -"),
                            })
                            .collect::<Vec<_>>()
                            .join(", ")
                    );
                }
                println!("  lifetimes of {} live links:", r.lifetimes[AWARE].links);
                for (m, s) in r.lifetimes.iter().enumerate() {
                    println!(
                        "    {:>13}: median error {:>5.1} s, 90% interval coverage {}",
                        METHODS[m],
                        s.mean_absolute_error(),
                        if s.coverage().is_nan() {
                            "-".to_string()
                        } else {
                            format!("{:.3}", s.coverage())
                        }
                    );
                }
            }
            println!("files: {}", dir.display());
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scores_count_what_they_are_given() {
        let mut s = LinkScore::default();
        s.add(1.0, true);
        s.add(0.0, false);
        assert_eq!(s.brier(), 0.0);
        s.add(0.25, true);
        assert!((s.brier() - 0.5625 / 3.0).abs() < 1e-12);
        assert_eq!(s.pairs, 3);
        assert_eq!(s.up, 2);
        // A 0/1 answer that is wrong costs −ln 1e-4, not infinity.
        let mut wrong = LinkScore::default();
        wrong.add(0.0, true);
        assert!((wrong.log_loss() + (1e-4f64).ln()).abs() < 1e-12);
        assert_eq!(s.reliability().len(), 3);
    }

    /// A small swarm: the same seed gives the same scores; every method scores the same
    /// pairs; the predictive methods beat the base rate at 5 s, and the class-aware and
    /// class-sampled ones beat "persists" (the class-blind one, too narrow, does not on so few pairs); the lifetimes
    /// are scored on the same live links.
    #[test]
    fn a_small_swarm_is_scored_alike_by_every_method() {
        let (name, text) = SCENARIOS[0];
        let mut s = jmpp_io::scenario::parse_scenario(text, std::path::Path::new(name)).unwrap();
        for c in &mut s.classes {
            c.objects = 6;
        }
        s.steps = 100;
        let model = LinearModel::paper(1.0);
        let a = compute(&s, &model, 300.0, 40, 3).unwrap();
        let b = compute(&s, &model, 300.0, 40, 3).unwrap();
        assert_eq!(
            serde_json::to_string(&a).unwrap(),
            serde_json::to_string(&b).unwrap()
        );
        for hi in 0..HORIZONS.len() {
            let n = a.links[0][hi].pairs;
            assert!(n > 50, "{n} pairs");
            assert!(a
                .links
                .iter()
                .all(|m| m[hi].pairs == n && m[hi].up == a.links[0][hi].up));
        }
        let five = 1;
        for m in PREDICTIVE {
            assert!(a.links[m][five].brier() < a.links[BASE_RATE][five].brier());
        }
        for m in [AWARE, SAMPLED] {
            assert!(
                a.links[m][five].brier() < a.links[PERSISTS][five].brier(),
                "{m}: {} against {}",
                a.links[m][five].brier(),
                a.links[PERSISTS][five].brier()
            );
        }
        assert!(a.lifetimes[0].links > 0);
        assert!(a.lifetimes.iter().all(|l| l.links == a.lifetimes[0].links));
    }
}
