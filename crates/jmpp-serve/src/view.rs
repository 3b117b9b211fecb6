//! The live view: what the map and the API show, kept up to date from the engine's events.
//!
//! Pure computation (no I/O, no clock): [`LiveView::apply`] takes each event in order, and
//! the documents ([`LiveView::aircraft_json`], [`LiveView::tracks_json`], …) are rendered
//! from the view on request. Time is event time: `now` is the newest event's `t`, so a replay
//! gives the same documents whatever the wall clock says.
//!
//! Positions are the filter's means (local ENU frame of the run, m), converted to WGS-84
//! latitude and longitude when the run has a geodetic origin. The readsb fields are in the
//! units readsb writes (feet, knots, degrees, ft/min); jmpp's own fields, under `jmpp`, are
//! SI.

use crate::json_text::JsonText;
use jmpp_core::model::geodesy::{EnuFrame, Geodetic};
use jmpp_core::model::mobility::MotionProfile;
use jmpp_engine::event::{ClassBy, Estimate, EventBody, Prediction, Stats, TrackName};
use jmpp_engine::Event;
use rayon::prelude::*;
use serde::Serialize;
use std::collections::{BTreeMap, VecDeque};

/// Feet per metre.
const FEET_PER_METRE: f64 = 1.0 / 0.3048;
/// Knots per metre per second.
const KNOTS_PER_MPS: f64 = 3600.0 / 1852.0;
/// Class births and deaths kept for the log.
const CLASS_LOG_LEN: usize = 200;

/// How the view is kept.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ViewSettings {
    /// Filtered positions kept per track for its recent path and its history.
    pub history: usize,
}

impl Default for ViewSettings {
    fn default() -> Self {
        ViewSettings { history: 120 }
    }
}

/// One live track.
#[derive(Clone, Debug)]
struct TrackView {
    name: TrackName,
    first_t: f64,
    last_t: f64,
    last_fix_t: Option<f64>,
    states: u64,
    fixes: u64,
    estimate: Estimate,
    /// The mean's WGS-84 position (when the run has a geodetic origin).
    position: Option<Geodetic>,
    /// The predicted means' WGS-84 positions, one per prediction.
    predicted: Vec<Option<Geodetic>>,
    /// `(t, east, north, up)` of the recent filtered means, oldest first.
    history: VecDeque<[f64; 4]>,
    predictions: Vec<Prediction>,
    segments: usize,
    profile: Option<MotionProfile>,
    class: Option<String>,
    class_by: Option<ClassBy>,
    posterior: Vec<f64>,
}

/// A class birth or death, as the log shows it.
#[derive(Clone, Debug, Serialize)]
pub struct ClassLogEntry {
    /// Event time.
    pub t: f64,
    /// `class_birth` or `class_death`.
    pub kind: &'static str,
    /// The class.
    pub class: String,
    /// The discovery round.
    pub round: usize,
    /// Members after the round.
    pub members: usize,
}

/// The view of the engine's events.
#[derive(Clone, Debug)]
pub struct LiveView {
    settings: ViewSettings,
    frame: Option<EnuFrame>,
    /// Live tracks, by key (see [`track_key`]).
    tracks: BTreeMap<String, TrackView>,
    /// Names of the sources, in the run's order, for the keys.
    sources: Vec<String>,
    /// Callsigns by source and track id (the id before any `#k` piece suffix), where the
    /// source gave them.
    callsigns: std::collections::HashMap<(String, String), String>,
    /// The classes of the library in use, in its order.
    library: Vec<String>,
    /// Discovered classes alive now, with their members at the last round.
    discovered: BTreeMap<String, usize>,
    class_log: VecDeque<ClassLogEntry>,
    stats: Stats,
    now: Option<f64>,
    events: u64,
    last_seq: Option<u64>,
    /// Changes so far (events, counters, origin): a document rendered at one revision is
    /// valid until the next.
    revision: u64,
}

/// The key of a track in the API: its id, prefixed `N:` by its source's index when the run
/// has more than one source (`0:4ca2d6`), so that keys are unique.
pub fn track_key(sources: &[String], name: &TrackName) -> String {
    if sources.len() <= 1 {
        return name.track.to_string();
    }
    match sources.iter().position(|s| **s == *name.source) {
        Some(i) => format!("{i}:{}", name.track),
        None => format!("{}:{}", name.source, name.track),
    }
}

impl LiveView {
    /// An empty view of a run over `sources`, in the ENU frame about `origin` (`None`: a
    /// local-frame run, or a feed whose first position has not arrived), whose class library
    /// names `library` (empty without one).
    pub fn new(
        settings: ViewSettings,
        sources: Vec<String>,
        origin: Option<Geodetic>,
        library: Vec<String>,
    ) -> Self {
        LiveView {
            settings,
            frame: origin.map(EnuFrame::new),
            tracks: BTreeMap::new(),
            sources,
            callsigns: std::collections::HashMap::new(),
            library,
            discovered: BTreeMap::new(),
            class_log: VecDeque::new(),
            stats: Stats::default(),
            now: None,
            events: 0,
            last_seq: None,
            revision: 0,
        }
    }

    /// Set the ENU origin (a feed's first position fixes it).
    pub fn set_origin(&mut self, origin: Geodetic) {
        let frame = EnuFrame::new(origin);
        for t in self.tracks.values_mut() {
            let m = &t.estimate.mean;
            t.position = Some(frame.to_geodetic(&[m[0], m[1], m[2]]));
            t.predicted = t
                .predictions
                .iter()
                .map(|p| {
                    let m = &p.estimate.mean;
                    Some(frame.to_geodetic(&[m[0], m[1], m[2]]))
                })
                .collect();
        }
        self.frame = Some(frame);
        self.revision += 1;
    }

    /// A track's callsign, as its source gave it (ADS-B identification); `aircraft.json`
    /// shows it as readsb does, in `flight`.
    pub fn set_callsign(&mut self, source: &str, track: &str, callsign: &str) {
        let base = track.split('#').next().unwrap_or(track);
        self.callsigns
            .insert((source.to_string(), base.to_string()), callsign.to_string());
        self.revision += 1;
    }

    fn callsign(&self, name: &TrackName) -> Option<&str> {
        if self.callsigns.is_empty() {
            return None;
        }
        let base = name.track.split('#').next().unwrap_or(&name.track);
        self.callsigns
            .get(&(name.source.to_string(), base.to_string()))
            .map(String::as_str)
    }

    /// The engine's counters now.
    pub fn set_stats(&mut self, stats: Stats) {
        self.stats = stats;
        self.revision += 1;
    }

    /// Changes so far: documents rendered at the same revision are the same.
    pub fn revision(&self) -> u64 {
        self.revision
    }

    /// Live tracks now.
    pub fn live_tracks(&self) -> usize {
        self.tracks.len()
    }

    /// Events applied.
    pub fn events(&self) -> u64 {
        self.events
    }

    /// The newest event time.
    pub fn now(&self) -> Option<f64> {
        self.now
    }

    /// Take one event.
    pub fn apply(&mut self, e: &Event) {
        self.events += 1;
        self.revision += 1;
        self.last_seq = Some(e.seq);
        self.now = Some(self.now.map_or(e.t, |n| n.max(e.t)));
        match &e.body {
            EventBody::State(s) => {
                let key = track_key(&self.sources, &s.name);
                let history = self.settings.history;
                let track = self.tracks.entry(key).or_insert_with(|| TrackView {
                    name: s.name.clone(),
                    first_t: e.t,
                    last_t: e.t,
                    last_fix_t: None,
                    states: 0,
                    fixes: 0,
                    estimate: s.estimate,
                    position: None,
                    predicted: Vec::new(),
                    history: VecDeque::with_capacity(history.min(1024)),
                    predictions: Vec::new(),
                    segments: 0,
                    profile: None,
                    class: None,
                    class_by: None,
                    posterior: Vec::new(),
                });
                track.last_t = e.t;
                track.states += 1;
                if s.observed {
                    track.fixes += 1;
                    track.last_fix_t = Some(e.t);
                }
                track.estimate = s.estimate;
                let m = &s.estimate.mean;
                track.position = self
                    .frame
                    .as_ref()
                    .map(|f| f.to_geodetic(&[m[0], m[1], m[2]]));
                // Predictions belong to the state they came from.
                track.predictions.clear();
                track.predicted.clear();
                if history > 0 {
                    if track.history.len() == history {
                        track.history.pop_front();
                    }
                    let m = &s.estimate.mean;
                    track.history.push_back([e.t, m[0], m[1], m[2]]);
                }
            }
            EventBody::Prediction(p) => {
                if let Some(track) = self.tracks.get_mut(&track_key(&self.sources, &p.name)) {
                    track.predictions.clone_from(&p.predictions);
                    let frame = self.frame.as_ref();
                    track.predicted.clear();
                    track.predicted.extend(p.predictions.iter().map(|p| {
                        let m = &p.estimate.mean;
                        frame.map(|f| f.to_geodetic(&[m[0], m[1], m[2]]))
                    }));
                }
            }
            EventBody::Profile(p) => {
                if let Some(track) = self.tracks.get_mut(&track_key(&self.sources, &p.name)) {
                    track.segments = p.segment;
                    track.profile = p.profile;
                }
            }
            EventBody::Class(c) => {
                if let Some(track) = self.tracks.get_mut(&track_key(&self.sources, &c.name)) {
                    track.class.clone_from(&c.class);
                    track.class_by = Some(c.by);
                    track.posterior.clone_from(&c.posterior);
                }
            }
            EventBody::ClassBirth(c) | EventBody::ClassDeath(c) => {
                let birth = matches!(e.body, EventBody::ClassBirth(_));
                if birth {
                    self.discovered.insert(c.class.clone(), c.members);
                } else {
                    self.discovered.remove(&c.class);
                }
                if self.class_log.len() == CLASS_LOG_LEN {
                    self.class_log.pop_front();
                }
                self.class_log.push_back(ClassLogEntry {
                    t: e.t,
                    kind: if birth { "class_birth" } else { "class_death" },
                    class: c.class.clone(),
                    round: c.round,
                    members: c.members,
                });
            }
            EventBody::TrackEnd(end) => {
                self.tracks.remove(&track_key(&self.sources, &end.name));
            }
            EventBody::Stats(s) => self.stats = s.clone(),
            EventBody::LinkUp(_) | EventBody::LinkBreakPredicted(_) | EventBody::LinkDown(_) => {}
        }
    }

    /// `/data/aircraft.json`: the readsb/dump1090 layout, one entry per live track with a
    /// geodetic position, jmpp's fields under `jmpp`.
    pub fn aircraft_json(&self) -> String {
        let now = self.now.unwrap_or(0.0);
        let blocks = self.aircraft_blocks(now);
        let mut j = JsonText::with_capacity(256 + blocks.iter().map(JsonText::len).sum::<usize>());
        j.raw("{\"now\":");
        j.fixed(now, 3);
        j.raw(",\"messages\":");
        j.unsigned(self.stats.observations);
        j.raw(",\"jmpp_prediction_fields\":");
        j.raw(PREDICTION_FIELDS);
        j.raw(",\"aircraft\":[");
        for (i, b) in blocks.iter().enumerate() {
            if i > 0 && !b.is_empty() {
                j.raw(",");
            }
            j.append(b);
        }
        j.raw("]}");
        j.finish()
    }

    /// The entries of `aircraft.json`, rendered in parallel a block of tracks per task, in
    /// track order.
    fn aircraft_blocks(&self, now: f64) -> Vec<JsonText> {
        let tracks: Vec<(&String, &TrackView)> = self
            .tracks
            .iter()
            .filter(|(_, t)| t.position.is_some())
            .collect();
        tracks
            .par_chunks(512)
            .map(|block| {
                let mut j = JsonText::with_capacity(2048 * block.len());
                for (i, (key, t)) in block.iter().enumerate() {
                    if i > 0 {
                        j.raw(",");
                    }
                    self.write_aircraft(&mut j, now, key, t);
                }
                j
            })
            .collect()
    }

    /// One entry of `aircraft.json`.
    fn write_aircraft(&self, j: &mut JsonText, now: f64, key: &str, t: &TrackView) {
        let Some(g) = t.position else { return };
        let m = &t.estimate.mean;
        let (gs, track) = ground_speed_and_track(m[3], m[4]);
        j.raw("{\"hex\":");
        j.string(&readsb_hex(&t.name.track));
        if let Some(c) = self.callsign(&t.name) {
            // readsb pads the callsign to its 8 characters.
            j.raw(",\"flight\":");
            j.string(&format!("{c:<8}"));
        }
        j.raw(if is_icao(&t.name.track) {
            ",\"type\":\"adsb_icao\",\"lat\":"
        } else {
            ",\"type\":\"other\",\"lat\":"
        });
        j.fixed(g.lat, 6);
        j.raw(",\"lon\":");
        j.fixed(g.lon, 6);
        j.raw(",\"alt_geom\":");
        j.fixed(g.alt * FEET_PER_METRE, 0);
        j.raw(",\"gs\":");
        j.fixed(gs * KNOTS_PER_MPS, 1);
        j.raw(",\"track\":");
        j.fixed(track, 1);
        j.raw(",\"geom_rate\":");
        j.fixed(m[5] * FEET_PER_METRE * 60.0, 0);
        if let Some(f) = t.last_fix_t {
            j.raw(",\"seen_pos\":");
            j.fixed(now - f, 1);
        }
        j.raw(",\"seen\":");
        j.fixed(now - t.last_t, 1);
        j.raw(",\"messages\":");
        j.unsigned(t.fixes);
        j.raw(",\"jmpp\":{\"key\":");
        j.string(key);
        j.raw(",\"source\":");
        j.string(&t.name.source);
        j.raw(",\"track\":");
        j.string(&t.name.track);
        j.raw(",\"t\":");
        j.fixed(t.last_t, 3);
        j.raw(",\"class\":");
        match &t.class {
            Some(c) => j.string(c),
            None => j.raw("null"),
        }
        j.raw(",\"class_by\":");
        j.raw(match t.class_by {
            Some(ClassBy::Library) => "\"library\"",
            Some(ClassBy::Discovery) => "\"discovery\"",
            Some(ClassBy::Centres) => "\"centres\"",
            None => "null",
        });
        j.raw(",\"posterior\":");
        match self.posterior(t) {
            Some(p) => {
                j.raw("{");
                for (i, (name, v)) in p.iter().enumerate() {
                    if i > 0 {
                        j.raw(",");
                    }
                    j.string(name);
                    j.raw(":");
                    j.fixed(*v, 6);
                }
                j.raw("}");
            }
            None => j.raw("null"),
        }
        j.raw(",\"position_ellipse\":");
        write_ellipse(j, Ellipse::of(horizontal_cov(&t.estimate)));
        j.raw(",\"predictions\":[");
        // One array per horizon, in the order of `jmpp_prediction_fields`.
        for (i, (p, g)) in t.predictions.iter().zip(&t.predicted).enumerate() {
            j.raw(if i > 0 { ",[" } else { "[" });
            j.fixed(p.t, 3);
            j.raw(",");
            j.fixed_or_null(g.map(|g| g.lat), 6);
            j.raw(",");
            j.fixed_or_null(g.map(|g| g.lon), 6);
            j.raw(",");
            j.fixed_or_null(g.map(|g| g.alt), 1);
            let e = Ellipse::of(horizontal_cov(&p.estimate));
            j.raw(",");
            j.fixed(e.semi_major_m, 1);
            j.raw(",");
            j.fixed(e.semi_minor_m, 1);
            j.raw(",");
            j.fixed(e.orientation_deg, 1);
            j.raw("]");
        }
        j.raw("]}}");
    }

    fn posterior(&self, t: &TrackView) -> Option<BTreeMap<&str, f64>> {
        (t.class_by == Some(ClassBy::Library) && t.posterior.len() == self.library.len()).then(
            || {
                self.library
                    .iter()
                    .map(String::as_str)
                    .zip(t.posterior.iter().map(|&p| round_to(p, 6)))
                    .collect()
            },
        )
    }

    fn summary<'a>(&'a self, key: &'a str, t: &'a TrackView) -> TrackSummary<'a> {
        let m = &t.estimate.mean;
        let g = t.position;
        TrackSummary {
            key,
            source: &t.name.source,
            track: &t.name.track,
            first_t: t.first_t,
            t: t.last_t,
            last_fix_t: t.last_fix_t,
            states: t.states,
            fixes: t.fixes,
            enu: [m[0], m[1], m[2]],
            velocity: [m[3], m[4], m[5]],
            lat: g.map(|g| g.lat),
            lon: g.map(|g| g.lon),
            alt: g.map(|g| g.alt),
            class: t.class.as_deref(),
            path: t
                .history
                .iter()
                .map(|h| [round_to(h[1], 1), round_to(h[2], 1)])
                .collect(),
            predictions: t
                .predictions
                .iter()
                .map(|p| {
                    let cov = horizontal_cov(&p.estimate);
                    PathPoint {
                        t: p.t,
                        enu: [
                            round_to(p.estimate.mean[0], 1),
                            round_to(p.estimate.mean[1], 1),
                        ],
                        ellipse: Ellipse::of(cov).rounded(),
                    }
                })
                .collect(),
        }
    }

    /// `/api/tracks`: every live track's summary (position, class, recent path in ENU,
    /// predicted points with their 1σ ellipses), with the frame's origin.
    pub fn tracks_json(&self) -> String {
        let tracks: Vec<TrackSummary> = self
            .tracks
            .iter()
            .map(|(k, t)| self.summary(k, t))
            .collect();
        serde_json::to_string(&TracksJson {
            now: self.now,
            last_seq: self.last_seq,
            sources: &self.sources,
            origin: self
                .frame
                .map(|f| [f.origin.lat, f.origin.lon, f.origin.alt]),
            live_tracks: tracks.len(),
            tracks,
        })
        .expect("serialisable")
    }

    /// `/api/tracks/{key}`: one track whole (state with covariance, history, predictions,
    /// profile Θ̂, class and posterior), or `None` for a key not live.
    pub fn track_json(&self, key: &str) -> Option<String> {
        let (key, t) = self.tracks.get_key_value(key)?;
        let detail = TrackDetail {
            summary: self.summary(key, t),
            estimate: &t.estimate,
            history: t.history.iter().collect(),
            prediction_estimates: &t.predictions,
            segments: t.segments,
            profile: t.profile.as_ref(),
            class_by: t.class_by,
            posterior: self.posterior(t),
            posterior_raw: &t.posterior,
        };
        Some(serde_json::to_string(&detail).expect("serialisable"))
    }

    /// Every live track whole, as one JSON object by key (what [`LiveView::track_json`] gives
    /// for each), for a static report.
    pub fn details_json(&self) -> String {
        let mut out = String::from("{");
        for (i, key) in self.tracks.keys().enumerate() {
            if i > 0 {
                out.push(',');
            }
            out += &serde_json::to_string(key).expect("serialisable");
            out.push(':');
            out += &self.track_json(key).expect("a live key");
        }
        out.push('}');
        out
    }

    /// Live tracks per class name (`unclassified` for tracks without one).
    pub fn class_counts(&self) -> BTreeMap<String, usize> {
        let mut counts = BTreeMap::new();
        for t in self.tracks.values() {
            *counts
                .entry(
                    t.class
                        .clone()
                        .unwrap_or_else(|| "unclassified".to_string()),
                )
                .or_insert(0) += 1;
        }
        counts
    }

    /// `/api/classes`: the library's classes and the discovered ones alive, each with the
    /// live tracks it has now, and the log of births and deaths.
    pub fn classes_json(&self) -> String {
        let counts = self.class_counts();
        let mut classes: Vec<ClassSummary> = self
            .library
            .iter()
            .map(|name| ClassSummary {
                name: name.clone(),
                origin: "library",
                live_tracks: counts.get(name).copied().unwrap_or(0),
                members_at_last_round: None,
            })
            .collect();
        for (name, members) in &self.discovered {
            classes.push(ClassSummary {
                name: name.clone(),
                origin: "discovered",
                live_tracks: counts.get(name).copied().unwrap_or(0),
                members_at_last_round: Some(*members),
            });
        }
        serde_json::to_string(&ClassesJson {
            classes,
            unclassified: counts.get("unclassified").copied().unwrap_or(0),
            log: self.class_log.iter().collect(),
        })
        .expect("serialisable")
    }

    /// `/data/receiver.json` in dump1090's layout: the version, how often `aircraft.json` is
    /// meant to be polled (ms), no history files, and the ENU origin as the receiver's
    /// position when the run has one (tar1090 reads it once at start).
    pub fn receiver_json(&self) -> String {
        let mut doc = serde_json::json!({
            "version": concat!("jmpp ", env!("CARGO_PKG_VERSION")),
            "refresh": 1000,
            "history": 0,
        });
        if let Some(f) = &self.frame {
            doc["lat"] = serde_json::json!(f.origin.lat);
            doc["lon"] = serde_json::json!(f.origin.lon);
        }
        doc.to_string()
    }

    /// `/api/stats`: the engine's counters, the live tracks, the newest event time and
    /// sequence number.
    pub fn stats_json(&self) -> String {
        serde_json::to_string(&StatsJson {
            now: self.now,
            last_seq: self.last_seq,
            events: self.events,
            live_tracks: self.tracks.len(),
            origin: self
                .frame
                .map(|f| [f.origin.lat, f.origin.lon, f.origin.alt]),
            engine: &self.stats,
        })
        .expect("serialisable")
    }

    /// The engine's counters as last set.
    pub fn stats(&self) -> &Stats {
        &self.stats
    }
}

/// What each of `aircraft.json`'s predicted points holds, in order: time (s), WGS-84
/// latitude and longitude (degrees) and height (m), and the 1σ ellipse of the horizontal
/// position (semi-axes in m, major axis in degrees clockwise from north).
pub const PREDICTION_FIELDS: &str =
    r#"["t","lat","lon","alt","semi_major_m","semi_minor_m","orientation_deg"]"#;

/// An ellipse as `aircraft.json` carries it: 0.1 m and 0.1°.
fn write_ellipse(j: &mut JsonText, e: Ellipse) {
    j.raw("{\"semi_major_m\":");
    j.fixed(e.semi_major_m, 1);
    j.raw(",\"semi_minor_m\":");
    j.fixed(e.semi_minor_m, 1);
    j.raw(",\"orientation_deg\":");
    j.fixed(e.orientation_deg, 1);
    j.raw("}");
}

/// Whether a track id is a 24-bit ICAO address in hex (as the ADS-B readers name tracks),
/// ignoring a `#k` piece suffix.
fn is_icao(id: &str) -> bool {
    let base = id.split('#').next().unwrap_or(id);
    base.len() == 6 && base.bytes().all(|b| b.is_ascii_hexdigit())
}

/// readsb's `hex`: the ICAO address, lower case, or `~` and the id for anything else (readsb
/// marks non-ICAO addresses with `~`).
fn readsb_hex(id: &str) -> String {
    if is_icao(id) {
        id.split('#').next().unwrap_or(id).to_ascii_lowercase()
    } else {
        format!("~{id}")
    }
}

/// Ground speed (m/s) and track angle (degrees clockwise from true north, 0–360) of an ENU
/// horizontal velocity.
fn ground_speed_and_track(ve: f64, vn: f64) -> (f64, f64) {
    let gs = ve.hypot(vn);
    let track = ve.atan2(vn).to_degrees().rem_euclid(360.0);
    (gs, track)
}

fn round_to(x: f64, decimals: i32) -> f64 {
    let f = 10f64.powi(decimals);
    (x * f).round() / f
}

/// The east–north block of an estimate's covariance.
fn horizontal_cov(e: &Estimate) -> [[f64; 2]; 2] {
    [[e.cov[0][0], e.cov[0][1]], [e.cov[1][0], e.cov[1][1]]]
}

/// A 1σ ellipse of a 2×2 covariance: semi-axes (m) and the major axis's direction (degrees
/// clockwise from north). The map draws it scaled by √5.991 = 2.448, the 95 % region of a
/// bivariate Gaussian.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Ellipse {
    /// Semi-major axis (m).
    pub semi_major_m: f64,
    /// Semi-minor axis (m).
    pub semi_minor_m: f64,
    /// Direction of the major axis, degrees clockwise from north (0–180).
    pub orientation_deg: f64,
}

impl Ellipse {
    /// To 0.1 m and 0.1°, as documents carry it.
    pub fn rounded(self) -> Self {
        Ellipse {
            semi_major_m: round_to(self.semi_major_m, 1),
            semi_minor_m: round_to(self.semi_minor_m, 1),
            orientation_deg: round_to(self.orientation_deg, 1),
        }
    }

    /// The ellipse of `cov` (east, north): eigen-decomposition of the symmetric 2×2 matrix.
    pub fn of(cov: [[f64; 2]; 2]) -> Self {
        let (a, b, c) = (cov[0][0], 0.5 * (cov[0][1] + cov[1][0]), cov[1][1]);
        let mean = 0.5 * (a + c);
        let spread = (0.25 * (a - c) * (a - c) + b * b).sqrt();
        let (l1, l2) = (mean + spread, (mean - spread).max(0.0));
        // Angle of the major axis from east, counter-clockwise.
        let from_east = 0.5 * (2.0 * b).atan2(a - c);
        let from_north = (90.0 - from_east.to_degrees()).rem_euclid(180.0);
        Ellipse {
            semi_major_m: l1.max(0.0).sqrt(),
            semi_minor_m: l2.sqrt(),
            orientation_deg: from_north,
        }
    }
}

#[derive(Serialize)]
struct PathPoint {
    t: f64,
    enu: [f64; 2],
    ellipse: Ellipse,
}

#[derive(Serialize)]
struct TrackSummary<'a> {
    key: &'a str,
    source: &'a str,
    track: &'a str,
    first_t: f64,
    t: f64,
    last_fix_t: Option<f64>,
    states: u64,
    fixes: u64,
    enu: [f64; 3],
    velocity: [f64; 3],
    lat: Option<f64>,
    lon: Option<f64>,
    alt: Option<f64>,
    class: Option<&'a str>,
    path: Vec<[f64; 2]>,
    predictions: Vec<PathPoint>,
}

#[derive(Serialize)]
struct TracksJson<'a> {
    now: Option<f64>,
    last_seq: Option<u64>,
    sources: &'a [String],
    origin: Option<[f64; 3]>,
    live_tracks: usize,
    tracks: Vec<TrackSummary<'a>>,
}

#[derive(Serialize)]
struct TrackDetail<'a> {
    #[serde(flatten)]
    summary: TrackSummary<'a>,
    estimate: &'a Estimate,
    /// `[t, east, north, up]`.
    history: Vec<&'a [f64; 4]>,
    /// The predictive Gaussians, whole.
    prediction_estimates: &'a [Prediction],
    segments: usize,
    profile: Option<&'a MotionProfile>,
    class_by: Option<ClassBy>,
    posterior: Option<BTreeMap<&'a str, f64>>,
    posterior_raw: &'a [f64],
}

#[derive(Serialize)]
struct ClassSummary {
    name: String,
    origin: &'static str,
    live_tracks: usize,
    #[serde(skip_serializing_if = "Option::is_none")]
    members_at_last_round: Option<usize>,
}

#[derive(Serialize)]
struct ClassesJson<'a> {
    classes: Vec<ClassSummary>,
    unclassified: usize,
    log: Vec<&'a ClassLogEntry>,
}

#[derive(Serialize)]
struct StatsJson<'a> {
    now: Option<f64>,
    last_seq: Option<u64>,
    events: u64,
    live_tracks: usize,
    origin: Option<[f64; 3]>,
    engine: &'a Stats,
}

#[cfg(test)]
mod tests {
    use super::*;
    use jmpp_engine::event::{ClassEvent, PredictionEvent, StateEvent, TrackEnd};
    use std::sync::Arc;

    fn name(track: &str) -> TrackName {
        TrackName {
            source: Arc::from("a.csv"),
            track: Arc::from(track),
        }
    }

    fn estimate(mean: [f64; 6]) -> Estimate {
        let mut cov = [[0.0; 6]; 6];
        for (i, row) in cov.iter_mut().enumerate() {
            row[i] = 4.0;
        }
        Estimate { mean, cov }
    }

    fn state(seq: u64, t: f64, track: &str, mean: [f64; 6]) -> Event {
        Event {
            v: 1,
            seq,
            t,
            body: EventBody::State(StateEvent {
                name: name(track),
                observed: true,
                estimate: estimate(mean),
            }),
        }
    }

    fn view() -> LiveView {
        LiveView::new(
            ViewSettings { history: 3 },
            vec!["a.csv".into()],
            Some(Geodetic {
                lat: 52.0,
                lon: 4.0,
                alt: 0.0,
            }),
            vec!["c1".into(), "c2".into()],
        )
    }

    /// readsb's units: a track flying east at 100 m/s, 1,000 m up, climbing 5 m/s, is
    /// 194.4 kt, track 90°, 3,281 ft, 984 ft/min; `seen` is event time since its last state.
    #[test]
    fn aircraft_json_is_in_readsb_units() {
        let mut v = view();
        v.apply(&state(
            0,
            10.0,
            "4CA2D6",
            [0.0, 0.0, 1000.0, 100.0, 0.0, 5.0],
        ));
        v.apply(&state(1, 12.5, "other", [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]));
        let doc: serde_json::Value = serde_json::from_str(&v.aircraft_json()).unwrap();
        assert_eq!(doc["now"], 12.5);
        let a = &doc["aircraft"][0];
        assert_eq!(a["hex"], "4ca2d6");
        assert_eq!(a["type"], "adsb_icao");
        assert_eq!(a["gs"], 194.4);
        assert_eq!(a["track"], 90.0);
        assert_eq!(a["alt_geom"], 3281.0);
        assert_eq!(a["geom_rate"], 984.0);
        assert_eq!(a["seen"], 2.5);
        assert_eq!(a["seen_pos"], 2.5);
        assert!((a["lat"].as_f64().unwrap() - 52.0).abs() < 1e-9);
        assert!((a["lon"].as_f64().unwrap() - 4.0).abs() < 1e-9);
        assert_eq!(doc["aircraft"][1]["hex"], "~other");
        assert!(a.get("flight").is_none(), "no callsign given");
        v.set_callsign("a.csv", "4CA2D6", "RYR1AB");
        let doc: serde_json::Value = serde_json::from_str(&v.aircraft_json()).unwrap();
        assert_eq!(doc["aircraft"][0]["flight"], "RYR1AB  ");
        assert_eq!(doc["aircraft"][1]["type"], "other");
    }

    /// The path keeps the newest `history` positions; predictions are those of the newest
    /// state; a class event sets the class and its posterior by name; a track end removes
    /// the track.
    #[test]
    fn the_view_follows_the_events() {
        let mut v = view();
        for k in 0..5 {
            v.apply(&state(
                k,
                k as f64,
                "x",
                [k as f64, 0.0, 0.0, 1.0, 0.0, 0.0],
            ));
        }
        v.apply(&Event {
            v: 1,
            seq: 5,
            t: 4.0,
            body: EventBody::Prediction(PredictionEvent {
                name: name("x"),
                predictions: vec![Prediction {
                    horizon: 1,
                    t: 5.0,
                    estimate: estimate([5.0, 0.0, 0.0, 1.0, 0.0, 0.0]),
                }],
            }),
        });
        v.apply(&Event {
            v: 1,
            seq: 6,
            t: 4.0,
            body: EventBody::Class(ClassEvent {
                name: name("x"),
                by: ClassBy::Library,
                segment: 1,
                class: Some("c2".into()),
                posterior: vec![0.25, 0.75],
                posterior_profile: vec![0.5, 0.5],
                squared_distances: vec![],
            }),
        });
        let detail: serde_json::Value = serde_json::from_str(&v.track_json("x").unwrap()).unwrap();
        assert_eq!(
            detail["path"],
            serde_json::json!([[2.0, 0.0], [3.0, 0.0], [4.0, 0.0]])
        );
        assert_eq!(
            detail["predictions"][0]["enu"],
            serde_json::json!([5.0, 0.0])
        );
        assert_eq!(detail["class"], "c2");
        assert_eq!(detail["posterior"]["c2"], 0.75);
        let classes: serde_json::Value = serde_json::from_str(&v.classes_json()).unwrap();
        assert_eq!(classes["classes"][1]["live_tracks"], 1);
        assert_eq!(classes["classes"][0]["live_tracks"], 0);
        // A new state replaces the predictions.
        v.apply(&state(7, 5.0, "x", [5.0, 0.0, 0.0, 1.0, 0.0, 0.0]));
        let detail: serde_json::Value = serde_json::from_str(&v.track_json("x").unwrap()).unwrap();
        assert_eq!(detail["predictions"], serde_json::json!([]));
        v.apply(&Event {
            v: 1,
            seq: 8,
            t: 6.0,
            body: EventBody::TrackEnd(TrackEnd {
                name: name("x"),
                reason: jmpp_engine::event::EndReason::Idle,
                rows: 6,
                states: 6,
            }),
        });
        assert_eq!(v.live_tracks(), 0);
        assert!(v.track_json("x").is_none());
    }

    /// The ellipse of a diagonal covariance lies along the axes; of a correlated one, along
    /// the diagonal; the semi-axes are the square roots of the eigenvalues.
    #[test]
    fn ellipse_axes_are_the_eigenvectors() {
        let e = Ellipse::of([[9.0, 0.0], [0.0, 4.0]]);
        assert!((e.semi_major_m - 3.0).abs() < 1e-12 && (e.semi_minor_m - 2.0).abs() < 1e-12);
        assert!((e.orientation_deg - 90.0).abs() < 1e-9, "{e:?}"); // along east
        let e = Ellipse::of([[4.0, 0.0], [0.0, 9.0]]);
        assert!(e.orientation_deg.abs() < 1e-9, "{e:?}"); // along north
        let e = Ellipse::of([[5.0, 4.0], [4.0, 5.0]]);
        assert!((e.semi_major_m - 3.0).abs() < 1e-12 && (e.semi_minor_m - 1.0).abs() < 1e-12);
        assert!((e.orientation_deg - 45.0).abs() < 1e-9, "{e:?}"); // north-east
    }

    /// Keys are unique across sources: prefixed by the source's index when there are several.
    #[test]
    fn keys_name_the_source_when_there_are_several() {
        let n = name("x");
        assert_eq!(track_key(&["a.csv".into()], &n), "x");
        assert_eq!(track_key(&["b.csv".into(), "a.csv".into()], &n), "1:x");
    }
}
