//! Python face of the Rust-native integrators (`rust/integrate/`).
//!
//! `_core.dop853_toy(problem, t_span, y0=None, *, rtol, atol, max_step,
//! first_step, t_eval, events, mu)` integrates a built-in toy problem
//! (`integrate::toy`) entirely in Rust with the GIL released and returns
//! solve_ivp's result fields as a dict, so the tests can run it beside
//! `scipy.integrate.solve_ivp(method="DOP853")`:
//!
//!     {"t": (m,), "y": (n, m), "nfev", "njev", "n_accepted", "n_rejected",
//!      "status", "message", "t_events": [(k_i,)], "y_events": [(k_i, n)]}
//!
//! Problems: "arenstorf" (mu default 0.012277471, y0 default the closed
//! orbit), "vanderpol" (mu default 5, y0 [2, 0]), "kepler" (mu default 1,
//! y0 required). Events: a list of `(kind, value, direction, terminal)`
//! with kind "radius" (`|(y0, y1)| - value`) or "y<k>" (`y[k] - value`),
//! terminal an int (0: not terminal, k: stop at the k-th occurrence).
//!
//! `_core.integrate_system(system, y0, t0, t1, *, rtol, atol, max_step,
//! first_step, t_eval, events=None, stop_on_exit=False, tension_limit=None,
//! atmosphere_top=None, user_events=None, max_steps=None)` runs the tether model (`integrate::tether`, one
//! workspace per call) in the same integrator with the GIL released; same
//! dict, plus `"event_names"`, `"terminal_event"` (name or None), `"t_last"`
//! and `"y_last"` (the last accepted step), `"model_error"` (the model's
//! error text when that ended the run, else None), `"step_extrema"` (with
//! `t_eval`: {name: (value, t)} over every accepted step,
//! `integrate::tether::StepExtrema`; else None). Ctrl-C raises
//! KeyboardInterrupt with `.result`, this dict up to where the run stopped. Events (`aerotether.simulate`'s
//! built-ins, same functions and directions): `impact_probe`,
//! `impact_orbiter`, `impact_tether` (terminal, descending through the
//! surface), `atmosphere_exit` (c.m. rising through `atmosphere_top`, m;
//! terminal if `stop_on_exit`), `tension_limit` (largest spring tension
//! rising through `tension_limit`, N; recorded). `events=None`: the impacts,
//! then `atmosphere_exit` if `atmosphere_top` is given, then `tension_limit`
//! if given, as `simulate` orders them. A model error mid-way ends the run
//! with status -1 and the trajectory so far; so does reaching `max_steps`
//! accepted steps (None: no limit), the message naming it. Before the first
//! step (`tether::start_check`): a mass matrix at y0 that cannot be solved
//! to working precision raises `aerotether.errors.ModelError`; rounding
//! noise that would need far more than `max_steps` steps a ValueError whose
//! message names max_steps.
//!
//! `_core.integrate_batch(systems, y0s, t0, t1, *, rtol, atol, max_step,
//! first_step, stop_on_exit, tension_limit, atmosphere_top, n_threads=None,
//! t_eval=None, max_steps=None)` integrates member k = (systems[k], y0s[k]) for all k in
//! parallel (rayon; `n_threads=None`: all cores) with the GIL released and
//! `events=None`'s events; returns a list of the same dicts. `atol`: a float,
//! one vector for all, or a list of per-member vectors; `tension_limit`,
//! `atmosphere_top`: a value (or None) for all or a list of per-member
//! values. A member that cannot start or fails has status -1 and its reason
//! as "message"; it never affects the others.

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

pyo3::import_exception!(aerotether.errors, ModelError);

use super::system::PySystem;
use crate::integrate::tether::{self, Member, Run, RunError, TetherEvent};
use crate::integrate::toy::{Arenstorf, Kepler, ToyEvent, ToyEvents, VanDerPol};
use crate::integrate::{dot_self, gemm_row, solve_ivp, GemvPlan, Atol, Dop853, OdeRhs, Options, Solution, Status};
use crate::params::Params;

/// Run `f` (whole trajectories in Rust) on a helper thread with the GIL
/// released, while this thread looks for Ctrl-C every 50 ms. When Python's
/// signal handler raises (KeyboardInterrupt), every run in progress is
/// cancelled ([`tether::cancel_running`]: they stop at their next rhs call),
/// the helper is joined and the exception is returned: a Rust run is
/// interrupted like Python code instead of running on to its end.
/// (Signals reach only the main thread; elsewhere the check is a no-op.)
fn run_interruptible<T: Send>(py: Python<'_>, f: impl FnOnce() -> T + Send) -> PyResult<T> {
    match run_watched(py, f)? {
        (_, Some(interrupt)) => Err(interrupt),
        (out, None) => Ok(out),
    }
}

/// [`run_interruptible`] that keeps what the run computed when a signal
/// stopped it: `(result, Some(the KeyboardInterrupt))`, the run having
/// ended at its next rhs call ([`tether::cancel_running`]).
fn run_watched<T: Send>(py: Python<'_>, f: impl FnOnce() -> T + Send) -> PyResult<(T, Option<PyErr>)> {
    use std::sync::mpsc::{channel, RecvTimeoutError};
    use std::time::Duration;

    if !on_main_thread(py) {
        // no signal ever reaches this thread: no watcher, no helper thread
        // (a sweep's flier threads; their driver cancels them on Ctrl-C)
        return Ok((py.detach(f), None));
    }
    let mut interrupt: Option<PyErr> = None;
    let joined = py.detach(|| {
        std::thread::scope(|s| {
            let (done, finished) = channel::<()>();
            let helper = s.spawn(move || {
                let out = f();
                let _ = done.send(());
                out
            });
            while let Err(RecvTimeoutError::Timeout) = finished.recv_timeout(Duration::from_millis(50)) {
                if interrupt.is_none() {
                    if let Err(e) = Python::attach(|py| py.check_signals()) {
                        interrupt = Some(e);
                        tether::cancel_running();
                    }
                }
            }
            helper.join()
        })
    });
    let out = joined.map_err(|_| PyValueError::new_err("the Rust integrator panicked (a bug: please report it)"))?;
    Ok((out, interrupt))
}

/// Whether this is Python's main thread (the one its signal handlers run in).
fn on_main_thread(py: Python<'_>) -> bool {
    let check = || -> PyResult<bool> {
        let threading = py.import("threading")?;
        let current = threading.call_method0("current_thread")?;
        let main = threading.call_method0("main_thread")?;
        Ok(current.is(&main))
    };
    check().unwrap_or(true)
}

/// `_core.cancel_running()`: stop every Rust run in progress in this process
/// (each ends at its next rhs call, as a failed run saying "cancelled").
#[pyfunction]
fn cancel_running() {
    tether::cancel_running();
}

/// `atol` as a float or a sequence of floats.
#[derive(FromPyObject)]
enum AtolArg {
    Scalar(f64),
    Vector(Vec<f64>),
}

impl From<AtolArg> for Atol {
    fn from(a: AtolArg) -> Self {
        match a {
            AtolArg::Scalar(v) => Atol::Scalar(v),
            AtolArg::Vector(v) => Atol::Vector(v),
        }
    }
}

fn parse_events(events: Vec<(String, f64, f64, u32)>) -> PyResult<ToyEvents> {
    let mut out = Vec::with_capacity(events.len());
    for (kind, value, direction, terminal) in events {
        let terminal = (terminal > 0).then_some(terminal);
        let ev = if kind == "radius" {
            ToyEvent::radius(value, direction, terminal)
        } else if let Some(k) = kind.strip_prefix('y').and_then(|s| s.parse::<usize>().ok()) {
            ToyEvent::component(k, value, direction, terminal)
        } else {
            return Err(PyValueError::new_err(format!(
                "unknown event kind {kind:?}: expected \"radius\" or \"y<k>\""
            )));
        };
        out.push(ev);
    }
    Ok(ToyEvents(out))
}

fn run<R: OdeRhs>(
    mut rhs: R,
    events: &mut ToyEvents,
    t_span: (f64, f64),
    y0: &[f64],
    opts: &Options,
    t_eval: Option<&[f64]>,
) -> PyResult<Solution> {
    let mut solver = Dop853::new(y0.len());
    solve_ivp(&mut solver, &mut rhs, events, t_span, y0, opts, t_eval).map_err(|e| PyValueError::new_err(e.to_string()))
}

/// `rows` states of `n`, row by row, as an (n, rows) array (`transpose`) or
/// a (rows, n) one.
fn states<'py>(py: Python<'py>, flat: Vec<f64>, n: usize, transpose: bool) -> PyResult<Bound<'py, PyAny>> {
    let rows = flat.len().checked_div(n).unwrap_or(0);
    let a = Array2::from_shape_vec((rows, n), flat).map_err(|e| PyValueError::new_err(e.to_string()))?;
    let a = if transpose {
        a.reversed_axes().as_standard_layout().into_owned()
    } else {
        a
    };
    Ok(a.into_pyarray(py).into_any())
}

/// Solution fields as solve_ivp names them, plus the step counts.
fn solution_dict<'py>(py: Python<'py>, sol: Solution) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let n = sol.n;
    d.set_item("t", PyArray1::from_vec(py, sol.t))?;
    d.set_item("y", states(py, sol.y, n, true)?)?;
    d.set_item("nfev", sol.nfev)?;
    d.set_item("njev", sol.njev)?;
    d.set_item("n_accepted", sol.n_accepted)?;
    d.set_item("n_rejected", sol.n_rejected)?;
    d.set_item("status", sol.status.code())?;
    d.set_item("message", sol.message)?;
    let te = PyList::empty(py);
    for t in sol.t_events {
        te.append(PyArray1::from_vec(py, t))?;
    }
    let ye = PyList::empty(py);
    for y in sol.y_events {
        ye.append(states(py, y, n, false)?)?;
    }
    d.set_item("t_events", te)?;
    d.set_item("y_events", ye)?;
    Ok(d)
}

/// Integrate a built-in toy problem with the Rust DOP853 (GIL released).
#[pyfunction]
#[pyo3(signature = (problem, t_span, y0=None, *, rtol=1e-3, atol=AtolArg::Scalar(1e-6),
                    max_step=f64::INFINITY, first_step=None, t_eval=None, events=None, mu=None, max_steps=None))]
fn dop853_toy<'py>(
    py: Python<'py>,
    problem: &str,
    t_span: (f64, f64),
    y0: Option<Vec<f64>>,
    rtol: f64,
    atol: AtolArg,
    max_step: f64,
    first_step: Option<f64>,
    t_eval: Option<Vec<f64>>,
    events: Option<Vec<(String, f64, f64, u32)>>,
    mu: Option<f64>,
    max_steps: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let opts = Options {
        rtol,
        atol: atol.into(),
        max_step,
        first_step,
        max_steps,
    };
    let mut ev = parse_events(events.unwrap_or_default())?;
    let need = |default: Option<Vec<f64>>| {
        y0.clone()
            .or(default)
            .ok_or_else(|| PyValueError::new_err(format!("{problem}: y0 is required")))
    };
    let (y0, which) = match problem {
        "arenstorf" => (need(Some(Arenstorf::Y0.to_vec()))?, 0),
        "vanderpol" => (need(Some(vec![2.0, 0.0]))?, 1),
        "kepler" => (need(None)?, 2),
        other => {
            return Err(PyValueError::new_err(format!(
                "unknown problem {other:?}: expected \"arenstorf\", \"vanderpol\" or \"kepler\""
            )))
        }
    };
    let expected = if which == 1 { 2 } else { 4 };
    if y0.len() != expected {
        return Err(PyValueError::new_err(format!(
            "{problem}: y0 must have {expected} components, got {}",
            y0.len()
        )));
    }
    for e in &ev.0 {
        if let crate::integrate::toy::ToyEventKind::Component(k, _) = e.kind {
            if k >= expected {
                return Err(PyValueError::new_err(format!(
                    "event on y{k}: the state has {expected} components"
                )));
            }
        }
    }
    let t_eval = t_eval.as_deref();
    let sol = py.detach(|| match which {
        0 => run(
            Arenstorf {
                mu: mu.unwrap_or(Arenstorf::MU),
            },
            &mut ev,
            t_span,
            &y0,
            &opts,
            t_eval,
        ),
        1 => run(VanDerPol { mu: mu.unwrap_or(5.0) }, &mut ev, t_span, &y0, &opts, t_eval),
        _ => run(Kepler { mu: mu.unwrap_or(1.0) }, &mut ev, t_span, &y0, &opts, t_eval),
    })?;
    solution_dict(py, sol)
}

// ---- the tether model -----------------------------------------------------------

fn parse_event(name: &str, stop_on_exit: bool, tension_limit: Option<f64>, atmosphere_top: Option<f64>) -> PyResult<TetherEvent> {
    match name {
        "impact_probe" => Ok(TetherEvent::ImpactProbe),
        "impact_orbiter" => Ok(TetherEvent::ImpactOrbiter),
        "impact_tether" => Ok(TetherEvent::ImpactTether),
        "atmosphere_exit" => match atmosphere_top {
            Some(top) => Ok(TetherEvent::AtmosphereExit { top, terminal: stop_on_exit }),
            None => Err(PyValueError::new_err("event \"atmosphere_exit\" needs atmosphere_top (m)")),
        },
        "tension_limit" => match tension_limit {
            Some(limit) => Ok(TetherEvent::TensionLimit { limit }),
            None => Err(PyValueError::new_err("event \"tension_limit\" needs tension_limit (N)")),
        },
        other => Err(PyValueError::new_err(format!(
            "unknown event {other:?}: expected \"impact_probe\", \"impact_orbiter\", \"impact_tether\", \
             \"atmosphere_exit\" or \"tension_limit\""
        ))),
    }
}

fn check_threshold(what: &str, v: Option<f64>) -> PyResult<()> {
    match v {
        Some(x) if !x.is_finite() => Err(PyValueError::new_err(format!("{what} must be finite (got {x})"))),
        _ => Ok(()),
    }
}

/// A run as a dict: solve_ivp's fields, `event_names`, `terminal_event`
/// (its name, or None) and `terminal_index` (its position in the event
/// list), `t_last` and `y_last` (the last accepted step).
fn run_dict<'py>(py: Python<'py>, run: Run) -> PyResult<Bound<'py, PyDict>> {
    let names: Vec<&str> = run.events.iter().map(|e| e.name()).collect();
    let terminal = run.terminal.map(|i| names[i]);
    let d = solution_dict(py, run.sol)?;
    d.set_item("event_names", names)?;
    d.set_item("terminal_event", terminal)?;
    d.set_item("terminal_index", run.terminal)?;
    d.set_item("t_last", run.t_last)?;
    d.set_item("y_last", PyArray1::from_vec(py, run.y_last))?;
    d.set_item("model_error", run.model_error)?;
    match run.extrema {
        Some(x) => {
            let e = PyDict::new(py);
            for (name, pair) in x.named() {
                e.set_item(name, pair)?;
            }
            d.set_item("step_extrema", e)?;
        }
        None => d.set_item("step_extrema", py.None())?,
    }
    Ok(d)
}

/// A member that could not run: status -1 and the reason, no output,
/// `"start_failed": True`.
fn failed_dict<'py>(py: Python<'py>, err: &RunError, events: &[TetherEvent], y0: &[f64], t0: f64) -> PyResult<Bound<'py, PyDict>> {
    let n = y0.len();
    let sol = Solution::empty(n, events.len(), Status::Failed, err.to_string());
    let d = run_dict(
        py,
        Run {
            sol,
            events: events.to_vec(),
            t_last: t0,
            y_last: y0.to_vec(),
            terminal: None,
            model_error: None,
            extrema: None,
        },
    )?;
    d.set_item("start_failed", true)?;
    Ok(d)
}

/// Integrate the tether model with the Rust DOP853 (GIL released, unless
/// there are user events). `events` names the built-in events in order;
/// `"user:k"` stands for `user_events[k] = (g, direction, terminal)` with
/// `g(t, y) -> float` a Python callable (called with the GIL, y a new
/// float64 array), `terminal` the count that stops the run or None.
#[pyfunction]
#[pyo3(signature = (system, y0, t0, t1, *, rtol=1e-3, atol=AtolArg::Scalar(1e-6), max_step=f64::INFINITY,
                    first_step=None, t_eval=None, events=None, stop_on_exit=false, tension_limit=None,
                    atmosphere_top=None, user_events=None, max_steps=None))]
fn integrate_system<'py>(
    py: Python<'py>,
    system: &Bound<'py, PySystem>,
    y0: Vec<f64>,
    t0: f64,
    t1: f64,
    rtol: f64,
    atol: AtolArg,
    max_step: f64,
    first_step: Option<f64>,
    t_eval: Option<Vec<f64>>,
    events: Option<Vec<String>>,
    stop_on_exit: bool,
    tension_limit: Option<f64>,
    atmosphere_top: Option<f64>,
    user_events: Option<Vec<(Py<PyAny>, f64, Option<u32>)>>,
    max_steps: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let sys: &PySystem = system.get();
    let user = user_events.unwrap_or_default();
    let p = sys.params();
    if y0.len() != p.state_size() {
        return Err(PyValueError::new_err(
            RunError::StateLength {
                expected: p.state_size(),
                got: y0.len(),
            }
            .to_string(),
        ));
    }
    check_threshold("tension_limit", tension_limit)?;
    check_threshold("atmosphere_top", atmosphere_top)?;
    let list = match events {
        None => TetherEvent::builtin(stop_on_exit, tension_limit, atmosphere_top),
        Some(names) => names
            .iter()
            .map(|e| match e.strip_prefix("user:") {
                Some(k) => {
                    let index: usize = k
                        .parse()
                        .map_err(|_| PyValueError::new_err(format!("event {e:?}: expected \"user:<index>\"")))?;
                    let (_, direction, terminal) = user.get(index).ok_or_else(|| {
                        PyValueError::new_err(format!("event {e:?}: only {} user_events given", user.len()))
                    })?;
                    Ok(TetherEvent::User { index, direction: *direction, terminal: *terminal })
                }
                None => parse_event(e, stop_on_exit, tension_limit, atmosphere_top),
            })
            .collect::<PyResult<Vec<_>>>()?,
    };
    let opts = Options {
        rtol,
        atol: atol.into(),
        max_step,
        first_step,
        max_steps,
    };
    let t_eval = t_eval.as_deref();
    let mut interrupt = None;
    let run = if user.is_empty() {
        let (run, stop) = run_watched(py, || tether::integrate(p, &y0, (t0, t1), &opts, &list, t_eval))?;
        interrupt = stop;
        run
    } else {
        // the user's functions need the GIL: run in this thread, holding it
        let mut call = |k: usize, t: f64, y: &[f64]| -> Result<f64, String> {
            let g = user[k].0.call1(py, (t, PyArray1::from_slice(py, y))).map_err(|e| e.value(py).to_string())?;
            g.extract::<f64>(py).map_err(|_| format!("returned {}, not a float", g.bind(py).repr().map_or("?".into(), |r| r.to_string())))
        };
        tether::integrate_with(p, &y0, (t0, t1), &opts, &list, t_eval, Some(&mut call))
    }
    .map_err(|e| match e {
        // a property of the model, not of the run: aerotether.errors.ModelError
        RunError::IllConditioned { .. } => ModelError::new_err(e.to_string()),
        _ => PyValueError::new_err(e.to_string()),
    })?;
    let d = run_dict(py, run)?;
    if let Some(stop) = interrupt {
        // Ctrl-C: the KeyboardInterrupt carries the run up to where it stopped
        stop.value(py).setattr("result", &d)?;
        return Err(stop);
    }
    Ok(d)
}

/// `atol` of a batch: one value, one vector for all members, or one vector
/// per member.
#[derive(FromPyObject)]
enum BatchAtol {
    Scalar(f64),
    Shared(Vec<f64>),
    PerMember(Vec<Vec<f64>>),
}

/// A threshold for all members, or one per member (None: no such event).
#[derive(FromPyObject)]
enum PerMember {
    One(Option<f64>),
    Each(Vec<Option<f64>>),
}

impl PerMember {
    fn expand(self, what: &str, m: usize) -> PyResult<Vec<Option<f64>>> {
        let v = match self {
            PerMember::One(x) => vec![x; m],
            PerMember::Each(v) if v.len() == m => v,
            PerMember::Each(v) => {
                return Err(PyValueError::new_err(format!(
                    "{what}: {} values for {m} members",
                    v.len()
                )))
            }
        };
        for x in &v {
            check_threshold(what, *x)?;
        }
        Ok(v)
    }
}

/// Integrate many systems in parallel (rayon, GIL released); one result dict
/// per member, in order, as `integrate_system` returns it. A member that
/// cannot start (bad y0 length, non-finite y0, bad atol) or fails mid-way
/// has status -1 and the reason in "message"; the others are unaffected.
#[pyfunction]
#[pyo3(signature = (systems, y0s, t0, t1, *, rtol=1e-3, atol=BatchAtol::Scalar(1e-6), max_step=f64::INFINITY,
                    first_step=None, stop_on_exit=false, tension_limit=PerMember::One(None),
                    atmosphere_top=PerMember::One(None), n_threads=None, t_eval=None, max_steps=None))]
fn integrate_batch<'py>(
    py: Python<'py>,
    systems: Vec<Bound<'py, PySystem>>,
    y0s: Vec<Vec<f64>>,
    t0: f64,
    t1: f64,
    rtol: f64,
    atol: BatchAtol,
    max_step: f64,
    first_step: Option<f64>,
    stop_on_exit: bool,
    tension_limit: PerMember,
    atmosphere_top: PerMember,
    n_threads: Option<usize>,
    t_eval: Option<Vec<f64>>,
    max_steps: Option<usize>,
) -> PyResult<Bound<'py, PyList>> {
    let m = systems.len();
    if y0s.len() != m {
        return Err(PyValueError::new_err(format!("{m} systems but {} initial states", y0s.len())));
    }
    if n_threads == Some(0) {
        return Err(PyValueError::new_err("n_threads must be >= 1 (or None: all cores)"));
    }
    let atols: Vec<Atol> = match atol {
        BatchAtol::Scalar(a) => vec![Atol::Scalar(a); m],
        BatchAtol::Shared(v) => vec![Atol::Vector(v); m],
        BatchAtol::PerMember(v) if v.len() == m => v.into_iter().map(Atol::Vector).collect(),
        BatchAtol::PerMember(v) => {
            return Err(PyValueError::new_err(format!("atol: {} vectors for {m} members", v.len())))
        }
    };
    let limits = tension_limit.expand("tension_limit", m)?;
    let tops = atmosphere_top.expand("atmosphere_top", m)?;
    let params: Vec<&Params> = systems.iter().map(|s| s.get().params()).collect();
    let members: Vec<Member<'_>> = (0..m)
        .map(|k| Member {
            params: params[k],
            y0: &y0s[k],
            atol: atols[k].clone(),
            events: TetherEvent::builtin(stop_on_exit, limits[k], tops[k]),
        })
        .collect();
    let base = Options {
        rtol,
        atol: Atol::Scalar(0.0),
        max_step,
        first_step,
        max_steps,
    };
    let t_eval = t_eval.as_deref();
    let results = run_interruptible(py, || tether::integrate_batch(&members, (t0, t1), &base, t_eval, n_threads))?;
    let out = PyList::empty(py);
    for (k, r) in results.into_iter().enumerate() {
        let d = match r {
            Ok(run) => run_dict(py, run)?,
            Err(e) => failed_dict(py, &e, &members[k].events, members[k].y0, t0)?,
        };
        out.append(d)?;
    }
    Ok(out)
}


// ---- summation-order probe ----------------------------------------------------------
//
// The sums the Rust DOP853 uses in place of numpy's `np.dot` (rust/integrate/
// numpy_order.rs), for tests/test_dop853.py to compare bit for bit with
// numpy on this machine: the exact-step assertions hold only where they agree.

/// Stage rows `k` (s rows of n) as one flat row-major vector.
fn flat_rows(k: &[Vec<f64>]) -> PyResult<(Vec<f64>, usize)> {
    let n = k.first().map_or(0, |r| r.len());
    if k.iter().any(|r| r.len() != n) {
        return Err(PyValueError::new_err("k: rows of different lengths"));
    }
    Ok((k.concat(), n))
}

/// `sum_j coef[j] k[j]` as the Rust DOP853 computes `np.dot(K[:s].T, coef)`
/// (the step loop's compiled kernel, zero coefficients left out).
#[pyfunction]
#[pyo3(name = "_numpy_order_gemv")]
fn numpy_order_gemv(k: Vec<Vec<f64>>, coef: Vec<f64>) -> PyResult<Vec<f64>> {
    if coef.len() > k.len() {
        return Err(PyValueError::new_err("coef: more coefficients than rows of k"));
    }
    let (flat, n) = flat_rows(&k)?;
    let finite: Vec<bool> = k.iter().map(|r| r.iter().all(|v| v.is_finite())).collect();
    let mut out = vec![0.0; n];
    GemvPlan::new(&coef).apply(&flat, n, &finite, &mut out);
    Ok(out)
}

/// One row of `np.dot(D, K)` (16 stage rows) as the Rust dense output sums it.
#[pyfunction]
#[pyo3(name = "_numpy_order_gemm_row")]
fn numpy_order_gemm_row(k: Vec<Vec<f64>>, drow: [f64; 16]) -> PyResult<Vec<f64>> {
    if k.len() != 16 {
        return Err(PyValueError::new_err("k: expected 16 rows"));
    }
    let (flat, n) = flat_rows(&k)?;
    let mut out = vec![0.0; n];
    gemm_row(&flat, &drow, n, &mut out);
    Ok(out)
}

/// `x · x` as the Rust error norm sums it (`np.linalg.norm(x)**2`).
#[pyfunction]
#[pyo3(name = "_numpy_order_dot_self")]
fn numpy_order_dot_self(x: Vec<f64>) -> f64 {
    dot_self(&x)
}

/// Why a run stopped at its step limit, in the Rust driver's words
/// (`integrate::max_steps_message`), for the scipy engine's message.
#[pyfunction]
#[pyo3(name = "_max_steps_message")]
fn max_steps_message(max_steps: usize, taken: usize, h_last: f64, t: f64, t_span: (f64, f64)) -> String {
    crate::integrate::max_steps_message(max_steps, taken, h_last, t, t_span)
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(dop853_toy, m)?)?;
    m.add_function(wrap_pyfunction!(integrate_system, m)?)?;
    m.add_function(wrap_pyfunction!(integrate_batch, m)?)?;
    m.add_function(wrap_pyfunction!(cancel_running, m)?)?;
    m.add_function(wrap_pyfunction!(numpy_order_gemv, m)?)?;
    m.add_function(wrap_pyfunction!(numpy_order_gemm_row, m)?)?;
    m.add_function(wrap_pyfunction!(numpy_order_dot_self, m)?)?;
    m.add_function(wrap_pyfunction!(max_steps_message, m)?)?;
    Ok(())
}
