"""Active rotation matrices and the 3-2-1 Euler sequence, vectorised over
time, and the relative angular velocity of a body from its Euler rates.

Conventions (docs/conventions.md §2)::

    Rz(a) = [[c, -s, 0], [s, c, 0], [0, 0, 1]]
    Ry(a) = [[c, 0, s], [0, 1, 0], [-s, 0, c]]
    Rx(a) = [[1, 0, 0], [0, c, -s], [0, s, c]]
    T = Rz(a1) Ry(a2) Rx(a3)      body components -> p components

An angle of shape (K,) gives matrices of shape (K, 3, 3).  Angles in rad,
rates in rad/s.
"""

from __future__ import annotations

import numpy as np

__all__ = ["rot_x", "rot_y", "rot_z", "euler_321", "euler_321_angles", "cross3"]


def _stack(rows):
    return np.stack([np.stack(r, axis=-1) for r in rows], axis=-2)


def rot_z(a):
    """``Rz(a) = [[c,-s,0],[s,c,0],[0,0,1]]``; a scalar or (K,) -> (..., 3, 3)."""
    a = np.asarray(a, dtype=float)
    c, s, o, z = np.cos(a), np.sin(a), np.ones_like(a), np.zeros_like(a)
    return _stack([[c, -s, z], [s, c, z], [z, z, o]])


def rot_y(a):
    """``Ry(a) = [[c,0,s],[0,1,0],[-s,0,c]]``."""
    a = np.asarray(a, dtype=float)
    c, s, o, z = np.cos(a), np.sin(a), np.ones_like(a), np.zeros_like(a)
    return _stack([[c, z, s], [z, o, z], [-s, z, c]])


def rot_x(a):
    """``Rx(a) = [[1,0,0],[0,c,-s],[0,s,c]]``."""
    a = np.asarray(a, dtype=float)
    c, s, o, z = np.cos(a), np.sin(a), np.ones_like(a), np.zeros_like(a)
    return _stack([[o, z, z], [z, c, -s], [z, s, c]])


def euler_321(a1, a2, a3=0.0):
    """``Rz(a1) Ry(a2) Rx(a3)`` (body -> outer frame)."""
    a1, a2, a3 = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (a1, a2, a3)))
    return rot_z(a1) @ rot_y(a2) @ rot_x(a3)


def euler_321_angles(T):
    """Inverse of :func:`euler_321`: ``(a1, a2, a3)`` with ``a2 ∈ [-π/2, π/2]``,
    ``a1, a3 ∈ (-π, π]``.  ``T`` has shape (..., 3, 3)."""
    T = np.asarray(T, dtype=float)
    a1 = np.arctan2(T[..., 1, 0], T[..., 0, 0])
    a2 = np.arctan2(-T[..., 2, 0], np.hypot(T[..., 0, 0], T[..., 1, 0]))
    a3 = np.arctan2(T[..., 2, 1], T[..., 2, 2])
    return a1, a2, a3


def _mv(M, v):
    """Batched matrix-vector product (K,3,3) x (K,3) -> (K,3)."""
    return np.einsum("...ij,...j->...i", M, v)


def cross3(a, b):
    """``a × b`` over the last axis ((3,) or (..., 3)): the operations of
    ``np.cross`` (so the same bits) without its per-call overhead, which is
    most of the cost on single vectors."""
    a, b = np.asarray(a), np.asarray(b)
    if a.shape == b.shape == (3,) and a.dtype == b.dtype == np.float64:
        # one pair of vectors (initial states: a dozen per sweep member):
        # the same products and differences in Python floats, 10x cheaper
        a1, a2, a3 = a.tolist()
        b1, b2, b3 = b.tolist()
        return np.array([a2 * b3 - a3 * b2, a3 * b1 - a1 * b3, a1 * b2 - a2 * b1])
    x = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
    y = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
    z = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return np.stack([x, y, z], axis=-1)


def _omega_rel(a1, a2, d1, d2, d3=None):
    """Angular velocity of a 3-2-1 body relative to p, p components (K,3)."""
    c1, s1, c2, s2 = np.cos(a1), np.sin(a1), np.cos(a2), np.sin(a2)
    z = np.zeros_like(a1)
    w = np.stack([z, z, d1], axis=-1)
    w = w + d2[:, None] * np.stack([-s1, c1, z], axis=-1)
    if d3 is not None:
        w = w + d3[:, None] * np.stack([c1 * c2, s1 * c2, -s2], axis=-1)
    return w
