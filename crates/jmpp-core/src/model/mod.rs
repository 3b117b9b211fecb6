//! The model of the paper's section III: the linear state-space model of eq. (1)
//! ([`linear`]), the hierarchical spike-and-slab input of eqs. (3)–(4) with its motion profiles
//! Θ and class hyper-parameters Ψ ([`mobility`]), the observation type every source produces
//! ([`observation`]), and WGS-84 geodesy for geodetic input ([`geodesy`]).
//!
//! ```
//! use jmpp_core::model::linear::LinearModel;
//! let model = LinearModel::paper(10.0);
//! assert_eq!(model.initiation.velocity_variance, 1.0e4);
//! ```

pub mod geodesy;
pub mod linear;
pub mod mobility;
pub mod observation;
