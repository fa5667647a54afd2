"""Smoke tests of the Rust extension ``aerotether._core.System`` (the binding,
rust/bindings/system.rs).

Physics is checked in the Rust unit tests (``cargo test --no-default-features``)
and against the numpy reference elsewhere; here: construction from the
canonical dict, the array contract of ``rhs`` and the error mapping.
"""

import copy

import numpy as np
import pytest

from aerotether import _core
from aerotether.errors import ModelError

I3 = [[2.0, 0.1, 0.0], [0.1, 3.0, 0.0], [0.0, 0.0, 2.5]]


def canonical(n_rods=2):
    body = {
        "mass": 2.0, "inertia": I3, "attach": [0.3, 0.0, 0.1], "attach_rate": [0.01, 0.0, 0.0],
        "sphere": {"cd": 1.3, "area": 0.8},
        "plate": {"area": 0.6, "normal": [0.0, 2.0, 0.0], "center": [0.0, 0.1, 0.2]},
    }
    seg = {"mass": 0.3, "length": 1.2, "diameter": 0.05, "unstretched": 0.2, "stiffness": 40.0, "damping": 0.7}
    return {
        "planet": {"mu": 400.0, "radius": 8.0, "rotation_rate": 0.3},
        "atmosphere": {"kind": "exponential", "rho_ref": 0.9, "h_ref": 1.5, "scale_height": 1.7},
        "probe": copy.deepcopy(body),
        "orbiter": copy.deepcopy(body),
        "tether": {"cd": 2.2, "segments": [dict(seg) for _ in range(n_rods)], "compression": "linear"},
    }


def state(sys, seed=0):
    rng = np.random.default_rng(seed)
    n = sys.n_coords
    y = np.concatenate([rng.uniform(-1, 1, n), 0.3 * rng.uniform(-1, 1, n)])
    y[0] = 11.0
    return y


def test_shape_labels_and_fresh_arrays():
    s = _core.System(canonical(2))
    assert (s.n_rods, s.n_coords, s.state_size) == (2, 15, 30)
    labels = s.state_labels()
    assert labels[:3] == ["R_p", "phi1", "phi2"] and labels[8] == "x_1" and labels[-1] == "alpha_o3_dot"
    y = state(s)
    a, b = s.rhs(0.0, y), s.rhs(0.0, y)
    assert a.dtype == np.float64 and a.shape == (30,) and a is not b
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(a[:15], y[15:])
    assert np.all(np.isfinite(a))


def test_any_1d_array_like_is_accepted():
    s = _core.System(canonical(1))
    y = state(s)
    want = s.rhs(0.5, y)
    strided = np.empty(2 * y.size)
    strided[::2] = y
    np.testing.assert_array_equal(s.rhs(0.5, strided[::2]), want)
    np.testing.assert_array_equal(s.rhs(0.5, list(y)), want)
    np.testing.assert_allclose(s.rhs(0.5, y.astype(np.float32).astype(np.float64)), s.rhs(0.5, y.astype(np.float32)))


def test_mass_matrix_energy_tensions():
    s = _core.System(canonical(3))
    y = state(s, 1)
    m = s.mass_matrix(y)
    assert m.shape == (s.n_coords, s.n_coords)
    np.testing.assert_array_equal(m, m.T)
    assert np.all(np.linalg.eigvalsh(m) > 0)
    assert np.isfinite(s.energy(y)) and s.energy(y, 1.0) != s.energy(y)  # moving attachments
    tens = s.spring_tensions(y)
    n = s.n_coords
    seg = canonical(3)["tether"]["segments"][0]
    for i in range(3):
        j = 6 + 3 * i + 2
        assert tens[i] == pytest.approx(seg["stiffness"] * y[j] + seg["damping"] * y[n + j])


def test_errors_are_model_errors_naming_the_field():
    s = _core.System(canonical(2))
    with pytest.raises(ModelError, match=r"y: expected length 2n = 30, got 29"):
        s.rhs(0.0, np.zeros(29))
    y = state(s)
    y[2] = np.pi / 2
    with pytest.raises(ModelError, match="probe over a pole"):
        s.rhs(0.0, y)
    y = state(s)
    y[6 + 3 + 1] = np.pi / 2
    with pytest.raises(ModelError, match="rod 2"):
        s.rhs(0.0, y)
    y = state(s)
    y[4] = np.nan
    with pytest.raises(ModelError, match="alpha_p2"):
        s.rhs(0.0, y)
    with pytest.raises(ModelError, match="1-D"):
        s.rhs(0.0, np.zeros((2, 15)))

    bad = canonical(1)
    bad["probe"]["inertia"] = [[1, 2], [3, 4]]
    with pytest.raises(ModelError, match=r"probe\.inertia: expected a 3x3 list of numbers"):
        _core.System(bad)
    bad = canonical(1)
    del bad["orbiter"]["mass"]
    with pytest.raises(ModelError, match=r"orbiter\.mass: missing"):
        _core.System(bad)
    bad = canonical(2)
    bad["tether"]["segments"][1]["stiffness"] = "stiff"
    with pytest.raises(ModelError, match=r"tether\.segments\[1\]\.stiffness: expected a number"):
        _core.System(bad)
    bad = canonical(1)
    bad["tether"]["segments"] = []
    with pytest.raises(ModelError, match="tether.segments"):
        _core.System(bad)
    bad = canonical(1)
    bad["probe"]["inertia"] = [[1, 0, 0], [0, -1, 0], [0, 0, 1]]
    with pytest.raises(ModelError, match="probe.inertia: must be positive definite"):
        _core.System(bad)
    with pytest.raises(ModelError):
        _core.System([1, 2, 3])


def test_vacuum_and_defaults():
    p = canonical(1)
    del p["atmosphere"]
    for b in ("probe", "orbiter"):
        del p[b]["attach"], p[b]["attach_rate"], p[b]["sphere"], p[b]["plate"]
    s = _core.System(p)
    assert np.all(np.isfinite(s.rhs(0.0, state(s))))
