//! A generic ODE solver: DOP853 built to scipy's algorithm
//! (`scipy.integrate.solve_ivp(method="DOP853")`, scipy 1.17), with no
//! knowledge of the model it integrates. Same tableau, initial step, error
//! norm, step-size control, dense output and event location as scipy, so a
//! trajectory agrees with scipy's on the same problem to the integration
//! tolerance; the exact rounding of each sum is not scipy's (numpy hands
//! those to a BLAS whose summation order depends on the machine), so step
//! times agree to rounding amplified by the step control, not bit for bit
//! (`tests/flight/test_dop853.py` runs both side by side).
//!
//! Units are whatever the model uses.
//!
//! * [`OdeRhs`]: a model, `dy/dt = f(t, y)`, written into a caller's buffer.
//! * [`Events`]: event functions `g_i(t, y)`, located where they cross zero.
//! * [`Dop853`]: the stepper and its workspace (one per trajectory or per
//!   thread; its step loop does not allocate), with the coefficients of `tableau.rs`.
//! * [`solve_ivp`]: the driver of `scipy.integrate.solve_ivp`: t_eval,
//!   events, terminal events, status and message; [`brentq`] locates events.
//! * [`toy`]: small test problems (Arenstorf orbit, van der Pol, Kepler).

mod brent;
pub mod dop853;
mod solve;
mod tableau;
pub mod toy;

pub use brent::{brentq, BrentError};
pub use dop853::{Dop853, Dop853Dense, StepError, StepStatus};
pub use solve::{max_steps_message, solve_ivp, Solution, Status};

use std::fmt;

/// The right-hand side of `dy/dt = f(t, y)`.
///
/// `rhs` writes `f(t, y)` into `dydt` (same length as `y`, contents on entry
/// unspecified). An `Err` stops the integration with status
/// [`Status::Failed`]; everything computed before it is kept — unless
/// [`rejects_step`](Self::rejects_step) says the error is one of the trial
/// state (outside the model's domain): a trial stage of a step then rejects
/// the step and shrinks it, as a failed error test does, and only an error
/// at an accepted state (or a step shrunk below the spacing of numbers)
/// ends the run.
pub trait OdeRhs {
    type Error: fmt::Display;
    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) -> Result<(), Self::Error>;
    /// Whether `e`, met at a trial stage, only rejects the step (default: no,
    /// every error ends the run).
    fn rejects_step(_e: &Self::Error) -> bool {
        false
    }
}

impl<T: OdeRhs + ?Sized> OdeRhs for &mut T {
    type Error = T::Error;
    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) -> Result<(), Self::Error> {
        (**self).rhs(t, y, dydt)
    }
    fn rejects_step(e: &Self::Error) -> bool {
        T::rejects_step(e)
    }
}

/// How an event is detected and whether it stops the integration: the
/// `direction` and `terminal` attributes of a solve_ivp event function.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EventSpec {
    /// `> 0`: only zero crossings from negative to positive; `< 0`: only
    /// positive to negative; `0`: both.
    pub direction: f64,
    /// Stop the integration at the `n`-th occurrence (`Some(1)` is
    /// `terminal=True`); `None` never stops.
    pub terminal: Option<u32>,
    /// Not in solve_ivp: the step is cut at the event and the solver starts
    /// afresh there (a new initial step), so that no step spans it. For a
    /// kink in the right-hand side (a force law switching), whose error a
    /// step across it would carry. [`Events::restarted`] is then told, and
    /// the specs are read again.
    pub restart: bool,
}

impl EventSpec {
    pub const fn new(direction: f64, terminal: Option<u32>) -> Self {
        Self { direction, terminal, restart: false }
    }

    /// A non-terminal event that restarts the integration at its root.
    pub const fn restarting(direction: f64) -> Self {
        Self { direction, terminal: None, restart: true }
    }
}

/// Event functions `g_i(t, y)`, `i < len()`. An event occurs where `g_i`
/// changes sign within an accepted step; its time is found on the dense
/// output by Brent's method (solve_ivp: `brentq`, xtol = rtol = 4 eps).
pub trait Events {
    fn len(&self) -> usize;
    fn is_empty(&self) -> bool {
        self.len() == 0
    }
    fn spec(&self, i: usize) -> EventSpec;
    fn g(&mut self, i: usize, t: f64, y: &[f64]) -> f64;
    /// An error an event function met (e.g. a user's Python function
    /// raised; its `g` then returned NaN). Checked after the events of the
    /// start and of every step: `Some` ends the run with [`Status::Failed`]
    /// and this message, keeping everything computed before.
    fn failure(&mut self) -> Option<String> {
        None
    }
    /// Called with the start and then every accepted step's end state (the
    /// event's state where a terminal event ends the step): a place to
    /// watch the run between output times.
    fn accepted(&mut self, _t: f64, _y: &[f64]) {}
    /// The integration restarts at `(t, y)`, the root of event `i` (one
    /// whose spec has `restart`); called after `accepted` for that point.
    fn restarted(&mut self, _i: usize, _t: f64, _y: &[f64]) {}
}

/// No events.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoEvents;

impl Events for NoEvents {
    fn len(&self) -> usize {
        0
    }
    fn spec(&self, _i: usize) -> EventSpec {
        unreachable!("NoEvents has no events")
    }
    fn g(&mut self, _i: usize, _t: f64, _y: &[f64]) -> f64 {
        unreachable!("NoEvents has no events")
    }
}

/// Absolute tolerance: one value for all components or one per component.
#[derive(Clone, Debug, PartialEq)]
pub enum Atol {
    Scalar(f64),
    Vector(Vec<f64>),
}

impl From<f64> for Atol {
    fn from(a: f64) -> Self {
        Atol::Scalar(a)
    }
}

impl From<Vec<f64>> for Atol {
    fn from(a: Vec<f64>) -> Self {
        Atol::Vector(a)
    }
}

/// Solver options, with solve_ivp's meaning and defaults.
#[derive(Clone, Debug, PartialEq)]
pub struct Options {
    /// Relative tolerance (raised to `100 eps` if smaller, as scipy does).
    pub rtol: f64,
    pub atol: Atol,
    /// Largest allowed |step|; `f64::INFINITY` for none.
    pub max_step: f64,
    /// |first step|; `None` lets the solver choose (scipy's
    /// `select_initial_step`).
    pub first_step: Option<f64>,
    /// Most accepted steps a trajectory may take; `None` for no limit
    /// (solve_ivp has none). Reaching it ends the run with
    /// [`Status::Failed`] and a message naming it ([`max_steps_message`]),
    /// the steps so far kept: it bounds the run time and the output (one
    /// state per step without `t_eval`) of a run whose steps collapse.
    pub max_steps: Option<usize>,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            rtol: 1e-3,
            atol: Atol::Scalar(1e-6),
            max_step: f64::INFINITY,
            first_step: None,
            max_steps: None,
        }
    }
}

/// An invalid problem or option, found before the first step (scipy raises
/// `ValueError` for the same cases).
#[derive(Clone, Debug, PartialEq)]
pub enum SetupError {
    /// `y0` has a NaN or infinite component.
    NonFiniteY0,
    /// A vector `atol` whose length is not `len(y0)`.
    AtolShape {
        expected: usize,
        got: usize,
    },
    NegativeAtol,
    MaxStepNotPositive(f64),
    /// `max_steps = Some(0)`.
    MaxStepsZero,
    FirstStepNotPositive(f64),
    FirstStepExceedsBounds {
        first_step: f64,
        interval: f64,
    },
    NonFiniteTime,
    TEvalOutsideSpan,
    TEvalNotSorted,
    /// The output for `t_eval` (`bytes`) could not be allocated.
    OutOfMemory { bytes: usize },
}

impl fmt::Display for SetupError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SetupError::NonFiniteY0 => {
                write!(f, "All components of the initial state `y0` must be finite.")
            }
            SetupError::AtolShape { expected, got } => {
                write!(f, "`atol` has wrong shape: expected {expected} components, got {got}.")
            }
            SetupError::NegativeAtol => write!(f, "`atol` must be positive."),
            SetupError::MaxStepNotPositive(v) => {
                write!(f, "`max_step` must be positive (got {v}).")
            }
            SetupError::MaxStepsZero => write!(f, "`max_steps` must be >= 1 (got 0)."),
            SetupError::FirstStepNotPositive(v) => {
                write!(f, "`first_step` must be positive (got {v}).")
            }
            SetupError::FirstStepExceedsBounds { first_step, interval } => write!(
                f,
                "`first_step` exceeds bounds (first_step = {first_step}, |t1 - t0| = {interval})."
            ),
            SetupError::NonFiniteTime => write!(f, "`t_span` must be finite."),
            SetupError::TEvalOutsideSpan => write!(f, "Values in `t_eval` are not within `t_span`."),
            SetupError::TEvalNotSorted => write!(f, "Values in `t_eval` are not properly sorted."),
            SetupError::OutOfMemory { bytes } => write!(
                f,
                "out of memory: the output for `t_eval` needs {bytes} bytes ({:.3} GB), which could \
                 not be allocated; ask for fewer output times",
                *bytes as f64 / 1e9
            ),
        }
    }
}

impl std::error::Error for SetupError {}
