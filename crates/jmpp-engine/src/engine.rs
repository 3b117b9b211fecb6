//! The engine: observations pushed one at a time ([`Engine::push`]), events out.
//!
//! Per observation, in order: rows with a non-finite time or coordinate are counted and not
//! used; the track is found by (source, id), or started (evicting the track silent longest
//! when [`EngineSettings::max_tracks`] are live); a row older than the track's last filtered
//! row is late (counted); the row waits in the reorder window until the newest event time seen
//! is [`EngineSettings::max_delay`] later, and is then released in time order (ties in
//! arrival order); the track's [`RowCleaner`] drops duplicates, marks repeated positions
//! missing and splits at gaps, exactly as `jmpp track` cleans a file; the track's
//! [`TrackFilter`] (Step 1, the code `jmpp track` runs) gives the state; predictions, the
//! segment-wise profile (eq. 9) and the class posterior follow. As the watermark (newest event
//! time − window) passes, silent tracks end, discovery rounds run and stats are emitted, at
//! multiples of their intervals. Nothing here reads a clock: a replay gives the same events.
//!
//! **State, by track.** Everything but the class library and the discovery recognizer is a
//! track's own: a host that shards tracks by id over workers can run one engine per worker;
//! `docs/design.md` says how their class libraries would merge.

use crate::event::{
    ClassBy, ClassChange, ClassEvent, EndReason, Estimate, Event, EventBody, LinkEvent, Prediction,
    PredictionEvent, ProfileEvent, StateEvent, Stats, TrackEnd, TrackName, SCHEMA_VERSION,
};
use crate::settings::EngineSettings;
use jmpp_core::classify::online::LibraryPosterior;
use jmpp_core::classify::recorded::SamplingKey;
use jmpp_core::discover::batch::{rate_invariant_noise, CentreTrack};
use jmpp_core::discover::recognition::{ClassEvent as RecognizerEvent, Recognizer};
use jmpp_core::filter::kalman::{Filter, Gaussian};
use jmpp_core::filter::track_cleaning::{CleanedRow, CleaningReport, RowCleaner};
use jmpp_core::filter::tracking::{predict_ahead, TrackFilter};
use jmpp_core::model::geodesy::{EnuFrame, FrameChange, Geodetic};
use jmpp_core::model::observation::Observation;
use jmpp_core::profile::acceleration::EstimationNoise;
use jmpp_core::profile::online::TrackProfile;
use jmpp_core::topology::forecast::position_of;
use jmpp_core::topology::link_probability::LinkQuadrature;
use jmpp_core::topology::neighbour_graph::{predicted_graph, NodeForecast};
use serde::{Deserialize, Serialize};
use std::cmp::{Ordering, Reverse};
use std::collections::{BinaryHeap, HashMap};
use std::sync::Arc;

/// One live track.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
struct LiveTrack<S> {
    /// The id as the source gave it.
    id: Arc<str>,
    /// The current piece's name.
    name: TrackName,
    piece: usize,
    filter: TrackFilter<S>,
    cleaner: RowCleaner,
    /// Time of the last released row.
    released_t: Option<f64>,
    /// Newest time pushed.
    last_arrival: f64,
    /// Rows waiting in the reorder window.
    pending: u64,
    /// Rows filtered and states made in this piece.
    rows: u64,
    states: u64,
    profile: Option<TrackProfile>,
    /// The rate-invariant samples, with a discovered library's centres.
    centres: Option<CentreTrack>,
    /// Samples at the last `centres` class event.
    centre_reported: usize,
    /// The discovered class id.
    discovered: Option<usize>,
    /// Bumped when the slot is reused, so a released row of an evicted track is not applied
    /// to its successor.
    generation: u64,
    /// The ENU frame of its own the track is filtered in ([`Engine::push_in_frame`]); `None`:
    /// the output frame.
    /// Boxed: most tracks of a local-frame run have none, and a slot stays small.
    #[serde(default)]
    frame: Option<Box<TrackFrame>>,
    /// Its profiling settings: an index into [`EngineSettings::profiling_by_sampling`];
    /// `None`: [`EngineSettings::profiling`].
    #[serde(default)]
    profiling: Option<usize>,
}

/// A track's own ENU frame and the change from it to the output frame.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
struct TrackFrame {
    origin: Geodetic,
    to_output: FrameChange,
}

impl TrackFrame {
    fn new(origin: Geodetic, output: Geodetic) -> Self {
        TrackFrame {
            origin,
            to_output: EnuFrame::new(origin).change_to(&EnuFrame::new(output)),
        }
    }
}

/// A row in the reorder window.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
struct Pending {
    t: f64,
    arrival: u64,
    slot: usize,
    generation: u64,
    row: Observation,
}

impl Eq for Pending {}
impl PartialOrd for Pending {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Pending {
    fn cmp(&self, other: &Self) -> Ordering {
        self.t
            .total_cmp(&other.t)
            .then(self.arrival.cmp(&other.arrival))
    }
}

/// Everything the engine holds: what a checkpoint saves.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EngineState<S> {
    settings: EngineSettings,
    slots: Vec<Option<LiveTrack<S>>>,
    free: Vec<usize>,
    generations: Vec<u64>,
    pending: Vec<Pending>,
    newest: Option<f64>,
    arrivals: u64,
    next_seq: u64,
    next_sweep: Option<f64>,
    next_stats: Option<f64>,
    next_round: Option<f64>,
    rounds: usize,
    cleaning: CleaningReport,
    stats: Stats,
    recognizer: Option<Recognizer>,
    recognizer_events: usize,
    /// Noise calibrations of rate-invariant profiles by (interval key, no altitude).
    #[serde(default)]
    calibrations: Vec<((u64, bool), EstimationNoise)>,
    /// The next topology round.
    #[serde(default)]
    next_topology: Option<f64>,
    /// Links up at the last topology round, sorted, with whether their break was predicted.
    #[serde(default)]
    links: Vec<(TrackName, TrackName, bool)>,
    /// The origin of the output frame ([`Engine::set_output_origin`]).
    #[serde(default)]
    output_origin: Option<Geodetic>,
}

impl<S> EngineState<S> {
    /// The settings the state was made under.
    pub fn settings(&self) -> &EngineSettings {
        &self.settings
    }

    /// The sequence number the next event will get.
    pub fn next_seq(&self) -> u64 {
        self.next_seq
    }
}

/// The streaming engine over a Step 1 [`Filter`].
pub struct Engine<F: Filter> {
    filter: F,
    state: EngineState<F::State>,
    pending: BinaryHeap<Reverse<Pending>>,
    index: HashMap<Arc<str>, HashMap<Arc<str>, usize>>,
    library: Option<LibraryPosterior>,
    /// Scratch for predictions.
    predicted: Vec<Gaussian>,
    /// Quadrature rules of the topology rounds, made once (a 256-node Gauss–Legendre rule
    /// is an eigendecomposition).
    quadrature: Option<LinkQuadrature>,
    /// The sampling of tracks not yet started, by source and id
    /// ([`Engine::set_track_sampling`]).
    sampling: HashMap<String, HashMap<String, SamplingKey>>,
}

/// Tracks in name order: source, then id.
fn order(a: &TrackName, b: &TrackName) -> Ordering {
    a.source.cmp(&b.source).then_with(|| a.track.cmp(&b.track))
}

/// Whether a periodic task scheduled at `next` (first the multiple of `every` after the
/// first watermark) is due at `watermark`; when it is, `next` moves to the multiple after.
fn due(next: &mut Option<f64>, watermark: f64, every: f64) -> bool {
    let at = *next.get_or_insert_with(|| next_multiple(watermark, every));
    if watermark < at {
        return false;
    }
    *next = Some(next_multiple(watermark, every));
    true
}

/// The next multiple of `every` after `t`.
fn next_multiple(t: f64, every: f64) -> f64 {
    ((t / every).floor() + 1.0) * every
}

impl<F: Filter> Engine<F>
where
    F::State: Serialize + for<'de> Deserialize<'de>,
{
    /// An engine running `filter` (made from `settings.model`) under `settings`.
    pub fn new(filter: F, settings: EngineSettings) -> Result<Self, String> {
        settings.validate()?;
        let recognizer = settings.discovery.map(|d| Recognizer::new(d.recognition));
        let state = EngineState {
            settings,
            slots: Vec::new(),
            free: Vec::new(),
            generations: Vec::new(),
            pending: Vec::new(),
            newest: None,
            arrivals: 0,
            next_seq: 0,
            next_sweep: None,
            next_stats: None,
            next_round: None,
            rounds: 0,
            cleaning: CleaningReport::default(),
            stats: Stats::default(),
            recognizer,
            recognizer_events: 0,
            calibrations: Vec::new(),
            next_topology: None,
            links: Vec::new(),
            output_origin: None,
        };
        Ok(Self::from_state(filter, state))
    }

    /// An engine that continues from a saved state (a checkpoint).
    pub fn from_state(filter: F, mut state: EngineState<F::State>) -> Self {
        let pending = std::mem::take(&mut state.pending)
            .into_iter()
            .map(Reverse)
            .collect();
        let mut index: HashMap<Arc<str>, HashMap<Arc<str>, usize>> = HashMap::new();
        for (slot, t) in state.slots.iter().enumerate() {
            if let Some(t) = t {
                index
                    .entry(t.name.source.clone())
                    .or_default()
                    .insert(t.id.clone(), slot);
            }
        }
        let library = state.settings.library.clone().map(LibraryPosterior::new);
        Engine {
            filter,
            state,
            pending,
            index,
            library,
            predicted: Vec::new(),
            quadrature: None,
            sampling: HashMap::new(),
        }
    }

    /// The whole state, for a checkpoint.
    pub fn state(&self) -> EngineState<F::State> {
        let mut state = self.state.clone();
        let mut pending: Vec<Pending> = self.pending.iter().map(|r| r.0).collect();
        pending.sort();
        state.pending = pending;
        state
    }

    /// The settings.
    pub fn settings(&self) -> &EngineSettings {
        &self.state.settings
    }

    /// The counters now.
    pub fn stats(&self) -> Stats {
        let mut s = self.state.stats.clone();
        let c = &self.state.cleaning;
        s.exact_duplicates = c.exact_duplicates as u64;
        s.duplicate_times = c.duplicate_times as u64;
        s.repeated_positions = c.repeated_positions as u64;
        s.gap_splits = c.gap_splits as u64;
        s.live_tracks = (self.state.slots.len() - self.state.free.len()) as u64;
        s.pending_rows = self.pending.len() as u64;
        s
    }

    /// Count `n` inputs of `kind` that a source skipped (reported in `stats` events).
    pub fn count_skipped(&mut self, kind: &str, n: u64) {
        if n > 0 {
            *self
                .state
                .stats
                .skipped_input
                .entry(kind.to_string())
                .or_default() += n;
        }
    }

    /// Count a feed's `kind` of event (e.g. `disconnected`), reported in `stats` events.
    pub fn count_feed(&mut self, kind: &str) {
        *self.state.stats.feeds.entry(kind.to_string()).or_default() += 1;
    }

    /// The newest event time pushed (`None` before the first observation).
    pub fn newest(&self) -> Option<f64> {
        self.state.newest
    }

    /// The classes discovered so far as a class library (named `d<ID>`, each class's Ψ_c
    /// refitted on its members), with discovery on.
    pub fn discovered_library(&self) -> Option<jmpp_core::classify::scorer::ClassLibrary> {
        let r = self.state.recognizer.as_ref()?;
        let gamma = self.state.settings.discovery?.recognition.gamma;
        Some(jmpp_core::classify::scorer::ClassLibrary {
            names: r.classes.iter().map(|c| format!("d{}", c.id)).collect(),
            priors: r.classes.iter().map(|c| c.prior).collect(),
            gamma,
        })
    }

    /// The discovery recognizer, with discovery on.
    pub fn recognizer(&self) -> Option<&Recognizer> {
        self.state.recognizer.as_ref()
    }

    fn emit(&mut self, t: f64, body: EventBody, out: &mut Vec<Event>) {
        out.push(Event {
            v: SCHEMA_VERSION,
            seq: self.state.next_seq,
            t,
            body,
        });
        self.state.next_seq += 1;
    }

    /// Push one observation of track `track` from `source`, its position in the output frame;
    /// the events it caused are appended to `out`.
    pub fn push(&mut self, source: &str, track: &str, row: &Observation, out: &mut Vec<Event>) {
        self.push_row(source, track, row, None, out);
    }

    /// Push one observation whose position is in the ENU frame about `frame`. A track is
    /// filtered in the frame of its first such row, so that its states, profile and class
    /// depend on its own data alone, not on which other tracks share the run (a common frame
    /// far from a track tilts its horizontal: 27° at 3,000 km). Its state and prediction
    /// events, and the topology rounds, are in the output frame
    /// ([`Engine::set_output_origin`]; by default the frame of the first such row). A later
    /// row in another frame is moved into the track's ([`Measurement::in_frame`]).
    ///
    /// [`Measurement::in_frame`]: jmpp_core::model::observation::Measurement::in_frame
    pub fn push_in_frame(
        &mut self,
        source: &str,
        track: &str,
        row: &Observation,
        frame: Geodetic,
        out: &mut Vec<Event>,
    ) {
        self.push_row(source, track, row, Some(frame), out);
    }

    /// Give the sampling of track `track` of `source` (a replayed file's track, whose rows are
    /// all known): when it starts, it is profiled under
    /// [`EngineSettings::profiling_by_sampling`]'s settings for `key`, where there are any.
    pub fn set_track_sampling(&mut self, source: &str, track: &str, key: SamplingKey) {
        self.sampling
            .entry(source.to_string())
            .or_default()
            .insert(track.to_string(), key);
    }

    /// The origin of the frame of its own that track `track` of `source` is filtered in, when
    /// it is live and has one: a feed converts the track's next fix into it.
    pub fn track_frame(&self, source: &str, track: &str) -> Option<Geodetic> {
        let slot = *self.index.get(source)?.get(track)?;
        self.state.slots[slot]
            .as_ref()?
            .frame
            .as_ref()
            .map(|f| f.origin)
    }

    /// Set the origin of the output frame: the frame of state and prediction events and of
    /// topology rounds for tracks pushed with [`Engine::push_in_frame`]. An error once a
    /// track has been filtered in a frame of its own (its change to the output is fixed) or
    /// when another origin is set.
    pub fn set_output_origin(&mut self, origin: Geodetic) -> Result<(), String> {
        match self.state.output_origin {
            Some(o) if o == origin => Ok(()),
            Some(o) => Err(format!(
                "the output frame's origin is already {:.6}, {:.6}",
                o.lat, o.lon
            )),
            None => {
                self.state.output_origin = Some(origin);
                Ok(())
            }
        }
    }

    /// The origin of the output frame, once set or taken from the first row pushed in a
    /// frame.
    pub fn output_origin(&self) -> Option<Geodetic> {
        self.state.output_origin
    }

    fn push_row(
        &mut self,
        source: &str,
        track: &str,
        row: &Observation,
        frame: Option<Geodetic>,
        out: &mut Vec<Event>,
    ) {
        self.state.stats.observations += 1;
        let finite = row.t.is_finite()
            && row
                .measurement
                .as_ref()
                .is_none_or(|m| m.position.iter().all(|v| v.is_finite()));
        if !finite {
            self.state.stats.non_finite += 1;
            return;
        }
        if let Some(f) = frame {
            self.state.output_origin.get_or_insert(f);
        }
        let slot = self.slot_of(source, track, row.t, out);
        let output = self.state.output_origin;
        let t = self.state.slots[slot].as_mut().expect("a live slot");
        // A track takes the frame of its first row with a position (rows without one come
        // first in ADS-B).
        if let (None, Some(f), Some(o)) = (&t.frame, frame, output) {
            if t.pending == 0 && t.filter.estimate().is_none() && row.measurement.is_some() {
                t.frame = Some(Box::new(TrackFrame::new(f, o)));
            }
        }
        // The row in the track's frame: moved when it comes in another.
        let own = t.frame.as_ref().map(|f| f.origin);
        let mut row = *row;
        if own != frame {
            let from = frame.or(output);
            let to = own.or(output);
            if let (Some(from), Some(to), Some(m)) = (from, to, row.measurement.as_mut()) {
                *m = m.in_frame(&EnuFrame::new(from).change_to(&EnuFrame::new(to)));
            }
        }
        let row = &row;
        t.last_arrival = t.last_arrival.max(row.t);
        if t.released_t.is_some_and(|r| row.t < r) {
            self.state.stats.late += 1;
            return;
        }
        let newest = self.state.newest.map_or(row.t, |n| n.max(row.t));
        self.state.newest = Some(newest);
        if self.state.settings.max_delay == 0.0 {
            self.release(slot, row, out);
        } else {
            t.pending += 1;
            let generation = t.generation;
            self.pending.push(Reverse(Pending {
                t: row.t,
                arrival: self.state.arrivals,
                slot,
                generation,
                row: *row,
            }));
            self.state.arrivals += 1;
            self.release_until(newest - self.state.settings.max_delay, out);
        }
        self.advance(newest - self.state.settings.max_delay, out);
    }

    /// The input has ended: release every waiting row, run a last discovery round, end every
    /// track and emit the final stats.
    pub fn finish(&mut self, out: &mut Vec<Event>) {
        self.release_until(f64::INFINITY, out);
        let t = self.state.newest.unwrap_or(0.0);
        if self.state.recognizer.is_some() {
            self.discovery_round(t, out);
        }
        for slot in 0..self.state.slots.len() {
            if self.state.slots[slot].is_some() {
                self.end(slot, t, EndReason::EndOfInput, out);
            }
        }
        let stats = self.stats();
        self.emit(t, EventBody::Stats(stats), out);
    }

    /// The slot of (source, track), started when new.
    fn slot_of(&mut self, source: &str, track: &str, t: f64, out: &mut Vec<Event>) -> usize {
        if let Some(&slot) = self.index.get(source).and_then(|m| m.get(track)) {
            return slot;
        }
        let live = self.state.slots.len() - self.state.free.len();
        if live >= self.state.settings.max_tracks {
            // Evict the track silent longest (ties: the lowest slot).
            let oldest = self
                .state
                .slots
                .iter()
                .enumerate()
                .filter_map(|(i, s)| s.as_ref().map(|s| (s.last_arrival, i)))
                .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)))
                .map(|(_, i)| i)
                .expect("a live track");
            let at = self.state.newest.unwrap_or(t);
            self.state.stats.tracks_evicted += 1;
            self.end(oldest, at, EndReason::Evicted, out);
        }
        let source: Arc<str> = match self.index.get_key_value(source) {
            Some((k, _)) => k.clone(),
            None => Arc::from(source),
        };
        let id: Arc<str> = Arc::from(track);
        let slot = match self.state.free.pop() {
            Some(s) => s,
            None => {
                self.state.slots.push(None);
                self.state.generations.push(0);
                self.state.slots.len() - 1
            }
        };
        self.state.generations[slot] += 1;
        let profiling_index = self
            .sampling
            .get(&*source)
            .and_then(|m| m.get(track))
            .and_then(|k| {
                let by = &self.state.settings.profiling_by_sampling;
                by.iter().position(|(key, _)| key == k)
            });
        self.state.slots[slot] = Some(LiveTrack {
            id: id.clone(),
            name: TrackName {
                source: source.clone(),
                track: id.clone(),
            },
            piece: 0,
            filter: TrackFilter::new(),
            cleaner: RowCleaner::default(),
            released_t: None,
            last_arrival: t,
            pending: 0,
            rows: 0,
            states: 0,
            profile: (profiling_index.is_some() || self.state.settings.profiling.is_some())
                .then(TrackProfile::new),
            centres: self.state.settings.centres.is_some().then(CentreTrack::new),
            centre_reported: 0,
            discovered: None,
            generation: self.state.generations[slot],
            profiling: profiling_index,
            frame: None,
        });
        self.index.entry(source).or_default().insert(id, slot);
        self.state.stats.tracks_started += 1;
        slot
    }

    /// Release every waiting row at or before `watermark`, in time order.
    fn release_until(&mut self, watermark: f64, out: &mut Vec<Event>) {
        while self.pending.peek().is_some_and(|p| p.0.t <= watermark) {
            let Reverse(p) = self.pending.pop().expect("peeked");
            let live = self.state.slots[p.slot]
                .as_mut()
                .filter(|t| t.generation == p.generation);
            // No live track of its generation: the row was its evicted track's, counted by `end`.
            if let Some(t) = live {
                t.pending -= 1;
                self.release(p.slot, &p.row, out);
            }
        }
    }

    /// One row of a track through cleaning, Step 1, predictions, profile and class.
    fn release(&mut self, slot: usize, row: &Observation, out: &mut Vec<Event>) {
        let settings = &self.state.settings;
        let t = self.state.slots[slot].as_mut().expect("a live slot");
        if t.released_t.is_some_and(|r| row.t < r) {
            // Released after a later row of its track (only when it arrived in the window
            // after that row was released): late.
            self.state.stats.late += 1;
            return;
        }
        t.released_t = Some(row.t);
        let (row, new_piece) =
            match t
                .cleaner
                .push(row, &settings.cleaning, &mut self.state.cleaning)
            {
                CleanedRow::Row { row, new_piece } => (row, new_piece),
                CleanedRow::ExactDuplicate | CleanedRow::DuplicateTime => return,
            };
        if new_piece {
            if let Some(e) = self.centre_class(slot) {
                self.emit(row.t, e, out);
            }
            let t = self.state.slots[slot].as_mut().expect("a live slot");
            let end = TrackEnd {
                name: t.name.clone(),
                reason: EndReason::Gap,
                rows: t.rows,
                states: t.states,
            };
            t.piece += 1;
            t.name.track = Arc::from(format!("{}#{}", t.id, t.piece));
            t.filter = TrackFilter::new();
            t.rows = 0;
            t.states = 0;
            if t.profile.is_some() {
                t.profile = Some(TrackProfile::new());
            }
            if t.centres.is_some() {
                t.centres = Some(CentreTrack::new());
                t.centre_reported = 0;
            }
            self.emit(row.t, EventBody::TrackEnd(end), out);
        }
        let settings = &self.state.settings;
        let t = self.state.slots[slot].as_mut().expect("a live slot");
        t.rows += 1;
        self.state.stats.rows_filtered += 1;
        if let Some(c) = &mut t.centres {
            c.push_row(&row);
        }
        let Some(state) = t.filter.push(&self.filter, &row) else {
            return;
        };
        t.states += 1;
        self.state.stats.states += 1;
        let g = self.filter.gaussian(state);
        let centre_due = match (&mut t.centres, &settings.centres) {
            (Some(c), Some(how)) => {
                c.push_state(row.t, &g)
                    && c.samples() >= how.min_samples
                    && (c.samples() - how.min_samples) % how.every == 0
            }
            _ => false,
        };
        let name = t.name.clone();
        let to_output = t.frame.as_ref().map(|f| f.to_output);
        let output = |g: &Gaussian| match &to_output {
            Some(change) => Estimate::from(&g.in_frame(change)),
            None => Estimate::from(g),
        };
        let prediction = settings.prediction.map(|p| {
            predict_ahead(&self.filter, state, p.step, p.steps, &mut self.predicted);
            self.predicted
                .iter()
                .enumerate()
                .map(|(k, g)| Prediction {
                    horizon: k + 1,
                    t: row.t + (k + 1) as f64 * p.step,
                    estimate: output(g),
                })
                .collect::<Vec<_>>()
        });
        let how = match t.profiling {
            Some(i) => Some(&settings.profiling_by_sampling[i].1),
            None => settings.profiling.as_ref(),
        };
        let closed = match (&mut t.profile, how) {
            (Some(profile), Some(how)) => profile.push(how, row.t, g).map(|u| (u, profile)),
            _ => None,
        };
        let classified = closed.as_ref().map(|(u, profile)| {
            let class = self.library.as_ref().map(|l| {
                let c = l.classify(profile);
                let name = c.class.map(|k| l.library().names[k].clone());
                (c, name)
            });
            (u.segment, u.profile, class)
        });
        self.emit(
            row.t,
            EventBody::State(StateEvent {
                name: name.clone(),
                observed: row.measurement.is_some(),
                estimate: output(&g),
            }),
            out,
        );
        if let Some(predictions) = prediction {
            self.emit(
                row.t,
                EventBody::Prediction(PredictionEvent {
                    name: name.clone(),
                    predictions,
                }),
                out,
            );
        }
        if let Some((segment, profile, class)) = classified {
            self.state.stats.segments += 1;
            self.emit(
                row.t,
                EventBody::Profile(ProfileEvent {
                    name: name.clone(),
                    segment,
                    profile,
                }),
                out,
            );
            if let Some((c, class)) = class {
                let body = EventBody::Class(ClassEvent {
                    name,
                    by: ClassBy::Library,
                    segment,
                    class,
                    posterior: c.posterior,
                    posterior_profile: c.posterior_profile,
                    squared_distances: Vec::new(),
                });
                self.emit(row.t, body, out);
            }
        }
        if centre_due {
            if let Some(e) = self.centre_class(slot) {
                self.emit(row.t, e, out);
            }
        }
    }

    /// The class event of the track in `slot` by the discovered library's centres, once it
    /// has enough samples and more than at its last such event.
    fn centre_class(&mut self, slot: usize) -> Option<EventBody> {
        let how = self.state.settings.centres.as_ref()?;
        let track = self.state.slots[slot].as_mut()?;
        let centres = track.centres.as_ref()?;
        if centres.samples() < how.min_samples.max(1) || centres.samples() == track.centre_reported
        {
            return None;
        }
        track.centre_reported = centres.samples();
        let key = centres.noise_key();
        let noise = match self.state.calibrations.iter().find(|(k, _)| *k == key) {
            Some((_, n)) => *n,
            None => {
                let n = rate_invariant_noise(
                    &how.base,
                    &self.state.settings.model,
                    key.0,
                    key.1,
                    how.seed,
                );
                self.state.calibrations.push((key, n));
                n
            }
        };
        let c = centres.classify(&how.saved, &noise, how.min_samples)?;
        Some(EventBody::Class(ClassEvent {
            name: track.name.clone(),
            by: ClassBy::Centres,
            segment: c.samples,
            class: c.class.map(|k| how.names[k].clone()),
            posterior: Vec::new(),
            posterior_profile: Vec::new(),
            squared_distances: c.squared_distances,
        }))
    }

    /// The watermark moved to `watermark`: sweep silent tracks, run discovery and topology
    /// rounds, emit stats.
    fn advance(&mut self, watermark: f64, out: &mut Vec<Event>) {
        let timeout = self.state.settings.idle_timeout;
        let sweep_every = timeout / 4.0;
        if due(&mut self.state.next_sweep, watermark, sweep_every) {
            for slot in 0..self.state.slots.len() {
                let idle = self.state.slots[slot]
                    .as_ref()
                    .is_some_and(|t| t.pending == 0 && watermark - t.last_arrival > timeout);
                if idle {
                    self.state.stats.tracks_idle += 1;
                    self.end(slot, watermark, EndReason::Idle, out);
                }
            }
        }
        if let Some(every) = self.state.settings.discovery.map(|d| d.every) {
            if due(&mut self.state.next_round, watermark, every) {
                self.discovery_round(watermark, out);
            }
        }
        if let Some(every) = self.state.settings.topology.map(|t| t.every) {
            if due(&mut self.state.next_topology, watermark, every) {
                self.topology_round(watermark, out);
            }
        }
        if let Some(every) = self.state.settings.stats_every {
            if due(&mut self.state.next_stats, watermark, every) {
                let stats = self.stats();
                self.emit(watermark, EventBody::Stats(stats), out);
            }
        }
    }

    /// One topology round at the watermark `t` (see [`crate::TopologySettings`]).
    fn topology_round(&mut self, t: f64, out: &mut Vec<Event>) {
        let Some(settings) = self.state.settings.topology else {
            return;
        };
        // Live tracks with an estimate, by name, each predicted to `t` and `t + horizon`.
        // Each in the output frame.
        type Node<S> = (TrackName, (S, Option<FrameChange>));
        let mut nodes: Vec<Node<F::State>> = self
            .state
            .slots
            .iter()
            .flatten()
            .filter_map(|track| {
                let (at, s) = track.filter.estimate()?;
                let mut s = *s;
                if t > at {
                    self.filter.predict(&mut s, t - at);
                }
                let change = track.frame.as_ref().map(|f| f.to_output);
                Some((track.name.clone(), (s, change)))
            })
            .collect();
        nodes.sort_by(|a, b| order(&a.0, &b.0));
        let in_output = |(s, change): &(F::State, Option<FrameChange>)| {
            let g = self.filter.gaussian(s);
            position_of(&change.map_or(g, |c| g.in_frame(&c)))
        };
        let ahead = |(s, change): &(F::State, Option<FrameChange>), dt: f64| {
            let mut s = *s;
            self.filter.predict(&mut s, dt);
            in_output(&(s, *change))
        };
        let now: Vec<NodeForecast> = nodes.iter().map(|(_, s)| in_output(s)).collect();
        let later: Vec<NodeForecast> = nodes
            .iter()
            .map(|(_, s)| ahead(s, settings.horizon))
            .collect();
        let quadrature = &*self.quadrature.get_or_insert_with(LinkQuadrature::new);
        let mut no_draws = rand::rngs::mock::StepRng::new(0, 0);
        let graph = predicted_graph(&now, &settings.link, quadrature, 0, &mut no_draws);
        let up: Vec<(usize, usize, f64)> = graph
            .links
            .iter()
            .filter(|l| l.probability >= 0.5)
            .map(|l| (l.a, l.b, l.probability))
            .collect();
        let was: HashMap<(&TrackName, &TrackName), bool> = self
            .state
            .links
            .iter()
            .map(|(a, b, broken)| ((a, b), *broken))
            .collect();
        let mut events = Vec::new();
        let mut links = Vec::with_capacity(up.len());
        let mut still = std::collections::HashSet::new();
        for &(a, b, p) in &up {
            let (na, nb) = (&nodes[a].0, &nodes[b].0);
            let event = |probability_at_horizon, break_in_s| LinkEvent {
                a: na.clone(),
                b: nb.clone(),
                probability: p,
                probability_at_horizon,
                break_in_s,
            };
            let predicted = was.get(&(na, nb)).copied();
            if predicted.is_none() {
                events.push(EventBody::LinkUp(event(None, None)));
            } else {
                still.insert((na.clone(), nb.clone()));
            }
            let probability_at = |dt: f64| {
                let (fa, fb) = (ahead(&nodes[a].1, dt), ahead(&nodes[b].1, dt));
                quadrature.link_probability(
                    &settings.link,
                    &(fa.mean - fb.mean),
                    &(fa.cov + fb.cov),
                )
            };
            let (fa, fb) = (&later[a], &later[b]);
            let p_h = quadrature.link_probability(
                &settings.link,
                &(fa.mean - fb.mean),
                &(fa.cov + fb.cov),
            );
            let mut broken = predicted.unwrap_or(false);
            if p_h < 0.5 && !broken {
                // P(up) is ≥ ½ now and < ½ at the horizon: bisect for where it falls to ½.
                let (mut lo, mut hi) = (0.0, settings.horizon);
                for _ in 0..12 {
                    let mid = 0.5 * (lo + hi);
                    if probability_at(mid) >= 0.5 {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                events.push(EventBody::LinkBreakPredicted(event(
                    Some(p_h),
                    Some(0.5 * (lo + hi)),
                )));
                broken = true;
            } else if p_h >= 0.5 {
                broken = false;
            }
            links.push((na.clone(), nb.clone(), broken));
        }
        for (a, b, _) in &self.state.links {
            if !still.contains(&(a.clone(), b.clone())) {
                let p = nodes
                    .binary_search_by(|n| order(&n.0, a))
                    .ok()
                    .zip(nodes.binary_search_by(|n| order(&n.0, b)).ok())
                    .and_then(|(i, j)| graph.links.iter().find(|l| (l.a, l.b) == (i, j)))
                    .map_or(0.0, |l| l.probability);
                events.push(EventBody::LinkDown(LinkEvent {
                    a: a.clone(),
                    b: b.clone(),
                    probability: p,
                    probability_at_horizon: None,
                    break_in_s: None,
                }));
            }
        }
        self.state.links = links;
        for e in events {
            self.emit(t, e, out);
        }
    }

    /// One round of the recognizer over every live track with a running profile.
    fn discovery_round(&mut self, t: f64, out: &mut Vec<Event>) {
        let Some(recognizer) = self.state.recognizer.as_mut() else {
            return;
        };
        let members: Vec<(usize, jmpp_core::model::mobility::MotionProfile)> = self
            .state
            .slots
            .iter()
            .enumerate()
            .filter_map(|(i, s)| {
                s.as_ref()
                    .and_then(|s| s.profile.as_ref())
                    .and_then(TrackProfile::profile)
                    .map(|p| (i, p))
            })
            .collect();
        if members.is_empty() {
            return;
        }
        let profiles: Vec<_> = members.iter().map(|(_, p)| *p).collect();
        let ids = recognizer.recluster(&profiles);
        self.state.rounds += 1;
        let round = self.state.rounds;
        let changes: Vec<EventBody> = recognizer.events[self.state.recognizer_events..]
            .iter()
            .map(|e| match *e {
                RecognizerEvent::Born { id, .. } => EventBody::ClassBirth(ClassChange {
                    class: format!("d{id}"),
                    round,
                    members: recognizer
                        .classes
                        .iter()
                        .find(|c| c.id == id)
                        .map_or(0, |c| c.members),
                }),
                RecognizerEvent::Died { id, .. } => EventBody::ClassDeath(ClassChange {
                    class: format!("d{id}"),
                    round,
                    members: 0,
                }),
            })
            .collect();
        self.state.recognizer_events = recognizer.events.len();
        for body in changes {
            self.emit(t, body, out);
        }
        for ((slot, _), id) in members.into_iter().zip(ids) {
            let track = self.state.slots[slot].as_mut().expect("a live slot");
            if track.discovered == Some(id) {
                continue;
            }
            track.discovered = Some(id);
            let body = EventBody::Class(ClassEvent {
                name: track.name.clone(),
                by: ClassBy::Discovery,
                segment: round,
                class: Some(format!("d{id}")),
                posterior: Vec::new(),
                posterior_profile: Vec::new(),
                squared_distances: Vec::new(),
            });
            self.emit(t, body, out);
        }
    }

    /// End the track in `slot` and free it.
    fn end(&mut self, slot: usize, t: f64, reason: EndReason, out: &mut Vec<Event>) {
        if let Some(e) = self.centre_class(slot) {
            self.emit(t, e, out);
        }
        let track = self.state.slots[slot].take().expect("a live slot");
        self.state.stats.rows_evicted += track.pending;
        if let Some(m) = self.index.get_mut(&track.name.source) {
            m.remove(&track.id);
            if m.is_empty() {
                self.index.remove(&track.name.source);
            }
        }
        self.state.free.push(slot);
        self.emit(
            t,
            EventBody::TrackEnd(TrackEnd {
                name: track.name,
                reason,
                rows: track.rows,
                states: track.states,
            }),
            out,
        );
    }
}

/// The memory a live track takes in the engine beyond its heap allocations (the id, the
/// profile's segment buffer and grid): the figure `docs/design.md` states.
pub fn live_track_bytes<S>() -> usize {
    std::mem::size_of::<Option<LiveTrack<S>>>()
}
