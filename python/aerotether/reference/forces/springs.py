"""Linear springs (Eqs. 13, 49) and dampers (Eq. 70) at the top of each rod.

Q_{x_i} = -k_i x_i - c_i ẋ_i ;  V_s = ½ k_i x_i²;  tension k_i x_i + c_i ẋ_i (N).
"""

from __future__ import annotations

import numpy as np

from aerotether.reference import state


def generalized_force(model, q, qd) -> np.ndarray:
    Q = np.zeros(len(q))
    for i, seg in enumerate(model.segments):
        j = state.rod_x(i)
        Q[j] = -seg.stiffness * q[j] - seg.damping * qd[j]
    return Q


def potential(model, q) -> float:
    return sum(0.5 * seg.stiffness * q[state.rod_x(i)] ** 2 for i, seg in enumerate(model.segments))


def tensions(model, q, qd) -> np.ndarray:
    return np.array(
        [
            seg.stiffness * q[state.rod_x(i)] + seg.damping * qd[state.rod_x(i)]
            for i, seg in enumerate(model.segments)
        ]
    )
