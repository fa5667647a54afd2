"""Kinematics (aerotether.geometry.kinematics): positions against the chain
written out by hand, velocities against finite differences of positions."""

from __future__ import annotations

import numpy as np
import pytest

from aerotether.errors import ModelError
from aerotether.geometry.kinematics import ROD_POINT_FRACTIONS, kinematics
from aerotether.geometry.rotations import euler_321, euler_321_angles, rot_y, rot_z
from aerotether.model.layout import n_coords

from builders import make_params, random_state


def test_rotations_and_321_inverse():
    rng = np.random.default_rng(1)
    a = rng.uniform(-3, 3, (3, 50))
    a[1] = rng.uniform(-1.5, 1.5, 50)
    T = euler_321(*a)
    assert T.shape == (50, 3, 3)
    assert np.allclose(np.einsum("kji,kjl->kil", T, T), np.eye(3), atol=1e-14)
    back = np.array(euler_321_angles(T))
    assert np.allclose(back, a, atol=1e-13)
    # active rotation: Rz(pi/2) maps e1 to e2
    assert np.allclose(rot_z(np.pi / 2) @ [1, 0, 0], [0, 1, 0], atol=1e-16)
    assert np.allclose(rot_y(np.pi / 2) @ [0, 0, 1], [1, 0, 0], atol=1e-16)


def test_positions_match_hand_chain():
    """Build the chain of formulation §1 by hand for one state."""
    params = make_params(N=2)
    rng = np.random.default_rng(2)
    y = random_state(params, rng)
    t = 0.0
    n = n_coords(params)
    q = y[:n]
    Te = rot_z(q[1]) @ rot_y(q[2])
    Tp = euler_321(*q[3:6])
    P = np.array([q[0], 0, 0])
    B = P + Tp @ np.array(params["probe"]["attach"])
    pts = []
    for i, seg in enumerate(params["tether"]["segments"]):
        a1, a2, x = q[6 + 3 * i: 9 + 3 * i]
        b = euler_321(a1, a2) @ [1, 0, 0]
        pts.append([B + f * seg["length"] * b for f in ROD_POINT_FRACTIONS])
        B = B + (seg["length"] + seg["unstretched"] + x) * b
    O = B + euler_321(*q[12:15]) @ np.array(params["orbiter"]["attach"])
    k = kinematics(params, y, t)
    assert np.allclose(k.probe_r, Te @ P, rtol=1e-15, atol=1e-8)
    assert np.allclose(k.orbiter_r, Te @ O, rtol=1e-15, atol=1e-8)
    assert np.allclose(k.rod_points_r, np.einsum("ij,abj->abi", Te, np.array(pts)), atol=1e-8)
    assert np.allclose(k.tether_top_r, Te @ B, atol=1e-8)
    # probe is at R_p along p1: latitude = -phi2
    assert np.isclose(np.linalg.norm(k.probe_r), q[0], rtol=1e-15)
    assert np.isclose(np.arcsin(k.probe_r[2] / q[0]), -q[2], atol=1e-14)
    m = [1000.0] + [64.47 / 2] * 2 + [1000.0]
    cm = (1000 * k.probe_r + 1000 * k.orbiter_r + 64.47 / 2 * k.rod_cm_r.sum(0)) / sum(m)
    assert np.allclose(k.cm_r, cm, atol=1e-8)
    assert np.allclose(np.linalg.norm(k.rod_axis, axis=1), 1.0, atol=1e-15)


def test_vectorised_equals_single():
    params = make_params(N=3, attach_rate=True)
    rng = np.random.default_rng(3)
    Y = np.stack([random_state(params, rng) for _ in range(5)], axis=1)
    t = np.linspace(0, 10, 5)
    kv = kinematics(params, Y, t)
    for j in range(5):
        ks = kinematics(params, Y[:, j], t[j])
        for name, val in ks.as_dict().items():
            if name == "total_mass":
                continue
            assert np.allclose(getattr(kv, name)[..., j], val, rtol=0, atol=1e-9), name


@pytest.mark.parametrize("attach_rate", [False, True])
def test_velocities_match_finite_differences(attach_rate):
    """Along a smooth made-up trajectory q(t) = q0 + q̇0 t + ½ a t², the
    analytic velocities equal d/dt of the positions (central differences,
    4th order, h = 1e-3 s: truncation ~ h⁴ |R⁽⁵⁾| ≪ 1e-6 m/s)."""
    params = make_params(N=3, attach_rate=attach_rate)
    rng = np.random.default_rng(4)
    y0 = random_state(params, rng)
    n = n_coords(params)
    acc = rng.uniform(-1e-4, 1e-4, n)

    def state(t):
        q = y0[:n] + y0[n:] * t + 0.5 * acc * t**2
        return np.concatenate([q, y0[n:] + acc * t])

    t0, h = 3.0, 1e-3
    ts = t0 + h * np.array([-2, -1, 1, 2])
    Y = np.stack([state(t) for t in ts], axis=1)
    kk = kinematics(params, Y, ts)
    k0 = kinematics(params, state(t0), t0)

    def fd(a):
        return (a[..., 0] - 8 * a[..., 1] + 8 * a[..., 2] - a[..., 3]) / (12 * h)

    pairs = [("probe_r", "probe_v"), ("orbiter_r", "orbiter_v"), ("rod_base_r", "rod_base_v"),
             ("rod_cm_r", "rod_cm_v"), ("rod_points_r", "rod_points_v"),
             ("tether_top_r", "tether_top_v"), ("cm_r", "cm_v")]
    for r_name, v_name in pairs:
        err = np.max(np.abs(fd(getattr(kk, r_name)) - getattr(k0, v_name)))
        assert err < 2e-6, (r_name, err)
    # angular velocities: Ṫ Tᵀ = [Ω]×
    for dcm, om in [("probe_dcm", "probe_omega"), ("orbiter_dcm", "orbiter_omega")]:
        A = getattr(kk, dcm)
        Ad = fd(A)
        W = Ad @ getattr(k0, dcm).T
        w = np.array([W[2, 1], W[0, 2], W[1, 0]])
        assert np.allclose(w, getattr(k0, om), atol=1e-9), dcm
    # rod axes: ḃ = Ω_rod × b
    bd = fd(kk.rod_axis)
    assert np.allclose(bd, np.cross(k0.rod_omega, k0.rod_axis), atol=1e-9)


def test_bad_shape_raises():
    params = make_params(N=2)
    with pytest.raises(ModelError, match="2n = 30"):
        kinematics(params, np.zeros(29))


def test_velocities_along_a_simulated_trajectory():
    """Same check along a real flight (Rust model, spinning 3-rod tether with
    offsets): velocities vs 4th-order differences of positions sampled from
    the integrator's dense output at h = 0.01 s (truncation ≪ 1e-5 m/s)."""
    aerotether = pytest.importorskip("aerotether")
    from aerotether.geometry.initial import initial_state
    from aerotether.flight.simulation import simulate

    params = make_params(N=3, atmosphere=False, attach=True)
    try:
        system = aerotether.System.from_dict(params)
    except AttributeError as exc:
        pytest.skip(f"aerotether.System unavailable: {exc}")
    orbit = {"kind": "hyperbolic", "v_inf": 2649.0, "r_periapsis": 3472.8e3,
             "inclination": 0.4, "raan": 0.0, "arg_periapsis": 0.0}
    y0 = initial_state(params, orbit, 3654.0e3, 1.0, -0.01, stretch="none")  # springs ring
    h = 1e-2
    t = 20.0 + h * np.array([-2, -1, 0, 1, 2])
    tr = simulate(system, y0, (0.0, 20.0 + 2 * h), t_eval=np.concatenate([[0.0], t]),
                  rtol=1e-12, builtin_events=False)
    kk = kinematics(params, tr.y[:, 1:], t)
    for r_name, v_name in [("probe_r", "probe_v"), ("orbiter_r", "orbiter_v"),
                           ("rod_points_r", "rod_points_v"), ("cm_r", "cm_v")]:
        R = getattr(kk, r_name)
        fd = (R[..., 0] - 8 * R[..., 1] + 8 * R[..., 3] - R[..., 4]) / (12 * h)
        err = np.max(np.abs(fd - getattr(kk, v_name)[..., 2]))
        print(f"{v_name}: max |FD - analytic| = {err:.1e} m/s")
        assert err < 1e-5, (r_name, err)
