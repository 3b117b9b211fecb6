//! # jmpp-core
//!
//! Pure computation for **joint mobility prediction and profiling** (Peng, Razi, Afghah &
//! Ashdown, *A Unified Framework for Joint Mobility Prediction and Object Profiling of Drones
//! in UAV Networks*). No I/O, no global state: randomness comes from seeded generators passed
//! in, and every stage is a plain function or a small `Copy` value.
//!
//! | module | paper | what it does |
//! |---|---|---|
//! | [`model`] | sec. III, eq. (1) | `A(dt)`, `F`, `H`, process noise `Q`, measurement noise `R` |
//! | [`mobility`] | eqs. (3)–(4), Table 1 | motion profiles Θ and class hyper-parameters Ψ |
//! | [`simulation`] | sec. V | the generative simulator and the Table 1 scenario |
//! | [`geodesy`] | — | WGS-84 geodetic ↔ ECEF ↔ local East-North-Up
//! | [`observation`] | — | the observation type every source produces |
//! | [`filter`] | sec. IV step 1 | Kalman filters with intermittent observations |
//! | [`unknown_input`] | sec. IV step 1, Fig. 5 | delayed unbiased minimum-variance input and state estimation |
//! | [`acceleration`] | sec. IV step 2 | speed, heading and vertical changes and their estimation noise |
//! | [`profile_fit`] | eq. (6) | EM fit of the spike-and-slab profile Θ̂ with the noise held fixed |
//! | [`profile_posterior`] | eq. (2) | one channel's grid likelihood of Θ: posterior-mean profiles, marginal likelihoods under a class prior |
//! | [`classify`] | sec. IV step 3, eqs. (7)–(8) | class posteriors: the paper's, the class-marginal likelihood, QDA |
//! | [`profiling`] | — | steps 1–3 over many tracks, confusion matrices |
//! | [`class_aware`] | sec. II, IV | class-aware time update from the input moments of a class or profile |
//! | [`hyper_fit`] | sec. IV step 4 | maximum-likelihood refit of Ψ_c from member profiles |
//! | [`online`] | sec. IV step 4, eq. (9) | segment-wise online profiling of interleaved tracks |
//! | [`clustering`] | sec. IV step 4 | seeded k-means++ |
//! | [`assignment`] | — | Hungarian method for identities and label maps |
//! | [`recognition`] | sec. IV step 4 | re-clustering (BIC or the paper's criterion), stable ids, births and deaths, refit |
//! | [`class_mixture`] | sec. IV step 4, eqs. (3)–(4) | classes as a mixture of class priors over the objects' grid likelihoods (EM); births by a likelihood-ratio test |
//! | [`novelty_test`] | Fig. 11 | the likelihood-ratio test for a new class with every class prior known: Fig. 11's ceiling |
//! | [`smoother`] | — | Rauch–Tung–Striebel smoother |
//! | [`track_cleaning`] | — | duplicates, duplicate times, repeated positions, gap splits of recorded tracks, counted
//! | [`tracking`] | — | running a filter along a track, k-step prediction |
//! | [`workload`] | — | the CV-3D benchmark workload shared by benches and peers |
//! | [`evaluation`] | sec. V, Fig. 8 | k-step prediction error against truth |
//! | [`metrics`] | sec. V | MSE ratio and RMSE as the paper defines them |
//!
//! **Noise naming.** The paper calls the process noise `R` and the measurement noise `Q`; this
//! crate writes `Q` for the process noise and `R` for the measurement noise.
//!
//! ```
//! use jmpp_core::{filter::{Filter, KalmanFilter}, model::LinearModel, simulation::{simulate, Scenario}, tracking::filter_track};
//! let mut scenario = Scenario::paper();
//! scenario.steps = 50;
//! let tracks = simulate(&scenario, 1).unwrap();
//! let KalmanFilter::Axis(kf) = KalmanFilter::for_model(LinearModel::paper(10.0)) else { unreachable!() };
//! let estimates = filter_track(&kf, &tracks[0].rows);
//! assert_eq!(estimates.len(), 50);
//! ```
#![warn(missing_docs)]

pub mod acceleration;
pub mod assignment;
pub mod class_aware;
pub mod class_estimate;
pub mod class_mixture;
pub mod classify;
pub mod cluster_agreement;
pub mod clustering;
pub mod evaluation;
pub mod filter;
pub mod geodesy;
pub mod hyper_fit;
pub mod metrics;
pub mod mobility;
pub mod model;
pub mod novelty_test;
pub mod observation;
pub mod online;
pub mod profile_fit;
pub mod profile_posterior;
pub mod profiling;
pub mod recognition;
pub mod reference_step;
pub mod simulation;
pub mod smoother;
pub mod track_cleaning;
pub mod tracking;
pub mod unknown_input;
pub mod workload;
