"""The state layout, the one Python definition (docs/conventions.md §3).

    q = [R_p, φ1, φ2, α_p1, α_p2, α_p3,
         α_11, α_12, x_1, …, α_N1, α_N2, x_N,
         α_o1, α_o2, α_o3]           n = 9 + 3N,   y = [q, q̇] (length 2n)

Units: m for R_p and the stretches x_i, rad for every angle; their rates in
m/s and rad/s.  The Rust core holds the same layout (``rust/model/state.rs``;
``System.state_labels()`` gives its labels, and tests hold the two equal).
"""

from __future__ import annotations

from typing import Any, Mapping

from aerotether.errors import ModelError

__all__ = ["MAX_RODS", "IDX_R", "IDX_PHI", "IDX_AP", "coords", "rod_alpha", "rod_x",
           "orbiter_alpha", "state_labels", "state_units", "n_rods", "n_coords", "params_of"]

#: The most rods a tether may have (``aerotether._core.MAX_RODS`` is the
#: same number): the dense mass matrix takes (9 + 3N)² doubles, 72 MB at
#: N = 1000; an allocation much larger aborts the process.
MAX_RODS = 1000

IDX_R = 0  # R_p
IDX_PHI = (1, 2)  # φ1, φ2
IDX_AP = (3, 4, 5)  # α_p1, α_p2, α_p3


def coords(N: int) -> int:
    """n = 9 + 3N generalized coordinates for N rods."""
    return 9 + 3 * N


def rod_alpha(i: int) -> tuple[int, int]:
    """Indices of (α_i1, α_i2) for rod i (0-based)."""
    return (6 + 3 * i, 7 + 3 * i)


def rod_x(i: int) -> int:
    """Index of the spring stretch x_i of rod i (0-based)."""
    return 8 + 3 * i


def orbiter_alpha(N: int) -> tuple[int, int, int]:
    """Indices of (α_o1, α_o2, α_o3) for N rods."""
    base = 6 + 3 * N
    return (base, base + 1, base + 2)


def state_labels(N: int) -> list[str]:
    """The 2n state labels: q names, then the same with ``_dot``."""
    q = ["R_p", "phi1", "phi2", "alpha_p1", "alpha_p2", "alpha_p3"]
    for i in range(1, N + 1):
        q += [f"alpha_{i}_1", f"alpha_{i}_2", f"x_{i}"]
    q += ["alpha_o1", "alpha_o2", "alpha_o3"]
    return q + [f"{s}_dot" for s in q]


def state_units(N: int) -> list[str]:
    """SI units of each state entry."""
    q = ["m", "rad", "rad", "rad", "rad", "rad"] + ["rad", "rad", "m"] * N + ["rad"] * 3
    return q + [{"m": "m/s", "rad": "rad/s"}[u] for u in q]


def params_of(system_or_params: Any) -> Mapping[str, Any]:
    """The canonical parameter dict of a System (``.to_dict()`` / ``.params``)
    or the dict itself, to read: an :class:`aerotether.System`'s own dict is
    returned uncopied, so copy it (:func:`aerotether.model.checks.plain_copy`)
    before changing it or handing it on."""
    obj = system_or_params
    if isinstance(obj, Mapping):
        return obj
    view = getattr(obj, "_params_view", None)  # an aerotether.System: its own dict,
    if view is not None:  # uncopied (callers here only read it; results copy it)
        return view()
    for name in ("to_dict", "params"):
        attr = getattr(obj, name, None)
        if attr is None:
            continue
        value = attr() if callable(attr) else attr
        if isinstance(value, Mapping):
            return value
    raise ModelError(
        f"expected a canonical parameter dict or a System with .to_dict()/.params, "
        f"got {type(obj).__name__}"
    )


def n_rods(params: Mapping[str, Any]) -> int:
    """Number of rods N (``tether.segments``)."""
    try:
        return len(params["tether"]["segments"])
    except (KeyError, TypeError) as exc:  # pragma: no cover - defensive
        raise ModelError("params: missing tether.segments") from exc


def n_coords(params: Mapping[str, Any]) -> int:
    """Number of generalized coordinates n = 9 + 3N (docs/conventions.md §3)."""
    return coords(n_rods(params))
