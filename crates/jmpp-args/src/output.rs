//! Output format selection shared by every command that reports results.

use clap::ValueEnum;
use std::path::Path;

/// How results are printed on standard output.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ValueEnum)]
pub enum Format {
    /// An aligned table for people.
    #[default]
    Table,
    /// One JSON document for scripts.
    Json,
}

/// Print a JSON value (pretty) on standard output.
pub fn print_json(value: &serde_json::Value) {
    println!(
        "{}",
        serde_json::to_string_pretty(value).expect("JSON serialises")
    );
}

/// Create a directory (and parents), with the path in the error.
pub fn create_dir(dir: &Path) -> anyhow::Result<()> {
    std::fs::create_dir_all(dir)
        .map_err(|e| anyhow::anyhow!("cannot create directory {}: {e}", dir.display()))
}

/// Create an output file, with the path in the error: written to a temporary file beside it
/// and renamed onto `path` by [`OutputFile::finish`], so a failed run leaves no half-written
/// file and an existing file is replaced whole or not at all.
pub fn create_file(path: &Path) -> anyhow::Result<OutputFile> {
    let name = path
        .file_name()
        .ok_or_else(|| anyhow::anyhow!("cannot create {}: not a file name", path.display()))?;
    let mut temp_name = std::ffi::OsString::from(".");
    temp_name.push(name);
    temp_name.push(format!(".jmpp-{}.tmp", std::process::id()));
    let temp = path.with_file_name(temp_name);
    let f = std::fs::File::create(&temp)
        .map_err(|e| anyhow::anyhow!("cannot create {}: {e}", path.display()))?;
    Ok(OutputFile {
        path: path.to_path_buf(),
        temp,
        out: Some(std::io::BufWriter::new(f)),
    })
}

/// A file being written ([`create_file`]): the data go to a temporary file in the same
/// directory, which [`OutputFile::finish`] renames onto the target (a symlink there is
/// replaced, not followed). Dropped without `finish`, it removes the temporary file.
pub struct OutputFile {
    path: std::path::PathBuf,
    temp: std::path::PathBuf,
    out: Option<std::io::BufWriter<std::fs::File>>,
}

impl OutputFile {
    /// Flush, and put the file in place. A CSV file that replaces one of another layout (its
    /// header differs) is said on standard error, so that a run never silently overwrites a
    /// file of another kind.
    pub fn finish(mut self) -> anyhow::Result<()> {
        let out = self.out.take().expect("an unfinished file");
        let write_error =
            |e: std::io::Error| anyhow::anyhow!("writing {}: {e}", self.path.display());
        drop(out.into_inner().map_err(|e| write_error(e.into_error()))?);
        if let Some(old) = replaced_layout(&self.path, &self.temp) {
            eprintln!(
                "jmpp: replaced {}, which held another layout (its header was \"{old}\")",
                self.path.display()
            );
        }
        std::fs::rename(&self.temp, &self.path)
            .map_err(|e| anyhow::anyhow!("cannot create {}: {e}", self.path.display()))
    }
}

/// The header of the CSV file at `path` when the file `new` is to replace it and starts with
/// another header (first lines compared, up to 200 characters of the old one shown).
fn replaced_layout(path: &Path, new: &Path) -> Option<String> {
    use std::io::{BufRead, Read};
    if path.extension().and_then(|e| e.to_str()) != Some("csv") {
        return None;
    }
    let first_line = |p: &Path| -> Option<String> {
        let f = std::fs::File::open(p).ok()?;
        let mut line = Vec::new();
        std::io::BufReader::new(f)
            .take(64 * 1024)
            .read_until(b'\n', &mut line)
            .ok()?;
        Some(String::from_utf8_lossy(&line).trim_end().to_string())
    };
    let old = first_line(path)?;
    (old != first_line(new)?).then(|| old.chars().take(200).collect())
}

impl std::io::Write for OutputFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.out.as_mut().expect("an unfinished file").write(buf)
    }
    fn write_all(&mut self, buf: &[u8]) -> std::io::Result<()> {
        self.out
            .as_mut()
            .expect("an unfinished file")
            .write_all(buf)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.out.as_mut().expect("an unfinished file").flush()
    }
}

impl Drop for OutputFile {
    fn drop(&mut self) {
        if self.out.take().is_some() {
            let _ = std::fs::remove_file(&self.temp);
        }
    }
}

/// Refuse, before anything is written, an output path that is one of the `inputs` or that
/// another output also names (compared after resolving symlinks: the file's where it exists,
/// else its directory's).
pub fn check_outputs(
    inputs: &[std::path::PathBuf],
    outputs: &[(&str, &Path)],
) -> anyhow::Result<()> {
    let key = |p: &Path| {
        std::fs::canonicalize(p).unwrap_or_else(|_| {
            let dir = match p.parent() {
                Some(d) if !d.as_os_str().is_empty() => d,
                _ => Path::new("."),
            };
            match (std::fs::canonicalize(dir), p.file_name()) {
                (Ok(d), Some(name)) => d.join(name),
                _ => p.to_path_buf(),
            }
        })
    };
    let inputs: Vec<std::path::PathBuf> = inputs.iter().map(|p| key(p)).collect();
    let keys: Vec<std::path::PathBuf> = outputs.iter().map(|(_, p)| key(p)).collect();
    for (k, (option, path)) in outputs.iter().enumerate() {
        anyhow::ensure!(
            !inputs.contains(&keys[k]),
            "{option} {}: it is also an input; choose another output",
            path.display()
        );
        if let Some(j) = keys[..k].iter().position(|o| *o == keys[k]) {
            let other = outputs[j].0;
            anyhow::bail!(
                "{option} and {other} both name {}; choose different outputs",
                path.display()
            );
        }
    }
    Ok(())
}

pub use indicatif::ProgressBar;

/// A spinner with the elapsed time on a terminal, for work of unknown length (hidden when
/// standard error is not a terminal). Finish it (`finish_and_clear`) before printing a
/// summary.
pub fn working(message: &str) -> ProgressBar {
    spinner(message, || {
        indicatif::ProgressStyle::with_template("{spinner} {msg} {elapsed}")
            .expect("valid template")
    })
}

/// [`working`] with what a live feed has delivered so far, as `describe` says it each tick
/// ("1,204 frames, 310 positions, 12.3 KiB received"), for a command reading a live feed.
pub fn receiving(
    message: &str,
    describe: impl Fn() -> String + Clone + Send + Sync + 'static,
) -> ProgressBar {
    spinner(message, || {
        indicatif::ProgressStyle::with_template("{spinner} {msg} {received} {elapsed}")
            .expect("valid template")
            .with_key(
                "received",
                move |_: &indicatif::ProgressState, w: &mut dyn std::fmt::Write| {
                    let _ = write!(w, "{}", describe());
                },
            )
    })
}

/// Bytes as a person reads them: "812 B", "12.30 KiB", "3.10 MiB".
pub fn bytes(n: u64) -> String {
    indicatif::BinaryBytes(n).to_string()
}

/// A ticking spinner in `style` on a terminal's stderr, cleared when finished or dropped;
/// hidden when standard error is not a terminal.
fn spinner(message: &str, style: impl FnOnce() -> indicatif::ProgressStyle) -> ProgressBar {
    use std::io::IsTerminal;
    if !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new_spinner().with_finish(indicatif::ProgressFinish::AndClear);
    bar.set_style(style());
    bar.set_message(message.to_string());
    bar.enable_steady_tick(std::time::Duration::from_millis(200));
    bar
}

/// A progress bar on a terminal, hidden when standard error is not one.
pub fn progress(len: u64, message: &str) -> indicatif::ProgressBar {
    use std::io::IsTerminal;
    if !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(len);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{msg} [{bar:30}] {pos}/{len} {elapsed}")
            .expect("valid template")
            .progress_chars("=> "),
    );
    bar.set_message(message.to_string());
    bar
}
