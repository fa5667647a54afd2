"""A chain's state in inertial terms and back, for any layout, and the two
halves of a chain cut at one spring.

Models
    The chain of docs/conventions.md §2 (probe c.m., rod bases B_i, rod axes
    b_i, orbiter c.m.), for every layout of docs/conventions.md §3: with
    both end bodies, or with a free end (``tether.free_end``).

Frames
    Everything here is in **inertial components** (frame e). The
    generalized state is relative to the p frame of the chain's first
    point: the probe's c.m., or without a probe the free foot B_1.

Cut
    Cutting spring i (0-based segment index, the spring at the top of rod
    i + 1) leaves two chains, each with one free end: the *lower* half, the
    probe with rods 1..i + 1 (``free_end = "orbiter"``; rod i + 1's spring is
    the broken one and no longer has a coordinate), and the *upper* half,
    rods i + 2..N with the orbiter (``free_end = "probe"``; its foot is
    B_{i+2}, the top of the broken spring). Positions and velocities of
    every material point carry over unchanged; the broken spring's stretch
    and its energy ½ k x² leave the model.

Units
    SI: m, m/s, rad/s.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from aerotether.errors import ModelError
from aerotether.geometry.initial import state_from_cartesian
from aerotether.geometry.kinematics import kinematics
from aerotether.model.checks import plain_copy
from aerotether.model.layout import layout_of, params_of

__all__ = [
    "EndState",
    "InertialChain",
    "chain_state",
    "inertial_chain",
    "split_chain",
    "split_params",
]


@dataclass(frozen=True)
class EndState:
    """An end body in inertial terms: c.m. ``r`` (m), ``v`` (m/s), the
    body -> inertial matrix ``dcm`` (3, 3) and the angular velocity
    ``omega`` (rad/s, inertial components)."""

    r: np.ndarray
    v: np.ndarray
    dcm: np.ndarray
    omega: np.ndarray


@dataclass(frozen=True)
class InertialChain:
    """One state of a chain in inertial components (m, m/s, rad/s).

    Attributes
    ----------
    free_end : "none", "probe" or "orbiter" (docs/conventions.md §3).
    probe, orbiter : :class:`EndState`, or None for the free end.
    points_r, points_v : (N + 1, 3): the chain points B_1 .. B_N (rod
        bases; B_1 is the tether's foot) and B_{N+1}, the top of spring N,
        or without an orbiter the free tip B_N + y_N b_N of rod N.
    axes, axes_rate : (N, 3): the unit rod axes b_i (probe -> orbiter) and
        their inertial time derivatives ḃ_i (perpendicular to b_i).
    stretch, stretch_rate : (N,): x_i (m), ẋ_i (m/s); 0 where a spring has
        no coordinate (the top one without an orbiter).
    """

    free_end: str
    probe: EndState | None
    orbiter: EndState | None
    points_r: np.ndarray
    points_v: np.ndarray
    axes: np.ndarray
    axes_rate: np.ndarray
    stretch: np.ndarray
    stretch_rate: np.ndarray

    @property
    def n_rods(self) -> int:
        return int(self.axes.shape[0])


def inertial_chain(system_or_params: Any, y, t: float = 0.0) -> InertialChain:
    """The inertial positions, velocities and attitudes of one state ``y``
    (2n,) at time ``t`` (s): every end body present, every rod axis and its
    rate, every chain point (:class:`InertialChain`)."""
    params = params_of(system_or_params)
    y = np.asarray(y, dtype=float)
    if y.ndim != 1:
        raise ModelError(f"inertial_chain: expected one state of shape (2n,), got {y.shape}")
    k = kinematics(params, y, t)
    lay = layout_of(params)

    def end(r, v, dcm, omega):
        return None if r is None else EndState(r, v, dcm, omega)

    axes = k.rod_axis.reshape(-1, 3)
    omega_rods = k.rod_omega.reshape(-1, 3)
    return InertialChain(
        free_end=lay.free_end,
        probe=end(k.probe_r, k.probe_v, k.probe_dcm, k.probe_omega),
        orbiter=end(k.orbiter_r, k.orbiter_v, k.orbiter_dcm, k.orbiter_omega),
        points_r=np.vstack([k.rod_base_r.reshape(-1, 3), k.tether_top_r[None]]),
        points_v=np.vstack([k.rod_base_v.reshape(-1, 3), k.tether_top_v[None]]),
        axes=axes,
        axes_rate=np.cross(omega_rods, axes),
        stretch=np.asarray(k.stretch, dtype=float).reshape(-1),
        stretch_rate=np.asarray(k.stretch_rate, dtype=float).reshape(-1),
    )


def chain_state(system_or_params: Any, chain: InertialChain, t: float = 0.0,
                like=None) -> np.ndarray:
    """The generalized state y (2n,) of ``system_or_params``'s layout from
    the inertial ``chain`` (the inverse of :func:`inertial_chain`).

    The p frame is that of the chain's first point (the probe's c.m., or
    the free foot ``points_r[0]``); angles and rates are relative to it.
    Stretches are taken from ``chain.stretch`` as they are (differences of
    positions ~4e6 m from the planet centre would lose ~1e-9 m). The
    chain's free end and rod count must match the System's; the positions
    are not checked for consistency with the rod lengths. ``like``: a state
    whose angle branches to follow (:func:`state_from_cartesian`).
    """
    params = params_of(system_or_params)
    lay = layout_of(params)
    if chain.free_end != lay.free_end or chain.n_rods != lay.n_rods:
        raise ModelError(
            f"chain_state: the chain has {chain.n_rods} rods and free_end = "
            f"{chain.free_end!r}, the model {lay.n_rods} rods and free_end = {lay.free_end!r}")
    cart: dict[str, Any] = {
        "tether_foot_r": chain.points_r[0], "tether_foot_v": chain.points_v[0],
        "rod_base_r": chain.points_r[:-1], "rod_base_v": chain.points_v[:-1],
        "tether_top_r": chain.points_r[-1], "tether_top_v": chain.points_v[-1],
        "rod_axis": chain.axes,
        # a rod's angular velocity across its axis: b × ḃ (the axial part is no motion)
        "rod_omega": np.cross(chain.axes, chain.axes_rate),
        "stretch": chain.stretch, "stretch_rate": chain.stretch_rate,
    }
    for name, body in (("probe", chain.probe), ("orbiter", chain.orbiter)):
        if body is not None:
            cart.update({f"{name}_r": body.r, f"{name}_v": body.v, f"{name}_dcm": body.dcm,
                         f"{name}_omega": body.omega})
    return state_from_cartesian(params, cart, like=like)


def _check_cut(params, i: int) -> None:
    lay = layout_of(params)
    if lay.free_end != "none":
        raise ModelError(f"split: the chain already has a free end ({lay.free_end!r}); "
                         "cut a chain with both end bodies")
    if not (isinstance(i, (int, np.integer)) and 0 <= i < lay.n_rods):
        raise ModelError(f"split: spring index {i!r} out of range; give 0 .. {lay.n_rods - 1} "
                         "(0-based segment index: the spring at the top of rod i + 1)")


def split_params(system_or_params: Any, i: int) -> tuple[dict, dict]:
    """The canonical dicts of the two halves after cutting spring ``i``
    (0-based segment index) of a chain with both end bodies: ``(lower,
    upper)``, lower = the probe and segments 0..i (``free_end =
    "orbiter"``), upper = segments i + 1..N - 1 and the orbiter
    (``free_end = "probe"``; no segments when i = N - 1: a lone orbiter)."""
    params = params_of(system_or_params)
    _check_cut(params, i)
    segs = params["tether"]["segments"]
    lower, upper = plain_copy(params), plain_copy(params)
    del lower["orbiter"], upper["probe"]
    lower["tether"]["segments"] = plain_copy(segs[: i + 1])
    lower["tether"]["free_end"] = "orbiter"
    upper["tether"]["segments"] = plain_copy(segs[i + 1 :])
    upper["tether"]["free_end"] = "probe"
    return lower, upper


def split_chain(system_or_params: Any, chain: InertialChain,
                i: int) -> tuple[InertialChain, InertialChain]:
    """The two halves of ``chain`` (a chain with both end bodies of
    ``system_or_params``) cut at spring ``i``: ``(lower, upper)`` for the
    models of :func:`split_params`. The lower half's top is the tip
    B_{i+1} + y_{i+1} b_{i+1} of the cut rod, the upper half's foot the top
    of the broken spring; the broken spring's stretch is dropped."""
    params = params_of(system_or_params)
    _check_cut(params, i)
    y_i = float(params["tether"]["segments"][i]["length"])
    tip_r = chain.points_r[i] + y_i * chain.axes[i]
    tip_v = chain.points_v[i] + y_i * chain.axes_rate[i]
    x_low, xd_low = chain.stretch[: i + 1].copy(), chain.stretch_rate[: i + 1].copy()
    x_low[i] = xd_low[i] = 0.0
    lower = InertialChain(
        free_end="orbiter", probe=chain.probe, orbiter=None,
        points_r=np.vstack([chain.points_r[: i + 1], tip_r[None]]),
        points_v=np.vstack([chain.points_v[: i + 1], tip_v[None]]),
        axes=chain.axes[: i + 1].copy(), axes_rate=chain.axes_rate[: i + 1].copy(),
        stretch=x_low, stretch_rate=xd_low)
    upper = InertialChain(
        free_end="probe", probe=None, orbiter=chain.orbiter,
        points_r=chain.points_r[i + 1 :].copy(), points_v=chain.points_v[i + 1 :].copy(),
        axes=chain.axes[i + 1 :].copy(), axes_rate=chain.axes_rate[i + 1 :].copy(),
        stretch=chain.stretch[i + 1 :].copy(), stretch_rate=chain.stretch_rate[i + 1 :].copy())
    return lower, upper
