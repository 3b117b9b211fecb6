//! `jmpp profile --discover`: classes learned from the data with no labels. Every track gets
//! a rate-invariant motion profile ([`jmpp_core::profile::batch::track_profile`]); the profiles'
//! features ([`features`]: median speed and the heading channel's pulse intensity) are
//! clustered with the default, scale-free criterion (BIC of a full-covariance Gaussian mixture,
//! [`jmpp_core::discover::recognition::Criterion::Bic`]), air movers (tracks with an altitude) and
//! surface movers (without one, as AIS gives them) apart, so that no class holds both; each
//! class's Ψ_c is fitted to its members;
//! with a truth column the classes are scored against the labels (purity, adjusted Rand
//! index over tracks with at least `--min-points` rows).

use crate::report::{create_file, print_json, Format};
use jmpp_core::classify::scorer::ClassLibrary;
use jmpp_core::discover::hyper_fit::fit_class_prior;
use jmpp_core::discover::recognition::{choose_clusters, match_identities, Criterion};
use jmpp_core::eval::cluster_agreement::{adjusted_rand_index, purity};
use jmpp_core::filter::tracking::{Gate, GateReport};
use jmpp_core::model::linear::LinearModel;
use jmpp_core::model::mobility::GammaParameterisation;
use jmpp_core::model::mobility::{ChannelProfile, ClassPrior};
use jmpp_core::numeric::kmeans::dist2;
use jmpp_core::profile::acceleration::{calibrate_noise_spaced, EstimationNoise};
use jmpp_core::profile::batch::{track_profile_gated, TrackProfile};
use jmpp_core::profile::fit::FitOptions;
use jmpp_core::profile::reference_step::{calibration_scenario, PROFILE_SPACING};
use jmpp_core::sim::simulation::{Dimensions, Scenario};
use jmpp_io::library::DiscoveryRecord;
use jmpp_io::observations::Track;
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::io::Write;
use std::path::PathBuf;

/// Settings of a discovery run.
pub struct DiscoverSettings {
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
    /// A saved library to start from: its classes keep their names, clusters of this data
    /// that match none of them are new classes.
    pub start: Option<(ClassLibrary, DiscoveryRecord)>,
}

/// Names of the clustering features, as recorded in saved libraries.
pub const FEATURE_NAMES: [&str; 2] = [
    "ln(median_speed + 0.5)",
    "ln(heading rate * (mean^2 + variance) + 1e-8)",
];

/// Classes searched around a starting library's count (the paper's ΔC).
pub const CLASS_SEARCH_DELTA: usize = 3;

/// Clustering features of a recorded track: `ln` of its median horizontal speed, and `ln` of
/// the pulse intensity `λ(μ² + σ²) + 10⁻⁸` of its heading channel (per second at the
/// reference step; a channel without pulses gives `ln 10⁻⁸`).
///
/// The speed and vertical channels are profiled and reported but not clustered on: AIS has
/// no altitude, ADS-B switches between barometric and GNSS altitude row by row and has
/// altitude spikes of tens of kilometres, which make the vertical channel's intensity a
/// property of the receiver rather than of the mover; and on the development set adding the
/// speed channel gave a lower purity (docs/REAL_DATA.md).
pub fn features(p: &TrackProfile) -> Vec<f64> {
    let intensity =
        |c: &ChannelProfile| (c.rate * (c.mean * c.mean + c.variance) + INTENSITY_FLOOR).ln();
    vec![(p.median_speed + 0.5).ln(), intensity(&p.profile.heading)]
}

/// Added to every pulse intensity before its logarithm.
const INTENSITY_FLOOR: f64 = 1e-8;

/// The sampling interval class of a track: its median row interval to two significant
/// digits (tracks in one class share one noise calibration).
fn interval_key(rows: &[jmpp_core::model::observation::Observation]) -> u64 {
    let dt = crate::track::median_step(rows).max(1e-3);
    let digits = 10f64.powf(dt.log10().floor() - 1.0);
    ((dt / digits).round() * digits * 1e3).round() as u64
}

/// Every track's rate-invariant profile ([`track_profile_gated`]) with one noise calibration
/// per (sampling interval, dimensionality), `None` where a track cannot be profiled or has
/// fewer than `min_samples` acceleration samples; and what the gate did over every track.
pub fn rate_invariant_profiles(
    tracks: &[Track],
    model: &LinearModel,
    base: &Scenario,
    gate: Option<&Gate>,
    seed: u64,
    min_samples: usize,
) -> (Vec<Option<TrackProfile>>, GateReport) {
    // One noise calibration per (sampling interval, dimensionality).
    let keys: Vec<(u64, bool)> = tracks
        .iter()
        .map(|t| (interval_key(&t.rows), t.is_horizontal_only()))
        .collect();
    let mut distinct = keys.clone();
    distinct.sort_unstable();
    distinct.dedup();
    let noises: Vec<EstimationNoise> = distinct
        .par_iter()
        .map(|&(key, flat)| {
            let mut s = calibration_scenario(base, key as f64 / 1e3);
            s.scenario.dimensions = if flat {
                Dimensions::Planar
            } else {
                Dimensions::Spatial
            };
            calibrate_noise_spaced(&s, model, false, 20, seed, PROFILE_SPACING)
        })
        .collect();
    let calibrations: BTreeMap<(u64, bool), EstimationNoise> =
        distinct.iter().copied().zip(noises).collect();
    let options = FitOptions::default();
    let results: Vec<Option<(TrackProfile, GateReport)>> = tracks
        .par_iter()
        .zip(&keys)
        .map(|(t, k)| track_profile_gated(&t.rows, model, &calibrations[k], &options, gate).ok())
        .collect();
    // What the gate did, over every track profiled or not.
    let mut gated = GateReport::default();
    for (_, g) in results.iter().flatten() {
        gated.add(g);
    }
    let profiles: Vec<Option<TrackProfile>> = results
        .into_iter()
        .map(|r| r.map(|(p, _)| p).filter(|p| p.samples >= min_samples))
        .collect();
    (profiles, gated)
}

/// Run discovery on cleaned tracks.
pub fn run(
    tracks: &[Track],
    model: &LinearModel,
    base: &Scenario,
    settings: &DiscoverSettings,
) -> anyhow::Result<()> {
    let (profiles, gated) = rate_invariant_profiles(
        tracks,
        model,
        base,
        settings.gate.as_ref(),
        settings.seed,
        settings.min_samples,
    );
    let used: Vec<usize> = (0..tracks.len())
        .filter(|&i| profiles[i].is_some())
        .collect();
    anyhow::ensure!(
        used.len() >= 2,
        "only {} tracks have at least {} acceleration samples; nothing to discover",
        used.len(),
        settings.min_samples
    );
    let points: Vec<Vec<f64>> = used
        .iter()
        .map(|&i| features(profiles[i].as_ref().unwrap()))
        .collect();
    if let Some((_, record)) = &settings.start {
        check_features(record)?;
    }
    // Air and surface movers (tracks with and without altitude) are clustered apart: a
    // surface track has no vertical channel, and no class holds both kinds. In each group:
    // without a library 1..=max_classes; from a library with C classes of that group C ± ΔC,
    // and each cluster is matched to one of them (Hungarian method on the centres) or is new.
    let surface_of: Vec<bool> = used
        .iter()
        .map(|&i| tracks[i].is_horizontal_only())
        .collect();
    let mut assignment = vec![0usize; used.len()];
    let mut centres: Vec<Vec<f64>> = Vec::new();
    let mut origin: Vec<Option<usize>> = Vec::new();
    let mut class_surface: Vec<bool> = Vec::new();
    for surface in [false, true] {
        let members: Vec<usize> = (0..used.len())
            .filter(|&k| surface_of[k] == surface)
            .collect();
        if members.is_empty() {
            continue;
        }
        let group_points: Vec<Vec<f64>> = members.iter().map(|&k| points[k].clone()).collect();
        let library_classes: Vec<usize> =
            settings
                .start
                .as_ref()
                .map_or_else(Vec::new, |(lib, record)| {
                    (0..lib.len())
                        .filter(|&o| record.is_surface_class(o) == surface)
                        .collect()
                });
        // (choose_clusters cuts the range to what the group's points can carry.)
        let (lo, hi) = if library_classes.is_empty() {
            (1, settings.max_classes)
        } else {
            let c = library_classes.len();
            (
                c.saturating_sub(CLASS_SEARCH_DELTA).max(1),
                c + CLASS_SEARCH_DELTA,
            )
        };
        let clustering = choose_clusters(&group_points, lo..=hi, Criterion::Bic, settings.seed);
        let offset = centres.len();
        for (&k, &a) in members.iter().zip(&clustering.assignment) {
            assignment[k] = offset + a;
        }
        let matched: Vec<Option<usize>> = match &settings.start {
            Some((_, record)) => {
                let old: Vec<Vec<f64>> = library_classes
                    .iter()
                    .map(|&o| record.centres[o].clone())
                    .collect();
                match_identities(&clustering.centres, &old)
                    .into_iter()
                    .map(|m| m.map(|j| library_classes[j]))
                    .collect()
            }
            None => vec![None; clustering.centres.len()],
        };
        class_surface.extend(std::iter::repeat_n(surface, clustering.centres.len()));
        centres.extend(clustering.centres);
        origin.extend(matched);
    }
    let clustering = jmpp_core::discover::recognition::Clustering {
        assignment,
        centres,
    };
    let classes = clustering.centres.len();
    let class_of: BTreeMap<usize, usize> = used
        .iter()
        .copied()
        .zip(clustering.assignment.iter().copied())
        .collect();
    let known: Vec<String> = settings
        .start
        .as_ref()
        .map_or_else(Vec::new, |(lib, _)| lib.names.clone());
    let mut names: Vec<String> = Vec::with_capacity(classes);
    let mut next = known.len() + 1;
    for o in &origin {
        names.push(match o {
            Some(o) => known[*o].clone(),
            None => loop {
                let name = format!("discovered {next}");
                next += 1;
                if !known.contains(&name) {
                    break name;
                }
            },
        });
    }
    let mut sizes = vec![0usize; classes];
    for &c in class_of.values() {
        sizes[c] += 1;
    }

    // Ψ_c of every class from its members' profiles; with a starting library, its classes
    // that this data did not show are kept as they were.
    let fitted: Vec<_> = (0..classes)
        .map(|c| {
            let members: Vec<_> = used
                .iter()
                .filter(|i| class_of[i] == c)
                .map(|&i| profiles[i].as_ref().unwrap().profile)
                .collect();
            fit_class_prior(&members, GammaParameterisation::ShapeScale)
        })
        .collect();
    let (library, record) = saved_library(
        settings,
        &names,
        &origin,
        &fitted,
        &sizes,
        &clustering.centres,
        &class_surface,
    );
    let unseen: Vec<String> = known
        .iter()
        .filter(|n| !names.contains(n))
        .cloned()
        .collect();
    if let Some(path) = &settings.save_classes {
        let mut f = create_file(path)?;
        writeln!(
            f,
            "{}",
            jmpp_io::library::library_to_json(&library, Some(&record))
        )?;
    }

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
    // Per class: members by label.
    let mut members: Vec<BTreeMap<String, usize>> = vec![BTreeMap::new(); classes];
    for (&i, &c) in &class_of {
        if let Some(l) = label(&tracks[i]) {
            *members[c].entry(l).or_default() += 1;
        }
    }
    // Scores over tracks with enough rows.
    let scored: Vec<usize> = class_of
        .keys()
        .copied()
        .filter(|&i| tracks[i].rows.len() >= settings.min_points && label(&tracks[i]).is_some())
        .collect();
    let scored_labels: Vec<String> = scored.iter().map(|&i| label(&tracks[i]).unwrap()).collect();
    let scored_refs: Vec<&str> = scored_labels.iter().map(String::as_str).collect();
    let scored_classes: Vec<usize> = scored.iter().map(|i| class_of[i]).collect();
    let (pur, ari) = if settings.truth_column.is_some() {
        (
            purity(&scored_classes, &scored_refs),
            adjusted_rand_index(&scored_classes, &scored_refs),
        )
    } else {
        (None, None)
    };
    // The same over the tracks labelled with one of --score-labels.
    let subset: Vec<usize> = (0..scored.len())
        .filter(|&k| settings.score_labels.iter().any(|l| *l == scored_labels[k]))
        .collect();
    let subset_score = (!settings.score_labels.is_empty()).then(|| {
        let classes: Vec<usize> = subset.iter().map(|&k| scored_classes[k]).collect();
        let labels: Vec<&str> = subset.iter().map(|&k| scored_refs[k]).collect();
        (
            purity(&classes, &labels),
            adjusted_rand_index(&classes, &labels),
        )
    });

    let mut out = create_file(&settings.out)?;
    write!(
        out,
        "track_id,rows,samples,interval_s,median_speed,input_variance,class"
    )?;
    if let Some(c) = &settings.truth_column {
        write!(out, ",{c}")?;
    }
    for ch in ["speed", "heading", "vertical"] {
        write!(out, ",{ch}_rate,{ch}_mean,{ch}_variance")?;
    }
    writeln!(out)?;
    let mut json_tracks = Vec::new();
    for (i, t) in tracks.iter().enumerate() {
        let Some(p) = &profiles[i] else { continue };
        let c = class_of[&i];
        write!(
            out,
            "{},{},{},{:?},{:?},{:?},{}",
            t.id,
            t.rows.len(),
            p.samples,
            p.interval,
            p.median_speed,
            p.input_variance,
            names[c]
        )?;
        if settings.truth_column.is_some() {
            write!(out, ",{}", label(t).unwrap_or_default())?;
        }
        for ch in [p.profile.speed, p.profile.heading, p.profile.vertical] {
            write!(out, ",{:?},{:?},{:?}", ch.rate, ch.mean, ch.variance)?;
        }
        writeln!(out)?;
        json_tracks.push(serde_json::json!({
            "track_id": t.id, "rows": t.rows.len(), "samples": p.samples,
            "interval_s": p.interval, "median_speed": p.median_speed,
            "class": c + 1, "label": label(t), "profile": p.profile,
            "input_variance": p.input_variance,
        }));
    }
    out.flush()?;

    if let Some(path) = &settings.map {
        let mut series = Vec::new();
        let mut named = vec![false; classes];
        for (&i, &c) in &class_of {
            let points: Vec<(f64, f64)> = tracks[i]
                .rows
                .iter()
                .filter_map(|r| {
                    r.measurement
                        .map(|m| (m.position.x / 1e3, m.position.y / 1e3))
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
                    .zip(&clustering.assignment)
                    .filter(|(_, &a)| a == c)
                    .map(|(p, _)| (p[0], p[1]))
                    .collect(),
                style: jmpp_plot::Style::Points,
                colour: c,
            })
            .collect();
        jmpp_plot::line_chart(
            path,
            &jmpp_plot::Chart {
                title: "motion profiles by discovered class",
                x_label: "ln(median speed + 0.5 m/s)",
                y_label: "ln(heading-change intensity λ(μ²+σ²))",
                log_y: false,
                equal_aspect: false,
                legend_outside: true,
            },
            &series,
        )?;
    }

    let skipped = tracks.len() - used.len();
    match settings.format {
        Format::Json => print_json(&serde_json::json!({
            "tracks": json_tracks,
            "tracks_too_short": skipped,
            "gate": settings.gate.map(|g| serde_json::json!({
                "tail": g.tail, "rejected": gated.rejected, "restarts": gated.restarts,
            })),
            "classes": (0..classes).map(|c| serde_json::json!({
                "id": c + 1, "name": names[c], "size": sizes[c],
                "members": members[c], "centre": clustering.centres[c],
                "from_library": origin[c].is_some(), "surface": class_surface[c],
            })).collect::<Vec<_>>(),
            "library_classes_unseen": settings.start.as_ref().map(|_| &unseen),
            "features": FEATURE_NAMES,
            "criterion": "bic",
            "scored_tracks": scored.len(),
            "min_points": settings.min_points,
            "purity": pur,
            "ari": ari,
            "labelled_subset": subset_score.map(|(p, a)| serde_json::json!({
                "labels": settings.score_labels, "tracks": subset.len(),
                "purity": p, "ari": a,
            })),
        })),
        Format::Table => {
            println!(
                "{} tracks profiled ({} too short, under {} samples); {} classes discovered (BIC):",
                used.len(),
                skipped,
                settings.min_samples,
                classes
            );
            for c in 0..classes {
                let m: Vec<String> = members[c].iter().map(|(l, n)| format!("{l} {n}")).collect();
                let new = settings.start.is_some() && origin[c].is_none();
                println!(
                    "  {:<14} {:>4} tracks  {}{}",
                    names[c],
                    sizes[c],
                    m.join(", "),
                    if new { "  (new class)" } else { "" }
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
                    scored.len(),
                    settings.min_points,
                    ari.map_or("n/a".into(), |a| format!("{a:.3}"))
                );
            }
            if let Some((p, a)) = subset_score {
                println!(
                    "over the {} of them labelled {}: purity {}, ARI {}",
                    subset.len(),
                    settings.score_labels.join(", "),
                    p.map_or("n/a".into(), |p| format!("{p:.3}")),
                    a.map_or("n/a".into(), |a| format!("{a:.3}"))
                );
            }
            if let Some(g) = &settings.gate {
                println!(
                    "gate (tail {}): {} measurements rejected as outliers, {} restarts",
                    g.tail, gated.rejected, gated.restarts
                );
            }
            println!("per-track profiles: {}", settings.out.display());
        }
    }
    Ok(())
}

/// The library a discovery run saves: every starting class (updated where this data matched
/// it: Ψ refitted on this run's members, which are added to its count, and the centre moved to
/// the count-weighted mean), then the new classes.
fn saved_library(
    settings: &DiscoverSettings,
    names: &[String],
    origin: &[Option<usize>],
    fitted: &[ClassPrior],
    sizes: &[usize],
    centres: &[Vec<f64>],
    surface: &[bool],
) -> (ClassLibrary, DiscoveryRecord) {
    let mut library = ClassLibrary {
        names: Vec::new(),
        priors: Vec::new(),
        gamma: GammaParameterisation::ShapeScale,
    };
    let mut record = DiscoveryRecord {
        features: FEATURE_NAMES.iter().map(|s| s.to_string()).collect(),
        centres: Vec::new(),
        members: Vec::new(),
        surface: Vec::new(),
        settings: serde_json::json!({
            "criterion": "bic", "min_samples": settings.min_samples,
            "max_classes": settings.max_classes, "seed": settings.seed,
            "started_from_library": settings.start.is_some(),
        }),
    };
    if let Some((lib, old)) = &settings.start {
        for o in 0..lib.len() {
            library.names.push(lib.names[o].clone());
            record.surface.push(old.is_surface_class(o));
            match origin.iter().position(|m| *m == Some(o)) {
                Some(c) => {
                    let (n_old, n_new) = (old.members[o] as f64, sizes[c] as f64);
                    library.priors.push(fitted[c]);
                    record.members.push(old.members[o] + sizes[c]);
                    record.centres.push(
                        old.centres[o]
                            .iter()
                            .zip(&centres[c])
                            .map(|(a, b)| (a * n_old + b * n_new) / (n_old + n_new).max(1.0))
                            .collect(),
                    );
                }
                None => {
                    library.priors.push(lib.priors[o]);
                    record.members.push(old.members[o]);
                    record.centres.push(old.centres[o].clone());
                }
            }
        }
    }
    for c in (0..names.len()).filter(|&c| origin[c].is_none()) {
        library.names.push(names[c].clone());
        library.priors.push(fitted[c]);
        record.members.push(sizes[c]);
        record.centres.push(centres[c].clone());
        record.surface.push(surface[c]);
    }
    (library, record)
}

/// A discovery record's features must be this version's.
fn check_features(record: &DiscoveryRecord) -> anyhow::Result<()> {
    anyhow::ensure!(
        record.features == FEATURE_NAMES,
        "the library's features {:?} are not this discovery's {:?}",
        record.features,
        FEATURE_NAMES
    );
    Ok(())
}

/// One track classified by a discovered library.
#[derive(Clone, Debug, serde::Serialize)]
pub struct LibraryClass {
    /// The track's rate-invariant profile's samples.
    pub samples: usize,
    /// Its clustering features ([`features`]).
    pub features: Vec<f64>,
    /// Its class: the library class of its group (air or surface) whose discovery centre is
    /// nearest in the features; `None` when the library has no class of that group.
    pub class: Option<usize>,
    /// Squared distance to every class's centre (`None` for a class of the other group).
    pub squared_distances: Vec<Option<f64>>,
}

/// Classify tracks with a library written by `--discover --save-classes` the way that
/// discovery grouped its own tracks: each track's rate-invariant profile and clustering
/// features, as discovery computes them, and the class of its group (air or surface) whose
/// centre is nearest in those features. (Classifying by the library's Ψ_c instead would compare
/// a per-step profile against priors fitted to 10 s-window profiles; on the development set it
/// agreed with discovery's own classes for 19 of 80 tracks, the nearest centre for 72.)
/// `None` for a track that cannot be profiled or has fewer than `min_samples` samples.
pub fn classify_with_record(
    tracks: &[Track],
    model: &LinearModel,
    base: &Scenario,
    record: &DiscoveryRecord,
    seed: u64,
    min_samples: usize,
) -> anyhow::Result<Vec<Option<LibraryClass>>> {
    check_features(record)?;
    let (profiles, _) = rate_invariant_profiles(tracks, model, base, None, seed, min_samples);
    Ok(tracks
        .iter()
        .zip(profiles)
        .map(|(t, p)| {
            let p = p?;
            let f = features(&p);
            let surface = t.is_horizontal_only();
            let squared_distances: Vec<Option<f64>> = record
                .centres
                .iter()
                .enumerate()
                .map(|(c, centre)| {
                    (record.is_surface_class(c) == surface).then(|| dist2(&f, centre))
                })
                .collect();
            let class = squared_distances
                .iter()
                .enumerate()
                .filter_map(|(c, d)| d.map(|d| (c, d)))
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .map(|(c, _)| c);
            Some(LibraryClass {
                samples: p.samples,
                features: f,
                class,
                squared_distances,
            })
        })
        .collect())
}

/// `jmpp profile FILES --classes LIB.json` with a discovered library: [`classify_with_record`]
/// on every track, a CSV row per track (`out`) and a summary (class counts, tracks left
/// unclassified) as a table or JSON with every track.
#[allow(clippy::too_many_arguments)]
pub fn run_classify(
    tracks: &[Track],
    files: &[String],
    model: &LinearModel,
    base: &Scenario,
    library: &ClassLibrary,
    record: &DiscoveryRecord,
    seed: u64,
    min_samples: usize,
    out: &std::path::Path,
    format: Format,
) -> anyhow::Result<()> {
    let classes = classify_with_record(tracks, model, base, record, seed, min_samples)?;
    let mut csv = create_file(out)?;
    write!(csv, "file,track_id,rows,samples,class")?;
    for n in FEATURE_NAMES {
        write!(csv, ",{n}")?;
    }
    for n in &library.names {
        write!(csv, ",d2[{n}]")?;
    }
    writeln!(csv)?;
    let mut counts = vec![0usize; library.len()];
    let mut unclassified = 0usize;
    let mut json_tracks = Vec::with_capacity(tracks.len());
    for ((t, file), c) in tracks.iter().zip(files).zip(&classes) {
        let name = c
            .as_ref()
            .and_then(|c| c.class)
            .map(|k| library.names[k].clone());
        match c.as_ref().and_then(|c| c.class) {
            Some(k) => counts[k] += 1,
            None => unclassified += 1,
        }
        write!(
            csv,
            "{file},{},{},{},{}",
            t.id,
            t.rows.len(),
            c.as_ref().map_or(0, |c| c.samples),
            name.as_deref().unwrap_or("")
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
    csv.flush()?;
    match format {
        Format::Json => print_json(&serde_json::json!({
            "rule": "nearest discovery centre",
            "features": FEATURE_NAMES,
            "classes": library.names,
            "counts": library.names.iter().zip(&counts)
                .map(|(n, c)| (n.clone(), serde_json::json!(c)))
                .collect::<serde_json::Map<_, _>>(),
            "unclassified": unclassified,
            "tracks": json_tracks,
        })),
        Format::Table => {
            println!(
                "{} tracks classified by the discovered library's nearest centre ({} unclassified: \
                 too few samples, or no class of their group):",
                tracks.len() - unclassified,
                unclassified
            );
            for (n, c) in library.names.iter().zip(&counts) {
                println!("  {n:<16} {c}");
            }
            println!("per-track classes: {}", out.display());
        }
    }
    Ok(())
}
