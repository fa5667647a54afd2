//! Linear algebra for `M q̈ = g`, a leaf of the crate (nalgebra and std only):
//! the dense in-place L D Lᵀ and the scaled condition number ([`ldlt`]), the
//! rank-3 update helpers the assembly writes M with ([`cols`]), and the O(N)
//! block elimination along the chain ([`chain_solve`]).
//!
//! Storage shared by all three: M is row-major n×n with its lower triangle
//! (`M[k][j]`, j <= k) meaningful.

pub mod chain_solve;
pub mod cols;
pub mod ldlt;

/// `r = g − M x` with M symmetric, its lower triangle stored row-major
/// (n×n): the residual of one step of iterative refinement.
pub fn residual(m: &[f64], n: usize, x: &[f64], g: &[f64], r: &mut [f64]) {
    r[..n].copy_from_slice(&g[..n]);
    for k in 0..n {
        let row = &m[k * n..k * n + k];
        let (xk, mut acc) = (x[k], m[k * n + k] * x[k]);
        for (j, &v) in row.iter().enumerate() {
            acc += v * x[j];
            r[j] -= v * xk;
        }
        r[k] -= acc;
    }
}
