"""Linear springs (Eqs. 13, 49) and dampers (Eq. 70) at the top of each rod.

Q_{x_i} = -k_i x_i - c_i ẋ_i ;  V_s = ½ k_i x_i²;  tension k_i x_i + c_i ẋ_i (N).
The top spring of a chain without orbiter has no coordinate (nothing lies
beyond it): no force, no energy, tension 0.
"""

from __future__ import annotations

import numpy as np

from aerotether.reference import state


def _springs(model):
    """(segment, index of x_i) of every spring with a coordinate."""
    lay = getattr(model, "layout", None) or state.Layout(model.n_rods)
    for i, seg in enumerate(model.segments):
        j = lay.rod_x(i)
        if j is not None:
            yield i, seg, j


def generalized_force(model, q, qd) -> np.ndarray:
    Q = np.zeros(len(q))
    for _, seg, j in _springs(model):
        Q[j] = -seg.stiffness * q[j] - seg.damping * qd[j]
    return Q


def potential(model, q) -> float:
    return sum(0.5 * seg.stiffness * q[j] ** 2 for _, seg, j in _springs(model))


def tensions(model, q, qd) -> np.ndarray:
    out = np.zeros(model.n_rods)
    for i, seg, j in _springs(model):
        out[i] = seg.stiffness * q[j] + seg.damping * qd[j]
    return out
