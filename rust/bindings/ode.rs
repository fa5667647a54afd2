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
//! first_step, t_eval, events=("impact_probe", "impact_orbiter",
//! "impact_tether"))` runs the tether model (`rhs::rhs_into`, one workspace
//! per call) in the same integrator with the GIL released; same dict, plus
//! `"event_names"`. Built-in events, each terminal on a descending crossing
//! (as `aerotether.simulate`'s): `impact_probe` (probe c.m. radius R_p =
//! planet radius), `impact_orbiter` (orbiter c.m.), `impact_tether` (the
//! lowest rod point mass). A model error mid-way ends the run with status
//! -1 and the trajectory so far.

use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use super::system::PySystem;
use crate::error::ModelError;
use crate::integrate::toy::{Arenstorf, Kepler, ToyEvent, ToyEvents, VanDerPol};
use crate::integrate::{solve_ivp, Atol, Dop853, EventSpec, Events, OdeRhs, Options, Solution};
use crate::kinematics::{EndRot, RodRot, ROD_POINTS, V3};
use crate::params::Params;
use crate::rhs::{self, Workspace};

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
    let opts = Options {
        rtol,
        atol: atol.into(),
        max_step,
        first_step,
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

/// The model as an [`OdeRhs`], with its own workspace.
struct ModelRhs<'a> {
    p: &'a Params,
    ws: Workspace,
}

impl OdeRhs for ModelRhs<'_> {
    type Error = ModelError;
    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) -> Result<(), ModelError> {
        rhs::rhs_into(self.p, &mut self.ws, t, y, dydt)
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Impact {
    Probe,
    Orbiter,
    Tether,
}

impl Impact {
    fn parse(name: &str) -> PyResult<Self> {
        match name {
            "impact_probe" => Ok(Impact::Probe),
            "impact_orbiter" => Ok(Impact::Orbiter),
            "impact_tether" => Ok(Impact::Tether),
            other => Err(PyValueError::new_err(format!(
                "unknown event {other:?}: expected \"impact_probe\", \"impact_orbiter\" or \"impact_tether\""
            ))),
        }
    }
}

/// Radii (m, from the planet's centre) of the orbiter c.m. and of the lowest
/// rod point mass, by the chain walk of `rhs::energies` (p frame: e1 radial
/// at the probe). Placeholder until kinematics.rs offers body positions.
fn radii(p: &Params, t: f64, q: &[f64]) -> (f64, f64) {
    let probe = EndRot::new([q[3], q[4], q[5]], [0.0; 3]);
    let mut b_pos = V3::x() * q[0] + probe.rot.t * (p.probe.attach + p.probe.attach_rate * t);
    let mut r_min = f64::INFINITY;
    for (i, seg) in p.tether.segments.iter().enumerate() {
        let k0 = crate::state::rod(i);
        let b = RodRot::new(q[k0], q[k0 + 1], 0.0, 0.0).ax.b;
        for s in ROD_POINTS {
            r_min = r_min.min((b_pos + b * (s * seg.length)).norm());
        }
        b_pos += b * (seg.length + seg.unstretched + q[k0 + 2]);
    }
    let io = crate::state::orbiter(p.n_rods());
    let orb = EndRot::new([q[io], q[io + 1], q[io + 2]], [0.0; 3]);
    let r_o = (b_pos + orb.rot.t * (p.orbiter.attach + p.orbiter.attach_rate * t)).norm();
    (r_o, r_min)
}

/// Surface-impact events: altitude of a body, terminal when it descends
/// through 0.
struct ImpactEvents<'a> {
    p: &'a Params,
    which: Vec<Impact>,
}

impl Events for ImpactEvents<'_> {
    fn len(&self) -> usize {
        self.which.len()
    }
    fn spec(&self, _i: usize) -> EventSpec {
        EventSpec::new(-1.0, Some(1))
    }
    fn g(&mut self, i: usize, t: f64, y: &[f64]) -> f64 {
        let r = self.p.planet.radius;
        match self.which[i] {
            Impact::Probe => y[0] - r,
            Impact::Orbiter => radii(self.p, t, y).0 - r,
            Impact::Tether => radii(self.p, t, y).1 - r,
        }
    }
}

/// Integrate the tether model with the Rust DOP853 (GIL released).
#[pyfunction]
#[pyo3(signature = (system, y0, t0, t1, *, rtol=1e-3, atol=AtolArg::Scalar(1e-6), max_step=f64::INFINITY,
                    first_step=None, t_eval=None,
                    events=vec!["impact_probe".to_string(), "impact_orbiter".to_string(), "impact_tether".to_string()]))]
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
    events: Vec<String>,
) -> PyResult<Bound<'py, PyDict>> {
    let sys: &PySystem = system.get();
    let p = sys.params();
    if y0.len() != p.state_size() {
        return Err(PyValueError::new_err(format!(
            "y0 has {} components, the system's state has {} (2n, n = 9 + 3N)",
            y0.len(),
            p.state_size()
        )));
    }
    let which = events.iter().map(|e| Impact::parse(e)).collect::<PyResult<Vec<_>>>()?;
    let opts = Options {
        rtol,
        atol: atol.into(),
        max_step,
        first_step,
    };
    let t_eval = t_eval.as_deref();
    let sol = py.detach(|| {
        let mut ev = ImpactEvents { p, which };
        let mut model = ModelRhs {
            p,
            ws: sys.new_workspace(),
        };
        let mut solver = Dop853::new(y0.len());
        solve_ivp(&mut solver, &mut model, &mut ev, (t0, t1), &y0, &opts, t_eval)
            .map_err(|e| PyValueError::new_err(e.to_string()))
    })?;
    let d = solution_dict(py, sol)?;
    d.set_item("event_names", events)?;
    Ok(d)
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(dop853_toy, m)?)?;
    m.add_function(wrap_pyfunction!(integrate_system, m)?)?;
    Ok(())
}
