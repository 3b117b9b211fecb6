//! Classes of recorded tracks learned with no labels: the library call behind
//! `jmpp profile --discover`, and the nearest-centre classification of new tracks by a
//! library it saved.
//!
//! Every track gets a rate-invariant motion profile
//! ([`crate::profile::batch::track_profile_gated`], one noise calibration per sampling
//! interval and dimensionality); the profiles' [`track_features`] (the cruise speed) are
//! modelled by the Gaussian mixture of lowest BIC, whose components are joined into classes
//! where they make one density peak ([`crate::discover::mode_merging`]), air movers (tracks with an altitude) and surface movers (without one,
//! as AIS gives them) apart, so that no class holds both; each class's Ψ_c is fitted to its
//! members' profiles ([`fit_class_prior`], the paper's Step 4 refit). Started from a saved
//! library, each group searches `C ± ΔC` clusters around its `C` saved classes and matches
//! clusters to them by the Hungarian method on the centres; the rest are new classes.
//!
//! Departs from the paper, which clusters per-step EM profiles of simulated objects at one
//! sampling interval: recorded tracks come at any interval, so the profile is taken at a
//! reference step, and the clustering runs on one feature (the cruise speed) rather than on
//! Θ̂, with classes taken as modes of the mixture rather than as its components.

use crate::classify::scorer::ClassLibrary;
use crate::discover::hyper_fit::fit_class_prior;
use crate::discover::mode_merging::{choose_modes, ModeJoins, RIDGELINE_CUTOFF};
use crate::discover::recognition::match_identities;
use crate::eval::cluster_agreement::{adjusted_rand_index, purity};
use crate::filter::tracking::{Gate, GateReport};
use crate::model::linear::LinearModel;
use crate::model::mobility::{ClassPrior, GammaParameterisation};
use crate::model::observation::{median_interval, Observation, Track};
use crate::numeric::kmeans::dist2;
use crate::profile::acceleration::EstimationNoise;
use crate::profile::batch::{track_profile_gated, TrackProfile};
use crate::profile::fit::FitOptions;
use crate::profile::reference_step::PROFILE_SPACING;
use crate::sim::calibration::{calibrate_noise_spaced, calibration_scenario};
use crate::sim::simulation::{Dimensions, Scenario};
use rayon::prelude::*;
use std::collections::BTreeMap;

/// Names of the clustering features, as recorded in saved libraries.
pub const FEATURE_NAMES: [&str; 1] = ["ln(cruise_speed + 0.5)"];

/// Classes searched around a starting library's count (the paper's ΔC).
pub const CLASS_SEARCH_DELTA: usize = 3;

/// Clustering features of a recorded track: `ln` of its cruise speed
/// ([`TrackProfile::cruise_speed`], the 90th percentile of its 10 s windows' mean speeds) plus
/// 0.5 m/s.
///
/// The speed the mover keeps when it moves is the one motion quantity here that tells the
/// kinds apart whatever phase of flight or voyage a recording holds. The profile's channels
/// are reported but not clustered on: the heading channel's pulse intensity depends on how
/// much of a recording is turning (an airliner's departure against its cruise: on the
/// development set it spread airliners over three decades and split them into classes by
/// phase), AIS has no altitude, and ADS-B switches between barometric and GNSS altitude row
/// by row and has altitude spikes of tens of kilometres, which make the vertical channel a
/// property of the receiver rather than of the mover (docs/REAL_DATA.md).
pub fn track_features(p: &TrackProfile) -> Vec<f64> {
    vec![(p.cruise_speed + 0.5).ln()]
}

/// The sampling interval class of a track: its median row interval to two significant
/// digits, in ms (tracks in one class share one noise calibration).
fn interval_key(rows: &[Observation]) -> u64 {
    interval_key_of(median_interval(rows))
}

/// An interval (s) to two significant digits, in ms (at least 1 ms): the key of
/// [`rate_invariant_noise`]. Non-decreasing in `dt`, so the key of a median interval is the
/// median of the intervals' keys (what the online form, [`CentreTrack`], keeps).
pub fn interval_key_of(dt: f64) -> u64 {
    let dt = dt.max(1e-3);
    let digits = 10f64.powf(dt.log10().floor() - 1.0);
    ((dt / digits).round() * digits * 1e3).round() as u64
}

/// The estimation noise of rate-invariant profiles of tracks sampled every `key` ms
/// ([`interval_key_of`]), with altitude or without (`flat`): pulse-free movers of `base`
/// observed at that interval, filtered by `model`, cut at [`PROFILE_SPACING`].
pub fn rate_invariant_noise(
    base: &Scenario,
    model: &LinearModel,
    key: u64,
    flat: bool,
    seed: u64,
) -> EstimationNoise {
    let mut s = calibration_scenario(base, key as f64 / 1e3);
    s.scenario.dimensions = if flat {
        Dimensions::Planar
    } else {
        Dimensions::Spatial
    };
    calibrate_noise_spaced(&s, model, false, 20, seed, PROFILE_SPACING)
}

/// Every track's rate-invariant profile ([`track_profile_gated`]) with one noise calibration
/// per (sampling interval, dimensionality), `None` where a track cannot be profiled or has
/// fewer than `min_samples` acceleration samples; and what the gate did over every track.
/// `base` gives the calibration movers' noises and speed
/// ([`crate::sim::calibration::scenario_for_model`]).
pub fn rate_invariant_profiles(
    tracks: &[Track],
    model: &LinearModel,
    base: &Scenario,
    gate: Option<&Gate>,
    seed: u64,
    min_samples: usize,
) -> (Vec<Option<TrackProfile>>, GateReport) {
    let keys: Vec<(u64, bool)> = tracks
        .iter()
        .map(|t| (interval_key(&t.rows), t.is_horizontal_only()))
        .collect();
    let mut distinct = keys.clone();
    distinct.sort_unstable();
    distinct.dedup();
    let noises: Vec<EstimationNoise> = distinct
        .par_iter()
        .map(|&(key, flat)| rate_invariant_noise(base, model, key, flat, seed))
        .collect();
    let calibrations: BTreeMap<(u64, bool), EstimationNoise> =
        distinct.iter().copied().zip(noises).collect();
    let options = FitOptions::default();
    let results: Vec<Option<(TrackProfile, GateReport)>> = tracks
        .par_iter()
        .zip(&keys)
        .map(|(t, k)| track_profile_gated(&t.rows, model, &calibrations[k], &options, gate).ok())
        .collect();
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

/// The classes a discovery saved beside their Ψ_c, so that a later run can start from them
/// or classify by them.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SavedClasses {
    /// Names of the clustering features ([`FEATURE_NAMES`] for this version).
    pub features: Vec<String>,
    /// Centre of each class in feature space.
    pub centres: Vec<Vec<f64>>,
    /// Member tracks of each class, over every run that added to it.
    pub members: Vec<usize>,
    /// Whether each class holds surface movers.
    pub surface: Vec<bool>,
    /// The means of each class's mixture components (a class of several components is one
    /// density peak the mixture modelled with several); empty for a class saved without them,
    /// whose centre stands for it.
    #[serde(default)]
    pub component_centres: Vec<Vec<Vec<f64>>>,
}

impl SavedClasses {
    /// The squared distance from `features` to class `c`: to its nearest component centre,
    /// or to its centre where it has none.
    fn squared_distance(&self, features: &[f64], c: usize) -> f64 {
        match self.component_centres.get(c) {
            Some(parts) if !parts.is_empty() => parts
                .iter()
                .map(|m| dist2(features, m))
                .fold(f64::INFINITY, f64::min),
            _ => dist2(features, &self.centres[c]),
        }
    }

    /// Whether class `c` holds surface movers (false where the record does not say).
    pub fn is_surface_class(&self, c: usize) -> bool {
        self.surface.get(c).copied().unwrap_or(false)
    }

    /// The class of a track with clustering `features` ([`track_features`]): the class of its
    /// group (`surface`: a track without altitude) with the nearest component centre, and the
    /// squared distance to every class (`None` for the other group's).
    pub fn nearest(&self, features: &[f64], surface: bool) -> (Option<usize>, Vec<Option<f64>>) {
        let squared_distances: Vec<Option<f64>> = (0..self.centres.len())
            .map(|c| {
                (self.is_surface_class(c) == surface).then(|| self.squared_distance(features, c))
            })
            .collect();
        let class = squared_distances
            .iter()
            .enumerate()
            .filter_map(|(c, d)| d.map(|d| (c, d)))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(c, _)| c);
        (class, squared_distances)
    }

    /// The features must be this version's.
    pub fn check_features(&self) -> Result<(), DiscoveryError> {
        if self.features == FEATURE_NAMES {
            Ok(())
        } else {
            Err(DiscoveryError::Features {
                found: self.features.clone(),
            })
        }
    }
}

/// Settings of a discovery run.
#[derive(Clone, Debug)]
pub struct DiscoverySettings {
    /// Innovation gate of the filter (outliers filtered as missing), or none.
    pub gate: Option<Gate>,
    /// Least acceleration samples of a track to be profiled at all.
    pub min_samples: usize,
    /// Largest number of classes searched (without a starting library).
    pub max_classes: usize,
    /// Seed of calibration and clustering.
    pub seed: u64,
}

/// Why discovery could not run.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum DiscoveryError {
    /// Too few tracks could be profiled.
    #[error(
        "only {profiled} {} at least {min_samples} acceleration samples; nothing to discover",
        if *profiled == 1 { "track has" } else { "tracks have" }
    )]
    TooFewTracks {
        /// Tracks profiled.
        profiled: usize,
        /// The least samples asked.
        min_samples: usize,
    },
    /// A saved library's features are not this version's.
    #[error("the library's features {found:?} are not this discovery's {FEATURE_NAMES:?}")]
    Features {
        /// The library's features.
        found: Vec<String>,
    },
}

/// What a discovery run found.
#[derive(Clone, Debug)]
pub struct Discovery {
    /// Every track's profile (`None`: not profiled, too few samples).
    pub profiles: Vec<Option<TrackProfile>>,
    /// What the gate did.
    pub gated: GateReport,
    /// The profiled tracks (indices into the input), in input order.
    pub used: Vec<usize>,
    /// Their features ([`track_features`]), one per used track.
    pub points: Vec<Vec<f64>>,
    /// Their classes, one per used track (index into `names`).
    pub assignment: Vec<usize>,
    /// Each class's centre in feature space.
    pub centres: Vec<Vec<f64>>,
    /// Per group (air movers, then surface movers, where present): whether it is the surface
    /// group, the index of its first class, and how its mixture's components were joined.
    pub joins: Vec<(bool, usize, ModeJoins)>,
    /// Each class's starting-library class it was matched to, if any.
    pub origin: Vec<Option<usize>>,
    /// Whether each class is of surface movers.
    pub surface: Vec<bool>,
    /// Each class's name: a matched library class's, else `discovered N`.
    pub names: Vec<String>,
    /// Each class's member count in this run.
    pub sizes: Vec<usize>,
    /// The library to save: every starting class (updated where this data matched it), then
    /// the new classes.
    pub library: ClassLibrary,
    /// Its centres, member counts and groups.
    pub saved: SavedClasses,
    /// Starting-library classes this data did not show (kept as they were).
    pub unseen: Vec<String>,
}

impl Discovery {
    /// The class of input track `i`, if it was profiled.
    pub fn class_of(&self, i: usize) -> Option<usize> {
        self.used.binary_search(&i).ok().map(|k| self.assignment[k])
    }

    /// Name each new class (not matched to a starting library's) after the most common label
    /// among its `members` (per class, counts by label, e.g. [`LabelScores::members`]): the
    /// first in label order on a tie, with ` 2`, ` 3`, … where a name is taken already. A
    /// class without labelled members keeps its `discovered N`. The saved library carries the
    /// names, so that it classifies new data by kind.
    pub fn name_by_labels(&mut self, members: &[BTreeMap<String, usize>]) {
        for c in 0..self.names.len() {
            if self.origin[c].is_some() {
                continue;
            }
            // The most members; on a tie the first label (labels compared in reverse).
            let Some((label, _)) = members
                .get(c)
                .into_iter()
                .flatten()
                .max_by(|a, b| a.1.cmp(b.1).then(b.0.cmp(a.0)))
            else {
                continue;
            };
            let taken = |name: &str, names: &[String]| names.iter().any(|n| n == name);
            let mut name = label.clone();
            let mut k = 2;
            while taken(&name, &self.names) {
                name = format!("{label} {k}");
                k += 1;
            }
            self.names[c] = name.clone();
            self.library.names[c] = name;
        }
    }
}

/// Discover classes among `tracks` (cleaned, in one frame each), optionally starting from a
/// saved library and its record.
pub fn discover(
    tracks: &[Track],
    model: &LinearModel,
    base: &Scenario,
    settings: &DiscoverySettings,
    start: Option<(&ClassLibrary, &SavedClasses)>,
) -> Result<Discovery, DiscoveryError> {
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
    if used.len() < 2 {
        return Err(DiscoveryError::TooFewTracks {
            profiled: used.len(),
            min_samples: settings.min_samples,
        });
    }
    let points: Vec<Vec<f64>> = used
        .iter()
        .map(|&i| track_features(profiles[i].as_ref().expect("used tracks are profiled")))
        .collect();
    if let Some((_, record)) = start {
        record.check_features()?;
    }
    // Air and surface movers are clustered apart. In each group: without a library
    // 1..=max_classes; from a library with C classes of that group C ± ΔC, and each cluster
    // is matched to one of them (Hungarian method on the centres) or is new.
    let surface_of: Vec<bool> = used
        .iter()
        .map(|&i| tracks[i].is_horizontal_only())
        .collect();
    let mut assignment = vec![0usize; used.len()];
    let mut centres: Vec<Vec<f64>> = Vec::new();
    let mut component_centres: Vec<Vec<Vec<f64>>> = Vec::new();
    let mut joins = Vec::new();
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
        let library_classes: Vec<usize> = start.map_or_else(Vec::new, |(lib, record)| {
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
        let modes = choose_modes(&group_points, lo..=hi, RIDGELINE_CUTOFF, settings.seed);
        let clustering = modes.clustering;
        let offset = centres.len();
        joins.push((surface, offset, modes.joins));
        for (&k, &a) in members.iter().zip(&clustering.assignment) {
            assignment[k] = offset + a;
        }
        let matched: Vec<Option<usize>> = match start {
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
        component_centres.extend(modes.component_centres);
        origin.extend(matched);
    }
    let classes = centres.len();
    let known: Vec<String> = start.map_or_else(Vec::new, |(lib, _)| lib.names.clone());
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
    for &c in &assignment {
        sizes[c] += 1;
    }
    // Ψ_c of every class from its members' profiles.
    let fitted: Vec<ClassPrior> = (0..classes)
        .map(|c| {
            let members: Vec<_> = used
                .iter()
                .zip(&assignment)
                .filter(|(_, &a)| a == c)
                .map(|(&i, _)| profiles[i].as_ref().expect("profiled").profile)
                .collect();
            fit_class_prior(&members, GammaParameterisation::ShapeScale)
        })
        .collect();
    let (library, saved) = merged_library(
        start,
        &names,
        &origin,
        &fitted,
        &sizes,
        ClassPlaces {
            centres: &centres,
            components: &component_centres,
        },
        &class_surface,
    );
    let unseen: Vec<String> = known
        .iter()
        .filter(|n| !names.contains(n))
        .cloned()
        .collect();
    Ok(Discovery {
        profiles,
        gated,
        used,
        points,
        assignment,
        centres,
        joins,
        origin,
        surface: class_surface,
        names,
        sizes,
        library,
        saved,
        unseen,
    })
}

/// Where a run's classes lie in feature space.
struct ClassPlaces<'a> {
    /// Each class's centre.
    centres: &'a [Vec<f64>],
    /// Each class's component centres.
    components: &'a [Vec<Vec<f64>>],
}

/// The library a discovery run saves: every starting class (updated where this data matched
/// it: Ψ refitted on this run's members, which are added to its count, and the centre moved to
/// the count-weighted mean), then the new classes.
fn merged_library(
    start: Option<(&ClassLibrary, &SavedClasses)>,
    names: &[String],
    origin: &[Option<usize>],
    fitted: &[ClassPrior],
    sizes: &[usize],
    places: ClassPlaces,
    surface: &[bool],
) -> (ClassLibrary, SavedClasses) {
    let (centres, component_centres) = (places.centres, places.components);
    let mut library = ClassLibrary {
        names: Vec::new(),
        priors: Vec::new(),
        gamma: GammaParameterisation::ShapeScale,
    };
    let mut saved = SavedClasses {
        features: FEATURE_NAMES.iter().map(|s| s.to_string()).collect(),
        centres: Vec::new(),
        members: Vec::new(),
        surface: Vec::new(),
        component_centres: Vec::new(),
    };
    if let Some((lib, old)) = start {
        // A class saved without its components is its centre.
        let old_parts = |o: usize| match old.component_centres.get(o) {
            Some(parts) if !parts.is_empty() => parts.clone(),
            _ => vec![old.centres[o].clone()],
        };
        for o in 0..lib.len() {
            library.names.push(lib.names[o].clone());
            saved.surface.push(old.is_surface_class(o));
            match origin.iter().position(|m| *m == Some(o)) {
                Some(c) => {
                    let (n_old, n_new) = (old.members[o] as f64, sizes[c] as f64);
                    library.priors.push(fitted[c]);
                    saved.members.push(old.members[o] + sizes[c]);
                    saved.centres.push(
                        old.centres[o]
                            .iter()
                            .zip(&centres[c])
                            .map(|(a, b)| (a * n_old + b * n_new) / (n_old + n_new).max(1.0))
                            .collect(),
                    );
                    let mut parts = old_parts(o);
                    parts.extend(component_centres[c].iter().cloned());
                    saved.component_centres.push(parts);
                }
                None => {
                    library.priors.push(lib.priors[o]);
                    saved.members.push(old.members[o]);
                    saved.centres.push(old.centres[o].clone());
                    saved.component_centres.push(old_parts(o));
                }
            }
        }
    }
    for c in (0..names.len()).filter(|&c| origin[c].is_none()) {
        library.names.push(names[c].clone());
        library.priors.push(fitted[c]);
        saved.members.push(sizes[c]);
        saved.centres.push(centres[c].clone());
        saved.component_centres.push(component_centres[c].clone());
        saved.surface.push(surface[c]);
    }
    (library, saved)
}

/// Purity and adjusted Rand index of classes against labels (both `None` with fewer items
/// than they need).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct AgreementScore {
    /// Items scored.
    pub items: usize,
    /// Purity.
    pub purity: Option<f64>,
    /// Adjusted Rand index.
    pub ari: Option<f64>,
}

impl AgreementScore {
    /// The score of `classes` against `labels` (same length).
    pub fn of(classes: &[usize], labels: &[&str]) -> Self {
        AgreementScore {
            items: classes.len(),
            purity: purity(classes, labels),
            ari: adjusted_rand_index(classes, labels),
        }
    }
}

/// A discovery scored against known labels (never used to learn).
#[derive(Clone, Debug, PartialEq)]
pub struct LabelScores {
    /// Per class: its members by label.
    pub members: Vec<BTreeMap<String, usize>>,
    /// Profiled, labelled tracks with at least the least rows asked: the ones scored.
    pub scored: usize,
    /// The classes' agreement with the labels over the scored tracks.
    pub overall: AgreementScore,
    /// The same over the scored tracks whose label is one of a chosen set, when one is given.
    pub subset: Option<AgreementScore>,
    /// What two trivial answers score over the same tracks (overall, and the subset when one
    /// is given): every track in one class; tracks with an altitude in one class and tracks
    /// without (surface movers) in another. Purity rewards splitting (one class per track
    /// scores 1), so the adjusted Rand index beside these is the figure that counts.
    pub baselines: Vec<(&'static str, AgreementScore, Option<AgreementScore>)>,
    /// Per label over the scored tracks: the share of its tracks in its largest class (1 when
    /// a kind is not split; it does not see kinds merged, which ARI and purity do).
    pub completeness: BTreeMap<String, f64>,
}

/// Score `found` against `labels` (one per input track, `None` where a track has none) over
/// the profiled tracks with at least `min_rows` rows, and over those of them labelled with
/// one of `subset` (none when empty).
pub fn score_against_labels(
    found: &Discovery,
    tracks: &[Track],
    labels: &[Option<String>],
    min_rows: usize,
    subset: &[String],
) -> LabelScores {
    let mut members: Vec<BTreeMap<String, usize>> = vec![BTreeMap::new(); found.names.len()];
    for (&i, &c) in found.used.iter().zip(&found.assignment) {
        if let Some(l) = &labels[i] {
            *members[c].entry(l.clone()).or_default() += 1;
        }
    }
    // (track, class, label) of every scored track.
    let scored: Vec<(usize, usize, &str)> = found
        .used
        .iter()
        .zip(&found.assignment)
        .filter(|(&i, _)| tracks[i].rows.len() >= min_rows)
        .filter_map(|(&i, &c)| labels[i].as_deref().map(|l| (i, c, l)))
        .collect();
    let in_subset = |l: &str| subset.iter().any(|s| s == l);
    // An answer (a class per track) scored over all and over the subset.
    let score = |class_of: &dyn Fn(usize, usize) -> usize| {
        let (classes, names): (Vec<usize>, Vec<&str>) =
            scored.iter().map(|&(i, c, l)| (class_of(i, c), l)).unzip();
        let (sub_classes, sub_names): (Vec<usize>, Vec<&str>) = scored
            .iter()
            .filter(|(_, _, l)| in_subset(l))
            .map(|&(i, c, l)| (class_of(i, c), l))
            .unzip();
        (
            AgreementScore::of(&classes, &names),
            (!subset.is_empty()).then(|| AgreementScore::of(&sub_classes, &sub_names)),
        )
    };
    let (overall, subset_score) = score(&|_, c| c);
    // The trivial answers, over the same tracks.
    let (one, one_sub) = score(&|_, _| 0);
    let (split, split_sub) = score(&|i, _| usize::from(tracks[i].is_horizontal_only()));
    let mut per_label: BTreeMap<String, BTreeMap<usize, usize>> = BTreeMap::new();
    for &(_, c, l) in &scored {
        *per_label
            .entry(l.to_string())
            .or_default()
            .entry(c)
            .or_default() += 1;
    }
    let completeness = per_label
        .into_iter()
        .map(|(l, by_class)| {
            let total: usize = by_class.values().sum();
            let largest = by_class.values().copied().max().unwrap_or(0);
            (l, largest as f64 / total.max(1) as f64)
        })
        .collect();
    LabelScores {
        members,
        scored: scored.len(),
        overall,
        subset: subset_score,
        baselines: vec![
            ("one class", one, one_sub),
            ("air against surface", split, split_sub),
        ],
        completeness,
    }
}

/// One track classified by a discovered library.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LibraryClass {
    /// The track's rate-invariant profile's samples.
    pub samples: usize,
    /// Its clustering features ([`track_features`]).
    pub features: Vec<f64>,
    /// Its class: the library class of its group (air or surface) whose discovery centre is
    /// nearest in the features; `None` when the library has no class of that group.
    pub class: Option<usize>,
    /// Squared distance to every class's centre (`None` for a class of the other group).
    pub squared_distances: Vec<Option<f64>>,
}

/// Classify tracks with the classes a discovery saved, the way that discovery grouped its
/// own tracks: each track's rate-invariant profile and clustering features, as discovery
/// computes them, and the class of its group (air or surface) whose centre is nearest in those
/// features. (Classifying by the library's Ψ_c instead would compare a per-step profile
/// against priors fitted to 10 s-window profiles; on the development set it agreed with
/// discovery's own classes for 19 of 80 tracks, the nearest centre for 72.) `None` for a track
/// that cannot be profiled or has fewer than `min_samples` samples. `gate` must be the one the
/// discovery ran with, as must the model, `seed` and `min_samples`.
pub fn classify_by_centres(
    tracks: &[Track],
    model: &LinearModel,
    base: &Scenario,
    saved: &SavedClasses,
    gate: Option<&Gate>,
    seed: u64,
    min_samples: usize,
) -> Result<Vec<Option<LibraryClass>>, DiscoveryError> {
    saved.check_features()?;
    let (profiles, _) = rate_invariant_profiles(tracks, model, base, gate, seed, min_samples);
    Ok(tracks
        .iter()
        .zip(profiles)
        .map(|(t, p)| {
            let p = p?;
            let f = track_features(&p);
            let (class, squared_distances) = saved.nearest(&f, t.is_horizontal_only());
            Some(LibraryClass {
                samples: p.samples,
                features: f,
                class,
                squared_distances,
            })
        })
        .collect())
}

/// The online form of [`classify_by_centres`] for one track: rows and filter states pushed as
/// they come, the rate-invariant acceleration samples kept
/// ([`crate::profile::reference_step::WindowSamples`]), and the track's class by the nearest
/// centre whenever asked. Over a whole track it gives what [`classify_by_centres`] gives
/// for it (the noise calibrated for [`CentreTrack::noise_key`], e.g. by
/// [`rate_invariant_noise`]). Memory: a few hundred bytes, one row-interval count per distinct
/// key, and 40 bytes per acceleration sample (one per [`PROFILE_SPACING`] of track).
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CentreTrack {
    windows: crate::profile::reference_step::WindowSamples,
    /// Row intervals by [`interval_key_of`]: key (ms) and count.
    intervals: BTreeMap<u64, u64>,
    last_row: Option<f64>,
    /// Whether any measurement had an altitude.
    vertical: bool,
}

impl CentreTrack {
    /// A track with no rows yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// A cleaned row of the track (every row, with a measurement or not).
    pub fn push_row(&mut self, row: &Observation) {
        if let Some(t0) = self.last_row {
            *self
                .intervals
                .entry(interval_key_of(row.t - t0))
                .or_default() += 1;
        }
        self.last_row = Some(row.t);
        if row
            .measurement
            .is_some_and(|m| m.axes != crate::model::observation::ObservedAxes::Horizontal)
        {
            self.vertical = true;
        }
    }

    /// The filter's state after the row at `t`; true when it made an acceleration sample.
    pub fn push_state(&mut self, t: f64, state: &crate::filter::kalman::Gaussian) -> bool {
        self.windows.push(t, state)
    }

    /// Acceleration samples so far.
    pub fn samples(&self) -> usize {
        self.windows.series.len()
    }

    /// The calibration the track needs: its median row interval's key ([`interval_key_of`];
    /// 1 s before two rows) and whether it has no altitude.
    pub fn noise_key(&self) -> (u64, bool) {
        let n: u64 = self.intervals.values().sum();
        let key = if n == 0 {
            interval_key_of(1.0)
        } else {
            let mut seen = 0;
            *self
                .intervals
                .iter()
                .find(|(_, c)| {
                    seen += **c;
                    seen > n / 2
                })
                .expect("a median")
                .0
        };
        (key, !self.vertical)
    }

    /// The class by `saved` now, with `noise` calibrated for [`Self::noise_key`]; `None`
    /// before `min_samples` samples.
    pub fn classify(
        &self,
        saved: &SavedClasses,
        noise: &EstimationNoise,
        min_samples: usize,
    ) -> Option<LibraryClass> {
        if self.samples() < min_samples.max(1) {
            return None;
        }
        let p = crate::profile::batch::profile_of_series(
            self.windows.series.clone(),
            noise,
            &FitOptions::default(),
            f64::NAN,
        );
        let features = track_features(&p);
        let (class, squared_distances) = saved.nearest(&features, !self.vertical);
        Some(LibraryClass {
            samples: p.samples,
            features,
            class,
            squared_distances,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::filter::kalman::{Filter, KalmanFilter};
    use crate::filter::tracking::TrackFilter;
    use crate::sim::simulation::simulate;

    /// Rows and states pushed one at a time into a [`CentreTrack`] give, at the track's end,
    /// what [`classify_by_centres`] gives for the whole track.
    #[test]
    fn centre_track_online_equals_the_batch_classification() {
        let mut scenario = Scenario::paper();
        scenario.steps = 400;
        for c in &mut scenario.classes {
            c.objects = 2;
        }
        let model = LinearModel::paper(10.0);
        let tracks: Vec<Track> = simulate(&scenario, 5)
            .unwrap()
            .into_iter()
            .map(|s| Track {
                id: s.id.to_string(),
                rows: s.rows,
                attributes: Vec::new(),
                frame_origin: None,
            })
            .collect();
        let saved = SavedClasses {
            features: FEATURE_NAMES.iter().map(|s| s.to_string()).collect(),
            centres: vec![vec![1.0], vec![3.0], vec![2.0]],
            members: vec![1, 1, 1],
            surface: vec![false, false, true],
            component_centres: vec![vec![vec![0.5], vec![1.5]], vec![vec![3.0]], vec![]],
        };
        let batch = classify_by_centres(&tracks, &model, &scenario, &saved, None, 7, 10).unwrap();
        let KalmanFilter::Axis(f) = KalmanFilter::for_model(model) else {
            panic!("the paper's model has the axis form")
        };
        let mut classified = 0;
        for (track, expected) in tracks.iter().zip(&batch) {
            let mut online = CentreTrack::new();
            let mut filter = TrackFilter::new();
            for row in &track.rows {
                online.push_row(row);
                if let Some(s) = filter.push(&f, row) {
                    online.push_state(row.t, &f.gaussian(s));
                }
            }
            let (key, flat) = online.noise_key();
            assert_eq!(
                (key, flat),
                (interval_key(&track.rows), track.is_horizontal_only())
            );
            let noise = rate_invariant_noise(&scenario, &model, key, flat, 7);
            let got = online.classify(&saved, &noise, 10);
            assert_eq!(&got, expected, "track {}", track.id);
            classified += got.is_some() as usize;
        }
        assert!(classified > 0, "no track had enough samples");
    }
}
