"""The left side of Lagrange's equations, Eq. (14), split as M(q) q̈ + h(q, q̇).

For each body (probe, rods, orbiter), Eq. (14) reads

    d/dt(∂T/∂q̇_j) − ∂T/∂q_j
      = m { v̇ᵀ ∂v/∂q̇_j + vᵀ [ d/dt(∂v/∂q̇_j) − ∂v/∂q_j ] }
      + (ω̇ᵀ[T] + ωᵀ[Ṫ]) [I] [T]ᵀ ∂ω/∂q̇_j
      + ωᵀ [T][I] { [Ṫ]ᵀ ∂ω/∂q̇_j + [T]ᵀ [ d/dt(∂ω/∂q̇_j) − ∂ω/∂q_j ] − ∂[T]ᵀ/∂q_j ω }

v̇ and ω̇ are linear in q̈ with coefficients ∂v/∂q̇ and ∂ω/∂q̇, so

    M = Σ m Pᵀ P + Wᵀ [T][I][T]ᵀ W        (P = ∂v/∂q̇, W = ∂ω/∂q̇)
    h = Eq. (14) evaluated at q̈ = 0.

Rods enter as rigid bodies with [I] = diag(0, m y²/12, m y²/12), exactly
the inertia of their two point masses (Section II).  Units: kg, kg m, kg m².
"""

from __future__ import annotations

import numpy as np


def _bodies(model, kin):
    """(mass, c.m. tables, rotation tables, body-frame inertia) of every body
    present (a free end has none)."""
    if model.probe is not None:
        yield model.probe.mass, kin.probe, kin.rot_p, model.probe.inertia
    for i, seg in enumerate(model.segments):
        Irod = np.diag([0.0, 1.0, 1.0]) * seg.mass * seg.length**2 / 12.0
        yield seg.mass, kin.rod_cm[i], kin.rot_rods[i], Irod
    if model.orbiter is not None:
        yield model.orbiter.mass, kin.orbiter, kin.rot_o, model.orbiter.inertia



def mass_matrix(model, kin) -> np.ndarray:
    n = kin.n
    M = np.zeros((n, n))
    for m, pt, rot, I in _bodies(model, kin):
        T = rot.euler.T
        M += m * pt.P.T @ pt.P + rot.W.T @ (T @ I @ T.T) @ rot.W
    return M


def velocity_terms(model, kin) -> np.ndarray:
    """h = Eq. (14) at q̈ = 0, length n."""
    qd = kin.qd
    h = np.zeros(kin.n)
    for m, pt, rot, I in _bodies(model, kin):
        # translation: m { v̇ᵀ ∂v/∂q̇ + vᵀ [d/dt(∂v/∂q̇) − ∂v/∂q] }
        h += m * (pt.vdot0 @ pt.P + pt.v @ (pt.Pd - pt.G))
        # rotation
        eu = rot.euler
        T, Td = eu.T, eu.Tdot
        om = rot.W @ qd  # body angular velocity, p components (Eq. 38)
        om_dot0 = rot.Wd @ qd  # its component derivative at q̈ = 0 (Eq. 39)
        A = (om_dot0 @ T + om @ Td) @ I @ T.T
        B = om @ T @ I
        h += A @ rot.W + B @ (Td.T @ rot.W + T.T @ (rot.Wd - rot.Wq))
        for a, j in enumerate(rot.angle_idx):
            h[j] -= B @ eu.dT[a].T @ om
    return h


def kinetic_energy(model, kin) -> float:
    """T of Eq. (2) summed over the bodies, J."""
    total = 0.0
    for m, pt, rot, I in _bodies(model, kin):
        om = rot.W @ kin.qd
        T = rot.euler.T
        total += 0.5 * m * pt.v @ pt.v + 0.5 * om @ (T @ I @ T.T) @ om
    return total
