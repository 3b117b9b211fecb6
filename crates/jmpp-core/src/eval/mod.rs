//! Scores of the paper's section V: the MSE ratio and RMSE ([`metrics`]), k-step prediction
//! error against truth and calibrated prediction regions ([`prediction`]), agreement of a
//! clustering with labels ([`cluster_agreement`]).
//!
//! ```
//! use jmpp_core::eval::cluster_agreement::adjusted_rand_index;
//! let ari = adjusted_rand_index(&[0, 0, 1, 1], &["a", "a", "b", "b"]).unwrap();
//! assert!((ari - 1.0).abs() < 1e-12);
//! ```

pub mod cluster_agreement;
pub mod metrics;
pub mod prediction;
