//! Settings files (scenario TOML, class library JSON) are read whole, so their size is
//! bounded first: the largest library jmpp accepts (100 classes) is a few tens of kilobytes,
//! and a file of gigabytes given by mistake is refused before it is read.

use crate::error::{InputError, Problem};
use std::path::Path;

/// The largest settings file read (bytes).
pub const MAX_SETTINGS_BYTES: u64 = 16 << 20;

/// The text of a settings file of at most [`MAX_SETTINGS_BYTES`].
pub fn read_settings_text(path: &Path) -> Result<String, InputError> {
    let io = |e: std::io::Error| {
        InputError::new(path, None, None, Problem::Io, format!("cannot read: {e}"))
    };
    let file = std::fs::File::open(path).map_err(io)?;
    let len = file.metadata().map_err(io)?.len();
    if len > MAX_SETTINGS_BYTES {
        return Err(InputError::new(
            path,
            None,
            None,
            Problem::OutOfRange,
            format!("{len} bytes: a settings file is at most {MAX_SETTINGS_BYTES} bytes"),
        ));
    }
    let mut text = String::new();
    use std::io::Read;
    // `take` bounds what a file still growing gives.
    file.take(MAX_SETTINGS_BYTES + 1)
        .read_to_string(&mut text)
        .map_err(io)?;
    if text.len() as u64 > MAX_SETTINGS_BYTES {
        return Err(InputError::new(
            path,
            None,
            None,
            Problem::OutOfRange,
            format!("a settings file is at most {MAX_SETTINGS_BYTES} bytes"),
        ));
    }
    Ok(text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn oversized_settings_files_are_refused_before_reading() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("huge.json");
        let file = std::fs::File::create(&path).unwrap();
        file.set_len(MAX_SETTINGS_BYTES + 1).unwrap();
        let e = read_settings_text(&path).unwrap_err().to_string();
        assert!(e.contains("at most 16777216 bytes"), "{e}");
        std::fs::write(&path, "{}").unwrap();
        assert_eq!(read_settings_text(&path).unwrap(), "{}");
    }
}
