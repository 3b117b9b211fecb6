//! What recorded tracks need before filtering, each step counted so nothing is dropped silently:
//!
//! * **exact duplicates** (same time and position as the row before) are dropped;
//! * **duplicate times** (the same time as the row kept before, or less than
//!   [`CleaningSettings::min_step`] after it, with another position) keep the first row and
//!   drop the rest: two fixes with no time between them cannot both be filtered, and the
//!   source order is the only order there is. A step of a nanosecond is no time either: the
//!   filter takes it, but every velocity difference over it is an acceleration of 10⁹ times
//!   the noise (a track with steps of 1e-9 s between its 1 s fixes got a profile speed mean of
//!   1.3e9 m/s²);
//! * **repeated positions** (a later row with exactly the position of the previous fix) become
//!   missing observations at their time, by default: a 1 s ADS-B state vector that was not
//!   refreshed repeats the old position, and filtering it as a fix invents a stop and a jump.
//!   [`RepeatedPositions::Keep`] keeps them (a moored ship really is where it was);
//! * **gaps** longer than [`CleaningSettings::max_gap`] split the track into pieces, each
//!   filtered from a fresh start.
//!
//! Outliers (altitude spikes) are left to the filter's innovation gate
//! ([`crate::filter::tracking::filter_track_gated`]), which sees the motion model.

use crate::model::observation::Observation;

/// What to do with a row that repeats the previous fix's position.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
pub enum RepeatedPositions {
    /// Treat it as a missing observation (default).
    #[default]
    Missing,
    /// Keep it as a fix.
    Keep,
}

/// Settings of the cleaning.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CleaningSettings {
    /// Longest time between consecutive rows of one piece (s).
    pub max_gap: f64,
    /// Repeated positions.
    pub repeated: RepeatedPositions,
    /// Least time after the previous kept row for a row to be kept (s); closer rows count as
    /// duplicate times. Default [`MIN_STEP`].
    #[serde(default = "default_min_step")]
    pub min_step: f64,
}

/// The default [`CleaningSettings::min_step`]: 1 ms, below the spacing of any position source
/// jmpp reads (ADS-B positions come at most every 0.5 s per aircraft, MAVLink at most at
/// 50 Hz) and far above the time resolution of their clocks.
pub const MIN_STEP: f64 = 1e-3;

fn default_min_step() -> f64 {
    MIN_STEP
}

impl Default for CleaningSettings {
    fn default() -> Self {
        CleaningSettings {
            max_gap: 600.0,
            repeated: RepeatedPositions::Missing,
            min_step: MIN_STEP,
        }
    }
}

/// Counts of what the cleaning did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct CleaningReport {
    /// Rows in.
    pub rows: usize,
    /// Rows dropped as exact duplicates.
    pub exact_duplicates: usize,
    /// Rows dropped for a time equal to the previous kept row's, or less than
    /// [`CleaningSettings::min_step`] after it.
    pub duplicate_times: usize,
    /// Rows whose repeated position became a missing observation (or was kept, with
    /// [`RepeatedPositions::Keep`]).
    pub repeated_positions: usize,
    /// Splits at gaps (pieces out = tracks in + splits).
    pub gap_splits: usize,
}

impl CleaningReport {
    /// Add another report.
    pub fn add(&mut self, o: &CleaningReport) {
        self.rows += o.rows;
        self.exact_duplicates += o.exact_duplicates;
        self.duplicate_times += o.duplicate_times;
        self.repeated_positions += o.repeated_positions;
        self.gap_splits += o.gap_splits;
    }

    /// Rows dropped.
    pub fn dropped(&self) -> usize {
        self.exact_duplicates + self.duplicate_times
    }
}

/// What [`RowCleaner::push`] made of a row.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum CleanedRow {
    /// Dropped: the previous row again.
    ExactDuplicate,
    /// Dropped: the previous row's time (within [`CleaningSettings::min_step`]) with another
    /// position.
    DuplicateTime,
    /// Kept (its repeated position possibly made missing); `new_piece`: it starts a new piece
    /// after a gap longer than [`CleaningSettings::max_gap`].
    Row {
        /// The row to filter.
        row: Observation,
        /// Whether it starts a new piece.
        new_piece: bool,
    },
}

/// The cleaning of one track, one row at a time: the push form that [`clean_track`] and a
/// streaming engine share. Rows must come in non-decreasing time order.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RowCleaner {
    last_fix: Option<crate::model::observation::Measurement>,
    last_raw: Option<Observation>,
}

impl RowCleaner {
    /// Clean one row, counting what was done in `report`.
    pub fn push(
        &mut self,
        row: &Observation,
        settings: &CleaningSettings,
        report: &mut CleaningReport,
    ) -> CleanedRow {
        report.rows += 1;
        let mut new_piece = false;
        if let Some(prev) = &self.last_raw {
            if prev == row {
                report.exact_duplicates += 1;
                return CleanedRow::ExactDuplicate;
            }
            if row.t - prev.t < settings.min_step {
                report.duplicate_times += 1;
                return CleanedRow::DuplicateTime;
            }
            if row.t - prev.t > settings.max_gap {
                report.gap_splits += 1;
                new_piece = true;
                self.last_fix = None;
            }
        }
        self.last_raw = Some(*row);
        let mut row = *row;
        if let (Some(z), Some(prev)) = (&row.measurement, &self.last_fix) {
            if z == prev {
                report.repeated_positions += 1;
                if settings.repeated == RepeatedPositions::Missing {
                    row.measurement = None;
                }
            }
        }
        if row.measurement.is_some() {
            self.last_fix = row.measurement;
        }
        CleanedRow::Row { row, new_piece }
    }
}

/// Clean one track's rows (in non-decreasing time order) into pieces ([`RowCleaner`]).
pub fn clean_track(
    rows: &[Observation],
    settings: &CleaningSettings,
) -> (Vec<Vec<Observation>>, CleaningReport) {
    let mut report = CleaningReport::default();
    let mut pieces: Vec<Vec<Observation>> = Vec::new();
    let mut current: Vec<Observation> = Vec::new();
    let mut cleaner = RowCleaner::default();
    for row in rows {
        if let CleanedRow::Row { row, new_piece } = cleaner.push(row, settings, &mut report) {
            if new_piece {
                pieces.push(std::mem::take(&mut current));
            }
            current.push(row);
        }
    }
    if !current.is_empty() {
        pieces.push(current);
    }
    (pieces, report)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::observation::Measurement;

    fn at(t: f64, x: f64) -> Observation {
        Observation {
            t,
            measurement: Some(Measurement::full(x, 0.0, 0.0)),
        }
    }

    #[test]
    fn every_row_is_used_or_counted() {
        let rows = vec![
            at(0.0, 0.0),
            at(0.0, 0.0), // exact duplicate
            at(0.0, 5.0), // duplicate time
            at(1.0, 1.0),
            at(2.0, 1.0), // repeated position → missing
            at(3.0, 3.0),
            at(1000.0, 9.0), // gap → new piece
            at(1001.0, 10.0),
        ];
        let (pieces, r) = clean_track(&rows, &CleaningSettings::default());
        assert_eq!(r.exact_duplicates, 1);
        assert_eq!(r.duplicate_times, 1);
        assert_eq!(r.repeated_positions, 1);
        assert_eq!(r.gap_splits, 1);
        assert_eq!(pieces.len(), 2);
        assert_eq!(pieces[0].len(), 4);
        assert!(pieces[0][2].measurement.is_none());
        let kept: usize = pieces.iter().map(|p| p.len()).sum();
        assert_eq!(kept + r.dropped(), rows.len());
        let (_, keep) = clean_track(
            &rows,
            &CleaningSettings {
                repeated: RepeatedPositions::Keep,
                ..Default::default()
            },
        );
        assert_eq!(keep.repeated_positions, 1);
        // A row less than 1 ms after the row kept before is a duplicate time; one 1 ms after
        // the kept row is kept, even when a dropped row came between.
        let rows = vec![at(0.0, 0.0), at(1e-9, 1.0), at(5e-4, 2.0), at(1e-3, 3.0)];
        let (pieces, r) = clean_track(&rows, &CleaningSettings::default());
        assert_eq!(r.duplicate_times, 2);
        assert_eq!(pieces[0].len(), 2);
        assert_eq!(pieces[0][1].t, 1e-3);
    }
}
