//! Class library files: the classes' names and hyper-parameters Ψ_c as JSON, with a format
//! name and version so later versions can read older files.
//!
//! ```json
//! {"format": "jmpp-class-library", "version": 4, "gamma": "shape_scale",
//!  "names": ["class 1", ...], "priors": [{"speed": {...}, "heading": {...}, "vertical": {...}}, ...],
//!  "discovery": {"features": [...], "centres": [[...], ...], "members": [...],
//!                "component_centres": [[[...], ...], ...], "settings": {...},
//!                "learned_with": {"measurement_noise": 100.0, ...}}}
//! ```
//!
//! `discovery` (optional) is written by `jmpp profile --discover --save-classes`: the
//! clustering features, each class's centre in them and its member count, the settings of the
//! run, and (version 3) `learned_with`, every setting that changes a profile ([`LearnedWith`]),
//! so that a later run classifies, or starts a discovery, under the settings the classes were
//! learned with, and (version 4) `component_centres`, the means of the mixture components that
//! make each class. Version 1 files (no `discovery`), version 2 files (no `learned_with`) and
//! version 3 files (no components) still load.

use crate::error::{InputError, Problem};
use jmpp_core::classify::scorer::ClassLibrary;
use jmpp_core::discover::batch::SavedClasses;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The format name written into every library file.
pub const FORMAT: &str = "jmpp-class-library";
/// The current format version.
pub const VERSION: u32 = 4;

/// What a discovery run records beside the classes, so that a later run can start from them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DiscoveryRecord {
    /// Names of the clustering features (a later run must use the same).
    pub features: Vec<String>,
    /// Centre of each class in feature space.
    pub centres: Vec<Vec<f64>>,
    /// Member tracks of each class, over every run that added to it.
    pub members: Vec<usize>,
    /// Whether each class holds surface movers (tracks without altitude), which are clustered
    /// apart from air movers; absent in older files (all air).
    #[serde(default)]
    pub surface: Vec<bool>,
    /// The means of each class's mixture components, the points a new track is matched to
    /// (version 4; a class without them is matched to its centre).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub component_centres: Vec<Vec<Vec<f64>>>,
    /// Settings of the run that wrote the file.
    pub settings: serde_json::Value,
    /// Every setting that changes a track's profile, as the run that learned the classes had
    /// it; a run that classifies with (or starts discovery from) the library applies them.
    /// Absent in files before version 3.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub learned_with: Option<LearnedWith>,
}

/// The settings a discovered library was learned with: the version of jmpp and its profile
/// constants, the filter's noises, the gate, the cleaning and the calibration seed. Each
/// changes the features a track gets, so the classes' centres are only comparable with
/// features computed under the same settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LearnedWith {
    /// The jmpp version that learned the library.
    pub jmpp_version: String,
    /// Least time between the states of one acceleration sample (s).
    pub profile_spacing_s: f64,
    /// The reference step the acceleration samples are scaled to (s).
    pub reference_step_s: f64,
    /// `--measurement-noise`: measurement noise variance per axis (m²); R in our naming.
    pub measurement_noise: f64,
    /// `--process-noise-position` (m² per step).
    pub process_noise_position: f64,
    /// `--process-noise-velocity` ((m/s)² per step).
    pub process_noise_velocity: f64,
    /// `--unknown-input`: `folded` or `estimated`.
    pub unknown_input: String,
    /// `--input-variance` ((m/s)² per second).
    pub input_variance: f64,
    /// `--initial-velocity-variance` ((m/s)²).
    pub initial_velocity_variance: f64,
    /// `--gate`: the innovation gate's tail probability, if any.
    pub gate: Option<f64>,
    /// `--min-samples`: least acceleration samples of a profiled track.
    pub min_samples: usize,
    /// `--max-gap` (s): where tracks are split.
    pub max_gap: f64,
    /// `--keep-repeated`: whether repeated positions are kept as fixes.
    pub keep_repeated: bool,
    /// `--seed` of the noise calibration.
    pub seed: u64,
}

impl DiscoveryRecord {
    /// The saved classes, as the core's discovery reads them.
    pub fn saved_classes(&self) -> SavedClasses {
        SavedClasses {
            features: self.features.clone(),
            centres: self.centres.clone(),
            members: self.members.clone(),
            surface: self.surface.clone(),
            component_centres: self.component_centres.clone(),
        }
    }

    /// The record of `saved` classes, with the settings of the run that found them.
    pub fn new(saved: SavedClasses, settings: serde_json::Value) -> Self {
        DiscoveryRecord {
            features: saved.features,
            centres: saved.centres,
            members: saved.members,
            surface: saved.surface,
            component_centres: saved.component_centres,
            settings,
            learned_with: None,
        }
    }
}

#[derive(Serialize, Deserialize)]
struct LibraryFile {
    format: String,
    version: u32,
    #[serde(flatten)]
    library: ClassLibrary,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    discovery: Option<DiscoveryRecord>,
}

/// The most classes a library file may hold (a 2,000-class library took `jmpp profile` to
/// 6.2 GB).
pub const MAX_CLASSES: usize = 100;

/// Serialise a library, with the discovery record when there is one.
pub fn library_to_json(library: &ClassLibrary, discovery: Option<&DiscoveryRecord>) -> String {
    serde_json::to_string_pretty(&LibraryFile {
        format: FORMAT.into(),
        version: VERSION,
        library: library.clone(),
        discovery: discovery.cloned(),
    })
    .expect("library serialises")
}

/// Read a library file; errors name the file and, for JSON errors, the line.
pub fn read_library(path: &Path) -> Result<ClassLibrary, InputError> {
    read_library_file(path).map(|(library, _)| library)
}

/// Read a library file with its discovery record, if it has one.
pub fn read_library_file(
    path: &Path,
) -> Result<(ClassLibrary, Option<DiscoveryRecord>), InputError> {
    let text = crate::settings_text::read_settings_text(path)?;
    let file: LibraryFile = serde_json::from_str(&text).map_err(|e| {
        InputError::new(
            path,
            Some(e.line() as u64),
            None,
            Problem::InvalidScenario,
            e.to_string(),
        )
    })?;
    // `library` is flattened, which serde's deny_unknown_fields does not support: check the
    // top-level keys here, so that a misspelt field is an error, not silently ignored.
    if let Ok(serde_json::Value::Object(fields)) = serde_json::from_str::<serde_json::Value>(&text)
    {
        const KNOWN: [&str; 6] = ["format", "version", "names", "priors", "gamma", "discovery"];
        if let Some(unknown) = fields.keys().find(|k| !KNOWN.contains(&k.as_str())) {
            return Err(InputError::new(
                path,
                None,
                Some(unknown),
                Problem::InvalidScenario,
                format!("unknown field; a class library has {}", KNOWN.join(", ")),
            ));
        }
    }
    if file.format != FORMAT || file.version > VERSION {
        return Err(InputError::new(
            path,
            None,
            Some("format"),
            Problem::InvalidScenario,
            format!(
                "not a {FORMAT} file of version ≤ {VERSION} (found '{}' version {})",
                crate::byte_lines::quote(&file.format),
                file.version
            ),
        ));
    }
    let lib = file.library;
    if let Some(d) = &file.discovery {
        let c = lib.priors.len();
        if d.centres.len() != c
            || d.members.len() != c
            || !(d.surface.is_empty() || d.surface.len() == c)
            || d.centres.iter().any(|x| x.len() != d.features.len())
            || !(d.component_centres.is_empty() || d.component_centres.len() == c)
            || d.component_centres
                .iter()
                .flatten()
                .any(|x| x.len() != d.features.len())
        {
            return Err(InputError::new(
                path,
                None,
                Some("discovery"),
                Problem::InvalidScenario,
                "need one centre (one value per feature), one member count and (if any) one \
                 surface flag and one list of component centres per class",
            ));
        }
        // The features are logarithms (of a speed): a centre beyond
        // ±1e3 is corrupt (±1e308 made the Hungarian matching of --discover spin).
        if let Some(v) = d
            .centres
            .iter()
            .chain(d.component_centres.iter().flatten())
            .flatten()
            .find(|v| !(-1e3..=1e3).contains(*v))
        {
            return Err(InputError::new(
                path,
                None,
                Some("discovery.centres"),
                Problem::InvalidScenario,
                format!("a centre coordinate of {v:e}; features are logarithms within ±1e3"),
            ));
        }
    }
    if lib.priors.len() > MAX_CLASSES {
        return Err(InputError::new(
            path,
            None,
            Some("priors"),
            Problem::InvalidScenario,
            format!(
                "{} classes; a library has at most {MAX_CLASSES} (each class costs a \
                 training set of simulated objects)",
                lib.priors.len()
            ),
        ));
    }
    if lib.names.len() != lib.priors.len() || lib.priors.is_empty() {
        return Err(InputError::new(
            path,
            None,
            Some("priors"),
            Problem::InvalidScenario,
            "need one name per prior and at least one class",
        ));
    }
    for (i, p) in lib.priors.iter().enumerate() {
        p.validate().map_err(|e| {
            InputError::new(
                path,
                None,
                Some(&format!("priors[{i}]")),
                Problem::InvalidScenario,
                e.to_string(),
            )
        })?;
    }
    Ok((lib, file.discovery))
}

#[cfg(test)]
mod tests {
    use super::*;
    use jmpp_core::sim::simulation::Scenario;

    /// A library of more than 100 classes, or with a centre beyond ±1e3, is refused.
    #[test]
    fn oversized_libraries_and_absurd_centres_are_refused() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("lib.json");
        let mut lib = ClassLibrary::from_scenario(&Scenario::paper());
        let record = DiscoveryRecord {
            features: vec!["a".into(), "b".into()],
            centres: vec![vec![1.0, 2.0], vec![1e308, 0.0], vec![0.0, -1.0]],
            members: vec![5, 6, 7],
            surface: vec![],
            component_centres: vec![],
            settings: serde_json::json!({}),
            learned_with: None,
        };
        std::fs::write(&path, library_to_json(&lib, Some(&record))).unwrap();
        let e = read_library(&path).unwrap_err().to_string();
        assert!(e.contains("discovery.centres"), "{e}");
        for k in 0..101 {
            lib.names.push(format!("extra {k}"));
            lib.priors.push(lib.priors[0]);
        }
        std::fs::write(&path, library_to_json(&lib, None)).unwrap();
        let e = read_library(&path).unwrap_err().to_string();
        assert!(e.contains("at most 100"), "{e}");
    }

    /// A misspelt or foreign top-level field is an error naming it, not ignored.
    #[test]
    fn unknown_fields_are_refused() {
        let lib = ClassLibrary::from_scenario(&Scenario::paper());
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("lib.json");
        let text = library_to_json(&lib, None).replacen('{', "{\n  \"prior\": 1,", 1);
        std::fs::write(&path, text).unwrap();
        let e = read_library(&path).unwrap_err().to_string();
        assert!(
            e.contains("lib.json") && e.contains("prior") && e.contains("unknown field"),
            "{e}"
        );
    }

    #[test]
    fn round_trips_through_a_real_file() {
        let lib = ClassLibrary::from_scenario(&Scenario::paper());
        let dir = std::env::temp_dir().join(format!("jmpp-lib-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("lib.json");
        std::fs::write(&path, library_to_json(&lib, None)).unwrap();
        assert_eq!(read_library(&path).unwrap(), lib);
        // A version-1 file (no discovery record) still loads.
        std::fs::write(
            &path,
            library_to_json(&lib, None).replace("\"version\": 4", "\"version\": 1"),
        )
        .unwrap();
        assert_eq!(read_library_file(&path).unwrap(), (lib.clone(), None));
        let record = DiscoveryRecord {
            features: vec!["a".into(), "b".into()],
            centres: vec![vec![1.0, 2.0]; 3],
            members: vec![5, 6, 7],
            surface: vec![false, true, false],
            component_centres: vec![
                vec![vec![1.0, 2.0]],
                vec![vec![0.0, 1.0], vec![2.0, 3.0]],
                vec![],
            ],
            settings: serde_json::json!({"seed": 1}),
            learned_with: None,
        };
        std::fs::write(&path, library_to_json(&lib, Some(&record))).unwrap();
        assert_eq!(
            read_library_file(&path).unwrap(),
            (lib.clone(), Some(record.clone()))
        );
        let mut short = record;
        short.members.pop();
        std::fs::write(&path, library_to_json(&lib, Some(&short))).unwrap();
        assert!(read_library(&path)
            .unwrap_err()
            .to_string()
            .contains("one member count"));
        std::fs::write(
            &path,
            library_to_json(&lib, None).replace("jmpp-class-library", "other"),
        )
        .unwrap();
        assert!(read_library(&path)
            .unwrap_err()
            .to_string()
            .contains("not a jmpp-class-library"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
