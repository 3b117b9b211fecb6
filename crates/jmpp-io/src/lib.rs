//! # jmpp-io
//!
//! Everything jmpp reads and writes, kept out of the pure core:
//!
//! * [`observations`]: the local-frame observations CSV `track_id,t,x,y,z`, reader and writer,
//!   with `--skip-bad` counting of rejected rows;
//! * [`states`]: filtered states, k-step predictions, simulation truth;
//! * [`scenario`]: scenario TOML files;
//! * [`library`]: class library JSON files (names and hyper-parameters Ψ);
//! * [`tracks`]: recorded tracks from geodetic CSV, local CSV and ADS-B, in one ENU frame;
//! * [`adsb`]: SBS-1 text, and Beast and AVR Mode S frames (feature `adsb`, with rs1090);
//! * [`source`]: observation sources, one observation at a time in arrival order;
//! * [`stream`]: byte streams (sockets, standard input) decoded into fixes incrementally,
//!   bounded, every bad line or frame counted;
//! * [`sink`]: event sinks (JSON Lines, CSV);
//! * `mavlink`: MAVLink telemetry logs and links (feature `mavlink`);
//! * [`feeds`]: live feeds (standard input, TCP with reconnect), each on a thread;
//! * [`checkpoint`]: checkpoint files, written atomically, versioned;
//! * [`float_text`]: numbers as `Display` writes them, fast (ryu);
//! * [`csv_text`]: RFC 4180 quoting of text fields, and neutralised spreadsheet formulas;
//! * [`read_report`]: what readers do with bad rows, and what they count;
//! * [`received`]: what a live source has delivered so far, for progress while listening;
//! * [`error`]: errors naming file, line and field.
#![warn(missing_docs)]

pub mod adsb;
mod byte_lines;
pub mod checkpoint;
mod csv_records;
pub mod csv_text;
pub mod error;
pub mod feeds;
pub mod float_text;
mod geodetic_rows;
pub mod grouped;
mod json_tracks;
pub mod library;
#[cfg(feature = "mavlink")]
pub mod mavlink;
pub mod mobility_trace;
pub mod observations;
mod parquet_tracks;
pub mod read_report;
pub mod received;
pub mod scenario;
pub mod settings_text;
pub mod sink;
pub mod source;
pub mod states;
pub mod stream;
pub mod tracks;
mod utc_time;

pub use utc_time::parse_start_time;

pub use error::{InputError, Problem};
