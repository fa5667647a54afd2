//! Brent's bracketing root finder (R. P. Brent, *Algorithms for Minimization
//! without Derivatives*, 1973, ch. 4): inverse quadratic interpolation or
//! secant steps, safeguarded by bisection. Same stopping rule and step
//! logic as `scipy.optimize.brentq`, which solve_ivp uses to locate events
//! (`xtol = rtol = 4 eps`): stop when `f = 0` or the half-bracket is below
//! `(xtol + rtol |x|) / 2`.

use std::fmt;

/// Why [`brentq`] found no root.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum BrentError {
    /// `f(a)` and `f(b)` have the same sign (or one is NaN).
    NotBracketed { fa: f64, fb: f64 },
    /// No convergence in `maxiter` iterations; the best estimate so far.
    NoConvergence { x: f64 },
}

impl fmt::Display for BrentError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            BrentError::NotBracketed { fa, fb } => {
                write!(f, "f(a) = {fa} and f(b) = {fb} must have different signs")
            }
            BrentError::NoConvergence { x } => write!(f, "no convergence (last estimate {x})"),
        }
    }
}

/// A root of `f` in the bracket `[a, b]` (either order).
pub fn brentq<F: FnMut(f64) -> f64>(
    mut f: F,
    a: f64,
    b: f64,
    xtol: f64,
    rtol: f64,
    maxiter: usize,
) -> Result<f64, BrentError> {
    // `pre`: previous iterate, `cur`: current best, `blk`: the contrapoint
    // with f of opposite sign to f(cur).
    let (mut xpre, mut xcur) = (a, b);
    let (mut fpre, mut fcur) = (f(xpre), f(xcur));
    if fpre == 0.0 {
        return Ok(xpre);
    }
    if fcur == 0.0 {
        return Ok(xcur);
    }
    // Both are non-zero here; equal signs (or a NaN) do not bracket.
    if fpre.is_nan() || fcur.is_nan() || (fpre > 0.0) == (fcur > 0.0) {
        return Err(BrentError::NotBracketed { fa: fpre, fb: fcur });
    }
    let (mut xblk, mut fblk) = (0.0, 0.0);
    let (mut spre, mut scur) = (0.0, 0.0);

    for _ in 0..maxiter {
        if fpre != 0.0 && fcur != 0.0 && (fpre.is_sign_negative() != fcur.is_sign_negative()) {
            xblk = xpre;
            fblk = fpre;
            scur = xcur - xpre;
            spre = scur;
        }
        if fblk.abs() < fcur.abs() {
            // Make `cur` the better of the two bracket ends.
            xpre = xcur;
            xcur = xblk;
            xblk = xpre;
            fpre = fcur;
            fcur = fblk;
            fblk = fpre;
        }

        let delta = (xtol + rtol * xcur.abs()) / 2.0;
        let sbis = (xblk - xcur) / 2.0;
        if fcur == 0.0 || sbis.abs() < delta {
            return Ok(xcur);
        }

        if spre.abs() > delta && fcur.abs() < fpre.abs() {
            let stry = if xpre == xblk {
                // Secant.
                -fcur * (xcur - xpre) / (fcur - fpre)
            } else {
                // Inverse quadratic interpolation.
                let dpre = (fpre - fcur) / (xpre - xcur);
                let dblk = (fblk - fcur) / (xblk - xcur);
                -fcur * (fblk * dblk - fpre * dpre) / (dblk * dpre * (fblk - fpre))
            };
            if 2.0 * stry.abs() < spre.abs().min(3.0 * sbis.abs() - delta) {
                // Accept the interpolation step.
                spre = scur;
                scur = stry;
            } else {
                spre = sbis;
                scur = sbis;
            }
        } else {
            spre = sbis;
            scur = sbis;
        }

        xpre = xcur;
        fpre = fcur;
        if scur.abs() > delta {
            xcur += scur;
        } else {
            xcur += if sbis > 0.0 { delta } else { -delta };
        }
        fcur = f(xcur);
    }
    Err(BrentError::NoConvergence { x: xcur })
}

#[cfg(test)]
mod tests {
    use super::*;

    const EPS4: f64 = 4.0 * f64::EPSILON;

    #[test]
    fn finds_sqrt2_to_xtol() {
        let r = brentq(|x| x * x - 2.0, 0.0, 2.0, EPS4, EPS4, 100).unwrap();
        assert!((r - 2f64.sqrt()).abs() < 1e-15);
        // Reversed bracket.
        let r = brentq(|x| x * x - 2.0, 2.0, 0.0, EPS4, EPS4, 100).unwrap();
        assert!((r - 2f64.sqrt()).abs() < 1e-15);
    }

    #[test]
    fn hard_cases() {
        let r = brentq(|x: f64| x.powi(9), -1.0, 4.0, EPS4, EPS4, 200).unwrap();
        assert!(r.abs() < 1e-2, "{r}");
        let r = brentq(|x: f64| x.cos() - x, 0.0, 1.0, EPS4, EPS4, 100).unwrap();
        assert!((r.cos() - r).abs() < 1e-15);
    }

    #[test]
    fn unbracketed_is_an_error() {
        assert!(matches!(
            brentq(|x| x * x + 1.0, -1.0, 1.0, EPS4, EPS4, 100),
            Err(BrentError::NotBracketed { .. })
        ));
    }
}
