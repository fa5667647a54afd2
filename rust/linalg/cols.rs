//! Rank-3 updates of a symmetric matrix from partial-velocity columns: the
//! kernels the assembly writes `M = Σ_b m_b J_bᵀ J_b + W_bᵀ I^p_b W_b` and
//! `g += Jᵀ P` with (formulation.md §2). Linear algebra only: the columns are
//! 3-vectors, whatever they mean.
//!
//! Storage: M row-major n×n, lower triangle only (`M[k][j]`, j <= k). The
//! columns are held structure-of-arrays ([`Cols`]: the x, y, z components of
//! the n columns) so the rank-3 updates vectorize.

use nalgebra::{Matrix3, Vector3};

type V3 = Vector3<f64>;
type M3 = Matrix3<f64>;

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

/// `M += w (Cᵀ Δ + Δᵀ C)` (lower triangle): the cross terms of
/// `(C + Δ)ᵀ (C + Δ)` for dense C (columns `< c`) and the sparse Δ every body
/// after the probe has: columns 1, 2 (the φ columns) and c, c+1, c+2 (the
/// body's own block, right after the chain columns), given in that order in
/// `d`. One pass over the chain columns updates all five rows. Entries
/// (j, l) with j > l of the φ columns l = 1, 2 are accumulated transposed in
/// the (otherwise empty) upper part of row l, which is contiguous;
/// [`fold_upper`] moves them down after the last update. O(c).
#[inline]
pub fn add_cross_chain(mm: &mut [f64], n: usize, cm: &Cols, c: usize, d: &[V3; 5], w: f64) {
    assert!(c >= FOLD_ROWS && c + 3 <= n && mm.len() >= n * n, "add_cross_chain: bad block {c} of {n}");
    let [p1, p2, b0, b1, b2] = d.map(|v| (w * v.x, w * v.y, w * v.z));
    let (cx, cy, cz) = (&cm.x[..c], &cm.y[..c], &cm.z[..c]);
    let (top, rest) = mm.split_at_mut(c * n);
    let (r1, r2) = top[n..3 * n].split_at_mut(n);
    let (r1, r2) = (&mut r1[..c], &mut r2[..c]);
    let (s0, tail) = rest.split_at_mut(n);
    let (s1, s2) = tail.split_at_mut(n);
    let (s0, s1, s2) = (&mut s0[..c], &mut s1[..c], &mut s2[..c]);
    let dot = |a: (f64, f64, f64), x: f64, y: f64, z: f64| a.0 * x + a.1 * y + a.2 * z;
    for j in 0..c {
        let (x, y, z) = (cx[j], cy[j], cz[j]);
        r1[j] += dot(p1, x, y, z);
        r2[j] += dot(p2, x, y, z);
        s0[j] += dot(b0, x, y, z);
        s1[j] += dot(b1, x, y, z);
        s2[j] += dot(b2, x, y, z);
    }
    // the diagonal entries get C_l·Δ_l twice
    r1[1] += dot(p1, cx[1], cy[1], cz[1]);
    r2[2] += dot(p2, cx[2], cy[2], cz[2]);
}

/// [`add_cross_chain`] for a body with no third own column (weight 1): the
/// top rod of a chain without orbiter, whose block (α1, α2) ends q. `d`:
/// columns 1, 2, c, c+1.
#[inline]
pub fn add_cross_chain4(mm: &mut [f64], n: usize, cm: &Cols, c: usize, d: &[V3; 4]) {
    assert!(c >= FOLD_ROWS && c + 2 <= n && mm.len() >= n * n, "add_cross_chain4: bad block {c} of {n}");
    let [p1, p2, b0, b1] = d.map(|v| (v.x, v.y, v.z));
    let (cx, cy, cz) = (&cm.x[..c], &cm.y[..c], &cm.z[..c]);
    let (top, rest) = mm.split_at_mut(c * n);
    let (r1, r2) = top[n..3 * n].split_at_mut(n);
    let (r1, r2) = (&mut r1[..c], &mut r2[..c]);
    let (s0, s1) = rest.split_at_mut(n);
    let (s0, s1) = (&mut s0[..c], &mut s1[..c]);
    let dot = |a: (f64, f64, f64), x: f64, y: f64, z: f64| a.0 * x + a.1 * y + a.2 * z;
    for j in 0..c {
        let (x, y, z) = (cx[j], cy[j], cz[j]);
        r1[j] += dot(p1, x, y, z);
        r2[j] += dot(p2, x, y, z);
        s0[j] += dot(b0, x, y, z);
        s1[j] += dot(b1, x, y, z);
    }
    r1[1] += dot(p1, cx[1], cy[1], cz[1]);
    r2[2] += dot(p2, cx[2], cy[2], cz[2]);
}

/// Rows whose upper part [`add_cross_chain`] may use as an accumulator.
pub const FOLD_ROWS: usize = 3;

/// Move the entries [`add_cross_chain`] accumulated in the upper part of the first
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn add_cross_chain_is_the_cross_term_of_the_gram_matrix() {
        // M += w (CᵀΔ + ΔᵀC) computed densely, against the sparse pass + fold
        let (n, c) = (12, 6);
        let mut cm = Cols::new(n);
        let v = |k: usize| V3::new((k as f64 * 0.7).sin(), (k as f64 * 1.3).cos(), 0.1 * k as f64 - 0.4);
        for j in 0..c {
            cm.set(j, v(j));
        }
        let d = [v(20), v(21), v(22), v(23), v(24)];
        let cols = [1, 2, c, c + 1, c + 2];
        let w = 1.7;
        let mut got = vec![0.0; n * n];
        add_cross_chain(&mut got, n, &cm, c, &d, w);
        fold_upper(&mut got, n);
        let col = |k: usize, delta: bool| -> V3 {
            if delta {
                cols.iter().position(|&l| l == k).map_or(V3::zeros(), |i| d[i])
            } else if k < c {
                cm.get(k)
            } else {
                V3::zeros()
            }
        };
        for k in 0..n {
            for j in 0..=k {
                let want = w * (col(k, false).dot(&col(j, true)) + col(k, true).dot(&col(j, false)));
                assert!((got[k * n + j] - want).abs() < 1e-14, "({k},{j}): {} vs {want}", got[k * n + j]);
            }
            for j in k + 1..n {
                assert_eq!(got[k * n + j], 0.0, "upper ({k},{j}) left behind");
            }
        }
    }

}
