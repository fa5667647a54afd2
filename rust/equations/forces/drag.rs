//! Aerodynamic forces (Eqs. 50-71, corrected per docs/conventions.md §9). Wind = velocity
//! relative to the rotating atmosphere, `v_w = v − Ω_pl × R` (Eq. 51); p
//! components, SI (N, m/s, kg/m³).
//!
//! * Sphere (Eq. 52): `F = −½ ρ C_D S |v_w| v_w`.
//! * Newtonian plate (Eqs. 55-57, C_D = 4 at normal incidence):
//!   `F = −2 ρ A (v_w·n)|v_w·n| n`.
//! * Rod (Eqs. 58-71): along the rod the wind is `D1 + D2 ξ` and the density
//!   `K e^{−a ξ}`, ξ ∈ [0, y] (exponential; a table's is that layer by
//!   layer); the generalized force is
//!   `Q_j += c [D1·J1_j M0 + (D1·J2_j + D2·J1_j) M1 + D2·J2_j M2]`,
//!   `c = −½ C_D d |v_ref × b|`, with `M_n = ∫_0^y ξ^n rho dξ` (= K I_n,
//!   `I_n = ∫_0^y ξ^n e^{−aξ} dξ`, for the exponential).

use crate::geometry::kinematics::V3;

/// Sphere drag force.
#[inline]
pub fn sphere(rho: f64, cd: f64, area: f64, wind: &V3) -> V3 {
    wind * (-0.5 * rho * cd * area * wind.norm())
}

/// Newtonian flat-plate force; `n` is the unit normal (p components).
#[inline]
pub fn plate(rho: f64, area: f64, n: &V3, wind: &V3) -> V3 {
    let vn = wind.dot(n);
    n * (-2.0 * rho * area * vn * vn.abs())
}

/// `[I0, I1, I2]` with `I_n = ∫_0^y ξ^n e^{−aξ} dξ` (Eq. 71).
///
/// Closed forms for `|a y| >= 1`:
/// `I0 = (1 − E)/a, I1 = (1 − E(1+z))/a², I2 = (2 − E(2+2z+z²))/a³`, z = a y,
/// E = e^{−z}; for `|z| < 1`, where they cancel catastrophically (a = 0 for
/// a horizontal rod), the series `I_n = y^{n+1} Σ_k (−z)^k / (k! (n+k+1))`,
/// summed over k = 0..=19 (Horner's rule in w⁴ on the four residue classes
/// of k mod 4, w = −z) with the coefficients
/// `1 / (k! (n+k+1))` tabulated ([`SERIES`]): the first omitted term is below
/// `1/20! ≈ 4e-19` of the leading one. No division in the loop (the rod
/// of a near-vertical tether is on this branch whenever its length is below
/// one scale height, i.e. on every call at Mars with 3 rods or more).
#[inline]
pub fn rod_integrals(a: f64, y: f64) -> [f64; 3] {
    let z = a * y;
    if z.abs() < 1.0 {
        // Σ_k c_k w^k = P0(w⁴) + w P1(w⁴) + w² (P2(w⁴) + w P3(w⁴)), P_r holding
        // the terms k ≡ r (mod 4): twelve independent 5-step Horner chains
        // instead of three 20-step ones (the chain latency was the cost).
        let w = -z;
        let w2 = w * w;
        let w4 = w2 * w2;
        let mut acc = [[0.0f64; 4]; 3];
        for m in (0..SERIES_TERMS / 4).rev() {
            for (i, a) in acc.iter_mut().enumerate() {
                for (r, ar) in a.iter_mut().enumerate() {
                    *ar = *ar * w4 + SERIES[4 * m + r][i];
                }
            }
        }
        let s = acc.map(|a| (a[0] + w * a[1]) + w2 * (a[2] + w * a[3]));
        let y2 = y * y;
        [y * s[0], y2 * s[1], y2 * y * s[2]]
    } else {
        let e = (-z).exp();
        let a2 = a * a;
        [(1.0 - e) / a, (1.0 - e * (1.0 + z)) / a2, (2.0 - e * (2.0 + 2.0 * z + z * z)) / (a2 * a)]
    }
}

/// Terms of the series branch of [`rod_integrals`] (a multiple of 4).
const SERIES_TERMS: usize = 20;

/// `SERIES[k][n] = 1 / (k! (n + k + 1))`, k = 0..SERIES_TERMS.
const SERIES: [[f64; 3]; SERIES_TERMS] = series_coefficients();

const fn series_coefficients() -> [[f64; 3]; SERIES_TERMS] {
    let mut c = [[0.0; 3]; SERIES_TERMS];
    let mut fact = 1.0; // k!, exact in f64 up to 22!
    let mut k = 0;
    while k < SERIES_TERMS {
        if k > 0 {
            fact *= k as f64;
        }
        let mut n = 0;
        while n < 3 {
            c[k][n] = 1.0 / (fact * (n + k + 1) as f64);
            n += 1;
        }
        k += 1;
    }
    c
}

/// Rod drag as two conjugate vectors: `Q_j += F1·J1_j + F2·J2_j`, where J1
/// are the partials of the rod's base B1 and J2 those of its axis b.
///
/// `d1`, `d2`: wind at the base and its rate along the rod; `moments`:
/// `[∫_0^y ξ^n rho dξ]`, n = 0..2, the density along the rod weighted by
/// ξ^n (`equations::atmosphere::rod_moments`: K I_n for the exponential
/// model, summed layer by layer for a table); `b`: rod axis; `cd`, `diam`,
/// `y`: drag coefficient, diameter and length.
#[inline]
pub fn rod(d1: &V3, d2: &V3, b: &V3, moments: &[f64; 3], cd: f64, diam: f64, y: f64) -> (V3, V3) {
    let vref = d1 + d2 * (0.5 * y);
    let c = -0.5 * cd * diam * vref.cross(b).norm();
    let [i0, i1, i2] = *moments;
    ((d1 * i0 + d2 * i1) * c, (d1 * i1 + d2 * i2) * c)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Composite Simpson of ξ^n e^{−aξ} on [0, y].
    fn simpson(n: i32, a: f64, y: f64, m: usize) -> f64 {
        let h = y / m as f64;
        let f = |x: f64| x.powi(n) * (-a * x).exp();
        let mut s = f(0.0) + f(y);
        for i in 1..m {
            let x = i as f64 * h;
            s += if i % 2 == 1 { 4.0 * f(x) } else { 2.0 * f(x) };
        }
        s * h / 3.0
    }

    #[test]
    fn integrals_match_quadrature_on_both_sides_of_the_switch() {
        let y = 1.7;
        for &z in &[0.0, 1e-8, -1e-8, 0.3, -0.7, 0.999_999, 1.0, 1.000_001, -0.999_999, -1.000_001, 3.0, -2.5, 25.0] {
            let a = z / y;
            let got = rod_integrals(a, y);
            for n in 0..3 {
                let want = simpson(n as i32, a, y, 20_000);
                let rel = (got[n] - want).abs() / want.abs();
                assert!(rel < 1e-12, "I{n} at z={z}: {} vs {want} (rel {rel:e})", got[n]);
            }
        }
        // a = 0 exactly: y^{n+1}/(n+1)
        let i = rod_integrals(0.0, 2.0);
        assert_eq!(i, [2.0, 2.0, 8.0 / 3.0]);
    }

    #[test]
    fn series_and_closed_form_agree_at_the_switch() {
        // just below |z| = 1 the closed form is still accurate to ~1e-15
        for &z in &[0.999_999_9, -0.999_999_9] {
            let (a, y) = (z / 3.0, 3.0);
            let s = rod_integrals(a, y);
            let e = (-z).exp();
            let c = [(1.0 - e) / a, (1.0 - e * (1.0 + z)) / (a * a), (2.0 - e * (2.0 + 2.0 * z + z * z)) / (a * a * a)];
            for n in 0..3 {
                assert!((s[n] - c[n]).abs() / c[n].abs() < 1e-13, "n={n} z={z}");
            }
        }
    }

    #[test]
    fn plate_force_is_along_the_normal_and_opposes_the_wind() {
        let n = V3::new(0.0, 0.6, 0.8);
        let w = V3::new(1.0, 2.0, -3.0);
        let f = plate(0.5, 2.0, &n, &w);
        assert!(f.cross(&n).norm() < 1e-14);
        assert!(f.dot(&w) < 0.0);
        let f2 = plate(0.5, 2.0, &(-n), &w);
        assert!((f - f2).norm() < 1e-14, "the plate force does not depend on the normal's sign");
    }
}
