"""Direction cosine matrices of the 3-2-1 Euler sequence (Eqs. 6, 8, 9, 16, 17).

Active rotations (docs/conventions.md §2)::

    Rz(a) = [[c,-s,0],[s,c,0],[0,0,1]]   Ry(a) = [[c,0,s],[0,1,0],[-s,0,c]]
    Rx(a) = [[1,0,0],[0,c,-s],[0,s,c]]

[C1][C2][C3] of Eq. (6) are Rz, Ry, Rx; D_i = -dC_i/dα_i (Eq. 9) and
E_i = dD_i/dα_i (Eq. 17).  ``Euler`` collects T = C1 C2 C3 (body -> p frame),
its rate Ṫ (Eq. 8), the partials ∂T/∂α (Eqs. 32-34), ∂Ṫ/∂α and the
second derivative T̈ without its α̈ terms (Eq. 16).  Angles in rad, rates in
rad/s.  A rod has two angles (the twist α3 is meaningless for a thin rod).
"""

from __future__ import annotations

import numpy as np

_AXES = ("z", "y", "x")  # the i-th rotation of the 3-2-1 sequence


def C(axis: str, a: float) -> np.ndarray:
    """Rotation matrix about ``axis`` by ``a`` (rad)."""
    c, s = np.cos(a), np.sin(a)
    if axis == "z":
        return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    if axis == "y":
        return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def D(axis: str, a: float) -> np.ndarray:
    """D = -dC/da (Eq. 9)."""
    c, s = np.cos(a), np.sin(a)
    if axis == "z":
        return np.array([[s, c, 0.0], [-c, s, 0.0], [0.0, 0.0, 0.0]])
    if axis == "y":
        return np.array([[s, 0.0, -c], [0.0, 0.0, 0.0], [c, 0.0, s]])
    return np.array([[0.0, 0.0, 0.0], [0.0, s, c], [0.0, -c, s]])


def E(axis: str, a: float) -> np.ndarray:
    """E = dD/da (Eq. 17)."""
    c, s = np.cos(a), np.sin(a)
    if axis == "z":
        return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 0.0]])
    if axis == "y":
        return np.array([[c, 0.0, s], [0.0, 0.0, 0.0], [-s, 0.0, c]])
    return np.array([[0.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


class Euler:
    """T = C1 C2 (C3) for one body and its derivatives.

    Attributes (all 3x3, p-frame from body frame):
      T        the DCM (Eq. 6)
      dT[a]    ∂T/∂α_a           (Eqs. 32-34, first lines)
      d2T[a][b] ∂²T/∂α_a∂α_b      (-E on the diagonal, D·D off it)
      Tdot     Ṫ                 (Eq. 8)
      dTdot[a] ∂Ṫ/∂α_a = d/dt(∂Ṫ/∂α̇_a)   (Eqs. 32-34, second lines)
      Tddot0   T̈ with α̈ = 0     (Eq. 16 without its first three terms)
    """

    def __init__(self, angles, rates):
        k = len(angles)
        axes = _AXES[:k]
        Cs = [C(ax, a) for ax, a in zip(axes, angles)]
        Ds = [D(ax, a) for ax, a in zip(axes, angles)]
        Es = [E(ax, a) for ax, a in zip(axes, angles)]

        def prod(mats):
            out = np.eye(3)
            for m in mats:
                out = out @ m
            return out

        self.n = k
        self.angles = np.asarray(angles, dtype=float)
        self.rates = np.asarray(rates, dtype=float)
        self.T = prod(Cs)
        self.dT = []
        for a in range(k):
            mats = list(Cs)
            mats[a] = -Ds[a]
            self.dT.append(prod(mats))
        self.d2T = [[None] * k for _ in range(k)]
        for a in range(k):
            for b in range(k):
                mats = list(Cs)
                if a == b:
                    mats[a] = -Es[a]
                else:
                    mats[a] = Ds[a]
                    mats[b] = Ds[b]
                self.d2T[a][b] = prod(mats)
        rates = np.asarray(rates, dtype=float)
        self.Tdot = sum(rates[a] * self.dT[a] for a in range(k))
        self.dTdot = [sum(rates[b] * self.d2T[a][b] for b in range(k)) for a in range(k)]
        self.Tddot0 = sum(rates[a] * rates[b] * self.d2T[a][b] for a in range(k) for b in range(k))


def skew(v) -> np.ndarray:
    """Cross-product matrix: skew(a) @ b == a × b."""
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def euler_rate_axes(angles):
    """Columns of ∂ω/∂α̇ (Eq. 38) for the 3-2-1 sequence, p components.

    Returns (e3, u2, u3) and their partials: du2/dα1, du3/dα1, du3/dα2.
    """
    a1 = angles[0]
    a2 = angles[1]
    c1, s1, c2, s2 = np.cos(a1), np.sin(a1), np.cos(a2), np.sin(a2)
    e3 = np.array([0.0, 0.0, 1.0])
    u2 = np.array([-s1, c1, 0.0])
    u3 = np.array([c1 * c2, s1 * c2, -s2])
    du2_1 = np.array([-c1, -s1, 0.0])
    du3_1 = np.array([-s1 * c2, c1 * c2, 0.0])
    du3_2 = np.array([-c1 * s2, -s1 * s2, -c2])
    return (e3, u2, u3), (du2_1, du3_1, du3_2)
