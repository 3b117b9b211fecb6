//! **Step 4** of the paper's section IV: classes learned without labels, and new classes
//! recognised as they appear.
//!
//! * [`batch`]: classes of recorded tracks from their rate-invariant profiles, and the
//!   nearest-centre classification by a saved library (`jmpp profile --discover`);
//! * [`recognizer`]: the [`recognizer::ClassRecognizer`] trait that the online recognizers share;
//! * [`recognition`]: re-clustering of profiles with a cluster-count criterion (BIC, or the
//!   paper's), stable class ids, births and deaths;
//! * [`class_mixture`]: classes as a mixture of the paper's class priors over each object's
//!   grid likelihood, fitted by EM, births by a likelihood-ratio test;
//! * [`novelty_test`]: the likelihood-ratio test for a new class with every prior known;
//! * [`mode_merging`]: classes as modes, the Gaussian components of one density peak joined;
//! * [`hyper_fit`]: maximum-likelihood refit of a class's Ψ_c;
//! * [`mean_prior_fit`]: a class's whole channel prior, μ_c and n included, by marginal
//!   likelihood of its members' mean-aware grid likelihoods, and whether the data identify it.
//!
//! ```
//! use jmpp_core::discover::recognition::{choose_clusters, Criterion};
//! let points: Vec<Vec<f64>> = (0..40)
//!     .map(|i| vec![if i < 20 { 0.0 } else { 10.0 } + (i % 5) as f64 * 0.1, (i % 7) as f64 * 0.1])
//!     .collect();
//! let clustering = choose_clusters(&points, 1..=4, Criterion::Bic, 1);
//! assert_eq!(clustering.centres.len(), 2);
//! ```

pub mod batch;
pub mod class_mixture;
pub mod hyper_fit;
pub mod mean_prior_fit;
pub mod mode_merging;
pub mod novelty_test;
pub mod recognition;
pub mod recognizer;
