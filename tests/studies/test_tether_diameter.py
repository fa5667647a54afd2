"""``tether.diameter``: one path that resizes a uniform tether, and the
sweep over it that shows where the tether survives its pass.

Expected values: the tether rebuilt at the new diameter by
``uniform_tether`` from the same material (density and Young's modulus,
Table 1 and docs/conventions.md §8) gives the same segment masses and
stiffnesses; the breaking load of the same material scales with the area
(strength × π d² / 4, ``mars_breaking_load``). The sweep's physics: the
nominal 1.472 mm tether reaches its breaking load on the Mars pass (the
peak, 6,320 N, exceeds 5,956 N), and a tether thick enough that the peak
stays below its (area-scaled) load flies through intact.
"""

from __future__ import annotations

import math

import pytest

import aerotether as at
from aerotether.scenarios.scenario import member_scenario
from aerotether.scenarios.presets import MARS_TETHER, mars_breaking_load


def test_the_diameter_path_rebuilds_the_same_material():
    base = at.mars_aerocapture(n_rods=3)
    d0, d1 = MARS_TETHER["diameter"], 2.0e-3
    sc = member_scenario(base, {"tether.diameter": d1})
    rho = MARS_TETHER["mass"] / (math.pi * d0**2 / 4 * MARS_TETHER["length"])
    want = at.uniform_tether(density=rho, length=MARS_TETHER["length"], diameter=d1,
                             youngs_modulus=MARS_TETHER["youngs_modulus"], damping_ratio=0.05,
                             n_rods=3, end_mass=(1000.0, 1000.0))["segments"]
    a = (d1 / d0) ** 2
    for got, exp, old in zip(sc.params["tether"]["segments"], want,
                             base.params["tether"]["segments"]):
        assert got["diameter"] == d1
        assert got["mass"] == pytest.approx(exp["mass"], rel=1e-12)
        assert got["stiffness"] == pytest.approx(exp["stiffness"], rel=1e-12)
        assert got["damping"] == pytest.approx(old["damping"] * a, rel=1e-12)  # c ∝ A
    breaking = mars_breaking_load() * a  # strength x the new area
    assert sc.simulation["tension_limit"] == pytest.approx(breaking, rel=1e-12)
    # a tension_limit set beside it wins
    sc2 = member_scenario(base, {"tether.diameter": d1, "simulation.tension_limit": 1e4})
    assert sc2.simulation["tension_limit"] == 1e4


def test_bad_diameters_are_named():
    base = at.mars_aerocapture(n_rods=3)
    for bad in (0.0, -1e-3, float("nan"), True):
        with pytest.raises(at.ModelError, match="tether.diameter"):
            member_scenario(base, {"tether.diameter": bad})


def test_a_diameter_sweep_shows_where_the_tether_survives():
    pytest.importorskip("pandas")
    sc = at.mars_aerocapture(n_rods=3).replace(
        simulation={"tension_action": "sever", "engine": "rust"})
    df = at.sweep(sc, grid={"tether.diameter": [1.472e-3, 3.0e-3]}, progress=False, workers=1)
    thin, thick = df.iloc[0], df.iloc[1]
    assert thin["outcome"] == "severed" and thin["tension_ratio"] == pytest.approx(1.0)
    assert thin["orbiter_half"] in ("captured", "escaped", "impact", "undecided")
    assert thick["outcome"] in ("captured", "captured, slack")
    assert thick["tension_ratio"] < 1.0 and math.isnan(thick["t_sever"])
