"""Springs (Eqs. 13, 49) and dampers (Eq. 70) at the top of each rod.

Q_{x_i} = -T_i, with the tether's compression law (docs/conventions.md §1):

* ``"linear"`` (the paper's): T = k x + c ẋ, V_s = ½ k x²;
* ``"slack"`` (tension only): T = k x + c ẋ where x > 0 and that is > 0,
  else 0; V_s = ½ k x² for x > 0, else 0.

The top spring of a chain without orbiter has no coordinate (nothing lies
beyond it): no force, no energy, tension 0.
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
        Q[j] = -tension(seg, model.compression, q[j], qd[j])
    return Q


def potential(model, q) -> float:
    return sum(0.5 * seg.stiffness * q[j] ** 2 for _, seg, j in _springs(model)
               if model.compression == "linear" or q[j] > 0.0)


def tensions(model, q, qd) -> np.ndarray:
    out = np.zeros(model.n_rods)
    for i, seg, j in _springs(model):
        out[i] = tension(seg, model.compression, q[j], qd[j])
    return out
