//! Checkpoint files: any serialisable state, written whole or not at all (a temporary file
//! beside the target, then a rename), read back with a check of its format and version.
//!
//! Layout: the 16 bytes `jmpp-checkpoint\n`, a little-endian `u32` version, then the state in
//! CBOR (RFC 8949, with `ciborium`): compact, and exact for every `f64` (infinities included),
//! which a resumed run needs to give the same bytes as an uninterrupted one.

use serde::de::DeserializeOwned;
use serde::Serialize;
use std::io::{Read, Write};
use std::path::Path;

const MAGIC: &[u8; 16] = b"jmpp-checkpoint\n";

/// Write `state` to `path` atomically, under `version`.
pub fn write_checkpoint<T: Serialize>(path: &Path, version: u32, state: &T) -> Result<(), String> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => std::path::PathBuf::from("."),
    };
    let name = path
        .file_name()
        .ok_or_else(|| format!("{}: not a file name", path.display()))?
        .to_string_lossy()
        .to_string();
    let temporary = dir.join(format!(".{name}.{}.tmp", std::process::id()));
    let write = || -> Result<(), String> {
        let file = std::fs::File::create(&temporary).map_err(|e| e.to_string())?;
        let mut out = std::io::BufWriter::new(file);
        out.write_all(MAGIC).map_err(|e| e.to_string())?;
        out.write_all(&version.to_le_bytes())
            .map_err(|e| e.to_string())?;
        ciborium::into_writer(state, &mut out).map_err(|e| e.to_string())?;
        let file = out.into_inner().map_err(|e| e.to_string())?;
        file.sync_all().map_err(|e| e.to_string())?;
        std::fs::rename(&temporary, path).map_err(|e| e.to_string())
    };
    write().map_err(|e| {
        let _ = std::fs::remove_file(&temporary);
        format!("{}: cannot write the checkpoint: {e}", path.display())
    })
}

/// Read a checkpoint written under `version`.
pub fn read_checkpoint<T: DeserializeOwned>(path: &Path, version: u32) -> Result<T, String> {
    let context = |e: String| format!("{}: {e}", path.display());
    let file = std::fs::File::open(path).map_err(|e| context(format!("cannot open: {e}")))?;
    let mut input = std::io::BufReader::new(file);
    let mut head = [0u8; 20];
    input
        .read_exact(&mut head)
        .map_err(|_| context("not a jmpp checkpoint (too short)".into()))?;
    if &head[..16] != MAGIC {
        return Err(context("not a jmpp checkpoint".into()));
    }
    let found = u32::from_le_bytes([head[16], head[17], head[18], head[19]]);
    if found != version {
        return Err(context(format!(
            "checkpoint version {found}, this jmpp reads version {version}"
        )));
    }
    ciborium::from_reader(input).map_err(|e| context(format!("damaged checkpoint: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips_exactly_and_refuses_other_files() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("c.ckpt");
        let state = (vec![0.1f64, f64::INFINITY, -0.0, 1e-310], "x".to_string());
        write_checkpoint(&path, 3, &state).unwrap();
        let back: (Vec<f64>, String) = read_checkpoint(&path, 3).unwrap();
        assert_eq!(
            back.0.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            state.0.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
        );
        assert!(read_checkpoint::<(Vec<f64>, String)>(&path, 4)
            .unwrap_err()
            .contains("version 3"));
        std::fs::write(&path, b"hello").unwrap();
        assert!(read_checkpoint::<(Vec<f64>, String)>(&path, 3)
            .unwrap_err()
            .contains("not a jmpp checkpoint"));
        // Nothing but the checkpoint is left in the directory.
        write_checkpoint(&path, 3, &state).unwrap();
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }
}
