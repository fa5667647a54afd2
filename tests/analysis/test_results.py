"""The analysis API's named types (aerotether.analysis.results,
aerotether.model.records) and the notebook displays of Scenario,
Trajectory, its analysis accessor and TargetResult.

Expected values come from the state layout itself (docs/conventions.md §3:
the probe's altitude is R_p - radius, a body's 3-2-1 angles are state
entries, a spring's tension is k x + c ẋ of its stretch entries), not from
the functions under test; the display checks hold the displays to being
one line and to naming the units.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from aerotether.analysis.results import (
    AeroLoads,
    Altitudes,
    Attitude,
    Extreme,
    Extremes,
    RodAngles,
)
from aerotether.geometry.orbits import Elements
from aerotether.scenarios.presets import mars_aerocapture


@pytest.fixture(scope="module")
def mars():
    return mars_aerocapture(n_rods=3)


@pytest.fixture(scope="module")
def traj(mars):
    return mars.run(engine="rust", t_end=400.0)


RECORDS = (Altitudes, Attitude, AeroLoads, Extremes, Elements)


@pytest.mark.parametrize("cls", RECORDS, ids=lambda c: c.__name__)
def test_every_field_has_si_units_and_none_is_in_degrees(cls):
    names = [f.name for f in dataclasses.fields(cls)]
    assert set(cls.UNITS) == set(names)
    assert not [n for n, u in cls.UNITS.items() if "deg" in u or n.endswith("_deg")]
    for name in names:  # the docstring documents every field
        assert name in (cls.__doc__ or "") or name.split("_")[-1] in (cls.__doc__ or ""), name


def test_altitudes_are_the_probe_radius_less_the_planet_radius(traj):
    alt = traj.analysis.altitudes
    assert isinstance(alt, Altitudes)
    R = traj.params["planet"]["radius"]
    np.testing.assert_allclose(alt.probe, traj["R_p"] - R, rtol=0, atol=1e-6)
    # the dict it replaced: the README's alt["probe"], keys, dict(), iteration
    assert alt["probe"] is alt.probe
    assert list(alt) == list(alt.keys()) == ["probe", "orbiter", "cm", "tether_min"]
    assert set(dict(alt)) == set(alt.keys()) and "cm" in alt and len(alt) == 4
    with pytest.raises(KeyError, match="did you mean 'probe'"):
        alt["prob"]


def test_attitude_alpha_is_the_state_entries(traj):
    att = traj.analysis.attitude("probe")
    assert isinstance(att, Attitude)
    labels = traj.state_labels
    j = labels.index("alpha_p1")
    np.testing.assert_array_equal(att.alpha, traj.y[j:j + 3])
    np.testing.assert_array_equal(att["alpha"], att.alpha)


def test_rod_angles_still_unpack(traj):
    ra = traj.analysis.rod_angles
    assert isinstance(ra, RodAngles) and isinstance(ra, tuple)
    ip, op = ra
    assert ip is ra.in_plane and op is ra.out_of_plane
    assert ip.shape == (3, traj.t.size)


def test_extremes_are_named_pairs_of_the_tensions(traj):
    """The peak tension is the largest k x + c ẋ over the springs and the
    samples (every accepted step here: no output grid), from the stretch
    entries of the state."""
    ex = traj.analysis.extremes
    assert isinstance(ex, Extremes) and isinstance(ex.max_tension, Extreme)
    segs = traj.params["tether"]["segments"]
    n = traj.y.shape[0] // 2
    tens = np.array([s["stiffness"] * traj[f"x_{i + 1}"] + s["damping"] * traj.y[n + 8 + 3 * i]
                     for i, s in enumerate(segs)])
    j = np.unravel_index(np.argmax(tens), tens.shape)[1]
    value, t = ex["max_tension"]  # the (value, t) pair it was
    assert value == pytest.approx(tens.max(), rel=1e-12) and t == traj.t[j]
    assert ex.min_probe_radius.value == pytest.approx(traj["R_p"].min(), rel=1e-12)


def test_aero_loads_by_name(traj):
    aero = traj.analysis.aero
    assert isinstance(aero, AeroLoads)
    np.testing.assert_allclose(aero.probe_q, 0.5 * aero.probe_rho * aero.probe_wind**2,
                               rtol=1e-12)
    assert aero["orbiter_q"] is aero.orbiter_q


def test_elements_read_as_before(traj):
    el = traj.analysis.elements
    assert isinstance(el, Elements)
    assert el.e is el["e"] and el.as_dict()["e"] is el.e


@pytest.mark.parametrize("make", [
    lambda m, t: m, lambda m, t: t, lambda m, t: t.analysis,
    lambda m, t: t.analysis.altitudes, lambda m, t: t.analysis.extremes,
    lambda m, t: t.analysis.elements, lambda m, t: t.analysis.rod_angles,
], ids=["Scenario", "Trajectory", "analysis", "Altitudes", "Extremes", "Elements",
        "RodAngles"])
def test_reprs_are_one_short_line_and_html_is_a_table(mars, traj, make):
    obj = make(mars, traj)
    text = repr(obj)
    assert "\n" not in text and " object at 0x" not in text and len(text) < 900, text
    assert "segments" not in text and "array(" not in text
    html = obj._repr_html_()
    assert html.startswith("<table") and html.endswith("</table>")


def test_scenario_repr_names_what_it_flies(mars):
    text = repr(mars)
    assert text.startswith(f"Scenario({mars.name!r}: 3 rods, hyperbolic orbit")
    assert f"{mars.orbit['r_periapsis']:.8g} m" in text and "v_inf 2649 m/s" in text


def test_analysis_repr_lists_its_quantities_and_what_is_computed(mars):
    fresh = mars.run(engine="rust", t_end=50.0)
    text = repr(fresh.analysis)
    assert "computed" not in text and "altitudes" in text and "extremes" in text
    fresh.analysis.altitudes  # noqa: B018
    assert repr(fresh.analysis).endswith("computed: altitudes, kinematics>")


def test_target_result_repr_is_one_line(mars):
    from aerotether.studies.targeting import TargetResult

    res = TargetResult(path="initial.alpha0_deg", value=280.7, e_final=0.995,
                       r_apoapsis=1e9, escape_value=283.0, margin=2.3, relative_margin=None,
                       runs=[(280.0, 0.99, 1e9)] * 12, scenario=mars, units="deg")
    assert repr(res) == ("TargetResult(initial.alpha0_deg = 280.7 deg -> e_final 0.995000, "
                         "margin 2.3 deg, 12 flights)")
    assert "<table" in res._repr_html_() and "margin" in res._repr_html_()


def test_summary_delta_i_is_the_sweeps_delta_i(mars, traj):
    """The run summary leads with the sweep column's delta_i (rad), then
    degrees: the same quantity, the final minus the initial inclination."""
    import re

    from aerotether.faces.cli.summary import summarize

    text = summarize(mars, traj)
    m = re.search(r"^  (?:Δi|delta i)\s+([-+0-9.e]+) rad = ([-+0-9.]+) deg", text, re.M)
    assert m, text
    inc = traj.analysis.elements.i
    assert float(m.group(1)) == pytest.approx(inc[-1] - inc[0], rel=1e-4)
    assert float(m.group(2)) == pytest.approx(math.degrees(inc[-1] - inc[0]), abs=1e-4)
