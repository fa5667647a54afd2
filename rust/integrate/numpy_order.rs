//! Linear combinations summed in the order numpy's BLAS sums them, so that
//! DOP853 reproduces scipy's steps bit for bit, not just to rounding.
//!
//! Why it matters: DOP853's error estimate `sum_j E5_j K_j` cancels the
//! stage derivatives down to ~1e-10 of their size at tight tolerances, so a
//! one-ulp change in one stage moves the error norm by ~1e-3 relative, the
//! next step size by ~1e-4, and from then on the step sequence drifts away
//! from scipy's (same step counts, different step times). scipy computes
//! every stage sum with `np.dot`, which numpy hands to OpenBLAS:
//!
//! * `np.dot(K[:s].T, a)` (stages, `B`, `E5`, `E3`): `dgemv_n` on the
//!   column-major n×s matrix whose columns are the stage rows;
//! * `np.dot(D, K)` (dense output): `dgemm` 4×16 · 16×n;
//! * `np.linalg.norm(x)` = `sqrt(x.dot(x))`: `ddot`.
//!
//! The orders below were established against numpy 2.4 / scipy-openblas
//! 0.3.31 (x86-64 `DYNAMIC_ARCH`, SkylakeX kernels) by comparing `np.dot` with
//! candidate orders computed in exact rational arithmetic over thousands of
//! random inputs (`fma(a, b, c)` is the correctly rounded `a*b + c`):
//!
//! gemv, `y_i = sum_j a_j x_ij`, n rows, s columns:
//!
//! ```text
//!   n >= 4, rows i < n - n%4 (SIMD kernel), columns in blocks of 4:
//!       y += fma(a3,x3, fma(a2,x2, fma(a0,x0, a1*x1)))
//!     then a 2-column block   y += fma(a0,x0, a1*x1)
//!     then a single column    y += a0*x0
//!   n >= 4, the last n%4 rows:          y = fma(a_j, x_j, y), j ascending
//!   n = 2 or 3, columns in blocks of 4:
//!       y += fma(a0,x0, a1*x1);  y += fma(a2,x2, a3*x3)
//!     then the rest one by one:         y = fma(a_j, x_j, y)
//!   n = 1 (numpy uses ddot):            y = fma(a_j, x_j, y)
//! ```
//!
//! gemm `D K` (k = 16 terms): n <= 4: eight FMA accumulators over `j mod 8`,
//! summed as `((p0+p1)+(p2+p3))+((p4+p5)+(p6+p7))`; 5 <= n <= 8: one FMA
//! chain; n > 8: one FMA chain, except that when n mod 8 is 1..4 the last
//! n mod 8 columns take the eight accumulators (verified for n = 2..49 but
//! not n = 1, whose order is unknown; the dense output does not feed back
//! into the step sequence, so an order mismatch there costs ulps, not
//! drift). `tests/test_dop853.py` probes all of these orders against numpy
//! at run time.
//! ddot: see [`dot_self`] (verified for n = 2..100).
//!
//! A different BLAS (or OpenBLAS on a CPU using other kernels) may sum in
//! another order; the integrator is then still scipy's algorithm, agreeing
//! to rounding. Zero coefficients are kept in place: they contribute exact
//! zeros but fix the block structure.

/// `out[i] = sum_j coef[j] K_j[i]` for the `coef.len()` stage rows of `k`
/// (row `j` at `k[j*n..(j+1)*n]`), in dgemv_n order.
pub(crate) fn gemv(k: &[f64], coef: &[f64], n: usize, out: &mut [f64]) {
    let s = coef.len();
    debug_assert!(k.len() >= s * n && out.len() >= n);
    let x = |j: usize, i: usize| k[j * n + i];
    if n >= 4 {
        let main = n - n % 4;
        for i in 0..main {
            let mut y = 0.0;
            let mut j = 0;
            while j + 4 <= s {
                let t = coef[j].mul_add(x(j, i), coef[j + 1] * x(j + 1, i));
                let t = coef[j + 2].mul_add(x(j + 2, i), t);
                let t = coef[j + 3].mul_add(x(j + 3, i), t);
                y += t;
                j += 4;
            }
            if s - j >= 2 {
                y += coef[j].mul_add(x(j, i), coef[j + 1] * x(j + 1, i));
                j += 2;
            }
            if s - j == 1 {
                y += coef[j] * x(j, i);
            }
            out[i] = y;
        }
        for i in main..n {
            out[i] = fma_chain(coef, |j| x(j, i));
        }
    } else if n >= 2 {
        for i in 0..n {
            let mut y = 0.0;
            let mut j = 0;
            while j + 4 <= s {
                y += coef[j].mul_add(x(j, i), coef[j + 1] * x(j + 1, i));
                y += coef[j + 2].mul_add(x(j + 2, i), coef[j + 3] * x(j + 3, i));
                j += 4;
            }
            while j < s {
                y = coef[j].mul_add(x(j, i), y);
                j += 1;
            }
            out[i] = y;
        }
    } else if n == 1 {
        out[0] = fma_chain(coef, |j| x(j, 0));
    }
}

/// `out[i] = sum_j drow[j] K_j[i]` over all 16 stage rows: one row of
/// numpy's `np.dot(D, K)`.
pub(crate) fn gemm_row(k: &[f64], drow: &[f64; 16], n: usize, out: &mut [f64]) {
    let x = |j: usize, i: usize| k[j * n + i];
    // columns [0, chained) by one FMA chain, the rest by eight accumulators
    let chained = match n {
        0..=4 => 0,
        5..=8 => n,
        _ if (1..=4).contains(&(n % 8)) => n - n % 8,
        _ => n,
    };
    for i in 0..chained {
        out[i] = fma_chain(drow, |j| x(j, i));
    }
    for i in chained..n {
        let mut p = [0.0f64; 8];
        for (j, &d) in drow.iter().enumerate() {
            p[j % 8] = d.mul_add(x(j, i), p[j % 8]);
        }
        out[i] = ((p[0] + p[1]) + (p[2] + p[3])) + ((p[4] + p[5]) + (p[6] + p[7]));
    }
}

/// `x · x`, as OpenBLAS's `ddot` (SkylakeX kernel) sums it:
///
/// ```text
///   n1 = n rounded down to 16
///   blocks of 32 (while they fit in n1): 4 × 8-lane FMA accumulators
///       (lane w of accumulator k takes element 32b + 8k + w),
///       each folded to 4 lanes as lanes w + (w + 4)
///   blocks of 16 (the rest of n1): 4 × 4-lane FMA accumulators
///   lanes: a_w = ((acc0 + acc1) + acc2) + acc3,  dot = (a0 + a2) + (a1 + a3)
///   tail (n - n1 elements): dot = fma(x_i, x_i, dot)
/// ```
pub(crate) fn dot_self(x: &[f64]) -> f64 {
    let n = x.len();
    let n1 = n & !15;
    let mut dot = 0.0;
    if n1 > 0 {
        let mut acc = [[0.0f64; 4]; 4];
        let n32 = n1 & !31;
        let mut i = 0;
        if n32 > 0 {
            let mut z = [[0.0f64; 8]; 4];
            while i < n32 {
                for (k, zk) in z.iter_mut().enumerate() {
                    for (w, zw) in zk.iter_mut().enumerate() {
                        let v = x[i + 8 * k + w];
                        *zw = v.mul_add(v, *zw);
                    }
                }
                i += 32;
            }
            for k in 0..4 {
                for w in 0..4 {
                    acc[k][w] = z[k][w] + z[k][w + 4];
                }
            }
        }
        while i < n1 {
            for (k, ak) in acc.iter_mut().enumerate() {
                for (w, aw) in ak.iter_mut().enumerate() {
                    let v = x[i + 4 * k + w];
                    *aw = v.mul_add(v, *aw);
                }
            }
            i += 16;
        }
        let a: [f64; 4] = std::array::from_fn(|w| ((acc[0][w] + acc[1][w]) + acc[2][w]) + acc[3][w]);
        dot = (a[0] + a[2]) + (a[1] + a[3]);
    }
    for &v in &x[n1..] {
        dot = v.mul_add(v, dot);
    }
    dot
}

#[inline]
fn fma_chain(coef: &[f64], x: impl Fn(usize) -> f64) -> f64 {
    coef.iter().enumerate().fold(0.0, |y, (j, &a)| a.mul_add(x(j), y))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The orders are sums: check them against a plain sum on data where
    /// every order is exact (small integers).
    #[test]
    fn orders_compute_the_same_sums_on_exact_data() {
        for n in 1..9 {
            for s in 1..16 {
                let k: Vec<f64> = (0..16 * n).map(|v| ((v * 7) % 11) as f64 - 5.0).collect();
                let coef: Vec<f64> = (0..s).map(|j| ((j * 3) % 5) as f64 - 2.0).collect();
                let mut out = vec![0.0; n];
                gemv(&k, &coef, n, &mut out);
                for i in 0..n {
                    let plain: f64 = (0..s).map(|j| coef[j] * k[j * n + i]).sum();
                    assert_eq!(out[i], plain, "gemv n={n} s={s} i={i}");
                }
                let mut d = [0.0; 16];
                for (j, v) in d.iter_mut().enumerate() {
                    *v = (j % 4) as f64 - 1.5;
                }
                gemm_row(&k, &d, n, &mut out);
                for i in 0..n {
                    let plain: f64 = (0..16).map(|j| d[j] * k[j * n + i]).sum();
                    assert_eq!(out[i], plain, "gemm n={n} i={i}");
                }
            }
        }
        for n in [0, 3, 16, 17, 33, 50, 100] {
            let x: Vec<f64> = (0..n).map(|v| (v % 7) as f64 - 3.0).collect();
            assert_eq!(dot_self(&x), x.iter().map(|v| v * v).sum::<f64>(), "ddot n={n}");
        }
    }
}
