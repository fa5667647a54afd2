//! Inverse-square gravity (Eqs. 11-12, 41-48). The origin of p is the
//! planet's centre, so a p-frame position is the radius vector itself.
//! Force on a particle of mass m at R: `F = -μ m R/|R|³` (N); potential
//! `V = -μ m/|R|` (J).

use crate::geometry::kinematics::V3;

/// Gravity force on mass `m` at `r` (p components).
#[inline]
pub fn force(mu: f64, m: f64, r: &V3) -> V3 {
    let r2 = r.norm_squared();
    r * (-mu * m / (r2 * r2.sqrt()))
}

/// Gravitational potential energy of mass `m` at `r`.
#[inline]
pub fn potential(mu: f64, m: f64, r: &V3) -> f64 {
    -mu * m / r.norm()
}
