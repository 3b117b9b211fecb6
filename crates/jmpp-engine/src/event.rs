//! The engine's events: what it says as observations arrive. Serialised (JSON lines, CBOR) as
//! one object with the schema version `v`, a sequence number `seq` (consecutive from 0 over a
//! run, continued across a resume), the event time `t` and the `kind` with its fields.

use jmpp_core::filter::kalman::Gaussian;
use jmpp_core::model::mobility::MotionProfile;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::sync::Arc;

/// The version of the event schema.
pub const SCHEMA_VERSION: u32 = 1;

/// One event.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Event {
    /// Schema version ([`SCHEMA_VERSION`]).
    pub v: u32,
    /// Sequence number.
    pub seq: u64,
    /// Event time (s): the observation's, or the watermark's for track ends and stats.
    pub t: f64,
    /// What happened.
    #[serde(flatten)]
    pub body: EventBody,
}

/// What an event says.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
#[allow(clippy::large_enum_variant)] // a state is the common event; boxing it costs more
pub enum EventBody {
    /// A filtered state after an observation (Step 1).
    State(StateEvent),
    /// Predictions from that state, one per step of the horizon.
    Prediction(PredictionEvent),
    /// A closed segment's running profile Θ̂ (eq. 9).
    Profile(ProfileEvent),
    /// A track's class: its posterior under the library when a segment closed, or its
    /// discovered class when a discovery round changed it.
    Class(ClassEvent),
    /// Discovery found a new class.
    ClassBirth(ClassChange),
    /// Discovery lost a class.
    ClassDeath(ClassChange),
    /// A track ended.
    TrackEnd(TrackEnd),
    /// A link's probability now reached ½.
    LinkUp(LinkEvent),
    /// A link up now is predicted to break within the topology horizon.
    LinkBreakPredicted(LinkEvent),
    /// A link's probability now fell below ½, or one of its tracks ended.
    LinkDown(LinkEvent),
    /// Counters.
    Stats(Stats),
}

/// A track as events name it.
#[derive(Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct TrackName {
    /// The source it came from.
    pub source: Arc<str>,
    /// Its id (`ID#k` for the k-th piece after a gap, as `jmpp track` names them).
    pub track: Arc<str>,
}

/// A filtered state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StateEvent {
    /// The track.
    #[serde(flatten)]
    pub name: TrackName,
    /// Whether the row had a measurement.
    pub observed: bool,
    /// Mean `[x y z vx vy vz]` (m, m/s, in the output frame: the run's local ENU frame) and
    /// covariance (row-major 6×6).
    #[serde(flatten)]
    pub estimate: Estimate,
}

/// A Gaussian estimate as events carry it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Estimate {
    /// Mean `[x y z vx vy vz]`.
    pub mean: [f64; 6],
    /// Covariance, row-major.
    pub cov: [[f64; 6]; 6],
}

impl From<&Gaussian> for Estimate {
    fn from(g: &Gaussian) -> Self {
        Estimate {
            mean: std::array::from_fn(|i| g.mean[i]),
            cov: std::array::from_fn(|i| std::array::from_fn(|j| g.cov[(i, j)])),
        }
    }
}

/// Predictions from one state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PredictionEvent {
    /// The track.
    #[serde(flatten)]
    pub name: TrackName,
    /// Steps 1, 2, … of the horizon.
    pub predictions: Vec<Prediction>,
}

/// The prediction at one horizon.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Prediction {
    /// Steps ahead.
    pub horizon: usize,
    /// The predicted time.
    pub t: f64,
    /// The predictive Gaussian.
    #[serde(flatten)]
    pub estimate: Estimate,
}

/// A closed segment.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ProfileEvent {
    /// The track.
    #[serde(flatten)]
    pub name: TrackName,
    /// The segment's index within the track (1-based).
    pub segment: usize,
    /// The running profile, once every channel has had a fit.
    pub profile: Option<MotionProfile>,
}

/// A track's class.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ClassEvent {
    /// The track.
    #[serde(flatten)]
    pub name: TrackName,
    /// `library` (a segment closed), `discovery` (a round changed the track's class) or
    /// `centres` (a discovered library's nearest centre).
    pub by: ClassBy,
    /// The segment's index (library), the discovery round, or the track's acceleration
    /// samples (centres).
    pub segment: usize,
    /// The most probable class's name (`None` before the heading channel has a segment of at
    /// least 10 samples); discovered classes are named `d<ID>`.
    pub class: Option<String>,
    /// The class-marginal posterior of the heading changes so far, per library class.
    pub posterior: Vec<f64>,
    /// Eqs. (7)–(8) on the running profile, per library class.
    pub posterior_profile: Vec<f64>,
    /// `centres`: the squared distance in feature space to each class's centre (`null` for
    /// a class of the other group, air or surface); absent otherwise.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub squared_distances: Vec<Option<f64>>,
}

/// Where a class came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ClassBy {
    /// The class library's posterior.
    Library,
    /// Online discovery.
    Discovery,
    /// The nearest class centre of a library that a batch discovery saved.
    Centres,
}

/// A class born or dead in discovery.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ClassChange {
    /// `d<ID>`.
    pub class: String,
    /// The discovery round.
    pub round: usize,
    /// Members after the round (0 for a death).
    pub members: usize,
}

/// Why a track ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EndReason {
    /// Silent for longer than the idle timeout.
    Idle,
    /// Evicted to keep the live tracks within the bound.
    Evicted,
    /// A gap longer than the cleaning's: the track goes on as a new piece.
    Gap,
    /// The input ended.
    EndOfInput,
}

/// A link between two live tracks (`a` before `b` by source, then id).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LinkEvent {
    /// One end.
    pub a: TrackName,
    /// The other end.
    pub b: TrackName,
    /// `P(link up)` at the event time (0 when a track ended).
    pub probability: f64,
    /// `link_break_predicted`: `P(link up)` at the horizon.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub probability_at_horizon: Option<f64>,
    /// `link_break_predicted`: seconds from the event time until `P(link up)` falls to ½.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub break_in_s: Option<f64>,
}

/// A track's end.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrackEnd {
    /// The track.
    #[serde(flatten)]
    pub name: TrackName,
    /// Why.
    pub reason: EndReason,
    /// Rows of this piece that reached the filter.
    pub rows: u64,
    /// States it gave.
    pub states: u64,
}

/// The engine's counters.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Stats {
    /// Observations pushed.
    pub observations: u64,
    /// Rows filtered (after the reorder window and the cleaning).
    pub rows_filtered: u64,
    /// States made.
    pub states: u64,
    /// Rows older than their track's last filtered row (beyond the reorder window).
    pub late: u64,
    /// Exact duplicates dropped.
    pub exact_duplicates: u64,
    /// Rows at a time equal to the previous row's, dropped.
    pub duplicate_times: u64,
    /// Rows repeating the previous fix's position.
    pub repeated_positions: u64,
    /// Splits at gaps.
    pub gap_splits: u64,
    /// Observations with a non-finite time or coordinate, not used.
    pub non_finite: u64,
    /// Tracks started.
    pub tracks_started: u64,
    /// Tracks ended for silence.
    pub tracks_idle: u64,
    /// Tracks evicted.
    pub tracks_evicted: u64,
    /// Rows that were waiting in the reorder window of an evicted track.
    pub rows_evicted: u64,
    /// Live tracks now.
    pub live_tracks: u64,
    /// Rows waiting in the reorder window now.
    pub pending_rows: u64,
    /// Segments closed.
    pub segments: u64,
    /// Input the sources skipped, by kind ([`crate::Engine::count_skipped`]): bad rows and
    /// frames, and (ADS-B, MAVLink) frames that carry no position.
    pub skipped_input: BTreeMap<String, u64>,
    /// What the feeds reported by kind (`connected`, `disconnected`), as the host counted it
    /// ([`crate::Engine::count_feed`]).
    pub feeds: BTreeMap<String, u64>,
}
