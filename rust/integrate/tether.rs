//! The tether model (`rhs::rhs_into`) in the Rust DOP853, with the built-in
//! events of `aerotether.simulate`, one trajectory or many in parallel.
//!
//! Units: SI (t in s, lengths in m, tensions in N); state layout SPEC §3.
//!
//! Events (each `g(t, y)`, located where it crosses zero; the same
//! functions, directions and terminal flags as `simulate`'s built-ins):
//!
//! ```text
//!   impact_probe     R_p − R_planet                      falling, terminal
//!   impact_orbiter   |R_orbiter c.m.| − R_planet          falling, terminal
//!   impact_tether    min |R_rod point| − R_planet         falling, terminal
//!   atmosphere_exit  (|R_system c.m.| − R_planet) − top   rising, terminal if stop_on_exit
//!   tension_limit    max_i (k_i x_i + c_i ẋ_i) − limit    rising, recorded only
//! ```
//!
//! Radii come from [`kinematics::body_radii`] (a position-only chain walk),
//! computed once per (t, y) and shared by the events that need them.
//!
//! [`integrate`] runs one trajectory (its own solver and workspace);
//! [`integrate_batch`] runs many with rayon, one solver and workspace per
//! member, each member's failure (bad input, model error, even a panic)
//! kept in its own result.

use std::panic::{catch_unwind, AssertUnwindSafe};

use rayon::prelude::*;

use super::{solve_ivp, Atol, Dop853, EventSpec, Events, OdeRhs, Options, SetupError, Solution, Status};
use std::sync::atomic::{AtomicU64, Ordering};

use crate::error::ModelError;
use crate::forces::springs;
use crate::kinematics::{body_radii, BodyRadii};
use crate::params::Params;
use crate::mass_matrix;
use crate::rhs::{self, Workspace};
use crate::state;

/// The model as an [`OdeRhs`], with its own workspace.
/// The last error it returned is kept (any error ends a run, so that is
/// the reason a run failed).
pub struct ModelRhs<'a> {
    pub p: &'a Params,
    pub ws: Workspace,
    pub last_error: Option<ModelError>,
    /// [`CANCEL_EPOCH`] when the run started: a later one cancels it.
    epoch: u64,
}

impl<'a> ModelRhs<'a> {
    pub fn new(p: &'a Params) -> Self {
        ModelRhs {
            p,
            ws: Workspace::new(p),
            last_error: None,
            epoch: CANCEL_EPOCH.load(Ordering::Relaxed),
        }
    }
}

/// Bumped by [`cancel_running`]; every run started before stops at its next
/// right-hand side evaluation with [`ModelError::Cancelled`]. (A counter
/// rather than a flag: runs started after a cancel are not affected.)
static CANCEL_EPOCH: AtomicU64 = AtomicU64::new(0);

/// Stop every run in progress in this process (the Python bindings call it
/// on Ctrl-C: a trajectory in Rust cannot otherwise be interrupted).
pub fn cancel_running() {
    CANCEL_EPOCH.fetch_add(1, Ordering::Relaxed);
}

impl OdeRhs for ModelRhs<'_> {
    type Error = ModelError;
    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) -> Result<(), ModelError> {
        if CANCEL_EPOCH.load(Ordering::Relaxed) != self.epoch {
            self.last_error = Some(ModelError::Cancelled);
            return Err(ModelError::Cancelled);
        }
        let r = rhs::rhs_into(self.p, &mut self.ws, t, y, dydt);
        if let Err(e) = &r {
            self.last_error = Some(e.clone());
        }
        r
    }
}

/// One built-in event (module docs).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TetherEvent {
    ImpactProbe,
    ImpactOrbiter,
    ImpactTether,
    /// `top`: altitude of the atmosphere's top (m).
    AtmosphereExit { top: f64, terminal: bool },
    /// `limit`: tension (N).
    TensionLimit { limit: f64 },
    /// The `index`-th function of the caller's [`UserEvents`] callback, with
    /// its solve_ivp `direction` and `terminal` count.
    User { index: usize, direction: f64, terminal: Option<u32> },
}

/// A caller's event functions: `(index, t, y) -> g`, or an error message
/// (which stops the run, see [`Events::failure`]).
pub type UserEvents<'a> = dyn FnMut(usize, f64, &[f64]) -> Result<f64, String> + 'a;

impl TetherEvent {
    /// `simulate`'s name for it.
    pub fn name(&self) -> &'static str {
        match self {
            TetherEvent::ImpactProbe => "impact_probe",
            TetherEvent::ImpactOrbiter => "impact_orbiter",
            TetherEvent::ImpactTether => "impact_tether",
            TetherEvent::AtmosphereExit { .. } => "atmosphere_exit",
            TetherEvent::TensionLimit { .. } => "tension_limit",
            TetherEvent::User { .. } => "user",
        }
    }

    /// `simulate`'s built-in list: the three impacts, then `atmosphere_exit`
    /// if there is a `top`, then `tension_limit` if there is a limit.
    pub fn builtin(stop_on_exit: bool, tension_limit: Option<f64>, atmosphere_top: Option<f64>) -> Vec<TetherEvent> {
        let mut v = vec![TetherEvent::ImpactProbe, TetherEvent::ImpactOrbiter, TetherEvent::ImpactTether];
        if let Some(top) = atmosphere_top {
            v.push(TetherEvent::AtmosphereExit { top, terminal: stop_on_exit });
        }
        if let Some(limit) = tension_limit {
            v.push(TetherEvent::TensionLimit { limit });
        }
        v
    }

    fn spec(&self) -> EventSpec {
        match *self {
            TetherEvent::ImpactProbe | TetherEvent::ImpactOrbiter | TetherEvent::ImpactTether => {
                EventSpec::new(-1.0, Some(1))
            }
            TetherEvent::AtmosphereExit { terminal, .. } => EventSpec::new(1.0, terminal.then_some(1)),
            TetherEvent::TensionLimit { .. } => EventSpec::new(1.0, None),
            TetherEvent::User { direction, terminal, .. } => EventSpec::new(direction, terminal),
        }
    }
}

/// The events of one trajectory, with the radii of the last (t, y) cached.
pub struct TetherEvents<'a> {
    p: &'a Params,
    list: Vec<TetherEvent>,
    key_t: f64,
    key_y: Vec<f64>,
    radii: Option<BodyRadii>,
    user: Option<&'a mut UserEvents<'a>>,
    failure: Option<String>,
    /// Watched at every accepted step when `Some` (runs with an output grid).
    pub extrema: Option<StepExtrema>,
}

/// A run's extremes over its start and every accepted step, each as
/// (value, t): what an output grid's samples can miss between them. Radii
/// from the planet centre (m), dynamic pressures (Pa), spring tensions
/// `k x + c ẋ` (N). Steps where the model fails to evaluate are skipped.
#[derive(Clone, Debug, PartialEq)]
pub struct StepExtrema {
    pub min_probe_radius: (f64, f64),
    pub min_orbiter_radius: (f64, f64),
    pub min_cm_radius: (f64, f64),
    pub max_probe_q: (f64, f64),
    pub max_orbiter_q: (f64, f64),
    /// The largest over all springs.
    pub max_tension: (f64, f64),
    /// Spring N's, the one at the orbiter.
    pub max_tension_orbiter: (f64, f64),
}

impl StepExtrema {
    pub fn new() -> Self {
        let (lo, hi) = ((f64::INFINITY, f64::NAN), (f64::NEG_INFINITY, f64::NAN));
        StepExtrema {
            min_probe_radius: lo,
            min_orbiter_radius: lo,
            min_cm_radius: lo,
            max_probe_q: hi,
            max_orbiter_q: hi,
            max_tension: hi,
            max_tension_orbiter: hi,
        }
    }

    /// (name, (value, t)) of each, the names `aerotether` reads.
    pub fn named(&self) -> [(&'static str, (f64, f64)); 7] {
        [
            ("min_probe_radius", self.min_probe_radius),
            ("min_orbiter_radius", self.min_orbiter_radius),
            ("min_cm_radius", self.min_cm_radius),
            ("max_probe_q", self.max_probe_q),
            ("max_orbiter_q", self.max_orbiter_q),
            ("max_tension", self.max_tension),
            ("max_tension_orbiter", self.max_tension_orbiter),
        ]
    }

    fn watch(&mut self, p: &Params, t: f64, y: &[f64]) {
        let Ok(s) = rhs::sample(p, t, y) else { return };
        let low = |x: &mut (f64, f64), v: f64| if v < x.0 { *x = (v, t) };
        let high = |x: &mut (f64, f64), v: f64| if v > x.0 { *x = (v, t) };
        low(&mut self.min_probe_radius, s.probe_radius);
        low(&mut self.min_orbiter_radius, s.orbiter_radius);
        low(&mut self.min_cm_radius, s.cm_r.norm());
        high(&mut self.max_probe_q, s.probe_q);
        high(&mut self.max_orbiter_q, s.orbiter_q);
        let nr = p.n_rods();
        for i in 0..nr {
            let tension = spring_tension(p, y, i);
            high(&mut self.max_tension, tension);
            if i + 1 == nr {
                high(&mut self.max_tension_orbiter, tension);
            }
        }
    }
}

impl Default for StepExtrema {
    fn default() -> Self {
        Self::new()
    }
}

/// Spring `i`'s tension `k x + c ẋ` (N) at state `y` (`springs::tension`).
#[inline]
fn spring_tension(p: &Params, y: &[f64], i: usize) -> f64 {
    let k = state::rod_x(i);
    springs::tension(&p.tether.segments[i], y[k], y[p.n_coords() + k])
}

impl<'a> TetherEvents<'a> {
    pub fn new(p: &'a Params, list: Vec<TetherEvent>) -> Self {
        TetherEvents {
            p,
            list,
            key_t: f64::NAN,
            key_y: Vec::new(),
            radii: None,
            user: None,
            failure: None,
            extrema: None,
        }
    }

    fn radii(&mut self, t: f64, y: &[f64]) -> BodyRadii {
        if let Some(r) = self.radii {
            if t == self.key_t && y == self.key_y.as_slice() {
                return r;
            }
        }
        let r = body_radii(self.p, t, y);
        self.key_t = t;
        self.key_y.clear();
        self.key_y.extend_from_slice(y);
        self.radii = Some(r);
        r
    }
}

impl Events for TetherEvents<'_> {
    fn len(&self) -> usize {
        self.list.len()
    }
    fn spec(&self, i: usize) -> EventSpec {
        self.list[i].spec()
    }
    fn g(&mut self, i: usize, t: f64, y: &[f64]) -> f64 {
        let r = self.p.planet.radius;
        match self.list[i] {
            TetherEvent::ImpactProbe => y[state::IDX_R] - r,
            TetherEvent::ImpactOrbiter => self.radii(t, y).orbiter - r,
            TetherEvent::ImpactTether => self.radii(t, y).tether_min - r,
            TetherEvent::AtmosphereExit { top, .. } => (self.radii(t, y).cm - r) - top,
            TetherEvent::User { index, .. } => {
                if self.failure.is_some() {
                    return f64::NAN;
                }
                let result = match self.user.as_mut() {
                    Some(f) => f(index, t, y),
                    None => Err(format!("user event {index} has no function")),
                };
                result.unwrap_or_else(|e| {
                    self.failure = Some(e);
                    f64::NAN
                })
            }
            TetherEvent::TensionLimit { limit } => {
                let peak = (0..self.p.n_rods()).map(|i| spring_tension(self.p, y, i)).fold(f64::NEG_INFINITY, f64::max);
                peak - limit
            }
        }
    }
    fn failure(&mut self) -> Option<String> {
        self.failure.clone()
    }
    fn accepted(&mut self, t: f64, y: &[f64]) {
        if let Some(x) = self.extrema.as_mut() {
            x.watch(self.p, t, y);
        }
    }
}

/// One trajectory of the model.
#[derive(Clone, Debug, PartialEq)]
pub struct Run {
    pub sol: Solution,
    /// The events, in the order of `sol.t_events`.
    pub events: Vec<TetherEvent>,
    /// Time and state of the last accepted step (on failure: where it
    /// stopped; with `t_eval` this may lie after the last output time).
    pub t_last: f64,
    pub y_last: Vec<f64>,
    /// The event that ended the run (status 1), as an index into `events`.
    pub terminal: Option<usize>,
    /// Status -1 from a model error: its text (`sol.message` wraps it).
    pub model_error: Option<String>,
    /// With `t_eval`: the extremes over every accepted step.
    pub extrema: Option<StepExtrema>,
}

/// Why a trajectory could not start.
#[derive(Clone, Debug, PartialEq)]
pub enum RunError {
    /// `y0` does not have the system's 2n components.
    StateLength { expected: usize, got: usize },
    Setup(SetupError),
    /// The diagonally scaled mass matrix at y0 has a condition number past
    /// [`COND_MAX`]; `masses`: the lightest and heaviest body (name, kg).
    IllConditioned { cond: f64, t0: f64, masses: [(String, f64); 2] },
    /// The rhs's rounding noise at y0 needs about `needed` steps of
    /// `h_noise` s, over `NOISE_MARGIN × max_steps` ([`start_check`]).
    NoiseLimited { max_steps: usize, h_noise: f64, needed: f64, t0: f64, t1: f64, cond: f64 },
    /// A panic inside the model or the integrator (a bug): its message.
    Panic(String),
}

impl std::fmt::Display for RunError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RunError::StateLength { expected, got } => write!(
                f,
                "y0 has {got} components, the system's state has {expected} (2n, n = 9 + 3N)"
            ),
            RunError::Setup(e) => write!(f, "{e}"),
            RunError::IllConditioned { cond, t0, masses: [lo, hi] } => write!(
                f,
                "mass matrix: its condition number at the initial state (t = {t0} s; diagonal \
                 scaled to 1) is {}, past 1/eps = {COND_MAX:.2e}: the masses and inertias \
                 span too many orders of magnitude for double precision (lightest {} = {:.4e} kg, \
                 heaviest {} = {:.4e} kg), so the accelerations would have no correct digit; make \
                 the chain's masses and inertias less disparate",
                if cond.is_finite() { format!("{cond:.2e}") } else { "infinite (not positive definite to working precision)".into() },
                lo.0,
                lo.1,
                hi.0,
                hi.1
            ),
            RunError::NoiseLimited { max_steps, h_noise, needed, t0, t1, cond } => write!(
                f,
                "max_steps = {max_steps} cannot be enough: 0 steps taken; at t = {t0} s the \
                 rounding noise of the equations of motion alone fills the error tolerance at \
                 steps of ~{h_noise:.2e} s, so t_span = ({t0}, {t1}) s would need ~{needed:.2e} \
                 steps (over {NOISE_MARGIN} x max_steps). Likely cause: a stiff or ill-conditioned \
                 model, masses, inertias or stiffnesses spanning many orders of magnitude (condition \
                 number of the diagonally scaled mass matrix {cond:.2e}); make them less disparate, \
                 loosen rtol/atol, or raise max_steps to try anyway"
            ),
            RunError::Panic(m) => write!(f, "internal error (panic) in the Rust integrator: {m}"),
        }
    }
}

impl std::error::Error for RunError {}

impl From<SetupError> for RunError {
    fn from(e: SetupError) -> Self {
        RunError::Setup(e)
    }
}

/// The largest condition number of the diagonally scaled mass matrix at
/// y0 ([`mass_matrix::scaled_condition`]) a run accepts: 1/eps (4.5e15).
/// Beyond it the solve of M q̈ = g has no correct digit (relative error about
/// cond eps >= 1; LAPACK's and `scipy.linalg.solve`'s "singular to working
/// precision", rcond < eps): the equations of motion are rounding noise.
/// Not lower: the heaviest legitimate chains measured reach 8e7 (a 430 t
/// orbiter, the Mars tether in 30 rods), and the step-collapse case 6.5e8,
/// whose cond is no worse than that of systems that integrate well, is
/// caught by the noise probe instead (its stiff spring turns the rounding
/// noise of q̈ into huge accelerations; with a soft spring the same mass
/// matrix integrates in 2 steps).
pub const COND_MAX: f64 = 1.0 / f64::EPSILON;

/// A run is refused at its start when the rounding noise of f at y0 alone
/// would need more than `NOISE_MARGIN × max_steps` steps
/// ([`noise_step`]). DOP853 took 2 to 110 times the probe's step on the five
/// ill-conditioned systems measured (the step-collapse case and its orbiter
/// scaled by 10⁻¹ to 10⁻⁴), so a refused run would have needed about
/// max_steps steps or more.
pub const NOISE_MARGIN: f64 = 100.0;

/// Pairs of state perturbations of [`noise_step`].
const NOISE_PROBES: usize = 3;

/// The step below which the rounding noise of the rhs at (t0, y0) alone
/// fills DOP853's error tolerance: `1 / rms_j(σ_j / (atol_j + rtol |y0_j|))`
/// (s), with σ_j the noise of f_j, from second differences
/// `f(y0 + δ) + f(y0 − δ) − 2 f(y0)` over [`NOISE_PROBES`] perturbations
/// `δ_j = ±2 eps y0_j` (fixed pseudo-random signs; a second difference
/// cancels the smooth response, noise of size σ leaves √6 σ). The error
/// estimate of a step h is h × (a combination of stage derivatives), so
/// noise in f that does not shrink with h fills it at h ≈ this step: a
/// step-size collapse. Infinite if f has no measurable noise; `None` if the
/// rhs fails at y0 (the integrator then reports that). 7 rhs evaluations.
pub fn noise_step(p: &Params, t0: f64, y0: &[f64], rtol: f64, atol: &[f64]) -> Option<f64> {
    let n2 = y0.len();
    let mut ws = Workspace::new(p);
    let (mut f0, mut fp, mut fm) = (vec![0.0; n2], vec![0.0; n2], vec![0.0; n2]);
    rhs::rhs_into(p, &mut ws, t0, y0, &mut f0).ok()?;
    let mut var = vec![0.0; n2];
    let mut yp = y0.to_vec();
    let mut ym = y0.to_vec();
    let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
    for _ in 0..NOISE_PROBES {
        for j in 0..n2 {
            state = state.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1_442_695_040_888_963_407);
            let d = if state >> 63 == 1 { 2.0 } else { -2.0 } * f64::EPSILON * y0[j];
            yp[j] = y0[j] + d;
            ym[j] = y0[j] - d;
        }
        rhs::rhs_into(p, &mut ws, t0, &yp, &mut fp).ok()?;
        rhs::rhs_into(p, &mut ws, t0, &ym, &mut fm).ok()?;
        for j in 0..n2 {
            let s2 = fp[j] + fm[j] - 2.0 * f0[j];
            var[j] += s2 * s2 / 6.0;
        }
    }
    let rtol = rtol.max(100.0 * f64::EPSILON); // as the solver raises it
    let e2 = (0..n2)
        .map(|j| var[j] / NOISE_PROBES as f64 / (atol[j] + rtol * y0[j].abs()).powi(2))
        .sum::<f64>()
        / n2 as f64;
    Some(if e2 > 0.0 { 1.0 / e2.sqrt() } else { f64::INFINITY })
}

/// The checks at the start of a run, before any step: the mass matrix at
/// y0 must be solvable to working precision ([`COND_MAX`]), and with a step
/// limit, the rhs's rounding noise must not already demand far more steps
/// than it allows ([`NOISE_MARGIN`]). A state the model refuses, or options
/// the solver refuses, pass here: the integrator reports them as before.
/// Cost: one mass matrix and its eigenvalues, 7 rhs evaluations (~30 µs at
/// N = 3, against ~15 000 rhs evaluations of a Mars pass).
pub fn start_check(p: &Params, t_span: (f64, f64), y0: &[f64], opts: &Options) -> Result<(), RunError> {
    let n = p.n_coords();
    let (t0, t1) = t_span;
    if y0.len() != 2 * n || !t0.is_finite() || !t1.is_finite() || rhs::check_state(p, t0, y0).is_err() {
        return Ok(());
    }
    let mut ws = Workspace::new(p);
    let mut m = vec![0.0; n * n];
    if mass_matrix::mass_matrix_into(p, &mut ws, t0, y0, &mut m).is_err() {
        return Ok(());
    }
    let cond = mass_matrix::scaled_condition(&m, n);
    if cond > COND_MAX {
        return Err(RunError::IllConditioned { cond, t0, masses: p.mass_range() });
    }
    let Some(max_steps) = opts.max_steps else { return Ok(()) };
    let atol = match &opts.atol {
        Atol::Scalar(a) => vec![*a; 2 * n],
        Atol::Vector(v) if v.len() == 2 * n => v.clone(),
        Atol::Vector(_) => return Ok(()),
    };
    if atol.iter().any(|a| !(*a >= 0.0)) || !(opts.rtol > 0.0) {
        return Ok(());
    }
    let Some(h_noise) = noise_step(p, t0, y0, opts.rtol, &atol) else { return Ok(()) };
    let needed = (t1 - t0).abs() / h_noise;
    if needed > NOISE_MARGIN * max_steps as f64 {
        return Err(RunError::NoiseLimited { max_steps, h_noise, needed, t0, t1, cond });
    }
    Ok(())
}


/// Integrate the model from `y0` over `t_span` with `events`, as
/// `simulate(..., engine="rust")` needs it (a fresh solver and workspace).
pub fn integrate(
    p: &Params,
    y0: &[f64],
    t_span: (f64, f64),
    opts: &Options,
    events: &[TetherEvent],
    t_eval: Option<&[f64]>,
) -> Result<Run, RunError> {
    integrate_with(p, y0, t_span, opts, events, t_eval, None)
}

/// [`integrate`] with the caller's functions for the
/// [`TetherEvent::User`] entries of `events`.
pub fn integrate_with<'a>(
    p: &'a Params,
    y0: &[f64],
    t_span: (f64, f64),
    opts: &Options,
    events: &[TetherEvent],
    t_eval: Option<&[f64]>,
    user: Option<&'a mut UserEvents<'a>>,
) -> Result<Run, RunError> {
    if y0.len() != p.state_size() {
        return Err(RunError::StateLength {
            expected: p.state_size(),
            got: y0.len(),
        });
    }
    start_check(p, t_span, y0, opts)?;
    let mut solver = Dop853::new(y0.len());
    let mut model = ModelRhs::new(p);
    let mut ev = TetherEvents::new(p, events.to_vec());
    ev.user = user;
    ev.extrema = t_eval.map(|_| StepExtrema::new());
    let sol = solve_ivp(&mut solver, &mut model, &mut ev, t_span, y0, opts, t_eval)?;
    let terminal = (sol.status == Status::TerminalEvent).then(|| terminal_event(&sol, t_span)).flatten();
    let model_error = if sol.status == Status::Failed {
        model.last_error.map(|e| e.to_string())
    } else {
        None
    };
    Ok(Run {
        model_error,
        t_last: solver.t(),
        y_last: solver.y().to_vec(),
        events: events.to_vec(),
        terminal,
        sol,
        extrema: ev.extrema.take(),
    })
}

/// The event that ended a run: roots after the terminating one are dropped,
/// so it is the one with the latest time (in the direction of integration).
fn terminal_event(sol: &Solution, t_span: (f64, f64)) -> Option<usize> {
    let sgn = if t_span.1 >= t_span.0 { 1.0 } else { -1.0 };
    let mut best: Option<(usize, f64)> = None;
    for (i, te) in sol.t_events.iter().enumerate() {
        if let Some(&t) = te.last() {
            if best.is_none_or(|(_, b)| sgn * (t - b) > 0.0) {
                best = Some((i, t));
            }
        }
    }
    best.map(|b| b.0)
}

/// One member of a batch.
#[derive(Clone, Debug)]
pub struct Member<'a> {
    pub params: &'a Params,
    pub y0: &'a [f64],
    pub atol: Atol,
    pub events: Vec<TetherEvent>,
}

/// Integrate every member over the same `t_span` (and `t_eval`) with the
/// same `rtol`, `max_step`, `first_step` (`base.atol` is ignored: each
/// member has its own), in parallel on `n_threads` threads (`None`: one per
/// core unless `RAYON_NUM_THREADS` says otherwise; `Some(1)`: on the calling
/// thread). Results are in member order; a member's failure never affects
/// another's result.
///
/// The threads are a pool of this call's own, which ends with it (never
/// rayon's global pool, whose threads would outlive the call): a process
/// that flew a batch holds no idle Rust threads afterwards, so it can still
/// fork worker processes safely (`aerotether.sweeps._start_method`).
pub fn integrate_batch(
    members: &[Member<'_>],
    t_span: (f64, f64),
    base: &Options,
    t_eval: Option<&[f64]>,
    n_threads: Option<usize>,
) -> Vec<Result<Run, RunError>> {
    let one = |m: &Member<'_>| -> Result<Run, RunError> {
        let opts = Options {
            atol: m.atol.clone(),
            ..base.clone()
        };
        catch_unwind(AssertUnwindSafe(|| integrate(m.params, m.y0, t_span, &opts, &m.events, t_eval)))
            .unwrap_or_else(|e| Err(RunError::Panic(panic_message(&e))))
    };
    // One member per rayon job (`with_max_len(1)`): a free thread can then
    // take any member not yet started. Rayon's default splitting stops at
    // about members / (2 threads) per job, so a thread that ran out of work
    // sat idle while the other flew the rest of its share: 16 Mars members of
    // slightly different lengths ran at 88 % of the 2-thread ideal.
    let fly_all = || members.par_iter().with_max_len(1).map(one).collect();
    if n_threads == Some(1) {
        return members.iter().map(one).collect(); // on the calling thread
    }
    // num_threads(0): rayon's default count (RAYON_NUM_THREADS, else one per core).
    // The pool's threads are joined before returning: dropping a rayon pool
    // only signals its threads to end, and one still exiting when Python
    // forks a sweep worker next was seen as a second OS thread. After the
    // join no thread of this call runs any code (a fork is safe).
    let handles = std::sync::Mutex::new(Vec::new());
    let built = rayon::ThreadPoolBuilder::new()
        .num_threads(n_threads.unwrap_or(0))
        .spawn_handler(|thread| {
            let h = std::thread::Builder::new().spawn(|| thread.run())?;
            handles.lock().unwrap_or_else(|p| p.into_inner()).push(h);
            Ok(())
        })
        .build();
    let out = match built {
        Ok(pool) => pool.install(fly_all), // the pool is dropped here: its threads end ...
        Err(e) => {
            let msg = format!("could not start {} threads: {e}", n_threads.map_or("the".into(), |k| k.to_string()));
            members.iter().map(|_| Err(RunError::Panic(msg.clone()))).collect()
        }
    };
    for h in handles.into_inner().unwrap_or_else(|p| p.into_inner()) {
        let _ = h.join(); // ... and this waits until they have
    }
    out
}

fn panic_message(e: &Box<dyn std::any::Any + Send>) -> String {
    if let Some(s) = e.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = e.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic".to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::testing::all_features;

    /// A state of the all-features model: every rod along the local
    /// vertical, the probe 2 radii out, moving sideways at about circular
    /// speed.
    fn state(p: &Params) -> Vec<f64> {
        let n = p.n_coords();
        let mut y = vec![0.0; 2 * n];
        y[0] = 2.0 * p.planet.radius;
        y[n + 1] = (p.planet.mu / y[0].powi(3)).sqrt();
        y
    }

    fn opts() -> Options {
        Options {
            rtol: 1e-8,
            atol: Atol::Scalar(1e-10),
            ..Options::default()
        }
    }

    /// The Speed issue's "the step loop allocates nothing", counted (a
    /// counting allocator, `crate::alloc_count`): steps, dense output, every
    /// built-in event function and the step extrema, at 3 rods (dense L D Lᵀ)
    /// and 10 (the chain solve), make no allocation once the first step has
    /// sized the event cache.
    #[test]
    fn the_step_loop_allocates_nothing() {
        use crate::alloc_count::count;
        use crate::integrate::dop853::StepStatus;
        for n_rods in [3, 10] {
            let p = all_features(n_rods);
            let y0 = state(&p);
            let mut solver = Dop853::new(y0.len());
            let mut model = ModelRhs::new(&p);
            let mut ev = TetherEvents::new(&p, TetherEvent::builtin(true, Some(1e9), Some(1e6)));
            ev.extrema = Some(StepExtrema::new());
            solver.reset(&mut model, 0.0, &y0, 1e4, &opts()).unwrap().unwrap();
            solver.step(&mut model).unwrap();
            for i in 0..ev.len() {
                ev.g(i, solver.t(), solver.y());
            }
            let mut mid = vec![0.0; y0.len()];
            let (steps, allocs) = count(|| {
                let mut steps = 0;
                while steps < 300 && solver.step(&mut model).unwrap() == StepStatus::Running {
                    let (t, t_old) = (solver.t(), solver.t_old());
                    let y = solver.y();
                    for i in 0..ev.len() {
                        assert!(ev.g(i, t, y).is_finite());
                    }
                    ev.accepted(t, y);
                    solver.dense(&mut model).unwrap().unwrap().eval(0.5 * (t + t_old), &mut mid);
                    steps += 1;
                }
                steps
            });
            assert_eq!(steps, 300, "{n_rods} rods: the run ended early");
            assert_eq!(allocs, 0, "{n_rods} rods: {allocs} allocations in {steps} steps");
        }
    }

    /// A whole trajectory allocates only its setup and the growth of its
    /// output (amortized doubling): flying twice as many steps costs a few
    /// more allocations, not one per step.
    #[test]
    fn a_trajectory_allocates_for_its_output_only() {
        use crate::alloc_count::count;
        let p = all_features(3);
        let y0 = state(&p);
        let ev = TetherEvent::builtin(false, Some(1e9), None);
        let fly = |t1: f64| count(|| integrate(&p, &y0, (0.0, t1), &opts(), &ev, None).unwrap());
        let (short, a_short) = fly(20.0);
        let (long, a_long) = fly(40.0);
        let (k_short, k_long) = (short.sol.t.len(), long.sol.t.len());
        assert!(k_long > k_short + 100, "{k_short} vs {k_long} steps ({:?}, t = {})", long.sol.status, long.t_last);
        // t and y each double about log2(k_long / k_short) ≈ 1 more time
        assert!(a_long <= a_short + 4, "{a_short} allocations for {k_short} steps, {a_long} for {k_long}");
    }

    #[test]
    fn dive_ends_on_an_impact_at_the_surface() {
        let p = all_features(2);
        let mut y0 = state(&p);
        let n = p.n_coords();
        y0[n] = -20.0; // falling fast
        let ev = TetherEvent::builtin(false, None, None);
        let run = integrate(&p, &y0, (0.0, 50.0), &opts(), &ev, None).unwrap();
        assert_eq!(run.sol.status, Status::TerminalEvent);
        let i = run.terminal.unwrap();
        let te = *run.sol.t_events[i].last().unwrap();
        assert_eq!(*run.sol.t.last().unwrap(), te);
        let y = run.sol.y_last();
        let mut evs = TetherEvents::new(&p, ev.clone());
        assert!(evs.g(i, te, y).abs() < 1e-9, "g = {}", evs.g(i, te, y));
    }

    #[test]
    fn user_events_are_located_stop_the_run_and_report_their_errors() {
        let p = all_features(2);
        let y0 = state(&p);
        let mut ev = TetherEvent::builtin(false, None, None);
        ev.push(TetherEvent::User { index: 0, direction: 1.0, terminal: None });
        ev.push(TetherEvent::User { index: 1, direction: 0.0, terminal: Some(2) });
        // g0 = t − 1.25 (one crossing), g1 = sin(2π (t − 1/4)) (roots at 0.25, 0.75, ...)
        let mut f = |k: usize, t: f64, _y: &[f64]| -> Result<f64, String> {
            Ok(if k == 0 { t - 1.25 } else { (2.0 * std::f64::consts::PI * (t - 0.25)).sin() })
        };
        let run = integrate_with(&p, &y0, (0.0, 5.0), &opts(), &ev, None, Some(&mut f)).unwrap();
        assert_eq!(run.sol.status, Status::TerminalEvent);
        assert_eq!(run.terminal, Some(4));
        let (te0, te1) = (&run.sol.t_events[3], &run.sol.t_events[4]);
        assert_eq!(te1.len(), 2);
        assert!((te1[0] - 0.25).abs() < 1e-12 && (te1[1] - 0.75).abs() < 1e-12, "{te1:?}");
        assert!(te0.is_empty(), "t = 1.25 is after the stop at t = 0.75: {te0:?}");
        assert_eq!(*run.sol.t.last().unwrap(), te1[1]);
        // a failing function ends the run with its message, keeping the steps
        // before the one whose events it could not evaluate
        let mut bad = |_k: usize, t: f64, _y: &[f64]| -> Result<f64, String> {
            if t > 0.7 { Err("boom".into()) } else { Ok(-1.0) }
        };
        let ev1 = vec![TetherEvent::User { index: 0, direction: 0.0, terminal: None }];
        let run = integrate_with(&p, &y0, (0.0, 5.0), &opts(), &ev1, None, Some(&mut bad)).unwrap();
        assert_eq!(run.sol.status, Status::Failed);
        assert!(run.sol.message.contains("boom"), "{}", run.sol.message);
        let t_kept = *run.sol.t.last().unwrap();
        assert!(run.sol.t.len() > 1 && t_kept <= 0.7 && run.t_last > 0.7, "{t_kept} {}", run.t_last);
    }

    #[test]
    fn start_check_refuses_a_singular_mass_matrix_and_a_hopeless_step_count() {
        let ev = TetherEvent::builtin(false, None, None);
        // an orbiter 1e20 times heavier (inertia alike) than the rest: the
        // rods' angle modes that leave it in place have ~1e-20 of the inertia
        // of its own, so the scaled M is singular to working precision
        let mut p = all_features(2);
        p.orbiter.mass *= 1e20;
        p.orbiter.inertia *= 1e20;
        let y0 = state(&p);
        match integrate(&p, &y0, (0.0, 1.0), &opts(), &ev, None) {
            Err(e @ RunError::IllConditioned { .. }) => {
                let m = e.to_string();
                assert!(m.starts_with("mass matrix: its condition number") && m.contains("heaviest orbiter"), "{m}");
            }
            other => panic!("expected IllConditioned, got {other:?}"),
        }
        // the plain model: noise-free to ~1e-12 relative; one step allowed
        // for 1e12 s cannot do (the probe's step is far below 1e10 s)
        let p = all_features(2);
        let y0 = state(&p);
        let one = Options { max_steps: Some(1), ..opts() };
        match integrate(&p, &y0, (0.0, 1e12), &one, &ev, None) {
            Err(e @ RunError::NoiseLimited { .. }) => {
                assert!(e.to_string().starts_with("max_steps = 1 cannot be enough: 0 steps taken"), "{e}")
            }
            other => panic!("expected NoiseLimited, got {other:?}"),
        }
        // and with enough steps for its span it runs as without a limit
        let free = integrate(&p, &y0, (0.0, 1.0), &opts(), &ev, None).unwrap();
        let ample = Options { max_steps: Some(free.sol.n_accepted), ..opts() };
        assert_eq!(integrate(&p, &y0, (0.0, 1.0), &ample, &ev, None).unwrap(), free);
    }

    #[test]
    fn tension_events_are_recorded_and_batch_matches_single_runs() {
        let p = all_features(3);
        let y0 = state(&p);
        let mut y_bad = y0.clone();
        y_bad.pop();
        let ev = TetherEvent::builtin(false, Some(0.5), Some(1e6));
        let single = integrate(&p, &y0, (0.0, 5.0), &opts(), &ev, None).unwrap();
        assert_eq!(single.sol.status, Status::Finished);
        let ti = ev.iter().position(|e| e.name() == "tension_limit").unwrap();
        assert!(!single.sol.t_events[ti].is_empty());
        let members: Vec<Member<'_>> = (0..5)
            .map(|k| Member {
                params: &p,
                y0: if k == 2 { &y_bad } else { &y0 },
                atol: Atol::Scalar(1e-10),
                events: ev.clone(),
            })
            .collect();
        for threads in [Some(1), Some(2), None] {
            let out = integrate_batch(&members, (0.0, 5.0), &opts(), None, threads);
            assert_eq!(out.len(), 5);
            for (k, r) in out.iter().enumerate() {
                if k == 2 {
                    let e = r.as_ref().unwrap_err();
                    assert!(matches!(e, RunError::StateLength { .. }), "{e}");
                } else {
                    assert_eq!(r.as_ref().unwrap(), &single);
                }
            }
        }
    }
}
