"""Two-body (Kepler) tools: osculating elements and states on a conic.

Frame: the planet-centred inertial frame e (e3 along the spin axis, so the
inclination is measured from the planet's equator).  Units: SI — m, m/s,
m³/s² for ``mu``, J/kg for the specific energy, radians for every angle.

Conventions (used both ways, so that elements -> state -> elements is a
round trip for every orbit):

* ``a = -mu / (2 ε)``: positive for ellipses, **negative** for hyperbolas,
  ``inf`` for a parabola (ε = 0).
* ``p = h² / mu`` (semi-latus rectum), ``r_periapsis = p / (1 + e)``,
  ``r_apoapsis = p / (1 - e)`` for e < 1 and ``inf`` otherwise.
* ``i ∈ [0, π]``.  The node vector is ``n = e3 × h``.  When the orbit is
  equatorial (``|n| < tol |h|``), ``raan = 0`` and the reference direction
  for ω is e1 (so ω is the longitude of periapsis, measured about h).
* When the orbit is circular (``e < tol``), ``argp = 0`` and ``nu`` is the
  argument of latitude (true longitude if also equatorial).
* Angles: ``raan, argp ∈ [0, 2π)``, ``nu ∈ (-π, π]`` (negative = inbound,
  before periapsis).
* ``tol`` defaults to 1e-11.

Position from elements: ``r = R3(Ω) R1(i) R3(ω) · r_pf`` with the perifocal
``r_pf = r (cos ν, sin ν, 0)``, ``v_pf = sqrt(mu/p) (-sin ν, e + cos ν, 0)``.

Arrays: ``r``, ``v`` are (3,) or (3, K) (time on the last axis); elements
are scalars or (K,).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields, replace
from typing import Any, ClassVar, Mapping

import math

import numpy as np

from aerotether.errors import ModelError
from aerotether.geometry.rotations import cross3
from aerotether.model.checks import _number
from aerotether.model.records import Record

#: The largest orbit length (m) and speed (m/s) accepted: beyond 1e100 m the
#: squares in the conic overflow double precision; a Newtonian conic
#: faster than light is no orbit.
LENGTH_MAX = 1e100
SPEED_OF_LIGHT = 299_792_458.0

__all__ = [
    "Elements",
    "Orbit",
    "elements",
    "eccentricity_inclination",
    "state_from_elements",
    "state_at_radius",
    "true_anomaly_at_radius",
    "perifocal_matrix",
    "time_since_periapsis",
]

_TOL = 1e-11


@dataclass(frozen=True, repr=False)
class Elements(Record):
    """Osculating two-body elements (scalars or (K,) arrays). Units: m, rad, J/kg.

    a : semi-major axis (m), negative for hyperbolas.
    e : eccentricity (1).  i : inclination (rad).  raan : Ω (rad).  argp : ω (rad).
    nu : true anomaly ν (rad).
    energy : specific orbital energy v²/2 - mu/r (J/kg).
    p : semi-latus rectum (m).  h : specific angular momentum magnitude (m²/s).
    r_periapsis, r_apoapsis : m (apoapsis inf when e >= 1).

    Reads as a dict too (``el["e"]``; :class:`aerotether.model.records.Record`).
    """

    UNITS: ClassVar[dict[str, str]] = {
        "a": "m", "e": "1", "i": "rad", "raan": "rad", "argp": "rad", "nu": "rad",
        "energy": "J/kg", "p": "m", "h": "m^2/s", "r_periapsis": "m", "r_apoapsis": "m"}

    a: Any
    e: Any
    i: Any
    raan: Any
    argp: Any
    nu: Any
    energy: Any
    p: Any
    h: Any
    r_periapsis: Any
    r_apoapsis: Any

    def as_dict(self) -> dict:
        """The elements by name (m, rad, J/kg), as a plain dict."""
        return {f.name: getattr(self, f.name) for f in fields(self)}


def _angle_about(ref, vec, axis):
    """Angle from ``ref`` to ``vec`` measured positively about unit ``axis``."""
    return np.arctan2(np.einsum("i...,i...->...", np.cross(ref, vec, axis=0), axis),
                      np.einsum("i...,i...->...", ref, vec))


def _unit(v):
    return v / np.linalg.norm(v, axis=0)


def _shape_and_plane(r, v, mu: float, tol: float):
    """The part of :func:`elements` that gives e and i: (r, v) as (3, K),
    single, |r|, |v|², h, |h|, e vector, e, i."""
    r = np.asarray(r, dtype=float)
    v = np.asarray(v, dtype=float)
    single = r.ndim == 1
    if single:
        r, v = r[:, None], v[:, None]
    if r.shape[0] != 3 or r.shape != v.shape:
        raise ModelError(f"elements: r and v must both be (3,) or (3, K); got {r.shape}, {v.shape}")
    rn = np.sqrt(np.einsum("ij,ij->j", r, r))
    vn2 = np.einsum("ij,ij->j", v, v)
    hv = cross3(r.T, v.T).T  # (3, K)
    hn = np.sqrt(np.einsum("ij,ij->j", hv, hv))
    if np.any(hn <= tol * rn * np.sqrt(vn2)):
        raise ModelError("elements: zero angular momentum (radial trajectory); plane undefined")
    evec = cross3(v.T, hv.T).T / mu - r / rn
    e = np.sqrt(np.einsum("ij,ij->j", evec, evec))
    i = np.arccos(np.clip(hv[2] / hn, -1.0, 1.0))
    return r, v, single, rn, vn2, hv, hn, evec, e, i


def eccentricity_inclination(r, v, mu: float, tol: float = _TOL):
    """``(e, i)`` of :func:`elements` (the same values) without the other
    elements: floats for (3,) input, (K,) arrays for (3, K)."""
    *_, single, _rn, _vn2, _hv, _hn, _evec, e, i = _shape_and_plane(r, v, mu, tol)
    return (float(e[0]), float(i[0])) if single else (e, i)


def time_since_periapsis(r, v, mu: float) -> float:
    """Time (s) since the osculating conic of (r, v) passed periapsis:
    negative on the way in (minus the time still to go), from Kepler's
    equation (ellipse: M = E - e sin E; hyperbola: M = e sinh F - F;
    near-parabola: Barker's equation), mean motion sqrt(mu / |a|^3).
    ``r`` (m), ``v`` (m/s) of shape (3,)."""
    el = elements(np.asarray(r, dtype=float), np.asarray(v, dtype=float), mu)
    e, p = float(el.e), float(el.p)
    # the true anomaly in (-pi, pi]: negative on the way in (none on a circle)
    nu = float(el.nu) if e > 1e-12 else 0.0
    if abs(e - 1.0) < 1e-6:  # Barker: t = sqrt(p^3/mu)/2 (D + D^3/3), D = tan(nu/2)
        d = math.tan(nu / 2.0)
        return math.sqrt(p**3 / mu) / 2.0 * (d + d**3 / 3.0)
    a = p / (1.0 - e * e)
    n = math.sqrt(mu / abs(a) ** 3)
    if e < 1.0:
        big_e = 2.0 * math.atan(math.sqrt((1.0 - e) / (1.0 + e)) * math.tan(nu / 2.0))
        return (big_e - e * math.sin(big_e)) / n
    big_f = 2.0 * math.atanh(math.sqrt((e - 1.0) / (e + 1.0)) * math.tan(nu / 2.0))
    return (e * math.sinh(big_f) - big_f) / n


def elements(r, v, mu: float, tol: float = _TOL) -> Elements:
    """Osculating elements from position ``r`` (m) and velocity ``v`` (m/s).

    Works for ellipses, hyperbolas, circular and equatorial orbits (see the
    module conventions).  Radial trajectories (h = 0) have undefined plane
    angles and raise :class:`ModelError`.
    """
    r, v, single, rn, vn2, hv, hn, evec, e, i = _shape_and_plane(r, v, mu, tol)
    hhat = hv / hn
    energy = 0.5 * vn2 - mu / rn
    p = hn**2 / mu
    with np.errstate(divide="ignore"):
        a = np.where(energy != 0.0, -mu / (2.0 * energy), np.inf)

    nvec = np.stack([-hv[1], hv[0], np.zeros_like(hn)])  # e3 × h
    nn = np.linalg.norm(nvec, axis=0)
    equatorial = nn < tol * hn
    ex = np.array([1.0, 0.0, 0.0])[:, None] * np.ones_like(hn)
    nhat = np.where(equatorial, ex, nvec / np.where(equatorial, 1.0, nn))
    raan = np.where(equatorial, 0.0, np.mod(np.arctan2(nvec[1], nvec[0]), 2 * np.pi))

    circular = e < tol
    ehat = np.where(circular, nhat, evec / np.where(circular, 1.0, e))
    argp = np.where(circular, 0.0, np.mod(_angle_about(nhat, ehat, hhat), 2 * np.pi))
    argp = np.where(argp >= 2 * np.pi, 0.0, argp)
    nu = _angle_about(ehat, r, hhat)

    rp = p / (1.0 + e)
    with np.errstate(divide="ignore"):
        ra = np.where(e < 1.0, p / np.where(e < 1.0, 1.0 - e, 1.0), np.inf)

    vals = dict(a=a, e=e, i=i, raan=raan, argp=argp, nu=nu, energy=energy, p=p, h=hn,
                r_periapsis=rp, r_apoapsis=ra)
    if single:
        vals = {k: float(val[0]) for k, val in vals.items()}
    return Elements(**vals)


def perifocal_matrix(i, raan, argp):
    """``R3(Ω) R1(i) R3(ω)``: perifocal (periapsis, ⊥ in plane, h) -> inertial.
    Scalars -> (3, 3); (K,) arrays -> (3, 3, K)."""
    i, raan, argp = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in (i, raan, argp)))
    cO, sO, ci, si, cw, sw = (np.cos(raan), np.sin(raan), np.cos(i), np.sin(i),
                              np.cos(argp), np.sin(argp))
    return np.array([
        [cO * cw - sO * sw * ci, -cO * sw - sO * cw * ci, sO * si],
        [sO * cw + cO * sw * ci, -sO * sw + cO * cw * ci, -cO * si],
        [sw * si, cw * si, ci],
    ])


def state_from_elements(p, e, i, raan, argp, nu, mu: float):
    """Position (m) and velocity (m/s) from elements, using the semi-latus
    rectum ``p`` (m), valid for every conic.  Scalars -> (3,); arrays -> (3, K)."""
    p, e, nu = (np.asarray(x, dtype=float) for x in (p, e, nu))
    r = p / (1.0 + e * np.cos(nu))
    if np.any(r <= 0):
        raise ModelError("state_from_elements: true anomaly beyond the hyperbola's asymptote")
    sq = np.sqrt(mu / p)
    z = np.zeros_like(r * nu)
    r_pf = np.array([r * np.cos(nu), r * np.sin(nu), z])
    v_pf = np.array([-sq * np.sin(nu) + z, sq * (e + np.cos(nu)) + z, z])
    Q = perifocal_matrix(i, raan, argp)
    return np.einsum("ij...,j...->i...", Q, r_pf), np.einsum("ij...,j...->i...", Q, v_pf)


def true_anomaly_at_radius(p: float, e: float, radius: float, inbound: bool = True) -> float:
    """True anomaly (rad) where the conic (p, e) reaches ``radius`` (m);
    negative when ``inbound`` (before periapsis).  A circular orbit
    (e = 0, ``r_apoapsis == r_periapsis``) has ν = 0 at its own radius: the
    point at ``arg_periapsis`` from the node."""
    if e < _TOL:
        if abs(radius / p - 1.0) > 1e-12:
            raise ModelError(f"radius {radius:.6g} m is not on the circular orbit of radius {p:.6g} m")
        return 0.0  # circular: placed at the reference direction (argp from the node)
    rp = p / (1 + e)
    if radius < rp * (1 - 1e-14):
        raise ModelError(f"radius {radius:.6g} m is below the periapsis radius {rp:.6g} m")
    if e < 1 and radius > p / (1 - e) * (1 + 1e-14):
        raise ModelError(f"radius {radius:.6g} m is above the apoapsis radius {p / (1 - e):.6g} m")
    c = np.clip((p / radius - 1.0) / e, -1.0, 1.0)
    nu = float(np.arccos(c))
    return -nu if inbound else nu


_ORBIT_FIX = {
    "kind": '"hyperbolic" (give v_inf) or "elliptic" (give a or r_apoapsis)',
    "r_periapsis": "the periapsis radius in m from the planet centre (not an altitude, not km)",
    "inclination": "the inclination in rad, 0..pi (or inclination_deg, 0..180)",
    "raan": "the longitude of the ascending node in rad (or raan_deg in degrees)",
    "arg_periapsis": "the argument of periapsis in rad (or arg_periapsis_deg in degrees)",
    "v_inf": "the hyperbolic excess speed in m/s (> 0)",
    "a": "the semi-major axis in m (>= r_periapsis)",
    "r_apoapsis": "the apoapsis radius in m from the planet centre (>= r_periapsis)",
}
# Slack (rad) on the angle ranges, for values converted from degrees.
_ANGLE_TOL = 1e-12


def _orbit_number(value: Any, key: str) -> float:
    """A finite real number (int, float, numpy scalar; not bool or str)."""
    return _number(value, f"orbit.{key}", _ORBIT_FIX[key])


@dataclass(frozen=True)
class Orbit:
    """A two-body conic about the planet.

    kind : "hyperbolic" (give ``v_inf``, m/s) or "elliptic" (give ``a`` or
        ``r_apoapsis``, m).
    r_periapsis : m.  inclination, raan, arg_periapsis : rad.

    Build with :meth:`hyperbolic`, :meth:`elliptic` or :meth:`from_dict`
    (the dict keys are the field names plus ``kind``).
    """

    kind: str
    r_periapsis: float
    inclination: float = 0.0
    raan: float = 0.0
    arg_periapsis: float = 0.0
    v_inf: float | None = None
    a: float | None = None
    r_apoapsis: float | None = None

    @classmethod
    def hyperbolic(cls, v_inf, r_periapsis, inclination=0.0, raan=0.0, arg_periapsis=0.0):
        """A hyperbolic arrival: v_inf (m/s, excess speed), r_periapsis (m from
        the planet centre), angles in rad; checked as :meth:`from_dict`."""
        return cls.from_dict({"kind": "hyperbolic", "v_inf": v_inf, "r_periapsis": r_periapsis,
                              "inclination": inclination, "raan": raan,
                              "arg_periapsis": arg_periapsis})

    @classmethod
    def elliptic(cls, r_periapsis, a=None, r_apoapsis=None, inclination=0.0, raan=0.0,
                 arg_periapsis=0.0):
        """An elliptic orbit: r_periapsis (m) and one of a (m, semi-major axis)
        or r_apoapsis (m), angles in rad; checked as :meth:`from_dict`."""
        return cls.from_dict({"kind": "elliptic", "r_periapsis": r_periapsis, "a": a,
                              "r_apoapsis": r_apoapsis, "inclination": inclination,
                              "raan": raan, "arg_periapsis": arg_periapsis})

    @classmethod
    def from_dict(cls, d: "Orbit | Mapping[str, Any]") -> "Orbit":
        """Check an orbit table (keys: the field names) and build the Orbit.

        Every problem is a :class:`ModelError` starting with the field's path
        (``orbit.inclination: ...``): ``kind`` "hyperbolic" (with ``v_inf`` >
        0, m/s) or "elliptic" (with exactly one of ``a`` and ``r_apoapsis``,
        each >= r_periapsis, m); ``r_periapsis`` > 0 (m); ``inclination`` in
        [0, π], ``raan`` and ``arg_periapsis`` within ±2π (rad). Numbers are
        int, float or numpy scalars (not bool or str); None is the same as
        leaving an optional key out.
        """
        if isinstance(d, Orbit):  # (its fields may have been set by hand: check them too)
            d = {k: v for k, v in asdict(d).items() if v is not None}
        if not isinstance(d, Mapping):
            raise ModelError(f"orbit: expected a table (mapping), got {type(d).__name__}; give "
                             "{kind, r_periapsis, v_inf | a | r_apoapsis, inclination, ...}")
        d = dict(d)
        known = [f.name for f in fields(cls)]
        extra = [k for k in d if k not in known]
        if extra:
            from aerotether.model.checks import unknown_key

            raise unknown_key(f"orbit.{extra[0]}", extra[0], known)
        for key in ("kind", "r_periapsis"):
            if d.get(key) is None:
                raise ModelError(f"orbit.{key}: missing; 'kind' and 'r_periapsis' are required "
                                 f"(give {_ORBIT_FIX[key]})")
        kind = d["kind"]
        if not isinstance(kind, str) or kind not in ("hyperbolic", "elliptic"):
            raise ModelError(f"orbit.kind: {kind!r}; use {_ORBIT_FIX['kind']}")
        vals = {key: _orbit_number(d[key], key) for key in known[1:] if d.get(key) is not None}
        for key in ("r_periapsis", "a", "r_apoapsis"):  # squares and products must stay finite
            if key in vals and not abs(vals[key]) < LENGTH_MAX:
                raise ModelError(f"orbit.{key}: {vals[key]!r} m is beyond any orbit's scale "
                                 f"(at most {LENGTH_MAX:.0e} m, where double precision "
                                 f"overflows); give {_ORBIT_FIX[key]}")
        if "v_inf" in vals and not abs(vals["v_inf"]) < SPEED_OF_LIGHT:
            raise ModelError(f"orbit.v_inf: {vals['v_inf']!r} m/s is not below the speed of "
                             f"light ({SPEED_OF_LIGHT:.6g} m/s; the model is Newtonian); give "
                             f"{_ORBIT_FIX['v_inf']}")
        rp = vals["r_periapsis"]
        if not rp > 0:
            raise ModelError(f"orbit.r_periapsis: {rp!r} m must be > 0; "
                             f"give {_ORBIT_FIX['r_periapsis']}")
        i = vals.get("inclination", 0.0)
        if not -_ANGLE_TOL <= i <= np.pi + _ANGLE_TOL:
            raise ModelError(f"orbit.inclination: {i!r} rad is outside [0, pi] (0..180 deg); "
                             f"give {_ORBIT_FIX['inclination']} (a retrograde orbit has "
                             "i > pi/2, not i < 0)")
        for key in ("raan", "arg_periapsis"):
            x = vals.get(key, 0.0)
            if not abs(x) <= 2 * np.pi + _ANGLE_TOL:
                raise ModelError(f"orbit.{key}: {x!r} rad is outside [-2 pi, 2 pi] "
                                 f"(+-360 deg); give {_ORBIT_FIX[key]}")
        if kind == "hyperbolic":
            for key in ("a", "r_apoapsis"):
                if key in vals:
                    raise ModelError(f"orbit.{key}: not used by a hyperbolic orbit (v_inf sets "
                                     "its shape); drop it, or use kind = \"elliptic\"")
            if "v_inf" not in vals:
                raise ModelError(f"orbit.v_inf: missing; a hyperbolic orbit needs "
                                 f"{_ORBIT_FIX['v_inf']}")
            if not vals["v_inf"] > 0:
                raise ModelError(f"orbit.v_inf: {vals['v_inf']!r} m/s must be > 0; give "
                                 f"{_ORBIT_FIX['v_inf']} (for a bound orbit use "
                                 "kind = \"elliptic\")")
        else:
            if "v_inf" in vals:
                raise ModelError("orbit.v_inf: not used by an elliptic orbit; drop it, or use "
                                 "kind = \"hyperbolic\"")
            if ("a" in vals) == ("r_apoapsis" in vals):
                raise ModelError("orbit.a: an elliptic orbit needs exactly one of 'a' or "
                                 f"'r_apoapsis' (m), {'both' if 'a' in vals else 'neither'} given")
            key = "a" if "a" in vals else "r_apoapsis"  # ra >= rp, so a = (rp + ra)/2 >= rp
            if not vals[key] >= rp * (1 - 1e-14):
                raise ModelError(f"orbit.{key}: {vals[key]!r} m is below orbit.r_periapsis = "
                                 f"{rp!r} m; give {_ORBIT_FIX[key]}")
        o = cls(kind, **vals)
        o.conic(1.0)  # validate
        return o

    def as_dict(self) -> dict:
        """The orbit's fields that are set (m, m/s, rad), as a plain dict."""
        return {k: v for k, v in asdict(self).items() if v is not None}

    def conic(self, mu: float):
        """``(p, e)``: semi-latus rectum (m) and eccentricity."""
        rp = self.r_periapsis
        if not rp > 0:
            raise ModelError("orbit.r_periapsis must be > 0 (m)")
        if self.kind == "hyperbolic":
            if self.v_inf is None or not self.v_inf > 0:
                raise ModelError("orbit: hyperbolic needs v_inf > 0 (m/s)")
            e = 1.0 + rp * self.v_inf**2 / mu
        elif self.kind == "elliptic":
            if (self.a is None) == (self.r_apoapsis is None):
                raise ModelError("orbit: elliptic needs exactly one of 'a' or 'r_apoapsis' (m)")
            ra = self.r_apoapsis if self.r_apoapsis is not None else 2.0 * self.a - rp
            if ra < rp:
                raise ModelError(f"orbit: apoapsis {ra:.6g} m below periapsis {rp:.6g} m")
            e = (ra - rp) / (ra + rp)
        else:
            raise ModelError(f"orbit.kind must be 'hyperbolic' or 'elliptic', got {self.kind!r}")
        return rp * (1.0 + e), e

    def state_at_radius(self, mu: float, radius: float, inbound: bool = True):
        """Inertial ``(r, v)`` (m, m/s) where the conic reaches ``radius``."""
        return state_at_radius(self, mu, radius, inbound)

    def with_(self, **changes) -> "Orbit":
        """A copy with some fields changed (``Orbit.with_(r_periapsis=3.47e6)``)."""
        return replace(self, **changes)


def state_at_radius(orbit, mu: float, radius: float, inbound: bool = True):
    """Inertial position (m) and velocity (m/s) on ``orbit`` (an :class:`Orbit`
    or its dict) at ``radius`` (m), before periapsis if ``inbound``."""
    o = Orbit.from_dict(orbit)
    p, e = o.conic(mu)
    nu = true_anomaly_at_radius(p, e, radius, inbound)
    r, v = state_from_elements(p, e, o.inclination, o.raan, o.arg_periapsis, nu, mu)
    return r, v
