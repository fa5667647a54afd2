"""Scenarios: a :class:`Scenario` (model, orbit, initial state, run
settings) checked as one file, dotted paths that override its fields, and
the presets (the paper's Mars aerocapture)."""

from aerotether.scenarios.paths import (
    apply_overrides,
    axis_units,
    parse_path,
    scenario_spec,
)
from aerotether.scenarios.presets import (
    MARS_ASSUMPTIONS,
    MARS_RHO_REF,
    MARS_RHO_REF_INERTIAL,
    mars_aerocapture,
    mars_breaking_load,
)
from aerotether.scenarios.scenario import Scenario, member_scenario

__all__ = ["Scenario", "mars_aerocapture", "mars_breaking_load", "MARS_ASSUMPTIONS",
           "MARS_RHO_REF", "MARS_RHO_REF_INERTIAL", "scenario_spec", "parse_path",
           "apply_overrides", "member_scenario", "axis_units"]
