//! Why a trajectory could not start (before its first step): a state of
//! the wrong length, an option the solver refuses, a mass matrix beyond
//! working precision, rounding noise that no step limit could overcome, or
//! a panic inside the model or the integrator, a cancelled call, an
//! output the allocator refused.

use crate::flight::start::{COND_MAX, NOISE_MARGIN};
use crate::ode::SetupError;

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
    /// The call was cancelled (Ctrl-C) before this run's first step.
    Cancelled,
    /// The output (`what`: "t_eval" or the steps) needs `bytes` the
    /// allocator refused.
    OutOfMemory { what: &'static str, bytes: usize },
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
            RunError::Cancelled => write!(f, "interrupted (Ctrl-C) before its first step"),
            RunError::OutOfMemory { what, bytes } => write!(
                f,
                "out of memory: the output of {what} needs {bytes} bytes ({:.3} GB) that could not \
                 be allocated; ask for fewer output samples (n_output / t_eval) or a shorter t_span",
                *bytes as f64 / 1e9
            ),
        }
    }
}

impl std::error::Error for RunError {}

impl From<SetupError> for RunError {
    fn from(e: SetupError) -> Self {
        RunError::Setup(e)
    }
}
