"""Scenarios: a :class:`Scenario` (model, orbit, initial state, run
settings) checked as one file, dotted paths that override its fields, and
the presets (the paper's Mars aerocapture)."""

from aerotether.scenarios.scenario import *  # noqa: F401,F403
from aerotether.scenarios.scenario import __all__  # noqa: F401
from aerotether.scenarios.paths import (  # noqa: F401
    apply_overrides, axis_units, member_scenario, parse_path, scenario_spec)
