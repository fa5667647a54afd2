"""Initial conditions (aerotether.geometry.initial): the c.m. lands on the
orbit, the tether is straight at α0 and spins at the requested rate, the
spin pre-stretch balances the centripetal load, Cartesian <-> q round trips."""

from __future__ import annotations

import numpy as np
import pytest

from builders import ALPHA0, ALPHA_DOT0, ORBIT, R_CM, make_params, random_state

from aerotether.analysis import derived as analysis
from aerotether.errors import ModelError
from aerotether.geometry.initial import cartesian, initial_state, spin_stretch, state_from_cartesian
from aerotether.geometry.rotations import euler_321
from aerotether.model.layout import n_coords
from aerotether.geometry.orbits import Orbit, elements, state_at_radius



def _system(params):
    at = pytest.importorskip("aerotether")
    return at.System.from_dict(params)


def _reference_system(params):
    ref = pytest.importorskip("aerotether.reference")
    return ref.System.from_dict(params)


@pytest.mark.parametrize("path", ["python", "rust"])  # a dict / a System (crate::initial)
@pytest.mark.parametrize("stretch", ["spin", "none"])
@pytest.mark.parametrize("orbit", [
    ORBIT,
    {"kind": "elliptic", "r_apoapsis": 2.0e7, "r_periapsis": 3.48e6, "inclination": 1.2,
     "raan": 2.0, "arg_periapsis": 0.5},
])
def test_cm_on_orbit_to_rounding(stretch, orbit, path):
    params = make_params(N=3)
    src = params if path == "python" else _system(params)
    y = initial_state(src, orbit, R_CM, ALPHA0, ALPHA_DOT0, stretch=stretch)
    assert y.shape == (2 * n_coords(params),)
    k = cartesian(params, y)
    r, v = state_at_radius(orbit, params["planet"]["mu"], R_CM, inbound=True)
    assert np.max(np.abs(k.cm_r - r)) < 4 * np.finfo(float).eps * R_CM
    assert np.max(np.abs(k.cm_v - v)) < 8 * np.finfo(float).eps * np.linalg.norm(v)
    if stretch == "none":
        assert np.all(y[8:15:3] == 0.0)


@pytest.mark.parametrize("rate", ["relative", "inertial"])
def test_straight_tether_at_alpha0_spinning(rate):
    params = make_params(N=4)
    mu = params["planet"]["mu"]
    y = initial_state(params, ORBIT, R_CM, ALPHA0, ALPHA_DOT0, rate=rate)
    k = cartesian(params, y)
    ip, op = analysis.rod_angles(params, y)
    # α0 = 280.7° is -79.3° in (-π, π]
    assert np.allclose(ip, ALPHA0 - 2 * np.pi, atol=1e-13)
    assert np.allclose(op, 0.0, atol=1e-13)
    r, v = state_at_radius(ORBIT, mu, R_CM)
    h = np.cross(r, v)
    hhat = h / np.linalg.norm(h)
    theta_dot = np.linalg.norm(h) / R_CM**2  # rate of the local vertical
    w_expect = ALPHA_DOT0 + (theta_dot if rate == "relative" else 0.0)
    for w in [k.probe_omega, k.orbiter_omega]:
        assert np.allclose(w, w_expect * hhat, rtol=0, atol=1e-15)
    for w, b in zip(k.rod_omega, k.rod_axis):  # rods: only ω ⊥ b is physical
        assert np.allclose(w - (w @ b) * b, w_expect * hhat, rtol=0, atol=1e-15)
    # end-body 1-axes along the tether, 3-axes along h
    u = k.rod_axis[0]
    for A in (k.probe_dcm, k.orbiter_dcm):
        assert np.allclose(A[:, 0], u, atol=1e-14) and np.allclose(A[:, 2], hhat, atol=1e-14)
    # every point moves rigidly about the c.m.
    for R, V in [(k.probe_r, k.probe_v), (k.orbiter_r, k.orbiter_v),
                 *zip(k.rod_points_r.reshape(-1, 3), k.rod_points_v.reshape(-1, 3))]:
        assert np.allclose(V, k.cm_v + np.cross(w_expect * hhat, R - k.cm_r), rtol=0, atol=1e-9)
    assert np.allclose(y[-3 * 4 - 3 + 2:-3:3], 0.0)  # stretch rates zero


def test_relative_and_inertial_rates_differ_by_orbital_rate():
    """d(in-plane angle)/dt = ω − θ̇: measure it by finite differences of the
    rod angle along the rigid motion, for both readings of α̇0."""
    params = make_params(N=2)
    mu = params["planet"]["mu"]
    r, v = state_at_radius(ORBIT, mu, R_CM)
    theta_dot = np.linalg.norm(np.cross(r, v)) / R_CM**2
    for rate, expect in [("relative", ALPHA_DOT0), ("inertial", ALPHA_DOT0 - theta_dot)]:
        y = initial_state(params, ORBIT, R_CM, ALPHA0, ALPHA_DOT0, rate=rate)
        n = n_coords(params)
        dt = 1e-2
        Y = np.stack([y[:n] + s * dt * y[n:] for s in (-1, 1)], axis=1)
        Y = np.vstack([Y, np.stack([y[n:]] * 2, axis=1)])
        # c.m. moves on a straight line over ±dt here, so r̂ turns at v_t/r = θ̇
        ip, _ = analysis.rod_angles(params, Y)
        measured = (ip[0, 1] - ip[0, 0]) / (2 * dt)
        assert measured == pytest.approx(expect, rel=1e-4), rate


def test_spin_stretch_balances_centripetal_load():
    """Tension of spring i (k x_i) = ω² Σ_outboard m_j s_j with s_j the
    distance from the c.m. along the tether, recomputed from the final
    Cartesian positions (gravity gradient off)."""
    params = make_params(N=3, attach=False)
    y = initial_state(params, ORBIT, R_CM, ALPHA0, ALPHA_DOT0, rate="inertial",
                      gravity_gradient=False)
    k = cartesian(params, y)
    u = k.rod_axis[0]
    m_half = params["tether"]["segments"][0]["mass"] / 2
    masses = [m_half, m_half]
    tension = analysis.spring_tensions(params, y)
    for i in range(3):
        s_out = [(k.orbiter_r - k.cm_r) @ u]
        m_out = [params["orbiter"]["mass"]]
        for j in range(i + 1, 3):
            s_out += [(p - k.cm_r) @ u for p in k.rod_points_r[j]]
            m_out += masses
        expect = ALPHA_DOT0**2 * np.dot(m_out, s_out)
        assert tension[i] == pytest.approx(expect, rel=1e-12)
    assert tension[0] > tension[2] > 0  # largest nearest the c.m.


def test_spin_stretch_exists_below_the_dumbbell_limit_only():
    """One spring between two point masses (a near-massless rod) spinning at ω:
    k x = ω² m_red (L0 + x), so x = ω² m_red L0 / (k − ω² m_red), and there is
    no equilibrium for ω² ≥ k / m_red (the load outgrows the spring). Physics,
    not the code: below the limit the stretch is that value; above it, a
    ModelError naming initial.alpha_dot0 (not a diverged stretch such as 1e74 m)."""
    params = make_params(N=1, attach=False, seg_mass=1e-9)
    seg = params["tether"]["segments"][0]
    k, L0 = seg["stiffness"], seg["length"] + seg["unstretched"]
    m_red = 1000.0 * 1000.0 / 2000.0
    w2 = 0.5 * k / m_red
    x = spin_stretch(params, w2)
    assert x[0] == pytest.approx(w2 * m_red * L0 / (k - w2 * m_red), rel=1e-9)
    for factor in (1.01, 57.3**2, 1e12):  # just over; a deg/s rate; absurd
        with pytest.raises(ModelError, match=r"^initial\.alpha_dot0: .*rad/s"):
            spin_stretch(params, factor * k / m_red)


def test_spin_stretch_puts_springs_in_equilibrium():
    """With the quasi-static pre-stretch (spin + gravity gradient) the
    springs start with (almost) no axial acceleration; unstretched they
    start with ẍ ~ T/m.  Physics: rigid rotation needs exactly that tension."""
    params = make_params(N=3, atmosphere=False, attach=False)
    system = _reference_system(params)
    n = n_coords(params)
    idx = n + 8 + 3 * np.arange(3)
    acc = {}
    for stretch in ("spin", "none"):
        y = initial_state(params, ORBIT, R_CM, ALPHA0, ALPHA_DOT0, stretch=stretch)
        acc[stretch] = np.abs(system.rhs(0.0, y)[idx])
    assert np.max(acc["none"]) > 1.0  # m/s²: tension ~ 2.6 kN on ~30 kg rods
    assert np.max(acc["spin"]) < 1e-4 * np.max(acc["none"])


def test_attitudes_given():
    params = make_params(N=2)
    A = euler_321(0.3, -0.4, 1.1)
    y = initial_state(params, ORBIT, R_CM, 0.2, 0.001, attitudes={"probe": A,
                                                                  "orbiter": (0.1, 0.2, 0.3)})
    k = cartesian(params, y)
    assert np.allclose(k.probe_dcm, A, atol=1e-14)
    assert np.allclose(y[6 + 6: 6 + 6 + 3], (0.1, 0.2, 0.3), atol=1e-14)
    r, v = state_at_radius(ORBIT, params["planet"]["mu"], R_CM)
    assert np.allclose(k.cm_r, r, rtol=1e-15, atol=1e-8)
    with pytest.raises(ModelError, match="attitudes"):
        initial_state(params, ORBIT, R_CM, 0.2, 0.001, attitudes={"tether": A})


@pytest.mark.parametrize("attach_rate", [False, True])
def test_round_trip_state_cartesian_state(attach_rate):
    params = make_params(N=3, attach_rate=attach_rate)
    rng = np.random.default_rng(7)
    n = n_coords(params)
    scale = np.abs(random_state(params, np.random.default_rng(0))) + 1.0
    for _ in range(20):
        y = random_state(params, rng)
        y[:n] += rng.integers(-2, 3, n) * 2 * np.pi * (np.arange(n) % 3 != 0)  # other branches
        y[0] = abs(y[0])
        t = float(rng.uniform(0, 50))
        y2 = state_from_cartesian(params, cartesian(params, y, t), like=y)
        assert np.max(np.abs(y2 - y) / scale) < 1e-13


def test_initial_state_outbound_and_elements():
    params = make_params(N=2)
    y = initial_state(params, Orbit.from_dict(ORBIT), R_CM, 0.0, 0.0, inbound=False)
    k = cartesian(params, y)
    el = elements(k.cm_r, k.cm_v, params["planet"]["mu"])
    assert el.nu > 0 and el.r_periapsis == pytest.approx(3472.8e3, rel=1e-12)
    with pytest.raises(ModelError, match="rate"):
        initial_state(params, ORBIT, R_CM, 0.0, 0.0, rate="body")


def test_stretch_from_positions_when_not_given():
    """Without 'stretch' in the Cartesian input, x comes from node positions:
    exact up to the rounding of |R| ~ 3.7e6 m (eps |R| ~ 1e-9 m)."""
    params = make_params(N=3)
    y = random_state(params, np.random.default_rng(11))
    cart = cartesian(params, y).as_dict()
    del cart["stretch"], cart["stretch_rate"]
    y2 = state_from_cartesian(params, cart, like=y)
    n = n_coords(params)
    ix = 8 + 3 * np.arange(3)
    assert np.max(np.abs(y2[ix] - y[ix])) < 20 * np.finfo(float).eps * y[0]
    assert np.max(np.abs(y2[n + ix] - y[n + ix])) < 1e-10  # m/s


def test_initial_state_accepts_a_system():
    aerotether = pytest.importorskip("aerotether")
    params = make_params(N=2)
    try:
        system = aerotether.System.from_dict(params)
    except AttributeError as exc:
        pytest.skip(f"aerotether.System unavailable: {exc}")
    y_sys = initial_state(system, ORBIT, R_CM, ALPHA0, ALPHA_DOT0)
    y_dict = initial_state(system.to_dict(), ORBIT, R_CM, ALPHA0, ALPHA_DOT0)
    assert y_sys.size == system.state_size
    _assert_same_state(system.to_dict(), y_sys, y_dict)
    assert np.all(np.isfinite(system.rhs(0.0, y_sys)))


def _assert_same_state(params, y, y_ref, rel=1e-12):
    """Entry by entry to rounding of each entry's own scale: R_p and its
    rate relative; angles to rel rad; stretches to rel of the rod length;
    rates to rel of the largest rate of their kind (an entry that is zero
    in one path may be 1e-19 in the other)."""
    n = n_coords(params)
    q, qd, q0, qd0 = y[:n], y[n:], y_ref[:n], y_ref[n:]
    N = (n - 9) // 3
    L = max(float(s["length"]) for s in params["tether"]["segments"])
    stretch = np.zeros(n, bool)
    stretch[8: 6 + 3 * N: 3] = True
    angle = ~stretch
    angle[0] = False
    assert abs(q[0] - q0[0]) <= rel * q0[0]
    assert np.max(np.abs(q[angle] - q0[angle])) <= rel
    if N:
        assert np.max(np.abs(q[stretch] - q0[stretch])) <= rel * L
    assert abs(qd[0] - qd0[0]) <= rel * max(1.0, abs(qd0[0]))
    w = max(1e-12, np.max(np.abs(qd0[angle])))
    assert np.max(np.abs(qd[angle] - qd0[angle])) <= rel * w
    if N:
        assert np.max(np.abs(qd[stretch] - qd0[stretch])) <= rel * max(1.0, w * L)


_ORBITS = [ORBIT,
           {"kind": "elliptic", "r_apoapsis": 2.0e7, "r_periapsis": 3.48e6,
            "inclination": 1.2, "raan": 2.0, "arg_periapsis": 0.5},
           {"kind": "hyperbolic", "v_inf": 5000.0, "r_periapsis": 3.6e6,
            "inclination": 3.0, "raan": -1.0, "arg_periapsis": 2.5}]


def test_rust_fast_path_equals_the_python_path():
    """initial_state(System, ...) with default attitudes runs crate::initial;
    given the System's dict it runs the Python steps (the reference, which
    the physics tests in this file check). Random systems, orbits, angles,
    rates, moving attachments, both stretch modes, both rate readings, in-
    and outbound: the two agree to rounding."""
    rng = np.random.default_rng(20261213)
    for case in range(60):
        N = int(rng.integers(1, 13))
        params = make_params(N=N, attach=bool(rng.integers(2)),
                             attach_rate=bool(rng.integers(2)),
                             probe_mass=float(10 ** rng.uniform(1, 4)),
                             orbiter_mass=float(10 ** rng.uniform(1, 4)),
                             length=float(10 ** rng.uniform(3, 5)))
        system = _system(params)
        kw = dict(rate=["relative", "inertial"][case % 2], inbound=bool(rng.integers(2)),
                  stretch=["spin", "none"][(case // 2) % 2],
                  gravity_gradient=bool(rng.integers(2)), t0=float(rng.uniform(0, 100)))
        orbit = _ORBITS[case % 3]
        args = (orbit, float(rng.uniform(3.6e6, 4.0e6)), float(rng.uniform(-7, 7)),
                float(rng.uniform(-0.02, 0.02)))
        y = initial_state(system, *args, **kw)
        y_ref = initial_state(system.to_dict(), *args, **kw)
        try:
            _assert_same_state(system.to_dict(), y, y_ref)
        except AssertionError:
            raise AssertionError(f"case {case}: N={N} {kw}: max |dy| "
                                 f"{np.max(np.abs(y - y_ref)):.3g}") from None


def test_rust_fast_path_leaves_refusals_to_python():
    """Where no spin equilibrium exists (a rate in deg/s), the System path
    raises the Python path's ModelError, not a state."""
    system = _system(make_params(N=2))
    with pytest.raises(ModelError, match=r"^initial\.alpha_dot0: the tether cannot hold"):
        initial_state(system, ORBIT, R_CM, ALPHA0, 57.3 * ALPHA_DOT0 * 10)
