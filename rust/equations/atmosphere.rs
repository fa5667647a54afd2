//! Density of the exponential atmosphere (docs/conventions.md §4; section II of the paper
//! with the sign of the exponent restored, docs/conventions.md §9):
//!
//! `rho(r) = rho_ref exp(-(r - radius - h_ref) / H)`, r = distance from the
//! planet's centre (m), rho in kg/m³. No atmosphere = vacuum (rho = 0).

use crate::model::params::{Atmosphere, Params};

/// Density at distance `r` from the planet's centre.
#[inline]
pub fn density(atm: &Atmosphere, radius: f64, r: f64) -> f64 {
    atm.rho_ref * (-(r - radius - atm.h_ref) / atm.scale_height).exp()
}

/// Density at `r` for a parameter set (0 in vacuum).
#[inline]
pub fn density_of(p: &Params, r: f64) -> f64 {
    match &p.atmosphere {
        Some(a) => density(a, p.planet.radius, r),
        None => 0.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn one_scale_height_is_a_factor_e() {
        let a = Atmosphere { rho_ref: 2.0, h_ref: 10.0, scale_height: 5.0 };
        assert!((density(&a, 100.0, 110.0) - 2.0).abs() < 1e-15);
        assert!((density(&a, 100.0, 115.0) - 2.0 / std::f64::consts::E).abs() < 1e-15);
    }
}
