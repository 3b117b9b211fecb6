//! `jmpp profile`: Steps 1–3 on observation files: per track the motion profile Θ̂, the class
//! posterior and the most probable class under a class library.

use crate::input::InputArgs;
use crate::learned_settings::{GivenOptions, RunSettings, RunSettingsMut};
use crate::online_profile::Replay;
use crate::wording::counted;
use clap::Args;
use jmpp_args::model::ModelArgs;
use jmpp_args::output::{create_file, print_json, Format};
use jmpp_core::classify::recorded::{
    classify_tracks, Calibration, Classified, RecordedClassifier, RecordedMethod, SamplingKey,
    TrackClass,
};
use jmpp_core::classify::scorer::{argmax, ClassLibrary};
use jmpp_core::model::observation::Track;
use jmpp_core::sim::calibration::scenario_for_model;
use jmpp_core::sim::simulation::Scenario;
use jmpp_io::csv_text::report_field;
use jmpp_io::tracks::FramePolicy;

use std::io::Write;
use std::path::PathBuf;

/// The help heading of the options that apply only with `--discover`.
const DISCOVERY: &str = "Discovery (with --discover)";

/// Arguments of `jmpp profile`.
#[derive(Args, Debug)]
pub struct ProfileArgs {
    #[command(flatten)]
    pub input: InputArgs,
    /// Discover classes from the data (no labels): rate-invariant profiles clustered with the
    /// BIC criterion, air movers (with altitude) and surface movers (without) apart, each
    /// class's Ψ fitted to its members.
    #[arg(long)]
    pub discover: bool,
    /// With --discover: a column (e.g. `label`) of known classes to score the discovered ones
    /// against (members per class, purity, adjusted Rand index); never used to learn.
    #[arg(
        long,
        help_heading = DISCOVERY,
        requires = "discover"
    )]
    pub truth_column: Option<String>,
    /// With --discover: innovation gate of the filter, rejecting measurements whose normalised
    /// innovation squared is beyond the chi-square quantile of this upper-tail probability
    /// (e.g. 0.001; filtered as missing, counted); off by default.
    #[arg(
        long,
        help_heading = DISCOVERY,
        requires = "discover"
    )]
    pub gate: Option<f64>,
    /// With --discover and --truth-column: also score over the tracks whose label is one of
    /// these (comma-separated), e.g. the kinds a study is about.
    #[arg(
        long,
        help_heading = DISCOVERY,
        requires = "truth_column",
        value_delimiter = ','
    )]
    pub score_labels: Vec<String>,
    /// With --discover: tracks with at least this many rows are scored against the truth column.
    #[arg(
        long,
        help_heading = DISCOVERY,
        default_value_t = 100
    )]
    pub min_points: usize,
    /// With --discover, or a discovered library: tracks with fewer acceleration samples (one
    /// per 10 s of track after the first) are not profiled (counted). Three samples give the
    /// cruise speed that classes are told apart by; the channels' fits ask for more of their own.
    #[arg(
        long,
        help_heading = DISCOVERY,
        default_value_t = 3
    )]
    pub min_samples: usize,
    /// With --discover: the largest number of classes searched.
    #[arg(
        long,
        help_heading = DISCOVERY,
        default_value_t = 8
    )]
    pub max_classes: usize,
    /// With --discover: write the learned classes as a class library JSON (load it with
    /// --classes to classify new data).
    #[arg(
        long,
        help_heading = DISCOVERY,
        requires = "discover"
    )]
    pub save_classes: Option<PathBuf>,
    /// With --discover: SVG of the tracks on the ENU map coloured by class.
    #[arg(
        long,
        help_heading = DISCOVERY,
        requires = "discover"
    )]
    pub map: Option<PathBuf>,
    /// With --discover: SVG of the profile features coloured by class.
    #[arg(
        long,
        help_heading = DISCOVERY,
        requires = "discover"
    )]
    pub scatter: Option<PathBuf>,
    /// Replay the rows in the order they arrived (by time, tracks interleaved) through the
    /// online profiler with segments of this many seconds; at every segment's end each track's
    /// history so far is classified by the class-marginal likelihood of its heading changes
    /// (and, beside it, by the paper's eqs. (7)–(8) on its running profile, eq. 9); `--out`
    /// then holds one row per closed segment.
    #[arg(long, value_name = "SECONDS", conflicts_with_all = ["discover", "method"])]
    pub online: Option<f64>,
    /// Class library: `paper` (Table 1) or a class library JSON file. A library written by
    /// --discover --save-classes classifies each track as discovery grouped its own: by its
    /// rate-invariant profile's features and the nearest class centre of its group (air or
    /// surface); --method does not apply to it.
    #[arg(long, default_value = "paper")]
    pub classes: String,
    /// Classifier. `jmpp-rate-aware` (the default) learns from objects simulated at the
    /// data's interval and observation rate, reading EM profiles of smoothed states and the
    /// likelihoods of a filter bank of each class; it keeps its accuracy when rows are missing
    /// (0.94 at r = 0.8 and 0.5, against 0.86 and 0.66 for `jmpp-ensemble`). The others are
    /// Step 3's scorers on the EM profile of filtered states: `jmpp` the paper's eqs. (7)–(8)
    /// on the heading channel, `jmpp-all-channels` on every channel, `jmpp-marginal` the
    /// class-marginal likelihood of the heading changes, `jmpp-qda` QDA trained on simulated
    /// objects, `jmpp-ensemble` the product of the last two.
    #[arg(long, default_value = "jmpp-rate-aware", value_parser = clap::builder::PossibleValuesParser::new(RecordedMethod::NAMES))]
    pub method: String,
    /// Per-track profiles and posteriors CSV.
    #[arg(long, short, default_value = "profiles.csv")]
    pub out: PathBuf,
    /// Seed of the calibration run, the Monte Carlo draws and the training set.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Print the class library (`--classes`) as a JSON class-library file and exit: a template
    /// for your own classes.
    #[arg(long)]
    pub print_classes: bool,
    /// Output format of the summary.
    #[arg(long, value_enum, default_value_t = Format::Table)]
    pub format: Format,
    #[command(flatten)]
    pub model: ModelArgs,
    /// The options given on the command line, which a discovered library's settings must not
    /// contradict.
    #[arg(skip)]
    pub given: GivenOptions,
}

pub fn run(mut args: ProfileArgs) -> anyhow::Result<()> {
    anyhow::ensure!(
        args.input.origin.is_none(),
        "--origin: jmpp profile computes every track in an East-North-Up frame of its own (about \
         the centre of its positions), so that a track's profile and class do not depend on the \
         other tracks and files read with it; --origin sets the common frame of `jmpp track`, \
         `topology`, `mobility` and `live`"
    );
    args.input.frame = FramePolicy::PerTrack;
    let (library, record): (ClassLibrary, _) = if args.classes == "paper" {
        (ClassLibrary::from_scenario(&Scenario::paper()), None)
    } else {
        jmpp_io::library::read_library_file(std::path::Path::new(&args.classes))?
    };
    anyhow::ensure!(
        args.online.is_none() || record.is_none(),
        "{}: its classes were learned by --discover from rate-invariant profiles (velocity \
         changes over windows of at least {} s), which --online does not compute; --online \
         classifies with a per-step library (`paper`, or one written with --print-classes)",
        args.classes,
        jmpp_core::profile::reference_step::PROFILE_SPACING
    );
    // A discovered library classifies (or starts a discovery) under the settings it was
    // learned with.
    if let Some(record) = &record {
        crate::learned_settings::apply_record(
            record.learned_with.as_ref(),
            &args.classes,
            &args.given,
            RunSettingsMut {
                model: &mut args.model,
                gate: Some(&mut args.gate),
                min_samples: &mut args.min_samples,
                max_gap: &mut args.input.max_gap,
                keep_repeated: &mut args.input.keep_repeated,
                seed: &mut args.seed,
            },
        )?;
    }
    if args.discover || record.is_some() {
        anyhow::ensure!(
            args.model.prior_mean.is_none(),
            "--prior-mean: discovery profiles every track from its own first measurement"
        );
    }
    let model = args.model.model()?;
    if args.print_classes {
        println!("{}", jmpp_io::library::library_to_json(&library, None));
        return Ok(());
    }
    if let Some(seconds) = args.online {
        anyhow::ensure!(
            seconds.is_finite() && seconds > 0.0,
            "--online must be a positive number of seconds, got {seconds}"
        );
    }
    // Air and surface movers are clustered apart, each up to --max-classes, and a saved
    // library must load again.
    anyhow::ensure!(
        (1..=jmpp_io::library::MAX_CLASSES / 2).contains(&args.max_classes),
        "--max-classes must be 1 to {}, got {}",
        jmpp_io::library::MAX_CLASSES / 2,
        args.max_classes
    );
    let mut outputs = vec![("--out", args.out.as_path())];
    for (option, path) in [
        ("--save-classes", &args.save_classes),
        ("--map", &args.map),
        ("--scatter", &args.scatter),
    ] {
        if let Some(p) = path {
            outputs.push((option, p.as_path()));
        }
    }
    jmpp_args::output::check_outputs(&args.input.files, &outputs)?;
    let busy = jmpp_args::output::working(if args.discover {
        "profile: discovering classes"
    } else {
        "profile: calibrating and classifying"
    });
    // With a per-step library, files grouped by track are profiled one track at a time.
    if !args.discover
        && record.is_none()
        && args.online.is_none()
        && profile_by_track(&args, &model, &library, &busy)?.is_some()
    {
        return Ok(());
    }
    let input = args.input.read_clean()?;
    anyhow::ensure!(!input.tracks.is_empty(), "no tracks in the input");
    // The paper's scenario with the data's noises: the template of every noise calibration.
    let base = scenario_for_model(&model)?;
    let files: Vec<String> = input
        .track_file
        .iter()
        .map(|&f| input.files[f].0.display().to_string())
        .collect();
    // A library that --discover wrote classifies the way discovery grouped its tracks.
    if let (false, None, Some(record)) = (args.discover, args.online, &record) {
        return crate::discover::run_classify(
            &input.tracks,
            &files,
            &model,
            &base,
            &library,
            record,
            &crate::discover::ClassifySettings {
                accounting: &input.accounting(&args.input),
                seed: args.seed,
                min_samples: args.min_samples,
                gate: jmpp_args::model::gate_from_tail(args.gate)?,
                out: &args.out,
                format: args.format,
                busy: &busy,
            },
        );
    }
    if args.discover {
        // Discovery starts from a library given with --classes (one that --save-classes wrote).
        let start = match (args.classes.as_str(), record) {
            ("paper", _) => None,
            (_, Some(record)) => Some((library, record)),
            (path, None) => anyhow::bail!(
                "{path}: no discovery record (class centres); only a library written by \
                 --discover --save-classes can start a discovery"
            ),
        };
        let learned_with = crate::learned_settings::record(&RunSettings {
            model: &args.model,
            gate: args.gate,
            min_samples: args.min_samples,
            max_gap: args.input.max_gap,
            keep_repeated: args.input.keep_repeated,
            seed: args.seed,
        });
        return crate::discover::run(
            &input.tracks,
            &files,
            &model,
            &base,
            &crate::discover::DiscoverArgs {
                truth_column: args.truth_column,
                min_points: args.min_points,
                score_labels: args.score_labels,
                gate: jmpp_args::model::gate_from_tail(args.gate)?,
                min_samples: args.min_samples,
                max_classes: args.max_classes,
                seed: args.seed,
                out: args.out,
                save_classes: args.save_classes,
                map: args.map,
                scatter: args.scatter,
                format: args.format,
                busy,
                start,
                learned_with,
                accounting: input.accounting(&args.input),
            },
        );
    }
    if let Some(seconds) = args.online {
        let how = Replay {
            model: &model,
            library: &library,
            segment_duration: seconds,
            seed: args.seed,
        };
        return crate::online_profile::run(
            &input.tracks,
            &files,
            &how,
            &input.accounting(&args.input),
            &args.out,
            args.format,
            &busy,
        );
    }
    let method = RecordedMethod::from_name(&args.method).expect("clap checks the method's name");
    let Classified {
        calibrations,
        tracks: classes,
    } = classify_tracks(&input.tracks, &model, &library, method, args.seed)?;
    let mut writer = ProfileWriter::new(&args.out, &library, busy)?;
    for ((file, t), c) in files.iter().zip(&input.tracks).zip(&classes) {
        writer.push(file, t, c)?;
    }
    writer.finish(
        &args,
        &library,
        &calibrations,
        &input.accounting(&args.input),
    )
}

/// `jmpp profile` with a per-step library, one track at a time: one read classifies the
/// tracks in batches (each at its own sampling key) and writes them. `None` when the files
/// must be read whole ([`InputArgs::for_each_clean_track`]).
fn profile_by_track(
    args: &ProfileArgs,
    model: &jmpp_core::model::linear::LinearModel,
    library: &ClassLibrary,
    busy: &jmpp_args::output::ProgressBar,
) -> anyhow::Result<Option<()>> {
    let method = RecordedMethod::from_name(&args.method).expect("clap checks the method's name");
    let mut classifier = RecordedClassifier::new(model, library, method, args.seed);
    let names: Vec<String> = args
        .input
        .files
        .iter()
        .map(|p| p.display().to_string())
        .collect();
    // Written to a temporary file: dropped unfinished (a file not grouped) it leaves nothing.
    let mut writer = ProfileWriter::new(&args.out, library, busy.clone())?;
    let mut batch: Vec<(usize, Track)> = Vec::new();
    let mut batch_rows = 0usize;
    let flush = |classifier: &mut RecordedClassifier,
                 batch: &mut Vec<(usize, Track)>,
                 writer: &mut ProfileWriter| {
        let tracks: Vec<&Track> = batch.iter().map(|(_, t)| t).collect();
        let classes = classifier.classify(&tracks)?;
        for ((f, t), c) in batch.iter().zip(&classes) {
            writer.push(&names[*f], t, c)?;
        }
        batch.clear();
        anyhow::Ok(())
    };
    let read = args.input.for_each_clean_track(true, |f, t| {
        batch_rows += t.rows.len();
        batch.push((f, t));
        if batch_rows >= BATCH_ROWS {
            flush(&mut classifier, &mut batch, &mut writer)?;
            batch_rows = 0;
        }
        Ok(())
    })?;
    let Some(read) = read else {
        return Ok(None);
    };
    flush(&mut classifier, &mut batch, &mut writer)?;
    anyhow::ensure!(writer.tracks > 0, "no tracks in the input");
    writer.finish(
        args,
        library,
        &classifier.calibrations(),
        &read.accounting(&args.input),
    )?;
    Ok(Some(()))
}

/// Rows of tracks classified together (in parallel) before they are written.
const BATCH_ROWS: usize = 200_000;

/// Writes `jmpp profile`'s per-track CSV as tracks come, and its summary at the end.
struct ProfileWriter {
    out: jmpp_args::output::OutputFile,
    names: Vec<String>,
    counts: Vec<usize>,
    /// Tracks too short for a profile on any channel: they get no class and no posterior.
    unclassified: usize,
    tracks: usize,
    json_tracks: Vec<serde_json::Value>,
    /// Tracks per sampling key.
    keys: std::collections::BTreeMap<SamplingKey, usize>,
    busy: jmpp_args::output::ProgressBar,
}

impl ProfileWriter {
    fn new(
        path: &std::path::Path,
        library: &ClassLibrary,
        busy: jmpp_args::output::ProgressBar,
    ) -> anyhow::Result<Self> {
        let mut out = create_file(path)?;
        write!(out, "file,track_id,samples,class")?;
        for n in &library.names {
            write!(out, ",{}", report_field(&format!("p[{n}]")))?;
        }
        for ch in ["speed", "heading", "vertical"] {
            write!(out, ",{ch}_rate,{ch}_mean,{ch}_variance,{ch}_status")?;
        }
        writeln!(out)?;
        Ok(ProfileWriter {
            out,
            names: library.names.clone(),
            counts: vec![0; library.len()],
            unclassified: 0,
            tracks: 0,
            json_tracks: Vec::new(),
            keys: Default::default(),
            busy,
        })
    }

    fn push(&mut self, file: &str, t: &Track, c: &TrackClass) -> anyhow::Result<()> {
        self.tracks += 1;
        *self.keys.entry(c.key).or_default() += 1;
        let o = &c.evidence;
        // Too short: no channel has the samples a profile needs, and no posterior (one from a
        // handful of samples, confidently 0.996 from three rows, is no evidence of a class).
        let too_short = c.posterior.is_none();
        let class = match &c.posterior {
            None => {
                self.unclassified += 1;
                None
            }
            Some(p) => {
                let k = argmax(p);
                self.counts[k] += 1;
                Some(self.names[k].as_str())
            }
        };
        let p: &[f64] = c.posterior.as_deref().unwrap_or(&[]);
        let out = &mut self.out;
        write!(
            out,
            "{},{},{},{}",
            report_field(file),
            report_field(&t.id),
            o.series.len(),
            report_field(class.unwrap_or(""))
        )?;
        if too_short {
            write!(out, "{}", ",".repeat(self.names.len()))?;
        }
        for v in p {
            write!(out, ",{v:?}")?;
        }
        for fit in &o.fits {
            match fit {
                Some(f) => write!(
                    out,
                    ",{:?},{:?},{:?},{}",
                    f.profile.rate,
                    f.profile.mean,
                    f.profile.variance,
                    f.status.name()
                )?,
                None => write!(out, ",,,,too_few_samples")?,
            }
        }
        writeln!(out)?;
        self.json_tracks.push(serde_json::json!({
            "file": file, "track_id": t.id, "samples": o.series.len(),
            "class": class, "posterior": (!too_short).then_some(p),
            "interval_s": c.key.interval(), "observation_rate": c.key.observation_rate(),
            "profile": {"speed": o.fits[0], "heading": o.fits[1], "vertical": o.fits[2]},
        }));
        Ok(())
    }

    fn finish(
        self,
        args: &ProfileArgs,
        library: &ClassLibrary,
        calibrations: &[Calibration],
        accounting: &crate::input::Accounting,
    ) -> anyhow::Result<()> {
        self.out.finish()?;
        self.busy.finish_and_clear();
        let dims = |k: &SamplingKey| if k.planar { "2D" } else { "3D" };
        match args.format {
            Format::Json => print_json(&serde_json::json!({
                "input": accounting.json,
                "tracks_too_short": self.unclassified,
                "method": args.method,
                "classes": library.names,
                "calibrations": calibrations.iter().map(|c| serde_json::json!({
                    "interval_s": c.key.interval(),
                    "observation_rate": c.key.observation_rate(),
                    "planar": c.key.planar,
                    "tracks": self.keys.get(&c.key).copied().unwrap_or(0),
                    "estimation_noise": c.noise,
                })).collect::<Vec<_>>(),
                "tracks": self.json_tracks,
            })),
            Format::Table => {
                accounting.print();
                println!(
                    "{} profiled with {} under {}, each calibrated at its own sampling \
                     (interval on the 1-2-5 series, observation rate to 0.1):",
                    counted(self.tracks, "track", "tracks"),
                    args.method,
                    counted(library.len(), "class", "classes"),
                );
                let mut by_count: Vec<(&SamplingKey, &usize)> = self.keys.iter().collect();
                by_count.sort_by(|a, b| b.1.cmp(a.1).then(a.0.cmp(b.0)));
                const SHOWN: usize = 8;
                for (k, n) in by_count.iter().take(SHOWN) {
                    println!(
                        "  dt {} s, observation rate {:.1}, {}: {}",
                        k.interval(),
                        k.observation_rate(),
                        dims(k),
                        counted(**n, "track", "tracks")
                    );
                }
                if by_count.len() > SHOWN {
                    let rest: usize = by_count[SHOWN..].iter().map(|(_, n)| **n).sum();
                    println!(
                        "  and {}: {}",
                        counted(by_count.len() - SHOWN, "more sampling", "more samplings"),
                        counted(rest, "track", "tracks")
                    );
                }
                println!("classes:");
                for (n, c) in library.names.iter().zip(&self.counts) {
                    println!("  {n:<16} {c}");
                }
                println!(
                    "  {:<16} {} (too short: under {} on every channel)",
                    "unclassified",
                    self.unclassified,
                    counted(
                        jmpp_core::profile::fit::FitOptions::default().min_samples,
                        "acceleration sample",
                        "acceleration samples"
                    )
                );
                println!("per-track profiles and posteriors: {}", args.out.display());
            }
        }
        Ok(())
    }
}
