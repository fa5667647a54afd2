"""What both engines report besides the states: first-step hint, Ctrl-C error, step extrema."""

from __future__ import annotations

import math

from aerotether.errors import RunInterrupted
from aerotether.flight.options import _spring_rates

#: A tether spring ringing faster than this (s) is named when the first step fails.
_FAST_SPRING_PERIOD = 1e-3


def _first_step_hint(params) -> str:
    """For a run that failed before its first step was accepted: the tether
    spring with the shortest period 2 pi sqrt(m / k), named when it rings
    faster than 1 kHz. The explicit integrator's trial stages overshoot such
    a spring, out of the physical region, and the error then names only the
    state it reached ("R_p must be > 0, got -2.9e7" for a Young's modulus
    given as the stiffness), so the hint names the spring."""
    rates = _spring_rates(params)
    i = int(rates.argmax())
    if not rates[i] > 0.0:  # no springs
        return ""
    period = 2.0 * math.pi / rates[i]
    if period >= _FAST_SPRING_PERIOD:
        return ""
    seg = params["tether"]["segments"][i]
    return (f" (before the first step was accepted; the stiffest spring, tether.segments[{i}]"
            f" with stiffness {float(seg['stiffness']):.6g} N/m on {float(seg['mass']):.6g} kg, "
            f"rings with a period of about {period:.3g} s: check that the stiffness is the "
            "spring constant E A / L in N/m, or fly a model this stiff with method='Radau')")


def _interrupted(traj) -> RunInterrupted:
    """The RunInterrupted of a run stopped by Ctrl-C, holding ``traj``."""
    where = f" at t = {traj.t[-1]:.9g} s" if traj is not None and traj.t.size else ""
    return RunInterrupted(f"interrupted{where}", traj)


def _extremes_as_lists(extremes) -> dict:
    """{name: (value, t)} as ``settings["step_extrema"]`` keeps it (JSON: lists of floats)."""
    return {k: [float(v), float(tv)] for k, (v, tv) in extremes.items()}
