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

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::integrate::toy::{Arenstorf, Kepler, ToyEvent, ToyEvents, VanDerPol};
use crate::integrate::{solve_ivp, Atol, Dop853, OdeRhs, Options, Solution};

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
    solve_ivp(&mut solver, &mut rhs, events, t_span, y0, opts, t_eval)
        .map_err(|e| PyValueError::new_err(e.to_string()))
}

/// `rows` states of `n`, row by row, as an (n, rows) array (`transpose`) or
/// a (rows, n) one.
fn states<'py>(py: Python<'py>, flat: Vec<f64>, n: usize, transpose: bool) -> PyResult<Bound<'py, PyAny>> {
    let rows = if n == 0 { 0 } else { flat.len() / n };
    let a = Array2::from_shape_vec((rows, n), flat).map_err(|e| PyValueError::new_err(e.to_string()))?;
    let a = if transpose { a.reversed_axes().as_standard_layout().into_owned() } else { a };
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
                    max_step=f64::INFINITY, first_step=None, t_eval=None, events=None, mu=None))]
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
) -> PyResult<Bound<'py, PyDict>> {
    let opts = Options { rtol, atol: atol.into(), max_step, first_step };
    let mut ev = parse_events(events.unwrap_or_default())?;
    let need = |default: Option<Vec<f64>>| {
        y0.clone().or(default).ok_or_else(|| PyValueError::new_err(format!("{problem}: y0 is required")))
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
                return Err(PyValueError::new_err(format!("event on y{k}: the state has {expected} components")));
            }
        }
    }
    let t_eval = t_eval.as_deref();
    let sol = py.detach(|| match which {
        0 => run(Arenstorf { mu: mu.unwrap_or(Arenstorf::MU) }, &mut ev, t_span, &y0, &opts, t_eval),
        1 => run(VanDerPol { mu: mu.unwrap_or(5.0) }, &mut ev, t_span, &y0, &opts, t_eval),
        _ => run(Kepler { mu: mu.unwrap_or(1.0) }, &mut ev, t_span, &y0, &opts, t_eval),
    })?;
    solution_dict(py, sol)
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(dop853_toy, m)?)?;
    Ok(())
}
