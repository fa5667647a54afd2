"""The Rust engine: a whole run in the Rust DOP853 (``_core.integrate_system``), as a Trajectory."""

from __future__ import annotations

import numpy as np

from aerotether import _core
from aerotether.errors import IntegrationError, ModelError
from aerotether.flight.events import transition_record
from aerotether.flight.progress import _Progress
from aerotether.flight.reports import _extremes_as_lists, _first_step_hint, _interrupted
from aerotether.flight.trajectory import Trajectory
from aerotether.model.checks import plain_copy
from aerotether.model.layout import n_coords


def fly_rust(system, params, y0, t0, t1, evs, grid, settings, *, rtol, atol, max_step,
             first_step, max_steps, stop_on_exit, tension_limit, top, progress,
             transitions=False, tension_stop=False) -> Trajectory:
    """:func:`aerotether.simulate`'s run on the Rust engine, its arguments
    checked there: the built-in events ``evs`` computed in Rust, the user's
    called back (with the GIL, as "user:k"), and with ``transitions`` the
    slack-law tether's transitions (which restart the step); Ctrl-C raises
    RunInterrupted holding the steps taken."""
    core = _rust_system(system, params)
    user = [e for e in evs if not e.builtin]
    names = [e.name if e.builtin else f"user:{user.index(e)}" for e in evs]
    if transitions:
        names.append("transitions")
    bar = _Progress(progress, t0, t1)
    try:
        try:
            res = _core.integrate_system(
                core, y0, t0, t1, rtol=rtol, atol=np.broadcast_to(atol, (y0.size,)).tolist(),
                max_step=max_step, first_step=first_step,
                t_eval=_rust_t_eval(grid, t0), events=names,
                stop_on_exit=stop_on_exit, tension_limit=tension_limit, atmosphere_top=top,
                user_events=[(e, e.direction, e.max_count or None) for e in user] or None,
                max_steps=max_steps, tension_stop=tension_stop, with_t0=_grid_starts_at(grid, t0))
            res["event_names"] = [e.name for e in evs]  # Rust calls user events "user"
            if res.get("terminal_index") is not None:
                res["terminal_event"] = evs[int(res["terminal_index"])].name
        except ModelError:  # the start check: a mass matrix beyond working precision
            raise
        except ValueError as exc:  # scipy's ValueErrors: non-finite y0, bad options
            res = _failed_start(y0, t0, grid, [e.name for e in evs], str(exc))
        except KeyboardInterrupt as exc:  # Ctrl-C: keep the run up to where it stopped
            part = getattr(exc, "result", None)
            if part is None:
                raise
            part["event_names"] = [e.name for e in evs]
            try:
                traj = _rust_trajectory(part, system, params, y0, t0, grid, settings)
            except IntegrationError as stopped:  # (a cancelled run reads as failed)
                traj = stopped.trajectory
            raise _interrupted(traj) from None
        traj = _rust_trajectory(res, system, params, y0, t0, grid, settings)
        bar.update(traj.t[-1] if traj.t.size else t0)
        bar.finished(traj.status, traj.message)
    finally:
        bar.close()
    return traj


def _core_of(system):
    """The ``_core.System`` behind ``system`` (itself, or an aerotether.System's
    ``_core``), or None for a Python rhs."""
    core = getattr(system, "_core", system)
    return core if isinstance(core, _core.System) else None


def _rust_system(system, params):
    """The ``_core.System`` behind ``system``; NotImplementedError if it has none
    (a Python rhs cannot run inside the Rust integrator)."""
    core = _core_of(system)
    if core is not None:
        return core
    raise NotImplementedError(
        f"engine='rust' integrates the Rust model itself; {type(system).__name__} is not "
        "Rust-backed (use aerotether.System, or engine='scipy' for a Python rhs)")


def _failed_start(y0, t0, grid, names, message):
    """A result dict for a run that could not start (as _core returns one)."""
    n2 = y0.size
    keep = grid is None  # on a grid, _rust_trajectory adds t0 itself
    return {"t": np.array([t0] if keep else []), "y": y0.reshape(n2, 1) if keep else
            np.zeros((n2, 0)), "nfev": 0, "njev": 0, "n_accepted": 0, "n_rejected": 0,
            "status": -1, "message": message, "start_failed": True,
            "t_events": [np.zeros(0) for _ in names], "y_events": [np.zeros((0, n2)) for _ in names],
            "event_names": list(names), "terminal_event": None, "t_last": t0, "y_last": y0,
            "model_error": None}


def _grid_starts_at(grid, t0) -> bool:
    return grid is not None and grid.size > 0 and grid[0] == t0


def _rust_t_eval(grid, t0):
    """The output times to ask Rust for: the grid without a leading t0 (the
    scipy engine records y0 there without computing a dense output, which
    would cost three rhs evaluations; solve_ivp, whose rules Rust follows,
    interpolates)."""
    if grid is None:
        return None
    return (grid[1:] if _grid_starts_at(grid, t0) else grid).tolist()


def _framed(t, y, head, tail):
    """``t``, ``y`` with the samples ``head`` before and ``tail`` after them,
    in one new array each (no intermediate copy of the whole output)."""
    k0, k = len(head), t.size
    tt = np.empty(k0 + k + len(tail))
    yy = np.empty((y.shape[0], tt.size))
    tt[k0:k0 + k] = t
    yy[:, k0:k0 + k] = y
    for j, (tj, yj) in enumerate(head):
        tt[j], yy[:, j] = tj, yj
    for j, (tj, yj) in enumerate(tail):
        tt[k0 + k + j], yy[:, k0 + k + j] = tj, yj
    return tt, yy


def _rust_trajectory(res, system, params, y0, t0, grid, settings):
    """The Trajectory of a ``_core`` result dict, exactly as the scipy engine
    builds it (output rules, events, status and message); raises
    IntegrationError with the partial trajectory when the run failed."""
    n2 = 2 * n_coords(params)

    def rows(a, k):  # (k, 2n) from the dict's array (which has y0's length)
        a = np.asarray(a, dtype=float)
        return a.reshape(k, n2) if a.size else np.zeros((k, n2)) if k == 0 else a

    t = np.asarray(res["t"], dtype=float)
    y = rows(np.asarray(res["y"], dtype=float).T, t.size).T  # views of Rust's buffer
    head, tail = [], []  # columns around it (one copy of the output at most)
    names = list(res["event_names"])
    t_events = [np.asarray(v, dtype=float) for v in res["t_events"]]
    y_events = [rows(v, te.size) for v, te in zip(res["y_events"], t_events)]
    status = int(res["status"])
    no_start = status == -1 and bool(res.get("start_failed") or str(res["message"]).startswith(
        ("right-hand side failed at t =", "event function failed at t =")))  # (the Rust
    # driver's words for f(t0, y0) or an event function failing at t0)
    if _grid_starts_at(grid, t0) and y0.size == n2 and not res.get("t0_included"):
        # y0 itself, as the scipy engine records it (Rust put it first, in place, otherwise)
        head.append((t0, y0))
    message = ""
    t_end = t[-1] if t.size else None
    if status == 1:
        k = names.index(res["terminal_event"])
        t_stop = float(t_events[k][-1])
        message = f"terminal event '{names[k]}' at t = {t_stop:.9g} s"
        if t_end is None or t_end != t_stop:  # a grid: the event point is the last sample
            tail.append((t_stop, y_events[k][-1]))
    elif status == 0:
        message = "reached the end of t_span"
    else:
        t_last = float(res["t_last"])
        if grid is not None and (t_end is None or t_end != t_last) and not no_start:
            tail.append((t_last, np.asarray(res["y_last"], dtype=float)))
        message = str(res["model_error"] or res["message"])
    if head or tail:
        t, y = _framed(t, y, head, tail)
    settings = dict(settings)
    settings.update(nfev=int(res["nfev"]), n_steps=int(res["n_accepted"]), njev=0, nlu=0)
    if res.get("step_extrema") is not None:  # a grid: extremes over every accepted step
        settings["step_extrema"] = _extremes_as_lists(res["step_extrema"])
    events = dict(zip(names, t_events))
    event_states = {nm: ye.T.reshape(n2, -1) for nm, ye in zip(names, y_events)}
    tr = res.get("transitions")
    if tr is not None and settings.get("slack_transitions"):
        ev, st, settings["transitions"] = transition_record(
            tr["t"], tr["segment"], tr["taut"], rows(tr["y"], len(tr["t"])), n2)
        events.update(ev)
        event_states.update(st)
    traj = Trajectory(
        t=t, y=y, params=plain_copy(params), settings=settings, status=status, message=message,
        events=events, event_states=event_states, system=system)
    if status == -1:
        t_last = float(res["t_last"])
        if no_start:
            raise IntegrationError(f"integration could not start at t = {t0} s: {message}", traj)
        what = (f"ModelError: {res['model_error']}" if res["model_error"] else
                str(res["message"]))
        if int(res["n_accepted"]) == 0:
            what += _first_step_hint(params)
        raise IntegrationError(f"integration failed at t = {t_last:.9g} s: {what}", traj)
    return traj
