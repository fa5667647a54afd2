//! Generalized forces (Eqs. 41-71).
pub mod drag;
pub mod gravity;
pub mod springs;
