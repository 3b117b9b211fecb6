//! Numerical building blocks shared by the stages: the Hungarian method ([`assignment`]),
//! seeded k-means++ ([`kmeans`]), log-sum-exp ([`log_sum_exp`]), medians ([`median`]),
//! chi-square quantiles ([`chi_square`]), covariance square roots ([`covariance_factor`]) and
//! the normal distribution function with its density ([`normal_distribution`]).
//!
//! ```
//! use jmpp_core::numeric::assignment::min_cost_assignment;
//! let a = min_cost_assignment(&[vec![1.0, 0.0], vec![0.0, 1.0]]);
//! assert_eq!(a, vec![1, 0]);
//! ```

pub mod assignment;
pub mod chi_square;
pub mod covariance_factor;
pub mod kmeans;
pub mod log_sum_exp;
pub mod median;
pub mod normal_distribution;
