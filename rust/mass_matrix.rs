//! The mass matrix `M = Σ_b m_b J_bᵀ J_b + W_bᵀ I^p_b W_b` (formulation.md §2)
//! and its solve by an in-place dense Cholesky factorization.
//!
//! Storage: row-major n×n; the assembly fills the lower triangle only
//! (`M[k][j]`, j <= k). Partial velocities are held structure-of-arrays
//! ([`Cols`]: the x, y, z components of the n columns) so the rank-3
//! updates vectorize.

use crate::error::ModelError;
use crate::kinematics::{M3, V3};
use crate::params::Params;
use crate::rhs::{assemble, Workspace};

/// n partial-velocity columns, structure-of-arrays.
#[derive(Debug, Clone)]
pub struct Cols {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub z: Vec<f64>,
}

impl Cols {
    pub fn new(n: usize) -> Self {
        Cols { x: vec![0.0; n], y: vec![0.0; n], z: vec![0.0; n] }
    }
    #[inline]
    pub fn get(&self, j: usize) -> V3 {
        V3::new(self.x[j], self.y[j], self.z[j])
    }
    #[inline]
    pub fn set(&mut self, j: usize, v: V3) {
        self.x[j] = v.x;
        self.y[j] = v.y;
        self.z[j] = v.z;
    }
    #[inline]
    pub fn add(&mut self, j: usize, v: V3) {
        self.x[j] += v.x;
        self.y[j] += v.y;
        self.z[j] += v.z;
    }
    /// Copy the first `c` columns of `other`.
    #[inline]
    pub fn copy_from(&mut self, other: &Cols, c: usize) {
        self.x[..c].copy_from_slice(&other.x[..c]);
        self.y[..c].copy_from_slice(&other.y[..c]);
        self.z[..c].copy_from_slice(&other.z[..c]);
    }
}

/// `M[k][j] += m J_k·J_j` for `j <= k < c` (lower triangle).
#[inline]
pub fn add_dense(mm: &mut [f64], n: usize, j: &Cols, c: usize, m: f64) {
    for k in 0..c {
        let (ax, ay, az) = (m * j.x[k], m * j.y[k], m * j.z[k]);
        let row = &mut mm[k * n..k * n + k + 1];
        let (jx, jy, jz) = (&j.x[..=k], &j.y[..=k], &j.z[..=k]);
        for i in 0..=k {
            row[i] += ax * jx[i] + ay * jy[i] + az * jz[i];
        }
    }
}

/// `g_j += J_j·P` for `j < c`.
#[inline]
pub fn add_dense_force(g: &mut [f64], j: &Cols, c: usize, p: &V3) {
    let (jx, jy, jz) = (&j.x[..c], &j.y[..c], &j.z[..c]);
    for i in 0..c {
        g[i] += jx[i] * p.x + jy[i] * p.y + jz[i] * p.z;
    }
}

/// `M += w (Cᵀ Δ + Δᵀ C)` (lower triangle) for dense C (columns `< c`) and
/// sparse Δ given as (column index, vector): the cross terms of
/// `(C + Δ)ᵀ (C + Δ)`. O(c) per sparse column. Call [`fold_upper`] after the
/// last update.
#[inline]
pub fn add_cross(mm: &mut [f64], n: usize, cm: &Cols, c: usize, d: &[(usize, V3)], w: f64) {
    let (cx, cy, cz) = (&cm.x[..c], &cm.y[..c], &cm.z[..c]);
    for &(l, ref v) in d {
        let (ax, ay, az) = (w * v.x, w * v.y, w * v.z);
        // j <= l: row l, contiguous
        let hi = l.min(c.saturating_sub(1));
        if c > 0 {
            let row = &mut mm[l * n..l * n + hi + 1];
            for j in 0..=hi {
                row[j] += ax * cx[j] + ay * cy[j] + az * cz[j];
            }
            if l < c {
                // the diagonal gets C_l·Δ_l twice
                mm[l * n + l] += ax * cx[l] + ay * cy[l] + az * cz[l];
            }
        }
        // j > l: entries (j, l) of the lower triangle, accumulated transposed in
        // the (otherwise empty) upper part of row l, which is contiguous;
        // [`fold_upper`] moves them down. Only the φ columns (l < 3) get here.
        debug_assert!(l < FOLD_ROWS || l + 1 >= c);
        if l + 1 < c {
            let row = &mut mm[l * n + l + 1..l * n + c];
            let (cx, cy, cz) = (&cx[l + 1..], &cy[l + 1..], &cz[l + 1..]);
            for j in 0..row.len() {
                row[j] += ax * cx[j] + ay * cy[j] + az * cz[j];
            }
        }
    }
}

/// Rows whose upper part [`add_cross`] may use as an accumulator.
pub const FOLD_ROWS: usize = 3;

/// Move the entries [`add_cross`] accumulated in the upper part of the first
/// [`FOLD_ROWS`] rows into the lower triangle, and clear them.
pub fn fold_upper(mm: &mut [f64], n: usize) {
    for l in 0..FOLD_ROWS.min(n) {
        for j in l + 1..n {
            let v = mm[l * n + j];
            mm[l * n + j] = 0.0;
            mm[j * n + l] += v;
        }
    }
}

/// `M += Wᵀ I W` for a sparse W given as (column index, vector), indices
/// distinct; lower triangle.
#[inline]
pub fn add_sparse(mm: &mut [f64], n: usize, w: &[(usize, V3)], ip: &M3) {
    for &(ia, ref wa) in w {
        let iwa = ip * wa;
        for &(ib, ref wb) in w {
            if ib <= ia {
                mm[ia * n + ib] += iwa.dot(wb);
            }
        }
    }
}

/// `M += m Wᵀ W` for a sparse W given as (column index, vector), indices
/// increasing; lower triangle. (`add_sparse` with `I = m 1`, without the
/// 3×3 products.)
#[inline]
pub fn add_gram(mm: &mut [f64], n: usize, w: &[(usize, V3)], m: f64) {
    for (a, &(ia, ref wa)) in w.iter().enumerate() {
        debug_assert!(a == 0 || w[a - 1].0 < ia, "add_gram: columns must increase");
        for &(ib, ref wb) in &w[..=a] {
            mm[ia * n + ib] += m * wa.dot(wb);
        }
    }
}

/// In-place Cholesky `M = L Lᵀ` from the lower triangle of a row-major n×n
/// matrix. Right-looking: after column k of L is formed it is also stored,
/// contiguously, in the (unused) upper part of row k, so the trailing update
/// is a contiguous axpy per row (vectorizes; no reduction chains). On exit
/// the lower triangle holds L and the strict upper triangle Lᵀ. On failure
/// returns the index of the failing pivot: a pivot must exceed `1e-14` times
/// its original diagonal entry. `diag` (length n) holds the original diagonal
/// during the factorization and the reciprocal pivots `1 / L_kk` on exit,
/// for [`cholesky_solve`] (a multiply, not a divide, on its critical path).
///
/// The sizes of 1..=8 rods (n = 12..=33) get their own instantiation, with n
/// a constant: same operations in the same order (bitwise the same factor),
/// loop bounds known to the compiler.
pub fn cholesky_in_place(a: &mut [f64], n: usize, diag: &mut [f64]) -> Result<(), usize> {
    assert!(a.len() >= n * n && diag.len() >= n, "cholesky_in_place: buffers shorter than n");
    match n {
        12 => cholesky_sized(a, 12, diag),
        15 => cholesky_sized(a, 15, diag),
        18 => cholesky_sized(a, 18, diag),
        21 => cholesky_sized(a, 21, diag),
        24 => cholesky_sized(a, 24, diag),
        27 => cholesky_sized(a, 27, diag),
        30 => cholesky_sized(a, 30, diag),
        33 => cholesky_sized(a, 33, diag),
        _ => cholesky_sized(a, n, diag),
    }
}

#[inline(always)]
fn cholesky_sized(a: &mut [f64], n: usize, diag: &mut [f64]) -> Result<(), usize> {
    let a = &mut a[..n * n];
    let diag = &mut diag[..n];
    for k in 0..n {
        diag[k] = a[k * n + k];
    }
    // Panels of PANEL columns: factor the panel column by column (each column
    // also updates the panel's later columns), then one fused rank-PANEL
    // update of the trailing rows. Every entry still receives its updates
    // one at a time in increasing k, as in the unblocked right-looking loop:
    // the same operations in the same order, a third of the passes over the
    // trailing matrix.
    let mut k0 = 0;
    while k0 < n {
        let kb = PANEL.min(n - k0);
        for k in k0..k0 + kb {
            let d = a[k * n + k];
            if !(d > 1e-14 * diag[k]) || !d.is_finite() {
                return Err(k);
            }
            let lkk = d.sqrt();
            a[k * n + k] = lkk;
            let inv = 1.0 / lkk;
            diag[k] = inv;
            for i in k + 1..n {
                let v = a[i * n + k] * inv;
                a[i * n + k] = v;
                a[k * n + i] = v;
            }
            for kk in k + 1..k0 + kb {
                let lkk_k = a[kk * n + k];
                for i in kk..n {
                    a[i * n + kk] -= a[i * n + k] * lkk_k;
                }
            }
        }
        let j0 = k0 + kb;
        if j0 < n {
            let (head, tail) = a.split_at_mut(j0 * n);
            if kb == PANEL {
                let c0 = &head[k0 * n + j0..(k0 + 1) * n];
                let c1 = &head[(k0 + 1) * n + j0..(k0 + 2) * n];
                let c2 = &head[(k0 + 2) * n + j0..(k0 + 3) * n];
                for (r, row) in tail.chunks_exact_mut(n).enumerate() {
                    let (l0, l1, l2) = (row[k0], row[k0 + 1], row[k0 + 2]);
                    let m = r + 1;
                    let it = row[j0..=j0 + r].iter_mut().zip(&c0[..m]).zip(&c1[..m]).zip(&c2[..m]);
                    for (((x, &y0), &y1), &y2) in it {
                        *x = ((*x - l0 * y0) - l1 * y1) - l2 * y2;
                    }
                }
            } else {
                for (r, row) in tail.chunks_exact_mut(n).enumerate() {
                    for k in k0..j0 {
                        let lik = row[k];
                        let src = &head[k * n + j0..k * n + j0 + r + 1];
                        for (x, y) in row[j0..=j0 + r].iter_mut().zip(src) {
                            *x -= lik * y;
                        }
                    }
                }
            }
        }
        k0 += kb;
    }
    Ok(())
}

/// Columns per panel of [`cholesky_in_place`] (n = 9 + 3N is a multiple).
const PANEL: usize = 3;

/// Solve `L Lᵀ x = b` in place (b <- x) with the factor and the reciprocal
/// pivots `inv_diag` from [`cholesky_in_place`].
///
/// Both sweeps are column (axpy) oriented: once x_k is known it is removed
/// from every later (forward) or earlier (backward) entry, so the inner
/// loops are independent updates instead of one long dependency chain. The
/// forward sweep uses Lᵀ (upper part of row k) and subtracts in the same
/// order as the dot-product form; the backward sweep uses row k of L.
pub fn cholesky_solve(l: &[f64], n: usize, inv_diag: &[f64], b: &mut [f64]) {
    match n {
        12 => solve_sized(l, 12, inv_diag, b),
        15 => solve_sized(l, 15, inv_diag, b),
        18 => solve_sized(l, 18, inv_diag, b),
        21 => solve_sized(l, 21, inv_diag, b),
        24 => solve_sized(l, 24, inv_diag, b),
        27 => solve_sized(l, 27, inv_diag, b),
        30 => solve_sized(l, 30, inv_diag, b),
        33 => solve_sized(l, 33, inv_diag, b),
        _ => solve_sized(l, n, inv_diag, b),
    }
}

#[inline(always)]
fn solve_sized(l: &[f64], n: usize, inv_diag: &[f64], b: &mut [f64]) {
    let l = &l[..n * n];
    let inv_diag = &inv_diag[..n];
    let b = &mut b[..n];
    for k in 0..n {
        let xk = b[k] * inv_diag[k];
        b[k] = xk;
        let col = &l[k * n + k + 1..(k + 1) * n];
        for (bi, v) in b[k + 1..].iter_mut().zip(col) {
            *bi -= v * xk;
        }
    }
    for k in (0..n).rev() {
        let xk = b[k] * inv_diag[k];
        b[k] = xk;
        let row = &l[k * n..k * n + k];
        for (bi, v) in b[..k].iter_mut().zip(row) {
            *bi -= v * xk;
        }
    }
}

/// The full (symmetric) mass matrix at (t, y), row-major into `out` (n×n).
pub fn mass_matrix_into(p: &Params, ws: &mut Workspace, t: f64, y: &[f64], out: &mut [f64]) -> Result<(), ModelError> {
    let n = p.n_coords();
    if out.len() != n * n {
        return Err(ModelError::Length { what: "mass matrix output", expected: n * n, got: out.len(), rule: "n*n" });
    }
    assemble(p, ws, t, y)?;
    for k in 0..n {
        for j in 0..=k {
            let v = ws.mass[k * n + j];
            out[k * n + j] = v;
            out[j * n + k] = v;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cholesky_solves_a_spd_system() {
        let n = 5;
        let mut a = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                a[i * n + j] = 1.0 / (1.0 + (i + j) as f64) + if i == j { 1.0 } else { 0.0 };
            }
        }
        let full = a.clone();
        let x: Vec<f64> = (0..n).map(|i| i as f64 - 1.5).collect();
        let mut b: Vec<f64> = (0..n).map(|i| (0..n).map(|j| full[i * n + j] * x[j]).sum()).collect();
        let mut inv = vec![0.0; n];
        cholesky_in_place(&mut a, n, &mut inv).unwrap();
        cholesky_solve(&a, n, &inv, &mut b);
        for i in 0..n {
            assert!((b[i] - x[i]).abs() < 1e-13);
        }
        let mut s = vec![1.0, 2.0, 2.0, 1.0];
        assert_eq!(cholesky_in_place(&mut s, 2, &mut [0.0; 2]), Err(1));
    }
}

#[cfg(test)]
mod timing {
    use super::*;
    use std::time::Instant;

    fn cholesky_naive(a: &mut [f64], n: usize) {
        for k in 0..n {
            let (head, tail) = a.split_at_mut(k * n);
            let rowk = &mut tail[..n];
            for j in 0..k {
                let rowj = &head[j * n..j * n + j + 1];
                let mut s = rowk[j];
                for i in 0..j {
                    s -= rowk[i] * rowj[i];
                }
                rowk[j] = s / rowj[j];
            }
            let mut d = rowk[k];
            for i in 0..k {
                d -= rowk[i] * rowk[i];
            }
            rowk[k] = d.sqrt();
        }
    }

    #[test]
    #[ignore]
    fn timing_cholesky() {
        let n = 39;
        let mut a0 = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                a0[i * n + j] = 1.0 / (1.0 + (i + j) as f64) + if i == j { 2.0 } else { 0.0 };
            }
        }
        let mut a = a0.clone();
        let (mut t1, mut t2) = (f64::MAX, f64::MAX);
        for _ in 0..30 {
            let t0 = Instant::now();
            for _ in 0..2000 {
                a.copy_from_slice(&a0);
                cholesky_naive(std::hint::black_box(&mut a), n);
            }
            t1 = t1.min(t0.elapsed().as_secs_f64() / 2000.0);
            let t0 = Instant::now();
            for _ in 0..2000 {
                a.copy_from_slice(&a0);
                cholesky_in_place(std::hint::black_box(&mut a), n, &mut [0.0; 39]).unwrap();
            }
            t2 = t2.min(t0.elapsed().as_secs_f64() / 2000.0);
        }
        eprintln!("cholesky n=39: naive {:.2} us, right-looking {:.2} us", t1 * 1e6, t2 * 1e6);
    }
}
