//! Test probes of the Rust-native solver, registered apart from the
//! production functions by their own [`register`]: `_core.dop853_toy`
//! integrates a built-in toy problem (`ode::toy`) entirely in Rust with the
//! GIL released and returns solve_ivp's result fields as a dict, so the
//! tests can run it beside `scipy.integrate.solve_ivp(method="DOP853")`:
//!
//!     {"t": (m,), "y": (n, m), "nfev", "njev", "n_accepted", "n_rejected",
//!      "status", "message", "t_events": [(k_i,)], "y_events": [(k_i, n)]}
//!
//! Signature: `dop853_toy(problem, t_span, y0=None, *, rtol, atol,
//! max_step, first_step, t_eval, events, mu, max_steps)`. Problems: "arenstorf" (mu default 0.012277471, y0 default the closed
//! orbit), "vanderpol" (mu default 5, y0 [2, 0]), "kepler" (mu default 1,
//! y0 required). Events: a list of `(kind, value, direction, terminal)`
//! with kind "radius" (`|(y0, y1)| - value`) or "y<k>" (`y[k] - value`),
//! terminal an int (0: not terminal, k: stop at the k-th occurrence).

use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::convert::{solution_dict, AtolArg};
use crate::ode::toy::{Arenstorf, Kepler, ToyEvent, ToyEventKind, ToyEvents, VanDerPol};
use crate::ode::{solve_ivp, Dop853, OdeRhs, Options, Solution};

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
        if let ToyEventKind::Component(k, _) = e.kind {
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

/// Register the test probes in `_core`.
pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(dop853_toy, m)?)?;
    Ok(())
}
