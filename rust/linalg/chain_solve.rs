//! `M q̈ = g` in O(N): block elimination along the tether (no dense factorization).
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
//! with the border rows carried along in one 3×6 accumulator Ξ (see
//! [`factor`]); the border is then solved through its 6×6 Schur complement
//! `A − Bᵀ C⁻¹ B`, and the chain outward with one 3-vector. The factors are
//! kept, so a second right-hand side ([`solve_factored`]) costs only the
//! 3-vector passes: `rhs_into` uses that for one step of iterative
//! refinement (formulation.md §6). Cost O(N) (the dense path is O(N³)); the
//! pivots are Schur complements of the SPD M, hence SPD, and a failing one
//! is reported as a mass-matrix error like the dense path's.
//!
//! A chain with a free end (docs/conventions.md §3) has a 3-coordinate
//! border (R_f, φ1, φ2: no probe) or no orbiter block, its last block then
//! rod N's two angles. Both are solved as the 6-border, 3-wide case with
//! the missing coordinates padded as decoupled unit pivots (identity rows
//! of M, zero right-hand side): the padded system's solution is the real
//! one with zeros at the pads, and the pads are never read or written.

use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

type M3 = Matrix3<f64>;

/// Border size: R_p, φ1, φ2, α_p1, α_p2, α_p3.
pub const BORDER: usize = 6;
type B3 = SMatrix<f64, 3, BORDER>;
type M6 = SMatrix<f64, 6, 6>;
type V6 = SVector<f64, 6>;
type V3 = Vector3<f64>;

/// Scratch and factors for [`factor`] / [`solve_factored`], sized for K
/// chain blocks. `gens[c] = (U_c, V_c)` is filled by the assembly (U of the
/// last block is unused).
#[derive(Debug, Clone)]
pub struct ChainWork {
    pub gens: Vec<(M3, M3)>,
    /// Border coordinates present: 6, or 3 without a probe (the rest padded).
    bw: usize,
    /// Coordinates of the last block: 3, or 2 for rod N without an orbiter.
    last_w: usize,
    /// D'_c⁻¹.
    dinv: Vec<M3>,
    /// V'_c.
    vp: Vec<M3>,
    /// B'_c (3×6, the block's border columns after the inner eliminations).
    bp: Vec<B3>,
    /// D'_c⁻¹ B'_c.
    yb: Vec<B3>,
    /// Cholesky factor of the border's Schur complement.
    border: Option<nalgebra::Cholesky<f64, nalgebra::Const<BORDER>>>,
    /// Per-block 3-vectors of one right-hand side (D'⁻¹ g'_c).
    yg: Vec<V3>,
}

impl ChainWork {
    /// For a chain with both end bodies: N rod blocks and the orbiter's.
    pub fn new(n_rods: usize) -> Self {
        Self::with_shape(n_rods + 1, BORDER, 3)
    }

    /// For `k` chain blocks after a border of `border` coordinates (6, or 3
    /// for a chain without probe), the last block `last` wide (3, or 2 for
    /// rod N of a chain without orbiter; docs/conventions.md §3).
    pub fn with_shape(k: usize, border: usize, last: usize) -> Self {
        assert!(border <= BORDER && (2..=3).contains(&last), "ChainWork: bad shape {border}, {last}");
        ChainWork {
            bw: border,
            last_w: last,
            gens: vec![(M3::zeros(), M3::zeros()); k],
            dinv: vec![M3::zeros(); k],
            vp: vec![M3::zeros(); k],
            bp: vec![B3::zeros(); k],
            yb: vec![B3::zeros(); k],
            border: None,
            yg: vec![V3::zeros(); k],
        }
    }
}

#[inline]
fn block3(m: &[f64], n: usize, r: usize, c: usize) -> M3 {
    // rows r.., cols c.. of the lower-triangle store, r >= c + 3 or r == c
    let get = |i: usize, j: usize| if i >= j { m[i * n + j] } else { m[j * n + i] };
    Matrix3::from_fn(|i, j| get(r + i, c + j))
}

/// Inverse of a symmetric 3×3 (lower triangle read) through its Cholesky
/// factor, written out; `None` if it is not positive definite (pivot test
/// as in the dense path: each pivot must exceed 1e-14 of its diagonal entry).
#[inline]
fn spd_inverse(d: &M3) -> Option<M3> {
    let (d00, d11, d22) = (d[(0, 0)], d[(1, 1)], d[(2, 2)]);
    if !(d00 > 0.0 && d11 > 0.0 && d22 > 0.0) || !(d00.is_finite() && d11.is_finite() && d22.is_finite()) {
        return None;
    }
    let l00 = d00.sqrt();
    let (l10, l20) = (d[(1, 0)] / l00, d[(2, 0)] / l00);
    let t11 = d11 - l10 * l10;
    if !(t11 > 1e-14 * d11) {
        return None;
    }
    let l11 = t11.sqrt();
    let l21 = (d[(2, 1)] - l20 * l10) / l11;
    let t22 = d22 - l20 * l20 - l21 * l21;
    if !(t22 > 1e-14 * d22) {
        return None;
    }
    let l22 = t22.sqrt();
    // L⁻¹ (lower), then D⁻¹ = L⁻ᵀ L⁻¹
    let (i00, i11, i22) = (1.0 / l00, 1.0 / l11, 1.0 / l22);
    let i10 = -l10 * i00 * i11;
    let i21 = -l21 * i11 * i22;
    let i20 = -(l20 * i00 + l21 * i10) * i22;
    let a00 = i00 * i00 + i10 * i10 + i20 * i20;
    let a10 = i11 * i10 + i21 * i20;
    let a20 = i22 * i20;
    let a11 = i11 * i11 + i21 * i21;
    let a21 = i22 * i21;
    let a22 = i22 * i22;
    Some(Matrix3::new(a00, a10, a20, a10, a11, a21, a20, a21, a22))
}

/// Solve `M x = g` in place (`g` <- x): [`factor`] then [`solve_factored`].
pub fn solve(m: &[f64], n: usize, cw: &mut ChainWork, g: &mut [f64]) -> Result<(), usize> {
    factor(m, n, cw)?;
    solve_factored(cw, g);
    Ok(())
}

/// Factor M for [`solve_factored`]. `m`: the row-major n×n lower triangle
/// of M (n = 6 + 3K); only the border columns (0..6) and the diagonal chain
/// blocks are read, the off-diagonal chain blocks come from `cw.gens`, which
/// must hold the generators of the same state. On failure returns the index
/// of a coordinate whose pivot failed.
///
/// From the orbiter inward, with Π = Σ V'D'⁻¹V'ᵀ and Ξ = Σ V'D'⁻¹B' over
/// the blocks already eliminated:
///
/// ```text
///   D'_c = D_c − U_cᵀ Π U_c,   V'_c = V_c − Π U_c,   B'_c = B_c − U_cᵀ Ξ
///   Π += V'_c D'_c⁻¹ V'_cᵀ,    Ξ += V'_c D'_c⁻¹ B'_c
///   A −= B'_cᵀ D'_c⁻¹ B'_c                          (border Schur complement)
/// ```
pub fn factor(m: &[f64], n: usize, cw: &mut ChainWork) -> Result<(), usize> {
    let k = cw.gens.len();
    let (bw, last_w) = (cw.bw, cw.last_w);
    debug_assert_eq!(n, bw + 3 * k - (3 - last_w) * usize::from(k > 0));
    let start = |c: usize| bw + 3 * c;
    let width = |c: usize| if c + 1 == k { last_w } else { 3 };
    // the border, padded to 6 with unit pivots where a probe is absent
    let mut sch = M6::from_fn(|i, j| {
        if i < bw && j < bw {
            if i >= j { m[i * n + j] } else { m[j * n + i] }
        } else if i == j {
            1.0
        } else {
            0.0
        }
    });
    let mut pi = M3::zeros();
    let mut xi = B3::zeros();
    for c in (0..k).rev() {
        let s = start(c);
        let w = width(c);
        let (u, v) = cw.gens[c];
        let mut d = if w == 3 { block3(m, n, s, s) } else { block2_padded(m, n, s) };
        let mut b = B3::from_fn(|i, j| if i < w && j < bw { m[(s + i) * n + j] } else { 0.0 });
        let mut vp = v;
        if c + 1 < k {
            let piu = pi * u;
            let ut = u.transpose();
            d -= ut * piu;
            vp -= piu;
            b -= ut * xi;
        }
        let dinv = spd_inverse(&d).ok_or(s)?;
        let yb = dinv * b;
        if c > 0 {
            pi += vp * (dinv * vp.transpose());
            xi += vp * yb;
        }
        sch -= b.transpose() * yb;
        cw.dinv[c] = dinv;
        cw.vp[c] = vp;
        cw.bp[c] = b;
        cw.yb[c] = yb;
    }
    let sch = 0.5 * (sch + sch.transpose());
    for i in 0..bw {
        if !(sch[(i, i)] > 1e-14 * m[i * n + i]) || !sch[(i, i)].is_finite() {
            return Err(i);
        }
    }
    cw.border = Some(sch.cholesky().ok_or(0usize)?);
    Ok(())
}

/// The 2×2 block at (s, s) (rod N's angles without an orbiter) padded to
/// 3×3 with a decoupled unit pivot.
#[inline]
fn block2_padded(m: &[f64], n: usize, s: usize) -> M3 {
    let (a, b, c) = (m[s * n + s], m[(s + 1) * n + s], m[(s + 1) * n + s + 1]);
    Matrix3::new(a, b, 0.0, b, c, 0.0, 0.0, 0.0, 1.0)
}

/// Solve `M x = g` in place with the factors of [`factor`] (O(N), 3-vectors
/// and one 6×6 triangular pair): inward `g'_c = g_c − U_cᵀ ξ`,
/// `y_c = D'_c⁻¹ g'_c`, `ξ += V'_c y_c`, `g0 −= B'_cᵀ y_c`; the border
/// `x0`; outward with σ = Σ_{a<c} U_a x_a,
/// `x_c = y_c − D'_c⁻¹ B'_c x0 − D'_c⁻¹ V'_cᵀ σ`.
pub fn solve_factored(cw: &mut ChainWork, g: &mut [f64]) {
    let k = cw.gens.len();
    let (bw, last_w) = (cw.bw, cw.last_w);
    let start = |c: usize| bw + 3 * c;
    let width = |c: usize| if c + 1 == k { last_w } else { 3 };
    let mut r0 = V6::from_fn(|i, _| if i < bw { g[i] } else { 0.0 });
    let mut xi = V3::zeros();
    for c in (0..k).rev() {
        let s = start(c);
        let w = width(c);
        let mut gc = V3::new(g[s], g[s + 1], if w == 3 { g[s + 2] } else { 0.0 });
        if c + 1 < k {
            gc -= cw.gens[c].0.transpose() * xi;
        }
        let y = cw.dinv[c] * gc;
        if c > 0 {
            xi += cw.vp[c] * y;
        }
        r0 -= cw.bp[c].transpose() * y;
        cw.yg[c] = y;
    }
    let x0 = cw.border.as_ref().expect("factor() before solve_factored()").solve(&r0);
    g[..bw].copy_from_slice(&x0.as_slice()[..bw]);
    let mut sigma = V3::zeros();
    for c in 0..k {
        let s = start(c);
        let w = width(c);
        let mut xc = cw.yg[c] - cw.yb[c] * x0;
        if c > 0 {
            xc -= cw.dinv[c] * (cw.vp[c].transpose() * sigma);
        }
        if c + 1 < k {
            sigma += cw.gens[c].0 * xc;
        }
        g[s..s + w].copy_from_slice(&xc.as_slice()[..w]);
    }
}
