//! Class library files: the classes' names and hyper-parameters Ψ_c as JSON, with a format
//! name and version so later versions can read older files.
//!
//! ```json
//! {"format": "jmpp-class-library", "version": 1, "gamma": "shape_scale",
//!  "names": ["class 1", ...], "priors": [{"speed": {...}, "heading": {...}, "vertical": {...}}, ...]}
//! ```

use crate::error::{InputError, Problem};
use jmpp_core::classify::ClassLibrary;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The format name written into every library file.
pub const FORMAT: &str = "jmpp-class-library";
/// The current format version.
pub const VERSION: u32 = 1;

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct LibraryFile {
    format: String,
    version: u32,
    #[serde(flatten)]
    library: ClassLibrary,
}

/// Serialise a library.
pub fn library_to_json(library: &ClassLibrary) -> String {
    serde_json::to_string_pretty(&LibraryFile {
        format: FORMAT.into(),
        version: VERSION,
        library: library.clone(),
    })
    .expect("library serialises")
}

/// Read a library file; errors name the file and, for JSON errors, the line.
pub fn read_library(path: &Path) -> Result<ClassLibrary, InputError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| InputError::new(path, None, None, Problem::Io, format!("cannot read: {e}")))?;
    let file: LibraryFile = serde_json::from_str(&text).map_err(|e| {
        InputError::new(
            path,
            Some(e.line() as u64),
            None,
            Problem::InvalidScenario,
            e.to_string(),
        )
    })?;
    if file.format != FORMAT || file.version > VERSION {
        return Err(InputError::new(
            path,
            None,
            Some("format"),
            Problem::InvalidScenario,
            format!(
                "not a {FORMAT} file of version ≤ {VERSION} (found '{}' version {})",
                file.format, file.version
            ),
        ));
    }
    let lib = file.library;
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
    Ok(lib)
}

#[cfg(test)]
mod tests {
    use super::*;
    use jmpp_core::simulation::Scenario;

    #[test]
    fn round_trips_through_a_real_file() {
        let lib = ClassLibrary::from_scenario(&Scenario::paper());
        let dir = std::env::temp_dir().join(format!("jmpp-lib-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("lib.json");
        std::fs::write(&path, library_to_json(&lib)).unwrap();
        assert_eq!(read_library(&path).unwrap(), lib);
        std::fs::write(
            &path,
            library_to_json(&lib).replace("jmpp-class-library", "other"),
        )
        .unwrap();
        assert!(read_library(&path)
            .unwrap_err()
            .to_string()
            .contains("not a jmpp-class-library"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
