"""Honest capture: the final orbit's apoapsis and period, the sphere of
influence, and the outcome classes captured / bound beyond SOI / escaped
(aerotether.analysis.capture, analysis.outcome, the summary and targeting)."""

import math

import numpy as np
import pytest

import aerotether
from aerotether.analysis.capture import apoapsis_period, capture_radius, sphere_of_influence
from aerotether.analysis.outcome import METRICS, OUTCOMES, UNITS, final_orbit, final_outcome
from aerotether.errors import ModelError
from aerotether.scenarios.presets import MARS_SOI, MARS_SOI_CONSTANTS, mars_aerocapture

MU_MARS = 4.2828e13  # m^3/s^2, the preset's
R_MARS = 3397.0e3  # m


def test_sphere_of_influence_matches_the_textbook_values():
    # Curtis, Orbital Mechanics for Engineering Students, Table A.2: Mars
    # 577,000 km, Earth 925,000 km (both rounded to 3 figures there)
    c = MARS_SOI_CONSTANTS
    assert sphere_of_influence(c["mu_mars"], c["mu_sun"], c["a_mars"]) == pytest.approx(
        5.77e8, rel=1e-3)
    assert MARS_SOI == pytest.approx(5.77e8, rel=1e-3)
    # Earth from its NASA fact-sheet GM and semimajor axis 149.598e6 km
    assert sphere_of_influence(3.986004418e14, c["mu_sun"], 149.598e9) == pytest.approx(
        9.25e8, rel=1e-3)
    with pytest.raises(ModelError, match="mu_sun"):
        sphere_of_influence(4.2828e13, 0.0, 2.2e11)


def _state_on_ellipse(r_p, r_a, nu, mu):
    """Position and velocity on the ellipse (r_p, r_a) at true anomaly nu,
    from the conic's own formulas (perifocal components, then tilted)."""
    a, e = 0.5 * (r_p + r_a), (r_a - r_p) / (r_a + r_p)
    p = a * (1 - e * e)
    r = p / (1 + e * math.cos(nu))
    vr, vt = math.sqrt(mu / p) * e * math.sin(nu), math.sqrt(mu / p) * (1 + e * math.cos(nu))
    pos = r * np.array([math.cos(nu), math.sin(nu), 0.0])
    vel = vr * np.array([math.cos(nu), math.sin(nu), 0.0]) + vt * np.array(
        [-math.sin(nu), math.cos(nu), 0.0])
    tilt = np.array([[1, 0, 0], [0, math.cos(0.4), -math.sin(0.4)],
                     [0, math.sin(0.4), math.cos(0.4)]])
    return tilt @ pos, tilt @ vel


@pytest.mark.parametrize("nu", [0.0, 1.1, -2.5, math.pi])
def test_apoapsis_and_period_of_a_known_ellipse(nu):
    # expected values from the ellipse the state was put on: r_a itself and
    # Kepler's third law T = 2 pi sqrt(a^3 / mu), a = (r_p + r_a) / 2
    r_p, r_a = 3600e3, 40000e3
    r, v = _state_on_ellipse(r_p, r_a, nu, MU_MARS)
    got = final_orbit({"planet": {"mu": MU_MARS, "radius": R_MARS}}, r, v)
    a = 0.5 * (r_p + r_a)
    assert got["r_apoapsis"] == pytest.approx(r_a, rel=1e-11)
    assert got["alt_apoapsis"] == pytest.approx(r_a - R_MARS, rel=1e-11)
    assert got["period"] == pytest.approx(2 * math.pi * math.sqrt(a**3 / MU_MARS), rel=1e-11)


def test_an_open_orbit_has_infinite_apoapsis_and_period():
    # v above the escape speed sqrt(2 mu / r): a hyperbola
    r = np.array([4000e3, 0.0, 0.0])
    v = np.array([0.0, 1.01 * math.sqrt(2 * MU_MARS / 4000e3), 0.0])
    got = final_orbit({"planet": {"mu": MU_MARS, "radius": R_MARS}}, r, v)
    assert got == {"r_apoapsis": math.inf, "alt_apoapsis": math.inf, "period": math.inf}
    # arrays: inf where e >= 1, NaN kept for "no orbit"
    out = apoapsis_period(np.array([1e7, -1e7, np.nan]), np.array([0.5, 1.5, 0.5]), MU_MARS)
    assert out["r_apoapsis"][0] == pytest.approx(1.5e7)
    assert math.isinf(out["r_apoapsis"][1]) and math.isinf(out["period"][1])
    assert math.isnan(out["r_apoapsis"][2])


def _row(e, ra, limit, n_slack=0.0, alt=50e3):
    return {"e_final": e, "r_apoapsis": ra, "capture_radius": limit, "n_slack": n_slack,
            "min_alt_probe": alt, "min_alt_orbiter": alt}


@pytest.mark.parametrize("row, want", [
    (_row(0.5, 1e7, 5.77e8), "captured"),
    (_row(0.5, 1e7, 5.77e8, n_slack=2.0), "captured, slack"),
    (_row(0.9992, 8.7e9, 5.77e8), "bound beyond SOI"),
    (_row(0.9992, 8.7e9, 5.77e8, n_slack=2.0), "bound beyond SOI"),
    (_row(0.9992, 8.7e9, math.nan), "captured"),  # no limit known: the e test alone
    (_row(1.2, math.inf, 5.77e8), "escaped"),
    (_row(0.5, 1e7, 5.77e8, alt=-1.0), "impact"),
])
def test_final_outcome_classes(row, want):
    assert want in OUTCOMES
    assert final_outcome(row) == want


def test_the_capture_radius_is_the_smaller_limit_and_both_are_checked():
    sc = mars_aerocapture()
    assert capture_radius(sc.params, sc.simulation) == MARS_SOI
    tight = sc.replace(simulation={**sc.simulation, "apoapsis_limit": 5e7})
    assert capture_radius(tight.params, tight.simulation) == 5e7
    loose = sc.replace(simulation={**sc.simulation, "apoapsis_limit": 5e9})
    assert capture_radius(loose.params, loose.simulation) == MARS_SOI
    with pytest.raises(ModelError, match=r"simulation\.apoapsis_limit"):
        sc.replace(simulation={**sc.simulation, "apoapsis_limit": 1e6})
    params = {**sc.params, "planet": {**sc.params["planet"], "soi_radius": 3e6}}
    with pytest.raises(ModelError, match=r"planet: soi_radius = .*not above radius"):
        sc.replace(params=params)
    for key in ("r_apoapsis", "alt_apoapsis", "period", "capture_radius"):
        assert key in METRICS and UNITS[key] in ("m", "s")


@pytest.fixture(scope="module")
def paper_run():
    sc = mars_aerocapture(3)
    return sc, sc.run(engine="rust")


def test_the_papers_capture_is_bound_beyond_the_sphere_of_influence(paper_run):
    """e_final = 0.9992 from a ~3,470 km periapsis: r_a = r_p (1 + e)/(1 - e)
    ~ 8.68e9 m, about 15 times Mars's 5.77e8 m sphere of influence."""
    from aerotether.analysis.outcome import measure

    sc, traj = paper_run
    row = measure(sc, traj)
    e = row["e_final"]
    assert e == pytest.approx(0.9992, abs=1e-6)
    el = traj.analysis.elements
    rp = float(el.r_periapsis[-1])
    assert 3.40e6 < rp < 3.48e6
    assert row["r_apoapsis"] == pytest.approx(rp * (1 + e) / (1 - e), rel=1e-6)
    assert row["r_apoapsis"] == pytest.approx(8.68e9, rel=0.01)
    assert row["r_apoapsis"] / MARS_SOI == pytest.approx(15.0, abs=0.3)
    a = row["r_apoapsis"] / (1 + e)
    assert row["period"] == pytest.approx(2 * math.pi * math.sqrt(a**3 / MU_MARS), rel=1e-9)
    assert final_outcome(row) == "bound beyond SOI"
    # the analysis accessor: inf on the arrival hyperbola, the final value at the end
    ap = traj.analysis.apoapsis
    assert math.isinf(ap["r_apoapsis"][0]) and math.isinf(ap["period"][0])
    assert ap["r_apoapsis"][-1] == pytest.approx(row["r_apoapsis"], rel=1e-9)
    # a user limit beyond it makes it a capture again
    wide = sc.replace(params={**sc.params, "planet": {**sc.params["planet"],
                                                      "soi_radius": 1e10}})
    assert final_outcome(measure(wide, traj)) == "captured"


def test_the_summary_states_the_final_orbit_against_the_soi(paper_run):
    from aerotether.faces.cli.summary import summarize

    sc, traj = paper_run
    text = summarize(sc, traj)
    assert "bound beyond SOI" in text
    line = next(s for s in text.splitlines() if "final orbit" in s)
    assert "apoapsis radius 8,67" in line and "BEYOND" in line and "577,268 km" in line
    assert "period 2.745" in line


def test_period_target_in_vacuum_matches_kepler():
    # without drag the c.m. keeps its conic (to O((L/r)^2)): the a that gives
    # the period T is (mu (T / 2 pi)^2)^(1/3), Kepler's third law
    from tests.studies.test_targeting import _vacuum_elliptic

    a_want = 6000e3
    period = 2 * math.pi * math.sqrt(a_want**3 / MU_MARS)
    res = aerotether.target(_vacuum_elliptic(5000e3), "orbit.a", (4500e3, 7000e3),
                            period=period, margin=False)
    assert res.value == pytest.approx(a_want, rel=1e-4)
    assert res.period == pytest.approx(period, rel=1e-9)
    assert "period = " in str(res)
    with pytest.raises(aerotether.errors.TargetingError, match="exactly one"):
        aerotether.target(_vacuum_elliptic(5000e3), "orbit.a", (4500e3, 7000e3),
                          period=period, e_final=0.5)


def test_cli_target_takes_a_period(monkeypatch, capsys):
    from aerotether.faces.cli import app
    from aerotether.studies import targeting

    seen = {}

    def fake(scenario, path, bracket, **kw):
        seen.update(kw, path=path, bracket=bracket)
        return "ok"

    monkeypatch.setattr(targeting, "target", fake)
    assert app.main(["target", "mars", "orbit.r_periapsis", "3460e3", "3480e3",
                     "--period", "86400", "--quiet"]) == 0
    assert seen["period"] == 86400.0 and seen["r_apoapsis"] is None
