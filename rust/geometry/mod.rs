//! Geometry of the chain (docs/conventions.md §2, §7): rotation matrices
//! ([`dcm`]), positions, velocities and partial velocities in p components
//! ([`kinematics`]), and the straight initial state ([`initial`]). SI units.

pub mod dcm;
pub mod initial;
pub mod kinematics;
