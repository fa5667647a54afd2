//! `aerotether._core.System`: the model behind a Python face.
//!
//! Built from the canonical parameter dictionary (docs/dev-interfaces.md);
//! any missing or mistyped key raises `aerotether.errors.ModelError` naming
//! its dotted path ("probe.inertia: expected a 3x3 list of numbers"), and the
//! Rust invariants of [`Params::validate`] are checked again. Methods:
//! `rhs(t, y)` (a new float64 array each call: scipy keeps it),
//! `mass_matrix(y, t=0)`, `energy(y, t=0)`, `spring_tensions(y)`,
//! `sample_summary(t, y)` (the per-sample quantities of a sweep's summary),
//! `state_labels()`, properties `n_rods`, `n_coords`, `state_size`.
//!
//! For other Rust bindings (e.g. `ode.rs`, the native integrator): take a
//! `&PySystem` (`obj.cast::<PySystem>()?.get()`, the class is `frozen`) and
//! call the pure-Rust side:
//!
//! ```ignore
//! let sys: &PySystem = bound.get();
//! let p: &Params = sys.params();
//! let mut ws: Workspace = sys.new_workspace();      // one per thread / per solve
//! crate::rhs::rhs_into(p, &mut ws, t, &y, &mut dydt)?;   // no allocation
//! // or sys.rhs_into(t, &y, &mut dydt), which locks the System's own workspace
//! ```
//!
//! The System's own workspace sits behind a `Mutex` so the class is `Sync`.

use std::sync::Mutex;

use nalgebra::{Matrix3, Vector3};
use numpy::ndarray::Array2;
use numpy::{AllowTypeChange, IntoPyArray, PyArray1, PyArray2, PyArrayDescrMethods, PyArrayLikeDyn, PyArrayMethods, PyUntypedArray, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyList, PyString};

use crate::error::ModelError as CoreError;
use crate::integrate::{tether, Atol, Options};
use crate::params::{Atmosphere, EndBody, Params, Planet, Plate, Segment, Sphere, Tether};
use crate::rhs::{self, Workspace};
use crate::{mass_matrix, state};

pyo3::import_exception!(aerotether.errors, ModelError);

/// A result computed from a finite state can still overflow (a stretch of
/// 1e300 m, a probe at the planet centre): refuse it, naming the input.
fn finite_out(what: &str, vals: &[f64]) -> PyResult<()> {
    match vals.iter().find(|v| !v.is_finite()) {
        None => Ok(()),
        Some(v) => Err(ModelError::new_err(format!(
            "y: the state is outside the model's range: its {what} is not finite ({v}); check \
             the entries' units (m, rad, m/s, rad/s; R_p from the planet centre)"
        ))),
    }
}

fn to_py(e: CoreError) -> PyErr {
    ModelError::new_err(e.to_string())
}

fn perr(field: &str, msg: &str) -> CoreError {
    CoreError::param(field, msg)
}

// ---- reading the canonical dictionary ----------------------------------------

fn as_dict<'py>(obj: &Bound<'py, PyAny>, field: &str) -> Result<Bound<'py, PyDict>, CoreError> {
    obj.cast::<PyDict>().map(|d| d.clone()).map_err(|_| perr(field, "expected a table (dict)"))
}

fn join(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_string()
    } else {
        format!("{path}.{key}")
    }
}

/// `d[key]`, `None` if absent or None.
fn opt<'py>(d: &Bound<'py, PyDict>, path: &str, key: &str) -> Result<Option<Bound<'py, PyAny>>, CoreError> {
    match d.get_item(key) {
        Ok(Some(v)) if !v.is_none() => Ok(Some(v)),
        Ok(_) => Ok(None),
        Err(_) => Err(perr(&join(path, key), "could not be read")),
    }
}

fn req<'py>(d: &Bound<'py, PyDict>, path: &str, key: &str) -> Result<Bound<'py, PyAny>, CoreError> {
    opt(d, path, key)?.ok_or_else(|| perr(&join(path, key), "missing"))
}

fn number(v: &Bound<'_, PyAny>, field: &str) -> Result<f64, CoreError> {
    if v.is_instance_of::<PyBool>() || v.is_instance_of::<PyString>() {
        return Err(perr(field, "expected a number"));
    }
    v.extract::<f64>().map_err(|_| perr(field, "expected a number"))
}

fn num(d: &Bound<'_, PyDict>, path: &str, key: &str) -> Result<f64, CoreError> {
    number(&req(d, path, key)?, &join(path, key))
}

fn numbers(v: &Bound<'_, PyAny>, len: usize) -> Option<Vec<f64>> {
    if v.is_instance_of::<PyString>() {
        return None;
    }
    let it = v.try_iter().ok()?;
    let mut out = Vec::with_capacity(len);
    for x in it {
        let x = x.ok()?;
        if x.is_instance_of::<PyBool>() || x.is_instance_of::<PyString>() {
            return None;
        }
        out.push(x.extract::<f64>().ok()?);
    }
    (out.len() == len).then_some(out)
}

fn vec3(v: &Bound<'_, PyAny>, field: &str) -> Result<Vector3<f64>, CoreError> {
    numbers(v, 3).map(|x| Vector3::new(x[0], x[1], x[2])).ok_or_else(|| perr(field, "expected a list of 3 numbers"))
}

fn vec3_or_zero(d: &Bound<'_, PyDict>, path: &str, key: &str) -> Result<Vector3<f64>, CoreError> {
    match opt(d, path, key)? {
        Some(v) => vec3(&v, &join(path, key)),
        None => Ok(Vector3::zeros()),
    }
}

fn mat3(v: &Bound<'_, PyAny>, field: &str) -> Result<Matrix3<f64>, CoreError> {
    let bad = || perr(field, "expected a 3x3 list of numbers");
    if v.is_instance_of::<PyString>() {
        return Err(bad());
    }
    let rows: Vec<Bound<'_, PyAny>> = v.try_iter().map_err(|_| bad())?.collect::<PyResult<_>>().map_err(|_| bad())?;
    if rows.len() != 3 {
        return Err(bad());
    }
    let mut m = Matrix3::zeros();
    for (i, r) in rows.iter().enumerate() {
        let r = numbers(r, 3).ok_or_else(bad)?;
        for j in 0..3 {
            m[(i, j)] = r[j];
        }
    }
    Ok(m)
}

fn end_body(root: &Bound<'_, PyDict>, name: &str) -> Result<EndBody, CoreError> {
    let d = as_dict(&req(root, "", name)?, name)?;
    let sphere = match opt(&d, name, "sphere")? {
        Some(s) => {
            let path = join(name, "sphere");
            let s = as_dict(&s, &path)?;
            Some(Sphere { cd: num(&s, &path, "cd")?, area: num(&s, &path, "area")? })
        }
        None => None,
    };
    let plate = match opt(&d, name, "plate")? {
        Some(s) => {
            let path = join(name, "plate");
            let s = as_dict(&s, &path)?;
            Some(Plate {
                area: num(&s, &path, "area")?,
                normal: vec3(&req(&s, &path, "normal")?, &join(&path, "normal"))?,
                center: vec3_or_zero(&s, &path, "center")?,
            })
        }
        None => None,
    };
    Ok(EndBody {
        mass: num(&d, name, "mass")?,
        inertia: mat3(&req(&d, name, "inertia")?, &join(name, "inertia"))?,
        attach: vec3_or_zero(&d, name, "attach")?,
        attach_rate: vec3_or_zero(&d, name, "attach_rate")?,
        sphere,
        plate,
    })
}

/// Parameters from the canonical dictionary (never panics).
pub(crate) fn params_from_dict(obj: &Bound<'_, PyAny>) -> Result<Params, CoreError> {
    let root = as_dict(obj, "params")?;
    let pl = as_dict(&req(&root, "", "planet")?, "planet")?;
    let planet = Planet {
        mu: num(&pl, "planet", "mu")?,
        radius: num(&pl, "planet", "radius")?,
        rotation_rate: num(&pl, "planet", "rotation_rate")?,
    };
    let atmosphere = match opt(&root, "", "atmosphere")? {
        Some(a) => {
            let a = as_dict(&a, "atmosphere")?;
            if let Some(k) = opt(&a, "atmosphere", "kind")? {
                match k.extract::<String>() {
                    Ok(s) if s == "exponential" => {}
                    _ => return Err(perr("atmosphere.kind", "expected \"exponential\"")),
                }
            }
            Some(Atmosphere {
                rho_ref: num(&a, "atmosphere", "rho_ref")?,
                h_ref: num(&a, "atmosphere", "h_ref")?,
                scale_height: num(&a, "atmosphere", "scale_height")?,
            })
        }
        None => None,
    };
    let probe = end_body(&root, "probe")?;
    let orbiter = end_body(&root, "orbiter")?;
    let te = as_dict(&req(&root, "", "tether")?, "tether")?;
    let segs = req(&te, "tether", "segments")?;
    let segs = segs.cast::<PyList>().map_err(|_| perr("tether.segments", "expected a list of tables"))?;
    let mut segments = Vec::with_capacity(segs.len());
    for (i, s) in segs.iter().enumerate() {
        let path = format!("tether.segments[{i}]");
        let s = as_dict(&s, &path)?;
        segments.push(Segment {
            mass: num(&s, &path, "mass")?,
            length: num(&s, &path, "length")?,
            diameter: num(&s, &path, "diameter")?,
            unstretched: num(&s, &path, "unstretched")?,
            stiffness: num(&s, &path, "stiffness")?,
            damping: num(&s, &path, "damping")?,
        });
    }
    let tether = Tether { cd: num(&te, "tether", "cd")?, segments };
    Params { planet, atmosphere, probe, orbiter, tether }.validate()
}

// ---- state vectors in --------------------------------------------------------

/// Run `f` on `y` as a contiguous f64 slice: zero-copy for a contiguous
/// float64 1-D array, one copy for anything else array-like.
fn with_state<R>(y: &Bound<'_, PyAny>, f: impl FnOnce(&[f64]) -> R) -> PyResult<R> {
    if let Ok(a) = y.cast::<PyArray1<f64>>() {
        if let Ok(ro) = a.try_readonly() {
            if let Ok(s) = ro.as_slice() {
                return Ok(f(s));
            }
            let v: Vec<f64> = ro.as_array().iter().copied().collect();
            return Ok(f(&v));
        }
    }
    let bad = || ModelError::new_err("y: expected a 1-D array of floats");
    refuse_complex(y)?;
    let a: PyArrayLikeDyn<'_, f64, AllowTypeChange> = y.extract().map_err(|_| bad())?;
    if a.ndim() != 1 {
        return Err(ModelError::new_err(format!("y: expected a 1-D array, got {} dimensions", a.ndim())));
    }
    let v: Vec<f64> = a.as_array().iter().copied().collect();
    Ok(f(&v))
}

/// A complex state (an array of complex dtype, or values numpy reads as
/// complex) is a ModelError: numpy's cast to float64 would keep the real
/// parts with only a ComplexWarning. Called on the slow path of
/// [`with_state`] only (a float64 array never gets here).
fn refuse_complex(y: &Bound<'_, PyAny>) -> PyResult<()> {
    let kind = |a: &Bound<'_, PyAny>| a.cast::<PyUntypedArray>().ok().map(|u| u.dtype().kind());
    let k = match kind(y) {
        Some(k) => Some(k),
        // not an array: what numpy would make of it (fails for ragged input,
        // which the extraction then reports)
        None => y.py().import("numpy")?.call_method1("asarray", (y,)).ok().and_then(|a| kind(&a)),
    };
    if k == Some(b'c') {
        return Err(ModelError::new_err(
            "y: complex values; the state is real (m, rad, m/s, rad/s), give a float array \
             (y.real if the imaginary parts are meant to be zero)",
        ));
    }
    Ok(())
}

// ---- the class -----------------------------------------------------------------

/// The hinged-rod tether model for one parameter set.
#[pyclass(name = "System", module = "aerotether._core", frozen)]
pub(crate) struct PySystem {
    pub(crate) params: Params,
    pub(crate) ws: Mutex<Workspace>,
}

// Used by the other bindings (ode.rs), not by this file.
#[allow(dead_code)]
impl PySystem {
    /// The validated parameters.
    /// M(q, t) at a Python state, row-major (n × n), with the System's own
    /// workspace.
    fn mass_matrix_vec(&self, y: &Bound<'_, PyAny>, t: f64) -> PyResult<Vec<f64>> {
        let n = self.params.n_coords();
        with_state(y, |y| {
            let mut ws = self.ws.lock().unwrap_or_else(|e| e.into_inner());
            let mut out = vec![0.0; n * n];
            mass_matrix::mass_matrix_into(&self.params, &mut ws, t, y, &mut out).map(|_| out)
        })?
        .map_err(to_py)
    }

    pub(crate) fn params(&self) -> &Params {
        &self.params
    }

    /// A fresh workspace for `rhs::rhs_into` with these parameters.
    pub(crate) fn new_workspace(&self) -> Workspace {
        Workspace::new(&self.params)
    }

    /// `rhs::rhs_into` on the System's own (locked) workspace.
    pub(crate) fn rhs_into(&self, t: f64, y: &[f64], dydt: &mut [f64]) -> Result<(), CoreError> {
        let mut ws = self.ws.lock().unwrap_or_else(|e| e.into_inner());
        rhs::rhs_into(&self.params, &mut ws, t, y, dydt)
    }
}

/// The time argument `t` (s) of a method: a real number, else a ModelError
/// naming it (pyo3's own conversion raised TypeError); None is t = 0.
fn time_arg(t: Option<&Bound<'_, PyAny>>) -> PyResult<f64> {
    let Some(t) = t else { return Ok(0.0) };
    if let Ok(f) = t.cast_exact::<PyFloat>() {
        return Ok(f.value()); // the common case, without a conversion
    }
    t.extract::<f64>().map_err(|_| {
        let what = t.get_type().name().map_or("?".to_string(), |n| n.to_string());
        ModelError::new_err(format!("t: expected a real number (s), got {what}"))
    })
}

#[pymethods]
impl PySystem {
    #[new]
    fn py_new(canonical: &Bound<'_, PyAny>) -> PyResult<Self> {
        let params = params_from_dict(canonical).map_err(to_py)?;
        let ws = Mutex::new(Workspace::new(&params));
        Ok(PySystem { params, ws })
    }

    /// `dy/dt = [q̇, q̈]` at (t, y); a new float64 array of length 2n.
    fn rhs<'py>(&self, py: Python<'py>, t: &Bound<'py, PyAny>, y: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let t = time_arg(Some(t))?;
        with_state(y, |y| {
            let mut ws = self.ws.lock().unwrap_or_else(|e| e.into_inner());
            let mut out = std::mem::take(&mut ws.buf);
            let r = rhs::rhs_into(&self.params, &mut ws, t, y, &mut out);
            let res = r.map(|_| PyArray1::from_slice(py, &out));
            ws.buf = out;
            res.map_err(to_py)
        })?
    }

    /// The symmetric mass matrix M(q, t), shape (n, n).
    #[pyo3(signature = (y, t = None))]
    fn mass_matrix<'py>(&self, py: Python<'py>, y: &Bound<'py, PyAny>, t: Option<&Bound<'py, PyAny>>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let t = time_arg(t)?;
        let n = self.params.n_coords();
        let m = self.mass_matrix_vec(y, t)?;
        finite_out("mass matrix", &m)?;
        let a = Array2::from_shape_vec((n, n), m).map_err(|e| ModelError::new_err(e.to_string()))?;
        Ok(a.into_pyarray(py))
    }

    /// Total energy T + V (J) at (t, y).
    #[pyo3(signature = (y, t = None))]
    fn energy(&self, y: &Bound<'_, PyAny>, t: Option<&Bound<'_, PyAny>>) -> PyResult<f64> {
        let t = time_arg(t)?;
        let e = with_state(y, |y| rhs::energy(&self.params, t, y))?.map_err(to_py)?;
        finite_out("energy", &[e])?;
        Ok(e)
    }

    /// Spring tensions k_i x_i + c_i ẋ_i (N), shape (N,).
    fn spring_tensions<'py>(&self, py: Python<'py>, y: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let nr = self.params.n_rods();
        let v = with_state(y, |y| {
            let mut out = vec![0.0; nr];
            rhs::spring_tensions(&self.params, y, &mut out).map(|_| out)
        })?
        .map_err(to_py)?;
        finite_out("spring tension", &v)?;
        Ok(PyArray1::from_vec(py, v))
    }

    /// Per-sample summary of a trajectory for sweeps (`rhs::sample`): `t`
    /// (K,) s, `y` (2n, K) with time along the last axis. Returns a dict of
    /// float64 arrays: `probe_radius`, `orbiter_radius` (m, from the planet
    /// centre), `probe_q`, `orbiter_q` (Pa), `cm_r` (3, K) m and `cm_v` (3, K) m/s in
    /// inertial components.
    fn sample_summary<'py>(&self, py: Python<'py>, t: &Bound<'py, PyAny>, y: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyDict>> {
        let tt: PyArrayLikeDyn<'_, f64, AllowTypeChange> =
            t.extract().map_err(|_| ModelError::new_err("t: expected a 1-D array of floats"))?;
        let yy: PyArrayLikeDyn<'_, f64, AllowTypeChange> =
            y.extract().map_err(|_| ModelError::new_err("y: expected a 2-D array of floats"))?;
        let n2 = self.params.state_size();
        if tt.ndim() != 1 || yy.ndim() != 2 || yy.shape()[0] != n2 || yy.shape()[1] != tt.shape()[0] {
            return Err(ModelError::new_err(format!(
                "sample_summary: expected t of shape (K,) and y of shape ({n2}, K), got {:?} and {:?}",
                tt.shape(),
                yy.shape()
            )));
        }
        // owned copies, so the samples are evaluated with the GIL released
        let (tv, ya) = (tt.as_array().to_owned(), yy.as_array().to_owned());
        let params = &self.params;
        let (rp, ro, qp, qo, cr, cv) = py
            .detach(|| {
                let k = tv.len();
                let (mut rp, mut ro, mut qp, mut qo) = (vec![0.0; k], vec![0.0; k], vec![0.0; k], vec![0.0; k]);
                let (mut cr, mut cv) = (Array2::<f64>::zeros((3, k)), Array2::<f64>::zeros((3, k)));
                let mut col = vec![0.0; n2];
                for j in 0..k {
                    for (i, c) in col.iter_mut().enumerate() {
                        *c = ya[[i, j]];
                    }
                    let s = rhs::sample(params, tv[j], &col)?;
                    rp[j] = s.probe_radius;
                    ro[j] = s.orbiter_radius;
                    qp[j] = s.probe_q;
                    qo[j] = s.orbiter_q;
                    for a in 0..3 {
                        cr[[a, j]] = s.cm_r[a];
                        cv[[a, j]] = s.cm_v[a];
                    }
                }
                Ok((rp, ro, qp, qo, cr, cv))
            })
            .map_err(to_py)?;
        let d = PyDict::new(py);
        d.set_item("probe_radius", PyArray1::from_vec(py, rp))?;
        d.set_item("orbiter_radius", PyArray1::from_vec(py, ro))?;
        d.set_item("probe_q", PyArray1::from_vec(py, qp))?;
        d.set_item("orbiter_q", PyArray1::from_vec(py, qo))?;
        d.set_item("cm_r", cr.into_pyarray(py))?;
        d.set_item("cm_v", cv.into_pyarray(py))?;
        Ok(d)
    }

    /// The initial state of a straight, rigidly turning tether with both end
    /// bodies in the default attitude (`crate::initial`, the fast path of
    /// `aerotether.initial.initial_state`): c.m. at `r_c` (m), `v_c` (m/s),
    /// inertial components; tether at `alpha0` (rad) from the local
    /// vertical; spin `w` (rad/s) about the orbit normal; springs
    /// pre-stretched for `load_factor` (1/s²) or unstretched (None); time
    /// `t0` (s). Returns y (2n,), or None where the Python path must decide
    /// (no spin equilibrium, a singular coordinate, a degenerate vector).
    #[pyo3(signature = (r_c, v_c, alpha0, w, load_factor, t0))]
    fn straight_state<'py>(
        &self,
        py: Python<'py>,
        r_c: [f64; 3],
        v_c: [f64; 3],
        alpha0: f64,
        w: f64,
        load_factor: Option<f64>,
        t0: f64,
    ) -> Option<Bound<'py, PyArray1<f64>>> {
        let start = crate::initial::StraightStart {
            r_c: Vector3::from(r_c),
            v_c: Vector3::from(v_c),
            alpha0,
            w,
            load_factor,
            t0,
        };
        crate::initial::straight_state(&self.params, &start).ok().map(|y| PyArray1::from_vec(py, y))
    }

    /// The condition number of the mass matrix at (t, y) with its diagonal
    /// scaled to 1 (`mass_matrix::scaled_condition`; infinite if not positive
    /// definite to working precision).
    #[pyo3(signature = (y, t = 0.0))]
    fn mass_matrix_condition(&self, y: &Bound<'_, PyAny>, t: f64) -> PyResult<f64> {
        let n = self.params.n_coords();
        let m = self.mass_matrix_vec(y, t)?;
        Ok(mass_matrix::scaled_condition(&m, n))
    }

    /// The checks the Rust integrator makes before its first step
    /// (`integrate::tether::start_check`), for the scipy engine: raises
    /// ModelError for a mass matrix that cannot be solved to working
    /// precision; returns the reason (a str) when the rhs's rounding noise
    /// at y0 would need far more than `max_steps` steps, else None.
    /// `max_steps` None skips the noise probe (the scipy engine's implicit
    /// methods, whose error estimates are not DOP853's).
    fn _start_check(&self, y0: Vec<f64>, t0: f64, t1: f64, rtol: f64, atol: Vec<f64>, max_steps: Option<usize>) -> PyResult<Option<String>> {
        let opts = Options { rtol, atol: Atol::Vector(atol), max_steps, ..Options::default() };
        match tether::start_check(&self.params, (t0, t1), &y0, &opts) {
            Ok(()) => Ok(None),
            Err(e @ tether::RunError::IllConditioned { .. }) => Err(ModelError::new_err(e.to_string())),
            Err(e) => Ok(Some(e.to_string())),
        }
    }

    /// N, the number of rods.
    #[getter]
    fn n_rods(&self) -> usize {
        self.params.n_rods()
    }

    /// n = 9 + 3N.
    #[getter]
    fn n_coords(&self) -> usize {
        self.params.n_coords()
    }

    /// 2n.
    #[getter]
    fn state_size(&self) -> usize {
        self.params.state_size()
    }

    /// The 2n state labels ("R_p", ..., "alpha_o3_dot").
    fn state_labels(&self) -> Vec<String> {
        state::state_labels(self.params.n_rods())
    }

    fn __repr__(&self) -> String {
        format!("<aerotether._core.System N={} n={}>", self.params.n_rods(), self.params.n_coords())
    }
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PySystem>()?;
    Ok(())
}
