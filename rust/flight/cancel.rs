//! Cancellation of runs in progress: a process-wide epoch that
//! [`cancel_running`] bumps, and the token each run takes at its start and
//! checks before every right-hand side evaluation. A run whose token is
//! stale stops with [`Cancelled`], an integrator-side error: the model's
//! [`ModelError`](crate::model::ModelError) knows nothing of it.

use std::fmt;
use std::sync::atomic::{AtomicU64, Ordering};

/// Bumped by [`cancel_running`]; every run started before stops at its next
/// right-hand side evaluation with [`Cancelled`]. (A counter rather than a
/// flag: runs started after a cancel are not affected.)
static CANCEL_EPOCH: AtomicU64 = AtomicU64::new(0);

/// Stop every run in progress in this process (the Python bindings call it
/// on Ctrl-C: a trajectory in Rust cannot otherwise be interrupted).
pub fn cancel_running() {
    CANCEL_EPOCH.fetch_add(1, Ordering::Relaxed);
}

/// The epoch a run started in.
#[derive(Clone, Copy, Debug)]
pub struct CancelToken {
    epoch: u64,
}

impl CancelToken {
    /// A token for a run starting now.
    pub fn new() -> Self {
        CancelToken { epoch: CANCEL_EPOCH.load(Ordering::Relaxed) }
    }

    /// `Err(Cancelled)` once [`cancel_running`] has been called since the
    /// token was made.
    #[inline]
    pub fn check(&self) -> Result<(), Cancelled> {
        if CANCEL_EPOCH.load(Ordering::Relaxed) == self.epoch {
            Ok(())
        } else {
            Err(Cancelled)
        }
    }
}

impl Default for CancelToken {
    fn default() -> Self {
        Self::new()
    }
}

/// A run stopped by [`cancel_running`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Cancelled;

impl fmt::Display for Cancelled {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "interrupted (Ctrl-C)")
    }
}

impl std::error::Error for Cancelled {}
