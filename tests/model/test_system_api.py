"""aerotether.System (aerotether.model.system, over the binding of
rust/bindings/system.rs): construction, round trip, state layout, argument checks.

Physics of rhs / mass_matrix / energy is tested elsewhere (reference vs Rust,
conservation); here only the Python-facing contract (docs/conventions.md §3,
docs/dev-interfaces.md).
"""

from __future__ import annotations

import pickle
from pathlib import Path

import numpy as np
import pytest

import aerotether
from aerotether import ModelError, System, uniform_tether
from aerotether import _core

pytestmark = pytest.mark.skipif(
    not hasattr(_core, "System"), reason="aerotether._core.System not built yet"
)

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def model(n_rods=3):
    return {
        "planet": {"mu": 4.2828e13, "radius": 3397.0e3, "rotation_rate": 7.0882e-5},
        "atmosphere": {"kind": "exponential", "rho_ref": 9e-6, "h_ref": 62e3,
                       "scale_height": 11.1e3},
        "probe": {"mass": 1000.0, "inertia": [1600.0, 1500.0, 1400.0],
                  "attach": [2.0, 0.0, 0.0], "sphere": {"cd": 1.0, "area": 100.0}},
        "orbiter": {"mass": 1000.0, "inertia": [1600.0, 1600.0, 1600.0]},
        "tether": uniform_tether(mass=64.47, length=21.05e3, diameter=1.472e-3,
                                 youngs_modulus=230e9, damping_ratio=0.05, n_rods=n_rods),
    }


def state(system, seed=0):
    """A generic state away from the singularities: probe ~62 km up, rods tilted."""
    rng = np.random.default_rng(seed)
    n = system.n_coords
    q = rng.uniform(-0.3, 0.3, n)
    q[0] = 3397.0e3 + 62e3
    for i in range(system.n_rods):
        q[system.index(f"x_{i + 1}")] = rng.uniform(0.0, 1.0)
    qd = rng.uniform(-1e-3, 1e-3, n)
    qd[0] = -100.0
    return np.concatenate([q, qd])


@pytest.fixture(scope="module")
def sys3():
    return System.from_dict(model(3))


def test_from_dict_to_dict_round_trip(sys3):
    d = sys3.to_dict()
    assert d == aerotether.validate(model(3))
    assert System.from_dict(d).to_dict() == d
    # Copies: editing them does not reach the system.
    d["probe"]["mass"] = 1.0
    sys3.params["orbiter"]["mass"] = 1.0
    assert sys3.to_dict()["probe"]["mass"] == 1000.0
    assert sys3.params["orbiter"]["mass"] == 1000.0


@pytest.mark.parametrize("n_rods", [1, 3, 10])
def test_sizes(n_rods):
    s = System.from_dict(model(n_rods))
    # docs/conventions.md §3: n = 9 + 3N, state = 2n.
    assert s.n_rods == n_rods
    assert s.n_coords == 9 + 3 * n_rods
    assert s.state_size == 2 * (9 + 3 * n_rods)
    assert len(s.state_labels()) == s.state_size


def test_labels_follow_spec_layout(sys3):
    q = ["R_p", "phi1", "phi2", "alpha_p1", "alpha_p2", "alpha_p3",
         "alpha_1_1", "alpha_1_2", "x_1", "alpha_2_1", "alpha_2_2", "x_2",
         "alpha_3_1", "alpha_3_2", "x_3", "alpha_o1", "alpha_o2", "alpha_o3"]
    assert sys3.state_labels() == q + [f"{name}_dot" for name in q]
    assert sys3.index("R_p") == 0
    assert sys3.index("x_2") == 11          # 6 + 3*1 + 2
    assert sys3.index("alpha_o3") == 17     # 9 + 3*3 - 1
    assert sys3.index("R_p_dot") == 18
    assert sys3.index("x_3_dot") == 18 + 14
    with pytest.raises(ModelError, match="did you mean 'x_2'"):
        sys3.index("x2")


def test_rhs_returns_a_new_array(sys3):
    y = state(sys3)
    y0 = y.copy()
    a = sys3.rhs(0.0, y)
    b = sys3.rhs(0.0, y)
    assert isinstance(a, np.ndarray) and a.shape == (sys3.state_size,)
    assert a is not b and not np.shares_memory(a, b) and not np.shares_memory(a, y)
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(y, y0)  # input not touched
    # dy/dt starts with qdot (docs/conventions.md §3).
    np.testing.assert_array_equal(a[: sys3.n_coords], y[sys3.n_coords:])
    assert np.all(np.isfinite(a))


def test_rhs_is_the_bound_core_method(sys3):
    assert "rhs" in vars(sys3)  # instance attribute, no Python wrapper
    assert type(sys3.rhs).__name__ == "builtin_function_or_method"  # the Rust method itself


@pytest.mark.parametrize("method", ["rhs", "mass_matrix", "energy", "spring_tensions"])
def test_bad_state_length_names_y(sys3, method):
    y = state(sys3)[:-1]
    args = (0.0, y) if method == "rhs" else (y,)
    with pytest.raises(ModelError, match=r"\by\b"):
        getattr(sys3, method)(*args)


@pytest.mark.parametrize("method", ["rhs", "mass_matrix", "energy", "spring_tensions"])
def test_non_finite_state_names_y(sys3, method):
    y = state(sys3)
    y[sys3.index("x_2")] = np.nan
    args = (0.0, y) if method == "rhs" else (y,)
    with pytest.raises(ModelError, match=r"\by\b"):
        getattr(sys3, method)(*args)


def test_other_methods_shapes(sys3):
    y = state(sys3)
    m = sys3.mass_matrix(y)
    assert m.shape == (sys3.n_coords, sys3.n_coords)
    # Symmetric to rounding, relative to its largest entry (~m R_p^2 ~ 1e16).
    np.testing.assert_allclose(m, m.T, rtol=0, atol=1e-12 * np.max(np.abs(m)))
    assert isinstance(sys3.energy(y), float)
    t = sys3.spring_tensions(y)
    assert t.shape == (3,)
    # Tension = k x + c xdot (dev-interfaces), by hand from the parameters.
    segs = sys3.params["tether"]["segments"]
    for i, s in enumerate(segs, start=1):
        x, xd = y[sys3.index(f"x_{i}")], y[sys3.index(f"x_{i}_dot")]
        assert t[i - 1] == pytest.approx(s["stiffness"] * x + s["damping"] * xd, rel=1e-12)


def test_time_enters_energy_only_through_moving_attachments(sys3):
    y = state(sys3)
    # sys3 has fixed attachments: t is irrelevant.
    assert sys3.energy(y, 100.0) == sys3.energy(y)
    np.testing.assert_array_equal(sys3.mass_matrix(y, 100.0), sys3.mass_matrix(y))
    raw = model()
    raw["orbiter"]["attach_rate"] = [0.5, 0.0, 0.0]  # reeling out at 0.5 m/s
    moving = System.from_dict(raw)
    assert moving.energy(y, 100.0) != moving.energy(y, 0.0)
    assert moving.energy(y) == moving.energy(y, 0.0)


def test_bad_params_raise_model_error_before_the_core():
    raw = model()
    raw["orbiter"]["mas"] = 3.0
    with pytest.raises(ModelError, match=r"^orbiter\.mas: .*'mass'"):
        System.from_dict(raw)


def test_from_toml_example():
    s = System.from_toml(EXAMPLES / "minimal.toml")
    assert s.n_rods == 3
    assert System.from_dict(s.to_dict()).to_dict() == s.to_dict()


def test_from_toml_refuses_a_misspelled_section(tmp_path):
    """A typo in a table name is an error (dropped silently, a misspelled
    [atmosphere] would give a vacuum model); scenario tables are fine."""
    text = (EXAMPLES / "minimal.toml").read_text()
    assert "[atmosphere]" in text
    bad = tmp_path / "typo.toml"
    bad.write_text(text.replace("[atmosphere]", "[atmosphre]"))
    with pytest.raises(ModelError, match=r"^atmosphre: unknown section in .*typo\.toml; "
                                         r"did you mean \[atmosphere\]"):
        System.from_toml(bad)
    ok = tmp_path / "scenario.toml"
    ok.write_text(text + '\n[orbit]\nkind = "hyperbolic"\n[simulation]\nt_end = 10.0\n')
    assert System.from_toml(ok).to_dict() == System.from_toml(EXAMPLES / "minimal.toml").to_dict()


def test_repr_summarizes(sys3):
    r = repr(sys3)
    assert "3 rods" in r and "1000 kg" in r and "64.47 kg" in r and "21.05 km" in r


def test_pickle_round_trip(sys3):
    s2 = pickle.loads(pickle.dumps(sys3))
    assert s2.to_dict() == sys3.to_dict()
    y = state(sys3)
    np.testing.assert_array_equal(s2.rhs(0.0, y), sys3.rhs(0.0, y))
