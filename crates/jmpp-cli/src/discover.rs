//! `jmpp profile --discover`: runs [`jmpp_core::discover::batch::discover`] and writes what it
//! found: the per-track CSV, the class library with its discovery record, the SVG map and
//! feature scatter, and a summary scored against a truth column (purity, adjusted Rand index
//! over tracks with at least `--min-points` rows); and `jmpp profile --classes LIB.json` with
//! a discovered library ([`jmpp_core::discover::batch::classify_by_centres`]).

use crate::wording::counted;
use jmpp_args::output::{create_file, print_json, Format};
use jmpp_core::classify::scorer::ClassLibrary;
use jmpp_core::discover::batch::{
    classify_by_centres, discover, score_against_labels, DiscoverySettings, FEATURE_NAMES,
};
use jmpp_core::filter::tracking::Gate;
use jmpp_core::model::geodesy::EnuFrame;
use jmpp_core::model::linear::LinearModel;
use jmpp_core::model::observation::Track;
use jmpp_core::sim::simulation::Scenario;
use jmpp_io::csv_text::report_field;
use jmpp_io::library::{DiscoveryRecord, LearnedWith};
use std::collections::BTreeMap;
use std::io::Write;
use std::path::PathBuf;

/// Settings of a discovery run and where it reports.
pub struct DiscoverArgs {
    /// Column (track attribute) holding a known label, for scoring only.
    pub truth_column: Option<String>,
    /// Least rows of a track scored against the labels.
    pub min_points: usize,
    /// Innovation gate of the filter (outliers filtered as missing), or none.
    pub gate: Option<Gate>,
    /// Labels of a second score, over the tracks with one of them (empty: none).
    pub score_labels: Vec<String>,
    /// Least acceleration samples of a track to be profiled at all.
    pub min_samples: usize,
    /// Largest number of classes searched.
    pub max_classes: usize,
    /// Seed of calibration and clustering.
    pub seed: u64,
    /// Per-track CSV.
    pub out: PathBuf,
    /// Where to save the learned class library.
    pub save_classes: Option<PathBuf>,
    /// SVG of tracks on the ENU map coloured by class.
    pub map: Option<PathBuf>,
    /// SVG of the profile features coloured by class.
    pub scatter: Option<PathBuf>,
    /// Summary format.
    pub format: Format,
    /// The spinner to finish before the summary.
    pub busy: jmpp_args::output::ProgressBar,
    /// A saved library to start from: its classes keep their names, clusters of this data
    /// that match none of them are new classes.
    pub start: Option<(ClassLibrary, DiscoveryRecord)>,
    /// The settings the classes are learned with, recorded in the saved library.
    pub learned_with: LearnedWith,
    /// What reading and cleaning did.
    pub accounting: crate::input::Accounting,
}

/// How `jmpp profile --classes LIB.json` classifies with a discovered library, and where it
/// reports.
pub struct ClassifySettings<'a> {
    /// What reading and cleaning did.
    pub accounting: &'a crate::input::Accounting,
    /// Seed of the noise calibration.
    pub seed: u64,
    /// Least acceleration samples of a classified track.
    pub min_samples: usize,
    /// Innovation gate of the filter, as the library was learned with.
    pub gate: Option<Gate>,
    /// Per-track CSV.
    pub out: &'a std::path::Path,
    /// Summary format.
    pub format: Format,
    /// The spinner to finish before the summary.
    pub busy: &'a jmpp_args::output::ProgressBar,
}

/// Run discovery on cleaned tracks and report.
pub fn run(
    tracks: &[Track],
    files: &[String],
    model: &LinearModel,
    base: &Scenario,
    settings: &DiscoverArgs,
) -> anyhow::Result<()> {
    let start_saved = settings.start.as_ref().map(|(l, r)| (l, r.saved_classes()));
    let mut found = discover(
        tracks,
        model,
        base,
        &DiscoverySettings {
            gate: settings.gate,
            min_samples: settings.min_samples,
            max_classes: settings.max_classes,
            seed: settings.seed,
        },
        start_saved.as_ref().map(|(l, s)| (*l, s)),
    )?;
    let mut record = DiscoveryRecord::new(
        found.saved.clone(),
        serde_json::json!({
            "criterion": "bic, modes merged", "min_samples": settings.min_samples,
            "max_classes": settings.max_classes, "seed": settings.seed,
            "started_from_library": settings.start.is_some(),
        }),
    );
    record.learned_with = Some(settings.learned_with.clone());
    let label = |t: &Track| -> Option<String> {
        let col = settings.truth_column.as_ref()?;
        t.attributes
            .iter()
            .find(|(k, _)| k == col)
            .map(|(_, v)| v.clone())
    };
    if let Some(col) = &settings.truth_column {
        anyhow::ensure!(
            tracks.iter().any(|t| label(t).is_some()),
            "no track has a '{col}' column"
        );
    }
    let labels: Vec<Option<String>> = tracks.iter().map(label).collect();
    let scores = settings.truth_column.as_ref().map(|_| {
        score_against_labels(
            &found,
            tracks,
            &labels,
            settings.min_points,
            &settings.score_labels,
        )
    });
    // Classes named after their members' labels, where a truth column gives them.
    if let Some(s) = &scores {
        found.name_by_labels(&s.members);
    }
    let classes = found.names.len();
    let names = &found.names;
    let sizes = &found.sizes;
    let origin = &found.origin;
    let class_surface = &found.surface;
    let profiles = &found.profiles;
    let gated = found.gated;
    let used = &found.used;
    let points = &found.points;
    let unseen = &found.unseen;
    if let Some(path) = &settings.save_classes {
        let mut f = create_file(path)?;
        writeln!(
            f,
            "{}",
            jmpp_io::library::library_to_json(&found.library, Some(&record))
        )?;
        f.finish()?;
    }

    let members = scores
        .as_ref()
        .map_or_else(|| vec![BTreeMap::new(); classes], |s| s.members.clone());
    let scored = scores.as_ref().map_or(0, |s| s.scored);
    let (pur, ari) = scores
        .as_ref()
        .map_or((None, None), |s| (s.overall.purity, s.overall.ari));
    let subset_score = scores
        .as_ref()
        .and_then(|s| s.subset)
        .map(|s| (s.items, s.purity, s.ari));

    let mut out = create_file(&settings.out)?;
    write!(
        out,
        "file,track_id,rows,samples,interval_s,median_speed,cruise_speed,input_variance,class"
    )?;
    if let Some(c) = &settings.truth_column {
        write!(out, ",{}", report_field(c))?;
    }
    for ch in ["speed", "heading", "vertical"] {
        write!(out, ",{ch}_rate,{ch}_mean,{ch}_variance")?;
    }
    writeln!(out)?;
    let mut json_tracks = Vec::new();
    for (i, t) in tracks.iter().enumerate() {
        let Some(p) = &profiles[i] else { continue };
        let c = found.class_of(i).expect("a profiled track has a class");
        write!(
            out,
            "{},{},{},{},{:?},{:?},{:?},{:?},{}",
            report_field(&files[i]),
            report_field(&t.id),
            t.rows.len(),
            p.samples,
            p.interval,
            p.median_speed,
            p.cruise_speed,
            p.input_variance,
            report_field(&names[c])
        )?;
        if settings.truth_column.is_some() {
            write!(out, ",{}", report_field(&label(t).unwrap_or_default()))?;
        }
        for ch in [p.profile.speed, p.profile.heading, p.profile.vertical] {
            write!(out, ",{:?},{:?},{:?}", ch.rate, ch.mean, ch.variance)?;
        }
        writeln!(out)?;
        json_tracks.push(serde_json::json!({
            "file": files[i], "track_id": t.id, "rows": t.rows.len(), "samples": p.samples,
            "interval_s": p.interval, "median_speed": p.median_speed,
            "cruise_speed": p.cruise_speed, "class": c + 1, "label": label(t), "profile": p.profile,
            "input_variance": p.input_variance,
        }));
    }
    out.finish()?;

    if let Some(path) = &settings.map {
        let mut series = Vec::new();
        let mut named = vec![false; classes];
        // Geodetic tracks are each in a frame of their own: the map draws them in one, about
        // the centre of their origins.
        let map_frame = jmpp_core::model::geodesy::centre_of(
            tracks
                .iter()
                .filter_map(|t| t.frame_origin.map(|o| (o.lat, o.lon))),
        )
        .map(EnuFrame::new);
        for (&i, &c) in used.iter().zip(&found.assignment) {
            let own = tracks[i].frame_origin.map(EnuFrame::new);
            let points: Vec<(f64, f64)> = tracks[i]
                .rows
                .iter()
                .filter_map(|r| {
                    r.measurement.map(|m| {
                        let p = [m.position.x, m.position.y, m.position.z];
                        let p = match (&own, &map_frame) {
                            (Some(own), Some(map)) => map.to_enu(&own.to_geodetic(&p)),
                            _ => p,
                        };
                        (p[0] / 1e3, p[1] / 1e3)
                    })
                })
                .collect();
            series.push(jmpp_plot::Series {
                name: if named[c] {
                    String::new()
                } else {
                    names[c].clone()
                },
                points,
                style: jmpp_plot::Style::Line,
                colour: c,
            });
            named[c] = true;
        }
        jmpp_plot::line_chart(
            path,
            &jmpp_plot::Chart {
                title: "tracks by discovered class",
                x_label: "east (km)",
                y_label: "north (km)",
                log_y: false,
                equal_aspect: true,
                legend_outside: true,
            },
            &series,
        )?;
    }
    if let Some(path) = &settings.scatter {
        let series: Vec<jmpp_plot::Series> = (0..classes)
            .map(|c| jmpp_plot::Series {
                name: names[c].clone(),
                points: points
                    .iter()
                    .zip(used)
                    .zip(&found.assignment)
                    .filter(|(_, &a)| a == c)
                    .map(|((p, &i), _)| {
                        let h = profiles[i]
                            .as_ref()
                            .expect("used tracks are profiled")
                            .profile
                            .heading;
                        (p[0], (h.rate * (h.mean * h.mean + h.variance) + 1e-8).ln())
                    })
                    .collect(),
                style: jmpp_plot::Style::Points,
                colour: c,
            })
            .collect();
        jmpp_plot::line_chart(
            path,
            &jmpp_plot::Chart {
                title: "motion profiles by discovered class",
                x_label: "ln(cruise speed + 0.5 m/s), clustered on",
                y_label: "ln(heading-change intensity λ(μ²+σ²) + 1e-8), not clustered on",
                log_y: false,
                equal_aspect: false,
                legend_outside: true,
            },
            &series,
        )?;
    }

    let skipped = tracks.len() - used.len();
    settings.busy.finish_and_clear();
    match settings.format {
        Format::Json => print_json(&serde_json::json!({
            "input": settings.accounting.json,
            "tracks": json_tracks,
            "tracks_too_short": skipped,
            "files": {
                "profiles": settings.out, "class_library": settings.save_classes,
                "map": settings.map, "scatter": settings.scatter,
            },
            "gate": settings.gate.map(|g| serde_json::json!({
                "tail": g.tail, "rejected": gated.rejected, "restarts": gated.restarts,
            })),
            "classes": (0..classes).map(|c| serde_json::json!({
                "id": c + 1, "name": names[c], "size": sizes[c],
                "members": members[c], "centre": found.centres[c],
                "from_library": origin[c].is_some(), "surface": class_surface[c],
            })).collect::<Vec<_>>(),
            "library_classes_unseen": settings.start.as_ref().map(|_| &unseen),
            "modes": found.joins.iter().map(|(surface, first, j)| serde_json::json!({
                "surface": surface,
                "components": j.means.iter().zip(&j.weights).zip(&j.class_of).map(|((m, w), c)| serde_json::json!({
                    "mean": m, "weight": w, "class": names[first + c],
                })).collect::<Vec<_>>(),
                "ridgeline_ratios": j.ratios.iter().map(|&(a, b, r)| serde_json::json!({"a": a, "b": b, "ratio": r})).collect::<Vec<_>>(),
                "cutoff": j.cutoff,
            })).collect::<Vec<_>>(),
            "features": FEATURE_NAMES,
            "criterion": "bic, modes merged",
            "scored_tracks": scored,
            "min_points": settings.min_points,
            "purity": pur,
            "ari": ari,
            "labelled_subset": subset_score.map(|(n, p, a)| serde_json::json!({
                "labels": settings.score_labels, "tracks": n,
                "purity": p, "ari": a,
            })),
            "baselines": scores.as_ref().map(|s| s.baselines.iter().map(|(name, all, sub)| serde_json::json!({
                "answer": name, "purity": all.purity, "ari": all.ari,
                "labelled_subset": sub.map(|b| serde_json::json!({"purity": b.purity, "ari": b.ari})),
            })).collect::<Vec<_>>()),
            "completeness": scores.as_ref().map(|s| &s.completeness),
        })),
        Format::Table => {
            settings.accounting.print();
            println!(
                "{} profiled ({} too short, under {}); {} discovered (modes of the lowest-BIC mixture):",
                counted(used.len(), "track", "tracks"),
                skipped,
                counted(
                    settings.min_samples,
                    "acceleration sample",
                    "acceleration samples"
                ),
                counted(classes, "class", "classes")
            );
            for c in 0..classes {
                let m: Vec<String> = members[c].iter().map(|(l, n)| format!("{l} {n}")).collect();
                let new = settings.start.is_some() && origin[c].is_none();
                println!(
                    "  {:<14} {:>4} {}  {}{}",
                    names[c],
                    sizes[c],
                    if sizes[c] == 1 { "track " } else { "tracks" },
                    m.join(", "),
                    if new { "  (new class)" } else { "" }
                );
            }
            for (surface, _, j) in &found.joins {
                // The classes stay the same for every cutoff between the highest ratio of two
                // components in different classes and the lowest ratio that joined a pair.
                let lowest_joined = j
                    .ratios
                    .iter()
                    .filter(|r| r.2 >= j.cutoff)
                    .map(|r| r.2)
                    .fold(f64::INFINITY, f64::min);
                let highest_apart = j
                    .ratios
                    .iter()
                    .filter(|&&(a, b, _)| j.class_of[a] != j.class_of[b])
                    .map(|r| r.2)
                    .fold(f64::NEG_INFINITY, f64::max);
                let classes = j.class_of.iter().max().map_or(0, |c| c + 1);
                println!(
                    "  {} movers: {} joined into {} (ridgeline ratio >= {}){}{}",
                    if *surface { "surface" } else { "air" },
                    counted(j.means.len(), "mixture component", "mixture components"),
                    counted(classes, "class", "classes"),
                    j.cutoff,
                    if lowest_joined.is_finite() {
                        format!("; lowest ratio joined {lowest_joined:.3}")
                    } else {
                        String::new()
                    },
                    if highest_apart.is_finite() {
                        format!("; highest between classes {highest_apart:.3}")
                    } else {
                        String::new()
                    }
                );
            }
            if settings.start.is_some() && !unseen.is_empty() {
                println!(
                    "library classes not seen in this data (kept): {}",
                    unseen.join(", ")
                );
            }
            if let (Some(p), Some(col)) = (pur, &settings.truth_column) {
                println!(
                    "against '{col}' over {} tracks with >= {} rows: purity {p:.3}, ARI {}",
                    scored,
                    settings.min_points,
                    ari.map_or("n/a".into(), |a| format!("{a:.3}"))
                );
            }
            if let Some((n, p, a)) = subset_score {
                println!(
                    "over the {} of them labelled {}: purity {}, ARI {}",
                    n,
                    settings.score_labels.join(", "),
                    p.map_or("n/a".into(), |p| format!("{p:.3}")),
                    a.map_or("n/a".into(), |a| format!("{a:.3}"))
                );
            }
            if let Some(s) = &scores {
                let f = |x: Option<f64>| x.map_or("n/a".into(), |x| format!("{x:.3}"));
                for (name, all, sub) in &s.baselines {
                    print!(
                        "  trivial answer '{name}': purity {}, ARI {}",
                        f(all.purity),
                        f(all.ari)
                    );
                    match sub {
                        Some(b) => println!(" (labelled subset: {}, {})", f(b.purity), f(b.ari)),
                        None => println!(),
                    }
                }
                let c: Vec<String> = s
                    .completeness
                    .iter()
                    .map(|(l, v)| format!("{l} {v:.2}"))
                    .collect();
                println!(
                    "  completeness (share of a label's tracks in its largest class): {}",
                    c.join(", ")
                );
            }
            if let Some(g) = &settings.gate {
                println!(
                    "gate (tail {}): {} measurements rejected as outliers, {} restarts",
                    g.tail, gated.rejected, gated.restarts
                );
            }
            println!("per-track profiles: {}", settings.out.display());
            for (what, path) in [
                ("class library", &settings.save_classes),
                ("map", &settings.map),
                ("profile scatter", &settings.scatter),
            ] {
                if let Some(p) = path {
                    println!("{what}: {}", p.display());
                }
            }
        }
    }
    Ok(())
}

/// `jmpp profile FILES --classes LIB.json` with a discovered library: [`classify_by_centres`]
/// on every track, a CSV row per track (`out`) and a summary (class counts, tracks left
/// unclassified) as a table or JSON with every track.
pub fn run_classify(
    tracks: &[Track],
    files: &[String],
    model: &LinearModel,
    base: &Scenario,
    library: &ClassLibrary,
    record: &DiscoveryRecord,
    how: &ClassifySettings,
) -> anyhow::Result<()> {
    let (out, format, busy) = (how.out, how.format, how.busy);
    let classes = classify_by_centres(
        tracks,
        model,
        base,
        &record.saved_classes(),
        how.gate.as_ref(),
        how.seed,
        how.min_samples,
    )?;
    let mut csv = create_file(out)?;
    write!(csv, "file,track_id,rows,samples,class")?;
    for n in FEATURE_NAMES {
        write!(csv, ",{n}")?;
    }
    for n in &library.names {
        write!(csv, ",{}", report_field(&format!("d2[{n}]")))?;
    }
    writeln!(csv)?;
    let mut counts = vec![0usize; library.len()];
    // Too few samples to be profiled; profiled, but no class of the track's group (air or
    // surface) in the library.
    let (mut too_short, mut no_group) = (0usize, 0usize);
    let mut json_tracks = Vec::with_capacity(tracks.len());
    for ((t, file), c) in tracks.iter().zip(files).zip(&classes) {
        let name = c
            .as_ref()
            .and_then(|c| c.class)
            .map(|k| library.names[k].clone());
        match c.as_ref().map(|c| c.class) {
            Some(Some(k)) => counts[k] += 1,
            Some(None) => no_group += 1,
            None => too_short += 1,
        }
        write!(
            csv,
            "{},{},{},{},{}",
            report_field(file),
            report_field(&t.id),
            t.rows.len(),
            c.as_ref().map_or(0, |c| c.samples),
            report_field(name.as_deref().unwrap_or(""))
        )?;
        match c {
            Some(c) => {
                for f in &c.features {
                    write!(csv, ",{f:?}")?;
                }
                for d in &c.squared_distances {
                    match d {
                        Some(d) => write!(csv, ",{d:?}")?,
                        None => write!(csv, ",")?,
                    }
                }
            }
            None => write!(csv, "{}", ",".repeat(FEATURE_NAMES.len() + library.len()))?,
        }
        writeln!(csv)?;
        json_tracks.push(serde_json::json!({
            "file": file, "track_id": t.id, "rows": t.rows.len(), "class": name,
            "samples": c.as_ref().map(|c| c.samples),
            "features": c.as_ref().map(|c| &c.features),
            "squared_distances": c.as_ref().map(|c| &c.squared_distances),
        }));
    }
    csv.finish()?;
    busy.finish_and_clear();
    match format {
        Format::Json => print_json(&serde_json::json!({
            "rule": "nearest discovery centre",
            "features": FEATURE_NAMES,
            "classes": library.names,
            "counts": library.names.iter().zip(&counts)
                .map(|(n, c)| (n.clone(), serde_json::json!(c)))
                .collect::<serde_json::Map<_, _>>(),
            "input": how.accounting.json,
            "unclassified": too_short + no_group,
            "tracks_too_short": too_short,
            "tracks_without_a_class_of_their_group": no_group,
            "tracks": json_tracks,
        })),
        Format::Table => {
            how.accounting.print();
            println!(
                "{} classified by the discovered library's nearest centre ({} too short, under \
                 {}; {} of a group, air or surface, the library has no class of):",
                counted(tracks.len() - too_short - no_group, "track", "tracks"),
                too_short,
                counted(
                    how.min_samples,
                    "acceleration sample",
                    "acceleration samples"
                ),
                no_group
            );
            for (n, c) in library.names.iter().zip(&counts) {
                println!("  {n:<16} {c}");
            }
            println!("per-track classes: {}", out.display());
        }
    }
    Ok(())
}
