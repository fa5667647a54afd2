//! The solve of `M x = b` for a symmetric positive definite M by an
//! in-place dense L D Lᵀ factorization (Cholesky without the square roots),
//! and the condition number of M with its diagonal scaled to 1.
//!
//! Storage: row-major n×n; only the lower triangle (`M[k][j]`, j <= k) is
//! read.

/// `$body` with `$m` bound to `$n`, as a literal for the sizes of 1..=8 rods
/// (n = 12..=33) so that the inlined kernel has every loop bound at compile
/// time (N = 3: factor 438 vs 553 ns, solve 154 vs 178 ns), else as given.
macro_rules! by_size {
    ($n:expr, |$m:ident| $body:expr) => {
        match $n {
            12 => { let $m = 12; $body }
            15 => { let $m = 15; $body }
            18 => { let $m = 18; $body }
            21 => { let $m = 21; $body }
            24 => { let $m = 24; $body }
            27 => { let $m = 27; $body }
            30 => { let $m = 30; $body }
            33 => { let $m = 33; $body }
            other => { let $m = other; $body }
        }
    };
}

/// In-place `M = L D Lᵀ` (L unit lower triangular, D diagonal) from the
/// lower triangle of a row-major n×n matrix: no square roots, so the chain
/// of dependent operations from one pivot to the next is a divide, a
/// multiply and a subtract. On exit the strict lower triangle holds L, the
/// strict upper part of row k the unscaled column `D_k L_ik` (i > k), and
/// `inv_d` the reciprocal pivots `1 / D_k`. On failure returns the index of
/// the failing pivot: a pivot must exceed `1e-14` times its original
/// diagonal entry.
///
/// The lower triangle is first mirrored, then eliminated right-looking in
/// panels of [`PANEL`] rows: the panel's own rows by their pivots, then every
/// trailing row by all of the panel's at once, over the full (square)
/// trailing block. That is twice the multiply-adds of a triangle-only update
/// but every pass is a contiguous row of fixed length, so it vectorises; with
/// the panels unrolled for the sizes of [`by_size!`] every loop bound is a
/// constant (N = 3, n = 18: 295 vs 446 ns with the triangular update of
/// [`ldlt_triangle`], which larger n keep). Each entry still receives its
/// updates one at a time, pivot by pivot in increasing order, each a
/// multiply then a subtract (no fused multiply-add), so the AVX2 instance
/// chosen at run time gives the same bits as the baseline one.
pub fn ldlt_in_place(a: &mut [f64], n: usize, inv_d: &mut [f64]) -> Result<(), usize> {
    assert!(a.len() >= n * n && inv_d.len() >= n, "ldlt_in_place: buffers shorter than n");
    ldlt(a, n, inv_d, &mut [])
}

/// Solve `M x = b` (b <- x) from the lower triangle of M, factoring it in
/// place as [`ldlt_in_place`] does: the same factor, with the forward
/// substitution `b <- L⁻¹ b` carried along in the factorization's row
/// updates (independent scalar updates beside the vector work, instead of a
/// separate sweep whose steps wait on each other), then `x = L⁻ᵀ D⁻¹ b`.
/// N = 3: the rhs 1291 -> 1216 ns. On failure returns the failing pivot's index
/// and leaves `b` partly transformed.
pub fn ldlt_factor_solve(a: &mut [f64], n: usize, inv_d: &mut [f64], b: &mut [f64]) -> Result<(), usize> {
    assert!(a.len() >= n * n && inv_d.len() >= n && b.len() >= n, "ldlt_factor_solve: buffers shorter than n");
    ldlt(a, n, inv_d, &mut b[..n])
}

/// The factorization by size and CPU, and with a non-empty `b` the solve:
/// the square update (AVX2 instance when the CPU has it) up to
/// [`SQUARE_MAX`], the triangular one above (then [`ldlt_solve`] for `b`).
fn ldlt(a: &mut [f64], n: usize, inv_d: &mut [f64], b: &mut [f64]) -> Result<(), usize> {
    if n > SQUARE_MAX {
        ldlt_triangle(a, n, inv_d)?;
        if !b.is_empty() {
            ldlt_solve(a, n, inv_d, b);
        }
        return Ok(());
    }
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has the feature the function is compiled for.
        #[allow(unsafe_code)]
        return unsafe { ldlt_avx2(a, n, inv_d, b) };
    }
    by_size!(n, |m| ldlt_square(a, m, inv_d, b))
}

/// Largest n factored by the square update (the largest size of [`by_size!`]).
const SQUARE_MAX: usize = 33;

/// [`ldlt_square`] compiled with AVX2 (same operations, same bits).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn ldlt_avx2(a: &mut [f64], n: usize, inv_d: &mut [f64], b: &mut [f64]) -> Result<(), usize> {
    by_size!(n, |m| ldlt_square(a, m, inv_d, b))
}

/// The square-update factorization; with `b` non-empty, also the forward
/// substitution into it and then the rest of the solve (b <- M⁻¹ b).
#[inline(always)]
fn ldlt_square(a: &mut [f64], n: usize, inv_d: &mut [f64], b: &mut [f64]) -> Result<(), usize> {
    let a = &mut a[..n * n];
    let inv_d = &mut inv_d[..n];
    let with_b = !b.is_empty();
    for i in 0..n {
        inv_d[i] = a[i * n + i]; // the original diagonal, for the pivot test
        for j in 0..i {
            a[j * n + i] = a[i * n + j];
        }
    }
    let mut k0 = 0;
    // eleven panels written out (n <= 33, the sizes of by_size!): with n a
    // constant, each one's bounds are constants too; larger n loops
    macro_rules! panel {
        () => {
            if k0 < n {
                ldlt_panel(a, n, inv_d, b, k0)?;
                k0 += PANEL.min(n - k0);
            }
        };
    }
    panel!(); panel!(); panel!(); panel!(); panel!(); panel!();
    panel!(); panel!(); panel!(); panel!(); panel!();
    while k0 < n {
        ldlt_panel(a, n, inv_d, b, k0)?;
        k0 += PANEL.min(n - k0);
    }
    if with_b {
        let b = &mut b[..n];
        for (bk, d) in b.iter_mut().zip(inv_d.iter()) {
            *bk *= d;
        }
        back_substitute(a, n, b);
    }
    Ok(())
}

/// Pivot k of the elimination: its reciprocal, kept in `inv_d[k]` (which held
/// the original diagonal entry), or `Err(k)` unless it exceeds `1e-14` times
/// that entry.
#[inline(always)]
fn pivot(a: &[f64], n: usize, inv_d: &mut [f64], k: usize) -> Result<f64, usize> {
    let d = a[k * n + k];
    if !(d > 1e-14 * inv_d[k]) || !d.is_finite() {
        return Err(k);
    }
    let inv = 1.0 / d;
    inv_d[k] = inv;
    Ok(inv)
}

/// One panel of [`ldlt_square`]: rows `k0..k0 + kb` by their own pivots, then
/// the trailing rows by the whole panel. (Plain indexing: with n a constant
/// it compiles to tighter loops than the slice iterators, 283 vs 446 ns.)
#[inline(always)]
fn ldlt_panel(a: &mut [f64], n: usize, inv_d: &mut [f64], b: &mut [f64], k0: usize) -> Result<(), usize> {
    let kb = PANEL.min(n - k0);
    let with_b = !b.is_empty();
    for k in k0..k0 + kb {
        let inv = pivot(a, n, inv_d, k)?;
        for r in k + 1..k0 + kb {
            let l = a[k * n + r] * inv;
            a[r * n + k] = l;
            for j in k + 1..n {
                a[r * n + j] -= l * a[k * n + j];
            }
            if with_b {
                b[r] -= l * b[k];
            }
        }
    }
    let j0 = k0 + kb;
    if j0 == n {
        return Ok(());
    }
    // here kb == PANEL (a short panel is the last one)
    let (i0, i1, i2) = (inv_d[k0], inv_d[k0 + 1], inv_d[k0 + 2]);
    let (r0, r1, r2) = (k0 * n, (k0 + 1) * n, (k0 + 2) * n);
    for i in j0..n {
        let (l0, l1, l2) = (a[r0 + i] * i0, a[r1 + i] * i1, a[r2 + i] * i2);
        let ri = i * n;
        a[ri + k0] = l0;
        a[ri + k0 + 1] = l1;
        a[ri + k0 + 2] = l2;
        for j in j0..n {
            a[ri + j] = ((a[ri + j] - l0 * a[r0 + j]) - l1 * a[r1 + j]) - l2 * a[r2 + j];
        }
        if with_b {
            b[i] = ((b[i] - l0 * b[k0]) - l1 * b[k0 + 1]) - l2 * b[k0 + 2];
        }
    }
    Ok(())
}

/// [`ldlt_in_place`] above [`SQUARE_MAX`]: the same panels with the trailing
/// update over the lower triangle only (half the multiply-adds of the square
/// one, with rows of changing length; faster once n is not a constant: N = 10,
/// n = 39: 3.2 vs 5.5 µs). The rhs solves by the chain elimination there.
fn ldlt_triangle(a: &mut [f64], n: usize, inv_d: &mut [f64]) -> Result<(), usize> {
    let a = &mut a[..n * n];
    let inv_d = &mut inv_d[..n];
    for k in 0..n {
        inv_d[k] = a[k * n + k];
    }
    let mut k0 = 0;
    while k0 < n {
        let kb = PANEL.min(n - k0);
        for k in k0..k0 + kb {
            let inv = pivot(a, n, inv_d, k)?;
            for i in k + 1..n {
                let t = a[i * n + k];
                a[k * n + i] = t;
                a[i * n + k] = t * inv;
            }
            for kk in k + 1..k0 + kb {
                let t_kk = a[k * n + kk];
                for i in kk..n {
                    a[i * n + kk] -= a[i * n + k] * t_kk;
                }
            }
        }
        let j0 = k0 + kb;
        if j0 < n {
            // here kb == PANEL (a short panel is the last one)
            let (head, tail) = a.split_at_mut(j0 * n);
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
        }
        k0 += kb;
    }
    Ok(())
}

/// Solve `L D Lᵀ x = b` in place (b <- x) with the factor from
/// [`ldlt_in_place`]. Forward: `w = D⁻¹ L⁻¹ b` by the unscaled columns (upper
/// part of row k), `w_k = b_k / D_k`, `b_i −= (D_k L_ik) w_k`; backward:
/// `Lᵀ x = w` by the rows of L. Both sweeps are axpy-form (independent
/// updates, no reduction chains).
pub fn ldlt_solve(f: &[f64], n: usize, inv_d: &[f64], b: &mut [f64]) {
    by_size!(n, |m| ldlt_solve_sized(f, m, inv_d, b))
}

#[inline(always)]
fn ldlt_solve_sized(f: &[f64], n: usize, inv_d: &[f64], b: &mut [f64]) {
    let f = &f[..n * n];
    let inv_d = &inv_d[..n];
    let b = &mut b[..n];
    for k in 0..n {
        let bk = b[k];
        let wk = bk * inv_d[k];
        b[k] = wk;
        let col = &f[k * n + k + 1..(k + 1) * n];
        for (bi, t) in b[k + 1..].iter_mut().zip(col) {
            *bi -= t * wk;
        }
    }
    back_substitute(f, n, b);
}

/// `Lᵀ x = w` in place (b holds w on entry, x on exit) by the rows of L.
#[inline(always)]
fn back_substitute(f: &[f64], n: usize, b: &mut [f64]) {
    for k in (0..n).rev() {
        let xk = b[k];
        let row = &f[k * n..k * n + k];
        for (bi, l) in b[..k].iter_mut().zip(row) {
            *bi -= l * xk;
        }
    }
}

/// Rows per panel of [`ldlt_in_place`] (n = 9 + 3N is a multiple; the code
/// writes the trailing update for exactly 3).
const PANEL: usize = 3;

/// The 2-norm condition number of M (row-major n×n, symmetric) after
/// scaling its diagonal to 1, `S = D^-1/2 M D^-1/2`: `λmax(S) / λmin(S)`, or
/// infinity when S is not positive definite to working precision.
///
/// The diagonal scaling takes out the units: M mixes kg (R_p, x_i) with
/// kg m² (the angles, lever arms up to the planet radius), so the raw cond(M)
/// of the Mars preset is 4e15 at N = 3 and 2e16 at N = 10 (near or past
/// 1/eps) although its L D Lᵀ solve is accurate; the L D Lᵀ solve is
/// invariant under such a scaling, and S is within a factor n of the best
/// diagonal scaling (van der Sluis 1969), so cond(S) is what bounds the
/// relative error of q̈ (about cond(S) eps). Values: the Mars preset 1.3e3
/// (N = 3) to 2e6 (N = 100); a 430 t orbiter on the Mars tether 8e7 (N = 30).
/// Cost: one symmetric eigenvalue decomposition (O(n³); ~10 µs at N = 3).
pub fn scaled_condition(m: &[f64], n: usize) -> f64 {
    let d: Vec<f64> = (0..n).map(|k| m[k * n + k]).collect();
    if d.iter().any(|&v| !(v > 0.0 && v.is_finite())) {
        return f64::INFINITY;
    }
    let r: Vec<f64> = d.iter().map(|v| 1.0 / v.sqrt()).collect();
    let s = nalgebra::DMatrix::from_fn(n, n, |i, j| m[i * n + j] * r[i] * r[j]);
    let ev = s.symmetric_eigenvalues();
    let (lo, hi) = ev.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
    if lo > 0.0 && hi.is_finite() {
        hi / lo
    } else {
        f64::INFINITY
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scaled_condition_is_that_of_the_unit_diagonal_matrix() {
        // diag(1e10, 1) [[1, c], [c, 1]] diag(1e10, 1) scaled back to
        // [[1, c], [c, 1]]: eigenvalues 1 ± c, so cond = (1 + c) / (1 - c)
        let (c, a) = (0.6, 1e10);
        let m = [a * a, a * c, a * c, 1.0];
        let k = scaled_condition(&m, 2);
        assert!((k - 1.6 / 0.4).abs() < 1e-12, "{k}");
        // singular (c = 1) and indefinite (c > 1) matrices: infinite
        assert!(scaled_condition(&[1.0, 1.0, 1.0, 1.0], 2) >= 1.0 / f64::EPSILON);
        assert_eq!(scaled_condition(&[1.0, 2.0, 2.0, 1.0], 2), f64::INFINITY);
        assert_eq!(scaled_condition(&[0.0, 0.0, 0.0, 1.0], 2), f64::INFINITY);
    }

    #[test]
    fn ldlt_solves_a_spd_system() {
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
        ldlt_in_place(&mut a, n, &mut inv).unwrap();
        ldlt_solve(&a, n, &inv, &mut b);
        for i in 0..n {
            assert!((b[i] - x[i]).abs() < 1e-13);
        }
        let mut s = vec![1.0, 2.0, 2.0, 1.0];
        assert_eq!(ldlt_in_place(&mut s, 2, &mut [0.0; 2]), Err(1));
    }

    /// A badly scaled SPD test matrix (a Gram matrix plus the identity, rows
    /// and columns scaled over 8 decades, like q's mix of m, rad and R_p),
    /// full storage, and b = M x for a known x.
    fn scaled_spd(n: usize) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let g = |i: usize, k: usize| ((i * 7 + k * 13) as f64 * 0.37).sin();
        let sc = |i: usize| 10f64.powi(2 * (i % 5) as i32);
        let mut m = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                let dot: f64 = (0..n).map(|k| g(i, k) * g(j, k)).sum();
                m[i * n + j] = (dot + if i == j { 1.0 } else { 0.0 }) * sc(i) * sc(j);
            }
        }
        let x: Vec<f64> = (0..n).map(|i| if i % 2 == 0 { 1.0 + i as f64 } else { -0.5 - i as f64 } / sc(i)).collect();
        let b = (0..n).map(|i| (0..n).map(|j| m[i * n + j] * x[j]).sum()).collect();
        (m, x, b)
    }

    fn factor_solve(f: fn(&mut [f64], usize, &mut [f64]) -> Result<(), usize>, m: &[f64], n: usize, b: &[f64]) -> Vec<f64> {
        let mut a = m.to_vec();
        for i in 0..n {
            for j in i + 1..n {
                a[i * n + j] = f64::NAN; // the upper input must not be read
            }
        }
        let mut inv = vec![0.0; n];
        f(&mut a, n, &mut inv).unwrap();
        let mut x = b.to_vec();
        ldlt_solve(&a, n, &inv, &mut x);
        x
    }

    #[test]
    fn ldlt_square_triangle_and_avx2_instances_agree() {
        // sizes of the square update (constant and not), and of the triangle
        for n in [2, 5, 12, 18, 24, 33, 36, 39] {
            let (m, x, b) = scaled_spd(n);
            let got = factor_solve(ldlt_in_place, &m, n, &b);
            // the solution against the known x, in the norm of M: backward
            // stable means ‖M(x̂ − x)‖ ≲ n ε ‖M‖ ‖x̂‖, checked through b
            let res: f64 = (0..n).map(|i| {
                let mx: f64 = (0..n).map(|j| m[i * n + j] * got[j]).sum();
                ((mx - b[i]) / (0..n).map(|j| (m[i * n + j] * got[j]).abs()).sum::<f64>()).abs()
            }).fold(0.0, f64::max);
            assert!(res < 1e-13, "n = {n}: relative residual {res:e}");
            let tri = factor_solve(ldlt_triangle, &m, n, &b);
            let sq = factor_solve(|a, n, d| by_size!(n, |k| ldlt_square(a, k, d, &mut [])), &m, n, &b);
            for i in 0..n {
                let scale = x[i].abs();
                // G Gᵀ + I has condition ~1e3 (the scaling does not matter to LDLᵀ)
                assert!((tri[i] - sq[i]).abs() / scale < 1e-11, "n = {n}, x[{i}]: {} vs {}", tri[i], sq[i]);
            }
            // the solve carried along in the factorization: the same x to rounding
            let mut a = m.clone();
            let (mut inv, mut fused) = (vec![0.0; n], b.clone());
            ldlt_factor_solve(&mut a, n, &mut inv, &mut fused).unwrap();
            for i in 0..n {
                assert!((fused[i] - got[i]).abs() / x[i].abs() < 1e-11, "n = {n}, fused x[{i}]: {} vs {}", fused[i], got[i]);
            }
            let plain = |b: &[f64]| {
                let (mut a, mut inv, mut x) = (m.clone(), vec![0.0; n], b.to_vec());
                by_size!(n, |k| ldlt_square(&mut a, k, &mut inv, &mut x)).unwrap();
                x
            };
            if n <= SQUARE_MAX {
                assert_eq!(plain(&b), fused, "n = {n}: ldlt_factor_solve is the square kernel with b");
            }
            #[cfg(target_arch = "x86_64")]
            if n <= SQUARE_MAX && std::is_x86_feature_detected!("avx2") {
                #[allow(unsafe_code)]
                let avx = factor_solve(|a, n, d| unsafe { ldlt_avx2(a, n, d, &mut []) }, &m, n, &b);
                assert_eq!(avx, sq, "n = {n}: the AVX2 instance must give the same bits");
                let mut a = m.clone();
                let (mut inv, mut avx_b) = (vec![0.0; n], b.clone());
                #[allow(unsafe_code)]
                unsafe { ldlt_avx2(&mut a, n, &mut inv, &mut avx_b) }.unwrap();
                assert_eq!(avx_b, plain(&b), "n = {n}: the AVX2 fused solve must give the same bits");
            }
        }
    }
}

