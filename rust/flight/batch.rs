//! Many trajectories in parallel: rayon on a thread pool of the call's own,
//! one solver and workspace per member, each member's failure (bad input,
//! model error, even a panic) kept in its own result.

use std::panic::{catch_unwind, AssertUnwindSafe};

use rayon::prelude::*;

use crate::flight::cancel::CancelToken;
use crate::flight::error::RunError;
use crate::flight::events::TetherEvent;
use crate::flight::{integrate_with, Run};
use crate::model::params::Params;
use crate::ode::{Atol, Options};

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
/// `cancel` is the batch's token: once cancelled, members in flight stop at
/// their next rhs evaluation and members not yet started are not started
/// (both [`RunError::Cancelled`] or a run that failed saying so), so an
/// interrupted batch ends within one rhs evaluation per thread.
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
    cancel: &CancelToken,
) -> Vec<Result<Run, RunError>> {
    let one = |m: &Member<'_>| -> Result<Run, RunError> {
        if cancel.is_cancelled() {
            return Err(RunError::Cancelled); // queued: never started
        }
        let opts = Options {
            atol: m.atol.clone(),
            ..base.clone()
        };
        catch_unwind(AssertUnwindSafe(|| integrate_with(m.params, m.y0, t_span, &opts, &m.events, t_eval, None, cancel)))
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
    use crate::flight::testing::{opts, state};
    use crate::model::params::testing::all_features;
    use crate::flight::integrate;
    use crate::ode::Status;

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
            let out = integrate_batch(&members, (0.0, 5.0), &opts(), None, threads, &CancelToken::new());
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

    /// A cancelled token stops the batch's members before they start; a
    /// fresh token for the next call flies them.
    #[test]
    fn a_cancelled_batch_starts_no_member() {
        let p = all_features(2);
        let y0 = state(&p);
        let members: Vec<Member<'_>> = (0..4)
            .map(|_| Member { params: &p, y0: &y0, atol: Atol::Scalar(1e-10), events: TetherEvent::builtin(false, None, None) })
            .collect();
        let stop = CancelToken::new();
        stop.cancel();
        for r in integrate_batch(&members, (0.0, 1.0), &opts(), None, Some(2), &stop) {
            assert!(matches!(r, Err(RunError::Cancelled)), "{r:?}");
        }
        for r in integrate_batch(&members, (0.0, 1.0), &opts(), None, Some(2), &CancelToken::new()) {
            assert_eq!(r.unwrap().sol.status, Status::Finished);
        }
    }
}
