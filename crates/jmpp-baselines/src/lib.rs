//! # jmpp-baselines
//!
//! The comparison methods of the paper's Table 3, each done as its authors would recognise it:
//!
//! | module | method | paper's CSR |
//! |---|---|---|
//! | [`clustering`] | K-means (k-means++ seeding, Lloyd) and fuzzy c-means (Bezdek, m = 2) on the pooled per-step acceleration datapoints, a majority vote per trajectory, clusters mapped to labels by the best assignment | 0.38, 0.41 |
//! | [`mpo`] | movement-parameter profiles after Dodge, Weibel & Forootan (2009): speed, acceleration, turning angle and sinuosity, each summarised by mean, median, min, max, standard deviation and skewness, classified | 0.81 |
//! | [`gp`] | Gaussian-process hyper-parameters of the speed and heading series fitted by maximum marginal likelihood, classified | 0.80 |
//!
//! The supervised ones ([`mpo`], [`gp`]) classify with [`logistic::Logistic`] (multinomial
//! logistic regression on standardised features) trained on a separate simulated set, never on
//! the objects they are scored on. Pure computation, no I/O.
#![warn(missing_docs)]

pub mod assignment;
pub mod clustering;
pub mod gp;
pub mod logistic;
pub mod mpo;
pub mod nelder_mead;
