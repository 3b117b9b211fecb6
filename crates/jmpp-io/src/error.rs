//! Input errors that say where: file, line and field.

use std::fmt;
use std::path::{Path, PathBuf};

/// What is wrong with an input row or file; also the key under which skipped rows are counted.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Problem {
    /// The file cannot be opened or read.
    Io,
    /// A required column is missing from the header.
    MissingColumn,
    /// A row has a different number of fields than the header.
    FieldCount,
    /// A field that must be a number is not.
    NotNumeric,
    /// A number is NaN or infinite.
    NotFinite,
    /// A row's position is partly given (e.g. x without y).
    PartialPosition,
    /// Time does not increase within a track.
    TimeNotIncreasing,
    /// The same row appears twice.
    DuplicateRow,
    /// A scenario key is unknown or a value has the wrong type.
    InvalidScenario,
    /// A value outside its range (latitude beyond ±90°, longitude beyond ±180°).
    OutOfRange,
    /// A Mode S / ADS-B input line or frame that is malformed (not hex, wrong length, no
    /// timestamp where one is needed).
    BadFrame,
    /// A Mode S frame that does not decode (parity/CRC failure or unknown format): normal in
    /// radio reception, always counted, never fatal.
    Undecodable,
    /// A valid message that carries no position (identification, velocity, surveillance
    /// replies, SBS-1 messages other than positions): counted, never fatal.
    NotPosition,
    /// A position message whose CPR position could not be resolved: no partner of the other
    /// parity within 30 s, no recent position of the aircraft, and no receiver reference
    /// valid for it; or refused by `rs1090`'s plausibility check (1200 km/h from its last
    /// position). Counted, never fatal.
    PositionUnresolved,
    /// A decoded position that implies a speed above 1200 km/h from the aircraft's last one
    /// (a corrupt frame that passed the parity check, or a wrong CPR zone). Counted, never
    /// fatal.
    ImpossibleSpeed,
    /// A line of a JSON-lines file that is not a JSON object.
    NotJson,
    /// A file that starts as Parquet but cannot be read as a flat Parquet table (or Parquet
    /// input in a build without the `parquet` feature).
    NotParquet,
    /// A line longer than the readers' bound (64 KiB): skipped up to its end.
    LineTooLong,
    /// A text line that is not UTF-8.
    NotUtf8,
}

impl Problem {
    /// A short snake_case name for reports and JSON.
    pub fn name(&self) -> &'static str {
        match self {
            Problem::Io => "io",
            Problem::MissingColumn => "missing_column",
            Problem::FieldCount => "field_count",
            Problem::NotNumeric => "not_numeric",
            Problem::NotFinite => "not_finite",
            Problem::PartialPosition => "partial_position",
            Problem::TimeNotIncreasing => "time_not_increasing",
            Problem::DuplicateRow => "duplicate_row",
            Problem::InvalidScenario => "invalid_scenario",
            Problem::OutOfRange => "out_of_range",
            Problem::BadFrame => "bad_frame",
            Problem::Undecodable => "undecodable",
            Problem::NotPosition => "not_position",
            Problem::PositionUnresolved => "position_unresolved",
            Problem::ImpossibleSpeed => "impossible_speed",
            Problem::NotJson => "not_json",
            Problem::NotParquet => "not_parquet",
            Problem::LineTooLong => "line_too_long",
            Problem::NotUtf8 => "not_utf8",
        }
    }
}

/// An input error: `FILE:LINE: field FIELD: MESSAGE`.
#[derive(Clone, Debug, PartialEq)]
pub struct InputError {
    /// The file.
    pub file: PathBuf,
    /// 1-based line, when known.
    pub line: Option<u64>,
    /// The field (column or key), when known.
    pub field: Option<String>,
    /// The kind of problem.
    pub problem: Problem,
    /// What is wrong, for a person.
    pub message: String,
}

impl InputError {
    /// A new error.
    pub fn new(
        file: &Path,
        line: Option<u64>,
        field: Option<&str>,
        problem: Problem,
        message: impl Into<String>,
    ) -> Self {
        InputError {
            file: file.to_path_buf(),
            line,
            field: field.map(str::to_string),
            problem,
            message: message.into(),
        }
    }
}

impl fmt::Display for InputError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if let Some(line) = self.line {
            write!(f, ":{line}")?;
        }
        write!(f, ": ")?;
        if let Some(field) = &self.field {
            write!(f, "field '{field}': ")?;
        }
        write!(f, "{}", self.message)
    }
}

impl std::error::Error for InputError {}
