//! Python face of the tether flights (`crate::flight`): `integrate_system`
//! (one trajectory), `integrate_batch` (many in parallel), `cancel_running`
//! and `_max_steps_message` (the step-limit text the scipy engine reuses).
//! Whole trajectories run with the GIL released and can be interrupted by
//! Ctrl-C.
//!
//! `_core.integrate_system(system, y0, t0, t1, *, rtol, atol, max_step,
//! first_step, t_eval, events=None, stop_on_exit=False, tension_limit=None,
//! atmosphere_top=None, user_events=None, max_steps=None)` runs the tether
//! model (`flight::integrate`, one workspace per call) in the Rust DOP853
//! with the GIL released and returns solve_ivp's result fields as a dict
//! (`probes.rs` shows the layout), plus `"event_names"`, `"terminal_event"` (name or None), `"t_last"`
//! and `"y_last"` (the last accepted step), `"model_error"` (the model's
//! error text when that ended the run, else None), `"step_extrema"` (with
//! `t_eval`: {name: (value, t)} over every accepted step,
//! `flight::StepExtrema`; else None). Ctrl-C raises KeyboardInterrupt
//! with `.result`, this dict up to where the run stopped. Events
//! (`aerotether.simulate`'s built-ins, same functions and directions): `impact_probe`,
//! `impact_orbiter`, `impact_tether` (terminal, descending through the
//! surface), `atmosphere_exit` (c.m. rising through `atmosphere_top`, m;
//! terminal if `stop_on_exit`), `tension_limit` (largest spring tension
//! rising through `tension_limit`, N; recorded). `events=None`: the impacts,
//! then `atmosphere_exit` if `atmosphere_top` is given, then `tension_limit`
//! if given, as `simulate` orders them. A model error mid-way ends the run
//! with status -1 and the trajectory so far; so does reaching `max_steps`
//! accepted steps (None: no limit), the message naming it. Before the first
//! step (`flight::start_check`): a mass matrix at y0 that cannot be solved
//! to working precision raises `aerotether.errors.ModelError`; rounding
//! noise that would need far more than `max_steps` steps a ValueError whose
//! message names max_steps.
//!
//! `_core.integrate_batch(systems, y0s, t0, t1, *, rtol, atol, max_step,
//! first_step, stop_on_exit, tension_limit, atmosphere_top, n_threads=None,
//! t_eval=None, max_steps=None)` integrates member k = (systems[k],
//! y0s[k]) for all k in parallel (rayon; `n_threads=None`: all cores) with the GIL released and
//! `events=None`'s events; returns a list of the same dicts. `atol`: a float,
//! one vector for all, or a list of per-member vectors; `tension_limit`,
//! `atmosphere_top`: a value (or None) for all or a list of per-member
//! values. A member that cannot start or fails has status -1 and its reason
//! as "message"; it never affects the others.

use numpy::PyArray1;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use super::convert::{solution_dict, states, AtolArg};
use super::errors::run_error;
use super::system::PySystem;
use crate::flight::{self, Member, Run, RunError, TetherEvent};
use crate::model::params::Params;
use crate::ode::{Atol, Options, Solution, Status};

/// Run `f` (whole trajectories in Rust) on a helper thread with the GIL
/// released, while this thread looks for Ctrl-C every 50 ms. When Python's
/// signal handler raises (KeyboardInterrupt), every run in progress is
/// cancelled ([`flight::cancel_running`]: they stop at their next rhs call),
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
/// ended at its next rhs call ([`flight::cancel_running`]).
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
                        flight::cancel_running();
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
    flight::cancel_running();
}

fn parse_event(name: &str, stop_on_exit: bool, tension_limit: Option<f64>, tension_stop: bool, atmosphere_top: Option<f64>) -> PyResult<TetherEvent> {
    match name {
        "impact_probe" => Ok(TetherEvent::ImpactProbe),
        "impact_orbiter" => Ok(TetherEvent::ImpactOrbiter),
        "impact_tether" => Ok(TetherEvent::ImpactTether),
        "transitions" => Ok(TetherEvent::Transitions),
        "atmosphere_exit" => match atmosphere_top {
            Some(top) => Ok(TetherEvent::AtmosphereExit { top, terminal: stop_on_exit }),
            None => Err(PyValueError::new_err("event \"atmosphere_exit\" needs atmosphere_top (m)")),
        },
        "tension_limit" => match tension_limit {
            Some(limit) => Ok(TetherEvent::TensionLimit { limit, terminal: tension_stop }),
            None => Err(PyValueError::new_err("event \"tension_limit\" needs tension_limit (N)")),
        },
        other => Err(PyValueError::new_err(format!(
            "unknown event {other:?}: expected \"impact_probe\", \"impact_orbiter\", \"impact_tether\", \
             \"atmosphere_exit\", \"tension_limit\" or \"transitions\""
        ))),
    }
}

/// The built-in list with the tension limit's action and the slack
/// transitions (which expand to nothing under the linear law).
fn with_transitions(mut list: Vec<TetherEvent>, tension_stop: bool) -> Vec<TetherEvent> {
    for e in list.iter_mut() {
        if let TetherEvent::TensionLimit { terminal, .. } = e {
            *terminal = tension_stop;
        }
    }
    list.push(TetherEvent::Transitions);
    list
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
fn run_dict<'py>(py: Python<'py>, mut run: Run) -> PyResult<Bound<'py, PyDict>> {
    // the per-segment transitions are reported apart, as "transitions"
    let keep: Vec<bool> = run.events.iter().map(|e| !matches!(e, TetherEvent::Transition { .. })).collect();
    let terminal_index = run.terminal.map(|i| keep[..i].iter().filter(|k| **k).count());
    let mut k = keep.iter();
    run.events.retain(|_| *k.next().unwrap_or(&true));
    let mut k = keep.iter();
    run.sol.t_events.retain(|_| *k.next().unwrap_or(&true));
    let mut k = keep.iter();
    run.sol.y_events.retain(|_| *k.next().unwrap_or(&true));
    let names: Vec<&str> = run.events.iter().map(|e| e.name()).collect();
    let terminal = terminal_index.map(|i| names[i]);
    let n = run.sol.n;
    let tr = PyDict::new(py);
    tr.set_item("t", run.transitions.iter().map(|x| x.0).collect::<Vec<f64>>())?;
    tr.set_item("segment", run.transitions.iter().map(|x| x.1 + 1).collect::<Vec<usize>>())?;
    tr.set_item("taut", run.transitions.iter().map(|x| x.2).collect::<Vec<bool>>())?;
    tr.set_item("y", states(py, std::mem::take(&mut run.transition_states), n, false)?)?;
    let d = solution_dict(py, run.sol)?;
    d.set_item("event_names", names)?;
    d.set_item("terminal_event", terminal)?;
    d.set_item("terminal_index", terminal_index)?;
    d.set_item("transitions", tr)?;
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
            transitions: Vec::new(),
            transition_states: Vec::new(),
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
                    atmosphere_top=None, user_events=None, max_steps=None, tension_stop=false))]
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
    tension_stop: bool,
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
        None => with_transitions(TetherEvent::builtin(stop_on_exit, tension_limit, atmosphere_top), tension_stop),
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
                None => parse_event(e, stop_on_exit, tension_limit, tension_stop, atmosphere_top),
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
        let (run, stop) = run_watched(py, || flight::integrate(p, &y0, (t0, t1), &opts, &list, t_eval))?;
        interrupt = stop;
        run
    } else {
        // the user's functions need the GIL: run in this thread, holding it
        let mut call = |k: usize, t: f64, y: &[f64]| -> Result<f64, String> {
            let g = user[k].0.call1(py, (t, PyArray1::from_slice(py, y))).map_err(|e| e.value(py).to_string())?;
            g.extract::<f64>(py).map_err(|_| format!("returned {}, not a float", g.bind(py).repr().map_or("?".into(), |r| r.to_string())))
        };
        flight::integrate_with(p, &y0, (t0, t1), &opts, &list, t_eval, Some(&mut call))
    }
    .map_err(run_error)?;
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
                    atmosphere_top=PerMember::One(None), n_threads=None, t_eval=None, max_steps=None,
                    tension_stop=false, builtin_events=true))]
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
    tension_stop: bool,
    builtin_events: bool,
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
            events: if builtin_events {
                with_transitions(TetherEvent::builtin(stop_on_exit, limits[k], tops[k]), tension_stop)
            } else {
                Vec::new()
            },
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
    let results = run_interruptible(py, || flight::integrate_batch(&members, (t0, t1), &base, t_eval, n_threads))?;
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

/// Why a run stopped at its step limit, in the Rust driver's words
/// (`ode::max_steps_message`), for the scipy engine's message.
#[pyfunction]
#[pyo3(name = "_max_steps_message")]
fn max_steps_message(max_steps: usize, taken: usize, h_last: f64, t: f64, t_span: (f64, f64)) -> String {
    crate::ode::max_steps_message(max_steps, taken, h_last, t, t_span)
}

/// Register the flight functions in `_core`.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(integrate_system, m)?)?;
    m.add_function(wrap_pyfunction!(integrate_batch, m)?)?;
    m.add_function(wrap_pyfunction!(cancel_running, m)?)?;
    m.add_function(wrap_pyfunction!(max_steps_message, m)?)?;
    Ok(())
}
