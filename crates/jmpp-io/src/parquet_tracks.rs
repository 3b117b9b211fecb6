//! Parquet files of the tabular layouts jmpp reads as CSV (jmpp's `track_id,t,lat,lon,alt_m`,
//! OpenSky state vectors, the `traffic` library's `timestamp,icao24,latitude,longitude,…`,
//! MarineCadastre AIS), with the `parquet` crate (Apache Arrow's Rust implementation, without
//! Arrow itself).
//!
//! A file is told apart by its magic bytes (`PAR1`) and read as the table it holds: each leaf
//! column one column, each row one record, handed to the CSV reader of its layout
//! ([`crate::tracks`]), so that a Parquet file and the CSV of the same table give the same
//! tracks and the same errors. Timestamps (`TIMESTAMP` in milliseconds, microseconds or
//! nanoseconds, as pandas and `traffic` write them) become Unix seconds; nulls become empty
//! fields. Errors name the row as the CSV's line would be (row 1 is line 2, after the header).
//! The table is held in memory as text while it is read.

use crate::error::{InputError, Problem};
#[cfg(feature = "parquet")]
use parquet::basic::{LogicalType, TimeUnit};
#[cfg(feature = "parquet")]
use parquet::file::reader::{FileReader, SerializedFileReader};
#[cfg(feature = "parquet")]
use parquet::record::Field;
#[cfg(feature = "parquet")]
use std::fmt::Write as _;
use std::path::Path;

/// Whether `head` (a file's first bytes) starts a Parquet file.
pub(crate) fn looks_like_parquet(head: &[u8]) -> bool {
    head.starts_with(b"PAR1")
}

/// In a build without the `parquet` feature: an error saying so.
#[cfg(not(feature = "parquet"))]
pub(crate) fn parquet_as_csv(path: &Path) -> Result<String, InputError> {
    Err(InputError::new(
        path,
        None,
        None,
        Problem::NotParquet,
        "a Parquet file; this jmpp was built without the `parquet` feature (cargo build \
         --features parquet)",
    ))
}

/// The table of the Parquet file at `path` as CSV text: a header of its column names, then
/// one line per row.
#[cfg(feature = "parquet")]
pub(crate) fn parquet_as_csv(path: &Path) -> Result<String, InputError> {
    let error =
        |problem: Problem, message: String| InputError::new(path, None, None, problem, message);
    let file =
        std::fs::File::open(path).map_err(|e| error(Problem::Io, format!("cannot open: {e}")))?;
    let reader = SerializedFileReader::new(file).map_err(|e| {
        error(
            Problem::NotParquet,
            format!("not a readable Parquet file: {e}"),
        )
    })?;
    let schema = reader.metadata().file_metadata().schema_descr_ptr();
    let columns = schema.columns();
    if schema.root_schema().get_fields().len() != columns.len() {
        return Err(error(
            Problem::NotParquet,
            "nested columns (groups, lists, maps); jmpp reads flat tables of one value per \
             column"
                .into(),
        ));
    }
    // Nanoseconds since the epoch per time unit, for the columns that hold timestamps.
    let timestamp_scale: Vec<Option<f64>> = columns
        .iter()
        .map(|c| match c.logical_type_ref() {
            Some(LogicalType::Timestamp { unit, .. }) => Some(match unit {
                TimeUnit::MILLIS => 1e-3,
                TimeUnit::MICROS => 1e-6,
                TimeUnit::NANOS => 1e-9,
            }),
            _ => None,
        })
        .collect();
    let mut text = String::new();
    for (i, c) in columns.iter().enumerate() {
        if i > 0 {
            text.push(',');
        }
        text.push_str(&crate::csv_text::csv_field(c.name()));
    }
    text.push('\n');
    let rows = reader
        .get_row_iter(None)
        .map_err(|e| error(Problem::NotParquet, e.to_string()))?;
    for (k, row) in rows.enumerate() {
        let row = row.map_err(|e| {
            let e = e.to_string();
            // The codecs built in: snappy (pandas, traffic), zstd (polars) and gzip.
            let codec = if e.contains("Disabled feature") {
                "; jmpp reads Parquet pages compressed with snappy, zstd or gzip, or uncompressed"
            } else {
                ""
            };
            InputError::new(
                path,
                Some(k as u64 + 2),
                None,
                Problem::NotParquet,
                format!("row {}: {e}{codec}", k + 1),
            )
        })?;
        for (i, (_, field)) in row.get_column_iter().enumerate() {
            if i > 0 {
                text.push(',');
            }
            push_field(&mut text, field, timestamp_scale.get(i).copied().flatten());
        }
        text.push('\n');
    }
    Ok(text)
}

#[cfg(feature = "parquet")]
/// One field as CSV text: numbers as `Display` writes them, timestamps as Unix seconds,
/// strings quoted where they must be, null empty.
fn push_field(text: &mut String, field: &Field, timestamp_scale: Option<f64>) {
    let _ = match field {
        Field::Null => Ok(()),
        Field::Bool(b) => write!(text, "{b}"),
        Field::Byte(v) => write!(text, "{v}"),
        Field::Short(v) => write!(text, "{v}"),
        Field::Int(v) => write!(text, "{v}"),
        Field::Long(v) => match timestamp_scale {
            Some(scale) => write!(text, "{}", seconds(*v, scale)),
            None => write!(text, "{v}"),
        },
        Field::UByte(v) => write!(text, "{v}"),
        Field::UShort(v) => write!(text, "{v}"),
        Field::UInt(v) => write!(text, "{v}"),
        Field::ULong(v) => write!(text, "{v}"),
        Field::Float16(v) => write!(text, "{}", f32::from(*v)),
        Field::Float(v) => write!(text, "{}", f64::from(*v)),
        Field::Double(v) => write!(text, "{v}"),
        Field::Str(s) => {
            text.push_str(&crate::csv_text::csv_field(s));
            Ok(())
        }
        Field::TimestampMillis(v) => write!(text, "{}", seconds(*v, 1e-3)),
        Field::TimestampMicros(v) => write!(text, "{}", seconds(*v, 1e-6)),
        Field::Date(days) => write!(text, "{}", *days as f64 * 86_400.0),
        // Decimals, bytes, times of day and nested values are no coordinate or time jmpp
        // reads: they are carried as text (an attribute column) through their own display.
        other => {
            text.push_str(&crate::csv_text::csv_field(&other.to_string()));
            Ok(())
        }
    };
}

#[cfg(feature = "parquet")]
/// `count` units of `scale` seconds since the epoch, in seconds: whole seconds and the rest
/// apart, so that microseconds survive the conversion of a present-day instant.
fn seconds(count: i64, scale: f64) -> f64 {
    let per_second = (1.0 / scale).round() as i64;
    let (whole, rest) = (count.div_euclid(per_second), count.rem_euclid(per_second));
    whole as f64 + rest as f64 * scale
}

#[cfg(all(test, feature = "parquet"))]
pub(crate) mod tests {
    use super::*;
    use parquet::basic::Compression;
    use parquet::data_type::{ByteArray, ByteArrayType, DoubleType, Int64Type};
    use parquet::file::properties::WriterProperties;
    use parquet::file::writer::SerializedFileWriter;
    use std::sync::Arc;

    /// The `traffic` library's table as pandas writes it (nanosecond UTC timestamps, snappy
    /// pages): two aircraft, one row without altitude, a callsign missing.
    pub(crate) fn write_traffic_parquet(path: &Path) {
        write_traffic_parquet_with(path, Compression::SNAPPY)
    }

    /// The same table with pages compressed by `compression`.
    fn write_traffic_parquet_with(path: &Path, compression: Compression) {
        let schema = Arc::new(
            parquet::schema::parser::parse_message_type(
                "message schema {
                   REQUIRED INT64 timestamp (TIMESTAMP(NANOS, true));
                   REQUIRED BINARY icao24 (UTF8);
                   OPTIONAL BINARY callsign (UTF8);
                   REQUIRED DOUBLE latitude;
                   REQUIRED DOUBLE longitude;
                   OPTIONAL DOUBLE altitude;
                 }",
            )
            .unwrap(),
        );
        let properties = Arc::new(
            WriterProperties::builder()
                .set_compression(compression)
                .build(),
        );
        let file = std::fs::File::create(path).unwrap();
        let mut writer = SerializedFileWriter::new(file, schema, properties).unwrap();
        let mut group = writer.next_row_group().unwrap();
        let t0 = 1_656_676_800_000_000_000i64;
        let mut column = 0;
        while let Some(mut c) = group.next_column().unwrap() {
            match column {
                0 => {
                    let t = [t0, t0 + 1_500_000_000, t0, t0 + 2_000_000_000];
                    c.typed::<Int64Type>().write_batch(&t, None, None).unwrap();
                }
                1 => {
                    let ids: Vec<ByteArray> = ["39b415", "39b415", "4ca7b4", "4ca7b4"]
                        .iter()
                        .map(|s| ByteArray::from(*s))
                        .collect();
                    c.typed::<ByteArrayType>()
                        .write_batch(&ids, None, None)
                        .unwrap();
                }
                2 => {
                    let names = [ByteArray::from("AFR1"), ByteArray::from("AFR1")];
                    c.typed::<ByteArrayType>()
                        .write_batch(&names, Some(&[1, 1, 0, 0]), None)
                        .unwrap();
                }
                3 => {
                    let lat = [48.0, 48.001, 52.0, 52.01];
                    c.typed::<DoubleType>()
                        .write_batch(&lat, None, None)
                        .unwrap();
                }
                4 => {
                    let lon = [2.0, 2.0, 4.0, 4.0];
                    c.typed::<DoubleType>()
                        .write_batch(&lon, None, None)
                        .unwrap();
                }
                _ => {
                    let alt = [10_000.0, 10_025.0, 30_000.0];
                    c.typed::<DoubleType>()
                        .write_batch(&alt, Some(&[1, 1, 1, 0]), None)
                        .unwrap();
                }
            }
            c.close().unwrap();
            column += 1;
        }
        group.close().unwrap();
        writer.close().unwrap();
    }

    /// The table as CSV text (`crate::tracks` reads it as that CSV's tracks).
    pub(crate) const TRAFFIC_CSV: &str = "timestamp,icao24,callsign,latitude,longitude,altitude\n\
         1656676800,39b415,AFR1,48,2,10000\n\
         1656676801.5,39b415,AFR1,48.001,2,10025\n\
         1656676800,4ca7b4,,52,4,30000\n\
         1656676802,4ca7b4,,52.01,4,\n";

    /// With pages in every codec read (snappy, zstd, gzip, none).
    #[test]
    fn a_parquet_table_is_its_csv_text() {
        let dir = tempfile::tempdir().unwrap();
        let parquet = dir.path().join("flights.parquet");
        for compression in [
            Compression::SNAPPY,
            Compression::ZSTD(Default::default()),
            Compression::GZIP(Default::default()),
            Compression::UNCOMPRESSED,
        ] {
            write_traffic_parquet_with(&parquet, compression);
            assert_eq!(
                parquet_as_csv(&parquet).unwrap(),
                TRAFFIC_CSV,
                "{compression:?}"
            );
        }
    }

    #[test]
    fn timestamps_become_unix_seconds() {
        assert_eq!(seconds(1_457_994_000_250, 1e-3), 1_457_994_000.25);
        assert_eq!(seconds(1_457_994_000_000_001, 1e-6), 1_457_994_000.000001);
        assert_eq!(seconds(-1_500, 1e-3), -1.5);
        assert_eq!(seconds(1_457_994_000_500_000_000, 1e-9), 1_457_994_000.5);
    }
}
