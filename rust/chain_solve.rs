//! `M q̈ = g` in O(N): block elimination along the tether (no dense Cholesky).
//!
//! Split q into the 6 "border" coordinates (R_p, φ1, φ2, α_p1..3) and K = N+1
//! chain blocks of 3 (rod c: α_c1, α_c2, x_c; last: the orbiter's angles):
//!
//! ```text
//!       ┌ A   Bᵀ ┐   border (6)          C_ac = U_aᵀ V_c   (a < c)
//!   M = │        │                       C_cc = D_c
//!       └ B   C  ┘   chain (3K)
//! ```
//!
//! Every body after rod a sees rod a's coordinates through the same three
//! partial velocities U_a = [∂b_a/∂α_a1 L_a, ∂b_a/∂α_a2 L_a, b_a], so the
//! coupling of rods a < c is `Σ_{bodies b ≥ c} m_b U_aᵀ J_{b,c} = U_aᵀ V_c`
//! with `V_c = S_c U_c + m_c U_c^own` (S_c the mass beyond rod c, U_c^own the
//! partials of rod c's own c.m.; for the orbiter `V = m_o ∂(T_o r_o)/∂α_o`).
//! Rotations do not couple different blocks. C is therefore block
//! semiseparable and is eliminated from the orbiter inward, carrying one 3×3
//! accumulator (the articulated-body idea):
//!
//! ```text
//!   Π = 0;  for c = K-1 … 0:  D'_c = D_c − U_cᵀ Π U_c,  V'_c = V_c − Π U_c,
//!                              Π += V'_c D'_c⁻¹ V'_cᵀ
//! ```
//!
//! then the border is solved through its 6×6 Schur complement
//! `A − Bᵀ C⁻¹ B`. Cost O(N) (the dense path is O(N³)); the pivots are Schur
//! complements of the SPD M, hence SPD, and a failing one is reported as a
//! mass-matrix error like the dense path's.

use nalgebra::{Matrix3, SMatrix, SVector};

use crate::kinematics::M3;

/// Border size: R_p, φ1, φ2, α_p1, α_p2, α_p3.
pub const BORDER: usize = 6;
type R7 = SMatrix<f64, 3, 7>;
type M6 = SMatrix<f64, 6, 6>;
type V6 = SVector<f64, 6>;

/// Scratch for [`solve`], sized for K chain blocks. `gens[c] = (U_c, V_c)`
/// is filled by the assembly (U of the last block is unused).
#[derive(Debug, Clone)]
pub struct ChainWork {
    pub gens: Vec<(M3, M3)>,
    dinv: Vec<M3>,
    vp: Vec<M3>,
    z: Vec<R7>,
}

impl ChainWork {
    pub fn new(n_rods: usize) -> Self {
        let k = n_rods + 1;
        ChainWork {
            gens: vec![(M3::zeros(), M3::zeros()); k],
            dinv: vec![M3::zeros(); k],
            vp: vec![M3::zeros(); k],
            z: vec![R7::zeros(); k],
        }
    }
}

#[inline]
fn block3(m: &[f64], n: usize, r: usize, c: usize) -> M3 {
    // rows r.., cols c.. of the lower-triangle store, r >= c + 3 or r == c
    let get = |i: usize, j: usize| if i >= j { m[i * n + j] } else { m[j * n + i] };
    Matrix3::from_fn(|i, j| get(r + i, c + j))
}

/// Inverse of a symmetric 3×3 through its Cholesky factor; `None` if it is
/// not positive definite (pivot test as in the dense path: each pivot must
/// exceed 1e-14 of its diagonal entry).
fn spd_inverse(d: &M3) -> Option<M3> {
    for k in 0..3 {
        if !(d[(k, k)] > 0.0) || !d[(k, k)].is_finite() {
            return None;
        }
    }
    let ch = d.cholesky()?;
    let l = ch.l();
    for k in 0..3 {
        if !(l[(k, k)] * l[(k, k)] > 1e-14 * d[(k, k)]) {
            return None;
        }
    }
    Some(ch.inverse())
}

/// Solve `M x = g` in place (`g` <- x). `m`: the row-major n×n lower
/// triangle of M (n = 6 + 3K); `cw.gens` must hold the generators of the
/// same state. On failure returns the index of a coordinate whose pivot
/// failed.
pub fn solve(m: &[f64], n: usize, cw: &mut ChainWork, g: &mut [f64]) -> Result<(), usize> {
    let k = cw.gens.len();
    debug_assert_eq!(n, BORDER + 3 * k);
    let start = |c: usize| BORDER + 3 * c;

    // ---- factor C from the outer end: D'_c, V'_c --------------------------
    let mut pi = M3::zeros();
    for c in (0..k).rev() {
        let s = start(c);
        let (u, v) = cw.gens[c];
        let (dp, vp) = if c + 1 < k {
            let piu = pi * u;
            (block3(m, n, s, s) - u.transpose() * piu, v - piu)
        } else {
            (block3(m, n, s, s), v)
        };
        let dinv = spd_inverse(&dp).ok_or(s)?;
        pi += vp * dinv * vp.transpose();
        cw.dinv[c] = dinv;
        cw.vp[c] = vp;
    }

    // ---- C⁻¹ [B | g_c] by elimination (outer end first), then back ---------
    let mut rho = R7::zeros();
    for c in (0..k).rev() {
        let s = start(c);
        let mut r = R7::zeros();
        for i in 0..3 {
            for j in 0..BORDER {
                r[(i, j)] = m[(s + i) * n + j];
            }
            r[(i, 6)] = g[s + i];
        }
        if c + 1 < k {
            r -= cw.gens[c].0.transpose() * rho;
        }
        rho += cw.vp[c] * (cw.dinv[c] * r);
        cw.z[c] = r; // r'_c
    }
    let mut sigma = R7::zeros();
    for c in 0..k {
        let zc = cw.dinv[c] * (cw.z[c] - cw.vp[c].transpose() * sigma);
        if c + 1 < k {
            sigma += cw.gens[c].0 * zc;
        }
        cw.z[c] = zc; // rows of C⁻¹B (cols 0..6) and C⁻¹g_c (col 6)
    }

    // ---- border: (A − Bᵀ C⁻¹ B) x0 = g0 − Bᵀ C⁻¹ g_c ------------------------
    let mut sch = M6::from_fn(|i, j| if i >= j { m[i * n + j] } else { m[j * n + i] });
    let mut r0 = V6::from_fn(|i, _| g[i]);
    for c in 0..k {
        let s = start(c);
        let bc = SMatrix::<f64, 3, 6>::from_fn(|i, j| m[(s + i) * n + j]);
        let zc = &cw.z[c];
        sch -= bc.transpose() * zc.fixed_columns::<6>(0);
        r0 -= bc.transpose() * zc.column(6);
    }
    let sch = 0.5 * (sch + sch.transpose());
    for i in 0..BORDER {
        if !(sch[(i, i)] > 1e-14 * m[i * n + i]) || !sch[(i, i)].is_finite() {
            return Err(i);
        }
    }
    let x0 = sch.cholesky().ok_or(0usize)?.solve(&r0);
    for i in 0..BORDER {
        g[i] = x0[i];
    }
    for c in 0..k {
        let s = start(c);
        let zc = &cw.z[c];
        let xc = zc.column(6) - zc.fixed_columns::<6>(0) * x0;
        for i in 0..3 {
            g[s + i] = xc[i];
        }
    }
    Ok(())
}
