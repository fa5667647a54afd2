"""Who owns a parameter dict, given that the hot paths avoid copying it
(aerotether.model.layout, aerotether.model.system, aerotether.scenarios.scenario,
aerotether.flight.trajectory).

``aerotether.model.layout.params_of`` hands aerotether's own functions a
System's dict uncopied, and ``Scenario.system`` skips a second validation of
params it validated itself. These tests pin what must still hold: nothing a
user receives (``System.to_dict``/``.params``, ``Trajectory.params``) shares
state with the System, and a Scenario whose params were edited after it was
built is validated again rather than trusted.
"""

from __future__ import annotations

import numpy as np
import pytest

import aerotether as at
from aerotether.errors import ModelError
from aerotether.geometry.rotations import cross3
from aerotether.model.layout import params_of
from aerotether.model.checks import plain_copy
from aerotether.model.schema import validate
from aerotether.flight import simulate_batch


@pytest.fixture(scope="module")
def scenario():
    return at.mars_aerocapture(3)


def test_plain_copy_is_deep_and_equal():
    src = {"a": [1.0, {"b": (2.0, [3.0])}], "s": "x", "n": None, "t": True,
           "arr": np.arange(3.0)}
    dup = plain_copy(src)
    assert dup["a"][1]["b"][1] == [3.0] and dup["s"] == "x" and dup["t"] is True
    assert np.array_equal(dup["arr"], src["arr"])
    dup["a"][1]["b"][1].append(4.0)
    dup["arr"][0] = 99.0
    assert src["a"][1]["b"][1] == [3.0]  # nested list inside a tuple not shared
    assert src["arr"][0] == 0.0  # non-plain values are deep-copied too


def test_system_dicts_handed_out_are_copies(scenario):
    system = at.System.from_dict(scenario.params)
    for d in (system.to_dict(), system.params):
        d["probe"]["mass"] = 1.0
        d["tether"]["segments"][0]["length"] = 1.0
    assert system.to_dict() == validate(scenario.params)


@pytest.mark.parametrize("how", ["simulate", "simulate_batch"])
def test_trajectory_params_do_not_alias_the_system(scenario, how):
    system = at.System.from_dict(scenario.params)
    assert params_of(system) is params_of(system)  # the uncopied view, as designed
    if how == "simulate":
        traj = at.simulate(system, scenario.y0, (0.0, 1.0), engine="rust")
    else:
        (traj,) = simulate_batch([system], [scenario.y0], (0.0, 1.0))
    traj.params["probe"]["mass"] = 1.0
    traj.params["tether"]["segments"][0]["stiffness"] = 1.0
    assert params_of(system)["probe"]["mass"] == scenario.params["probe"]["mass"]
    assert system.to_dict() == validate(scenario.params)


def test_scenario_system_from_unedited_params_is_the_validated_model(scenario):
    sc = at.mars_aerocapture(3)
    assert sc.system.to_dict() == validate(sc.params)
    # and the System does not share the Scenario's dict: an edit leaves the
    # built System as it was, and the Scenario builds a new one from it
    old = sc.system
    sc.params["probe"]["mass"] = 2.0
    assert old.to_dict()["probe"]["mass"] == scenario.params["probe"]["mass"]
    assert sc.system is not old and sc.system.to_dict()["probe"]["mass"] == 2.0


def test_scenario_params_edited_before_system_are_validated_again():
    sc = at.mars_aerocapture(3)
    sc.params["probe"]["mass"] = -5.0
    with pytest.raises(ModelError, match=r"probe\.mass"):
        _ = sc.system


def test_scenario_params_edited_validly_before_system_are_used():
    sc = at.mars_aerocapture(3)
    sc.params["probe"]["mass"] = 1234.0
    assert sc.system.to_dict()["probe"]["mass"] == 1234.0


def test_cross3_single_vectors_are_numpys_bits():
    rng = np.random.default_rng(7)
    for _ in range(200):
        a = rng.normal(size=3) * 10.0 ** rng.uniform(-8, 8)
        b = rng.normal(size=3) * 10.0 ** rng.uniform(-8, 8)
        assert np.array_equal(cross3(a, b), np.cross(a, b))
    a, b = rng.normal(size=(5, 3)), rng.normal(size=(5, 3))
    assert np.array_equal(cross3(a, b), np.cross(a, b))
    assert np.array_equal(cross3([1, 0, 0], [0, 1, 0]), [0, 0, 1])  # ints: the general path
