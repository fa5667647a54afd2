"""Springs (Eqs. 13, 49) and dampers (Eq. 70) at the top of each rod.

Q_{x_i} = -T_i, with the tether's compression law (docs/conventions.md §1):

* ``"linear"`` (the paper's): T = k x + c ẋ, V_s = ½ k x²;
* ``"slack"`` (tension only): T = k x + c ẋ where x > 0 and that is > 0,
  else 0; V_s = ½ k x² for x > 0, else 0.
"""

from __future__ import annotations

import numpy as np

from aerotether.reference import state


def tension(seg, law: str, x: float, xd: float) -> float:
    """One segment's tension (N) under ``law``."""
    t = seg.stiffness * x + seg.damping * xd
    if law == "slack" and not (x > 0.0 and t > 0.0):
        return 0.0
    return t


def generalized_force(model, q, qd) -> np.ndarray:
    Q = np.zeros(len(q))
    for i, seg in enumerate(model.segments):
        j = state.rod_x(i)
        Q[j] = -tension(seg, model.compression, q[j], qd[j])
    return Q


def potential(model, q) -> float:
    total = 0.0
    for i, seg in enumerate(model.segments):
        x = q[state.rod_x(i)]
        if model.compression == "linear" or x > 0.0:
            total += 0.5 * seg.stiffness * x**2
    return total


def tensions(model, q, qd) -> np.ndarray:
    return np.array([tension(seg, model.compression, q[state.rod_x(i)], qd[state.rod_x(i)])
                     for i, seg in enumerate(model.segments)])
