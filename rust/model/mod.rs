//! The model's data: validated parameters ([`params`]), the one state
//! layout ([`state`], docs/conventions.md §3) and the one error type
//! ([`error`]). Everything here is plain data and checks; no equations.

pub mod error;
pub mod params;
pub mod state;

pub use error::ModelError;
pub use params::Params;
