"""Inverse-square gravity (Eqs. 11, 12, 41-48).

Probe and orbiter are particles at their c.m.; each rod is two point masses
m_i/2 at (3 ∓ √3)/6 · y_i along it.  ∂V/∂q_j = μ m / R³ · Rᵀ ∂R/∂q_j with the
p-frame partials of Eqs. (43)-(48) (the frame angles φ do not change |R|).
Units: μ in m³/s², V in J, Q in N (or N m for angles).
"""

from __future__ import annotations

import numpy as np


def _points(model, kin):
    if model.probe is not None:
        yield model.probe.mass, kin.probe
    if model.orbiter is not None:
        yield model.orbiter.mass, kin.orbiter
    for seg, (p1, p2) in zip(model.segments, kin.rod_points):
        yield 0.5 * seg.mass, p1
        yield 0.5 * seg.mass, p2


def generalized_force(model, kin) -> np.ndarray:
    """-∂V/∂q for gravity (Eq. 41 and Eq. 46), length n."""
    Q = np.zeros(kin.n)
    for m, pt in _points(model, kin):
        R = pt.R
        r = np.sqrt(R @ R)  # Eq. (42)
        Q -= model.mu * m / r**3 * (R @ pt.partials_p())
    return Q


def potential(model, kin) -> float:
    """V of Eqs. (11) and (12), J."""
    return -sum(model.mu * m / np.sqrt(pt.R @ pt.R) for m, pt in _points(model, kin))
