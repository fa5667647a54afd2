"""Scenarios: a :class:`Scenario` (model, orbit, initial state, run
settings) checked as one file, dotted paths that override its fields, and
the presets (the paper's Mars aerocapture)."""

from aerotether.scenarios.scenario import *  # noqa: F401,F403
from aerotether.scenarios.scenario import __all__  # noqa: F401
