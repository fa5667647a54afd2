"""Running sweep members: one member, a chunk of them, and the Rust batch pipeline."""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import Any

from aerotether.analysis.outcome import METRICS, OUTCOMES, final_outcome, measure
from aerotether.model.checks import plain_value
from aerotether.scenarios.scenario import member_scenario

__all__ = ["Chunk", "ScenarioRunner", "native_batch", "run_chunk", "run_member"]


@dataclass(frozen=True)
class ScenarioRunner:
    """The default member runner: fly ``scenario.run()`` and :func:`measure` it.

    ``engine`` ("auto" = the scenario's own setting) is passed on to
    ``Scenario.run(engine=...)`` otherwise.
    """

    engine: str = "auto"

    def __call__(self, scenario) -> dict:
        kw = {} if self.engine in (None, "auto") else {"engine": self.engine}
        return measure(scenario, scenario.run(**kw))


def native_batch():
    """The Rust batch integrator when the extension provides one, else None.

    Returns ``aerotether.flight.simulate_scenarios``: ``batch(scenarios)
    -> list[Trajectory | Exception]``, each scenario flown as
    ``Scenario.run()`` would (same settings, built-in events), the members
    integrated by ``_core.integrate_batch`` on all cores (rayon, GIL
    released, one solver and workspace per member).  :func:`run_chunk`
    hands it a whole chunk; a scenario whose ``simulation.engine`` is
    "scipy" (or whose method is not DOP853) is flown by scipy instead.
    """
    try:
        from aerotether import _core
        from aerotether.flight.batch import simulate_scenarios
    except ImportError:
        return None
    if not hasattr(_core, "integrate_batch"):
        return None
    return simulate_scenarios


def _nan_row() -> dict:
    return {k: math.nan for k in METRICS}


def _finish_row(mid: int, inputs: Mapping, result, scenario, t0: float) -> dict:
    row = {"member": int(mid), **{k: plain_value(v) for k, v in inputs.items()}}
    row.update(outcome="error", message="", **_nan_row())
    if hasattr(result, "t") and hasattr(result, "y") and not isinstance(result, Mapping):
        result = measure(scenario, result)
    if not isinstance(result, Mapping):
        raise TypeError(f"runner returned {type(result).__name__}; expected a mapping of "
                        f"metrics ({', '.join(METRICS)}) or a Trajectory")
    extra = {k: plain_value(v) for k, v in result.items() if k not in ("outcome", "message")}
    row.update(extra)
    outcome = result.get("outcome")
    if outcome is None:
        e = float(row["e_final"])
        if math.isnan(e):
            raise ValueError("runner gave neither an outcome nor e_final")
        outcome = final_outcome(row)
    if outcome not in OUTCOMES:
        raise ValueError(f"runner gave outcome {outcome!r}; expected one of {OUTCOMES}")
    row["outcome"] = outcome
    row["message"] = str(result.get("message") or "")
    row["run_time"] = time.perf_counter() - t0
    return row


def _error_row(mid: int, inputs: Mapping, exc: BaseException, t0: float) -> dict:
    row = {"member": int(mid), **{k: plain_value(v) for k, v in inputs.items()}}
    msg = str(exc)
    row.update(outcome="error", message=f"{type(exc).__name__}: {msg}" if msg
               else type(exc).__name__, **_nan_row())
    row["run_time"] = time.perf_counter() - t0
    return row


@dataclass(frozen=True)
class Chunk:
    """A task: some members of one sweep (plain data, picklable)."""

    base: dict
    members: tuple  # ((member id, {path: value}), ...)
    runner: Any = None  # None: ScenarioRunner(engine)
    engine: str = "auto"
    threads: Any = None  # Rust batch threads (None: all cores of the machine running it)


def _singletons(chunk: Chunk) -> list[Chunk]:
    return [Chunk(chunk.base, (m,), chunk.runner, chunk.engine, chunk.threads)
            for m in chunk.members]


def run_member(base: Mapping, mid: int, overrides: Mapping, runner: Callable) -> dict:
    """One row; every exception becomes an ``error`` row (never raised)."""
    t0 = time.perf_counter()
    try:
        scn = member_scenario(base, overrides)
        return _finish_row(mid, overrides, runner(scn), scn, t0)
    except Exception as exc:  # noqa: BLE001 - a failed member must not stop the sweep
        return _error_row(mid, overrides, exc, t0)


def run_chunk(chunk: Chunk) -> list[dict]:
    """Run a chunk's members (on a worker); returns their rows in chunk order."""
    if chunk.runner is None and chunk.engine in ("auto", "native"):
        batch = native_batch()
        if batch is not None:
            return _run_chunk_native(chunk, batch)
        if chunk.engine == "native":
            return [_error_row(mid, ov, RuntimeError(
                "engine='native': this build of aerotether._core has no batch integrator"),
                time.perf_counter()) for mid, ov in chunk.members]
    runner = chunk.runner if chunk.runner is not None else ScenarioRunner(
        "auto" if chunk.engine == "native" else chunk.engine)
    return [run_member(chunk.base, mid, ov, runner) for mid, ov in chunk.members]


def _run_chunk_native(chunk: Chunk, batch) -> list[dict]:
    """All of a chunk's members in one batch call (rayon-parallel in Rust).

    Rows are those :func:`run_member` would give (the same :func:`measure`
    of each trajectory; a member's exception, e.g. IntegrationError, is its
    ``error`` row); ``run_time`` is the member's share of the batch's wall
    time plus its own measuring."""
    prep = _prepare_native(chunk)
    return _finish_native(chunk, prep, _fly_native(prep, batch, chunk.threads))


@dataclass
class _Prepared:
    """A chunk's members built for the batch: scenarios with their System and
    initial state computed (the Python work before the flight)."""

    seconds: float  # spent building them
    rows: dict  # member id -> error row (members that could not be built)
    scns: list  # (member id, overrides, Scenario)


def _prepare_native(chunk: Chunk) -> _Prepared:
    t0 = time.perf_counter()
    rows: dict[int, dict] = {}
    scns = []
    for mid, ov in chunk.members:
        try:
            scn = member_scenario(chunk.base, ov)
            _ = (scn.system, scn.y0)  # built here, not inside the flight
            scns.append((mid, ov, scn))
        except Exception as exc:  # noqa: BLE001
            rows[mid] = _error_row(mid, ov, exc, t0)
    return _Prepared(time.perf_counter() - t0, rows, scns)


def _fly_native(prep: _Prepared, batch, threads, cancel=None):
    """(results, seconds) of the batch call, or the exception it raised
    (``cancel``: the sweep's CancelToken, None for the call's own)."""
    t0 = time.perf_counter()
    try:
        kw = {} if cancel is None else {"cancel": cancel}
        results = list(batch([s for _, _, s in prep.scns], n_threads=threads, **kw))
        if len(results) != len(prep.scns):
            raise RuntimeError(f"batch returned {len(results)} results for {len(prep.scns)} "
                               "members")
    except Exception as exc:  # noqa: BLE001 - handled per member in _finish_native
        return exc
    return results, time.perf_counter() - t0


def _finish_native(chunk: Chunk, prep: _Prepared, flown) -> list[dict]:
    if isinstance(flown, BaseException):  # the whole call failed: per member instead
        return [run_member(chunk.base, mid, ov, ScenarioRunner("auto"))
                for mid, ov in chunk.members]
    results, flight = flown
    rows = dict(prep.rows)
    share = (prep.seconds + flight) / max(1, len(prep.scns))  # of building and flying
    for (mid, ov, scn), res in zip(prep.scns, results):
        t1 = time.perf_counter()
        try:
            if isinstance(res, BaseException):
                raise res
            row = _finish_row(mid, ov, res, scn, t1)
            row["run_time"] += share
            rows[mid] = row
        except Exception as exc:  # noqa: BLE001
            rows[mid] = _error_row(mid, ov, exc, t1)
    return [rows[mid] for mid, _ in chunk.members]


def _was_cancelled(flown) -> bool:
    """Whether a flight's results hold a member the sweep's token stopped
    (RunInterrupted): such a member is not finished and is not saved."""
    if isinstance(flown, BaseException):
        return isinstance(flown, KeyboardInterrupt)
    return any(isinstance(r, KeyboardInterrupt) for r in flown[0])


def _drive_native_pipelined(chunks, on_rows, threads: int) -> None:
    """The chunks in this process with the Python work overlapped and the
    cores kept busy to the last member: each member is built here, then
    flown on its own (a one-thread Rust batch call, GIL released) by a pool
    of ``threads`` helper threads as soon as it is built, while this thread
    builds the next members and measures finished ones. A chunk's rows are
    handed on, in chunk order, once all of its members have landed.

    (Flying a whole chunk per batch call instead leaves a core idle while the
    chunk's last member finishes, up to one flight per chunk: 8-member chunks
    on 2 cores run ~15 % over the ideal.)

    Ctrl-C (KeyboardInterrupt in this thread) cancels this sweep's token
    (one per call: flights of other sweeps, in other threads, fly on), so
    the flights in progress stop at their next rhs evaluation and the queued
    ones never start; every member that had landed is handed on (saved)
    before the KeyboardInterrupt goes on, with ``.members_flown`` their
    count."""
    from aerotether import _core

    batch = native_batch()
    token = _core.CancelToken()
    open_flights: list = []  # flights not yet handed on, in order

    def finish(flights):  # [(single-member chunk, prepared, future), ...] of one chunk
        rows = []
        for single, prep, fut in flights:
            rows += _finish_native(single, prep, fut.result())
        on_rows(rows)
        del open_flights[:len(flights)]

    ex = ThreadPoolExecutor(max_workers=max(1, threads))
    pending = None
    try:
        for c in chunks:
            flights = []
            for single in _singletons(c):
                prep = _prepare_native(single)
                flight = (single, prep, ex.submit(_fly_native, prep, batch, 1, token))
                flights.append(flight)
                open_flights.append(flight)
            if pending is not None:
                finish(pending)
            pending = flights
        if pending is not None:
            finish(pending)
    except KeyboardInterrupt as exc:
        token.cancel()
        ex.shutdown(wait=True, cancel_futures=True)  # the flights stop at once
        landed = []
        for single, prep, fut in open_flights:
            if fut.done() and not fut.cancelled() and not _was_cancelled(fut.result()):
                landed += _finish_native(single, prep, fut.result())
        if landed:
            on_rows(landed)
        exc.members_flown = len(landed)
        raise
    finally:
        ex.shutdown(wait=True, cancel_futures=True)
