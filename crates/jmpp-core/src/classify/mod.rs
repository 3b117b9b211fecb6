//! **Step 3** of the paper's section IV: the class of an object from its motion.
//!
//! * [`scorer`]: the [`scorer::ClassScorer`] trait, the class library, and the scorers: the
//!   paper's eqs. (7)–(8), the class-marginal likelihood, QDA;
//! * [`registry`]: the classifiers by name ([`registry::Method`]) and their training sets;
//! * [`recorded`]: Steps 1–3 on recorded tracks with a class library (`jmpp profile`);
//! * [`online`]: each track's class from its history so far as its segments close
//!   (`jmpp profile --online`);
//! * [`rate_aware`]: the class of a track at any observation rate, learned from simulated
//!   objects at that rate.
//!
//! ```
//! use jmpp_core::classify::scorer::{argmax, posterior};
//! let p = posterior(&[-3.0, -1.0, -2.0]);
//! assert_eq!(argmax(&p), 1);
//! ```

pub mod online;
pub mod rate_aware;
pub mod recorded;
pub mod registry;
pub mod scorer;
