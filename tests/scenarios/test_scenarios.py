"""The paper's Mars aerocapture (Biswell et al. 1998, Section VII) and scenario files:
the presets (aerotether.scenarios.presets), Scenario (aerotether.scenarios.scenario)
and the density calibration (aerotether.studies.calibration).

Expected values are the paper's reported figures (docs/conventions.md §8):
periapsis near 250 s, orbiter lowest near 82 km, probe near 62 km,
a slight inclination decrease, capture with e_final = 0.9992 (the
calibration target), tension slightly above the breaking strength,
and little change from 3 to 10 rods.
"""

import math

import numpy as np
import pytest

from aerotether.analysis.derived import elements_of
from aerotether.errors import ModelError
from aerotether.scenarios.presets import (
    MARS_RHO_REF,
    MARS_RHO_REF_INERTIAL,
    mars_aerocapture,
    mars_breaking_load,
)
from aerotether.scenarios.scenario import Scenario
from aerotether.studies.calibration import calibrate_density


@pytest.fixture(scope="module")
def mars3():
    sc = mars_aerocapture(n_rods=3)
    return sc, sc.run()


def _cm_radius(sc, traj):
    from aerotether.geometry.kinematics import kinematics

    return np.linalg.norm(kinematics(sc.params, traj.y, traj.t).cm_r, axis=0)


def test_preset_constants_are_the_papers_tables():
    sc = mars_aerocapture()
    segs = sc.params["tether"]["segments"]
    # Table 1: tether mass 64.47 kg, length 21.05 km, diameter 1.472 mm, 3 rods
    assert len(segs) == 3
    assert sum(s["mass"] for s in segs) == pytest.approx(64.47, rel=1e-12)
    assert sum(s["length"] + s["unstretched"] for s in segs) == pytest.approx(21.05e3, rel=1e-12)
    assert all(s["diameter"] == 1.472e-3 for s in segs)
    assert sc.params["probe"]["mass"] == sc.params["orbiter"]["mass"] == 1000.0
    assert sc.params["probe"]["sphere"]["area"] == 100.0
    # Table 2
    assert sc.orbit["v_inf"] == 2649.0 and sc.orbit["r_periapsis"] == 3472.8e3
    assert sc.orbit["inclination"] == pytest.approx(math.radians(24.0))
    assert sc.initial["r_cm"] == 3654.0e3
    assert sc.initial["alpha0"] == pytest.approx(math.radians(280.7))
    assert sc.initial["alpha_dot0"] == -0.01703
    # every assumed constant is listed with a source
    for key in ("atmosphere.scale_height", "atmosphere.rho_ref", "tether.youngs_modulus",
                "probe.sphere.cd", "tether.cd", "initial.rate"):
        value, source = sc.assumptions[key]
        assert value and source


def test_mars_captures_with_the_calibrated_density(mars3):
    sc, traj = mars3
    el = elements_of(traj)
    # calibrated to the paper's e_final = 0.9992; the band asserted is e in [0.99, 1)
    assert 0.99 <= el.e[-1] < 1.0
    assert el.e[-1] == pytest.approx(0.9992, abs=2e-6)
    assert traj.events["atmosphere_exit"].size == 1
    assert traj.events["impact_probe"].size == 0


def test_mars_inertial_reading_has_its_own_calibrated_density():
    """Each reading of the paper's spin rate has its own calibrated density
    (calibrate_density, to the paper's e_final): ``--rate inertial`` with the
    relative reading's density would end at e = 0.963, not 0.9992."""
    sc = mars_aerocapture(3, rate="inertial")
    assert sc.name == "mars_aerocapture_3rods_inertial"
    assert sc.params["atmosphere"]["rho_ref"] == MARS_RHO_REF_INERTIAL != MARS_RHO_REF
    e = elements_of(sc.run(engine="rust")).e[-1]
    assert e == pytest.approx(0.9992, abs=2e-6)
    with pytest.raises(ModelError, match="rate"):
        mars_aerocapture(3, rate="Inertial")


def test_mars_periapsis_time_and_orbiter_altitude(mars3):
    sc, traj = mars3
    rc = _cm_radius(sc, traj)
    t_peri = traj.t[np.argmin(rc)]
    assert abs(t_peri - 250.0) < 30.0  # paper: "near periapsis (around 250 s)"
    alt = traj.analysis.altitudes
    assert abs(alt["orbiter"].min() - 82e3) < 3e3  # paper: hovers near 82 km


@pytest.mark.xfail(reason="known discrepancy, docs/paper-reproduction.md: our probe bottoms "
                          "out near 67.7 km, the paper reports 62 km", strict=True)
def test_mars_probe_lowest_altitude_within_3_km_of_the_paper(mars3):
    sc, traj = mars3
    assert abs(traj.analysis.altitudes["probe"].min() - 62e3) < 3e3


def test_mars_probe_dips_well_below_the_orbiter(mars3):
    # the point of the tether: the orbiter stays > 1 scale height above the probe
    sc, traj = mars3
    alt = traj.analysis.altitudes
    H = sc.params["atmosphere"]["scale_height"]
    assert (alt["orbiter"].min() - alt["probe"].min()) / H > 1.0


def test_mars_inclination_decreases_slightly(mars3):
    # paper, Fig. 8: "crosswinds ... produce a slight decrease in the inclination"
    sc, traj = mars3
    el = elements_of(traj)
    di = el.i[-1] - el.i[0]
    assert -math.radians(1.0) < di < 0.0


def test_mars_tension_at_orbiter_near_breaking_strength(mars3):
    # paper, Fig. 5: "the force in the tether slightly exceeds the breaking strength"
    sc, traj = mars3
    peak = traj.analysis.tensions[-1].max()
    assert 1.0 < peak / mars_breaking_load() < 1.25


def test_ten_rods_change_e_final_little(mars3):
    # paper: "as many as 10 elements, with minimal change to the results"
    _, traj3 = mars3
    traj10 = mars_aerocapture(n_rods=10).run()
    e3, e10 = elements_of(traj3).e[-1], elements_of(traj10).e[-1]
    assert abs(e10 - e3) < 1e-3


def test_calibration_reproduces_the_shipped_density():
    # rerunning the shipped root solve from a nearby start lands on MARS_RHO_REF
    sc = mars_aerocapture(rho_ref=MARS_RHO_REF * 1.02)
    res = calibrate_density(sc, bracket=(0.95, 1.02), xtol=1e-8)
    assert res.value == pytest.approx(MARS_RHO_REF, rel=1e-6)
    assert res.e_final == pytest.approx(0.9992, abs=1e-7)


def test_scenario_toml_round_trip(tmp_path):
    sc = mars_aerocapture()
    path = tmp_path / "other_stem.toml"
    path.write_text(sc.to_toml())
    back = Scenario.from_toml(path)
    assert back.params == sc.params
    assert back.orbit == sc.orbit and back.initial == sc.initial
    assert back.simulation == sc.simulation
    assert back.name == sc.name  # written in the file, not taken from the file's stem
    np.testing.assert_array_equal(back.y0, sc.y0)


def test_scenario_errors_name_the_field():
    sc = mars_aerocapture()
    with pytest.raises(ModelError, match=r"initial\.alpha_dot"):
        sc.replace(initial={"alpha_dott0": 1.0})
    with pytest.raises(ModelError, match=r"initial\.rate"):
        sc.replace(initial={"rate": "absolute"})
    with pytest.raises(ModelError, match=r"orbit\.inclination_deg"):
        Scenario(params=sc.params, orbit={**sc.orbit, "inclination_deg": 3.0},
                 initial=sc.initial)
    with pytest.raises(ModelError, match=r"simulation\.t_end"):
        sc.replace(simulation={"t_end": -1.0})
    with pytest.raises(ModelError, match="n_rods"):
        mars_aerocapture(n_rods=0)
