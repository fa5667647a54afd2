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
use crate::kinematics::{body_radii, BodyRadii};
use crate::params::Params;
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
                let n = self.p.n_coords();
                let peak = self
                    .p
                    .tether
                    .segments
                    .iter()
                    .enumerate()
                    .map(|(i, s)| {
                        let k = state::rod_x(i);
                        s.stiffness * y[k] + s.damping * y[n + k]
                    })
                    .fold(f64::NEG_INFINITY, f64::max);
                peak - limit
            }
        }
    }
    fn failure(&mut self) -> Option<String> {
        self.failure.clone()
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
}

/// Why a trajectory could not start.
#[derive(Clone, Debug, PartialEq)]
pub enum RunError {
    /// `y0` does not have the system's 2n components.
    StateLength { expected: usize, got: usize },
    Setup(SetupError),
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
    let mut solver = Dop853::new(y0.len());
    let mut model = ModelRhs::new(p);
    let mut ev = TetherEvents::new(p, events.to_vec());
    ev.user = user;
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
/// member has its own), in parallel on `n_threads` threads (`None`: rayon's
/// global pool, one thread per core unless `RAYON_NUM_THREADS` says
/// otherwise). Results are in member order; a member's failure never
/// affects another's result.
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
    match n_threads {
        None => fly_all(),
        Some(1) => members.iter().map(one).collect(), // on the calling thread
        Some(k) => match rayon::ThreadPoolBuilder::new().num_threads(k.max(1)).build() {
            Ok(pool) => pool.install(fly_all),
            Err(e) => {
                let msg = format!("could not start {k} threads: {e}");
                members.iter().map(|_| Err(RunError::Panic(msg.clone()))).collect()
            }
        },
    }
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
