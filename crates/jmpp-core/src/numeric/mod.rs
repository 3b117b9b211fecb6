//! Numerical building blocks shared by the stages: the Hungarian method ([`assignment`]) and
//! seeded k-means++ ([`kmeans`]).
//!
//! ```
//! use jmpp_core::numeric::assignment::min_cost_assignment;
//! let a = min_cost_assignment(&[vec![1.0, 0.0], vec![0.0, 1.0]]);
//! assert_eq!(a, vec![1, 0]);
//! ```

pub mod assignment;
pub mod kmeans;
