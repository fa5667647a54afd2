"""The tether's distributed drag (Eqs. 58–71) against an independent quadrature:
the Rust rod drag (rust/equations/forces/drag.rs) through aerotether.System and
aerotether.simulate, and at one state the numpy reference's
(aerotether.reference.forces.drag).

Set-up: the paper's Mars pass (``mars_aerocapture``, docs/conventions.md §8) with the
probe's sphere taken off (the preset has no plates and no orbiter sphere)
and the dampers set to zero, so the only non-conservative force is the drag
distributed along the rods.  DOP853 (Rust engine) at rtol 1e-10, densely
sampled (every 0.1 s over 600 s: periapsis is at ~266 s, drag is ~1e-6 of its
peak before 28 s and after 510 s).  Frame: inertial, planet-centred
(docs/conventions.md §2); SI units; state layout docs/conventions.md §3.

The independent computation (here, from the positions and velocities of
material points, :func:`aerotether.geometry.kinematics.kinematics`; nothing from the
package's drag code): along rod i, ξ ∈ [0, y_i] from its base B_i along its
axis b_i, the point R(ξ) = B_i + ξ b_i moves at v(ξ) = v_B + ξ ḃ (inertial;
ḃ from the rod's two mass points), the wind is w(ξ) = v − Ω e3 × R (Eq. 51),
and Eqs. (58) with (64) give the force per unit length

    f(ξ) = −½ ρ C_D d |w(ξ) × b| w(ξ),   ρ = ρ_ref exp(−(|R(ξ)| − R_pl − h_ref)/H)

(the paper's law: the wind's full dynamic pressure on the cross-section
presented to it, along the wind).  Its power is f·v with the *inertial*
velocity (L has no explicit t, so d(T + V)/dt = Σ ∫ f·v dξ; system.energy is
T + V of inertial velocities, docs/formulation.md §4).  ∫dξ by 24-point
Gauss–Legendre per rod (the integrands are smooth on one rod: 48 points change
the work by 4e-16), ∫dt by Simpson on the 0.1 s grid (its error ≲ 1e-10,
see test 2).

Two laws are integrated:

* **Eq. 67** — the model's approximations, written here from the paper:
  density ρ(|B_i|) exp(−ξ (b·p̂1)/H) (Eq. 62: the altitude gain along the rod
  is its projection on the *probe's* vertical p̂1, cos α_i1 cos α_i2 =
  b·p̂1, Eq. 71) and |w × b| taken at the rod's c.m. (Eqs. 65, 66).  The
  energy the model loses must equal this work to integration accuracy.
* **Eq. 58** — the exact distributed drag above.  The model converges to it
  only as the rods shorten; the two parts of the difference are measured
  separately (density only, c.m. speed only) and each is bounded and shown
  to scale as derived in ``test_rod_drag_converges_to_the_exact_distributed_drag``.

Not repeated here: the sphere-drag work (test_physics_checks), the
co-rotating vehicle without drag, conservation without drag
(test_conservation), Rust against the reference on random states.
"""

from __future__ import annotations

import aerotether as at
import numpy as np
import pytest
from aerotether.geometry.kinematics import ROD_POINT_FRACTIONS, kinematics
from aerotether.reference import System as ReferenceSystem
from aerotether.reference.forces import drag as reference_drag
from scipy.integrate import simpson

N_RODS = (3, 6, 12)
RTOL = 1e-10
T_END = 600.0  # s
N_OUT = 6001  # 0.1 s grid
#: Gauss–Legendre nodes and weights on [0, 1].
_XG, _WG = np.polynomial.legendre.leggauss(24)
XG, WG = 0.5 * (_XG + 1.0), 0.5 * _WG
S1, S2 = ROD_POINT_FRACTIONS
#: The laws integrated: (density, |w × b|) each "exact" (Eq. 58) or the
#: model's approximation ("62": probe-vertical exponential; "66": at the c.m.).
LAWS = {
    "exact": ("exact", "exact"),  # Eq. 58 with Eq. 64
    "eq67": ("62", "66"),  # the model's Eq. 67
    "density_only": ("62", "exact"),  # Eq. 62's density, the local |w × b|
    "speed_only": ("exact", "66"),  # the exact density, |w × b| at the c.m.
}


def _pass_params(n_rods):
    sc = at.mars_aerocapture(n_rods=n_rods)
    p = sc.params
    for seg in p["tether"]["segments"]:
        seg["damping"] = 0.0
    del p["probe"]["sphere"]
    for body in ("probe", "orbiter"):
        assert "sphere" not in p[body] and "plate" not in p[body]
    return p, sc.y0


def _wind_at(s, B, vB, b, bdot, y, Om):
    """Wind v − Ω × R (Eq. 51) at fraction s of a rod, (3, K), m/s."""
    return vB + s * y * bdot - np.cross(Om, B + s * y * b, axis=0)


def _rods(p, k):
    """Per rod: inertial R(ξ), v(ξ), w(ξ) at the Gauss points (G, 3, K), the
    two densities and the two |w × b| (G, K), the Gauss weights × length,
    and (at the c.m.) |ḃ − Ω × b| and |w| (K,).  ``k`` is a Kinematics
    (time on the last axis)."""
    atm, pl = p["atmosphere"], p["planet"]
    H, R_pl = atm["scale_height"], pl["radius"]
    Om = np.array([0.0, 0.0, pl["rotation_rate"]])[None, :, None]
    up = k.probe_r / np.linalg.norm(k.probe_r, axis=0)  # p̂1, (3, K)
    for i, seg in enumerate(p["tether"]["segments"]):
        y, d = float(seg["length"]), float(seg["diameter"])
        B, vB, b = k.rod_base_r[i], k.rod_base_v[i], k.rod_axis[i]
        bdot = (k.rod_points_v[i, 1] - k.rod_points_v[i, 0]) / ((S2 - S1) * y)
        xi = (XG * y)[:, None, None]
        R = B[None] + xi * b[None]
        v = vB[None] + xi * bdot[None]
        w = v - np.cross(Om, R, axis=1)
        rho = {
            "exact": atm["rho_ref"] * np.exp(-(np.linalg.norm(R, axis=1) - R_pl - atm["h_ref"]) / H),
            "62": atm["rho_ref"] * np.exp(-(np.linalg.norm(B, axis=0) - R_pl - atm["h_ref"]) / H)[None]
            * np.exp(-xi[:, :, 0] * np.sum(up * b, axis=0)[None] / H),
        }
        w_cm = _wind_at(0.5, B, vB, b, bdot, y, Om[0])
        speed = {
            "exact": np.linalg.norm(np.cross(w, b[None], axis=1), axis=1),
            "66": np.linalg.norm(np.cross(w_cm, b, axis=0), axis=0)[None],
        }
        D2 = np.linalg.norm(bdot - np.cross(Om[0], b, axis=0), axis=0)
        yield {"R": R, "v": v, "w": w, "rho": rho, "speed": speed, "dxi": WG[:, None] * y,
               "d": d, "y": y, "D2": D2, "w_cm": np.linalg.norm(w_cm, axis=0)}


def _force_density(p, rod, law, cd_scale=1.0):
    """f(ξ) (G, 3, K), N/m, for law (density, speed) of LAWS."""
    rho_law, speed_law = LAWS[law]
    c = -0.5 * cd_scale * p["tether"]["cd"] * rod["d"]
    return (c * rod["rho"][rho_law] * rod["speed"][speed_law])[:, None, :] * rod["w"]


def _rod_powers(p, y, t, cd_scale=1.0):
    """{law: (N, K) drag power of each rod, W} and the c.m. ratios of the
    speed bound, (N, K) |D2|/|w × b| and |D2|/|w| (see the convergence test)."""
    k = kinematics(p, y, t)
    out = {law: [] for law in LAWS}
    D2_g, D2_w = [], []
    for rod in _rods(p, k):
        for law in LAWS:
            f = _force_density(p, rod, law, cd_scale)
            out[law].append(np.sum(rod["dxi"] * np.sum(f * rod["v"], axis=1), axis=0))
        D2_g.append(rod["D2"] / rod["speed"]["66"][0])
        D2_w.append(rod["D2"] / rod["w_cm"])
    return {law: np.array(v) for law, v in out.items()}, np.array(D2_g), np.array(D2_w)


def _generalized_drag(p, y, law):
    """Q_j = Σ_i ∫ f·∂R/∂q_j dξ (Eq. 68) at one state, and the rounding
    scale Σ_i ∫ |f| |∂R/∂q_j| dξ (at least Σ_i ∫ |f| dξ × 1 m, the R_p entry).  ∂R/∂q_j is the velocity of the point at
    q̇ = e_j (no moving attachments here), from kinematics."""
    n = y.size // 2
    k1 = kinematics(p, y[:, None])  # one sample, K = 1
    virt = np.repeat(y[:, None], n, axis=1)
    virt[n:] = np.eye(n)
    kv = kinematics(p, virt)
    Q, scale = np.zeros(n), np.zeros(n)
    for i, rod in enumerate(_rods(p, k1)):
        f = _force_density(p, rod, law)[:, :, 0]  # (G, 3)
        yi = rod["y"]
        dB = kv.rod_base_v[i]  # (3, n)
        db = (kv.rod_points_v[i, 1] - kv.rod_points_v[i, 0]) / ((S2 - S1) * yi)
        dR = dB[None] + (XG * yi)[:, None, None] * db[None]  # (G, 3, n)
        Q += np.einsum("g,gc,gcj->j", rod["dxi"][:, 0], f, dR)
        scale += np.einsum("g,g,gj->j", rod["dxi"][:, 0], np.linalg.norm(f, axis=1),
                           np.linalg.norm(dR, axis=1))
    # coordinates that move no rod point (α_p3 about the attach axis, x_N, the
    # orbiter's angles) have no drag: their scale is the force times 1 m
    return Q, np.maximum(scale, scale[0])


@pytest.fixture(scope="module")
def flights():
    """Per N: params, trajectory, ΔE = E(T_END) − E(0), per-rod powers."""
    out = {}
    for N in N_RODS:
        p, y0 = _pass_params(N)
        S = at.System.from_dict(p)
        tr = at.simulate(S, y0, (0.0, T_END), rtol=RTOL, n_output=N_OUT, engine="rust",
                         builtin_events=False)
        P, D2_g, D2_w = _rod_powers(p, tr.y, tr.t)
        dE = S.energy(tr.y[:, -1], tr.t[-1]) - S.energy(tr.y[:, 0], tr.t[0])
        out[N] = {"p": p, "S": S, "tr": tr, "P": P, "D2_g": D2_g, "D2_w": D2_w, "dE": dE,
                  "W": {law: simpson(P[law].sum(axis=0), x=tr.t) for law in LAWS}}
    return out


# ---------------------------------------------------------------------------
# 1. the model's rod drag at single states is Eq. (67)
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("N", [3, 12])
def test_rod_drag_at_one_state_is_eq67(flights, N):
    """At the state of peak drag power and 20 s either side, the rod drag Q
    of the numpy reference (reference.forces.drag.rod_force, summed over
    rods) and of the Rust core (M (q̈_atm − q̈_vac): the atmosphere only acts
    through the rods here) equal the quadrature of Eq. (67) projected on
    ∂R/∂q_j (Eq. 68), component by component.  Rounding scale of Q_j:
    Σ ∫ |f| |∂R/∂q_j| dξ (the terms the sum cancels).  Reference: one
    evaluation in double precision (measured ≤ 4e-14), asserted 1e-12;
    Rust through M q̈, M entries up to m R_p² ~ 1e16, q̈ solved and
    multiplied back (measured ≤ 4e-13), asserted 1e-11.  Control: the exact
    law Eq. (58) at the same state differs by 4e-4 to 2e-3 of the scale
    (asserted ≥ 1e-6): the comparison tells the laws apart at one state.
    Printed: the power mismatch P_67/P_58 − 1 at these states, −1.3e-3
    (N = 3) and −5e-5 to −9e-5 (N = 12), the flight-integrated ε below."""
    F = flights[N]
    p, S, tr = F["p"], F["S"], F["tr"]
    n = S.n_coords
    Sref = ReferenceSystem.from_dict(p)
    Svac = at.System.from_dict({k: v for k, v in p.items() if k != "atmosphere"})
    i0 = int(np.argmin(F["P"]["exact"].sum(axis=0)))
    for idx in (i0 - 200, i0, i0 + 200):
        y, t = tr.y[:, idx], float(tr.t[idx])
        Q67, scale = _generalized_drag(p, y, "eq67")
        Q58, _ = _generalized_drag(p, y, "exact")
        kin = Sref.kinematics(t, y)
        Q_ref = sum(reference_drag.rod_force(Sref.model, kin, i) for i in range(N))
        Q_rust = S.mass_matrix(y, t) @ (S.rhs(t, y)[n:] - Svac.rhs(t, y)[n:])
        e_ref = np.max(np.abs(Q_ref - Q67) / scale)
        e_rust = np.max(np.abs(Q_rust - Q67) / scale)
        e_58 = np.max(np.abs(Q58 - Q67) / scale)
        qd = y[n:]
        P67, P58 = Q67 @ qd, Q58 @ qd
        print(f"N={N} t={t:6.1f}: P67 {P67:.6e} W, reference {e_ref:.1e}, rust {e_rust:.1e}, "
              f"Eq.58 vs 67 {e_58:.1e} (power {P67 / P58 - 1:+.2e})")
        assert P67 < -1e6  # W: in the thick of the pass
        # the power from Q agrees with the power integrand used over the flight
        assert P67 == pytest.approx(F["P"]["eq67"][:, idx].sum(), rel=1e-12)
        assert e_ref <= 1e-12
        assert e_rust <= 1e-11
        assert e_58 >= 1e-6


# ---------------------------------------------------------------------------
# 2. the energy lost is the work of Eq. (67)
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("N", N_RODS)
def test_energy_lost_equals_work_of_eq67_rod_drag(flights, N):
    """ΔE = ∫ Σ_i ∫ f_67·v dξ dt over the pass.  DOP853 at rtol 1e-10 keeps
    T + V (whose kinetic and potential parts are ~1e10 J each) to ~1e-10 of
    them per step, ≲ 1e-9 |W| as a random walk over ~1e4 steps; Simpson's
    error on the 0.1 s grid ≲ 1e-10 |W| (the result moves by 1.2e-9 from a
    0.2 s grid to this one, as the undamped springs ring: the 0.1 s error is
    ~1/16 of that); Gauss 24 → 48 points changes W by 4e-16.  Measured
    |ΔE/W − 1|: 2e-13 (N = 3), 3e-11 (6), 1e-11 (12); at rtol 1e-11,
    4e-14 and 2e-11.  Asserted: 1e-9 |W|.  Control: a 1 % larger tether C_D
    in the quadrature is off by 9.9e-3 (asserted ≥ 5e-3)."""
    F = flights[N]
    dE, W = F["dE"], F["W"]["eq67"]
    P_hi, _, _ = _rod_powers(F["p"], F["tr"].y, F["tr"].t, cd_scale=1.01)
    W_hi = simpson(P_hi["eq67"].sum(axis=0), x=F["tr"].t)
    print(f"N={N}: dE {dE:.10e} J, W_67 {W:.10e} J ({dE / W - 1:+.1e}); "
          f"C_D x 1.01: {dE / W_hi - 1:+.2e}")
    assert W < -1e9  # J: the tether alone takes ~2 GJ out of 7.3 GJ
    assert abs(dE - W) <= 1e-9 * abs(W)
    assert abs(dE - W_hi) >= 5e-3 * abs(W)


# ---------------------------------------------------------------------------
# 3. the model's drag converges to the exact distributed drag
# ---------------------------------------------------------------------------
def test_rod_drag_converges_to_the_exact_distributed_drag(flights):
    """ε_N = ΔE / W_58 − 1, the model's energy loss against the work of the
    exact distributed drag (Eq. 58), at N = 3, 6, 12 rods (the same tether:
    y = L/N, L = 21.05 km).  Split into its two parts, each the relative
    change of W_58 when one approximation is made (ε ≈ ε_ρ + ε_v, the cross
    term ~1e-7):

    ε_ρ (Eq. 62: density ρ(|B|) e^(−ξ b·p̂1/H)).  The true exponent is
    |B + ξb| = |B| + ξ b·B̂ + ξ² |b × B̂|²/(2|B|) + …; with B̂ − p̂1 at most s/r
    (s: path length from the probe's c.m. to the rod's base, r ≥ R_pl), the
    exponent error is |δ| ≤ ξ(s + ξ/2)/(R_pl H) ≤ y(s_i + y/2)/(R_pl H) on
    rod i (straight tether: δ = ξ(s + ξ/2) sin²θ/(rH) ≥ 0, the model's
    altitude gains too slowly: it over-estimates the density, ε_ρ > 0).
    Bound B_ρ: that maximum averaged over the rods with their share of W_58.
    Scaling: with the drag-weighted ⟨s⟩ fixed by the atmosphere,
    ε_ρ ∝ y(⟨s⟩/2 − y/12): 1/N, the ratio ε_ρ(N)/ε_ρ(2N) a little under 2.
    (This is the "converges as about 1/N, ~1e-4" of Eq. 71's note.)

    ε_v (Eqs. 65, 66: |w × b| at the c.m.).  g(ξ) = |w_⊥(ξ)| with w_⊥ linear
    in ξ, slope |D2| ≤ |ḃ − Ω × b|: g(ξ) − g_c = (ξ − y/2) g' + ½ (ξ − y/2)² g'',
    |g'| ≤ |D2|, 0 ≤ g'' ≤ |D2|²/g_c.  The first-order term survives only
    through the tilt of the weight ρ w·v along the rod, whose log-slope is
    ≤ λ = 1/H + 2|D2|/|w|, giving |⟨ξ − y/2⟩| ≤ λ y²/12; the second is
    ≤ (y²/8)|D2|²/g_c².  Bound B_v: (y²/12) λ |D2|/g_c + (y²/8)|D2|²/g_c²
    averaged with the rods' power |P_i| over the flight (c.m. values from the
    kinematics).  Both terms ∝ y²: ε_v falls as 1/N², the ratio 4 up to
    O(z²) = O((y/H)²/ 60) ≈ 1 % at N = 3.  Sign: the paper's α̇0 < 0 turns
    the probe end forward, into denser air, so the c.m. speed
    under-estimates: ε_v < 0.

    Measured (ε, ε_ρ, ε_v): N = 3: −1.135e-3, +1.70e-4, −1.306e-3; N = 6:
    −2.41e-4, +9.7e-5, −3.38e-4; N = 12: −3.36e-5, +5.16e-5, −8.53e-5.  The
    parts have opposite signs, so ε is no clean power of N (it falls 4.7×
    then 7.2× and changes sign near N = 24), and the larger part at these N
    is Eqs. 65–66 (1/N²), not Eq. 62 (1/N).  Bounds: B_ρ = 1.55e-3, 7.6e-4,
    3.8e-4 (7–9 × ε_ρ: sin²θ and the exponential weight are bounded by 1);
    B_v = 2.05e-3, 5.4e-4, 1.35e-4 (≈ 1.6 |ε_v|).  The cross term
    ε − ε_ρ − ε_v is second order, the weighted product of the two pointwise
    corrections (|δ| ≤ 3e-3 and |g/g_c − 1| ≲ 2e-2 at N = 3): measured
    7.8e-7 (N = 3), 6e-8 (12), asserted ≤ 1e-5.
    Asserted: 0 < ε_ρ ≤ B_ρ, 0 < −ε_v ≤ B_v, |ε_N| ≤ B_ρ + B_v; ratios
    ε_ρ(N)/ε_ρ(2N) ∈ [1.5, 2.2] (1/N; measured 1.75, 1.88),
    ε_v(N)/ε_v(2N) ∈ [3.5, 4.5] (1/N²; measured 3.86, 3.97); |ε| at least
    halves from N to 2N.  Control: a 1 % larger C_D in the exact law gives
    |ε| ≈ 1e-2, over twice B_ρ + B_v at every N (3.1× at N = 3, 20× at 12).
    """
    rows = {}
    for N in N_RODS:
        F = flights[N]
        p, tr, W, P = F["p"], F["tr"], F["W"], F["P"]
        segs = p["tether"]["segments"]
        y = float(segs[0]["length"])
        assert all(float(s["length"]) == y for s in segs)  # uniform tether
        H, R_pl = p["atmosphere"]["scale_height"], p["planet"]["radius"]
        eps = F["dE"] / W["exact"] - 1
        eps_rho = W["density_only"] / W["exact"] - 1
        eps_v = W["speed_only"] / W["exact"] - 1
        # B_rho: max exponent error on each rod, weighted by its share of W_58
        x_max = np.max(np.abs(kinematics(p, tr.y[:, ::50]).stretch), axis=1)
        path = np.array([float(s["length"]) + float(s["unstretched"]) for s in segs]) + x_max
        s_base = np.linalg.norm(p["probe"]["attach"]) + np.concatenate([[0.0], np.cumsum(path)[:-1]])
        W_rod = simpson(P["exact"], x=tr.t, axis=1)
        B_rho = np.sum(W_rod * y * (s_base + y / 2)) / (R_pl * H * W_rod.sum())
        # B_v: the Taylor bound on the c.m. speed, weighted by |P_i| over the flight
        lam = 1 / H + 2 * F["D2_w"]
        D2_g = F["D2_g"]
        bound_v = y**2 / 12 * lam * D2_g + y**2 / 8 * D2_g**2
        absP = np.abs(P["exact"])
        B_v = simpson(np.sum(absP * bound_v, axis=0), x=tr.t) / simpson(absP.sum(axis=0), x=tr.t)
        # control: C_D 1 % too large in the exact law
        P_hi, _, _ = _rod_powers(p, tr.y, tr.t, cd_scale=1.01)
        eps_hi = F["dE"] / simpson(P_hi["exact"].sum(axis=0), x=tr.t) - 1
        rows[N] = {"eps": eps, "eps_rho": eps_rho, "eps_v": eps_v, "B_rho": B_rho, "B_v": B_v,
                   "eps_hi": eps_hi}
        print(f"N={N:2d}: eps {eps:+.3e} (density {eps_rho:+.3e} <= {B_rho:.2e}, "
              f"c.m. speed {eps_v:+.3e}, |.| <= {B_v:.2e}; sum {eps_rho + eps_v:+.3e}); "
              f"C_D x 1.01: {eps_hi:+.2e}")
    for N, r in rows.items():
        assert 0 < r["eps_rho"] <= r["B_rho"]
        assert 0 < -r["eps_v"] <= r["B_v"]
        assert abs(r["eps"] - r["eps_rho"] - r["eps_v"]) <= 1e-5  # cross term + integration
        assert abs(r["eps"]) <= r["B_rho"] + r["B_v"]
        assert abs(r["eps_hi"]) >= 2 * (r["B_rho"] + r["B_v"])
    for N, N2 in ((3, 6), (6, 12)):
        a, b = rows[N], rows[N2]
        print(f"N {N} -> {N2}: density part / {a['eps_rho'] / b['eps_rho']:.3f}, "
              f"c.m. speed part / {a['eps_v'] / b['eps_v']:.3f}, total / {a['eps'] / b['eps']:.2f}")
        assert 1.5 <= a["eps_rho"] / b["eps_rho"] <= 2.2
        assert 3.5 <= a["eps_v"] / b["eps_v"] <= 4.5
        assert abs(b["eps"]) < abs(a["eps"]) / 2
