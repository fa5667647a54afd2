//! The trajectory driver: `scipy.integrate.solve_ivp` (scipy 1.17,
//! `_ivp/ivp.py`) around [`Dop853`], with its output rules, event handling
//! (`find_active_events`, `handle_events`, `solve_event_equation`) and
//! statuses.
//!
//! * Output: without `t_eval`, `t0` and every accepted step (the last one
//!   replaced by the event point on termination); with `t_eval`, the dense
//!   output at each requested time, including a time equal to a step's end.
//! * Events: after each accepted step, `g_i` is evaluated at the new point;
//!   `g_i` is active if `g_old <= 0 <= g_new` (rising) or `g_old >= 0 >=
//!   g_new` (falling) and the direction allows it. Active events are located
//!   on the dense output by Brent's method with `xtol = rtol = 4 eps`. If one
//!   reaches its `terminal` count, the roots are sorted in the direction of
//!   integration, those after the first terminating one are dropped, and the
//!   trajectory ends at that root with status 1.
//! * Restarting events (not in solve_ivp; [`EventSpec::restart`]): when the
//!   earliest stopping root of a step is one, the step is cut there exactly
//!   as a terminal event cuts it (output, later roots dropped), and the
//!   solver starts afresh from that point with its own initial step; the
//!   counts (nfev, steps) run on across restarts.
//! * nfev counts the three extra rhs evaluations of each dense output, which
//!   is computed only for steps that need it (an event or a `t_eval` time),
//!   exactly as scipy does.
//!
//! Allocation: buffers are sized once per call (with `t_eval`, the whole
//! output too); the step loop only grows the output vectors of a run
//! without `t_eval`. Every output allocation is fallible (`try_reserve`):
//! one the allocator refuses is [`SetupError::OutOfMemory`] before the first
//! step, or ends the run with `out_of_memory` set, never an abort.

use super::brent::{brentq, BrentError};
use super::dop853::{Dop853, Dop853Dense, StepError, StepStatus, TOO_SMALL_STEP};
use super::{EventSpec, Events, OdeRhs, Options, SetupError};

const EPS: f64 = f64::EPSILON;
/// Brent iterations allowed per event (scipy's brentq default).
const BRENT_MAXITER: usize = 100;

/// solve_ivp's `status`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    /// -1: a step failed (too small a step, or the rhs returned an error).
    Failed,
    /// 0: reached the end of the interval.
    Finished,
    /// 1: a terminal event occurred.
    TerminalEvent,
}

impl Status {
    /// scipy's integer code.
    pub fn code(self) -> i32 {
        match self {
            Status::Failed => -1,
            Status::Finished => 0,
            Status::TerminalEvent => 1,
        }
    }
}

/// A trajectory. `y` holds one state per entry of `t`, row by row
/// (`y[k*n..(k+1)*n]` is the state at `t[k]`; scipy returns the transpose).
#[derive(Clone, Debug, PartialEq)]
pub struct Solution {
    pub n: usize,
    pub t: Vec<f64>,
    pub y: Vec<f64>,
    /// Right-hand side evaluations, as scipy counts them.
    pub nfev: usize,
    /// Jacobian evaluations: always 0 (explicit method).
    pub njev: usize,
    pub n_accepted: usize,
    pub n_rejected: usize,
    pub status: Status,
    pub message: String,
    /// Per event: the times it occurred.
    pub t_events: Vec<Vec<f64>>,
    /// Per event: the states there, row by row like `y`.
    pub y_events: Vec<Vec<f64>>,
    /// The output could not grow: the bytes the allocator refused (the run
    /// then ended with [`Status::Failed`], the output before it kept).
    pub out_of_memory: Option<usize>,
}

impl Solution {
    /// No output yet: n states, `ne` events, the given status and message.
    pub fn empty(n: usize, ne: usize, status: Status, message: String) -> Self {
        Solution {
            n,
            t: Vec::new(),
            y: Vec::new(),
            nfev: 0,
            njev: 0,
            n_accepted: 0,
            n_rejected: 0,
            status,
            message,
            t_events: vec![Vec::new(); ne],
            y_events: vec![Vec::new(); ne],
            out_of_memory: None,
        }
    }

    /// The state at output index `k`.
    pub fn y_at(&self, k: usize) -> &[f64] {
        &self.y[k * self.n..(k + 1) * self.n]
    }
    /// The last output state (empty if there is no output).
    pub fn y_last(&self) -> &[f64] {
        if self.t.is_empty() {
            &[]
        } else {
            self.y_at(self.t.len() - 1)
        }
    }
    /// status >= 0.
    pub fn success(&self) -> bool {
        self.status != Status::Failed
    }
}

/// Integrate `rhs` from `t_span.0` to `t_span.1` from `y0` with `solver`
/// (reset here; reuse it across trajectories to avoid reallocating), as
/// `solve_ivp(rhs, t_span, y0, method="DOP853", t_eval=t_eval,
/// events=events, rtol=.., atol=.., max_step=.., first_step=..)`.
///
/// `Err` only for an invalid problem (scipy's `ValueError`s); a failure
/// during integration returns the trajectory so far with
/// [`Status::Failed`] and a message.
pub fn solve_ivp<R: OdeRhs, E: Events>(
    solver: &mut Dop853,
    rhs: &mut R,
    events: &mut E,
    t_span: (f64, f64),
    y0: &[f64],
    opts: &Options,
    t_eval: Option<&[f64]>,
) -> Result<Solution, SetupError> {
    let (t0, tf) = t_span;
    if let Some(te) = t_eval {
        validate_t_eval(te, t0, tf)?;
    }
    if opts.max_steps == Some(0) {
        return Err(SetupError::MaxStepsZero);
    }
    let max_steps = opts.max_steps.unwrap_or(usize::MAX);
    let init = solver.reset(rhs, t0, y0, tf, opts)?;
    let n = y0.len();
    let ne = events.len();
    let mut sol = Solution::empty(n, ne, Status::Finished, String::new());
    if let Some(te) = t_eval {
        // the whole output at once, or a refusal before the first step
        // (the allocator's failure is an error, never an abort)
        let bytes = te.len().checked_mul(n).and_then(|k| k.checked_mul(8)).unwrap_or(usize::MAX);
        if bytes == usize::MAX
            || sol.t.try_reserve_exact(te.len()).is_err()
            || sol.y.try_reserve_exact(te.len() * n).is_err()
        {
            return Err(SetupError::OutOfMemory { bytes: bytes.saturating_add(8 * te.len()) });
        }
    }
    if t_eval.is_none() {
        sol.t.push(t0);
        sol.y.extend_from_slice(y0);
    }
    if let Err(e) = init {
        sol.nfev = solver.nfev();
        sol.status = Status::Failed;
        sol.message = format!("right-hand side failed at t = {t0}: {e}");
        return Ok(sol);
    }

    let mut specs: Vec<EventSpec> = (0..ne).map(|i| events.spec(i)).collect();
    let mut g: Vec<f64> = (0..ne).map(|i| events.g(i, t0, y0)).collect();
    if let Some(msg) = events.failure() {
        sol.nfev = solver.nfev();
        sol.status = Status::Failed;
        sol.message = format!("event function failed at t = {t0}: {msg}");
        return Ok(sol);
    }
    events.accepted(t0, y0);
    let mut g_new = vec![0.0; ne];
    let mut count = vec![0u32; ne];
    let mut active: Vec<usize> = Vec::with_capacity(ne);
    let mut roots: Vec<(f64, usize)> = Vec::with_capacity(ne);
    let mut y_tmp = vec![0.0; n];
    let forward = solver.direction() > 0.0;
    let mut t_eval_i = 0usize;
    // counts of the solvers before the last restart, and the restart options
    let (mut nfev0, mut acc0, mut rej0) = (0usize, 0usize, 0usize);
    let restart_opts = Options { first_step: None, ..opts.clone() };
    let mut y_restart = vec![0.0; n];

    let status = loop {
        let mut status = match solver.step(rhs) {
            Ok(StepStatus::Finished) => Some(Status::Finished),
            Ok(StepStatus::Running) => None,
            Err(StepError::TooSmallStep) => {
                sol.message = TOO_SMALL_STEP.to_string();
                break Status::Failed;
            }
            Err(StepError::Rhs(e)) => {
                sol.message = format!("right-hand side failed after t = {}: {e}", solver.t());
                break Status::Failed;
            }
        };
        let t_old = solver.t_old();
        let mut t = solver.t();
        // The output state is `y_tmp` (set) or the solver's `y`.
        let mut y_is_tmp = false;
        // The restarting event whose root ends this step, if any.
        let mut restart_at: Option<usize> = None;

        if ne > 0 {
            for i in 0..ne {
                g_new[i] = events.g(i, t, solver.y());
            }
            active.clear();
            active.extend((0..ne).filter(|&i| is_active(g[i], g_new[i], specs[i].direction)));
            if !active.is_empty() {
                let dense = match dense_after_step(solver, rhs, t_old) {
                    Ok(d) => d,
                    Err(msg) => {
                        sol.message = msg;
                        break Status::Failed;
                    }
                };
                for &i in &active {
                    count[i] += 1;
                }
                roots.clear();
                for &i in &active {
                    let r = locate_event(events, i, &dense, t_old, t, &mut y_tmp);
                    roots.push((r, i));
                }
                let reached = |i: usize| specs[i].terminal.is_some_and(|m| count[i] >= m);
                let cuts = |i: usize| reached(i) || specs[i].restart;
                let cut = active.iter().any(|&i| cuts(i));
                if cut {
                    if t > t_old {
                        roots.sort_by(|a, b| a.0.total_cmp(&b.0));
                    } else {
                        roots.sort_by(|a, b| b.0.total_cmp(&a.0));
                    }
                    let first = roots.iter().position(|&(_, i)| cuts(i)).unwrap_or(0);
                    let restarts = !reached(roots[first].1);
                    if restarts {
                        // the roots after a restart are found again from there
                        for &(_, i) in &roots[first + 1..] {
                            count[i] -= 1;
                        }
                    }
                    roots.truncate(first + 1);
                }
                for &(r, i) in &roots {
                    dense.eval(r, &mut y_tmp);
                    sol.t_events[i].push(r);
                    sol.y_events[i].extend_from_slice(&y_tmp);
                }
                if cut {
                    let (r, i) = *roots.last().expect("a cutting root");
                    t = r;
                    dense.eval(t, &mut y_tmp);
                    y_is_tmp = true;
                    if specs[i].terminal.is_some_and(|m| count[i] >= m) {
                        status = Some(Status::TerminalEvent);
                    } else {
                        status = None;
                        restart_at = Some(i);
                    }
                }
            }
            std::mem::swap(&mut g, &mut g_new);
            if let Some(msg) = events.failure() {
                sol.message = msg; // the accepted steps end at t_old
                break Status::Failed;
            }
        }

        match t_eval {
            None => {
                if let Err(bytes) = reserve_state(&mut sol) {
                    sol.out_of_memory = Some(bytes);
                    sol.message = format!("out of memory: the output could not grow by {bytes} bytes after t = {t_old}");
                    break Status::Failed;
                }
                sol.t.push(t);
                sol.y.extend_from_slice(if y_is_tmp { &y_tmp } else { solver.y() });
            }
            Some(te) => {
                let start = t_eval_i;
                while t_eval_i < te.len() && (if forward { te[t_eval_i] <= t } else { te[t_eval_i] >= t }) {
                    t_eval_i += 1;
                }
                if t_eval_i > start {
                    let dense = match dense_after_step(solver, rhs, t_old) {
                        Ok(d) => d,
                        Err(msg) => {
                            sol.message = msg;
                            break Status::Failed;
                        }
                    };
                    for &ti in &te[start..t_eval_i] {
                        dense.eval(ti, &mut y_tmp);
                        sol.t.push(ti);
                        sol.y.extend_from_slice(&y_tmp);
                    }
                }
            }
        }

        events.accepted(t, if y_is_tmp { &y_tmp } else { solver.y() });
        if let Some(s) = status {
            break s;
        }
        if acc0 + solver.n_accepted() >= max_steps {
            sol.message = max_steps_message(max_steps, acc0 + solver.n_accepted(), solver.t() - t_old, t, t_span);
            break Status::Failed;
        }
        if let Some(i) = restart_at {
            y_restart.copy_from_slice(&y_tmp);
            events.restarted(i, t, &y_restart);
            nfev0 += solver.nfev();
            acc0 += solver.n_accepted();
            rej0 += solver.n_rejected();
            match solver.reset(rhs, t, &y_restart, tf, &restart_opts) {
                Ok(Ok(())) => {}
                Ok(Err(e)) => {
                    sol.message = format!("right-hand side failed at t = {t} (restart after event {i}): {e}");
                    break Status::Failed;
                }
                Err(e) => {
                    sol.message = format!("could not restart at t = {t}: {e}");
                    break Status::Failed;
                }
            }
            for k in 0..ne {
                specs[k] = events.spec(k);
                g[k] = events.g(k, t, &y_restart);
            }
            if let Some(msg) = events.failure() {
                sol.message = msg;
                break Status::Failed;
            }
        }
    };

    sol.status = status;
    match status {
        Status::Finished => sol.message = "The solver successfully reached the end of the integration interval.".into(),
        Status::TerminalEvent => sol.message = "A termination event occurred.".into(),
        Status::Failed => {}
    }
    sol.nfev = nfev0 + solver.nfev();
    sol.n_accepted = acc0 + solver.n_accepted();
    sol.n_rejected = rej0 + solver.n_rejected();
    Ok(sol)
}

/// Room for one more output state (amortized growth, as `push` does), or
/// the bytes the allocator refused.
fn reserve_state(sol: &mut Solution) -> Result<(), usize> {
    let need = |len: usize, extra: usize| len.saturating_add(extra).saturating_mul(8);
    if sol.t.try_reserve(1).is_err() {
        return Err(need(sol.t.len(), 1));
    }
    if sol.y.try_reserve(sol.n).is_err() {
        return Err(need(sol.y.len(), sol.n));
    }
    Ok(())
}

/// The interpolant of the step just taken, or the message of a run whose
/// right-hand side failed while computing it.
fn dense_after_step<'s, R: OdeRhs>(solver: &'s mut Dop853, rhs: &mut R, t_old: f64) -> Result<Dop853Dense<'s>, String> {
    match solver.dense(rhs) {
        Some(Ok(d)) => Ok(d),
        Some(Err(e)) => Err(format!("right-hand side failed in dense output after t = {t_old}: {e}")),
        None => unreachable!("a step was taken"),
    }
}

/// Why a run stopped at its step limit (`Options::max_steps`): the limit,
/// the steps taken, the last step's size (s) and where it ended, and what to
/// do about it. `aerotether.simulation` words the scipy engine's the same.
pub fn max_steps_message(max_steps: usize, taken: usize, h_last: f64, t: f64, t_span: (f64, f64)) -> String {
    format!(
        "max_steps = {max_steps} reached: {taken} steps taken, the last {:.3e} s long, at t = {t:.9e} s \
         of t_span = ({}, {}) s; raise max_steps if the run really needs more steps, check max_step \
         (a limit far below the model's time scales makes every run long), or look for the cause of \
         the tiny steps: a stiff or ill-conditioned model (masses, inertias or stiffnesses spanning \
         many orders of magnitude)",
        h_last.abs(),
        t_span.0,
        t_span.1
    )
}

/// scipy's `find_active_events` for one event.
fn is_active(g: f64, g_new: f64, direction: f64) -> bool {
    let up = g <= 0.0 && g_new >= 0.0;
    let down = g >= 0.0 && g_new <= 0.0;
    (up && direction > 0.0) || (down && direction < 0.0) || ((up || down) && direction == 0.0)
}

/// scipy's `solve_event_equation`: brentq on `g_i(t, sol(t))` over
/// `[t_old, t]`. scipy raises if the ends do not bracket a root; that can
/// only happen when g_new is within rounding of 0 and the interpolant's end
/// value differs from the step's `y` by an ulp; we then take the end with
/// the smaller |g|.
fn locate_event<E: Events>(
    events: &mut E,
    i: usize,
    dense: &Dop853Dense<'_>,
    t_old: f64,
    t: f64,
    y_tmp: &mut [f64],
) -> f64 {
    let mut gi = |tt: f64| {
        dense.eval(tt, y_tmp);
        events.g(i, tt, y_tmp)
    };
    match brentq(&mut gi, t_old, t, 4.0 * EPS, 4.0 * EPS, BRENT_MAXITER) {
        Ok(r) => r,
        Err(BrentError::NoConvergence { x }) => x,
        Err(BrentError::NotBracketed { fa, fb }) => {
            if fa.abs() <= fb.abs() {
                t_old
            } else {
                t
            }
        }
    }
}

fn validate_t_eval(te: &[f64], t0: f64, tf: f64) -> Result<(), SetupError> {
    let (lo, hi) = if t0 <= tf { (t0, tf) } else { (tf, t0) };
    if te.iter().any(|&v| !(v >= lo && v <= hi)) {
        return Err(SetupError::TEvalOutsideSpan);
    }
    let bad = te.windows(2).any(|w| {
        let d = w[1] - w[0];
        (tf > t0 && d <= 0.0) || (tf < t0 && d >= 0.0)
    });
    if bad {
        return Err(SetupError::TEvalNotSorted);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ode::toy::{Kepler, ToyEvent, ToyEvents, VanDerPol};
    use crate::ode::{Atol, NoEvents};

    fn opts(rtol: f64, atol: f64) -> Options {
        Options {
            rtol,
            atol: Atol::Scalar(atol),
            ..Options::default()
        }
    }

    #[test]
    fn kepler_circular_orbit_returns_and_conserves_radius() {
        // Circular orbit of radius 1, mu = 1: period 2 pi.
        let mut s = Dop853::new(4);
        let y0 = [1.0, 0.0, 0.0, 1.0];
        let tp = 2.0 * std::f64::consts::PI;
        let sol = solve_ivp(
            &mut s,
            &mut Kepler { mu: 1.0 },
            &mut NoEvents,
            (0.0, tp),
            &y0,
            &opts(1e-10, 1e-12),
            None,
        )
        .unwrap();
        assert_eq!(sol.status, Status::Finished);
        assert_eq!(*sol.t.last().unwrap(), tp);
        let y = sol.y_last();
        assert!((y[0] - 1.0).abs() < 1e-8 && y[1].abs() < 1e-8, "{y:?}");
        assert_eq!(sol.nfev, 2 + 12 * (sol.n_accepted + sol.n_rejected));
    }

    #[test]
    fn terminal_radius_event_stops_on_the_sphere() {
        // Eccentric orbit from apoapsis r = 1 falling inwards; stop at r = 0.5.
        let mut s = Dop853::new(4);
        let y0 = [1.0, 0.0, 0.0, 0.8];
        let mut ev = ToyEvents(vec![ToyEvent::radius(0.5, -1.0, Some(1))]);
        let sol = solve_ivp(
            &mut s,
            &mut Kepler { mu: 1.0 },
            &mut ev,
            (0.0, 10.0),
            &y0,
            &opts(1e-10, 1e-12),
            None,
        )
        .unwrap();
        assert_eq!(sol.status, Status::TerminalEvent);
        assert_eq!(sol.t_events[0].len(), 1);
        let ye = &sol.y_events[0];
        assert!(((ye[0] * ye[0] + ye[1] * ye[1]).sqrt() - 0.5).abs() < 1e-12);
        assert_eq!(*sol.t.last().unwrap(), sol.t_events[0][0]);
    }

    #[test]
    fn t_eval_and_repeated_events() {
        let mut s = Dop853::new(2);
        let te: Vec<f64> = (0..=20).map(|k| k as f64).collect();
        let mut ev = ToyEvents(vec![ToyEvent::component(0, 0.0, 0.0, None)]);
        let sol = solve_ivp(
            &mut s,
            &mut VanDerPol { mu: 5.0 },
            &mut ev,
            (0.0, 20.0),
            &[2.0, 0.0],
            &opts(1e-8, 1e-10),
            Some(&te),
        )
        .unwrap();
        assert_eq!(sol.t, te);
        assert!(sol.t_events[0].len() >= 2);
        for (k, &tz) in sol.t_events[0].iter().enumerate() {
            assert!(sol.y_events[0][2 * k].abs() < 1e-12, "x at t = {tz}");
        }
    }

    #[test]
    fn bad_t_eval_is_rejected() {
        let mut s = Dop853::new(2);
        let r = solve_ivp(
            &mut s,
            &mut VanDerPol { mu: 5.0 },
            &mut NoEvents,
            (0.0, 1.0),
            &[2.0, 0.0],
            &opts(1e-6, 1e-8),
            Some(&[0.5, 0.2]),
        );
        assert_eq!(r.err(), Some(SetupError::TEvalNotSorted));
        let r = solve_ivp(
            &mut s,
            &mut VanDerPol { mu: 5.0 },
            &mut NoEvents,
            (0.0, 1.0),
            &[2.0, 0.0],
            &opts(1e-6, 1e-8),
            Some(&[1.5]),
        );
        assert_eq!(r.err(), Some(SetupError::TEvalOutsideSpan));
    }

    /// `max_steps` stops a run after that many accepted steps, keeping them,
    /// and a limit the run does not reach changes nothing.
    #[test]
    fn max_steps_stops_the_run_and_keeps_its_steps() {
        let mut s = Dop853::new(2);
        let free = solve_ivp(&mut s, &mut VanDerPol { mu: 5.0 }, &mut NoEvents, (0.0, 20.0), &[2.0, 0.0], &opts(1e-8, 1e-10), None)
            .unwrap();
        assert_eq!(free.status, Status::Finished);
        assert!(free.n_accepted > 20, "{}", free.n_accepted);
        let limited = |k: usize, s: &mut Dop853| {
            let o = Options { max_steps: Some(k), ..opts(1e-8, 1e-10) };
            solve_ivp(s, &mut VanDerPol { mu: 5.0 }, &mut NoEvents, (0.0, 20.0), &[2.0, 0.0], &o, None).unwrap()
        };
        let cut = limited(10, &mut s);
        assert_eq!(cut.status, Status::Failed);
        assert_eq!(cut.n_accepted, 10);
        assert_eq!(cut.t.len(), 11, "t0 and the 10 steps");
        assert_eq!(cut.t[..], free.t[..11], "the same steps as the free run");
        let h = cut.t[10] - cut.t[9];
        assert!(cut.message.starts_with("max_steps = 10 reached: 10 steps taken"), "{}", cut.message);
        assert!(cut.message.contains(&format!("the last {h:.3e} s long, at t = {:.9e} s", cut.t[10])), "{}", cut.message);
        let same = limited(free.n_accepted, &mut s);
        assert_eq!(same, free, "a limit equal to the steps needed is not reached");
        let o = Options { max_steps: Some(0), ..opts(1e-8, 1e-10) };
        let r = solve_ivp(&mut s, &mut VanDerPol { mu: 5.0 }, &mut NoEvents, (0.0, 1.0), &[2.0, 0.0], &o, None);
        assert_eq!(r.err(), Some(SetupError::MaxStepsZero));
    }

    /// A failing rhs keeps the steps taken so far.
    #[test]
    fn rhs_failure_keeps_trajectory() {
        struct FailsAfter(f64);
        impl OdeRhs for FailsAfter {
            type Error = String;
            fn rhs(&mut self, t: f64, y: &[f64], d: &mut [f64]) -> Result<(), String> {
                if t > self.0 {
                    return Err(format!("t = {t} beyond {}", self.0));
                }
                d[0] = -y[0];
                Ok(())
            }
        }
        let mut s = Dop853::new(1);
        let sol = solve_ivp(
            &mut s,
            &mut FailsAfter(0.5),
            &mut NoEvents,
            (0.0, 1.0),
            &[1.0],
            &Options {
                max_step: 0.1,
                ..opts(1e-6, 1e-9)
            },
            None,
        )
        .unwrap();
        assert_eq!(sol.status, Status::Failed);
        assert!(sol.message.contains("beyond 0.5"), "{}", sol.message);
        assert!(sol.t.len() >= 5 && *sol.t.last().unwrap() <= 0.5);
    }

    /// An rhs defined only for y >= 0 (y' = -y, exact solution e^-t),
    /// started with a first step so long that its trial stages reach y < 0:
    /// with `rejects_step` the step is rejected and shrunk, and the run
    /// ends at t = 30 on e^-30 to the tolerance; without it (the default) the
    /// same trial error ends the run at t = 0.
    #[test]
    fn a_trial_stage_outside_the_domain_rejects_the_step() {
        struct HalfLine(bool);
        impl OdeRhs for HalfLine {
            type Error = String;
            fn rhs(&mut self, _t: f64, y: &[f64], d: &mut [f64]) -> Result<(), String> {
                if y[0] < 0.0 {
                    return Err(format!("y = {} < 0", y[0]));
                }
                d[0] = -y[0];
                Ok(())
            }
            fn rejects_step(_e: &String) -> bool {
                true
            }
        }
        struct Strict;
        impl OdeRhs for Strict {
            type Error = String;
            fn rhs(&mut self, t: f64, y: &[f64], d: &mut [f64]) -> Result<(), String> {
                HalfLine(true).rhs(t, y, d)
            }
        }
        let o = Options { first_step: Some(30.0), ..opts(1e-10, 1e-20) };
        let mut s = Dop853::new(1);
        let sol = solve_ivp(&mut s, &mut HalfLine(true), &mut NoEvents, (0.0, 30.0), &[1.0], &o, None).unwrap();
        assert_eq!(sol.status, Status::Finished, "{}", sol.message);
        assert!(sol.n_rejected >= 1);
        let exact = (-30.0f64).exp();
        assert!((sol.y_last()[0] / exact - 1.0).abs() < 1e-7, "{:?} vs {exact}", sol.y_last());
        let sol = solve_ivp(&mut s, &mut Strict, &mut NoEvents, (0.0, 30.0), &[1.0], &o, None).unwrap();
        assert_eq!(sol.status, Status::Failed);
        assert_eq!(sol.t, vec![0.0], "the run ends where it started");
    }
}
