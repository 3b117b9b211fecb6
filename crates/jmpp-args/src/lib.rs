//! # jmpp-args
//!
//! What every `jmpp` command shares on the command line, so that the product commands
//! (`jmpp-cli`) and the paper's experiments (`jmpp-paper`) parse and report alike without
//! depending on each other: the model and filter options ([`model::ModelArgs`]), the output
//! format ([`output::Format`]), output files and progress bars ([`output`]).

pub mod model;
pub mod output;
