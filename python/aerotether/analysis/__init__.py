"""Quantities derived from states (elements, altitudes, tensions, angles,
energy, loads, extremes) and the outcome of a pass (captured, escaped, ...).

Works on states ``(params, y, t)`` and on anything trajectory-shaped, so the
flight layer above can offer it as ``Trajectory.analysis``."""

from aerotether.analysis.derived import *  # noqa: F401,F403  (aerotether.analysis.energy, ...)
from aerotether.analysis.derived import __all__  # noqa: F401
from aerotether.analysis.outcome import (  # noqa: F401
    METRICS, NOT_THROUGH, OUTCOMES, UNITS, measure, pass_undecided)
