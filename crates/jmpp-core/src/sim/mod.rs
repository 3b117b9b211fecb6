//! The generative simulator of the paper's section V: objects of the Table 1 classes, each
//! with its profile Θ drawn from its class's Ψ, moved by eq. (1) with the pulses of eq. (3) and
//! observed at a rate r ([`simulation`]); and the constant-velocity CV-3D scenario that jmpp's
//! filters are compared on with other Kalman filter libraries ([`cv3d`]); and the calibration of
//! the acceleration estimation noise on simulated pulse-free movers ([`calibration`]).
//!
//! ```
//! use jmpp_core::sim::simulation::{simulate, Scenario};
//! let mut scenario = Scenario::paper();
//! scenario.steps = 20;
//! let tracks = simulate(&scenario, 1).unwrap();
//! assert_eq!(tracks.len(), 300);
//! assert_eq!(tracks[0].rows.len(), 20);
//! ```

pub mod calibration;
pub mod cv3d;
pub mod simulation;
