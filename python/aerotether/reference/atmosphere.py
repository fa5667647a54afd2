"""Density of the atmosphere (docs/conventions.md §4, Section II with its sign restored, Eq. 61).

Exponential::

    ρ(r) = ρ_ref exp(-(r - R_planet - h_ref) / H)     kg/m^3, r in m

Table: rows (h_j, ρ_j), log-linear in between (layer j exponential with
1/H_j = ln(ρ_j/ρ_j+1)/(h_j+1 - h_j)); the bottom layer's law continues below
the first row, the top layer's above the last.

The rod-drag moments of either law are ``forces.drag.rod_moments``.
"""

from __future__ import annotations

import math

import numpy as np


def table_density(atm, h: float) -> float:
    rows, rho, k = atm.altitude, atm.density, atm.inv_scale_heights
    j = int(np.clip(np.searchsorted(rows, h, side="right") - 1, 0, rows.size - 2))
    return float(rho[j] * math.exp(-(h - rows[j]) * k[j]))


def density(model, r: float) -> float:
    atm = model.atmosphere
    if atm is None:
        return 0.0
    if hasattr(atm, "altitude"):
        return table_density(atm, r - model.radius)
    return atm.rho_ref * np.exp(-(r - model.radius - atm.h_ref) / atm.scale_height)
