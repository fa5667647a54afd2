"""The state layout (docs/conventions.md §3), shared with the rest of the
package: one Python definition, in :mod:`aerotether.model.layout`.

    q = [R_p, φ1, φ2, α_p1, α_p2, α_p3,
         α_11, α_12, x_1, …, α_N1, α_N2, x_N,
         α_o1, α_o2, α_o3]           n = 9 + 3N,   y = [q, q̇]

and, for a chain with a free end, the layouts of :class:`Layout`
(``free_end = "probe"``: no probe block, q[0] = R_f; ``"orbiter"``: no
orbiter block, no x_N).
"""

from __future__ import annotations

from aerotether.model.layout import IDX_AP, IDX_PHI, IDX_R, Layout, orbiter_alpha, rod_alpha, rod_x
from aerotether.model.layout import coords as n_coords
from aerotether.model.layout import state_labels as labels

__all__ = ["IDX_R", "IDX_PHI", "IDX_AP", "Layout", "n_coords", "rod_alpha", "rod_x",
           "orbiter_alpha", "labels"]
