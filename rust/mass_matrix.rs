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

/// In-place Cholesky `M = L Lᵀ` of the lower triangle of a row-major n×n
/// matrix. On failure returns the index of the failing pivot. A pivot must
/// exceed `1e-14` times its original diagonal entry.
pub fn cholesky_in_place(a: &mut [f64], n: usize) -> Result<(), usize> {
    for k in 0..n {
        let (head, tail) = a.split_at_mut(k * n);
        let rowk = &mut tail[..n];
        // off-diagonal entries of row k
        for j in 0..k {
            let rowj = &head[j * n..j * n + j + 1];
            let mut s = rowk[j];
            for i in 0..j {
                s -= rowk[i] * rowj[i];
            }
            rowk[j] = s / rowj[j];
        }
        let d0 = rowk[k];
        let mut d = d0;
        for i in 0..k {
            d -= rowk[i] * rowk[i];
        }
        if !(d > 1e-14 * d0) || !d.is_finite() {
            return Err(k);
        }
        rowk[k] = d.sqrt();
    }
    Ok(())
}

/// Solve `L Lᵀ x = b` in place (b <- x) with the factor from [`cholesky_in_place`].
pub fn cholesky_solve(l: &[f64], n: usize, b: &mut [f64]) {
    for k in 0..n {
        let row = &l[k * n..k * n + k];
        let mut s = b[k];
        for i in 0..k {
            s -= row[i] * b[i];
        }
        b[k] = s / l[k * n + k];
    }
    for k in (0..n).rev() {
        let mut s = b[k];
        for i in k + 1..n {
            s -= l[i * n + k] * b[i];
        }
        b[k] = s / l[k * n + k];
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
        cholesky_in_place(&mut a, n).unwrap();
        cholesky_solve(&a, n, &mut b);
        for i in 0..n {
            assert!((b[i] - x[i]).abs() < 1e-13);
        }
        let mut s = vec![1.0, 2.0, 2.0, 1.0];
        assert_eq!(cholesky_in_place(&mut s, 2), Err(1));
    }
}
