//! # jmpp-core
//!
//! Pure computation for **joint mobility prediction and profiling** (Peng, Razi, Afghah &
//! Ashdown, *A Unified Framework for Joint Mobility Prediction and Object Profiling of Drones
//! in UAV Networks*). No I/O, no global state: randomness comes from seeded generators passed
//! in, and every stage is a plain function or a small `Copy` value.
//!
//! The modules follow the paper's pipeline; each folder is a stage:
//!
//! | stage | paper | what it does |
//! |---|---|---|
//! | [`model`] | sec. III, eqs. (1), (3)–(4), Table 1 | the linear model, motion profiles Θ and class priors Ψ, observations, geodesy |
//! | [`sim`] | sec. V | the generative simulator and the Table 1 scenario |
//! | [`filter`] | sec. IV **Step 1**, Fig. 5 | Kalman filters with intermittent observations, the unknown-input estimator, the smoother, tracks and k-step prediction, cleaning of recorded tracks |
//! | [`profile`] | sec. IV **Step 2**, eqs. (2), (6), (9) | acceleration extraction, the EM profile fit, grid likelihoods, rate-invariant profiles, batch and online profilers |
//! | [`classify`] | sec. IV **Step 3**, eqs. (7)–(8) | class posteriors behind one `ClassScorer` trait, the class library, the rate-aware class estimate |
//! | [`discover`] | sec. IV **Step 4**, Fig. 11 | re-clustering with births and deaths, the class-prior mixture, the novelty test, Ψ refits |
//! | [`predict`] | sec. II, IV | class-aware and mixture prediction |
//! | [`topology`] | sec. I, Fig. 1 | predicted links: link models, link probabilities from predictive distributions, link expiration time |
//! | [`eval`] | sec. V, Figs. 7–8 | MSE ratio, prediction error and coverage, cluster agreement |
//! | [`numeric`] | — | the Hungarian method, k-means++ |
//!
//! **Noise naming.** The paper calls the process noise `R` and the measurement noise `Q`; this
//! crate writes `Q` for the process noise and `R` for the measurement noise.
//!
//! ```
//! use jmpp_core::filter::{kalman::KalmanFilter, tracking::filter_track};
//! use jmpp_core::model::linear::LinearModel;
//! use jmpp_core::sim::simulation::{simulate, Scenario};
//! let mut scenario = Scenario::paper();
//! scenario.steps = 50;
//! let tracks = simulate(&scenario, 1).unwrap();
//! let KalmanFilter::Axis(kf) = KalmanFilter::for_model(LinearModel::paper(10.0)) else { unreachable!() };
//! let estimates = filter_track(&kf, &tracks[0].rows);
//! assert_eq!(estimates.len(), 50);
//! ```
#![warn(missing_docs)]

pub mod classify;
pub mod discover;
pub mod eval;
pub mod filter;
pub mod model;
pub mod numeric;
pub mod predict;
pub mod profile;
pub mod sim;
pub mod topology;
