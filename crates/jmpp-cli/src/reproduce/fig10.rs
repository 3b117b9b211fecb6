//! Fig. 10: learning the classes' hyper-parameters online. The Table 1 scenario is fed to the
//! online profiler ([`jmpp_core::online::OnlineProfiler`]) one time step at a time, every
//! track interleaved; each track is cut into segments of `L` points and its running profile
//! updated by eq. (9) from the newest segment alone. After every segment round the running
//! profiles are re-clustered ([`jmpp_core::recognition::Recognizer`], plain BIC criterion) and
//! each class's Ψ_c refitted on its members; the figure is the MSE ratio
//! `|Ψ − Ψ'|² / |Ψ|²` of the learned against the true hyper-parameters against the number of
//! segments received, for several `L`.
//!
//! **Ψ, the vector.** Per class and channel `(a, b)` of the Beta prior, `(α, β)` of the Gamma
//! prior, the class mean `μ_c` and the shrinkage `n`: 6 × 3 channels × 3 classes = 54 numbers.
//! Learned classes are matched to the true ones by the Hungarian method on `|Ψ_c − Ψ'_c'|²`;
//! a true class with no learned match contributes `|Ψ_c|²` (as if learned as zero), a learned
//! class with no true match adds nothing (the clustering's error shows in the classes count).
//! Beside it, the same refit with the true memberships (`mse_ratio_true_membership`): the
//! error of the profiles and of the refit alone; and the refit on the true memberships'
//! **true** profiles Θ_i (`mse_ratio_true_profiles`, the same at every segment count): the
//! floor that no profile estimator can go below with this many objects per class, the
//! sampling error of Ψ's maximum-likelihood fit itself.

use super::classes::calibration;
use crate::model_args::ModelArgs;
use crate::report::{create_dir, create_file, print_json, progress, Format};
use clap::Args;
use jmpp_core::clustering::dist2;
use jmpp_core::hyper_fit::fit_class_prior;
use jmpp_core::mobility::{ChannelPrior, ClassPrior, MotionProfile};
use jmpp_core::model::LinearModel;
use jmpp_core::online::{OnlineProfiler, OnlineSettings};
use jmpp_core::profile_fit::FitOptions;
use jmpp_core::recognition::{match_identities, Criterion, RecognitionSettings, Recognizer};
use jmpp_core::simulation::{simulate, Scenario};
use jmpp_core::tracking::predictor_for;
use jmpp_plot::{line_chart, Chart, Series, Style};
use rayon::prelude::*;
use std::io::Write;

/// Arguments of `jmpp reproduce fig10`.
#[derive(Args, Debug)]
pub struct Fig10Args {
    #[command(flatten)]
    pub seeds: super::SeedArgs,
    /// Segment lengths L (points per segment).
    #[arg(long, value_delimiter = ',', default_value = "20,40,80")]
    pub segment_lengths: Vec<usize>,
    /// Segments per track.
    #[arg(long, default_value_t = 15)]
    pub segments: usize,
    /// Channels whose hyper-parameters make up Ψ (the paper: all).
    #[arg(long, value_delimiter = ',', default_value = "speed,heading,vertical")]
    pub channels: Vec<ChannelArg>,
    #[command(flatten)]
    pub output: super::OutputArgs,
    #[command(flatten)]
    pub model: ModelArgs,
}

/// A channel of Ψ.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ChannelArg {
    Speed,
    Heading,
    Vertical,
}

impl ChannelArg {
    fn prior(self, p: &ClassPrior) -> &ChannelPrior {
        match self {
            ChannelArg::Speed => &p.speed,
            ChannelArg::Heading => &p.heading,
            ChannelArg::Vertical => &p.vertical,
        }
    }
}

/// One point of the figure, for one seed.
#[derive(Clone, Copy, Debug)]
pub struct Fig10Row {
    pub segment_length: usize,
    pub segments: usize,
    pub mse_ratio: f64,
    pub mse_ratio_true_membership: f64,
    pub mse_ratio_true_profiles: f64,
    pub classes_found: usize,
}

/// The 6 numbers of one channel's prior.
fn channel_vector(p: &ChannelPrior) -> [f64; 6] {
    [
        p.beta[0],
        p.beta[1],
        p.gamma[0],
        p.gamma[1],
        p.mean,
        p.shrinkage,
    ]
}

/// Ψ_c as 6 numbers per channel of `channels`.
pub fn psi_vector(p: &ClassPrior, channels: &[ChannelArg]) -> Vec<f64> {
    channels
        .iter()
        .flat_map(|c| channel_vector(c.prior(p)))
        .collect()
}

/// `|Ψ − Ψ'|² / |Ψ|²` with learned classes matched to true ones by the Hungarian method (the
/// recognizer's identity rule, [`match_identities`]); a true class that no learned one matches
/// counts in full.
pub fn mse_ratio(truth: &[ClassPrior], learned: &[ClassPrior], channels: &[ChannelArg]) -> f64 {
    let t: Vec<Vec<f64>> = truth.iter().map(|p| psi_vector(p, channels)).collect();
    let l: Vec<Vec<f64>> = learned.iter().map(|p| psi_vector(p, channels)).collect();
    let squared = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>();
    let mut matched = vec![false; t.len()];
    let mut err = 0.0;
    for (j, i) in match_identities(&l, &t).into_iter().enumerate() {
        if let Some(i) = i {
            err += dist2(&l[j], &t[i]);
            matched[i] = true;
        }
    }
    for (v, m) in t.iter().zip(&matched) {
        if !m {
            err += squared(v);
        }
    }
    err / t.iter().map(|v| squared(v)).sum::<f64>()
}

/// The curve for one segment length and seed.
pub fn compute(
    scenario: &Scenario,
    model: &LinearModel,
    segment_length: usize,
    segments: usize,
    channels: &[ChannelArg],
    seed: u64,
) -> anyhow::Result<Vec<Fig10Row>> {
    let mut s = scenario.clone();
    s.steps = segment_length * segments + 1;
    let tracks = simulate(&s, seed)?;
    let truth: Vec<ClassPrior> = s.classes.iter().map(|c| c.prior).collect();
    // The floor: Ψ refitted on each class's true Θ_i.
    let oracle: Vec<ClassPrior> = (0..truth.len())
        .map(|c| {
            let members: Vec<MotionProfile> = tracks
                .iter()
                .filter(|t| t.class == c)
                .map(|t| t.profile)
                .collect();
            fit_class_prior(&members, s.gamma)
        })
        .collect();
    let oracle_ratio = mse_ratio(&truth, &oracle, channels);
    let settings = OnlineSettings {
        segment_duration: segment_length as f64 * s.dt,
        noise: calibration(&s, model, false, seed),
        fit: FitOptions::default(),
    };
    let mut profiler = OnlineProfiler::new(predictor_for(model), settings);
    let mut recognizer = Recognizer::new(RecognitionSettings {
        criterion: Criterion::Bic,
        delta: 3,
        initial_classes: truth.len(),
        gamma: s.gamma,
        seed,
        evidence: 0.0,
    });
    let mut rows = Vec::with_capacity(segments);
    let mut round = 0;
    for k in 0..s.steps {
        let mut closed = 0;
        for t in &tracks {
            closed += usize::from(profiler.push(&t.id, &t.rows[k]).is_some());
        }
        if closed == 0 {
            continue;
        }
        round += 1;
        let with_profile: Vec<(usize, MotionProfile)> = tracks
            .iter()
            .filter_map(|t| profiler.profile(&t.id).map(|p| (t.class, p)))
            .collect();
        let profiles: Vec<MotionProfile> = with_profile.iter().map(|(_, p)| *p).collect();
        recognizer.recluster(&profiles);
        let learned: Vec<ClassPrior> = recognizer.classes.iter().map(|c| c.prior).collect();
        let by_truth: Vec<ClassPrior> = (0..truth.len())
            .map(|c| {
                let members: Vec<MotionProfile> = with_profile
                    .iter()
                    .filter(|(l, _)| *l == c)
                    .map(|(_, p)| *p)
                    .collect();
                fit_class_prior(&members, s.gamma)
            })
            .collect();
        rows.push(Fig10Row {
            segment_length,
            segments: round,
            mse_ratio: mse_ratio(&truth, &learned, channels),
            mse_ratio_true_membership: mse_ratio(&truth, &by_truth, channels),
            mse_ratio_true_profiles: oracle_ratio,
            classes_found: learned.len(),
        });
    }
    Ok(rows)
}

/// One point over seeds.
struct Cell {
    segment_length: usize,
    segments: usize,
    mse: Vec<f64>,
    mse_true: Vec<f64>,
    mse_floor: Vec<f64>,
    classes: Vec<f64>,
}

pub fn run(args: Fig10Args) -> anyhow::Result<()> {
    let model = args.model.model()?;
    let seeds = args.seeds.list();
    anyhow::ensure!(
        args.segment_lengths.iter().all(|&l| l >= 10),
        "segment lengths must be at least 10 points (the EM needs 10 samples)"
    );
    let jobs: Vec<(usize, u64)> = args
        .segment_lengths
        .iter()
        .flat_map(|&l| seeds.iter().map(move |&s| (l, s)))
        .collect();
    let bar = progress(jobs.len() as u64, "fig10");
    let runs: Vec<Vec<Fig10Row>> = jobs
        .par_iter()
        .map(|&(l, seed)| {
            let r = compute(
                &Scenario::paper(),
                &model,
                l,
                args.segments,
                &args.channels,
                seed,
            );
            bar.inc(1);
            r
        })
        .collect::<anyhow::Result<_>>()?;
    bar.finish_and_clear();
    let mut cells: Vec<Cell> = Vec::new();
    for r in runs.iter().flatten() {
        let i = cells
            .iter()
            .position(|c| c.segment_length == r.segment_length && c.segments == r.segments)
            .unwrap_or_else(|| {
                cells.push(Cell {
                    segment_length: r.segment_length,
                    segments: r.segments,
                    mse: vec![],
                    mse_true: vec![],
                    mse_floor: vec![],
                    classes: vec![],
                });
                cells.len() - 1
            });
        cells[i].mse.push(r.mse_ratio);
        cells[i].mse_true.push(r.mse_ratio_true_membership);
        cells[i].mse_floor.push(r.mse_ratio_true_profiles);
        cells[i].classes.push(r.classes_found as f64);
    }
    create_dir(&args.output.out)?;
    let mut csv = create_file(&args.output.out.join("fig10.csv"))?;
    writeln!(
        csv,
        "segment_length,segments,mse_ratio,mse_ratio_std,mse_ratio_true_membership,mse_ratio_true_profiles,classes_found,seeds"
    )?;
    for c in &cells {
        writeln!(
            csv,
            "{},{},{},{},{},{},{},{}",
            c.segment_length,
            c.segments,
            super::mean_std(&c.mse).0,
            super::mean_std(&c.mse).1,
            super::mean_std(&c.mse_true).0,
            super::mean_std(&c.mse_floor).0,
            super::mean_std(&c.classes).0,
            c.mse.len()
        )?;
    }
    csv.flush()?;
    let mut series = Vec::new();
    for (i, &l) in args.segment_lengths.iter().enumerate() {
        let points = |f: fn(&Cell) -> &Vec<f64>| -> Vec<(f64, f64)> {
            cells
                .iter()
                .filter(|c| c.segment_length == l)
                .map(|c| (c.segments as f64, super::mean_std(f(c)).0))
                .collect()
        };
        series.push(Series {
            name: format!("L = {l} points"),
            points: points(|c| &c.mse),
            style: Style::LinePoints,
            colour: i,
        });
        series.push(Series {
            name: format!("L = {l}, true memberships"),
            points: points(|c| &c.mse_true),
            style: Style::Dashed,
            colour: i,
        });
    }
    if let Some(&l) = args.segment_lengths.first() {
        series.push(Series {
            name: "Ψ from the true Θ_i (the floor)".into(),
            points: cells
                .iter()
                .filter(|c| c.segment_length == l)
                .map(|c| (c.segments as f64, super::mean_std(&c.mse_floor).0))
                .collect(),
            style: Style::Dashed,
            colour: args.segment_lengths.len(),
        });
    }
    line_chart(
        &args.output.out.join("fig10.svg"),
        &Chart {
            title: "Fig. 10: MSE ratio of the learned hyper-parameters",
            x_label: "segments received",
            y_label: "|Ψ − Ψ'|² / |Ψ|²",
            log_y: true,
            equal_aspect: false,
            legend_outside: true,
        },
        &series,
    )?;
    match args.output.format {
        Format::Json => print_json(&serde_json::json!({
            "seeds": seeds,
            "channels": args.channels.iter().map(|c| format!("{c:?}").to_lowercase()).collect::<Vec<_>>(),
            "rows": cells.iter().map(|c| serde_json::json!({
                "segment_length": c.segment_length, "segments": c.segments,
                "mse_ratio": super::mean_std(&c.mse).0, "mse_ratio_std": super::mean_std(&c.mse).1,
                "mse_ratio_true_membership": super::mean_std(&c.mse_true).0,
                "mse_ratio_true_profiles": super::mean_std(&c.mse_floor).0,
                "mse_ratio_true_profiles_std": super::mean_std(&c.mse_floor).1,
                "classes_found": super::mean_std(&c.classes).0,
            })).collect::<Vec<_>>(),
        })),
        Format::Table => {
            println!(
                "Fig. 10 (seeds {seeds:?}): MSE ratio |Ψ − Ψ'|²/|Ψ|² of the learned hyper-parameters"
            );
            println!(
                "{:>4} {:>9} {:>10} {:>16} {:>14} {:>8}",
                "L", "segments", "mse ratio", "true membership", "true profiles", "classes"
            );
            for c in &cells {
                println!(
                    "{:>4} {:>9} {:>10.4} {:>16.4} {:>14.4} {:>8.1}",
                    c.segment_length,
                    c.segments,
                    super::mean_std(&c.mse).0,
                    super::mean_std(&c.mse_true).0,
                    super::mean_std(&c.mse_floor).0,
                    super::mean_std(&c.classes).0
                );
            }
            println!(
                "files: {0}/fig10.csv, {0}/fig10.svg",
                args.output.out.display()
            );
        }
    }
    Ok(())
}
