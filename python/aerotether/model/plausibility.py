"""Plausibility of valid parameters: warnings (not errors, so toy models
stay allowed) for values no real planet, atmosphere, body or tether has,
which are most often a unit slip (a radius in km, a diameter in mm)."""

from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np

__all__ = ["implausible", "warn_implausible", "segment_modulus"]

#: Newton's constant (m^3 kg^-1 s^-2), CODATA 2018
_G = 6.67430e-11


def warn_implausible(params: Mapping[str, Any]) -> None:
    """A PlausibilityWarning (at the user's line) for each of :func:`implausible`."""
    from aerotether.errors import warn_plausibility

    for msg in implausible(params):
        warn_plausibility(msg)


def _tether_implausible(segments) -> str | None:
    """The first segment whose material density is no material's, else the
    first whose Young's modulus is stiffer than any (see :func:`implausible`);
    one line for the tether (a uniform tether repeats a slip in every rod).
    With a diameter or length in doubt the modulus is too, so it is not named
    on top of a density."""
    for i, seg in enumerate(segments):
        d, span = float(seg["diameter"]), float(seg["length"]) + float(seg["unstretched"])
        if d > 0.0:
            volume = math.pi * d * d / 4.0 * span  # underflows to 0 for d ~ 1e-170 m
            rho = float(seg["mass"]) / volume if volume > 0.0 else math.inf
            if not 1.0 <= rho <= 3e5:  # unit slips, not toy tethers (1e5 in tests)
                return (f"tether.segments[{i}]: {float(seg['mass']):.6g} kg over {span:.6g} m "
                        f"of diameter {d:.6g} m is a material density of {rho:.3g} kg/m^3, "
                        "no tether material's (Dyneema 970, carbon fibre 1,800, steel "
                        "7,850, osmium 22,600); the length and diameter are in m (Mars: "
                        "7016.7 and 1.472e-3)")
    for i, seg in enumerate(segments):
        modulus = segment_modulus(seg)
        if modulus > 2e12:
            k, d = float(seg["stiffness"]), float(seg["diameter"])
            span = float(seg["length"]) + float(seg["unstretched"])
            return (f"tether.segments[{i}].stiffness: {k:.6g} N/m over {span:.6g} m of "
                    f"diameter {d:.6g} m is a Young's modulus E = k L / A of "
                    f"{modulus:.3g} Pa, stiffer than any material (carbon fibre 230e9, "
                    "carbon nanotubes ~1e12); stiffness is the spring constant E A / L in "
                    "N/m (Mars: 55.8), not the modulus ([tether.uniform] takes "
                    "youngs_modulus)")
    return None


def segment_modulus(seg: Mapping[str, Any]) -> float:
    """The Young's modulus E = k L / A (Pa) that a canonical segment's
    stiffness, rod + spring length L = length + unstretched and diameter
    imply (A = pi d^2 / 4; the inverse of :func:`uniform_tether`'s
    k = E A / L); 0 without a cross-section."""
    d = float(seg["diameter"])
    area = math.pi * d * d / 4.0
    span = float(seg["length"]) + float(seg["unstretched"])
    return float(seg["stiffness"]) * span / area if area > 0.0 else 0.0


def implausible(params: Mapping[str, Any]) -> list[str]:
    """Messages for valid canonical ``params`` that no real system has,
    each naming its field: a planet whose mean density 3 mu / (4 pi G R^3)
    is outside 100..30,000 kg/m^3 (Saturn 687, Earth 5,514: a radius in km
    gives 1e12); a scale height outside 1e-4..0.1 planet radii (Mars 3.3e-3,
    Titan 1.6e-2: one in km gives 1e-6); principal moments of inertia that
    break I1 + I2 >= I3, which every rigid body satisfies; a tether whose
    mass, length and diameter give a material density outside 1..3e5
    kg/m^3 (Dyneema 970, carbon fibre 1,800, steel 7,850, osmium 22,600; a
    diameter in mm read as m divides it by 1e6, one in µm read as mm
    multiplies it by 1e6, a length in km multiplies it by 1e3); a segment
    whose stiffness, length and diameter give a Young's modulus k L / A
    above 2e12 Pa (carbon nanotubes ~1e12: a modulus typed as the stiffness
    gives ~1e21);
    a body whose ballistic coefficient m / (sum c_D A) is
    outside 0.01..1e6 kg/m^2 (the Mars probe's is 10, a ballute's ~1: an area
    in mm^2 gives 1e-3)."""
    out = []
    planet = params["planet"]
    mu, radius = float(planet["mu"]), float(planet["radius"])
    try:  # (a radius of 1e-110 m or 1e200 m over- or underflows its cube)
        mean_density = 3.0 * mu / (4.0 * math.pi * _G * radius**3)
    except (ZeroDivisionError, OverflowError):
        mean_density = math.inf if radius < 1.0 else 0.0
    if not 100.0 <= mean_density <= 3e4:
        out.append(f"planet: mu = {mu:.6g} m^3/s^2 and radius = {radius:.6g} m give a mean "
                   f"density of {mean_density:.3g} kg/m^3, no planet's (700 to 5,500); radius "
                   "is in m (Mars: 3.397e6) and mu in m^3/s^2 (Mars: 4.2828e13)")
    atm = params.get("atmosphere")
    if atm and atm.get("kind", "exponential") == "exponential":
        h = float(atm["scale_height"])
        if not 1e-4 <= h / radius <= 0.1:
            out.append(f"atmosphere.scale_height: {h:.6g} m is {h / radius:.2g} of the planet "
                       "radius, no atmosphere's (1e-3 to 2e-2); give it in m (Mars: 11.1e3)")
    bodies = [b for b in ("probe", "orbiter") if b in params]  # a free end has none
    for body in bodies:
        moments = np.linalg.eigvalsh(np.asarray(params[body]["inertia"], dtype=float))
        lo2, hi = moments[0] + moments[1], moments[2]
        if lo2 < hi * (1.0 - 1e-9):
            out.append(f"{body}.inertia: principal moments {', '.join(f'{m:.6g}' for m in moments)}"
                       f" kg m^2 break I1 + I2 >= I3 ({lo2:.6g} < {hi:.6g}), which every rigid "
                       "body satisfies; check the entries and their units (kg m^2)")
    tether = _tether_implausible(params["tether"]["segments"])
    if tether:
        out.append(tether)
    for body in bodies:
        b = params[body]
        drag = sum(float(b[k]["cd"]) * float(b[k]["area"]) for k in ("sphere", "plate")
                   if b.get(k) and "cd" in b[k])
        beta = float(b["mass"]) / drag if drag > 0.0 else math.nan
        if drag > 0.0 and not 0.01 <= beta <= 1e6:
            out.append(f"{body}: mass {float(b['mass']):.6g} kg over c_D A = {drag:.6g} m^2 is a "
                       f"ballistic coefficient of {beta:.3g} kg/m^2, no vehicle's (a ballute "
                       "~1, the Mars probe 10, a capsule ~100); areas are in m^2")
    return out
