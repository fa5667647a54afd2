"""The tension-only tether (``tether.compression = "slack"``, docs/conventions.md §1).

Expected values come from outside the code under test:

* the autodiff Lagrangian oracle (tests/oracle), whose slack spring is
  V = ½ k max(x, 0)² plus the non-conservative rest of the law in Q;
* the numpy reference (a second implementation of the same law);
* physics: while the only spring joining the orbiter to the rest is slack,
  the orbiter is a free body whose c.m. flies the two-body Kepler orbit of
  its own state (a closed-form propagator below, universal variables);
  through the snaps of an undamped tether the energy and the angular
  momentum about the planet centre are conserved;
* the paper's Mars pass never goes slack (its tension stays above 1.3 kN),
  so the slack law must fly it exactly as the linear one.
"""

from __future__ import annotations

import numpy as np
import pytest
from builders import MARS_MU, MARS_R, make_params
from oracle.lagrangian import angular_momentum, oracle_qdd_with_scale
from oracle.scenarios import random_params, random_state

import aerotether as at
import aerotether.reference as ref
from aerotether.errors import IntegrationError, ModelError

# ---------------------------------------------------------------------------
# the law, at states in each of its three regimes
# ---------------------------------------------------------------------------


def _regime_state(p, seed):
    """A random state whose three segments are taut (x > 0, T > 0), slack
    under their damper (x > 0, k x + c ẋ < 0) and compressed (x < 0)."""
    y = random_state(p, seed)
    n = 9 + 3 * len(p["tether"]["segments"])
    segs = p["tether"]["segments"]
    for i, (x, sign) in enumerate([(0.8, 1.0), (0.3, -1.0), (-0.6, -1.0)]):
        k, c = segs[i]["stiffness"], segs[i]["damping"]
        y[8 + 3 * i] = x
        # taut: ẋ small; slack under the damper: c ẋ = -2 k x
        y[n + 8 + 3 * i] = 0.01 if sign > 0 else (-2.0 * k * abs(x) / c if c else -1.0)
    return y


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_slack_law_agrees_with_the_oracle_and_the_reference(seed):
    p = random_params(3, seed, compression="slack")
    p = at.validate(p)
    y = _regime_state(p, seed)
    rust, numpy_ref = at.System.from_dict(p), ref.System.from_dict(p)
    n = rust.n_coords
    want, scale = oracle_qdd_with_scale(p, 0.7, y)
    for got in (rust.rhs(0.7, y)[n:], numpy_ref.rhs(0.7, y)[n:]):
        assert np.max(np.abs(got - want) / scale) < 1e-9
    # the tensions: taut, slack (its damper would pull back), slack (compressed)
    segs = p["tether"]["segments"]
    k0, c0 = segs[0]["stiffness"], segs[0]["damping"]
    expect = [k0 * 0.8 + c0 * 0.01, 0.0, 0.0]
    np.testing.assert_allclose(rust.spring_tensions(y), expect, rtol=1e-13, atol=1e-12)
    np.testing.assert_allclose(numpy_ref.spring_tensions(y), expect, rtol=1e-13, atol=1e-12)
    # the energy counts the stretched spring only: ½ k x² of segment 1 and 2
    lin = at.System.from_dict({**p, "tether": {**p["tether"], "compression": "linear"}})
    k2 = segs[2]["stiffness"]
    assert rust.energy(y) == pytest.approx(lin.energy(y) - 0.5 * k2 * 0.6**2, rel=1e-12)
    assert numpy_ref.energy(y) == pytest.approx(rust.energy(y), rel=1e-12)


def test_the_linear_law_pushes_and_the_slack_law_does_not():
    """The generalized force on a compressed segment's stretch: +k|x| under
    "linear" (it pushes the chain apart), 0 under "slack"."""
    p = random_params(3, 4, compression="linear", damping=False)
    y = _regime_state(at.validate(p), 4)
    q = {law: ref.System.from_dict({**p, "tether": {**p["tether"], "compression": law}})
         .generalized_forces(0.0, y) for law in ("linear", "slack")}
    j = 8 + 3 * 2  # x_3, compressed by 0.6 m: the only force the laws disagree on
    k = p["tether"]["segments"][2]["stiffness"]
    diff = q["linear"] - q["slack"]
    assert diff[j] == pytest.approx(0.6 * k, rel=1e-12)
    assert np.all(np.delete(diff, j) == 0.0)


# ---------------------------------------------------------------------------
# a vacuum dumbbell that starts slack
# ---------------------------------------------------------------------------

R0 = MARS_R + 300e3


def _dumbbell(damping=0.0):
    """One 1 km rod, the orbiter joined to its top by the only spring, no
    offsets, no rotation, vacuum; the probe on a circular orbit, the rod up,
    the spring 2 m short of its natural length and closing at 5 cm/s."""
    p = make_params(N=1, atmosphere=False, attach=False, rotation=0.0, compression="slack",
                    damping=damping, length=1000.0, sphere=False)
    p["tether"]["segments"][0]["unstretched"] = 5.0
    system = at.System.from_dict(p)
    n = system.n_coords
    y = np.zeros(2 * n)
    y[0], y[n + 1] = R0, np.sqrt(MARS_MU / R0**3)
    y[8], y[n + 8] = -2.0, -0.05
    return system, y


def _kepler(r0, v0, mu, t):
    """Closed-form two-body propagation (universal variables, Newton on χ)."""
    r0, v0 = np.asarray(r0, float), np.asarray(v0, float)
    rn, vr = np.linalg.norm(r0), r0 @ v0 / np.linalg.norm(r0)
    alpha = 2.0 / rn - v0 @ v0 / mu
    chi = np.sqrt(mu) * abs(alpha) * t

    def stumpff(z):
        if z > 1e-8:
            s = np.sqrt(z)
            return (1 - np.cos(s)) / z, (s - np.sin(s)) / s**3
        return 0.5 - z / 24, 1 / 6 - z / 120

    for _ in range(60):
        z = alpha * chi**2
        C, S = stumpff(z)
        F = rn * vr / np.sqrt(mu) * chi**2 * C + (1 - alpha * rn) * chi**3 * S + rn * chi \
            - np.sqrt(mu) * t
        dF = rn * vr / np.sqrt(mu) * chi * (1 - z * S) + (1 - alpha * rn) * chi**2 * C + rn
        step = F / dF
        chi -= step
        if abs(step) < 1e-15 * max(1.0, abs(chi)):
            break
    z = alpha * chi**2
    C, S = stumpff(z)
    f = 1 - chi**2 / rn * C
    g = t - chi**3 / np.sqrt(mu) * S
    return f * r0 + g * v0


def test_a_slack_orbiter_flies_its_own_kepler_orbit():
    system, y0 = _dumbbell()
    traj = at.simulate(system, y0, (0.0, 60.0), rtol=1e-11, engine="rust")
    assert traj.status == 0 and traj.transitions["t"].size == 0  # slack all the way
    kin = traj.analysis.kinematics
    r_o, v_o = np.asarray(kin.orbiter_r), np.asarray(kin.orbiter_v)
    for k in range(0, traj.t.size, max(1, traj.t.size // 10)):
        want = _kepler(r_o[:, 0], v_o[:, 0], MARS_MU, traj.t[k])
        assert np.linalg.norm(r_o[:, k] - want) <= 1e-8 * np.linalg.norm(want)


@pytest.mark.parametrize("engine", ["scipy", "rust"])
def test_snaps_conserve_energy_and_angular_momentum(engine):
    system, y0 = _dumbbell(damping=0.0)
    traj = at.simulate(system, y0, (0.0, 400.0), rtol=1e-10, engine=engine, max_step=5.0)
    kinds = traj.transitions["kind"]
    assert kinds[:4] == ["taut", "slack", "taut", "slack"], kinds  # it bounces
    E = traj.analysis.energy
    assert np.max(np.abs(E - E[0])) <= 1e-9 * abs(E[0])
    H = np.array([angular_momentum(traj.params, y) for y in traj.y.T[:: max(1, traj.t.size // 40)]])
    assert np.max(np.linalg.norm(H - H[0], axis=1)) <= 1e-10 * np.linalg.norm(H[0])
    # each snap is located where the spring comes to its natural length
    ix = system.index("x_1")
    for name in ("taut", "slack"):
        np.testing.assert_allclose(traj.event_states[name][ix], 0.0, atol=1e-7)


def test_the_engines_agree_on_the_transitions():
    system, y0 = _dumbbell(damping=2.0)
    runs = [at.simulate(system, y0, (0.0, 400.0), rtol=1e-10, engine=e, max_step=5.0)
            for e in ("scipy", "rust")]
    a, b = (r.transitions for r in runs)
    assert a["kind"] == b["kind"] and a["segment"].tolist() == b["segment"].tolist()
    np.testing.assert_allclose(a["t"], b["t"], rtol=0, atol=1e-6)
    scale = np.maximum(np.abs(runs[0].y[:, -1]), 1.0)
    assert np.max(np.abs(runs[0].y[:, -1] - runs[1].y[:, -1]) / scale) < 1e-6


def test_the_peak_tension_catches_the_snap():
    """A snap between output samples still sets the peak: the step extrema
    see every accepted step, and a step ends at every transition."""
    system, y0 = _dumbbell(damping=0.0)
    traj = at.simulate(system, y0, (0.0, 200.0), rtol=1e-10, engine="rust", max_step=5.0,
                       n_output=11)
    peak = traj.analysis.extremes["max_tension"][0]
    dense = at.simulate(system, y0, (0.0, 200.0), rtol=1e-10, engine="rust", max_step=5.0)
    assert peak == pytest.approx(float(np.max(dense.analysis.tensions)), rel=1e-3)
    assert peak > 10 * float(np.max(traj.analysis.tensions[:, [0, -1]]))


# ---------------------------------------------------------------------------
# the paper's pass, folds, bad input
# ---------------------------------------------------------------------------


def test_the_mars_pass_flies_the_same_under_either_law():
    lin = at.mars_aerocapture(n_rods=3)
    tether = {**lin.params["tether"], "compression": "slack"}
    slack = lin.replace(params={**lin.params, "tether": tether})
    a, b = lin.run(engine="rust"), slack.run(engine="rust")
    assert b.transitions["t"].size == 0
    assert np.min(a.analysis.tensions) > 1300.0
    assert a.message == b.message
    scale = np.maximum(np.abs(a.y[:, -1]), 1e-300)
    assert np.max(np.abs(a.y[:, -1] - b.y[:, -1]) / scale) <= 1e-10


def test_a_folding_segment_stops_the_run_naming_it():
    p = make_params(N=1, atmosphere=False, attach=False, rotation=0.0, compression="slack",
                    length=20.0, sphere=False, seg_mass=0.03)
    system = at.System.from_dict(p)
    n = system.n_coords
    y = np.zeros(2 * n)
    y[0], y[n + 1] = R0, np.sqrt(MARS_MU / R0**3)
    y[8], y[n + 8] = -1.0, -50.0  # closing at 50 m/s on a 20 m chord
    folded = y.copy()
    folded[8] = -25.0
    for sys_ in (system, ref.System.from_dict(p)):
        with pytest.raises(ModelError, match="segment 1 folded"):
            sys_.rhs(0.0, folded)
    for engine in ("scipy", "rust"):
        with pytest.raises(IntegrationError, match="segment 1 folded") as info:
            at.simulate(system, y, (0.0, 5.0), engine=engine)
        part = info.value.trajectory
        assert part.t.size >= 1 and part.t[-1] < 0.5  # the steps before it are kept


def test_bad_laws_and_actions_are_named():
    p = make_params(N=1)
    p["tether"]["compression"] = "elastic"
    with pytest.raises(ModelError, match="tether.compression"):
        at.validate(p)
    with pytest.raises(ModelError, match="tether.compression"):
        at._core.System(p)
    system, y0 = _dumbbell()
    with pytest.raises(ModelError, match="tension_action"):
        at.simulate(system, y0, (0.0, 1.0), tension_action="break", tension_limit=1.0)
    with pytest.raises(ModelError, match="tension_action.*needs a tension_limit"):
        at.simulate(system, y0, (0.0, 1.0), tension_action="stop")
    for bad in (0.0, -5.0):
        with pytest.raises(ModelError, match="tension_limit"):
            at.simulate(system, y0, (0.0, 1.0), tension_limit=bad)


@pytest.mark.parametrize("engine", ["scipy", "rust"])
def test_tension_action_stop_ends_the_run_where_the_limit_is_first_crossed(engine):
    sc = at.mars_aerocapture(n_rods=3)
    recorded = sc.run(engine=engine)
    first = float(recorded.events["tension_limit"][0])  # the breaking load, first crossed
    stopped = sc.run(engine=engine, tension_action="stop")
    assert stopped.status == 1 and stopped.message.startswith("terminal event 'tension_limit'")
    assert stopped.t[-1] == pytest.approx(first, abs=1e-6)
    row = at.analysis.measure(sc, stopped)
    assert row["outcome"] == "broke"
