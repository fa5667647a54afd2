//! Cancellation of runs in progress, scoped to the call that started them:
//! a [`CancelToken`] is a shared flag that one call (a run, or a batch of
//! runs) makes, hands to each of its runs, and sets when it is interrupted.
//! A run checks it before every right-hand side evaluation (and a batch
//! before each member starts) and stops with [`Cancelled`], an
//! integrator-side error: the model's [`ModelError`](crate::model::ModelError)
//! knows nothing of it. Runs of other calls hold other tokens and fly on,
//! so Ctrl-C in one thread never stops the runs of another.

use std::fmt;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// The cancel flag of one call; clones share it.
#[derive(Clone, Debug, Default)]
pub struct CancelToken {
    flag: Arc<AtomicBool>,
}

impl CancelToken {
    /// A token not yet cancelled.
    pub fn new() -> Self {
        Self::default()
    }

    /// Stop every run holding this token (or a clone of it) at its next
    /// right-hand side evaluation, and every batch member not yet started.
    pub fn cancel(&self) {
        self.flag.store(true, Ordering::Relaxed);
    }

    pub fn is_cancelled(&self) -> bool {
        self.flag.load(Ordering::Relaxed)
    }

    /// `Err(Cancelled)` once [`cancel`](Self::cancel) has been called.
    #[inline]
    pub fn check(&self) -> Result<(), Cancelled> {
        if self.is_cancelled() {
            Err(Cancelled)
        } else {
            Ok(())
        }
    }
}

/// A run stopped by its call's [`CancelToken`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Cancelled;

impl fmt::Display for Cancelled {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "interrupted (Ctrl-C)")
    }
}

impl std::error::Error for Cancelled {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_token_stops_its_own_runs_only() {
        let (a, b) = (CancelToken::new(), CancelToken::new());
        let a2 = a.clone();
        assert!(a.check().is_ok() && b.check().is_ok());
        a2.cancel();
        assert_eq!(a.check(), Err(Cancelled));
        assert!(b.check().is_ok(), "another call's token is untouched");
    }
}
