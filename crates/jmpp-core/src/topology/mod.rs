//! Predicted network topology, the paper's purpose (its introduction and Fig. 1): from two
//! nodes' predictive position distributions, the probability that the radio link between them
//! is up at a horizon, under a link model.
//!
//! * [`link_model`]: when a link is up: within a range (a 3D disk), or with a received SNR
//!   above a threshold under log-distance path loss and log-normal shadowing.
//! * [`link_probability`]: `P(link up at t + h)` for positions `pᵢ ~ N(μᵢ, Σᵢ)` and
//!   `pⱼ ~ N(μⱼ, Σⱼ)`, **independent** (each node's prediction uses only its own track; two
//!   nodes that follow one another, a formation, break the assumption), so that the
//!   separation is `d ~ N(μᵢ − μⱼ, Σᵢ + Σⱼ)`; computed by quadrature, not by sampling.
//! * [`link_expiration`]: the link expiration time of Su, Lee & Gerla (2001), the classical
//!   baseline that ignores uncertainty and manoeuvres.
//! * [`link_lifetime`]: the residual lifetime of a link that is up, by sampling both nodes'
//!   trajectories from the motion model: survival, median and 90 % interval.
//! * [`motion_sampler`]: how those trajectories are drawn: the filter's one-step Gaussians, or
//!   the paper's motion model itself (a profile per trajectory, spike-and-slab pulses).
//! * [`neighbour_graph`]: every link of a snapshot at a horizon, degrees, components, and
//!   the probability that the graph is connected; [`forecast`]: each node's predictive
//!   position at a horizon.

pub mod forecast;
pub mod link_expiration;
pub mod link_lifetime;
pub mod link_model;
pub mod link_probability;
pub mod motion_sampler;
pub mod neighbour_graph;
