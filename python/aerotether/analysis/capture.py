"""Whether a pass captured: the final orbit's apoapsis and period against the
planet's sphere of influence (docs/conventions.md §6).

A bound osculating orbit (e < 1) is not yet a capture: past the sphere of
influence the Sun, not the planet, dominates, and an apoapsis out there is
never reached on the two-body ellipse.  So a pass is

* ``captured``          e < 1 and r_apoapsis below the capture radius,
* ``bound beyond SOI``  e < 1 and r_apoapsis at or above it,
* ``escaped``           e >= 1,

where the capture radius is the smaller of ``planet.soi_radius`` (the
planet's sphere of influence) and ``simulation.apoapsis_limit`` (a mission's
own limit), whichever are given; with neither, every bound orbit counts as
captured (the test of aerotether 0.1).

Sphere of influence (Laplace): ``r_SOI = a_planet (m_planet / m_sun)^(2/5)``
with the mass ratio taken as ``mu_planet / mu_sun`` (the same G cancels).

Final orbit (two-body, vis-viva ``v² = mu (2/r − 1/a)``): ``a = −mu / (2 ε)``
with ``ε = v²/2 − mu/r``, ``r_apoapsis = a (1 + e)``, period ``2π √(a³/mu)``.
For e >= 1 (an open conic, no apoapsis, never back) r_apoapsis, its altitude
and the period are ``inf``; NaN is kept for "no final orbit at all" (a run
that failed).  Units: m, s, m³/s².
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

__all__ = ["CAPTURE_OUTCOMES", "apoapsis_period", "capture_radius", "capture_verdict",
           "sphere_of_influence"]

#: What a final orbit can be, by :func:`capture_verdict`.
CAPTURE_OUTCOMES = ("captured", "bound beyond SOI", "escaped")


def sphere_of_influence(mu_planet: float, mu_sun: float, a_planet: float) -> float:
    """Laplace's sphere of influence ``a_planet (mu_planet / mu_sun)^(2/5)``
    (m), from the planet's and the Sun's gravitational parameters (m³/s²) and
    the planet's orbital semi-major axis (m)."""
    for name, x in (("mu_planet", mu_planet), ("mu_sun", mu_sun), ("a_planet", a_planet)):
        if not (isinstance(x, (int, float)) and math.isfinite(x) and x > 0):
            from aerotether.errors import ModelError

            raise ModelError(f"{name}: {x!r}; give a positive finite number (SI: m^3/s^2, m)")
    return float(a_planet) * (float(mu_planet) / float(mu_sun)) ** 0.4


def apoapsis_period(a, e, mu: float, radius: float = 0.0) -> dict:
    """``{"r_apoapsis", "alt_apoapsis", "period"}`` (m, m, s) of conics with
    semi-major axis ``a`` (m; negative or inf when open) and eccentricity
    ``e``: ``a (1 + e)``, that minus ``radius``, ``2π √(a³/mu)``; ``inf``
    for e >= 1.  Scalars in, floats out; arrays in, arrays out."""
    a_arr, e_arr = np.asarray(a, dtype=float), np.asarray(e, dtype=float)
    bound = (e_arr < 1.0) & (a_arr > 0.0) & np.isfinite(a_arr)
    safe_a = np.where(bound, a_arr, 1.0)
    ra = np.where(bound, safe_a * (1.0 + e_arr), np.inf)
    period = np.where(bound, 2.0 * np.pi * np.sqrt(safe_a**3 / float(mu)), np.inf)
    nan = np.isnan(a_arr) | np.isnan(e_arr)
    ra, period = np.where(nan, np.nan, ra), np.where(nan, np.nan, period)
    out = {"r_apoapsis": ra, "alt_apoapsis": ra - float(radius), "period": period}
    if np.ndim(a) == 0 and np.ndim(e) == 0:
        return {k: float(v) for k, v in out.items()}
    return out


def capture_radius(params: Mapping, simulation: Mapping | None = None) -> float:
    """The largest apoapsis radius (m) a captured orbit may have: the smaller
    of ``planet.soi_radius`` and ``simulation.apoapsis_limit``; NaN when
    neither is given (no limit known)."""
    limits = [float(params.get("planet", {}).get("soi_radius") or math.nan),
              float((simulation or {}).get("apoapsis_limit") or math.nan)]
    limits = [x for x in limits if math.isfinite(x)]
    return min(limits) if limits else math.nan


def capture_verdict(e: float, r_apoapsis: float, limit: float = math.nan) -> str:
    """:data:`CAPTURE_OUTCOMES` for a final orbit: ``escaped`` for e >= 1,
    ``bound beyond SOI`` for an apoapsis at or past ``limit`` (m; NaN: no
    limit; an unknown, NaN, apoapsis is not tested), else ``captured``."""
    if not float(e) < 1.0:
        return "escaped"
    if math.isfinite(limit) and not math.isnan(r_apoapsis) and not float(r_apoapsis) < limit:
        return "bound beyond SOI"
    return "captured"
