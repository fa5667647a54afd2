//! The tether model in the generic DOP853: one trajectory (this file), with
//! `aerotether.simulate`'s built-in events ([`events`]), the extremes over
//! every step ([`extrema`]), the checks before the first step ([`start`]),
//! many trajectories in parallel ([`batch`]) and the cancellation of runs in
//! progress ([`cancel`]). Uses `ode`, `equations` and `model`.
//!
//! Units: SI (t in s, lengths in m, tensions in N); state layout
//! docs/conventions.md §3.

pub mod batch;
pub mod cancel;
pub mod error;
pub mod events;
pub mod extrema;
pub mod start;

use std::fmt;

pub use batch::{integrate_batch, Member};
pub use cancel::{CancelToken, Cancelled};
pub use error::RunError;
pub use events::{TetherEvent, TetherEvents, UserEvents};
pub use extrema::StepExtrema;
pub use start::{noise_step, start_check, COND_MAX, NOISE_MARGIN};

use crate::equations::assembly::Workspace;
use crate::equations::rhs::rhs_into;
use crate::model::error::ModelError;
use crate::model::params::Params;
use crate::ode::{solve_ivp, Dop853, OdeRhs, Options, Solution, Status};

/// Why the model's right-hand side stopped a run: the model failed, or the
/// run was cancelled.
#[derive(Clone, Debug, PartialEq)]
pub enum RhsError {
    Model(ModelError),
    Cancelled(Cancelled),
}

impl fmt::Display for RhsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RhsError::Model(e) => e.fmt(f),
            RhsError::Cancelled(e) => e.fmt(f),
        }
    }
}

impl std::error::Error for RhsError {}

/// The model as an [`OdeRhs`], with its own workspace.
/// The last error it returned is kept (the error that ended a run is its
/// reason; a model error in a rejected trial stage is replaced by the next).
pub struct ModelRhs<'a> {
    pub p: &'a Params,
    pub ws: Workspace,
    pub last_error: Option<RhsError>,
    /// The run's call's token: cancelling it stops the run at its next
    /// evaluation.
    cancel: CancelToken,
}

impl<'a> ModelRhs<'a> {
    /// The model with a token nobody cancels.
    pub fn new(p: &'a Params) -> Self {
        Self::with_cancel(p, CancelToken::new())
    }

    pub fn with_cancel(p: &'a Params, cancel: CancelToken) -> Self {
        ModelRhs { p, ws: Workspace::new(p), last_error: None, cancel }
    }
}

impl OdeRhs for ModelRhs<'_> {
    type Error = RhsError;
    /// A state outside the model's domain ([`ModelError::is_outside_domain`]:
    /// R_p <= 0, a density overflow, ...) at a trial stage says the step was
    /// too long, not that the run is over: the solver rejects the step and
    /// shrinks it. A coordinate singularity or a cancellation ends the run.
    fn rejects_step(e: &RhsError) -> bool {
        matches!(e, RhsError::Model(m) if m.is_outside_domain())
    }
    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) -> Result<(), RhsError> {
        let r = match self.cancel.check() {
            Err(c) => Err(RhsError::Cancelled(c)),
            Ok(()) => rhs_into(self.p, &mut self.ws, t, y, dydt).map_err(RhsError::Model),
        };
        if let Err(e) = &r {
            self.last_error = Some(e.clone());
        }
        r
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
    /// The slack/taut transitions: (t, segment 0-based, came taut), and
    /// the states there, row by row (`TetherEvents::transitions`).
    pub transitions: Vec<(f64, usize, bool)>,
    pub transition_states: Vec<f64>,
    /// The run was stopped by its call's [`CancelToken`] (status -1).
    pub cancelled: bool,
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
    integrate_with(p, y0, t_span, opts, events, t_eval, None, &CancelToken::new())
}

/// [`integrate`] with the caller's functions for the
/// [`TetherEvent::User`] entries of `events`, and the call's cancel token
/// (checked after the start checks and before every rhs evaluation).
#[allow(clippy::too_many_arguments)]
pub fn integrate_with<'a>(
    p: &'a Params,
    y0: &[f64],
    t_span: (f64, f64),
    opts: &Options,
    events: &[TetherEvent],
    t_eval: Option<&[f64]>,
    user: Option<&'a mut UserEvents<'a>>,
    cancel: &CancelToken,
) -> Result<Run, RunError> {
    if y0.len() != p.state_size() {
        return Err(RunError::StateLength {
            expected: p.state_size(),
            got: y0.len(),
        });
    }
    cancel.check().map_err(|_| RunError::Cancelled)?;
    start_check(p, t_span, y0, opts)?;
    cancel.check().map_err(|_| RunError::Cancelled)?;
    let mut solver = Dop853::new(y0.len());
    let mut model = ModelRhs::with_cancel(p, cancel.clone());
    let events = TetherEvent::expand(events, p);
    let mut ev = TetherEvents::new(p, events.clone());
    ev.prime(y0);
    ev.user = user;
    ev.extrema = t_eval.map(|_| StepExtrema::new());
    let sol = solve_ivp(&mut solver, &mut model, &mut ev, t_span, y0, opts, t_eval)?;
    if let Some(bytes) = sol.out_of_memory {
        return Err(RunError::OutOfMemory { what: "the steps", bytes });
    }
    let terminal = (sol.status == Status::TerminalEvent).then(|| terminal_event(&sol, t_span)).flatten();
    let cancelled = sol.status == Status::Failed && matches!(model.last_error, Some(RhsError::Cancelled(_)));
    let model_error = if sol.status == Status::Failed {
        model.last_error.map(|e| e.to_string())
    } else {
        None
    };
    Ok(Run {
        model_error,
        t_last: solver.t(),
        y_last: solver.y().to_vec(),
        events,
        terminal,
        sol,
        extrema: ev.extrema.take(),
        transitions: std::mem::take(&mut ev.transitions),
        transition_states: std::mem::take(&mut ev.transition_states),
        cancelled,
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

#[cfg(test)]
pub(crate) mod testing {
    //! The state and options the flight tests share.
    use crate::model::params::Params;
    use crate::ode::{Atol, Options};

    /// A state of the all-features model: every rod along the local
    /// vertical, the probe 2 radii out, moving sideways at about circular
    /// speed.
    pub(crate) fn state(p: &Params) -> Vec<f64> {
        let n = p.n_coords();
        let mut y = vec![0.0; 2 * n];
        y[0] = 2.0 * p.planet.radius;
        y[n + 1] = (p.planet.mu / y[0].powi(3)).sqrt();
        y
    }

    pub(crate) fn opts() -> Options {
        Options {
            rtol: 1e-8,
            atol: Atol::Scalar(1e-10),
            ..Options::default()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::flight::testing::{opts, state};
    use crate::model::params::testing::all_features;
    use crate::ode::Events;

    /// "The step loop allocates nothing", counted (a counting allocator,
    /// `crate::alloc_count`): steps, dense output, every built-in event
    /// function and the step extrema, at 3 rods (dense L D Lᵀ) and 10 (the
    /// chain solve), make no allocation once the first step has sized the
    /// event cache.
    #[test]
    fn the_step_loop_allocates_nothing() {
        use crate::alloc_count::count;
        use crate::ode::dop853::StepStatus;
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
        let run = integrate_with(&p, &y0, (0.0, 5.0), &opts(), &ev, None, Some(&mut f), &CancelToken::new()).unwrap();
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
        let run = integrate_with(&p, &y0, (0.0, 5.0), &opts(), &ev1, None, Some(&mut bad), &CancelToken::new()).unwrap();
        assert_eq!(run.sol.status, Status::Failed);
        assert!(run.sol.message.contains("boom"), "{}", run.sol.message);
        let t_kept = *run.sol.t.last().unwrap();
        assert!(run.sol.t.len() > 1 && t_kept <= 0.7 && run.t_last > 0.7, "{t_kept} {}", run.t_last);
    }
}
