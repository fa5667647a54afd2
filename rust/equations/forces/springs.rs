//! Springs (Eq. 49) and dampers (Eq. 70) at the top of each rod, aligned
//! with the rod: the generalized force on the stretch x_i is `-T_i` (N).
//! Two laws (docs/conventions.md §1, [`Compression`]):
//!
//! ```text
//!   linear:  T = k x + c ẋ                                  (the paper's)
//!   slack:   T = k x + c ẋ   if x > 0 and k x + c ẋ > 0,   else 0
//! ```
//!
//! The slack law is continuous with a kink where the segment goes slack or
//! comes taut; [`taut_margin`] is the function whose zero crossings the
//! engines locate as events, so that no step spans a kink.

use crate::model::params::{Compression, Segment};

/// Tension (N) of a segment under `law`.
#[inline]
pub fn tension(s: &Segment, x: f64, xd: f64, law: Compression) -> f64 {
    let t = s.stiffness * x + s.damping * xd;
    match law {
        Compression::Linear => t,
        Compression::Slack => {
            if x > 0.0 && t > 0.0 {
                t
            } else {
                0.0
            }
        }
    }
}

/// Elastic energy (J): `½ k x²`, under the slack law only while `x > 0`.
#[inline]
pub fn potential(s: &Segment, x: f64, law: Compression) -> f64 {
    match law {
        Compression::Slack if x <= 0.0 => 0.0,
        _ => 0.5 * s.stiffness * x * x,
    }
}

/// Whether a segment can carry tension at all (k > 0 or c > 0); one that
/// cannot has no slack/taut transitions.
#[inline]
pub fn can_pull(s: &Segment) -> bool {
    s.stiffness > 0.0 || s.damping > 0.0
}

/// `min(κ x, k x + c ẋ)` (N), κ = k (or 1 N/m for a pure damper): positive
/// exactly where the slack law is taut (x > 0 and k x + c ẋ > 0), zero on
/// the kink, continuous. Its zero crossings are the slack ↔ taut transitions.
#[inline]
pub fn taut_margin(s: &Segment, x: f64, xd: f64) -> f64 {
    let kappa = if s.stiffness > 0.0 { s.stiffness } else { 1.0 };
    (kappa * x).min(s.stiffness * x + s.damping * xd)
}
