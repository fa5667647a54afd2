//! DOP853: the explicit Runge–Kutta method of order 8 with 5th/3rd-order
//! error estimation and 7th-order dense output (Hairer, Nørsett & Wanner,
//! *Solving ODEs I*, Sec. II.10), following scipy's implementation
//! (`scipy/integrate/_ivp/rk.py`, classes `RungeKutta` and `DOP853`, and
//! `select_initial_step` in `common.py`) step for step: the same formulas,
//! decisions and corner cases.
//!
//! What is reproduced, and how scipy does it:
//!
//! * initial step: `select_initial_step` with the error-estimator order 7
//!   (`h1 = (0.01 / max(d1, d2))^(1/8)`), capped by 100 h0, |t1 - t0| and
//!   `max_step`; costs one rhs evaluation beyond f(t0, y0);
//! * error norm: `|h| ‖e5‖² / sqrt((‖e5‖² + 0.01 ‖e3‖²) n)`, both estimates
//!   scaled by `atol + max(|y|, |y_new|) rtol`;
//! * step control: factor `0.9 err^(-1/8)` clipped to [0.2, 10] (10 if err
//!   is 0), capped at 1 after a rejection within the same step; `h` is
//!   clipped to `max_step` and to `t_bound`, and a step below
//!   `10 |nextafter(t) - t|` fails with scipy's message;
//! * dense output: three extra stages and the 7-vector interpolant `F`,
//!   evaluated by scipy's nested `x`/`1 - x` scheme.
//!
//! Every stage sum `Σ_j a_sj K_j` (and `B`, `E5`, `E3`, the dense output's
//! `D`) is one plain loop over the stage rows ([`combine`]), and the error
//! norms plain dot products. numpy sums the same quantities through its
//! BLAS in an order that depends on the library and the CPU, so the two
//! solvers agree to rounding, and their step sequences to rounding
//! amplified by the step control (at tight tolerances the error estimate
//! cancels the stages to ~1e-10 of their size, so one ulp in a stage moves
//! the next step by ~1e-4 relative): the same trajectory to the tolerance,
//! not the same bits.
//!
//! Layout: `k` holds the 16 stage derivatives row by row, `k[s*n..(s+1)*n]`
//! = K_s; rows 0..13 are the step (row 0 = f(t, y), row 12 = f(t+h, y_new)),
//! rows 13..16 the extra dense-output stages.

use super::tableau::{A, B, C, D, E3, E5, INTERPOLATOR_POWER, N_STAGES, N_STAGES_EXTENDED};
use super::{Atol, OdeRhs, Options, SetupError};

const SAFETY: f64 = 0.9;
const MIN_FACTOR: f64 = 0.2;
const MAX_FACTOR: f64 = 10.0;
const ERROR_ESTIMATOR_ORDER: f64 = 7.0;
/// `-1 / (error_estimator_order + 1)`.
const ERROR_EXPONENT: f64 = -1.0 / (ERROR_ESTIMATOR_ORDER + 1.0);
const EPS: f64 = f64::EPSILON;

/// scipy's `OdeSolver.TOO_SMALL_STEP`.
pub const TOO_SMALL_STEP: &str = "Required step size is less than spacing between numbers.";

/// Outcome of a successful [`Dop853::step`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StepStatus {
    /// More steps to go.
    Running,
    /// `t` reached `t_bound`.
    Finished,
}

/// Why a step could not be taken.
#[derive(Clone, Debug, PartialEq)]
pub enum StepError<E> {
    /// |h| fell below `10 |nextafter(t) - t|`.
    TooSmallStep,
    /// The right-hand side returned an error.
    Rhs(E),
}

/// The DOP853 stepper and its workspace. Build one per trajectory (or one per
/// thread and [`reset`](Self::reset) it per trajectory); stepping allocates
/// nothing.
#[derive(Clone, Debug)]
pub struct Dop853 {
    n: usize,
    t: f64,
    t_old: f64,
    t_bound: f64,
    direction: f64,
    h_abs: f64,
    h_previous: f64,
    rtol: f64,
    max_step: f64,
    nfev: usize,
    n_accepted: usize,
    n_rejected: usize,
    /// A step has been taken since reset (scipy: `t_old is not None`).
    stepped: bool,
    /// `interp` holds the interpolant of the last accepted step.
    dense_ready: bool,
    /// Last step was the zero-length corner case (scipy's
    /// `ConstantDenseOutput`).
    dense_constant: bool,
    y: Vec<f64>,
    y_old: Vec<f64>,
    y_new: Vec<f64>,
    /// f(t, y) at the current point.
    f: Vec<f64>,
    atol: Vec<f64>,
    /// `N_STAGES_EXTENDED` rows of `n`.
    k: Vec<f64>,
    /// Argument of the next stage evaluation.
    y_stage: Vec<f64>,
    /// Stage sum `sum_j a_sj K_j`.
    acc: Vec<f64>,
    /// Scaled 5th- and 3rd-order error estimates.
    err5: Vec<f64>,
    err3: Vec<f64>,
    /// `INTERPOLATOR_POWER` rows of `n`: scipy's `F`.
    interp: Vec<f64>,
    /// Row `s` of `k` holds only finite values (what [`combine`] needs to
    /// leave zero coefficients out).
    k_finite: [bool; N_STAGES_EXTENDED],
}

impl Dop853 {
    /// A stepper with buffers for an `n`-dimensional system. Call
    /// [`reset`](Self::reset) before stepping.
    pub fn new(n: usize) -> Self {
        Self {
            n,
            t: 0.0,
            t_old: 0.0,
            t_bound: 0.0,
            direction: 1.0,
            h_abs: 0.0,
            h_previous: 0.0,
            rtol: 0.0,
            max_step: f64::INFINITY,
            nfev: 0,
            n_accepted: 0,
            n_rejected: 0,
            stepped: false,
            dense_ready: false,
            dense_constant: false,
            y: vec![0.0; n],
            y_old: vec![0.0; n],
            y_new: vec![0.0; n],
            f: vec![0.0; n],
            atol: vec![0.0; n],
            k: vec![0.0; N_STAGES_EXTENDED * n],
            y_stage: vec![0.0; n],
            acc: vec![0.0; n],
            err5: vec![0.0; n],
            err3: vec![0.0; n],
            interp: vec![0.0; INTERPOLATOR_POWER * n],
            k_finite: [false; N_STAGES_EXTENDED],
        }
    }

    /// Start a new trajectory at `(t0, y0)` towards `t_bound` (scipy's
    /// `RungeKutta.__init__`): validates the options, evaluates f(t0, y0) and
    /// selects the first step. Resizes the buffers if `y0.len()` differs from
    /// the current size (the only allocation).
    ///
    /// The outer `Err` is an invalid option; the inner one a failing rhs.
    pub fn reset<R: OdeRhs>(
        &mut self,
        rhs: &mut R,
        t0: f64,
        y0: &[f64],
        t_bound: f64,
        opts: &Options,
    ) -> Result<Result<(), R::Error>, SetupError> {
        let n = y0.len();
        if n != self.n {
            *self = Self::new(n);
        }
        if !t0.is_finite() || !t_bound.is_finite() {
            return Err(SetupError::NonFiniteTime);
        }
        if y0.iter().any(|v| !v.is_finite()) {
            return Err(SetupError::NonFiniteY0);
        }
        // validate_max_step / validate_tol
        if opts.max_step.is_nan() || opts.max_step <= 0.0 {
            return Err(SetupError::MaxStepNotPositive(opts.max_step));
        }
        match &opts.atol {
            Atol::Scalar(a) => self.atol.fill(*a),
            Atol::Vector(a) => {
                if a.len() != n {
                    return Err(SetupError::AtolShape {
                        expected: n,
                        got: a.len(),
                    });
                }
                self.atol.copy_from_slice(a);
            }
        }
        if self.atol.iter().any(|&a| a < 0.0) {
            return Err(SetupError::NegativeAtol);
        }
        self.rtol = if opts.rtol < 100.0 * EPS {
            100.0 * EPS
        } else {
            opts.rtol
        };
        if let Some(h) = opts.first_step {
            if h.is_nan() || h <= 0.0 {
                return Err(SetupError::FirstStepNotPositive(h));
            }
            if h > (t_bound - t0).abs() {
                return Err(SetupError::FirstStepExceedsBounds {
                    first_step: h,
                    interval: (t_bound - t0).abs(),
                });
            }
        }

        self.t = t0;
        self.t_old = t0;
        self.t_bound = t_bound;
        self.direction = if t_bound != t0 { (t_bound - t0).signum() } else { 1.0 };
        self.max_step = opts.max_step;
        self.nfev = 0;
        self.n_accepted = 0;
        self.n_rejected = 0;
        self.stepped = false;
        self.dense_ready = false;
        self.dense_constant = false;
        self.h_previous = 0.0;
        self.y.copy_from_slice(y0);

        if let Err(e) = self.eval(rhs, t0, Buf::Y, Buf::F) {
            return Ok(Err(e));
        }
        self.h_abs = match opts.first_step {
            Some(h) => h,
            None => match self.select_initial_step(rhs) {
                Ok(h) => h,
                Err(e) => return Ok(Err(e)),
            },
        };
        Ok(Ok(()))
    }

    pub fn n(&self) -> usize {
        self.n
    }
    pub fn t(&self) -> f64 {
        self.t
    }
    /// Start of the last accepted step (equals `t` before the first step).
    pub fn t_old(&self) -> f64 {
        self.t_old
    }
    pub fn y(&self) -> &[f64] {
        &self.y
    }
    pub fn t_bound(&self) -> f64 {
        self.t_bound
    }
    /// +1 forwards, -1 backwards.
    pub fn direction(&self) -> f64 {
        self.direction
    }
    /// |h| proposed for the next step.
    pub fn h_abs(&self) -> f64 {
        self.h_abs
    }
    /// Right-hand side evaluations so far, dense-output stages included.
    pub fn nfev(&self) -> usize {
        self.nfev
    }
    pub fn n_accepted(&self) -> usize {
        self.n_accepted
    }
    pub fn n_rejected(&self) -> usize {
        self.n_rejected
    }

    /// `rhs(t, src) -> dst` for two distinct buffers, counting the call.
    fn eval<R: OdeRhs>(&mut self, rhs: &mut R, t: f64, src: Buf, dst: Buf) -> Result<(), R::Error> {
        self.nfev += 1;
        let dst_kind = dst;
        let n = self.n;
        let (src, dst): (&[f64], &mut [f64]) = match (src, dst) {
            (Buf::Y, Buf::F) => (&self.y, &mut self.f),
            (Buf::Stage, Buf::K(s)) => (&self.y_stage, &mut self.k[s * n..(s + 1) * n]),
            (Buf::YNew, Buf::K(s)) => (&self.y_new, &mut self.k[s * n..(s + 1) * n]),
            (Buf::Stage, Buf::Acc) => (&self.y_stage, &mut self.acc),
            _ => unreachable!("unsupported buffer pair"),
        };
        let r = rhs.rhs(t, src, dst);
        if let Buf::K(s) = dst_kind {
            self.k_finite[s] = all_finite(&self.k[s * n..(s + 1) * n]);
        }
        r
    }

    /// scipy's `select_initial_step(..., order=7, ...)`; `self.f` = f(t0, y0).
    fn select_initial_step<R: OdeRhs>(&mut self, rhs: &mut R) -> Result<f64, R::Error> {
        let n = self.n;
        if n == 0 {
            return Ok(f64::INFINITY);
        }
        let interval_length = (self.t_bound - self.t).abs();
        if interval_length == 0.0 {
            return Ok(0.0);
        }
        let rtol = self.rtol;
        let sqrt_n = (n as f64).sqrt();
        for i in 0..n {
            let scale = self.atol[i] + self.y[i].abs() * rtol;
            self.err5[i] = self.y[i] / scale;
            self.err3[i] = self.f[i] / scale;
        }
        let d0 = dot_self(&self.err5).sqrt() / sqrt_n;
        let d1 = dot_self(&self.err3).sqrt() / sqrt_n;
        let mut h0 = if d0 < 1e-5 || d1 < 1e-5 { 1e-6 } else { 0.01 * d0 / d1 };
        h0 = py_min(h0, interval_length);
        let hd = h0 * self.direction;
        for i in 0..n {
            self.y_stage[i] = self.y[i] + hd * self.f[i];
        }
        // f1 goes to `acc` (free at this point). A trial state outside the
        // model's domain (`rejects_step`) gives d2 = NaN, which the `py_max`
        // below drops, as scipy's `max(d1, nan)` does when the model returns
        // NaN there; the first step then rejects and shrinks itself.
        let d2 = match self.eval(rhs, self.t + hd, Buf::Stage, Buf::Acc) {
            Ok(()) => {
                for i in 0..n {
                    let scale = self.atol[i] + self.y[i].abs() * rtol;
                    self.err5[i] = (self.acc[i] - self.f[i]) / scale;
                }
                dot_self(&self.err5).sqrt() / sqrt_n / h0
            }
            Err(e) if R::rejects_step(&e) => f64::NAN,
            Err(e) => return Err(e),
        };
        let h1 = if d1 <= 1e-15 && d2 <= 1e-15 {
            py_max(1e-6, h0 * 1e-3)
        } else {
            (0.01 / py_max(d1, d2)).powf(1.0 / (ERROR_ESTIMATOR_ORDER + 1.0))
        };
        Ok(py_min(py_min(py_min(100.0 * h0, h1), interval_length), self.max_step))
    }

    /// One accepted step (scipy's `OdeSolver.step` + `RungeKutta._step_impl`).
    /// On `Err` the state is that before the call; the failed attempts are
    /// still counted in `nfev` and `n_rejected`.
    pub fn step<R: OdeRhs>(&mut self, rhs: &mut R) -> Result<StepStatus, StepError<R::Error>> {
        if self.n == 0 || self.t == self.t_bound {
            self.t_old = self.t;
            self.t = self.t_bound;
            self.stepped = true;
            self.dense_constant = true;
            self.dense_ready = false;
            return Ok(StepStatus::Finished);
        }
        let t = self.t;
        self.step_impl(rhs)?;
        self.t_old = t;
        self.stepped = true;
        self.dense_constant = false;
        self.dense_ready = false;
        self.n_accepted += 1;
        if self.direction * (self.t - self.t_bound) >= 0.0 {
            Ok(StepStatus::Finished)
        } else {
            Ok(StepStatus::Running)
        }
    }

    fn step_impl<R: OdeRhs>(&mut self, rhs: &mut R) -> Result<(), StepError<R::Error>> {
        let t = self.t;
        let min_step = 10.0 * (next_toward(t, self.direction) - t).abs();
        let mut h_abs = if self.h_abs > self.max_step {
            self.max_step
        } else if self.h_abs < min_step {
            min_step
        } else {
            self.h_abs
        };
        let mut step_rejected = false;
        // the first domain error of this step: later, shorter trials near
        // where the model breaks down tend to fail on what it caused
        let mut first_domain: Option<R::Error> = None;
        loop {
            if h_abs < min_step {
                return Err(first_domain.map_or(StepError::TooSmallStep, StepError::Rhs));
            }
            let mut h = h_abs * self.direction;
            let mut t_new = t + h;
            if self.direction * (t_new - self.t_bound) > 0.0 {
                t_new = self.t_bound;
            }
            h = t_new - t;
            h_abs = h.abs();

            match self.rk_step(rhs, t, h) {
                Ok(()) => {}
                Err(e) if R::rejects_step(&e) => {
                    // a trial stage outside the model's domain: the step was
                    // too long; shrink it by the largest factor a failed
                    // error test allows, and report the domain error once the
                    // step cannot shrink further
                    h_abs *= MIN_FACTOR;
                    step_rejected = true;
                    self.n_rejected += 1;
                    if first_domain.is_none() {
                        first_domain = Some(e);
                    }
                    if h_abs < min_step {
                        return Err(StepError::Rhs(first_domain.take().expect("set above")));
                    }
                    continue;
                }
                Err(e) => return Err(StepError::Rhs(e)),
            }
            let error_norm = self.error_norm(h);

            if error_norm < 1.0 {
                let mut factor = if error_norm == 0.0 {
                    MAX_FACTOR
                } else {
                    py_min(MAX_FACTOR, SAFETY * error_norm.powf(ERROR_EXPONENT))
                };
                if step_rejected {
                    factor = py_min(1.0, factor);
                }
                h_abs *= factor;
                self.h_previous = h;
                std::mem::swap(&mut self.y_old, &mut self.y);
                std::mem::swap(&mut self.y, &mut self.y_new);
                let n = self.n;
                self.f.copy_from_slice(&self.k[N_STAGES * n..(N_STAGES + 1) * n]);
                self.t = t_new;
                self.h_abs = h_abs;
                return Ok(());
            }
            h_abs *= py_max(MIN_FACTOR, SAFETY * error_norm.powf(ERROR_EXPONENT));
            step_rejected = true;
            self.n_rejected += 1;
        }
    }

    /// scipy's `rk_step`: stages 1..12 into `k`, `y_new`, and f(t+h, y_new)
    /// into row 12.
    fn rk_step<R: OdeRhs>(&mut self, rhs: &mut R, t: f64, h: f64) -> Result<(), R::Error> {
        let n = self.n;
        self.k[..n].copy_from_slice(&self.f);
        self.k_finite[0] = all_finite(&self.f);
        for s in 1..N_STAGES {
            combine(&self.k, n, &A[s][..s], &self.k_finite, &mut self.acc);
            for i in 0..n {
                self.y_stage[i] = self.y[i] + self.acc[i] * h;
            }
            self.eval(rhs, t + C[s] * h, Buf::Stage, Buf::K(s))?;
        }
        combine(&self.k, n, &B, &self.k_finite, &mut self.acc);
        for i in 0..n {
            self.y_new[i] = self.y[i] + h * self.acc[i];
        }
        self.eval(rhs, t + h, Buf::YNew, Buf::K(N_STAGES))
    }

    /// scipy's `DOP853._estimate_error_norm` for the step just computed.
    fn error_norm(&mut self, h: f64) -> f64 {
        let n = self.n;
        combine(&self.k, n, &E5, &self.k_finite, &mut self.err5);
        combine(&self.k, n, &E3, &self.k_finite, &mut self.err3);
        for i in 0..n {
            let scale = self.atol[i] + np_maximum(self.y[i].abs(), self.y_new[i].abs()) * self.rtol;
            self.err5[i] /= scale;
            self.err3[i] /= scale;
        }
        // np.linalg.norm(x)**2 is sqrt(x·x)**2, not x·x.
        let n5 = dot_self(&self.err5).sqrt();
        let n3 = dot_self(&self.err3).sqrt();
        let (n5_2, n3_2) = (n5 * n5, n3 * n3);
        if n5_2 == 0.0 && n3_2 == 0.0 {
            return 0.0;
        }
        let denom = n5_2 + 0.01 * n3_2;
        h.abs() * n5_2 / (denom * n as f64).sqrt()
    }

    /// The interpolant over the last accepted step (scipy's
    /// `DOP853._dense_output_impl`), computed on first request: three extra
    /// rhs evaluations per step, counted in `nfev`. `None` before the first
    /// step.
    pub fn dense<R: OdeRhs>(&mut self, rhs: &mut R) -> Option<Result<Dop853Dense<'_>, R::Error>> {
        if !self.stepped {
            return None;
        }
        if !self.dense_constant && !self.dense_ready {
            if let Err(e) = self.compute_dense(rhs) {
                return Some(Err(e));
            }
            self.dense_ready = true;
        }
        Some(Ok(self.dense_view()))
    }

    /// The interpolant already computed by [`dense`](Self::dense) for this
    /// step, if any.
    pub fn dense_if_ready(&self) -> Option<Dop853Dense<'_>> {
        (self.stepped && (self.dense_constant || self.dense_ready)).then(|| self.dense_view())
    }

    fn dense_view(&self) -> Dop853Dense<'_> {
        let n = self.n;
        Dop853Dense {
            n,
            t_old: self.t_old,
            t: self.t,
            h: self.t - self.t_old,
            y_old: if self.dense_constant { &self.y } else { &self.y_old },
            interp: if self.dense_constant { &[] } else { &self.interp },
        }
    }

    fn compute_dense<R: OdeRhs>(&mut self, rhs: &mut R) -> Result<(), R::Error> {
        let n = self.n;
        let h = self.h_previous;
        for s in N_STAGES + 1..N_STAGES_EXTENDED {
            combine(&self.k, n, &A[s][..s], &self.k_finite, &mut self.acc);
            for i in 0..n {
                self.y_stage[i] = self.y_old[i] + self.acc[i] * h;
            }
            self.eval(rhs, self.t_old + C[s] * h, Buf::Stage, Buf::K(s))?;
        }
        let (f0, rest) = self.interp.split_at_mut(n);
        let (f1, rest) = rest.split_at_mut(n);
        let (f2, fd) = rest.split_at_mut(n);
        for i in 0..n {
            let f_old = self.k[i];
            let delta_y = self.y[i] - self.y_old[i];
            f0[i] = delta_y;
            f1[i] = h * f_old - delta_y;
            f2[i] = 2.0 * delta_y - h * (self.f[i] + f_old);
        }
        for (r, drow) in D.iter().enumerate() {
            combine(&self.k, n, drow, &self.k_finite, &mut self.acc);
            let out = &mut fd[r * n..(r + 1) * n];
            for i in 0..n {
                out[i] = h * self.acc[i];
            }
        }
        Ok(())
    }
}

/// The local interpolant over one accepted step `[t_old, t]`: scipy's
/// `Dop853DenseOutput` (or `ConstantDenseOutput` for a zero-length step).
#[derive(Clone, Copy, Debug)]
pub struct Dop853Dense<'a> {
    n: usize,
    t_old: f64,
    t: f64,
    h: f64,
    y_old: &'a [f64],
    /// `INTERPOLATOR_POWER` rows of `n`; empty for the constant case.
    interp: &'a [f64],
}

impl Dop853Dense<'_> {
    pub fn t_old(&self) -> f64 {
        self.t_old
    }
    pub fn t(&self) -> f64 {
        self.t
    }

    /// y(t) into `out` (length n). Accurate on `[t_old, t]`; extrapolates
    /// outside it.
    pub fn eval(&self, t: f64, out: &mut [f64]) {
        let n = self.n;
        if self.interp.is_empty() {
            out.copy_from_slice(self.y_old);
            return;
        }
        let x = (t - self.t_old) / self.h;
        let one_minus_x = 1.0 - x;
        for i in 0..n {
            let mut y = 0.0;
            for (p, r) in (0..INTERPOLATOR_POWER).rev().enumerate() {
                y += self.interp[r * n + i];
                if p % 2 == 0 {
                    y *= x;
                } else {
                    y *= one_minus_x;
                }
            }
            out[i] = y + self.y_old[i];
        }
    }
}

/// Which buffer [`Dop853::eval`] reads or writes.
#[derive(Clone, Copy)]
enum Buf {
    Y,
    F,
    YNew,
    Stage,
    Acc,
    K(usize),
}

/// `out = Σ_j coef[j] K_j` over the first `coef.len()` stage rows of `k`
/// (row `j` at `k[j*n..(j+1)*n]`): scipy's `np.dot(K[:s].T, coef)` and
/// `np.dot(D, K)`. A zero coefficient's row is skipped when it is finite
/// (its terms are exact zeros; DOP853's tableau has 30 zeros among a step's
/// 104 coefficients) and kept when it holds an infinity or a NaN, so that
/// `0 · inf = NaN` reaches the sum as it does in numpy.
#[inline]
fn combine(k: &[f64], n: usize, coef: &[f64], finite: &[bool], out: &mut [f64]) {
    let out = &mut out[..n];
    out.fill(0.0);
    for (j, &c) in coef.iter().enumerate() {
        if c != 0.0 || !finite[j] {
            for (o, &x) in out.iter_mut().zip(&k[j * n..(j + 1) * n]) {
                *o += c * x;
            }
        }
    }
}

/// `x · x`, summed left to right.
#[inline]
fn dot_self(x: &[f64]) -> f64 {
    x.iter().map(|v| v * v).sum()
}

/// No NaN or infinity in `x` (branch-free, so it vectorizes).
#[inline]
fn all_finite(x: &[f64]) -> bool {
    x.iter().fold(true, |ok, v| ok & v.is_finite())
}

/// Python's `min(a, b)`: `b` only if `b < a` (so a NaN `b` gives `a`).
#[inline]
fn py_min(a: f64, b: f64) -> f64 {
    if b < a {
        b
    } else {
        a
    }
}

/// Python's `max(a, b)`: `b` only if `b > a`.
#[inline]
fn py_max(a: f64, b: f64) -> f64 {
    if b > a {
        b
    } else {
        a
    }
}

/// `np.maximum`: NaN if either is NaN.
#[inline]
fn np_maximum(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else if b > a {
        b
    } else {
        a
    }
}

/// `np.nextafter(t, direction * inf)` for finite `t`.
fn next_toward(t: f64, direction: f64) -> f64 {
    if direction > 0.0 {
        next_up(t)
    } else {
        -next_up(-t)
    }
}

fn next_up(x: f64) -> f64 {
    if x.is_nan() || x == f64::INFINITY {
        return x;
    }
    if x == 0.0 {
        return f64::from_bits(1);
    }
    let bits = x.to_bits();
    f64::from_bits(if x > 0.0 { bits + 1 } else { bits - 1 })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::convert::Infallible;

    /// dy/dt = -y, exact solution exp(-t).
    struct Decay;
    impl OdeRhs for Decay {
        type Error = Infallible;
        fn rhs(&mut self, _t: f64, y: &[f64], d: &mut [f64]) -> Result<(), Infallible> {
            d[0] = -y[0];
            Ok(())
        }
    }

    #[test]
    fn next_up_matches_ulp() {
        assert_eq!(next_up(1.0), 1.0 + f64::EPSILON);
        assert_eq!(next_toward(1.0, -1.0), 1.0 - f64::EPSILON / 2.0);
        assert_eq!(next_toward(0.0, -1.0), -f64::from_bits(1));
        assert_eq!(next_up(-1.0), -1.0 + f64::EPSILON / 2.0);
    }

    #[test]
    fn decay_is_accurate_and_dense_output_interpolates() {
        let mut s = Dop853::new(1);
        let opts = Options {
            rtol: 1e-10,
            atol: Atol::Scalar(1e-12),
            ..Options::default()
        };
        s.reset(&mut Decay, 0.0, &[1.0], 5.0, &opts).unwrap().unwrap();
        let mut out = [0.0];
        loop {
            let st = s.step(&mut Decay).unwrap();
            let (t0, t1) = (s.t_old(), s.t());
            let d = s.dense(&mut Decay).unwrap().unwrap();
            let tm = 0.5 * (t0 + t1);
            d.eval(tm, &mut out);
            assert!((out[0] - (-tm).exp()).abs() < 1e-9, "dense at {tm}");
            d.eval(t0, &mut out);
            assert!((out[0] - (-t0).exp()).abs() < 1e-9);
            if st == StepStatus::Finished {
                break;
            }
        }
        assert_eq!(s.t(), 5.0);
        assert!((s.y()[0] - (-5.0f64).exp()).abs() < 1e-10);
        // 2 evaluations to start, 12 per attempt, 3 per dense output.
        assert_eq!(
            s.nfev(),
            2 + 12 * (s.n_accepted() + s.n_rejected()) + 3 * s.n_accepted()
        );
    }

    #[test]
    fn backwards_and_max_step() {
        let mut s = Dop853::new(1);
        let opts = Options {
            max_step: 0.1,
            ..Options::default()
        };
        s.reset(&mut Decay, 1.0, &[(-1.0f64).exp()], 0.0, &opts)
            .unwrap()
            .unwrap();
        let mut t_prev = 1.0;
        while s.step(&mut Decay).unwrap() == StepStatus::Running {
            assert!(s.t() < t_prev && t_prev - s.t() <= 0.1);
            t_prev = s.t();
        }
        assert_eq!(s.t(), 0.0);
        assert!((s.y()[0] - 1.0).abs() < 1e-6);
    }

    #[test]
    fn invalid_options_are_rejected() {
        let mut s = Dop853::new(1);
        let bad = |o: Options| Dop853::new(1).reset(&mut Decay, 0.0, &[1.0], 1.0, &o).err();
        assert_eq!(
            bad(Options {
                max_step: 0.0,
                ..Options::default()
            }),
            Some(SetupError::MaxStepNotPositive(0.0))
        );
        assert_eq!(
            bad(Options {
                atol: Atol::Vector(vec![1.0, 2.0]),
                ..Options::default()
            }),
            Some(SetupError::AtolShape { expected: 1, got: 2 })
        );
        assert!(matches!(
            bad(Options {
                first_step: Some(2.0),
                ..Options::default()
            }),
            Some(SetupError::FirstStepExceedsBounds { .. })
        ));
        assert_eq!(
            s.reset(&mut Decay, 0.0, &[f64::NAN], 1.0, &Options::default()).err(),
            Some(SetupError::NonFiniteY0)
        );
    }
}
