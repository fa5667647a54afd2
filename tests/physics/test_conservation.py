"""Conservation laws along trajectories integrated with scipy DOP853 on System.rhs
(aerotether.System, the Rust equations of rust/equations/).

The integrator runs on the Rust-backed System (skipped where it is not built: the
numpy reference is ~1000x slower, minutes per orbit); energies and angular momenta are *measured*
with the independent oracle (tests/oracle), so a consistent mistake shared by
the implementation's rhs and its own energy() would still be caught.

Scenario (tests/oracle/scenarios.py): N = 2 or 3 rods, a 6 km soft tether
(k = 1 N/m, 40 kg rods) between a 500 kg probe and an 800 kg orbiter at 400 km
on a 29° inclined near-circular orbit, rods librating ~0.05 rad, springs
oscillating ~±2 m, both bodies tumbling slowly, non-diagonal inertias and
attachment offsets.

Bounds.  rtol = 1e-10 with atol = 1e-10 × (component scale).  Per step the
accepted local error is ≲ rtol |y|, i.e. ≲ 1e-10 |E| in energy; the errors of
an explicit RK method on a non-stiff conservative problem accumulate to
roughly that order over an orbit (measured: ~1e-14 |E|).  Two bounds are
asserted, both needed:
* |E(t) − E(0)| ≤ 1e-10 |E|: the integrator-tolerance bound (relative drift);
* |E(t) − E(0)| ≤ 1e-3 × (range of the spring energy over the run): |E| ≈ 4e10 J
  is orbital, while the energy exchanged internally is ~50 J, so the relative
  bound alone could not see a wrong tether term.  A 1 % error in one spring
  constant breaks it (negative control below).
Angular momentum likewise: |ΔH| ≤ 1e-10 |H| and ≤ 1e-3 × the largest change
of the probe's own angular momentum (what the tether exchanges).
"""
from __future__ import annotations

import copy
import os
import sys

import numpy as np
import pytest
from scipy.integrate import solve_ivp

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))  # tests/: the oracle package

from oracle import angular_momentum_parts, oracle_energy
from oracle.impls import build
from oracle.scenarios import orbit_params, orbit_state

RTOL = 1e-10
#: An orbit takes ~25k rhs calls at RTOL; 10x that means the steps collapsed.
MAX_RHS_CALLS = 250_000


def n_coords(p):
    return 9 + 3 * len(p["tether"]["segments"])


def atol_for(p, y0):
    """rtol × a characteristic size of each component (never 0)."""
    n = n_coords(p)
    nrate = abs(y0[n + 1]) + abs(y0[n + 2])
    scale = np.empty(2 * n)
    scale[:n] = 1.0  # angles: rad
    scale[0] = abs(y0[0])  # R_p
    scale[8:n - 3:3] = 10.0  # spring stretch, m
    scale[n:] = nrate  # angular rates ~ orbital rate
    scale[n] = 10.0  # Ṙ_p, m/s
    scale[n + 8:2 * n - 3:3] = 0.1  # ẋ, m/s
    return RTOL * scale


def orbit_period(p, y0):
    L = sum(s["length"] for s in p["tether"]["segments"])
    return 2 * np.pi / np.sqrt(p["planet"]["mu"] / (y0[0] + 0.5 * L) ** 3)


def integrate(p, y0, *, n_out=201, fraction=1.0, extra=None):
    """DOP853 on System.rhs over `fraction` of an orbit."""
    S = build("rust", p)
    T = fraction * orbit_period(p, y0)
    calls = [0]

    def base_rhs(t, yy):  # fail fast, not hang, if the steps collapse (~25k calls an orbit)
        calls[0] += 1
        if calls[0] > MAX_RHS_CALLS:
            raise RuntimeError(f"over {MAX_RHS_CALLS} rhs calls by t = {t:.1f} s of {T:.1f} s: "
                               "the steps collapsed")
        return S.rhs(t, yy)

    rhs = base_rhs
    y_init = y0
    atol = atol_for(p, y0)
    if extra is not None:  # augment the state with ∫ extra(y) dt
        def rhs(t, yy):
            return np.append(base_rhs(t, yy[:-1]), extra(yy[:-1]))

        y_init = np.append(y0, 0.0)
        atol = np.append(atol, 1e-6)
    sol = solve_ivp(rhs, (0.0, T), y_init, method="DOP853", rtol=RTOL, atol=atol,
                    t_eval=np.linspace(0.0, T, n_out))
    assert sol.status == 0, sol.message
    return S, sol


def spring_energy(p, Y):
    n = n_coords(p)
    k = np.array([s["stiffness"] for s in p["tether"]["segments"]])
    return 0.5 * (k[:, None] * Y[8:n - 3:3] ** 2).sum(axis=0)


def energy_check(p_integrate, p_measure, y0):
    S, sol = integrate(p_integrate, y0)
    E = np.array([oracle_energy(p_measure, y) for y in sol.y.T])
    drift = np.max(np.abs(E - E[0]))
    exchange = np.ptp(spring_energy(p_measure, sol.y))
    return S, sol, E, drift, exchange


@pytest.mark.parametrize("N", [2, 3, 8])  # 8: the O(N) chain solve (CHAIN_SOLVE_MIN_RODS)
def test_energy_conserved_over_one_orbit(N):
    # dampers off, no atmosphere (the planet's rotation enters only through the wind,
    # so it is left on), fixed attachments: L has no explicit t, T + V is the Jacobi integral
    p = orbit_params(N, rotating=True)
    y0 = orbit_state(p)
    S, sol, E, drift, exchange = energy_check(p, p, y0)
    assert exchange > 10.0, "the springs must exchange energy for the test to mean anything"
    assert drift <= 1e-10 * abs(E[0]), f"relative energy drift {drift / abs(E[0]):.2e}"
    assert drift <= 1e-3 * exchange, f"drift {drift:.3e} J vs exchanged {exchange:.1f} J"
    # and the implementation's own energy() agrees with the oracle along the way
    Ei = np.array([S.energy(y) for y in sol.y.T])
    assert np.max(np.abs(Ei - E)) <= 1e-12 * abs(E[0])


def test_energy_check_detects_a_one_percent_stiffness_error():
    """Negative control: integrate with k_1 1 % high, measure with the true k_1."""
    p = orbit_params(2)
    y0 = orbit_state(p)
    wrong = copy.deepcopy(p)
    wrong["tether"]["segments"][0]["stiffness"] *= 1.01
    _, _, _, drift, exchange = energy_check(wrong, p, y0)
    assert drift > 1e-3 * exchange


@pytest.mark.parametrize("N", [3, 8])  # the dense solve and the O(N) chain solve
def test_angular_momentum_conserved(N):
    # planet not rotating, no drag.  Springs, dampers and the prescribed attachment
    # motion r(t) are internal (action-reaction at shared points, central gravity
    # on particles), so the total inertial H about the planet centre is constant.
    # At N = 8 this run also checks the chain solve's rounding (rust/linalg/chain_solve.rs):
    # without its refinement step the steps collapse (18.8 million rhs calls).
    p = orbit_params(N, rotating=False, damping=5.0, moving=True)
    y0 = orbit_state(p, seed=4)
    _, sol = integrate(p, y0, n_out=101)
    parts = [angular_momentum_parts(p, y, t) for t, y in zip(sol.t, sol.y.T)]
    H = np.array([sum(d.values()) for d in parts])
    Hprobe = np.array([d["probe"] for d in parts])
    dH = np.max(np.linalg.norm(H - H[0], axis=1))
    exchange = np.max(np.linalg.norm(Hprobe - Hprobe[0], axis=1))
    H0 = np.linalg.norm(H[0])
    assert exchange > 1e-6 * H0
    assert dH <= 1e-10 * H0, f"relative drift {dH / H0:.2e}"
    assert dH <= 1e-3 * exchange, f"|ΔH| {dH:.3e} vs exchanged {exchange:.3e}"


def test_damped_energy_decreases_by_the_dissipated_work():
    """E(t) + ∫ Σ c ẋ² dt = E(0), and E never increases (dampers only, fixed attachments)."""
    c = 5.0  # N s/m: the axial modes (~1 min) decay over a few orbits
    p = orbit_params(2, damping=c)
    y0 = orbit_state(p)
    n = n_coords(p)
    cs = np.array([s["damping"] for s in p["tether"]["segments"]])

    def power(y):  # dissipation rate Σ c_i ẋ_i², integrated alongside the state
        return float(np.sum(cs * y[n + 8:2 * n - 3:3] ** 2))

    _, sol = integrate(p, y0, extra=power)
    Y, D = sol.y[:-1], sol.y[-1]
    E = np.array([oracle_energy(p, y) for y in Y.T])
    assert D[-1] > 1.0, "must dissipate a measurable amount (J)"
    # monotone within rounding of E (|E| ~ 4e10 J → ~1e-5 J) and integration error
    assert np.all(np.diff(E) <= 1e-13 * abs(E[0])), np.max(np.diff(E))
    balance = np.max(np.abs(E - E[0] + D))
    assert balance <= 1e-10 * abs(E[0])
    assert balance <= 1e-3 * D[-1], f"E + dissipated drifts by {balance:.3e} J of {D[-1]:.2f} J"
