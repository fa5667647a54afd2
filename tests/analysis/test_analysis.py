"""Derived quantities (aerotether.analysis.derived): conventions checked on
configurations whose answer is known by construction."""

from __future__ import annotations

import numpy as np
import pytest

from builders import ALPHA0, ALPHA_DOT0, MARS_R, ORBIT, R_CM, make_params, random_state

from aerotether.analysis import derived as analysis
from aerotether.geometry.initial import cartesian, initial_state, state_from_cartesian
from aerotether.model.layout import n_coords


def _rotation(axis, angle):
    a = axis / np.linalg.norm(axis)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K


def test_energy_matches_reference_system():
    """T + V from the kinematics alone (formulation §4) equals the
    reference model's energy: two independent codings of the same T, V."""
    ref = pytest.importorskip("aerotether.reference")
    params = make_params(N=3)
    system = ref.System.from_dict(params)
    rng = np.random.default_rng(5)
    Y = np.stack([random_state(params, rng) for _ in range(6)], axis=1)
    mine = analysis.energy(params, Y)
    theirs = analysis.energy(system, Y)
    assert mine.shape == (6,)
    assert np.allclose(mine, theirs, rtol=1e-12, atol=0)


def test_energy_with_moving_attachments_matches_rust_system():
    aerotether = pytest.importorskip("aerotether")
    params = make_params(N=2, attach_rate=True)
    try:
        system = aerotether.System.from_dict(params)
    except AttributeError as exc:
        pytest.skip(f"aerotether.System unavailable: {exc}")
    rng = np.random.default_rng(12)
    Y = np.stack([random_state(params, rng) for _ in range(4)], axis=1)
    t = np.array([0.0, 10.0, 100.0, 1000.0])
    assert np.allclose(analysis.energy(params, Y, t), analysis.energy(system, Y, t),
                       rtol=1e-12, atol=0)


def test_tensions_by_hand():
    params = make_params(N=2, damping=3.0)
    y = random_state(params, np.random.default_rng(6))
    n = n_coords(params)
    k = params["tether"]["segments"][0]["stiffness"]
    expect = [k * y[8] + 3.0 * y[n + 8], k * y[11] + 3.0 * y[n + 11]]
    assert np.allclose(analysis.spring_tensions(params, y), expect, rtol=1e-15)
    Y = np.stack([y, 2 * y], axis=1)
    assert np.allclose(analysis.spring_tensions(params, Y)[:, 1], 2 * np.array(expect))


@pytest.mark.parametrize("beta", [0.0, 0.2, -0.35])
def test_rod_angles_in_and_out_of_plane(beta):
    """Tether at α0 in the orbit plane, then tilted out of it by β about the
    c.m. (axis u × ĥ, which keeps the c.m. and its orbit): the analysis must
    return (α0, β) for every rod, for the probe's and the orbiter's 1-axes."""
    params = make_params(N=3)
    a0 = 0.4  # positive: the orbiter leads the probe in the direction of motion
    y = initial_state(params, ORBIT, R_CM, a0, ALPHA_DOT0)
    c = cartesian(params, y).as_dict()
    u = c["rod_axis"][0]
    h = np.cross(c["cm_r"], c["cm_v"])
    Rm = _rotation(np.cross(u, h), beta)
    cm_r, cm_v = c["cm_r"], c["cm_v"]
    new = dict(c)
    for r_name, v_name in [("probe_r", "probe_v"), ("rod_base_r", "rod_base_v"),
                           ("tether_top_r", "tether_top_v")]:
        new[r_name] = cm_r + (c[r_name] - cm_r) @ Rm.T
        new[v_name] = cm_v + (c[v_name] - cm_v) @ Rm.T
    for name in ("probe_dcm", "orbiter_dcm"):
        new[name] = Rm @ c[name]
    for name in ("probe_omega", "orbiter_omega", "rod_axis", "rod_omega"):
        new[name] = c[name] @ Rm.T
    y2 = state_from_cartesian(params, new)
    k2 = cartesian(params, y2)
    assert np.allclose(k2.cm_r, cm_r, atol=1e-8) and np.allclose(k2.cm_v, cm_v, atol=1e-11)
    ip, op = analysis.rod_angles(params, y2)
    assert np.allclose(ip, a0, atol=1e-12) and np.allclose(op, beta, atol=1e-12)
    # the sign convention: the orbiter is ahead along the motion for α0 > 0
    assert (k2.orbiter_r - k2.probe_r) @ cm_v > 0
    for body in ("probe", "orbiter"):
        att = analysis.attitude(params, y2, body=body)
        assert att["in_plane"] == pytest.approx(a0, abs=1e-12)
        assert att["out_of_plane"] == pytest.approx(beta, abs=1e-12)
    if beta == 0.0:
        # default attitude: body axes (u, ĥ×u, ĥ) = Rz(α0) in the orbit frame
        att = analysis.attitude(params, y2, body="probe")
        assert np.allclose(att["euler_321_orbit"], [a0, 0, 0], atol=1e-12)
        assert np.allclose(att["alpha"], y2[3:6])


def test_altitudes_and_cm_elements():
    params = make_params(N=3)
    y = initial_state(params, ORBIT, R_CM, ALPHA0, ALPHA_DOT0)
    alt = analysis.altitudes(params, y)
    assert alt["probe"] == pytest.approx(y[0] - MARS_R, rel=1e-15)
    assert alt["cm"] == pytest.approx(R_CM - MARS_R, rel=1e-12)
    assert alt["tether_min"] >= min(alt["probe"], alt["orbiter"]) - 1e3
    el = analysis.cm_elements(params, y)
    mu = params["planet"]["mu"]
    assert el.r_periapsis == pytest.approx(ORBIT["r_periapsis"], rel=1e-13)
    assert el.e == pytest.approx(1 + ORBIT["r_periapsis"] * ORBIT["v_inf"] ** 2 / mu, rel=1e-13)
    assert el.i == pytest.approx(ORBIT["inclination"], abs=1e-14)


def test_aero_loads_wind_and_density():
    """A probe at rest in the rotating atmosphere feels no wind; a radial
    velocity w gives q = ½ ρ w² with ρ = ρ_ref at h_ref; vacuum gives 0."""
    params = make_params(N=1, attach=False)
    n = n_coords(params)
    atm, Om = params["atmosphere"], params["planet"]["rotation_rate"]
    y = np.zeros(2 * n)
    y[0] = MARS_R + atm["h_ref"]
    y[1] = 0.7
    y[n + 1] = Om  # co-rotating, on the equator (φ2 = 0)
    a = analysis.aero_loads(params, y)
    assert a["probe_rho"] == pytest.approx(atm["rho_ref"], rel=1e-15)
    assert a["probe_wind"] < 1e-12 and a["orbiter_wind"] < 1e-12
    y[n] = 250.0
    a = analysis.aero_loads(params, y)
    assert a["probe_q"] == pytest.approx(0.5 * atm["rho_ref"] * 250.0**2, rel=1e-13)
    assert a["probe_rho_v3"] == pytest.approx(atm["rho_ref"] * 250.0**3, rel=1e-13)
    # the orbiter is one tether length higher: ρ lower by exp(-L/H)
    L = sum(s["length"] + s["unstretched"] for s in params["tether"]["segments"])
    assert a["orbiter_rho"] / a["probe_rho"] == pytest.approx(np.exp(-L / atm["scale_height"]),
                                                              rel=1e-12)
    vac = make_params(N=1, atmosphere=False)
    assert analysis.aero_loads(vac, y)["probe_q"] == 0.0


def test_summary_shapes():
    params = make_params(N=2)
    rng = np.random.default_rng(8)
    Y = np.stack([random_state(params, rng) for _ in range(7)], axis=1)
    s = analysis.summary(params, Y, np.linspace(0, 6, 7))
    assert s["tensions"].shape == (2, 7) and s["rod_in_plane"].shape == (2, 7)
    assert s["energy"].shape == (7,) and s["elements"]["e"].shape == (7,)
    assert s["probe_attitude"]["euler_321_orbit"].shape == (3, 7)
    assert s["aero"]["probe_q"].shape == (7,)
