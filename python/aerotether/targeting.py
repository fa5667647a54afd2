"""Targeting: the value of one scenario parameter that reaches a final orbit.

Aerocapture is steered by a handful of numbers fixed before arrival: the
tether's angle α0 at the entry radius, the periapsis radius of the arrival
conic, and the atmosphere the designer assumes.  :func:`target` finds, for
one such parameter (a dotted path, as in :mod:`aerotether.sweeps`), the value
that ends the flight at a target eccentricity or apoapsis radius, by a
bracketing root solve (Brent) where each evaluation is a whole flight.

It also reports the *capture margin*: the distance, in the same parameter,
from the solution to the escape boundary (the value at which e_final = 1),
found by a second root solve in the same bracket when the bracket holds it.
Units: SI throughout (m, rad, kg/m³); ``*_deg`` paths take degrees.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field

import numpy as np

from aerotether.errors import TargetingError

__all__ = ["TargetResult", "target", "final_orbit"]


@dataclass
class TargetResult:
    """The outcome of :func:`target` (SI units; the parameter in its path's units)."""

    path: str
    value: float  # the parameter value that reaches the target
    e_final: float  # c.m. osculating eccentricity at the end of that flight
    r_apoapsis: float  # m; inf when not captured
    escape_value: float | None  # where e_final = 1 (None: not inside the bracket)
    margin: float | None  # |value - escape_value|
    relative_margin: float | None  # margin / |value|
    runs: list = field(default_factory=list)  # (value, e_final, r_apoapsis) of each flight
    scenario: object = None  # the targeted Scenario

    def __str__(self) -> str:
        lines = [f"{self.path} = {self.value:.8g}  ->  e_final = {self.e_final:.6f}"]
        if math.isfinite(self.r_apoapsis):
            lines.append(f"apoapsis radius = {self.r_apoapsis / 1e3:.1f} km")
        if self.margin is not None:
            lines.append(
                f"capture margin: escape at {self.path} = {self.escape_value:.8g} "
                f"(margin {self.margin:.4g}, {100 * self.relative_margin:.3g} % of the value)"
            )
        else:
            lines.append("capture margin: the escape boundary is outside the bracket")
        lines.append(f"{len(self.runs)} flights")
        return "\n".join(lines)


def final_orbit(scenario, **run_kw) -> tuple[float, float, object]:
    """Fly ``scenario``; return (e_final, r_apoapsis in m (inf if e >= 1), trajectory)."""
    from aerotether.analysis import elements_of

    from aerotether.kinematics import kinematics
    from aerotether.simulation import IMPACT_EVENTS
    from aerotether.sweeps import NOT_THROUGH, pass_undecided

    traj = scenario.run(**run_kw)
    if any(traj.events.get(k, np.empty(0)).size for k in IMPACT_EVENTS):
        raise TargetingError(
            f"the flight hit the surface at t = {traj.t[-1]:.1f} s; no final orbit to target"
        )
    end = kinematics(traj.params, traj.y[:, -1], float(traj.t[-1]))
    if pass_undecided(traj.params, traj, end.cm_r, end.cm_v):
        raise TargetingError(
            f"the flight ended at t = {traj.t[-1]:.1f} s before its pass was over "
            f"({NOT_THROUGH}): its e is not the final orbit's; give a later simulation.t_end")
    el = elements_of(traj)
    e, a = float(el.e[-1]), float(el.a[-1])
    ra = a * (1.0 + e) if e < 1.0 else math.inf
    return e, ra, traj


def _real(value, name: str):
    """None or a finite real number; TargetingError naming ``name``."""
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(
            float(value)):
        raise TargetingError(f"{name} = {value!r}: give a finite number")
    return float(value)


def target(scenario, path: str, bracket, *, e_final: float | None = None,
           r_apoapsis: float | None = None, xtol: float | None = None,
           margin: bool = True, progress: bool = False, **run_kw) -> TargetResult:
    """Find the value of ``path`` in ``bracket`` that reaches the target orbit.

    Parameters
    ----------
    scenario : :class:`aerotether.scenarios.Scenario`
    path : dotted path of the parameter (``initial.alpha0_deg``,
        ``orbit.r_periapsis``, ``atmosphere.rho_ref``, ...; see
        :mod:`aerotether.sweeps`).
    bracket : (lo, hi) values of the parameter; the target must lie between
        the final orbits they give.
    e_final : target eccentricity (< 1 for a capture).  Or
    r_apoapsis : target apoapsis radius of the captured orbit, m.
    xtol : absolute tolerance on the parameter (default 1e-10 of the bracket).
    margin : also locate the escape boundary (e_final = 1) for the margin.
    progress : print each flight.
    run_kw : passed to ``Scenario.run`` (rtol, engine, ...).

    Raises
    ------
    TargetingError : when no bracket exists (both ends on the same side of
        the target), naming the two final orbits; a flight hit the surface;
        or a flight ended before its pass was over (``simulation.t_end``
        too early: its e is not yet the final orbit's).
    ModelError : a bad path, bracket end or run setting (naming it).
    """
    from scipy.optimize import brentq

    from aerotether.sweeps import member_scenario

    if (e_final is None) == (r_apoapsis is None):
        raise TargetingError("give exactly one of e_final= or r_apoapsis= as the target")
    e_final = _real(e_final, "e_final")
    r_apoapsis = _real(r_apoapsis, "r_apoapsis")
    if e_final is not None and not (0.0 <= e_final < 1.0):
        raise TargetingError(f"e_final = {e_final}: a captured orbit has 0 <= e < 1")
    if r_apoapsis is not None and not r_apoapsis > 0:
        raise TargetingError(f"r_apoapsis = {r_apoapsis}: give a radius in m (> 0)")
    try:
        lo, hi = (float(v) for v in bracket)
    except (TypeError, ValueError):
        raise TargetingError(f"bracket = {bracket!r}: give two numbers (lo, hi), the values "
                             f"of {path} between which to search") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise TargetingError(f"bracket = {bracket}: give (lo, hi) with lo < hi, both finite")
    if xtol is None:
        xtol = 1e-10 * (hi - lo)
    xtol = _real(xtol, "xtol")
    if not xtol > 0:
        raise TargetingError(f"xtol = {xtol}: give a tolerance > 0 in the units of {path}")
    runs: list = []

    def fly(x):
        sc = member_scenario(scenario, {path: x})
        e, ra, _ = final_orbit(sc, **run_kw)
        runs.append((x, e, ra))
        if progress:
            print(f"  {path} = {x:.10g}: e_final = {e:.6f}", flush=True)
        return e, ra

    def miss(x):  # monotone through capture: 1/r_a is 0 at escape
        e, ra = fly(x)
        if e_final is not None:
            return e - e_final
        return 1.0 / r_apoapsis - (0.0 if math.isinf(ra) else 1.0 / ra)

    m_lo, m_hi = miss(lo), miss(hi)
    if m_lo == 0.0:
        x = lo
    elif m_hi == 0.0:
        x = hi
    elif m_lo * m_hi > 0:
        (x0, e0, _), (x1, e1, _) = runs[0], runs[1]
        goal = f"e_final = {e_final}" if e_final is not None else f"r_apoapsis = {r_apoapsis} m"
        raise TargetingError(
            f"{path}: no bracket: e_final = {e0:.6f} at {x0:.8g} and {e1:.6f} at {x1:.8g}, "
            f"both on the same side of {goal}. Widen or move the bracket."
        )
    else:
        x = brentq(miss, lo, hi, xtol=xtol, rtol=4 * np.finfo(float).eps)
    e_x, ra_x = fly(x)
    result = TargetResult(path=path, value=x, e_final=e_x, r_apoapsis=ra_x,
                          escape_value=None, margin=None, relative_margin=None, runs=runs,
                          scenario=member_scenario(scenario, {path: x}))
    if margin:
        e_lo, e_hi = runs[0][1], runs[1][1]  # the two bracket flights
        if (e_lo - 1.0) * (e_hi - 1.0) < 0:
            xe = brentq(lambda v: fly(v)[0] - 1.0, lo, hi, xtol=xtol,
                        rtol=4 * np.finfo(float).eps)
            result.escape_value = xe
            result.margin = abs(x - xe)
            result.relative_margin = result.margin / abs(x) if x != 0 else math.inf
    return result
