"""Exponential atmosphere (docs/conventions.md §4, Section II with its sign restored, Eq. 61).

    ρ(r) = ρ_ref exp(-(r - R_planet - h_ref) / H)     kg/m^3, r in m
"""

from __future__ import annotations

import numpy as np


def density(model, r: float) -> float:
    atm = model.atmosphere
    if atm is None:
        return 0.0
    return atm.rho_ref * np.exp(-(r - model.radius - atm.h_ref) / atm.scale_height)
