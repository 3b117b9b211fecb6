//! **Step 2** of the paper's section IV, and the online profiling that opens Step 4: from
//! filtered states to motion profiles Θ̂.
//!
//! * [`acceleration`]: speed, heading and vertical changes and their estimation noise;
//! * [`channel_profiler`]: the [`channel_profiler::ChannelProfiler`] trait (EM fit, grid
//!   posterior mean);
//! * [`fit`]: the EM fit of the spike-and-slab profile, eq. (6), with the noise held fixed;
//! * [`posterior`]: a channel's grid likelihood of `(logit λ, ln σ²)`: posterior means and
//!   marginal likelihoods under a class prior;
//! * [`pulse_mean`]: the same grid with the pulse mean μ as a third axis (a quadratic in μ
//!   per cell), for fitting a class's `μ_c` and `n`;
//! * [`reference_step`]: profiles that mean the same at any sampling interval (recorded data);
//! * [`batch`]: Steps 1–3 chained over many tracks;
//! * [`online`]: segment-wise online profiling, eq. (9).
//!
//! ```
//! use jmpp_core::filter::tracking::estimate_track;
//! use jmpp_core::model::linear::LinearModel;
//! use jmpp_core::profile::acceleration::extract;
//! use jmpp_core::sim::simulation::{simulate, Scenario};
//! let mut scenario = Scenario::paper();
//! scenario.steps = 60;
//! let tracks = simulate(&scenario, 1).unwrap();
//! let states = estimate_track(&LinearModel::paper(10.0), &tracks[0].rows, false).unwrap();
//! let times: Vec<f64> = tracks[0].rows.iter().map(|r| r.t).collect();
//! let series = extract(&states.states, &times);
//! assert!(!series.speed.is_empty());
//! ```

pub mod acceleration;
pub mod batch;
pub mod channel_profiler;
pub mod fit;
pub mod online;
pub mod posterior;
pub mod pulse_mean;
pub mod reference_step;
