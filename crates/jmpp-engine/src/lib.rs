//! The streaming engine of jmpp: the paper's node, online. Observations of many tracks arrive
//! one at a time, in any interleaving and partly out of order; [`Engine::push`] takes each and
//! returns what it caused as [`Event`]s: the filtered state (Step 1), k-step predictions, the
//! segment-wise profile (eq. 9), the class posterior under a class library (Step 3, online) and
//! the births and deaths of discovered classes (Step 4), track ends and counters.
//!
//! Pure computation: no I/O, no clock, no threads. Event time is the observations' own, so a
//! replay gives the same events, and the whole state ([`EngineState`]) serialises, so a
//! checkpoint taken between two pushes resumes to the same events. Sources (files, sockets,
//! MAVLink) and sinks (JSON lines, CSV) live in `jmpp-io`; `jmpp live` joins them.
//!
//! ```
//! use jmpp_core::filter::kalman::AxisKalman;
//! use jmpp_core::model::linear::LinearModel;
//! use jmpp_core::model::observation::{Measurement, Observation};
//! use jmpp_engine::{Engine, EngineSettings, EventBody};
//!
//! let model = LinearModel::paper(10.0);
//! let mut engine = Engine::new(AxisKalman::new(model).unwrap(), EngineSettings::new(model)).unwrap();
//! let mut events = Vec::new();
//! for k in 0..5 {
//!     let row = Observation { t: k as f64, measurement: Some(Measurement::full(10.0 * k as f64, 0.0, 100.0)) };
//!     engine.push("radar", "a1", &row, &mut events);
//! }
//! engine.finish(&mut events);
//! let states = events.iter().filter(|e| matches!(e.body, EventBody::State(_))).count();
//! assert_eq!(states, 5);
//! ```

pub mod engine;
pub mod event;
pub mod settings;

pub use engine::{Engine, EngineState};
pub use event::{Event, EventBody, Stats, SCHEMA_VERSION};
pub use settings::{
    CentreSettings, DiscoverySettings, EngineSettings, PredictionSettings, TopologySettings,
};
