"""One-line overrides: ``Scenario.with_({path: value})`` and the CLI's
``--set PATH=VALUE``, through the sweep's dotted-path parser
(aerotether.scenarios.paths).

Expected values are the values set (a path sets exactly one field and
nothing else), the preset's own numbers (Mars, Tables 1-2 of the paper),
and, for ``tether.n_rods``, the conservation of the tether's total mass and
length the re-cut promises (sum over the segments, computed here).
"""

from __future__ import annotations

import math
import re

import numpy as np
import pytest
from aerotether.errors import ModelError
from aerotether.scenarios.presets import mars_aerocapture
from aerotether.scenarios.scenario import Scenario, member_scenario


@pytest.fixture(scope="module")
def mars():
    return mars_aerocapture(n_rods=3)


def _without(params, section, key):
    out = {k: (dict(v) if isinstance(v, dict) else v) for k, v in params.items()}
    out[section].pop(key)
    return out


def test_with_sets_one_model_field_and_nothing_else(mars):
    new = mars.with_({"probe.mass": 900.0})
    assert new.params["probe"]["mass"] == 900.0
    assert mars.params["probe"]["mass"] != 900.0  # the original is untouched
    assert _without(new.params, "probe", "mass") == _without(mars.params, "probe", "mass")
    assert (new.orbit, new.initial, new.simulation) == (mars.orbit, mars.initial,
                                                         mars.simulation)
    assert new.name == mars.name and new.assumptions == mars.assumptions


def test_with_sets_several_paths_of_every_kind(mars):
    new = mars.with_({"orbit.r_periapsis": 3470e3, "initial.alpha0_deg": 275.0,
                      "tether.segments[*].diameter": 2e-3, "tether.segments[0].mass": 1.5,
                      "simulation.t_end": 300.0})
    assert new.orbit["r_periapsis"] == 3470e3
    assert new.initial["alpha0"] == pytest.approx(math.radians(275.0), rel=0, abs=1e-15)
    assert [s["diameter"] for s in new.params["tether"]["segments"]] == [2e-3] * 3
    assert [s["mass"] for s in new.params["tether"]["segments"]][0] == 1.5
    assert new.t_span == (0.0, 300.0)


def test_with_n_rods_recuts_the_same_tether(mars):
    new = mars.with_({"tether.n_rods": 5})
    old_segs, new_segs = mars.params["tether"]["segments"], new.params["tether"]["segments"]
    assert len(new_segs) == 5
    assert sum(s["mass"] for s in new_segs) == pytest.approx(sum(s["mass"] for s in old_segs),
                                                            rel=1e-12)
    total = lambda segs: sum(s["length"] + s["unstretched"] for s in segs)  # noqa: E731
    assert total(new_segs) == pytest.approx(total(old_segs), rel=1e-12)


def test_with_is_the_sweep_member(mars):
    """The same parser as a sweep's members: the same scenario, state for state."""
    ov = {"probe.mass": 900.0, "orbit.r_periapsis": 3470e3}
    a, b = mars.with_(ov), member_scenario(mars, ov)
    assert a.params == b.params and a.orbit == b.orbit and a.initial == b.initial
    np.testing.assert_array_equal(a.y0, b.y0)


def test_with_bad_path_has_the_sweeps_message(mars):
    with pytest.raises(ModelError) as with_err:
        mars.with_({"probe.mas": 900.0})
    with pytest.raises(ModelError) as member_err:
        member_scenario(mars, {"probe.mas": 900.0})
    assert str(with_err.value) == str(member_err.value)
    assert str(with_err.value).startswith("probe.mas: unknown key; did you mean 'probe.mass'?")


@pytest.mark.parametrize("overrides, field", [
    ({"probe.mass": -1.0}, "probe.mass"),
    ({"simulation.rtol": 0.0}, "simulation.rtol"),
    ({"initial.alpha0_deg": 400.0}, "initial.alpha0_deg"),
    ({"tether.segments[7].mass": 1.0}, "tether.segments[7].mass"),
])
def test_with_bad_value_names_the_field(mars, overrides, field):
    with pytest.raises(ModelError, match=f"^{re.escape(field)}"):
        mars.with_(overrides)


def test_with_refuses_keywords_and_non_dicts(mars):
    with pytest.raises(ModelError, match=r"with_: takes one dict .*probe_mass"):
        mars.with_(probe_mass=900.0)
    with pytest.raises(ModelError, match=r"with_: list; give a dict"):
        mars.with_([("probe.mass", 900.0)])


def test_replace_with_a_partial_model_points_at_with(mars):
    """The trap: replace(params=...) replaces the whole model."""
    with pytest.raises(ModelError, match=r"^planet: .*whole model.*no planet.*sc\.with_"):
        mars.replace(params={"probe": {"mass": 900.0}})
    # a whole model still replaces, and an optional section may go
    vacuum = {k: v for k, v in mars.params.items() if k != "atmosphere"}
    assert "atmosphere" not in mars.replace(params=vacuum).params
    params = mars.with_({"probe.mass": 900.0}).params
    assert mars.replace(params=params).params["probe"]["mass"] == 900.0


def test_with_on_a_file_scenario_keeps_its_name(tmp_path, mars):
    path = tmp_path / "mine.toml"
    path.write_text(mars.to_toml())
    sc = Scenario.from_toml(path).with_({"orbiter.mass": 1200.0})
    assert sc.params["orbiter"]["mass"] == 1200.0
    assert sc.name == Scenario.from_toml(path).name
