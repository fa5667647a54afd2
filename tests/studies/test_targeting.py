"""Targeting by bracketing root solves (aerotether.target, aerotether.studies.targeting)."""

import math
import re

import pytest

from aerotether.studies import targeting
from aerotether.errors import TargetingError
from aerotether.scenarios.presets import mars_aerocapture
from aerotether.scenarios.scenario import Scenario
from aerotether.studies.targeting import target

MARS_RADIUS = 3397e3  # m, the preset's planet.radius


def _no_flights(monkeypatch):
    """Make any flight an error: the check under test must come before one."""
    def run(self, **kw):
        raise AssertionError("a flight was started")
    monkeypatch.setattr(Scenario, "run", run)


def _vacuum_elliptic(a):
    """A 1-rod, drag-free tether on an elliptic orbit (fast to fly)."""
    sc = mars_aerocapture(n_rods=1)
    params = dict(sc.params)
    params.pop("atmosphere")
    return Scenario(
        params=params,
        orbit={"kind": "elliptic", "r_periapsis": 3600e3, "a": a, "inclination": 0.3},
        initial={"r_cm": 3700e3, "alpha0": 0.0, "alpha_dot0": 0.0, "stretch": "none"},
        simulation={"t_end": 60.0, "rtol": 1e-10, "stop_on_exit": False},
    )


def test_apoapsis_target_in_vacuum_matches_kepler():
    # Without drag the c.m. keeps its conic up to the tether's gravity-gradient
    # coupling, O((L/r)^2) ~ 4e-5 here: the a that reaches r_a is (r_a + r_p)/2.
    r_a = 8000e3
    res = target(_vacuum_elliptic(5000e3), "orbit.a", (4500e3, 7000e3), r_apoapsis=r_a,
                 margin=False)
    assert res.value == pytest.approx((r_a + 3600e3) / 2, rel=1e-4)
    assert res.r_apoapsis == pytest.approx(r_a, rel=1e-9)


def test_no_bracket_is_a_clear_error():
    sc = mars_aerocapture()
    # both densities far too thin: both flights escape
    with pytest.raises(TargetingError, match=r"atmosphere\.rho_ref: no bracket"):
        target(sc, "atmosphere.rho_ref", (1e-7, 2e-7), e_final=0.99, margin=False)


def test_a_flight_that_ends_mid_pass_is_not_targeted():
    """With t_end = 100 s the Mars pass (exit near 571 s) is not over: the
    flight's e is still hyperbolic and is not a final orbit to solve on."""
    sc = mars_aerocapture().replace(simulation={"t_end": 100.0})
    with pytest.raises(TargetingError, match=r"ended at t = 100\.0 s before its pass was over"):
        target(sc, "initial.alpha0_deg", (270.0, 290.0), e_final=0.995, margin=False,
               engine="rust")


def test_bad_targets_are_rejected():
    sc = mars_aerocapture()
    with pytest.raises(TargetingError, match="exactly one"):
        target(sc, "initial.alpha0_deg", (270, 290))
    with pytest.raises(TargetingError, match="e < 1"):
        target(sc, "initial.alpha0_deg", (270, 290), e_final=1.2)
    with pytest.raises(TargetingError, match="lo < hi"):
        target(sc, "initial.alpha0_deg", (290, 270), e_final=0.99)


def test_periapsis_targeting_with_capture_margin():
    # A deeper periapsis means more drag: aim the c.m. periapsis radius for
    # e_final = 0.999 and report how far up it may drift before escape.
    sc = mars_aerocapture()
    res = target(sc, "orbit.r_periapsis", (3471.0e3, 3474.5e3), e_final=0.999, xtol=1.0)
    assert res.e_final == pytest.approx(0.999, abs=1e-5)
    assert res.escape_value is not None and res.escape_value > res.value
    assert 0 < res.margin < 3.5e3
    assert math.isfinite(res.r_apoapsis)
    # a radius from the planet centre: the margin reads as km of periapsis
    # altitude (the same distance), never as a % of the radius
    assert res.units == "m" and res.margin_relative_to is None
    km = float(re.search(r"capture margin: ([\d.e+-]+) km of periapsis altitude", str(res))[1])
    assert km == pytest.approx(res.margin / 1e3, rel=1e-3)
    assert "%" not in str(res)


@pytest.mark.parametrize("r_a, problem", [
    (100000.0, "inside the planet"),  # 100000 km meant: 1e8 m
    (3000e3, "inside the planet"),  # below radius 3397 km
    (3450e3, "below the periapsis radius"),  # above the surface, below r_p = 3466 km
])
def test_an_impossible_apoapsis_target_is_refused_before_flying(monkeypatch, r_a, problem):
    _no_flights(monkeypatch)
    with pytest.raises(TargetingError, match=rf"r_apoapsis = {r_a:.8g} m is {problem}") as err:
        target(mars_aerocapture(), "orbit.r_periapsis", (3466e3, 3478e3), r_apoapsis=r_a)
    if problem == "inside the planet":  # suggests the radius in m of r_a km and of r_a altitude
        assert f"{r_a * 1e3:.8g}" in str(err.value)
        assert f"{r_a + MARS_RADIUS:.8g}" in str(err.value)


def test_no_bracket_for_an_apoapsis_target_speaks_in_apoapsis_radii():
    # vacuum Kepler: r_a = 2a - r_p = 5400 km and 6400 km, both below 8000 km
    with pytest.raises(TargetingError, match="orbit.a: no bracket") as err:
        target(_vacuum_elliptic(5000e3), "orbit.a", (4500e3, 5000e3), r_apoapsis=8000e3)
    msg = str(err.value)
    m = re.search(r"r_apoapsis = (\S+) m at 4500000 and (\S+) m at 5000000, .*both below", msg)
    assert m, msg
    assert float(m[1]) == pytest.approx(2 * 4500e3 - 3600e3, rel=1e-4)
    assert float(m[2]) == pytest.approx(2 * 5000e3 - 3600e3, rel=1e-4)
    assert "e_final" not in msg


def test_a_flight_into_the_surface_names_the_value_flown():
    # r_p = 3400 km is 3 km above Mars's surface: the tether hits the ground
    with pytest.raises(TargetingError, match=r"^orbit\.r_periapsis = 3400000 \(the bracket's "
                       r"lower end\): the flight hit the surface at t = [\d.]+ s; narrow"):
        target(mars_aerocapture(), "orbit.r_periapsis", (3400e3, 3478e3), e_final=0.95,
               engine="rust")


@pytest.mark.parametrize("path", ["tether.n_rods", "simulation.engine"])
def test_a_whole_number_or_a_choice_is_refused_before_flying(monkeypatch, path):
    _no_flights(monkeypatch)
    with pytest.raises(TargetingError, match=rf"^{re.escape(path)}: .*aerotether\.sweep"):
        target(mars_aerocapture(), path, (2, 6), e_final=0.9991)


def _linear_flights(monkeypatch, e_of):
    """Flights whose final e is ``e_of(scenario)`` (roots known exactly)."""
    def fly(scenario, **kw):
        e = e_of(scenario)
        ra = math.inf if e >= 1 else 1e9
        return e, ra, None, None
    monkeypatch.setattr(targeting, "_fly_to_final_orbit", fly, raising=False)


@pytest.mark.parametrize("bracket", [(270.0, 290.0), (-90.0, -70.0)])
def test_an_angle_margin_is_in_degrees_whatever_the_bracket(monkeypatch, bracket):
    # e = 0.995 at alpha0 = 275 deg (= -85 deg) and 1 at 280 deg (= -80 deg):
    # the same physical problem in both brackets, a margin of 5 deg in both
    def e_of(sc):
        deg = math.degrees(sc.initial["alpha0"]) % 360.0
        return 0.995 + (deg - 275.0) / 1000.0
    _linear_flights(monkeypatch, e_of)
    res = target(mars_aerocapture(), "initial.alpha0_deg", bracket, e_final=0.995)
    assert res.margin == pytest.approx(5.0, abs=1e-6)
    assert res.units == "deg" and res.margin_relative_to is None
    assert "capture margin: 5 deg" in str(res)
    assert "%" not in str(res)


def test_a_density_margin_is_a_fraction_of_the_density(monkeypatch):
    # e = 0.999 at the preset's rho_ref and 1 at 0.9 of it: a 10 % margin
    rho0 = mars_aerocapture().params["atmosphere"]["rho_ref"]
    _linear_flights(monkeypatch,
                    lambda sc: 1.0 + 0.01 * (0.9 - sc.params["atmosphere"]["rho_ref"] / rho0))
    res = target(mars_aerocapture(), "atmosphere.rho_ref", (0.8 * rho0, 1.2 * rho0),
                 e_final=0.999, xtol=1e-12 * rho0)
    assert res.units == "kg/m^3" and res.margin_relative_to == "the density"
    assert res.relative_margin == pytest.approx(0.1, rel=1e-6)
    assert "10 % of the density" in str(res)


def test_no_value_is_flown_twice(monkeypatch, capsys):
    """Brent's method asks again for the bracket ends it was given, the
    result is flown once more, and the escape solve asks for the ends a
    third time: the Mars alpha0 target took 17 flights, 5 of them repeats
    (12 since). Counted here on flights with a known linear e (the root at
    275 deg, escape at 280 deg); with progress each flight prints as it
    starts and again, with its e_final, when it lands."""
    calls = []

    def e_of(sc):
        deg = math.degrees(sc.initial["alpha0"])
        calls.append(deg)
        return 0.995 + (deg - 275.0) / 1000.0
    _linear_flights(monkeypatch, e_of)
    res = target(mars_aerocapture(), "initial.alpha0_deg", (270.0, 290.0), e_final=0.995,
                 progress=True)
    assert res.value == pytest.approx(275.0, abs=1e-6)
    assert res.escape_value == pytest.approx(280.0, abs=1e-6)
    assert len(calls) == len(set(calls)) == len(res.runs)
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == len(calls)
    assert lines[0] == "  flight 1: initial.alpha0_deg = 270 ... e_final = 0.990000"
