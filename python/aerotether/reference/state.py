"""The state layout (SPEC §3), one definition for the reference.

    q = [R_p, φ1, φ2, α_p1, α_p2, α_p3,
         α_11, α_12, x_1, …, α_N1, α_N2, x_N,
         α_o1, α_o2, α_o3]           n = 9 + 3N,   y = [q, q̇]
"""

from __future__ import annotations

IDX_R = 0
IDX_PHI = (1, 2)
IDX_AP = (3, 4, 5)


def n_coords(n_rods: int) -> int:
    return 9 + 3 * n_rods


def rod_alpha(i: int) -> tuple[int, int]:
    """Indices of (α_i1, α_i2) for rod i (0-based)."""
    return (6 + 3 * i, 7 + 3 * i)


def rod_x(i: int) -> int:
    """Index of the spring stretch x_i of rod i (0-based)."""
    return 8 + 3 * i


def orbiter_alpha(n_rods: int) -> tuple[int, int, int]:
    base = 6 + 3 * n_rods
    return (base, base + 1, base + 2)


def labels(n_rods: int) -> list[str]:
    q = ["R_p", "phi1", "phi2", "alpha_p1", "alpha_p2", "alpha_p3"]
    for i in range(1, n_rods + 1):
        q += [f"alpha_{i}_1", f"alpha_{i}_2", f"x_{i}"]
    q += ["alpha_o1", "alpha_o2", "alpha_o3"]
    return q + [name + "_dot" for name in q]
