//! What the engine is asked to do, validated once ([`EngineSettings::validate`]).

use jmpp_core::classify::recorded::SamplingKey;
use jmpp_core::classify::scorer::ClassLibrary;
use jmpp_core::discover::batch::SavedClasses;
use jmpp_core::discover::recognition::RecognitionSettings;
use jmpp_core::filter::track_cleaning::CleaningSettings;
use jmpp_core::model::linear::LinearModel;
use jmpp_core::profile::online::OnlineSettings;
use jmpp_core::sim::simulation::Scenario;
use serde::{Deserialize, Serialize};

/// Settings of the streaming engine. Times are event times (s), taken from the observations.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EngineSettings {
    /// Step 1's model (the same as `jmpp track`'s).
    pub model: LinearModel,
    /// Duplicates, repeated positions and gaps, as `jmpp track` cleans them.
    pub cleaning: CleaningSettings,
    /// Predictions from every state; `None`: none.
    pub prediction: Option<PredictionSettings>,
    /// Reorder window (s): an observation is held until the newest event time seen is this
    /// much later, so that rows arriving out of order within it are filtered in time order;
    /// 0 releases each at once. A row older than its track's last released row is late:
    /// counted, not used.
    pub max_delay: f64,
    /// A track that has heard nothing for this long (s of event time) ends and is freed.
    pub idle_timeout: f64,
    /// The most live tracks; a new track beyond it evicts the one idle longest (counted).
    pub max_tracks: usize,
    /// A `stats` event every this many seconds of event time (and always at the end).
    pub stats_every: Option<f64>,
    /// Segment-wise profiling (eq. 9) of the tracks without settings by sampling; `None` and
    /// none by sampling: states and predictions only.
    pub profiling: Option<OnlineSettings>,
    /// Profiling calibrated at a sampling: a track whose sampling the host gave
    /// ([`crate::Engine::set_track_sampling`], a replayed file's track) is profiled under the
    /// settings of its key, so that its profile does not depend on the other tracks; the
    /// others under `profiling` (not profiled without it). Absent in checkpoints that predate
    /// it.
    #[serde(default)]
    pub profiling_by_sampling: Vec<(SamplingKey, OnlineSettings)>,
    /// A class library to classify each track's running profile under (needs `profiling`).
    pub library: Option<ClassLibrary>,
    /// Online discovery of classes (needs `profiling`).
    pub discovery: Option<DiscoverySettings>,
    /// Classes a batch discovery saved (`jmpp profile --discover --save-classes`), by which
    /// each track is classified from its rate-invariant profile; independent of `profiling`.
    /// Absent in checkpoints that predate it.
    #[serde(default)]
    pub centres: Option<CentreSettings>,
    /// Topology events between live tracks; `None`: none. Absent in checkpoints that
    /// predate it.
    #[serde(default)]
    pub topology: Option<TopologySettings>,
}

/// Topology events: every `every` seconds of event time, each live track's state predicted
/// to the watermark and to `horizon` after it (the engine's filter, class-blind), and the
/// link probabilities between them under `link`
/// ([`jmpp_core::topology::neighbour_graph::predicted_graph`]). A link is up while its
/// probability now is at least ½: `link_up` when it becomes so, `link_down` when it stops
/// (or a track ends), and `link_break_predicted` once for an up link whose probability at the
/// horizon is below ½, with the time at which it falls to ½.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TopologySettings {
    /// When a link is up.
    pub link: jmpp_core::topology::link_model::LinkModel,
    /// Seconds of event time between topology rounds.
    pub every: f64,
    /// Look-ahead of the break prediction (s).
    pub horizon: f64,
}

/// Classification by a discovered library's class centres, as `jmpp profile --classes
/// LIB.json` does over a whole track ([`jmpp_core::discover::batch::classify_by_centres`]):
/// the track's rate-invariant profile (windows of 10 s, noise calibrated at its median row
/// interval), its clustering features and the nearest centre of its group (air or surface).
/// A `class` event (`by: centres`) when the track has `min_samples` samples, every `every`
/// samples after, and when it ends.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CentreSettings {
    /// The saved classes.
    pub saved: SavedClasses,
    /// Their names.
    pub names: Vec<String>,
    /// The scenario whose movers calibrate the estimation noise
    /// ([`jmpp_core::sim::calibration::scenario_for_model`]).
    pub base: Scenario,
    /// Seed of the calibrations.
    pub seed: u64,
    /// Least acceleration samples for a class.
    pub min_samples: usize,
    /// Samples between class events.
    pub every: usize,
}

/// k-step predictions `x̂(k+h | k)`, `h = 1..=steps`, each a further time update of `step`
/// seconds ([`jmpp_core::filter::tracking::predict_ahead`], as `jmpp track --horizon`).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PredictionSettings {
    /// Seconds per step.
    pub step: f64,
    /// Number of steps.
    pub steps: usize,
}

/// Online discovery: a round of the class recognizer (the paper's Step 4) over every live
/// track's running profile, every `every` seconds of event time.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct DiscoverySettings {
    /// The recognizer.
    pub recognition: RecognitionSettings,
    /// Seconds of event time between rounds.
    pub every: f64,
}

impl EngineSettings {
    /// States only: the model, default cleaning, no predictions, no reordering, tracks end
    /// after 300 s of silence, at most 100,000 live tracks.
    pub fn new(model: LinearModel) -> Self {
        EngineSettings {
            model,
            cleaning: CleaningSettings::default(),
            prediction: None,
            max_delay: 0.0,
            idle_timeout: 300.0,
            max_tracks: 100_000,
            stats_every: None,
            profiling: None,
            profiling_by_sampling: Vec::new(),
            library: None,
            discovery: None,
            centres: None,
            topology: None,
        }
    }

    /// Check every setting; the message names the setting.
    pub fn validate(&self) -> Result<(), String> {
        let positive = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(format!(
                    "{name} must be a positive number of seconds, got {v}"
                ))
            }
        };
        if let Some(p) = &self.prediction {
            positive("the prediction step", p.step)?;
            if p.steps == 0 || p.steps > 10_000 {
                return Err(format!(
                    "the prediction horizon must be 1 to 10000 steps, got {}",
                    p.steps
                ));
            }
        }
        if !(self.max_delay.is_finite() && self.max_delay >= 0.0) {
            return Err(format!(
                "the reorder window must be 0 or more seconds, got {}",
                self.max_delay
            ));
        }
        positive("the idle timeout", self.idle_timeout)?;
        if self.max_tracks == 0 {
            return Err("the most live tracks must be at least 1".into());
        }
        if let Some(s) = self.stats_every {
            positive("the stats interval", s)?;
        }
        if let Some(t) = &self.topology {
            positive("the topology interval", t.every)?;
            positive("the topology horizon", t.horizon)?;
            match t.link {
                jmpp_core::topology::link_model::LinkModel::Disk { range } => {
                    if !(range.is_finite() && range > 0.0) {
                        return Err(format!("the link range must be positive, got {range}"));
                    }
                }
                jmpp_core::topology::link_model::LinkModel::PathLoss(p) => p.validate()?,
            }
        }
        let mut profiling = self
            .profiling
            .iter()
            .chain(self.profiling_by_sampling.iter().map(|(_, p)| p));
        for p in profiling.clone() {
            positive("the segment duration", p.segment_duration)?;
        }
        let profiles = self.profiling.is_some() || !self.profiling_by_sampling.is_empty();
        if !profiles && (self.library.is_some() || self.discovery.is_some()) {
            return Err("classifying and discovering need profiling settings".into());
        }
        if let Some(l) = &self.library {
            if l.names.len() != l.priors.len() || l.names.is_empty() {
                return Err("the class library needs one name per class and a class".into());
            }
            if profiling.any(|p| p.grid_laws[1].is_none()) {
                return Err("classifying needs the heading channel's grid likelihood".into());
            }
        }
        if let Some(d) = &self.discovery {
            positive("the discovery interval", d.every)?;
        }
        if let Some(c) = &self.centres {
            c.saved.check_features().map_err(|e| e.to_string())?;
            if c.names.len() != c.saved.centres.len() || c.names.is_empty() {
                return Err("the discovered library needs one name per class centre".into());
            }
            if c.every == 0 {
                return Err("the samples between class events must be at least 1".into());
            }
            if self.library.is_some() {
                return Err(
                    "classify by a class library or by discovered centres, not both".into(),
                );
            }
        }
        Ok(())
    }
}
