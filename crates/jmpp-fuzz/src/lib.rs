//! # jmpp-fuzz
//!
//! A seeded mutation fuzzer for jmpp's readers and settings formats that runs on stable Rust
//! (no nightly toolchain, no sanitiser runtime): [`mutation`] makes inputs from seeds in the
//! manner of AFL's havoc stage, [`targets`] runs each through what a `jmpp` command does with
//! it and checks its invariants, and [`driver`] runs a target for a time, catches panics,
//! saves every failing input and grows the corpus with inputs of a new outcome (a cheap
//! stand-in for coverage feedback). `jmpp-fuzz all --seconds 600` is the run docs/FUZZING.md
//! reports; `.ci/run` runs every target for a few seconds.

pub mod driver;
pub mod mutation;
pub mod targets;
