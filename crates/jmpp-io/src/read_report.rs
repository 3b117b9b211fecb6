//! What a reader does with bad rows ([`BadRows`]) and what it counts ([`ReadReport`]): rows
//! read, used, and skipped by kind of problem.

use crate::error::{InputError, Problem};
use std::collections::BTreeMap;

/// What to do with a bad row.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum BadRows {
    /// Stop at the first bad row with an error naming file, line and field (default).
    #[default]
    Fail,
    /// Skip bad rows and count them by kind.
    Skip,
}

impl BadRows {
    /// [`BadRows::Skip`] when `skip` (a `--skip-bad` flag), else [`BadRows::Fail`].
    pub fn skip_if(skip: bool) -> Self {
        if skip {
            BadRows::Skip
        } else {
            BadRows::Fail
        }
    }

    /// A bad row: the error itself under [`BadRows::Fail`], else counted under its problem.
    pub fn reject(self, report: &mut ReadReport, error: InputError) -> Result<(), InputError> {
        match self {
            BadRows::Fail => Err(error),
            BadRows::Skip => {
                report.count(error.problem);
                Ok(())
            }
        }
    }
}

/// How many rows were read, used and skipped (by kind).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ReadReport {
    /// Data rows in the file (header excluded).
    pub rows: usize,
    /// Rows used.
    pub used: usize,
    /// Rows skipped, per problem.
    pub skipped: BTreeMap<Problem, usize>,
}

impl ReadReport {
    /// Count one row skipped for `problem`.
    pub fn count(&mut self, problem: Problem) {
        *self.skipped.entry(problem).or_default() += 1;
    }

    /// Add another file's counts.
    pub fn add(&mut self, other: &ReadReport) {
        self.rows += other.rows;
        self.used += other.used;
        for (p, n) in &other.skipped {
            *self.skipped.entry(*p).or_default() += n;
        }
    }

    /// Total rows skipped.
    pub fn skipped_total(&self) -> usize {
        self.skipped.values().sum()
    }

    /// One line for people: `read 900 rows: 897 used, 3 skipped (2 not_numeric, 1 duplicate_row)`.
    pub fn summary(&self) -> String {
        let mut s = format!("read {} rows: {} used", self.rows, self.used);
        if !self.skipped.is_empty() {
            let parts: Vec<String> = self
                .skipped
                .iter()
                .map(|(p, n)| format!("{n} {}", p.name()))
                .collect();
            s += &format!(", {} skipped ({})", self.skipped_total(), parts.join(", "));
        }
        s
    }
}
