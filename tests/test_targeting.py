"""Targeting by bracketing root solves (aerotether.targeting)."""

import math

import pytest

from aerotether.errors import TargetingError
from aerotether.scenarios import Scenario, mars_aerocapture
from aerotether.targeting import target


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
