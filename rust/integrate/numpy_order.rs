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
/// (row `j` at `k[j*n..(j+1)*n]`), in dgemv_n order. The reference kernel:
/// the probe's and [`GemvPlan`]'s fallback; the stepper uses a plan.
pub(crate) fn gemv(k: &[f64], coef: &[f64], n: usize, out: &mut [f64]) {
    let s = coef.len();
    debug_assert!(k.len() >= s * n && out.len() >= n);
    if n >= 2 {
        for i in 0..n {
            out[i] = gemv_row(k, coef, n, i);
        }
    } else if n == 1 {
        out[0] = fma_chain(coef, |j| k[j]);
    }
}

/// Component `i` (n >= 2) of [`gemv`], by the order table above.
fn gemv_row(k: &[f64], coef: &[f64], n: usize, i: usize) -> f64 {
    let s = coef.len();
    let x = |j: usize| k[j * n + i];
    if n >= 4 && i < n - n % 4 {
        let mut y = 0.0;
        let mut j = 0;
        while j + 4 <= s {
            let t = coef[j].mul_add(x(j), coef[j + 1] * x(j + 1));
            let t = coef[j + 2].mul_add(x(j + 2), t);
            let t = coef[j + 3].mul_add(x(j + 3), t);
            y += t;
            j += 4;
        }
        if s - j >= 2 {
            y += coef[j].mul_add(x(j), coef[j + 1] * x(j + 1));
            j += 2;
        }
        if s - j == 1 {
            y += coef[j] * x(j);
        }
        y
    } else if n >= 4 {
        fma_chain(coef, x)
    } else {
        let mut y = 0.0;
        let mut j = 0;
        while j + 4 <= s {
            y += coef[j].mul_add(x(j), coef[j + 1] * x(j + 1));
            y += coef[j + 2].mul_add(x(j + 2), coef[j + 3] * x(j + 3));
            j += 4;
        }
        while j < s {
            y = coef[j].mul_add(x(j), y);
            j += 1;
        }
        y
    }
}

/// One fixed coefficient vector of [`gemv`], compiled once into the kernel
/// the step loop runs: the same operations on every component, but with
/// the zero coefficients' terms left out (DOP853's tableau has 30 zeros
/// among the 104 coefficients of a step) and the rows swept innermost, so
/// that each term costs one load and one multiply-add.
///
/// Why it is bit for bit [`gemv`]: for a finite `x`, a zero coefficient's
/// term `0·x` is an exact ±0, and adding ±0 (plainly or inside an FMA) to
/// any non-zero value returns that value unchanged; so a left-out term can
/// change only the *sign* of a partial sum that is exactly zero, and such a
/// sign survives to the result only if the result is itself zero (the next
/// non-zero term absorbs it). Hence: every component that comes out
/// non-zero is exact, a component that comes out ±0 is recomputed by
/// [`gemv`]'s own order, and if a left-out column holds a non-finite value
/// (`0·inf = NaN` would have poisoned the sum) the whole sum falls back to
/// [`gemv`].
#[derive(Clone, Debug)]
pub(crate) struct GemvPlan {
    coef: Vec<f64>,
    /// The column blocks of the SIMD rows (`i < n - n%4`), in order, each
    /// with its non-zero terms in evaluation order: the first a product,
    /// the others multiply-adds onto it; the block's value is added to `y`.
    blocks: Vec<Block>,
    /// The non-zero terms, ascending (the FMA chain of the last `n%4` rows).
    chain: Vec<(usize, f64)>,
    /// Columns whose coefficient is zero.
    zero_cols: Vec<usize>,
}

#[derive(Clone, Copy, Debug)]
struct Block {
    len: usize,
    j: [usize; 4],
    c: [f64; 4],
}

impl GemvPlan {
    pub(crate) fn new(coef: &[f64]) -> Self {
        let s = coef.len();
        let mut blocks = Vec::new();
        let mut push = |order: &[usize]| {
            let mut b = Block { len: 0, j: [0; 4], c: [0.0; 4] };
            for &j in order {
                if coef[j] != 0.0 {
                    b.j[b.len] = j;
                    b.c[b.len] = coef[j];
                    b.len += 1;
                }
            }
            if b.len > 0 {
                blocks.push(b);
            }
        };
        // gemv_row's SIMD-row order: t = a1 x1, then a0, a2, a3 by FMA.
        let mut j = 0;
        while j + 4 <= s {
            push(&[j + 1, j, j + 2, j + 3]);
            j += 4;
        }
        if s - j >= 2 {
            push(&[j + 1, j]);
            j += 2;
        }
        if s - j == 1 {
            push(&[j]);
        }
        GemvPlan {
            coef: coef.to_vec(),
            blocks,
            chain: coef.iter().copied().enumerate().filter(|&(_, c)| c != 0.0).collect(),
            zero_cols: (0..s).filter(|&j| coef[j] == 0.0).collect(),
        }
    }

    /// [`gemv`]`(k, coef, n, out)`, bit for bit. `finite[j]`: row `j` of
    /// `k` is known to hold only finite values (`false` is always safe).
    pub(crate) fn apply(&self, k: &[f64], n: usize, finite: &[bool], out: &mut [f64]) {
        #[cfg(target_arch = "x86_64")]
        if has_fma_avx2() {
            // SAFETY: the CPU has the features the function is compiled for.
            #[allow(unsafe_code)]
            return unsafe { self.apply_fma(k, n, finite, out) };
        }
        self.apply_impl(k, n, finite, out)
    }

    /// [`apply`](Self::apply) compiled with hardware FMA and AVX2. `mul_add`
    /// is a fused multiply-add either way (without the feature it is a libm
    /// call) and Rust never reassociates, so the result is bit for bit the
    /// same; only the speed differs.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "fma,avx2")]
    fn apply_fma(&self, k: &[f64], n: usize, finite: &[bool], out: &mut [f64]) {
        self.apply_impl(k, n, finite, out)
    }

    #[inline(always)]
    fn apply_impl(&self, k: &[f64], n: usize, finite: &[bool], out: &mut [f64]) {
        if n < 4 || self.zero_cols.iter().any(|&j| !finite[j]) {
            return gemv(k, &self.coef, n, out);
        }
        let main = n - n % 4;
        let row = |j: usize| &k[j * n..j * n + main];
        let out_main = &mut out[..main];
        out_main.fill(0.0);
        for b in &self.blocks {
            let (c0, c1, c2, c3) = (b.c[0], b.c[1], b.c[2], b.c[3]);
            match b.len {
                1 => {
                    for (y, &x0) in out_main.iter_mut().zip(row(b.j[0])) {
                        *y += c0 * x0;
                    }
                }
                2 => {
                    for ((y, &x0), &x1) in out_main.iter_mut().zip(row(b.j[0])).zip(row(b.j[1])) {
                        *y += c1.mul_add(x1, c0 * x0);
                    }
                }
                3 => {
                    let it = out_main.iter_mut().zip(row(b.j[0])).zip(row(b.j[1])).zip(row(b.j[2]));
                    for (((y, &x0), &x1), &x2) in it {
                        *y += c2.mul_add(x2, c1.mul_add(x1, c0 * x0));
                    }
                }
                _ => {
                    let it = out_main
                        .iter_mut()
                        .zip(row(b.j[0]))
                        .zip(row(b.j[1]))
                        .zip(row(b.j[2]))
                        .zip(row(b.j[3]));
                    for ((((y, &x0), &x1), &x2), &x3) in it {
                        *y += c3.mul_add(x3, c2.mul_add(x2, c1.mul_add(x1, c0 * x0)));
                    }
                }
            }
        }
        for i in main..n {
            let mut terms = self.chain.iter();
            let mut y = terms.next().map_or(0.0, |&(j, c)| c * k[j * n + i]);
            for &(j, c) in terms {
                y = c.mul_add(k[j * n + i], y);
            }
            out[i] = y;
        }
        // (a branch-free scan first: it vectorizes, and zeros are rare)
        if out[..n].iter().fold(false, |any, &v| any | (v == 0.0)) {
            for i in 0..n {
                if out[i] == 0.0 {
                    out[i] = gemv_row(k, &self.coef, n, i);
                }
            }
        }
    }
}

/// Whether this CPU runs the `fma,avx2` instances below (std caches the
/// detection; the check is a load and a test).
#[cfg(target_arch = "x86_64")]
#[inline]
fn has_fma_avx2() -> bool {
    std::is_x86_feature_detected!("fma") && std::is_x86_feature_detected!("avx2")
}

/// `out[i] = sum_j drow[j] K_j[i]` over all 16 stage rows: one row of
/// numpy's `np.dot(D, K)`.
pub(crate) fn gemm_row(k: &[f64], drow: &[f64; 16], n: usize, out: &mut [f64]) {
    #[cfg(target_arch = "x86_64")]
    if has_fma_avx2() {
        // SAFETY: the CPU has the features the function is compiled for.
        #[allow(unsafe_code)]
        return unsafe { gemm_row_fma(k, drow, n, out) };
    }
    gemm_row_impl(k, drow, n, out)
}

/// [`gemm_row`] with hardware FMA (bit for bit the same, see `GemvPlan::apply_fma`).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "fma,avx2")]
fn gemm_row_fma(k: &[f64], drow: &[f64; 16], n: usize, out: &mut [f64]) {
    gemm_row_impl(k, drow, n, out)
}

#[inline(always)]
fn gemm_row_impl(k: &[f64], drow: &[f64; 16], n: usize, out: &mut [f64]) {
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
    #[cfg(target_arch = "x86_64")]
    if has_fma_avx2() {
        // SAFETY: the CPU has the features the function is compiled for.
        #[allow(unsafe_code)]
        return unsafe { dot_self_fma(x) };
    }
    dot_self_impl(x)
}

/// [`dot_self`] with hardware FMA (bit for bit the same, see `GemvPlan::apply_fma`).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "fma,avx2")]
fn dot_self_fma(x: &[f64]) -> f64 {
    dot_self_impl(x)
}

#[inline(always)]
fn dot_self_impl(x: &[f64]) -> f64 {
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

#[inline(always)]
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

    /// The compiled kernel is the reference kernel bit for bit (`to_bits`,
    /// so signed zeros and NaNs count), on data built to hit its corner
    /// cases: zero coefficients (the DOP853 tableau's and random ones),
    /// exact cancellations to ±0, zero and signed-zero stage entries, and
    /// infinities and NaNs in columns with zero and non-zero coefficients.
    #[test]
    fn plan_is_the_reference_kernel_bit_for_bit() {
        use super::super::tableau::{A, B, E3, E5};
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut rnd = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            seed
        };
        let mut coefs: Vec<Vec<f64>> = (1..16).map(|s| A[s][..s].to_vec()).collect();
        coefs.extend([B.to_vec(), E5.to_vec(), E3.to_vec()]);
        for s in 1..16 {
            for _ in 0..4 {
                coefs.push((0..s).map(|_| [0.0, -0.0, 1.0, -1.0, 0.5, 3.0][(rnd() % 6) as usize]).collect());
            }
        }
        let pick = |r: u64| -> f64 {
            match r % 16 {
                0 => 0.0,
                1 => -0.0,
                2 => 1.0,
                3 => -1.0,
                4 => 2.0,
                5 => -2.0,
                _ => (r >> 11) as f64 / (1u64 << 53) as f64 - 0.5,
            }
        };
        for n in [1, 2, 3, 4, 5, 7, 8, 9, 36] {
            for trial in 0..300 {
                let mut k: Vec<f64> = (0..16 * n).map(|_| pick(rnd())).collect();
                if trial % 10 == 0 {
                    let spot = (rnd() as usize) % k.len();
                    k[spot] = [f64::INFINITY, f64::NEG_INFINITY, f64::NAN][trial / 10 % 3];
                }
                let finite: Vec<bool> = (0..16).map(|j| k[j * n..(j + 1) * n].iter().all(|v| v.is_finite())).collect();
                for coef in &coefs {
                    let (mut want, mut got) = (vec![0.0; n], vec![0.0; n]);
                    gemv(&k, coef, n, &mut want);
                    GemvPlan::new(coef).apply(&k, n, &finite, &mut got);
                    for i in 0..n {
                        assert_eq!(want[i].to_bits(), got[i].to_bits(), "n={n} coef={coef:?} i={i}: {} vs {}", want[i], got[i]);
                    }
                    // `false` flags are always allowed
                    GemvPlan::new(coef).apply(&k, n, &[false; 16], &mut got);
                    assert_eq!(want.iter().map(|v| v.to_bits()).collect::<Vec<_>>(), got.iter().map(|v| v.to_bits()).collect::<Vec<_>>());
                }
            }
        }
    }

}
