"""Sweep drivers: chunks over this process, local processes, an Executor or dask; sweep()."""

from __future__ import annotations

import numbers
import os
import signal
import sys
import time
from concurrent.futures import Executor, as_completed

from aerotether.errors import ModelError
from aerotether.flight.progress import MemberProgress
from aerotether.model.checks import check_cores
from aerotether.studies.sweeps import run  # run.native_batch: one name for every caller
from aerotether.studies.sweeps.checkpoint import _Checkpoint
from aerotether.studies.sweeps.plan import SweepPlan, plan_sweep
from aerotether.studies.sweeps.run import (
    Chunk,
    _drive_native_pipelined,
    _error_row,
    _singletons,
    run_chunk,
)
from aerotether.studies.sweeps.table import _need_data_extra, _table

__all__ = ["SWEEP_ENGINES", "sweep"]

#: ``sweep(engine=...)``: the Rust batch when present (else the scenario's
#: own engine), the Rust batch or an error row, or Scenario.run's engines.
SWEEP_ENGINES = ("auto", "native", "scipy", "rust")


def _chunks(plan: SweepPlan, todo: list[int], size: int, runner, engine,
            threads=None) -> list[Chunk]:
    out = []
    for i in range(0, len(todo), size):
        ids = todo[i:i + size]
        out.append(Chunk(base=plan.base, members=tuple((m, plan.members[m]) for m in ids),
                         runner=runner, engine=engine, threads=threads))
    return out


def _broken_rows(chunk: Chunk, exc: BaseException) -> list[dict]:
    t0 = time.perf_counter()
    hint = ""
    if type(exc).__name__ == "BrokenProcessPool" and _start_method() != "fork":
        hint = ("; the workers start by re-importing __main__, so a script must run its "
                "sweep under `if __name__ == \"__main__\":`")
    return [_error_row(mid, ov, RuntimeError(f"worker failed running this member: "
                                             f"{type(exc).__name__}: {exc}{hint}"), t0)
            for mid, ov in chunk.members]


def _drive_executor(make_executor, chunks, on_rows, own: bool):
    """Submit every chunk and collect them as they finish.

    A chunk whose task failed (not a member: members never raise) — a worker
    process that died takes every pending task of a ProcessPoolExecutor with
    it — is rerun afterwards member by member, one at a time on a fresh pool,
    so a crash implicates only the member that caused it; that member's row
    is ``error``.

    A broken pool of our own is shut down in full (``wait=True``: its
    manager thread and every worker are joined) before the next one starts:
    one left behind with ``wait=False`` kept its manager thread spinning at
    100 % CPU when the interpreter exited, so the sweep never ended.
    """
    ex = make_executor()
    suspects: list[Chunk] = []
    workers: list = []
    try:
        pending = {ex.submit(run_chunk, c): c for c in chunks}
        workers = _workers_of(ex)  # now, while the pool is whole: it forgets them when broken
        for fut in as_completed(list(pending)):
            chunk = pending.pop(fut)
            try:
                on_rows(fut.result())
            except Exception:  # noqa: BLE001 - infrastructure, not the member
                suspects.append(chunk)
        for chunk in suspects:
            for single in _singletons(chunk):
                if own and _is_broken(ex):
                    _shutdown_broken(ex, workers)
                    ex = make_executor()
                try:
                    fut = ex.submit(run_chunk, single)
                    workers = _workers_of(ex)
                    rows = fut.result()
                except Exception as exc:  # noqa: BLE001
                    rows = _broken_rows(single, exc)
                on_rows(rows)
    finally:
        if own:
            if _is_broken(ex):
                _shutdown_broken(ex, workers)
            else:
                ex.shutdown(wait=True, cancel_futures=True)


def _is_broken(ex) -> bool:
    return bool(getattr(ex, "_broken", False))


def _workers_of(ex) -> list:
    """The worker processes of a ProcessPoolExecutor (none for another Executor)."""
    return list((getattr(ex, "_processes", None) or {}).values())


def _shutdown_broken(ex, workers=()) -> None:
    """End a broken ProcessPoolExecutor for good: kill the workers still
    alive (``workers``, taken while it was whole, and any it still lists: a
    broken pool's survivors have nothing left to do, and one may wait
    forever on a queue lock the dead worker held), then join them and its
    manager thread (which waits for them)."""
    for proc in [*workers, *_workers_of(ex)]:
        try:
            if proc.is_alive():
                proc.kill()
        except (OSError, ValueError, AttributeError):  # already reaped
            pass
    ex.shutdown(wait=True, cancel_futures=True)


def _drive_dask(client, chunks, on_rows):
    from distributed import as_completed as dask_as_completed

    futs = {}
    for c in chunks:
        futs[client.submit(run_chunk, c, pure=False)] = c
    ac = dask_as_completed(list(futs))
    for fut in ac:
        chunk = futs.pop(fut)
        try:
            on_rows(fut.result())
        except Exception as exc:  # noqa: BLE001
            if len(chunk.members) > 1:
                for c in _singletons(chunk):
                    f2 = client.submit(run_chunk, c, pure=False)
                    futs[f2] = c
                    ac.add(f2)
            else:
                on_rows(_broken_rows(chunk, exc))
        finally:
            fut.release()


def _start_method() -> str:
    """``fork`` while this process runs a single Python thread (workers start
    at once, and runners defined in ``__main__`` or a notebook work);
    otherwise ``forkserver``/``spawn``, since forking a threaded process can
    deadlock (then a script must guard its sweep with ``if __name__ ==
    "__main__":``).

    The Rust batch runs on a thread pool of each call's own, which ends with
    the call, so no Rust threads outlive it to make a fork unsafe (refusing
    to fork whenever the extension has a batch integrator would break the
    workers of every unguarded script's scipy sweep with workers >= 2)."""
    import multiprocessing as mp
    import threading

    methods = mp.get_all_start_methods()
    if "fork" in methods and threading.active_count() == 1 and sys.platform != "darwin":
        return "fork"
    return "forkserver" if "forkserver" in methods else "spawn"


def _die_with(parent: int) -> None:
    """A forked pool worker's initializer (Linux): be sent SIGTERM when the
    sweep's process dies, so a sweep killed with SIGKILL leaves no workers
    behind (they kept flying, holding its stdout, for minutes); and exit at
    once if it died before this ran."""
    try:
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):  # not Linux: workers end when their queue closes
        return
    if os.getppid() != parent:
        os._exit(1)


def _pool_factory(workers: int):
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor

    method = _start_method()
    ctx = mp.get_context(method)
    if method != "fork":  # forkserver's workers are the server's children, not ours
        return lambda: ProcessPoolExecutor(max_workers=workers, mp_context=ctx)
    return lambda: ProcessPoolExecutor(max_workers=workers, mp_context=ctx,
                                       initializer=_die_with, initargs=(os.getpid(),))


def sweep(base, grid=None, samples=None, *, n_samples=None, seed=None, checkpoint=None,
          overwrite=False, client=None, executor: Executor | None = None, workers=None,
          chunk_size=None, progress=True, runner=None, engine="auto"):
    """Fly every member of a grid and/or Monte Carlo sweep; one row each (package doc).

    Parameters
    ----------
    base : Scenario
        What every member starts from.
    grid : {path: values}, optional
        Full Cartesian product over the paths (first path slowest).
    samples : {path: ("lognormal", mean, sigma) | ("uniform", lo, hi) |
              ("normal", mu, sd) | values}, optional
        Monte Carlo draws from ``Generator(PCG64(seed))``.
    n_samples, seed : int
        Number of draws, and the seed (required to resume a checkpointed
        Monte Carlo sweep; drawn at random and recorded otherwise).
    checkpoint : path, optional
        Parquet file; finished chunks go to ``<checkpoint>.parts/`` as they
        complete and a rerun of the same call resumes (package doc). A sweep
        holds ``<checkpoint>.lock`` while it runs: a second one on the same
        checkpoint is refused.
    overwrite : bool
        Discard a checkpoint of a different (or the same) sweep.
    client : dask.distributed.Client, optional
        Run chunks as Dask tasks on its workers.
    executor : concurrent.futures.Executor, optional
        Run chunks on it (you own its lifetime).
    workers : int, optional
        Local processes (default: all cores); 1 runs in this process.  With
        the Rust batch integrator (``engine="auto"``/``"native"``) the
        members run in this process on ``workers`` threads instead: each
        member is flown in Rust (GIL released) by one of ``workers`` helper
        threads as soon as this thread has built it, while this thread builds
        the next ones and measures finished ones.
    chunk_size : int, optional
        Members per task (default: ~4 tasks per worker, at most 16 members;
        with the Rust batch in this process, at least 4 members per thread,
        up to 1/20 of the sweep (at most 256)). A chunk is also the unit of
        the checkpoint and of the bar's steps.
    progress : bool
        tqdm bar, or a stderr line without tqdm.
    runner : callable(Scenario) -> mapping, optional
        Replaces :class:`ScenarioRunner` (must be picklable for other processes).
    engine : str
        "auto": the Rust batch integrator when present, else the scenario's
        own engine; "native": require the batch integrator; any other value
        is passed to ``Scenario.run(engine=...)``.

    Returns
    -------
    pandas.DataFrame
        One row per member, sorted by ``member``; ``df.attrs["sweep"]``
        describes the sweep (:func:`sweep_dataset` and the corridor map use
        it): ``grid``, ``columns``, ``seed``, ``n_samples``, ``samples``,
        ``digest`` (the checkpoint identity), ``planet_radius`` (m, the
        base's) and ``base_name`` (the base scenario's name, or None).
    """
    if engine not in SWEEP_ENGINES:
        raise ModelError(f"engine: {engine!r}; use one of "
                         f"{', '.join(repr(e) for e in SWEEP_ENGINES)} (module doc)")
    _need_data_extra("aerotether.sweep", parquet=checkpoint is not None)
    plan = plan_sweep(base, grid, samples, n_samples=n_samples, seed=seed)
    if checkpoint is not None and plan.samples and seed is None:
        raise ModelError("seed: a checkpointed Monte Carlo sweep needs a seed, or a rerun "
                         "could not draw the same members")
    if client is not None and executor is not None:
        raise ModelError("sweep: give client= or executor=, not both")
    check_cores(workers, "workers")  # before a checkpoint is made
    if chunk_size is not None and not (
            isinstance(chunk_size, numbers.Real) and not isinstance(chunk_size, bool)
            and float(chunk_size).is_integer() and chunk_size >= 1):
        raise ModelError(f"chunk_size: {chunk_size!r}; give a whole number >= 1")
    flown_by = (f"runner {getattr(runner, '__qualname__', type(runner).__qualname__)}"
                if runner is not None else f"engine={engine!r}")
    ckpt = (_Checkpoint(checkpoint, plan, overwrite, flown_by) if checkpoint is not None
            else None)
    try:
        return _sweep_run(plan, ckpt, workers, client, executor, runner, engine, chunk_size,
                          progress)
    finally:
        if ckpt is not None:
            ckpt.close()


def _sweep_run(plan, ckpt, workers, client, executor, runner, engine, chunk_size, progress):
    """:func:`sweep` once its arguments are checked and its checkpoint opened."""
    rows: list[dict] = list(ckpt.rows) if ckpt else []
    done = ckpt.done_ids() if ckpt else set()
    todo = [m for m in range(len(plan)) if m not in done]

    n_workers = int(workers) if workers else (os.cpu_count() or 1)
    if client is not None:
        try:
            n_workers = max(1, sum(client.nthreads().values()))
        except Exception:  # noqa: BLE001, S110 - only sizes the chunks; keep the default
            pass
    local_native = (client is None and executor is None and runner is None
                    and engine in ("auto", "native") and run.native_batch() is not None)
    if chunk_size is None:
        if local_native:  # in this process: checkpoint and bar steps as it goes
            chunk_size = max(4 * n_workers, min(256, len(todo) // 20))
        else:
            chunk_size = max(1, min(16, len(todo) // (4 * max(1, n_workers)) or 1))
    chunk_size = int(chunk_size)
    # workers=k on this machine also bounds the Rust batch's threads
    threads = int(workers) if workers and client is None and executor is None else None
    chunks = _chunks(plan, todo, chunk_size, runner, engine, threads)

    bar = MemberProgress(len(plan), len(plan) - len(todo), progress and bool(todo))

    def on_rows(new_rows):
        if ckpt is not None:
            ckpt.append(new_rows)
        rows.extend(new_rows)
        bar.update(len(new_rows))

    try:
        if not chunks:
            pass
        elif client is not None:
            _drive_dask(client, chunks, on_rows)
        elif executor is not None:
            _drive_executor(lambda: executor, chunks, on_rows, own=False)
        elif local_native and n_workers > 1:  # members flown in parallel in Rust
            _drive_native_pipelined(chunks, on_rows, n_workers)
        elif n_workers == 1:
            for c in chunks:  # in this process
                on_rows(run_chunk(c))
        else:
            _drive_executor(_pool_factory(min(n_workers, len(chunks))), chunks, on_rows,
                            own=True)
    except KeyboardInterrupt as exc:  # what the command line reports: members saved
        exc.members_saved = len(ckpt.saved) if ckpt is not None else 0
        exc.members_total = len(plan)
        raise
    finally:
        bar.close()
    df = _table(rows, plan)
    if len(df) != len(plan):  # cannot happen unless a driver lost a chunk
        raise RuntimeError(f"sweep: {len(plan) - len(df)} members missing from the table")
    if ckpt is not None:
        ckpt.consolidate(df)
    _warn_failed(df)
    return df


def _warn_failed(df) -> None:
    """A RunWarning when members failed (``error`` rows), so a table of NaNs
    does not come back without a word, even when every member failed (a
    swept value in km, say). The message counts them and quotes the first."""
    failed = df[df["outcome"] == "error"]
    if len(failed):
        from aerotether.errors import RunWarning, warn_user

        first = failed.iloc[0]
        every = "every member" if len(failed) == len(df) else f"{len(failed)} of {len(df)} members"
        warn_user(f"sweep: {every} failed (outcome 'error', message column); member "
                  f"{int(first['member'])}: {first['message']}", RunWarning)
