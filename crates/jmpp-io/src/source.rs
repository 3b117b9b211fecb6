//! Observation sources: what yields observations one at a time in the order they arrived,
//! the shape a streaming consumer reads ([`ObservationSource`]). [`TrackReplay`] replays
//! tracks already read (from files of any format jmpp reads) in arrival order: by time, every
//! track interleaved, ties in track order, by a k-way merge that holds one cursor per track.

use jmpp_core::model::observation::{Observation, Track};
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// One observation of one track, as a source delivers it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Arrival {
    /// The track (an index the source defines: for [`TrackReplay`], into its tracks).
    pub track: usize,
    /// The observation.
    pub observation: Observation,
}

/// Anything that yields observations one at a time in arrival order.
pub trait ObservationSource {
    /// The next observation, or `None` when the source has ended.
    fn next_arrival(&mut self) -> Option<Arrival>;
}

/// A time that orders totally (`f64::total_cmp`), for the merge heap.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Time(f64);
impl Eq for Time {}
impl PartialOrd for Time {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Time {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.0.total_cmp(&other.0)
    }
}

/// Tracks replayed in arrival order (each track's rows must be in time order, as the readers
/// give them).
pub struct TrackReplay<'a> {
    tracks: &'a [Track],
    next_row: Vec<usize>,
    heap: BinaryHeap<Reverse<(Time, usize)>>,
}

impl<'a> TrackReplay<'a> {
    /// A replay of `tracks`.
    pub fn new(tracks: &'a [Track]) -> Self {
        let heap = tracks
            .iter()
            .enumerate()
            .filter_map(|(i, t)| t.rows.first().map(|r| Reverse((Time(r.t), i))))
            .collect();
        TrackReplay {
            tracks,
            next_row: vec![0; tracks.len()],
            heap,
        }
    }
}

impl ObservationSource for TrackReplay<'_> {
    fn next_arrival(&mut self) -> Option<Arrival> {
        let Reverse((_, i)) = self.heap.pop()?;
        let rows = &self.tracks[i].rows;
        let k = self.next_row[i];
        self.next_row[i] += 1;
        if let Some(next) = rows.get(k + 1) {
            self.heap.push(Reverse((Time(next.t), i)));
        }
        Some(Arrival {
            track: i,
            observation: rows[k],
        })
    }
}

impl Iterator for TrackReplay<'_> {
    type Item = Arrival;
    fn next(&mut self) -> Option<Arrival> {
        self.next_arrival()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn track(times: &[f64]) -> Track {
        Track {
            id: String::new(),
            rows: times
                .iter()
                .map(|&t| Observation {
                    t,
                    measurement: None,
                })
                .collect(),
            attributes: Vec::new(),
            frame_origin: None,
        }
    }

    /// The merge is the stable sort by time of every row (ties in track order).
    #[test]
    fn replays_by_time_with_ties_in_track_order() {
        let tracks = [
            track(&[0.0, 2.0, 5.0]),
            track(&[1.0, 2.0]),
            track(&[]),
            track(&[0.0, 9.0]),
        ];
        let got: Vec<(usize, f64)> = TrackReplay::new(&tracks)
            .map(|a| (a.track, a.observation.t))
            .collect();
        let mut want: Vec<(usize, f64)> = tracks
            .iter()
            .enumerate()
            .flat_map(|(i, t)| t.rows.iter().map(move |r| (i, r.t)))
            .collect();
        want.sort_by(|a, b| a.1.total_cmp(&b.1));
        assert_eq!(got, want);
    }
}
