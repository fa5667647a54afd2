"""Two-body tools (aerotether.geometry.orbits): round trips elements <-> r, v,
and identities that hold for any Kepler orbit (vis-viva, h² = mu p)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from aerotether.errors import ModelError
from aerotether.geometry.orbits import (
    Orbit,
    eccentricity_inclination,
    elements,
    state_at_radius,
    state_from_elements,
)

MU = 4.2828e13


def _angle_diff(a, b):
    return np.abs((a - b + np.pi) % (2 * np.pi) - np.pi)


@pytest.mark.parametrize("e", [0.3, 0.9992, 1.45, 3.0])
def test_round_trip_elements_state_elements(e):
    rng = np.random.default_rng(int(e * 1000))
    K = 200
    p = rng.uniform(3.5e6, 2e7, K)
    i = rng.uniform(0.05, np.pi - 0.05, K)
    raan = rng.uniform(0, 2 * np.pi, K)
    argp = rng.uniform(0, 2 * np.pi, K)
    numax = np.arccos(-1 / e) - 0.05 if e > 1 else np.pi
    nu = rng.uniform(-numax, numax, K)
    r, v = state_from_elements(p, e, i, raan, argp, nu, MU)
    assert r.shape == (3, K)
    el = elements(r, v, MU)
    assert np.allclose(el.p, p, rtol=1e-12)
    assert np.allclose(el.e, e, rtol=1e-11)
    assert np.allclose(el.i, i, atol=1e-12)
    assert np.max(_angle_diff(el.raan, raan)) < 1e-11
    assert np.max(_angle_diff(el.argp, argp)) < 1e-9
    assert np.max(_angle_diff(el.nu, nu)) < 1e-9
    # identities: vis-viva, a(1-e²) = p, h² = mu p, r_p = a(1-e)
    rn, v2 = np.linalg.norm(r, axis=0), np.sum(v * v, axis=0)
    assert np.allclose(v2, MU * (2 / rn - 1 / el.a), rtol=1e-11)
    assert np.allclose(el.a * (1 - el.e**2), el.p, rtol=1e-9)
    assert np.allclose(el.h**2, MU * el.p, rtol=1e-12)
    assert np.allclose(el.r_periapsis, el.a * (1 - el.e), rtol=1e-9)
    assert np.allclose(el.energy, -MU / (2 * el.a), rtol=1e-12)
    if e > 1:
        assert np.all(el.a < 0) and np.all(np.isinf(el.r_apoapsis))
    else:
        assert np.allclose(el.r_apoapsis, el.a * (1 + e), rtol=1e-9)


@pytest.mark.parametrize("e", [0.3, 0.9992, 1.45])
def test_eccentricity_inclination_recovers_the_conic(e):
    """The sweep's slim (e, i): the e and i the states were built from
    (state_from_elements), batched and single, and radial input refused."""
    rng = np.random.default_rng(int(e * 100))
    K = 50
    i = rng.uniform(0.05, np.pi - 0.05, K)
    numax = np.arccos(-1 / e) - 0.05 if e > 1 else np.pi
    r, v = state_from_elements(rng.uniform(3.5e6, 2e7, K), e, i, rng.uniform(0, 2 * np.pi, K),
                               rng.uniform(0, 2 * np.pi, K), rng.uniform(-numax, numax, K), MU)
    e_got, i_got = eccentricity_inclination(r, v, MU)
    assert e_got.shape == (K,) and np.allclose(e_got, e, rtol=1e-12, atol=0)
    assert np.allclose(i_got, i, rtol=0, atol=1e-12)
    e1, i1 = eccentricity_inclination(r[:, 3], v[:, 3], MU)
    assert isinstance(e1, float) and e1 == pytest.approx(e, rel=1e-12)
    assert i1 == pytest.approx(i[3], abs=1e-12)
    with pytest.raises(ModelError, match="radial"):
        eccentricity_inclination(r[:, 0], 2.0 * r[:, 0], MU)


def test_circular_and_equatorial_conventions():
    r0 = 4.0e6
    vc = np.sqrt(MU / r0)
    # circular, inclined: argp = 0, nu = argument of latitude
    i, raan, u = 0.4, 1.0, 2.0
    r, v = state_from_elements(r0, 0.0, i, raan, 0.0, u, MU)
    el = elements(r, v, MU)
    assert el.e < 1e-14 and el.argp == 0.0
    assert np.isclose(el.raan, raan, atol=1e-14) and np.isclose(el.nu, u, atol=1e-13)
    assert np.isclose(el.a, r0, rtol=1e-14)
    # equatorial prograde circular: raan = argp = 0, nu = true longitude
    el = elements(np.array([0.0, r0, 0.0]), np.array([-vc, 0.0, 0.0]), MU)
    assert el.i == 0.0 and el.raan == 0.0 and el.argp == 0.0
    assert np.isclose(el.nu, np.pi / 2, atol=1e-15)
    # equatorial retrograde eccentric: i = π, raan = 0, argp measured about h from e1
    r, v = state_from_elements(5e6, 0.2, np.pi, 0.0, 0.7, 0.3, MU)
    el = elements(r, v, MU)
    assert np.isclose(el.i, np.pi) and el.raan == 0.0
    assert np.isclose(el.argp, 0.7, atol=1e-12) and np.isclose(el.nu, 0.3, atol=1e-12)
    r2, v2 = state_from_elements(el.p, el.e, el.i, el.raan, el.argp, el.nu, MU)
    assert np.allclose(r2, r, rtol=1e-13) and np.allclose(v2, v, rtol=1e-13)


def test_hyperbolic_orbit_from_vinf_and_periapsis():
    """Paper Table 2: v∞ = 2.649 km/s, r_p = 3472.8 km, i = 24°, start at 3654 km."""
    o = Orbit.from_dict({"kind": "hyperbolic", "v_inf": 2649.0, "r_periapsis": 3472.8e3,
                         "inclination": np.radians(24.0), "raan": 0.0, "arg_periapsis": 0.0})
    r, v = o.state_at_radius(MU, 3654.0e3, inbound=True)
    assert np.isclose(np.linalg.norm(r), 3654.0e3, rtol=1e-14)
    # vis-viva with a = -mu/v∞²: v² = v∞² + 2 mu / r
    assert np.isclose(v @ v, 2649.0**2 + 2 * MU / 3654.0e3, rtol=1e-13)
    assert r @ v < 0  # inbound
    el = elements(r, v, MU)
    assert np.isclose(el.r_periapsis, 3472.8e3, rtol=1e-13)
    assert np.isclose(el.i, np.radians(24.0), atol=1e-14)
    assert el.nu < 0
    r_out, v_out = o.state_at_radius(MU, 3654.0e3, inbound=False)
    assert r_out @ v_out > 0
    assert np.isclose(elements(r_out, v_out, MU).nu, -el.nu, atol=1e-13)


def test_elliptic_from_a_or_apoapsis():
    rp, ra = 3.5e6, 2.0e7
    o1 = Orbit.elliptic(rp, r_apoapsis=ra, inclination=0.3, raan=0.2, arg_periapsis=1.0)
    o2 = Orbit.elliptic(rp, a=0.5 * (rp + ra), inclination=0.3, raan=0.2, arg_periapsis=1.0)
    r1, v1 = o1.state_at_radius(MU, 1e7)
    r2, v2 = state_at_radius(o2.as_dict(), MU, 1e7)
    assert np.allclose(r1, r2, rtol=1e-14) and np.allclose(v1, v2, rtol=1e-14)
    el = elements(r1, v1, MU)
    assert np.isclose(el.r_apoapsis, ra, rtol=1e-12) and np.isclose(el.r_periapsis, rp, rtol=1e-12)
    assert np.isclose(el.argp, 1.0, atol=1e-12)
    # at apoapsis inbound/outbound coincide (nu = ±π)
    ra_state = o1.state_at_radius(MU, ra)
    assert np.isclose(np.linalg.norm(ra_state[0]), ra, rtol=1e-12)


def test_circular_orbit_placement():
    r0 = 3.8e6
    o = Orbit.elliptic(r0, r_apoapsis=r0, inclination=0.5, raan=1.0, arg_periapsis=0.3)
    r, v = o.state_at_radius(MU, r0)
    assert np.isclose(np.linalg.norm(r), r0, rtol=1e-15)
    assert np.isclose(np.linalg.norm(v), np.sqrt(MU / r0), rtol=1e-15) and abs(r @ v) < 1e-6
    el = elements(r, v, MU)
    assert np.isclose(el.nu, 0.3, atol=1e-13)  # argument of latitude = arg_periapsis
    with pytest.raises(ModelError, match="not on the circular"):
        o.state_at_radius(MU, 1.01 * r0)


def test_errors():
    o = Orbit.hyperbolic(2649.0, 3472.8e3)
    with pytest.raises(ModelError, match="below the periapsis"):
        o.state_at_radius(MU, 3.0e6)
    with pytest.raises(ModelError, match="above the apoapsis"):
        Orbit.elliptic(3.5e6, r_apoapsis=4e6).state_at_radius(MU, 5e6)
    with pytest.raises(ModelError, match="exactly one"):
        Orbit.elliptic(3.5e6).conic(MU)
    with pytest.raises(ModelError, match=r"^orbit\.inc: unknown key; allowed: kind, r_periapsis, inclination"):
        Orbit.from_dict({"kind": "hyperbolic", "v_inf": 1.0, "r_periapsis": 1.0, "inc": 0.0})
    with pytest.raises(ModelError, match="radial"):
        elements(np.array([4e6, 0, 0]), np.array([100.0, 0, 0]), MU)


@pytest.mark.parametrize("e, nu_deg", [(0.3, -120.0), (0.3, 50.0), (0.0001, -30.0),
                                        (1.569, -100.0), (1.569, 20.0), (1.0000001, -60.0)])
def test_time_since_periapsis_matches_two_body_integration(e, nu_deg):
    """Kepler's equation against a numerical two-body flight (scipy DOP853,
    an independent route): flying the conic from (r, v) for the time it
    gives lands at periapsis (r.v = 0, |r| = p / (1 + e))."""
    from scipy.integrate import solve_ivp

    from aerotether.geometry.orbits import state_from_elements, time_since_periapsis

    mu, p = 4.2828e13, 3.4728e6 * (1 + e)
    r, v = state_from_elements(p, e, 0.4, 0.3, 0.2, math.radians(nu_deg), mu)
    dt = -time_since_periapsis(r, v, mu)

    def f(t, y):
        rr = y[:3]
        return np.concatenate([y[3:], -mu * rr / np.linalg.norm(rr) ** 3])

    sol = solve_ivp(f, (0.0, dt), np.concatenate([r, v]), method="DOP853", rtol=1e-12,
                    atol=1e-6)
    rf, vf = sol.y[:3, -1], sol.y[3:, -1]
    assert np.linalg.norm(rf) == pytest.approx(p / (1 + e), rel=1e-8)
    assert abs(rf @ vf) / (np.linalg.norm(rf) * np.linalg.norm(vf)) < 1e-7
    assert (dt > 0) == (nu_deg < 0)
