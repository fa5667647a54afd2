"""A tether that breaks at its limit and flies on as two chains (``tension_action="sever"``).

Expected values come from outside the code under test:

* the autodiff oracle's mass points (tests/oracle) for the linear and
  angular momentum of the whole chain and of each half: nothing but the
  broken spring changes at the cut, so both are continuous to rounding;
* the energy: the halves together hold the chain's energy less the broken
  spring's ½ k x² (gravity and kinetic energy are sums over bodies);
* Kepler's closed form: a lone orbiter cut free is a free rigid body whose
  c.m. flies the two-body orbit of its state at the cut; the probe half's
  c.m. leaves its own Kepler orbit only by the tidal acceleration, at most
  ~3 μ ℓ / r⁴ · ℓ for a body of extent ℓ (so ≤ 3 μ ℓ² t² / (2 r⁴) after t).
"""

from __future__ import annotations

import numpy as np
import pytest
from builders import MARS_MU, MARS_R, make_params
from autograd import make_jvp
from oracle.lagrangian import _mass_points_flat, _point_masses, angular_momentum, model_from_params
from oracle.scenarios import random_params, random_state
from physics.test_slack import _kepler

import aerotether as at
from aerotether.faces.cli import main
from aerotether.flight.sever import cut_at

R0 = MARS_R + 300e3


def _momenta(params, y, t=0.0):
    """(linear, angular) momentum of a chain, inertial, from the oracle's mass points."""
    m = model_from_params(params)
    n = len(y) // 2
    qt = np.concatenate([y[:n], [t]])
    X, Xd = make_jvp(lambda s: _mass_points_flat(m, s))(qt)(np.concatenate([y[n:], [1.0]]))
    masses, _ = _point_masses(m)
    P = sum(mass * Xd[3 * k:3 * k + 3] for k, mass in enumerate(masses))
    return P, angular_momentum(params, y, t)


def test_the_cut_keeps_momentum_and_drops_the_broken_springs_energy():
    p = at.validate(random_params(3, 7, atmosphere=False, moving=False))
    y = random_state(p, 7)
    n = 9 + 3 * 3
    y[8 + 3 * 1] = 2.0  # spring 2 the most stretched: the one that breaks
    y[n + 8 + 3 * 1] = 0.0
    t = 3.0
    i, halves = cut_at(p, t, y)
    assert i == 1
    P, H = _momenta(p, y, t)
    parts = [_momenta(hp, hy, t) for hp, hy in halves.values()]
    assert np.linalg.norm(sum(a for a, _ in parts) - P) <= 1e-12 * np.linalg.norm(P)
    assert np.linalg.norm(sum(b for _, b in parts) - H) <= 1e-12 * np.linalg.norm(H)
    E = at.System.from_dict(p).energy(y, t)
    E_halves = sum(at.System.from_dict(hp).energy(hy, t) for hp, hy in halves.values())
    k = p["tether"]["segments"][1]["stiffness"]
    assert E - E_halves == pytest.approx(0.5 * k * 2.0**2, rel=1e-6)


def _dumbbell():
    """One 1 km rod in vacuum, radial, on a circular orbit, its spring at its
    natural length and opening at ω · 1 m (391 N/m between 1000 kg bodies:
    ω = 0.88 rad/s), so the tension rises through 0.8 k · 1 m after ~1 s."""
    p = make_params(N=1, atmosphere=False, attach=False, rotation=0.0, length=1000.0,
                    sphere=False)
    system = at.System.from_dict(p)
    n = system.n_coords
    y = np.zeros(2 * n)
    y[0], y[n + 1] = R0, np.sqrt(MARS_MU / R0**3)
    k = p["tether"]["segments"][0]["stiffness"]
    m_red = 1000.0 * 1000.0 / 2000.0
    y[n + 8] = np.sqrt(k / m_red) * 1.0
    return system, y, 0.8 * k * 1.0


@pytest.mark.parametrize("engine", ["scipy", "rust"])
def test_a_lone_orbiter_cut_free_flies_kepler_and_the_probe_half_only_tides(engine):
    system, y0, limit = _dumbbell()
    traj = at.simulate(system, y0, (0.0, 200.0), rtol=1e-11, engine=engine,
                       tension_limit=limit, tension_action="sever")
    cut = traj.severed
    assert cut["segment"] == 1 and 0.5 < cut["t"] < 2.0
    assert cut["tension"] == pytest.approx(limit, rel=1e-9)
    orb, probe = traj.halves["orbiter"], traj.halves["probe"]
    assert orb.params["tether"]["segments"] == [] and "probe" not in orb.params
    assert orb.t[0] == cut["t"] and orb.t[-1] == 200.0
    kin = orb.analysis.kinematics
    r, v = np.asarray(kin.orbiter_r), np.asarray(kin.orbiter_v)
    for k in range(0, orb.t.size, max(1, orb.t.size // 10)):
        want = _kepler(r[:, 0], v[:, 0], MARS_MU, orb.t[k] - orb.t[0])
        assert np.linalg.norm(r[:, k] - want) <= 1e-8 * np.linalg.norm(want)
    kin = probe.analysis.kinematics
    r, v = np.asarray(kin.cm_r), np.asarray(kin.cm_v)
    ell = 1000.0  # the probe half's extent: its rod
    dt = probe.t[-1] - probe.t[0]
    off = np.linalg.norm(r[:, -1] - _kepler(r[:, 0], v[:, 0], MARS_MU, dt))
    assert off <= 3 * MARS_MU * ell**2 * dt**2 / (2 * R0**4)


def test_the_engines_agree_on_a_severed_mars_pass():
    """The preset's own breaking load (5,956 N) is reached at 298.9 s."""
    sc = at.mars_aerocapture(n_rods=3)
    # to 400 s: beyond, the free probe half tumbles and its angles amplify rounding
    runs = [sc.run(engine=e, tension_action="sever", t_end=400.0) for e in ("scipy", "rust")]
    a, b = runs
    assert a.severed["t"] == pytest.approx(298.9, abs=0.05)
    assert a.severed["t"] == pytest.approx(b.severed["t"], abs=1e-6)
    for name in ("orbiter", "probe"):
        ha, hb = a.halves[name], b.halves[name]
        assert ha.message.split(" at t")[0] == hb.message.split(" at t")[0]
        scale = np.maximum(np.abs(ha.y[:, -1]), 1.0)
        assert np.max(np.abs(ha.y[:, -1] - hb.y[:, -1]) / scale) < 1e-6
    row = at.analysis.measure(sc, a)
    assert row["outcome"] == "severed" and row["t_sever"] == a.severed["t"]
    assert row["e_final"] == pytest.approx(float(a.halves["orbiter"].analysis.elements.e[-1]))


def test_a_severed_run_saves_and_loads_both_halves(tmp_path):
    system, y0, limit = _dumbbell()
    traj = at.simulate(system, y0, (0.0, 30.0), tension_limit=limit, tension_action="sever",
                       engine="rust")
    traj.save(tmp_path / "cut.nc")
    assert sorted(f.name for f in tmp_path.iterdir()) == [
        "cut.nc", "cut.orbiter_half.nc", "cut.probe_half.nc"]
    back = at.Trajectory.load(tmp_path / "cut.nc")
    assert back.severed == traj.severed
    for name in ("orbiter", "probe"):
        np.testing.assert_array_equal(back.halves[name].y, traj.halves[name].y)
        assert back.halves[name].state_labels == traj.halves[name].state_labels
    (tmp_path / "cut.probe_half.nc").unlink()
    with pytest.raises(at.ModelError, match="probe half"):
        at.Trajectory.load(tmp_path / "cut.nc")


def test_stop_and_sever_are_refused_without_a_limit():
    system, y0, _ = _dumbbell()
    for action in ("stop", "sever"):
        with pytest.raises(at.ModelError, match="tension_action"):
            at.simulate(system, y0, (0.0, 1.0), tension_action=action)


def test_aerotether_run_severs_from_the_command_line(tmp_path, capsys):
    out = tmp_path / "mars.nc"
    rc = main(["run", "mars", "--tension-action", "sever", "--out", str(out), "--no-progress"])
    text = capsys.readouterr().out
    assert rc == 0
    assert "tether severed at 298.9 s (segment 3" in text
    assert "orbiter half" in text and "probe half" in text
    assert (tmp_path / "mars.orbiter_half.nc").exists()
