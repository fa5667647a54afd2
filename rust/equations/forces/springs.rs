//! Linear springs (Eq. 49) and dampers (Eq. 70) at the top of each rod,
//! aligned with the rod: generalized force on the stretch x_i is
//! `-(k_i x_i + c_i ẋ_i)` (N). Linear in both directions, no slack model.

use crate::model::params::Segment;

/// Tension `k x + c ẋ` (N).
#[inline]
pub fn tension(s: &Segment, x: f64, xd: f64) -> f64 {
    s.stiffness * x + s.damping * xd
}

/// Elastic energy `½ k x²` (J).
#[inline]
pub fn potential(s: &Segment, x: f64) -> f64 {
    0.5 * s.stiffness * x * x
}
