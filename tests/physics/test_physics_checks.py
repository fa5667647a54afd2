"""Physics checks of the whole model against closed-form mechanics.

Each test sets up a configuration whose motion is known from first
principles (a spinning spring dumbbell, the axial modes of a free chain, the
tidal equilibrium of a radial tether, the nonlinear gravity-gradient
pendulum, a vehicle co-rotating with the atmosphere, the work of drag, the
c.m. on its Kepler orbit), and computes the expected value here, from the
masses, lengths, stiffnesses and mu alone: never from a number the package
produced.  The model is exercised
only through the public API (aerotether.System's rhs / mass_matrix /
energy, aerotether.simulate with the Rust engine, aerotether.initial_state,
aerotether.geometry.kinematics).  Frame: inertial,
planet-centred (docs/conventions.md §2); SI units; state layout docs/conventions.md §3.

Not repeated here (tested elsewhere): energy and angular-momentum
conservation (test_conservation), small librations at √3 n and 2 n, a lone
spring at √(k/m_red) (test_simulate), the spin pre-stretch
(test_initial), agreement with the numpy reference and the autodiff oracle.

Model facts used (docs/conventions.md §1): rod i is rigid, its mass two equal points at
(3 ∓ √3)/6 · y_i along it, hinged at its foot (rod 1 at the tether foot on
the probe), its spring at its top; with ``attach = 0`` the hinges sit at the
end bodies' centres of mass, so the end bodies' attitudes decouple and
they act as particles.
"""

from __future__ import annotations

import aerotether as at
import numpy as np
import pytest
from aerotether.geometry.kinematics import kinematics
from scipy.integrate import simpson
from scipy.linalg import eigh
from scipy.optimize import brentq, least_squares
from scipy.special import ellipk

MU_MARS = 4.2828e13  # m^3/s^2
R_MARS = 3397.0e3  # m
OMEGA_MARS = 7.0882e-5  # rad/s
#: "Free space": a point mass's pull at 1e7 m is 1e-24 m/s^2, n^2 ~ 1e-31 s^-2.
MU_FREE = 1e-10
R_FREE = 1e7
#: Rod point masses at these fractions of the rod length (docs/conventions.md §1).
ROD_FRACTIONS = np.array([(3 - np.sqrt(3)) / 6, (3 + np.sqrt(3)) / 6])


def _body(mass, inertia=10.0):
    return {"mass": mass, "inertia": np.diag([inertia] * 3).tolist(),
            "attach": [0.0, 0.0, 0.0]}


def _params(m_probe, m_orbiter, rods, *, mu=MU_MARS, rotation=0.0):
    """Canonical params, vacuum; rods = [(mass, length, stiffness, unstretched)]."""
    return {
        "planet": {"mu": mu, "radius": R_MARS, "rotation_rate": rotation},
        "probe": _body(m_probe),
        "orbiter": _body(m_orbiter),
        "tether": {"cd": 2.2, "segments": [
            {"mass": m, "length": y, "diameter": 1e-3, "unstretched": u,
             "stiffness": k, "damping": 0.0} for m, y, k, u in rods],
            "compression": "linear"},  # the paper's spring: linear modes about x = 0
    }


def _circular(r, inclination=0.3):
    return {"kind": "elliptic", "r_periapsis": r, "r_apoapsis": r,
            "inclination": inclination, "raan": 0.1, "arg_periapsis": 0.0}


def _fit_sinusoid(t, s):
    """Least-squares fit s ≈ c + a cos ωt + b sin ωt; returns (ω, c, amplitude).
    ω starts from the mean spacing of the crossings of the mid-level."""
    mid = s - 0.5 * (s.max() + s.min())
    i = np.flatnonzero(np.sign(mid[:-1]) != np.sign(mid[1:]))
    w0 = np.pi * (i.size - 1) / (t[i[-1]] - t[i[0]])
    A = 0.5 * np.ptp(s)

    def resid(v):
        w, c, a, b = v
        return c + a * np.cos(w * t) + b * np.sin(w * t) - s

    fit = least_squares(resid, [w0, np.mean(s), A, 0.0],
                        x_scale=[w0 * 1e-3, A, A, A], xtol=1e-15, ftol=1e-15, gtol=1e-15)
    w, c, a, b = fit.x
    return w, c, np.hypot(a, b)


def _atol(n, rtol, size, rate):
    """Absolute tolerances rtol × (size for coordinates, size × rate for rates).

    In free space default_atol's rate scales (√(mu/R³) ~ 1e-14 rad/s) are no
    floor at all, and a rate crossing zero then costs many steps; these are
    the motion's own scales (m or rad, and its frequency)."""
    return rtol * np.concatenate([np.full(n, size), np.full(n, size * rate)])


def _crossings(t, s, direction):
    """Times where s crosses 0 going up (direction +1) or down (-1), linear interpolation."""
    i = np.flatnonzero((np.sign(s[:-1]) == -direction) & (np.sign(s[1:]) == direction))
    return t[i] - s[i] * (t[i + 1] - t[i]) / (s[i + 1] - s[i])


# ---------------------------------------------------------------------------
# 1. spinning spring dumbbell in free space
# ---------------------------------------------------------------------------
@pytest.mark.filterwarnings("ignore::aerotether.errors.PlausibilityWarning")  # gravity switched off (mu = 1e-10), on purpose
def test_spinning_dumbbell_radial_frequency_and_stretch():
    """A probe, one heavy rod (50 kg, 1 km) and an orbiter, spinning at
    0.02 rad/s in free space, spring k = 10 N/m (u = 0).  With l = y + x the
    probe-orbiter distance, about the c.m.:
        L = ½ I(l) θ̇² + ½ m_red l̇² − ½ k x²,
        I(l) = m_r y²/3 + m_o l² − (m_r y/2 + m_o l)²/M,  m_red = m_o (m_p + m_r)/M
    (rod points on the axis: Σ m s² = m_r y²/3).  h = I θ̇ is conserved, so l
    moves in U(l) = h²/(2I) + ½ k x²: equilibrium U'(l_eq) = 0, radial
    frequency ω_r² = U''(l_eq)/m_red, U'' = k + h² I'²/I³ − h² I''/(2I²),
    I'' = 2 m_red.  Here ω_r = 0.17507 rad/s against √(k/m_red) = 0.17182
    (the spin adds 1.9 %) and 0.17528 for a bare dumbbell (√(k/m_red + 3θ̇²),
    rod mass ignored in I: +1.2e-3).  To second order in the amplitude A the
    mean of x is shifted by −U''' A²/(4 U'') (the cubic term of U), +5.1e-6 m
    here: part of the expected value.

    Tolerances.  Next anharmonic terms: frequency ~ε (A/l)² ~ 1e-9 (ε ≈ 1 %,
    the centrifugal share of U''), mean ~ε A⁴/l³ ~ 1e-13 m; DOP853 at
    rtol 1e-11 over 20 periods: phase ~1e-9.  Asserted: frequency to 1e-7
    (1e4 × below the bare-dumbbell error), mean stretch to 2e-7 m (4 % of the
    second-order shift, which is therefore resolved).
    """
    m_p, m_o, m_r, y, k, spin = 1000.0, 500.0, 50.0, 1000.0, 10.0, 0.02
    M = m_p + m_o + m_r
    p = _params(m_p, m_o, [(m_r, y, k, 0.0)], mu=MU_FREE)
    S = at.System.from_dict(p)

    def I(l):
        return m_r * y**2 / 3 + m_o * l**2 - (m_r * y / 2 + m_o * l) ** 2 / M

    def dI(l):
        return 2 * m_o * l - 2 * m_o * (m_r * y / 2 + m_o * l) / M

    m_red = m_o * (m_p + m_r) / M
    x0 = 13.0  # m, near the equilibrium (~13.4 m), so the ringing is small
    h = I(y + x0) * spin  # straight tether turning rigidly at `spin`, l̇ = 0

    def dU(l):
        return -h**2 * dI(l) / (2 * I(l) ** 2) + k * (l - y)

    def d2U(l):
        return k + h**2 * dI(l) ** 2 / I(l) ** 3 - h**2 * 2 * m_red / (2 * I(l) ** 2)

    l_eq = brentq(dU, y, y + 100.0, xtol=1e-14, rtol=1e-15)
    x_eq = l_eq - y
    w_r = np.sqrt(d2U(l_eq) / m_red)
    amp = abs(x0 - x_eq)
    d3U = (d2U(l_eq + 1e-2) - d2U(l_eq - 1e-2)) / 2e-2  # U'' varies on the scale l ~ 1 km
    mean_expect = x_eq - d3U * amp**2 / (4 * d2U(l_eq))
    assert abs(w_r / np.sqrt(k / m_red) - 1) > 0.01  # the spin matters here

    y0 = at.initial_state(p, _circular(R_FREE), R_FREE, 0.7, spin, rate="inertial",
                          stretch="none")
    y0[S.index("x_1")] = x0
    T = 20 * 2 * np.pi / w_r
    tr = at.simulate(S, y0, (0, T), rtol=1e-11, atol=_atol(S.n_coords, 1e-11, 1.0, w_r),
                     n_output=8000, engine="rust", builtin_events=False)
    w, mean, A = _fit_sinusoid(tr.t, tr["x_1"])
    print(f"dumbbell: w_r {w:.10e} vs {w_r:.10e} ({w / w_r - 1:+.1e}); mean x {mean:.10f} vs "
          f"{mean_expect:.10f} ({mean - mean_expect:+.1e} m; x_eq {x_eq:.10f}); A {A:.6f}")
    assert w == pytest.approx(w_r, rel=1e-7)
    assert abs(mean - mean_expect) <= 2e-7
    assert A == pytest.approx(amp, rel=1e-4)


# ---------------------------------------------------------------------------
# 2. axial modes of a free chain
# ---------------------------------------------------------------------------
CHAIN = {"m_p": 800.0, "m_o": 300.0, "m": [60.0, 40.0, 100.0], "k": [5.0, 20.0, 8.0],
         "y": [1000.0, 1500.0, 800.0], "u": [0.0, 2.0, 5.0]}


def _chain_modes():
    """Axial motion of a straight, non-turning chain: every rod is rigid and
    rides on the node below it (rod 1 with the probe, rod i on the top of
    spring i−1), so the chain is exactly 4 lumped masses
    [m_p + m_1, m_2, m_3, m_o] joined by springs k_1..k_3:
    K φ = ω² M φ, stretches x = D φ."""
    c = CHAIN
    Mass = np.diag([c["m_p"] + c["m"][0], c["m"][1], c["m"][2], c["m_o"]])
    D = np.array([[-1, 1, 0, 0], [0, -1, 1, 0], [0, 0, -1, 1]], float)
    K = D.T @ np.diag(c["k"]) @ D
    w2, Phi = eigh(K, Mass)
    return np.sqrt(np.abs(w2[1:])), (D @ Phi[:, 1:]).T  # drop the rigid translation


def _chain_system():
    c = CHAIN
    p = _params(c["m_p"], c["m_o"], list(zip(c["m"], c["y"], c["k"], c["u"])), mu=MU_FREE)
    S = at.System.from_dict(p)
    y0 = at.initial_state(p, _circular(R_FREE), R_FREE, 0.4, 0.0, stretch="none")
    ix = [S.index(f"x_{i + 1}") for i in range(3)]
    return S, y0, ix


@pytest.mark.filterwarnings("ignore::aerotether.errors.PlausibilityWarning")  # gravity switched off (mu = 1e-10), on purpose
def test_chain_axial_modes_instantaneous():
    """At rest with x = D φ_k (straight chain, uneven masses, springs,
    lengths, non-zero u), the model's stretch accelerations are ẍ = −ω_k² x
    exactly (linear springs, no rotation, no gravity).  Rounding only: the
    coordinates mix R_p ~ 1e7 m with 1 km rods, so 1e-10 of ω² |x|."""
    S, y, ix = _chain_system()
    n = S.n_coords
    w, shapes = _chain_modes()
    assert np.ptp(w) > 0.5 * w.max()  # three distinct modes
    for wk, xs in zip(w, shapes):
        y[ix] = 0.05 * xs / np.max(np.abs(xs))
        xdd = S.rhs(0.0, y)[[n + i for i in ix]]
        err = np.max(np.abs(xdd + wk**2 * y[ix])) / np.max(np.abs(wk**2 * y[ix]))
        print(f"mode w = {wk:.6e}: |xdd + w^2 x| / |w^2 x| = {err:.1e}")
        assert err < 1e-10


@pytest.mark.filterwarnings("ignore::aerotether.errors.PlausibilityWarning")  # gravity switched off (mu = 1e-10), on purpose
@pytest.mark.parametrize("mode", [0, 1, 2])
def test_chain_axial_mode_rings_alone(mode):
    """Each mode started alone (x = D φ, ẋ = 0) rings at its ω and keeps its
    shape: x_i(t)/x_1(t) = const, no other mode excited (the modes are exact,
    see above).  Over 10 periods at rtol 1e-11: frequency to 1e-9 (phase
    error ≲ 1e-10), shape residual 1e-9 of the amplitude."""
    S, y0, ix = _chain_system()
    w, shapes = _chain_modes()
    wk, xs = w[mode], shapes[mode]
    xs = 0.05 * xs / np.max(np.abs(xs))
    y0[ix] = xs
    tr = at.simulate(S, y0, (0, 10 * 2 * np.pi / wk), rtol=1e-11,
                     atol=_atol(S.n_coords, 1e-11, 0.05, wk), n_output=3000,
                     engine="rust", builtin_events=False)
    X = tr.y[ix]
    wf, _, _ = _fit_sinusoid(tr.t, X[0])
    shape = np.max(np.abs(X - np.outer(xs, X[0] / xs[0]))) / np.max(np.abs(xs))
    print(f"chain mode {mode + 1}: w {wf:.12e} vs {wk:.12e} ({wf / wk - 1:+.1e}); "
          f"shape residual {shape:.1e}")
    assert wf == pytest.approx(wk, rel=1e-9)
    assert shape < 1e-9


# ---------------------------------------------------------------------------
# 3. tidal equilibrium of a radial tether
# ---------------------------------------------------------------------------
def test_radial_tether_tidal_equilibrium():
    """A straight radial tether turning rigidly with its circular equatorial
    orbit is a relative equilibrium.  Exact balance (every particle j on a
    circle of radius r_j at rate ω):
      whole system   Σ m_j (ω² r_j − μ/r_j²) = 0               → ω
      spring i       k_i x_i = Σ_{j above spring i} m_j (ω² r_j − μ/r_j²)
    (the orbiter plus the rods above spring i move as one in the radial
    direction).  The positions depend on the x_i: solved by fixed-point
    iteration (contraction ~3 n² m / k ~ 1e-3).  At that state (q̇ = φ̇1 = ω
    only), q̈ must vanish, at any φ1.  Scale: g = μ/r² ≈ 3 m/s² cancels against
    ω² r, so rounding is ~1e-15 m/s²; asserted 1e-12 m/s² (rad/s² × r for the
    angles).  Sensitivity: the first-order stretch k x = 3 n² Σ m z (z from the
    c.m.) is 8e-4 off, and n at the c.m. differs from ω by 2e-6: either gives
    q̈ ≳ 1e-6 m/s² (asserted below as a control)."""
    m_p, m_o = 1000.0, 500.0
    rods = [(50.0, 6000.0, 1.0, 0.0), (30.0, 4000.0, 2.0, 3.0)]  # (m, y, k, u)
    p = _params(m_p, m_o, rods, rotation=OMEGA_MARS)  # vacuum: the spin is irrelevant
    S = at.System.from_dict(p)
    n = S.n_coords
    r_p = R_MARS + 400e3

    def layout(x):
        """(masses, radii, group) of all particles; group g = number of springs below."""
        ms, rs, grp = [m_p], [r_p], [0]
        base = r_p
        for i, (m, y, _, u) in enumerate(rods):
            ms += [m / 2, m / 2]
            rs += list(base + ROD_FRACTIONS * y)
            grp += [i, i]
            base += y + u + x[i]
        ms.append(m_o), rs.append(base), grp.append(len(rods))
        return np.array(ms), np.array(rs), np.array(grp)

    x = np.zeros(len(rods))
    for _ in range(40):
        ms, rs, grp = layout(x)
        w2 = MU_MARS * np.sum(ms / rs**2) / np.sum(ms * rs)
        load = ms * (w2 * rs - MU_MARS / rs**2)
        x_new = np.array([load[grp > i].sum() / rods[i][2] for i in range(len(rods))])
        if np.array_equal(x_new, x):
            break
        x = x_new
    omega = np.sqrt(w2)
    # first-order (Hill) values, for the sensitivity control
    r_cm = ms @ rs / ms.sum()
    n_cm = np.sqrt(MU_MARS / r_cm**3)
    x_hill = np.array([3 * n_cm**2 * (ms[grp > i] @ (rs[grp > i] - r_cm)) / rods[i][2]
                       for i in range(len(rods))])

    def state(x, w, phi1=0.0):
        y = np.zeros(2 * n)
        y[S.index("R_p")], y[S.index("phi1")], y[S.index("phi1_dot")] = r_p, phi1, w
        for i in range(len(rods)):
            y[S.index(f"x_{i + 1}")] = x[i]
        return y

    scale = np.full(n, r_p)  # angular accelerations → m/s² at the orbit radius
    scale[[S.index("R_p")] + [S.index(f"x_{i + 1}") for i in range(len(rods))]] = 1.0
    worst = 0.0
    for phi1 in (0.0, 1.0, 4.0):
        qdd = S.rhs(0.0, state(x, omega, phi1))[n:]
        worst = max(worst, np.max(np.abs(qdd * scale)))
    print(f"x_eq {x} m (Hill {x_hill}), omega {omega:.10e} (n_cm {n_cm:.10e}); "
          f"max |qdd| {worst:.1e} m/s^2")
    assert worst < 1e-12
    for x_c, w_c in ((x_hill, omega), (x, n_cm)):  # controls: near misses are seen
        assert np.max(np.abs(S.rhs(0.0, state(x_c, w_c))[n:] * scale)) > 1e-6


# ---------------------------------------------------------------------------
# 4. large-amplitude libration
# ---------------------------------------------------------------------------
def test_large_amplitude_libration_period_is_elliptic():
    """A heavy, non-uniform 3-rod chain (600 kg of rods between 600 and
    400 kg ends, 5 km), in a circular orbit, released at θ0 = 40° from the
    local vertical with no relative rate.  In Hill's approximation the tidal
    transverse force per unit mass, −3 n² z sin θ cos θ, is proportional to
    the distance z along the tether, so rigid pitch is an exact motion of a
    straight chain of any mass distribution:
        θ̈ + 3 n² sin θ cos θ = 0  (a pendulum in 2θ at √3 n)
        period = 4 K(m = sin² θ0) / (√3 n),
    14 % longer than the small-angle 2π/(√3 n) at 40°.  Neglected: the
    octupole tide, O(L/r) = 1.3e-3 relative; stiff springs (k = 300 N/m) keep
    the length change ~1e-5.  Asserted: period and amplitude to L/r.  The
    angle is the probe→orbiter chord's in-plane angle from the c.m. radius
    (positions from aerotether.geometry.kinematics)."""
    rods = [(150.0, 1500.0, 300.0, 0.0), (200.0, 2000.0, 300.0, 0.0),
            (250.0, 1500.0, 300.0, 0.0)]
    p = _params(600.0, 400.0, rods, rotation=OMEGA_MARS)
    S = at.System.from_dict(p)
    L = sum(r[1] for r in rods)
    r_c = R_MARS + 400e3
    n_orb = np.sqrt(MU_MARS / r_c**3)
    th0 = np.radians(40.0)
    T_nl = 4 * ellipk(np.sin(th0) ** 2) / (np.sqrt(3) * n_orb)
    T_lin = 2 * np.pi / (np.sqrt(3) * n_orb)
    y0 = at.initial_state(p, _circular(r_c), r_c, th0, 0.0, rate="relative")
    tr = at.simulate(S, y0, (0, 1.3 * T_nl), rtol=1e-10, n_output=2000, engine="rust",
                     builtin_events=False)
    k = kinematics(p, tr.y)
    d = k.orbiter_r - k.probe_r
    rhat = k.cm_r / np.linalg.norm(k.cm_r, axis=0)
    hvec = np.cross(k.cm_r, k.cm_v, axis=0)
    that = np.cross(hvec / np.linalg.norm(hvec, axis=0), rhat, axis=0)
    theta = np.arctan2(np.sum(d * that, axis=0), np.sum(d * rhat, axis=0))
    down = _crossings(tr.t, theta, -1)  # at T/4 and 5T/4
    assert down.size == 2
    T = down[1] - down[0]
    print(f"libration 40 deg: period {T:.3f} s vs elliptic {T_nl:.3f} s ({T / T_nl - 1:+.1e}), "
          f"small-angle {T_lin:.3f} s; min angle {np.degrees(theta.min()):.4f} deg")
    assert abs(T / T_nl - 1) < L / r_c
    assert abs(T / T_lin - 1) > 0.1  # the nonlinearity is what is being measured
    assert abs(theta.min() / th0 + 1) < L / r_c  # swings to −θ0 (energy)


def test_out_of_plane_libration_follows_the_rigid_dumbbell_in_hill_s_frame():
    """A symmetric 3-rod chain (500 kg ends, 150/200/150 kg rods, 5 km) in a
    circular orbit 400 km up, tilted 10° out of the orbit plane (about the
    along-track axis) and at rest in the orbiting frame.  In Hill's
    approximation a straight chain of any mass distribution moves as a rigid
    dumbbell (the tidal and Coriolis forces per unit mass are linear in the
    distance along it), with pitch θ (in plane, from the local vertical
    toward the motion) and roll φ (out of plane) obeying, from
    T = ½ I (φ̇² + (θ̇ + n)² cos² φ) and V = −(3/2) n² I cos² θ cos² φ:
        θ̈ = 2 (θ̇ + n) φ̇ tan φ − 3 n² sin θ cos θ
        φ̈ = −[(θ̇ + n)² + 3 n² cos² θ] sin φ cos φ
    so φ librates at 2n (period 3552 s here) and, through the first term,
    drives a 0.85° pitch.  That system is integrated here by scipy and
    compared with the model's chord angles over 1.2 orbits.  Neglected:
    terms (L/r)² = 1.7e-6 of the libration frequency (a symmetric chain has
    no octupole, O(L/r)), accumulated over the ~15 rad of libration phase
    flown, and a 2 mm stretch change (stiff springs).  Asserted: both angles
    within 30 (L/r)² of the roll amplitude, twice that estimate (measured
    2.7e-5 of it in roll, 1e-5 in pitch; halving L divides them by 4.7 and 3.6)."""
    from aerotether.geometry.initial import state_from_cartesian
    from scipy.integrate import solve_ivp

    rods = [(150.0, 1500.0, 300.0, 0.0), (200.0, 2000.0, 300.0, 0.0),
            (150.0, 1500.0, 300.0, 0.0)]
    p = _params(500.0, 500.0, rods)
    S = at.System.from_dict(p)
    L = sum(r[1] for r in rods)
    r_c = R_MARS + 400e3
    n_orb = np.sqrt(MU_MARS / r_c**3)
    k = kinematics(p, at.initial_state(p, _circular(r_c), r_c, 0.0, 0.0, rate="relative"))
    rc, vc = k.cm_r.ravel(), k.cm_v.ravel()
    h = np.cross(rc, vc) / np.linalg.norm(np.cross(rc, vc))
    along = np.cross(h, rc / np.linalg.norm(rc))
    phi0 = np.radians(10.0)
    K = np.array([[0, -along[2], along[1]], [along[2], 0, -along[0]], [-along[1], along[0], 0]])
    rot = np.eye(3) + np.sin(phi0) * K + (1 - np.cos(phi0)) * K @ K  # about `along`
    w = n_orb * h  # at rest in the orbiting frame

    def moved(r):
        r = rc + (np.asarray(r) - rc) @ rot.T
        return r, vc + np.cross(w, r - rc)

    cart = {"probe_dcm": rot @ k.probe_dcm, "probe_omega": w, "rod_axis": k.rod_axis @ rot.T,
            "rod_omega": np.tile(w, (3, 1)), "orbiter_dcm": rot @ k.orbiter_dcm,
            "orbiter_omega": w, "stretch": k.stretch, "stretch_rate": np.zeros(3)}
    cart["probe_r"], cart["probe_v"] = moved(k.probe_r)
    cart["rod_base_r"], cart["rod_base_v"] = moved(k.rod_base_r)
    cart["tether_top_r"], cart["tether_top_v"] = moved(k.tether_top_r)
    y0 = state_from_cartesian(p, cart)
    t_end = 1.2 * 2 * np.pi / n_orb
    tr = at.simulate(S, y0, (0, t_end), rtol=1e-10, n_output=1500, engine="rust",
                     builtin_events=False)
    kk = kinematics(p, tr.y)
    d = (kk.orbiter_r - kk.probe_r) / np.linalg.norm(kk.orbiter_r - kk.probe_r, axis=0)
    rhat = kk.cm_r / np.linalg.norm(kk.cm_r, axis=0)
    hv = np.cross(kk.cm_r, kk.cm_v, axis=0)
    hv /= np.linalg.norm(hv, axis=0)
    phi = np.arcsin(np.sum(d * hv, axis=0))
    theta = np.arctan2(np.sum(d * np.cross(hv, rhat, axis=0), axis=0), np.sum(d * rhat, axis=0))
    n2 = n_orb**2

    def hill(t, s):
        th, ph, thd, phd = s
        return [thd, phd, 2 * (thd + n_orb) * phd * np.tan(ph) - 3 * n2 * np.sin(th) * np.cos(th),
                -((thd + n_orb) ** 2 + 3 * n2 * np.cos(th) ** 2) * np.sin(ph) * np.cos(ph)]

    ref = solve_ivp(hill, (0, tr.t[-1]), [theta[0], phi[0], 0.0, 0.0], t_eval=tr.t,
                    method="DOP853", rtol=1e-12, atol=1e-14)
    assert abs(abs(phi[0]) - phi0) < 1e-12
    bound = 30 * (L / r_c) ** 2 * phi0
    d_phi, d_theta = np.abs(phi - ref.y[1]).max(), np.abs(theta - ref.y[0]).max()
    print(f"roll: max |Δφ| {d_phi:.2e} rad, pitch: max |Δθ| {d_theta:.2e} rad of a "
          f"{np.degrees(np.abs(ref.y[0]).max()):.3f} deg coupled swing; bound {bound:.2e} rad")
    assert d_phi < bound and d_theta < bound
    assert np.abs(ref.y[0]).max() > 1e3 * bound  # the coupling is what is being measured


# ---------------------------------------------------------------------------
# 5. wind: co-rotation with the atmosphere
# ---------------------------------------------------------------------------
def _drag_params(*, plates=True, rods=True, orbiter_sphere=True):
    p = _params(1000.0, 500.0, [(20.0, 3000.0, 50.0, 1.0), (25.0, 2000.0, 60.0, 0.0),
                                (15.0, 1000.0, 40.0, 2.0)], rotation=OMEGA_MARS)
    p["atmosphere"] = {"kind": "exponential", "rho_ref": 1e-2, "h_ref": 50e3,
                       "scale_height": 11.1e3}
    p["probe"]["sphere"] = {"cd": 1.3, "area": 100.0}
    p["probe"]["attach"] = [1.5, 0.2, -0.1]
    p["orbiter"]["attach"] = [2.0, -0.3, 0.25]
    if orbiter_sphere:
        p["orbiter"]["sphere"] = {"cd": 2.0, "area": 7.0}
    if plates:
        p["probe"]["plate"] = {"area": 12.0, "normal": [1.0, 0.4, -0.3],
                               "center": [0.5, 1.0, -0.7]}
        p["orbiter"]["plate"] = {"area": 30.0, "normal": [0.1, 1.0, 0.2],
                                 "center": [0.0, 3.0, 0.0]}
    if not rods:
        p["tether"]["cd"] = 0.0
    return p


def _vacuum(p):
    q = {k: v for k, v in p.items() if k != "atmosphere"}
    return at.System.from_dict(q)


def _bent_state(S, latitude):
    """A tilted, bent tether and tumbled end bodies, at rest in the p frame."""
    n = S.n_coords
    y = np.zeros(2 * n)
    y[0], y[1], y[2] = R_MARS + 50e3, 0.3, -np.radians(latitude)
    y[3:6] = [0.2, 0.3, -0.4]
    y[n - 3:n] = [-0.1, 0.5, 0.2]
    y[6:n - 3:3] = [0.3, 0.35, 0.5]
    y[7:n - 3:3] = [0.2, -0.1, 0.25]
    y[8:n - 3:3] = [0.5, 1.0, 0.2]
    return y


@pytest.mark.parametrize("latitude", [0.0, 40.0])
def test_corotating_vehicle_feels_no_drag(latitude):
    """Eq. (51): the wind is v − Ω×R.  With q̇ = (0, Ω, 0, …) every point
    (probe, orbiter, plate centres, all along every rod) moves at Ω e3 × R,
    so every drag force (spheres, plates, rods) vanishes: the accelerations
    with and without the atmosphere agree (rounding of a ~1e-13 m/s wind
    gives drag ~1e-30 of the at-rest value; asserted 1e-12).  Control: the
    same configuration at inertial rest is in a 240 m/s wind."""
    p = _drag_params()
    S, Sv = at.System.from_dict(p), _vacuum(p)
    n = S.n_coords
    y = _bent_state(S, latitude)
    rest = S.rhs(0.0, y)[n:] - Sv.rhs(0.0, y)[n:]
    y[S.index("phi1_dot")] = OMEGA_MARS
    corot = S.rhs(0.0, y)[n:] - Sv.rhs(0.0, y)[n:]
    print(f"lat {latitude}: drag effect co-rotating {np.max(np.abs(corot)):.1e}, "
          f"at rest {np.max(np.abs(rest)):.1e}")
    assert np.max(np.abs(rest)) > 1.0
    assert np.max(np.abs(corot)) <= 1e-12 * np.max(np.abs(rest))


@pytest.mark.parametrize("latitude", [0.0, 40.0])
def test_sphere_drag_at_inertial_rest_is_the_east_torque(latitude):
    """Probe sphere alone (no plates, rod C_D = 0), whole system at inertial
    rest: the wind at the probe is −Ω e3 × R_probe (speed Ω s, s = R_p cos φ2
    the distance from the axis), so Eq. (52) gives an eastward force
    F = ½ ρ C_D A (Ω s)² at the probe centre, ρ = ρ_ref exp(−(R_p − R − h_ref)/H).
    Generalized forces Q_j = F·∂R_probe/∂q_j: ∂R/∂φ1 = e3 × R (φ1 turns
    everything about e3), so Q_φ1 = F s, and Q_j = 0 for every other j (F ⊥
    the radius and the meridian; the probe centre depends on R_p, φ1, φ2
    only).  Q from the model as M (q̈_atm − q̈_vac).  Rounding: drag
    accelerations ~40 m/s² against g ~ 3 m/s², M entries up to m R_p²:
    asserted 1e-10 relative (|Q_j| scaled by F |∂R/∂q_j|, ∂R/∂φ2 ~ R_p)."""
    p = _drag_params(plates=False, rods=False, orbiter_sphere=False)
    S, Sv = at.System.from_dict(p), _vacuum(p)
    n = S.n_coords
    y = _bent_state(S, latitude)
    Q = S.mass_matrix(y) @ (S.rhs(0.0, y)[n:] - Sv.rhs(0.0, y)[n:])
    atm, sph = p["atmosphere"], p["probe"]["sphere"]
    R_p, phi2 = y[0], y[2]
    rho = atm["rho_ref"] * np.exp(-(R_p - R_MARS - atm["h_ref"]) / atm["scale_height"])
    s = R_p * np.cos(phi2)
    F = 0.5 * rho * sph["cd"] * sph["area"] * (OMEGA_MARS * s) ** 2
    expect = np.zeros(n)
    expect[S.index("phi1")] = F * s
    lever = np.full(n, 1e4)  # m: any rod/attitude lever arm is ≤ 6 km
    lever[0], lever[1], lever[2] = 1.0, s, R_p
    err = np.abs(Q - expect) / (F * lever)
    print(f"lat {latitude}: F = {F:.6e} N, Q_phi1 {Q[1]:.9e} vs {F * s:.9e}; "
          f"worst scaled error {err.max():.1e} (component {err.argmax()})")
    assert Q[1] == pytest.approx(F * s, rel=1e-10)
    assert err.max() < 1e-10


# ---------------------------------------------------------------------------
# 6. work of drag along an atmospheric pass
# ---------------------------------------------------------------------------
def test_energy_lost_equals_work_of_sphere_drag():
    """Along the paper's Mars pass (3 rods, dampers off, rod C_D = 0, probe
    and orbiter spheres, rotating atmosphere), d(T + V)/dt = Σ F·v: the
    power of the drag forces with the *inertial* velocity v (L has no
    explicit t).  F = −½ ρ C_D A |w| w, w = v − Ω e3 × R (Eqs. 51, 52),
    computed here from the bodies' positions and velocities (kinematics).
    Integrated by Simpson on a 0.1 s grid (P varies over ≳ 4 s); DOP853 at
    rtol 1e-11 keeps E to ~1e-11 |E| a step, ≲ 1e-9 |E| as a random walk
    over ~1e4 steps, and |E| ≈ |W| on this capture pass.  Asserted:
    |ΔE − W| ≤ 1e-9 |W|.  Control: using w instead of v (forgetting that the
    rotating air does work) is off by ~ΩR/v ~ 4 %."""
    sc = at.mars_aerocapture(n_rods=3)
    p = sc.params
    for seg in p["tether"]["segments"]:
        seg["damping"] = 0.0
    p["tether"]["cd"] = 0.0
    p["orbiter"]["sphere"] = {"cd": 2.0, "area": 20.0}
    S = at.System.from_dict(p)
    t_end = 400.0
    tr = at.simulate(S, sc.y0, (0, t_end), rtol=1e-11, n_output=4001, engine="rust",
                     builtin_events=False)
    k = kinematics(p, tr.y, tr.t)
    atm = p["atmosphere"]
    Om = np.array([0.0, 0.0, p["planet"]["rotation_rate"]])[:, None]
    P_inertial = np.zeros(tr.t.size)
    P_wind = np.zeros(tr.t.size)
    for body, R, V in (("probe", k.probe_r, k.probe_v), ("orbiter", k.orbiter_r, k.orbiter_v)):
        sph = p[body]["sphere"]
        r = np.linalg.norm(R, axis=0)
        rho = atm["rho_ref"] * np.exp(-(r - R_MARS - atm["h_ref"]) / atm["scale_height"])
        w = V - np.cross(Om, R, axis=0)
        F = -0.5 * rho * sph["cd"] * sph["area"] * np.linalg.norm(w, axis=0) * w
        P_inertial += np.sum(F * V, axis=0)
        P_wind += np.sum(F * w, axis=0)
    E = np.array([S.energy(yy) for yy in tr.y.T])
    dE = E[-1] - E[0]
    W = simpson(P_inertial, x=tr.t)
    W_wind = simpson(P_wind, x=tr.t)
    print(f"drag work: dE {dE:.9e} J, W {W:.9e} J ({dE / W - 1:+.1e}); "
          f"with the wind velocity {W_wind:.6e} J ({W_wind / W - 1:+.1e}); |E0| {abs(E[0]):.2e}")
    assert W < -1e8  # a real pass: ~GJ taken out
    assert abs(dE - W) <= 1e-9 * abs(W)
    assert abs(W_wind - W) > 1e-2 * abs(W)


# ---------------------------------------------------------------------------
# 7. the centre of mass on its Kepler orbit
# ---------------------------------------------------------------------------
def _kepler_positions(r0, v0, t, mu):
    """Two-body positions at times t from (r0, v0) at t = 0 (elliptic):
    elements from r0, v0, Kepler's equation by Newton.  Also the period."""
    r0n, h = np.linalg.norm(r0), np.cross(r0, v0)
    a = 1 / (2 / r0n - v0 @ v0 / mu)
    evec = np.cross(v0, h) / mu - r0 / r0n
    e = np.linalg.norm(evec)
    P = evec / e
    Q = np.cross(h / np.linalg.norm(h), P)
    E0 = np.arctan2((r0 @ Q) / (a * np.sqrt(1 - e**2)), (r0 @ P) / a + e)
    n_mean = np.sqrt(mu / a**3)
    M = E0 - e * np.sin(E0) + n_mean * np.asarray(t, float)
    E = M.copy()
    for _ in range(30):
        E -= (E - e * np.sin(E) - M) / (1 - e * np.cos(E))
    r = (a * (np.cos(E) - e))[:, None] * P + (a * np.sqrt(1 - e**2) * np.sin(E))[:, None] * Q
    return r, 2 * np.pi / n_mean


def test_cm_leaves_its_kepler_orbit_only_by_the_tidal_L_squared_term():
    """A compact spinning, ringing 2-rod tether (vacuum, e = 0.3 orbit, one
    orbit).  Internal forces cancel in the c.m. equation, so the c.m. leaves
    the Kepler ellipse through its initial state only through the tidal
    (quadrupole) force, ∝ Σ m ρρ / r⁴ ∝ L².  With the masses and k fixed and
    the stretch and its rate scaled with L, the relative motion is
    geometrically similar in L (Hill's equations are linear: springs,
    centrifugal and tidal forces all ∝ displacement), so the deviation is
    δr(t; 2L) = 4 δr(t; L) exactly up to the octupole, O(L/r) = 5e-5 at
    L = 200 m.  DOP853 at rtol 1e-11 leaves a ~1e-6 m floor (its change at
    rtol 1e-12), 1e-5 of δr.  Asserted: max |δr(2L) − 4 δr(L)| ≤ 1e-3 ×
    max |δr(2L)|, and δr is a real, centimetre-size signal (an L-independent
    or ∝ L error in the c.m. motion would give a ratio 1 or 2)."""
    rp = R_MARS + 300e3
    orbit = {"kind": "elliptic", "a": rp / 0.7, "r_periapsis": rp, "inclination": 0.6,
             "raan": 0.4, "arg_periapsis": 1.1}
    dev = {}
    for L in (100.0, 200.0):
        p = _params(500.0, 300.0, [(10.0, L / 2, 2.0, 0.0)] * 2, rotation=OMEGA_MARS)
        S = at.System.from_dict(p)
        y0 = at.initial_state(p, orbit, 1.1 * rp, 0.5, 0.05, rate="inertial", stretch="spin")
        y0[S.index("x_1_dot")] += 1e-3 * L  # m/s: ring the springs, similarly in L
        k0 = kinematics(p, y0)
        _, period = _kepler_positions(k0.cm_r, k0.cm_v, [0.0], MU_MARS)
        tr = at.simulate(S, y0, (0, period), rtol=1e-11, n_output=201, engine="rust",
                         builtin_events=False)
        ref, _ = _kepler_positions(k0.cm_r, k0.cm_v, tr.t, MU_MARS)
        dev[L] = kinematics(p, tr.y).cm_r.T - ref
    big = np.max(np.linalg.norm(dev[200.0], axis=1))
    mismatch = np.max(np.linalg.norm(dev[200.0] - 4 * dev[100.0], axis=1))
    small = np.max(np.linalg.norm(dev[100.0], axis=1))
    print(f"c.m. off Kepler after one orbit: max {small:.4e} m (L = 100 m), {big:.4e} m "
          f"(200 m); |d(2L) - 4 d(L)| / |d(2L)| = {mismatch / big:.1e}")
    assert 1e-3 < big < 1.0  # m
    assert mismatch <= 1e-3 * big
