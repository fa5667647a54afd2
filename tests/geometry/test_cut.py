"""aerotether.geometry.cut: a state in inertial terms and back for every
layout (docs/conventions.md §3), and the two halves of a chain cut at a
spring.

Expected values: the state itself (a round trip state -> inertial -> state
must return it to rounding); the Rust core's own positions
(``System.positions``, a separate walk in rust/geometry/kinematics.rs); the
autodiff oracle's positions, velocities and angular momenta (tests/oracle,
its own index map); and, at a cut, physics: every material point keeps its
position and velocity, so the total linear and angular momentum are
continuous, and the energy drops by exactly the broken spring's ½ k x².
"""
from __future__ import annotations

import numpy as np
import pytest
from aerotether import System
from aerotether.errors import ModelError
from aerotether.geometry.cut import chain_state, inertial_chain, split_chain, split_params
from autograd import make_jvp
from oracle import angular_momentum
from oracle.lagrangian import _mass_points_flat, _point_masses, model_from_params
from oracle.scenarios import free_end_params, free_end_state, random_params, random_state


def _case(free_end, N, seed=3):
    base = random_params(max(N, 1), seed)
    y = random_state(base, seed=seed + 1)
    if N == 0:
        base["tether"]["segments"] = []
        keep = [j for j in range(12) if j not in (6, 7, 8)]
        y = np.concatenate([y[:12][keep], y[12:][keep]])
    return free_end_params(base, free_end), free_end_state(y, N, free_end)


def _scaled(y, n):
    """A state's entries over their natural size: R against itself, the rest
    against 1 (angles, stretches in m, rates), so "to 1e-12" is relative for
    R (6.5e6 m) and absolute for the rest."""
    s = np.ones_like(y)
    s[0] = abs(y[0])
    s[n] = max(abs(y[n]), 1.0)
    return s


CASES = [(fe, N) for fe in ("none", "probe", "orbiter") for N in (0, 1, 3)
         if not (fe == "none" and N == 0)]


@pytest.mark.parametrize("free_end, N", CASES)
def test_round_trip_state_inertial_state(free_end, N):
    p, y = _case(free_end, N)
    s = System.from_dict(p)
    n = s.n_coords
    t = 0.7
    chain = inertial_chain(s, y, t)
    assert (chain.probe is None) == (free_end == "probe")
    assert (chain.orbiter is None) == (free_end == "orbiter")
    assert chain.points_r.shape == (N + 1, 3) and chain.axes.shape == (N, 3)
    back = chain_state(s, chain, t, like=y)
    err = np.max(np.abs(back - y) / _scaled(y, n))
    assert err < 1e-12, f"round trip off by {err:.2e}"
    # the rod axes are unit vectors and their rates perpendicular to them
    np.testing.assert_allclose(np.linalg.norm(chain.axes, axis=1), 1.0, rtol=1e-15)
    assert np.all(np.abs(np.einsum("ij,ij->i", chain.axes, chain.axes_rate)) < 1e-15)


@pytest.mark.parametrize("free_end, N", CASES)
def test_positions_match_rust_and_the_oracle(free_end, N):
    p, y = _case(free_end, N)
    s = System.from_dict(p)
    t = 0.7
    chain = inertial_chain(s, y, t)
    rust = s.positions(y, t)
    assert set(rust) == {"chain_points"} | ({"probe", "orbiter"} - {free_end})
    scale = np.linalg.norm(chain.points_r[0])
    assert np.max(np.abs(rust["chain_points"] - chain.points_r)) <= 1e-15 * scale
    for name in ("probe", "orbiter"):
        body = getattr(chain, name)
        if body is not None:
            assert np.max(np.abs(rust[name] - body.r)) <= 1e-15 * scale
    # the oracle: c.m. positions and velocities of the bodies and rod points
    m = model_from_params(p)
    n = s.n_coords
    X, Xd = make_jvp(lambda z: _mass_points_flat(m, z))(np.append(y[:n], t))(
        np.append(y[n:], 1.0))
    k = 0
    for name in ("probe", "orbiter"):
        body = getattr(chain, name)
        if body is not None:
            np.testing.assert_allclose(body.r, X[k:k + 3], rtol=0, atol=1e-15 * scale)
            np.testing.assert_allclose(body.v, Xd[k:k + 3], rtol=0, atol=1e-12 * 1e4)
            k += 3
    # rod points: B_i + s y_i b_i from the chain against the oracle's
    segs = p["tether"]["segments"]
    for i, seg in enumerate(segs):
        for f in ((3 - np.sqrt(3)) / 6, (3 + np.sqrt(3)) / 6):
            r = chain.points_r[i] + f * seg["length"] * chain.axes[i]
            v = chain.points_v[i] + f * seg["length"] * chain.axes_rate[i]
            np.testing.assert_allclose(r, X[k:k + 3], rtol=0, atol=1e-15 * scale)
            np.testing.assert_allclose(v, Xd[k:k + 3], rtol=0, atol=1e-8)
            k += 3


def _momentum(params, y, t):
    """Total linear momentum (kg m/s, inertial) from the oracle's point masses."""
    m = model_from_params(params)
    n = len(y) // 2
    _, Xd = make_jvp(lambda z: _mass_points_flat(m, z))(np.append(y[:n], t))(
        np.append(y[n:], 1.0))
    masses, _ = _point_masses(m)
    return sum(mm * Xd[3 * j:3 * j + 3] for j, mm in enumerate(masses))


@pytest.mark.parametrize("i", [0, 1, 2])
def test_a_cut_keeps_momentum_and_drops_the_spring_energy(i):
    p = random_params(3, 5, atmosphere=False)
    p["planet"]["rotation_rate"] = 0.0
    y = random_state(p, 6)
    s = System.from_dict(p)
    t = 0.2
    lower_p, upper_p = split_params(p, i)
    assert len(lower_p["tether"]["segments"]) == i + 1
    assert len(upper_p["tether"]["segments"]) == 2 - i
    lo_c, up_c = split_chain(p, inertial_chain(s, y, t), i)
    lo, up = System.from_dict(lower_p), System.from_dict(upper_p)
    ylo, yup = chain_state(lo, lo_c, t), chain_state(up, up_c, t)
    # every material point where it was, at the speed it had
    full = inertial_chain(s, y, t)
    a, b = inertial_chain(lo, ylo, t), inertial_chain(up, yup, t)
    scale = np.linalg.norm(full.points_r[0])
    np.testing.assert_allclose(a.points_r[:-1], full.points_r[: i + 1], rtol=0, atol=1e-15 * scale)
    np.testing.assert_allclose(b.points_r, full.points_r[i + 1:], rtol=0, atol=1e-15 * scale)
    np.testing.assert_allclose(b.orbiter.v, full.orbiter.v, rtol=0, atol=1e-11)
    np.testing.assert_allclose(a.probe.omega, full.probe.omega, rtol=0, atol=1e-15)
    # momenta (oracle) continuous to rounding
    P = _momentum(p, y, t)
    P2 = _momentum(lower_p, ylo, t) + _momentum(upper_p, yup, t)
    assert np.linalg.norm(P2 - P) <= 1e-13 * np.linalg.norm(P)
    H = angular_momentum(p, y, t)
    H2 = angular_momentum(lower_p, ylo, t) + angular_momentum(upper_p, yup, t)
    assert np.linalg.norm(H2 - H) <= 1e-13 * np.linalg.norm(H)
    # energy: down by the broken spring's ½ k x² (its damper stores nothing)
    seg = p["tether"]["segments"][i]
    x = y[s.index(f"x_{i + 1}")]
    drop = s.energy(y, t) - lo.energy(ylo, t) - up.energy(yup, t)
    assert abs(drop - 0.5 * seg["stiffness"] * x**2) <= 1e-15 * abs(s.energy(y, t))
    assert 0.5 * seg["stiffness"] * x**2 > 1e-3  # the spring held energy


def test_cut_and_layout_mismatch_are_refused():
    p = random_params(2, 1)
    s = System.from_dict(p)
    y = random_state(p, 2)
    with pytest.raises(ModelError, match="split: spring index 2"):
        split_params(p, 2)
    with pytest.raises(ModelError, match="already has a free end"):
        split_params(free_end_params(p, "probe"), 0)
    c = inertial_chain(s, y)
    with pytest.raises(ModelError, match="chain_state: the chain has 2 rods"):
        chain_state(free_end_params(p, "probe"), c)
