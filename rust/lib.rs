//! aerotether-core: the 3-D hinged-rod model of an elastic aerobraking tether
//! (Biswell, Puig-Suari, Longuski, Tragesser, J. Guidance Control Dyn. 1998).
//!
//! A chain of N rigid rods joined by spring-dampers holds a rigid-body probe
//! (bottom) and a rigid-body orbiter (top); inverse-square gravity, linear
//! springs and dampers, and drag in a rotating exponential atmosphere.
//! Frames, state layout and equations: `SPEC.md` and `docs/formulation.md`.
//! All quantities are SI (m, kg, s, rad).

pub mod atmosphere;
pub mod chain_solve;
pub mod dcm;
pub mod error;
pub mod forces;
pub mod initial;
pub mod integrate;
pub mod kinematics;
pub mod mass_matrix;
pub mod params;
pub mod rhs;
pub mod state;

#[cfg(feature = "python")]
mod bindings;

#[cfg(test)]
pub(crate) mod alloc_count;
