//! **Step 1** of the paper's section IV: state estimation from intermittent observations.
//!
//! * [`kalman`]: the [`kalman::Filter`] trait (time update, measurement update, innovation)
//!   and its Kalman forms: axis-separated (exact for eq. (1)) and dense;
//! * [`unknown_input`]: the delayed unbiased minimum-variance input-and-state estimator
//!   (Fig. 5);
//! * [`smoother`]: the Rauch–Tung–Striebel smoother (offline);
//! * [`tracking`]: a filter run along a track, with an optional innovation gate, and k-step
//!   prediction;
//! * [`track_cleaning`]: what recorded tracks need before filtering, counted.
//!
//! ```
//! use jmpp_core::filter::tracking::estimate_track;
//! use jmpp_core::model::linear::LinearModel;
//! use jmpp_core::sim::simulation::{simulate, Scenario};
//! let mut scenario = Scenario::paper();
//! scenario.steps = 50;
//! let tracks = simulate(&scenario, 1).unwrap();
//! let states = estimate_track(&LinearModel::paper(10.0), &tracks[0].rows, false).unwrap();
//! assert_eq!(states.states.len(), 50);
//! ```

pub mod kalman;
pub mod smoother;
pub mod track_cleaning;
pub mod tracking;
pub mod unknown_input;
