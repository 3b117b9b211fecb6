//! Prediction with what Steps 2–3 learned: the class-aware time update, the mixture
//! predictor over a class's profiles and the filter-bank class likelihood ([`class_aware`]).
//! The class-blind k-step predictor is [`crate::filter::tracking::predict_ahead`].
//!
//! ```
//! use jmpp_core::predict::class_aware::InputMoments;
//! let quiet = InputMoments::default();
//! assert_eq!(quiet.speed, [0.0, 0.0]);
//! ```

pub mod class_aware;
