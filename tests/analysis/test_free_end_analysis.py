"""aerotether.analysis on chains with a free end (docs/conventions.md §3, §6):
only the bodies present get altitudes, loads and attitudes; the free ends
are named ``free_foot`` / ``free_top``; the Python kinematics' energy and
extremes agree with the Rust core's separate chain walk.

Expected values: the Rust core (rust/equations/energy.rs, a walk written
apart from aerotether.geometry.kinematics) for the energy and the sample
summary; the chain points of ``System.positions`` for the free ends.
"""
from __future__ import annotations

import numpy as np
import pytest
from aerotether import System
from aerotether.analysis import derived
from aerotether.errors import ModelError
from oracle.scenarios import free_end_params, free_end_state, random_params, random_state


def _case(free_end, N=3, seed=4, K=5):
    base = random_params(N, seed)
    ys = np.column_stack([free_end_state(random_state(base, seed=seed + k), N, free_end)
                          for k in range(K)])
    return System.from_dict(free_end_params(base, free_end)), ys


@pytest.mark.parametrize("free_end", ["probe", "orbiter"])
def test_altitudes_loads_and_attitudes_of_the_bodies_present(free_end):
    s, ys = _case(free_end)
    t = np.linspace(0.0, 1.0, ys.shape[1])
    other = "orbiter" if free_end == "probe" else "probe"
    alts = derived.altitudes(s, ys, t)
    free_key = "free_foot" if free_end == "probe" else "free_top"
    assert set(alts) == {other, free_key, "cm", "tether_min"}
    R = s.to_dict()["planet"]["radius"]
    for k in range(ys.shape[1]):
        pts = s.positions(ys[:, k], t[k])
        want = np.linalg.norm(pts["chain_points"][0 if free_end == "probe" else -1]) - R
        assert alts[free_key][k] == pytest.approx(want, rel=1e-14)
        assert alts[other][k] == pytest.approx(np.linalg.norm(pts[other]) - R, rel=1e-14)
    aero = derived.aero_loads(s, ys, t)
    assert all(key.startswith(other) for key in aero)
    with pytest.raises(ModelError, match=f"no {free_end}"):
        derived.attitude(s, ys, t, free_end)
    summ = derived.summary(s, ys, t)
    assert f"{other}_attitude" in summ and f"{free_end}_attitude" not in summ
    att = summ[f"{other}_attitude"]["alpha"]
    lay = s.layout()
    j = (lay.probe_alpha if other == "probe" else lay.orbiter_alpha)[0]
    np.testing.assert_array_equal(att, ys[j:j + 3])


@pytest.mark.parametrize("free_end", ["probe", "orbiter"])
def test_python_energy_and_extremes_agree_with_the_rust_walk(free_end):
    s, ys = _case(free_end)
    t = np.linspace(0.0, 1.0, ys.shape[1])
    p = s.to_dict()
    e_py = derived.energy_from_kinematics(p, derived.kinematics(p, ys, t), ys)
    e_rust = np.array([s.energy(ys[:, k], t[k]) for k in range(ys.shape[1])])
    np.testing.assert_allclose(e_py, e_rust, rtol=1e-12)
    a = derived.sample_extremes(p, ys, t)
    b = derived.sample_extremes(p, ys, t, core=s._core)
    other = "orbiter" if free_end == "probe" else "probe"
    for key in derived.EXTREMES:
        va, vb = a[key], b[key]
        if key in (f"min_{free_end}_radius", f"max_{free_end}_q"):
            assert np.isnan(va[0]) and np.isnan(vb[0])  # no body there
        else:
            assert va[0] == pytest.approx(vb[0], rel=1e-12) and va[1] == vb[1], key
    assert not np.isnan(a[f"min_{other}_radius"][0])
    tens = derived.spring_tensions(p, ys)
    np.testing.assert_allclose(tens, np.column_stack([s.spring_tensions(ys[:, k])
                                                      for k in range(ys.shape[1])]), rtol=1e-14)
    if free_end == "orbiter":
        assert np.all(tens[-1] == 0.0)
