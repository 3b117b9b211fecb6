//! # jmpp-serve
//!
//! The live map and HTTP API of `jmpp live --http`, and the static map of `jmpp map`:
//!
//! * [`view`]: the live view the documents are rendered from, kept from the engine's events
//!   (pure: no I/O, no clock);
//! * [`event_hub`]: the event stream's bounded replay buffer and per-client queues;
//! * [`json_text`]: JSON written by hand for `aircraft.json`, the one hot document;
//! * [`metrics`]: the Prometheus exposition;
//! * [`server`]: the endpoints, on axum and tokio in a thread of their own;
//! * [`report`]: the map page as one self-contained file, with a view's data inside.
//!
//! ```no_run
//! use jmpp_serve::server::{Server, ServerSettings};
//! use jmpp_serve::view::{LiveView, ViewSettings};
//! let view = LiveView::new(ViewSettings::default(), vec!["feed".into()], None, Vec::new());
//! let server = Server::start(ServerSettings::at("127.0.0.1:0".parse().unwrap()), view).unwrap();
//! println!("serving http://{}/", server.address());
//! // For each batch of engine events: server.publish(&events, &engine.stats(), Some(arrived));
//! server.stop();
//! ```
#![warn(missing_docs)]

pub mod event_hub;
pub mod json_text;
pub mod metrics;
pub mod report;
pub mod server;
pub mod view;
