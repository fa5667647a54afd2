//! aerotether-core: the 3-D hinged-rod model of an elastic aerobraking tether
//! (Biswell, Puig-Suari, Longuski, Tragesser, J. Guidance Control Dyn. 1998).
//!
//! A chain of N rigid rods joined by spring-dampers holds a rigid-body probe
//! (bottom) and a rigid-body orbiter (top); inverse-square gravity, linear
//! springs and dampers, and drag in a rotating exponential atmosphere.
//! Frames, state layout and equations: `docs/conventions.md` and
//! `docs/formulation.md`. All quantities are SI (m, kg, s, rad).
//!
//! The modules are layered; each uses only those listed before it
//! (`linalg` uses none of the crate):
//!
//! ```text
//!   model       parameters, the state layout, ModelError
//!   geometry    rotations, kinematics of the chain, the straight initial state
//!   linalg      dense L D Lᵀ, rank-3 update helpers, the O(N) chain solve
//!   equations   M q̈ = Q − h (the paper's Eq. 14 in Kane's form), energy,
//!               failure diagnostics
//!   ode         a generic DOP853 with events (scipy's solve_ivp algorithm)
//!   flight      the model in the solver: tether events, extrema, start
//!               checks, the parallel batch, cancellation
//!   bindings    the `aerotether._core` extension (feature "python")
//! ```

pub mod model;
pub mod geometry;
pub mod linalg;
pub mod equations;
pub mod ode;
pub mod flight;

#[cfg(feature = "python")]
mod bindings;

#[cfg(test)]
pub(crate) mod alloc_count;
