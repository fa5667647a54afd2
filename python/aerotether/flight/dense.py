"""``Trajectory.sol``: the state at any time of a run, as ``solve_ivp``'s ``sol``.

A run keeps the state at every accepted step (or on its output grid), not
the solver's interpolation coefficients.  ``sol(t)`` rebuilds the dense
output from those samples: from the stored sample at or before each ``t``
it integrates the same equations (the run's System, or one rebuilt from the
stored parameters) with the run's Runge-Kutta method and tolerances, and
reads the solver's own dense output there.  With a sample at every accepted
step that is one step of at most the run's length, so ``sol(t)`` agrees with
the run's interpolation to the run's tolerance; at a sample time it returns
the sample exactly.  Both engines store the same samples, so ``sol`` works
the same for either, and for a trajectory loaded from a file.

Times outside ``[t[0], t[-1]]`` raise a ModelError (there is no state there
to start from).  Units: t in s, states SI (docs/conventions.md §3).
"""

from __future__ import annotations

import numpy as np

from aerotether.errors import ModelError

__all__ = ["TrajectorySolution"]

#: Explicit Runge-Kutta methods whose dense output the rebuild uses; an
#: implicit run (Radau, BDF, LSODA) is rebuilt with DOP853, which is as
#: accurate at the run's tolerances.
_EXPLICIT = ("DOP853", "RK45", "RK23")


class TrajectorySolution:
    """``sol(t)``: the state (2n,) at a time t (s), or (2n, m) at m times."""

    def __init__(self, traj):
        self._traj = traj
        self._rhs = None
        self.t_min = float(traj.t[0]) if traj.t.size else float("nan")
        self.t_max = float(traj.t[-1]) if traj.t.size else float("nan")

    def __repr__(self) -> str:
        return (f"<dense output of a {self._traj.n_rods}-rod trajectory on "
                f"[{self.t_min:.6g}, {self.t_max:.6g}] s>")

    def _system_rhs(self):
        if self._rhs is None:
            system = self._traj.system
            if system is None:  # loaded from a file: the same model, from its parameters
                from aerotether.model.system import System

                system = System.from_dict(self._traj.params)
            self._rhs = system.rhs
        return self._rhs

    def __call__(self, t):
        from scipy.integrate import solve_ivp

        traj = self._traj
        tt = np.asarray(t, dtype=float)
        scalar = tt.ndim == 0
        tq = tt.reshape(-1)
        if traj.t.size == 0:
            raise ModelError("sol: the trajectory has no samples")
        lo, hi = min(self.t_min, self.t_max), max(self.t_min, self.t_max)
        bad = ~np.isfinite(tq) | (tq < lo) | (tq > hi)
        if np.any(bad):
            raise ModelError(f"sol: t = {tq[bad][0]!r} s is outside the run's "
                             f"[{lo:.9g}, {hi:.9g}] s; give a time the run covered")
        forward = traj.t.size < 2 or traj.t[-1] >= traj.t[0]
        ts = traj.t if forward else traj.t[::-1]
        ys = traj.y if forward else traj.y[:, ::-1]
        out = np.empty((traj.y.shape[0], tq.size))
        # the sample at or before each time (in the direction of the run)
        k = np.clip(np.searchsorted(ts, tq, side="right") - 1, 0, ts.size - 1)
        if not forward:  # start from the sample at or before t in the run's direction
            k = np.clip(np.searchsorted(ts, tq, side="left"), 0, ts.size - 1)
        s = traj.settings or {}
        method = s.get("method") if s.get("method") in _EXPLICIT else "DOP853"
        rtol = float(s.get("rtol", 1e-9))
        atol = np.asarray(s.get("atol", 1e-9 * rtol), dtype=float)
        max_step = s.get("max_step", np.inf)
        max_step = np.inf if max_step in (None, "inf") else float(max_step)
        for j in np.unique(k):
            sel = np.flatnonzero(k == j)
            t0, y0 = float(ts[j]), ys[:, j]
            exact = tq[sel] == t0
            out[:, sel[exact]] = y0[:, None]
            rest = sel[~exact]
            if rest.size == 0:
                continue
            t_end = float(tq[rest].max()) if forward else float(tq[rest].min())
            res = solve_ivp(self._system_rhs(), (t0, t_end), y0, method=method, rtol=rtol,
                            atol=atol, max_step=max_step, dense_output=True)
            if not res.success:
                raise ModelError(f"sol: the rebuild from t = {t0:.9g} s failed: {res.message}")
            out[:, rest] = res.sol(tq[rest])
        return out[:, 0] if scalar else out.reshape((traj.y.shape[0],) + tt.shape)
