"""Model parameters: validation, the uniform-tether builder, TOML in and out.

The model (SPEC §4) is described by one dictionary with the sections
``planet``, ``atmosphere`` (optional), ``probe``, ``orbiter`` and ``tether``.
All quantities are SI: m, kg, s, rad; vectors and matrices are in the body
frame of the body they belong to.

:func:`validate` turns what a user wrote into the *canonical* dictionary
(docs/dev-interfaces.md): a fresh deep copy made only of ``dict``, ``list``,
``float`` and ``str``, every default filled in, optional sections omitted
when absent. The canonical form is what files store, what
``aerotether.System.from_dict`` hands to the Rust core, and it is a fixed
point: ``validate(validate(p)) == validate(p)``. Every problem raises
:class:`~aerotether.errors.ModelError` with a message that starts with the
path of the offending field (``tether.segments[2].stiffness: ...``) and says
what to give instead.

Schema (SPEC §4)::

    planet      mu > 0 [m^3/s^2], radius > 0 [m], rotation_rate [rad/s about e3],
                |rotation_rate| < sqrt(mu / radius^3) (below breakup)
    atmosphere  kind = "exponential", rho_ref >= 0 [kg/m^3], h_ref [m],
                scale_height > 0 [m]
                rho(r) = rho_ref exp(-(r - radius - h_ref) / scale_height)
                (section absent or None: vacuum)
    probe,      mass > 0 [kg]
    orbiter     inertia [kg m^2]: the 3x3 inertia about the c.m., body frame,
                    symmetric (relative tolerance 1e-9; stored symmetrized)
                    positive definite. Shorthand: a list of 3 numbers is the
                    diagonal of a principal-axis inertia.
                attach [m] (default [0,0,0]): probe: c.m. -> tether foot;
                    orbiter: tether top -> c.m. (SPEC §2)
                attach_rate [m/s] (default [0,0,0]): r(t) = attach + attach_rate t
                sphere = {cd >= 0, area >= 0 [m^2]}                  optional
                plate  = {area >= 0 [m^2], normal (non-zero; any length, the
                          core uses its direction), center [m] from the c.m.}
                                                                     optional
    tether      cd >= 0
                segments = [{mass > 0 [kg], length > 0 [m] (rod, y_i),
                             diameter >= 0 [m], unstretched >= 0 [m] (u_i),
                             stiffness >= 0 [N/m] (k_i), damping >= 0 [N s/m] (c_i)},
                            ...]      at least one; segment 1 is at the probe
                or, instead of cd and segments, uniform = {arguments of
                :func:`uniform_tether`}, expanded into canonical segments.

Numbers may be ``int``, ``float`` or numpy scalars (never ``bool``);
vectors and matrices may be lists, tuples or numpy arrays.
"""

from __future__ import annotations

import copy
import difflib
import functools
import math
import numbers
import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from aerotether.errors import ModelError

__all__ = [
    "MODEL_SECTIONS",
    "validate",
    "uniform_tether",
    "load_toml",
    "split_scenario",
    "to_toml",
]

#: The top-level tables that describe the model; everything else in a
#: scenario file (``orbit``, ``initial``, ``simulation``, ...) belongs to the
#: simulation layer (see :func:`split_scenario`).
MODEL_SECTIONS = ("planet", "atmosphere", "probe", "orbiter", "tether")
#: The other tables a scenario file may hold (read by aerotether.scenarios).
SCENARIO_SECTIONS = ("orbit", "initial", "simulation", "name")


def check_sections(raw: Mapping, path: str = "") -> None:
    """Refuse a table that is neither a model section nor a scenario one
    (a misspelled ``[atmosphre]`` would otherwise be dropped: a vacuum)."""
    import difflib

    known = (*MODEL_SECTIONS, *SCENARIO_SECTIONS)
    if any(k in raw for k in ("base", "grid", "samples")) and not any(
            k in raw for k in (*MODEL_SECTIONS, "orbit", "initial")):
        where = f"{path}: " if path else ""
        raise ModelError(f"{where}base: this file is a sweep definition (base, [grid], "
                         "[samples]), not a scenario; fly it with `aerotether sweep FILE --out "
                         "sweep.parquet`, or give a scenario file such as examples/mars.toml")
    for key in raw:
        if key not in known:
            close = difflib.get_close_matches(str(key), known, n=1)
            hint = f"did you mean [{close[0]}]?" if close else f"allowed: {', '.join(known)}"
            where = f" in {path}" if path else ""
            raise ModelError(f"{key}: unknown section{where}; {hint}")


# Relative tolerance for the symmetry of an inertia matrix.
_SYM_RTOL = 1e-9

# ---------------------------------------------------------------------------
# Field descriptions: the "how to fix it" half of every message.
# ---------------------------------------------------------------------------

_PLANET = {
    "mu": "the planet's gravitational parameter in m^3/s^2 (Mars: 4.2828e13)",
    "radius": "the planet's reference radius in m (Mars: 3397.0e3)",
    "rotation_rate": "the planet's spin rate about e3 in rad/s (0 for none; Mars: 7.0882e-5)",
}
_ATMOSPHERE = {
    "kind": 'the density model; only "exponential" exists',
    "rho_ref": "the density at h_ref in kg/m^3 (>= 0)",
    "h_ref": "the reference altitude above radius in m",
    "scale_height": "the density scale height in m (Mars: 11.1e3)",
}
_BODY_REQUIRED = {
    "mass": "the body's mass in kg",
    "inertia": (
        "the 3x3 inertia about the c.m. in kg m^2, body frame "
        "(or a list of 3 principal moments)"
    ),
}
_BODY_OPTIONAL = {
    "attach": "the attachment offset, a 3-vector in m, body frame",
    "attach_rate": "the attachment offset rate, a 3-vector in m/s, body frame",
    "sphere": "a table {cd, area} for sphere drag",
    "plate": "a table {area, normal, center} for flat-plate drag",
}
_SPHERE = {
    "cd": "the sphere's drag coefficient (>= 0)",
    "area": "the sphere's reference area in m^2 (>= 0)",
}
_PLATE = {
    "area": "the plate area in m^2 (>= 0)",
    "normal": "the plate normal, a non-zero 3-vector in the body frame",
    "center": "the plate's centre of pressure from the c.m., a 3-vector in m, body frame",
}
#: The most rods a tether may have (``aerotether._core.MAX_RODS`` is the
#: same number): the dense mass matrix takes (9 + 3N)² doubles, 72 MB at
#: N = 1000; an allocation much larger aborts the process.
MAX_RODS = 1000

_TETHER = {
    "cd": "the tether's drag coefficient (>= 0; 2.2 near free-molecular flow)",
    "segments": "a non-empty list of segment tables, segment 1 at the probe",
}
_TETHER_UNIFORM = {
    "uniform": "a table of uniform_tether() arguments instead of cd and segments",
}
_SEGMENT = {
    "mass": "the segment's mass in kg (> 0)",
    "length": "the rod length y_i in m (> 0)",
    "diameter": "the tether diameter in m (>= 0)",
    "unstretched": "the spring's unstretched length u_i in m (>= 0)",
    "stiffness": "the spring stiffness k_i in N/m (>= 0)",
    "damping": "the damper coefficient c_i in N s/m (>= 0)",
}
_UNIFORM_REQUIRED = {
    "length": "the total unstretched tether length in m (> 0)",
    "diameter": "the tether diameter in m (> 0)",
    "youngs_modulus": "Young's modulus in Pa (> 0; carbon fibre ~230e9)",
    "damping_ratio": "the axial damping ratio zeta (>= 0)",
    "n_rods": "the number of rods, an integer from 1 to 1000",
}
_UNIFORM_OPTIONAL = {
    "mass": "the total tether mass in kg (> 0); give mass or density",
    "density": "the material density in kg/m^3 (> 0); give mass or density",
    "cd": "the tether's drag coefficient (>= 0, default 2.2)",
    "unstretched_fraction": "the fraction of each segment's length in its spring, 0 <= f < 1",
    "end_mass": (
        "the end-body mass for the damping: a reduced mass in kg, or the pair "
        "[probe mass, orbiter mass]"
    ),
}


# ---------------------------------------------------------------------------
# Primitive checks
# ---------------------------------------------------------------------------


def check_cores(value: Any, field: str) -> None:
    """A count of threads or processes: None (all cores) or a whole number
    >= 1; anything else is a ModelError naming ``field``."""
    if value is not None and (isinstance(value, bool) or not isinstance(value, numbers.Integral)
                              or value < 1):
        raise ModelError(f"{field}: {value!r}; give a whole number >= 1 (or None: all cores)")


def _fail(path: str, problem: str, fix: str) -> ModelError:
    return ModelError(f"{path}: {problem}; give {fix}")


def _join(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key


def _type_name(value: Any) -> str:
    return type(value).__name__


def unknown_key(field: str, key: Any, allowed, what: str = "key") -> ModelError:
    """The one wording of an unknown key (or section, argument), for every
    table aerotether reads: ``<field>: unknown key; did you mean 'x'?``
    (closest allowed name, case-insensitive), else ``...; allowed: a, b``.
    ``field`` already ends with the key as the user wrote it."""
    allowed = [str(a) for a in allowed]
    listing = ", ".join(allowed)
    if not isinstance(key, str):
        return ModelError(f"{field}: keys must be strings; allowed: {listing}")
    if key == "":
        return ModelError(f"{field}: an empty {what}; allowed: {listing}")
    lower = {a.lower(): a for a in allowed}
    close = difflib.get_close_matches(key.lower(), list(lower), n=1, cutoff=0.6)
    if close:
        return ModelError(f"{field}: unknown {what}; did you mean {lower[close[0]]!r}?")
    return ModelError(f"{field}: unknown {what}; allowed: {listing}")


def _check_keys(
    section: Mapping, path: str, required: Mapping[str, str], optional: Mapping[str, str]
) -> None:
    """Unknown keys first (a typo also shows up as a missing key), then missing."""
    allowed = list(required) + list(optional)
    for key in section:
        if key not in allowed:
            raise unknown_key(_join(path, str(key) if key != "" else "''"), key, allowed)
    for key, fix in required.items():
        if key not in section:
            raise _fail(_join(path, key), "missing", fix)


def _section(value: Any, path: str, fix: str) -> Mapping:
    if not isinstance(value, Mapping):
        raise _fail(path, f"expected a table (mapping), got {_type_name(value)}", fix)
    return value


def _is_number(value: Any) -> bool:
    if isinstance(value, (bool, np.bool_)):
        return False
    if isinstance(value, np.ndarray):
        return value.ndim == 0 and value.dtype.kind in "iuf"
    return isinstance(value, numbers.Real)


_CONSTRAINTS = {
    None: (lambda v: True, ""),
    "pos": (lambda v: v > 0.0, "must be > 0"),
    "nonneg": (lambda v: v >= 0.0, "must be >= 0"),
}


def plain_value(value):
    """numpy scalars/arrays -> Python values (for dicts, TOML and JSON)."""
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (list, tuple)):
        return [plain_value(v) for v in value]
    return value


_IMMUTABLE = (float, int, str, bool, type(None))


def plain_copy(value):
    """A deep copy of plain data (dicts, lists, tuples of numbers and
    strings), ~3x faster than ``copy.deepcopy`` on a parameter dict: sweeps
    copy one per member. Anything else is handed to ``copy.deepcopy``."""
    t = type(value)
    if t is dict:
        return {k: plain_copy(v) for k, v in value.items()}
    if t is list:
        return [plain_copy(v) for v in value]
    if t in _IMMUTABLE:
        return value
    if t is tuple:
        return tuple(plain_copy(v) for v in value)
    return copy.deepcopy(value)


def _as_float(value: Any, path: str, fix: str) -> float:
    """A real number (int, float, numpy scalar; not bool, not str) as a float,
    inf and nan included; else a ModelError naming ``path``."""
    # plain floats and ints first (the canonical dict holds floats; `type is`
    # excludes bool): validate runs on every sweep member
    if type(value) is not float and type(value) is not int and not _is_number(value):
        what = "a bool" if isinstance(value, (bool, np.bool_)) else _type_name(value)
        raise _fail(path, f"expected a number, got {what}", fix)
    try:
        return float(value)
    except OverflowError:  # an int beyond the float range
        raise _fail(path, f"too large for a float ({str(value)[:12]}...)", fix) from None


def _number(value: Any, path: str, fix: str, constraint: str | None = None) -> float:
    """:func:`_as_float`, finite, and meeting ``constraint``."""
    x = _as_float(value, path, fix)
    if not math.isfinite(x):
        raise _fail(path, f"not finite ({x})", fix)
    ok, problem = _CONSTRAINTS[constraint]
    if not ok(x):
        raise _fail(path, f"{problem} (got {x!r})", fix)
    return x


def _bool(value: Any, path: str, what: str) -> bool:
    """A boolean (numpy bools too); else a ModelError naming ``path``."""
    if not isinstance(value, (bool, np.bool_)):
        raise ModelError(f"{path}: {value!r} is not a boolean; give true or false ({what})")
    return bool(value)


def _vector(value: Any, path: str, fix: str, n: int = 3) -> list[float]:
    if isinstance(value, np.ndarray):
        if value.shape != (n,):
            raise _fail(path, f"expected shape ({n},), got {value.shape}", fix)
    elif isinstance(value, (list, tuple)):
        if len(value) != n:
            raise _fail(path, f"expected {n} numbers, got {len(value)}", fix)
    else:
        raise _fail(path, f"expected a list of {n} numbers, got {_type_name(value)}", fix)
    return [_number(v, f"{path}[{i}]", fix) for i, v in enumerate(value)]


def _is_sequence(value: Any) -> bool:
    return isinstance(value, (list, tuple, np.ndarray)) and not (
        isinstance(value, np.ndarray) and value.ndim == 0
    )


def _inertia(value: Any, path: str) -> list[list[float]]:
    fix = _BODY_REQUIRED["inertia"]
    if isinstance(value, np.ndarray) and value.ndim not in (1, 2):
        raise _fail(path, f"expected shape (3, 3) or (3,), got {value.shape}", fix)
    if not _is_sequence(value):
        raise _fail(path, f"expected a 3x3 matrix, got {_type_name(value)}", fix)
    if len(value) != 3:
        raise _fail(path, f"expected 3 rows (or 3 principal moments), got {len(value)}", fix)
    if all(not _is_sequence(v) for v in value):
        diag = _vector(value, path, fix)
        m = np.diag(diag)
    else:
        m = np.array([_vector(row, f"{path}[{i}]", fix) for i, row in enumerate(value)])
    scale = float(np.max(np.abs(m)))
    asym = float(np.max(np.abs(m - m.T)))
    if asym > _SYM_RTOL * scale:
        i, j = np.unravel_index(int(np.argmax(np.abs(m - m.T))), m.shape)
        raise _fail(
            path,
            f"not symmetric ([{i}][{j}] = {float(m[i, j])!r} but "
            f"[{j}][{i}] = {float(m[j, i])!r})",
            "the 3x3 inertia about the c.m. in kg m^2",
        )
    if not scale < 1e300:  # 0.5 (m + m^T) and the eigenvalues would overflow
        raise _fail(path, f"entries up to {scale:.3g} kg m^2 are beyond the model's range",
                    "the 3x3 inertia about the c.m. in kg m^2")
    m = 0.5 * (m + m.T)  # exact no-op on an exactly symmetric matrix
    eig = np.linalg.eigvalsh(m)
    if not eig[0] > 0.0:
        raise _fail(
            path,
            f"not symmetric positive definite (eigenvalues {np.array2string(eig, precision=6)})",
            "the 3x3 inertia about the c.m. in kg m^2",
        )
    return [[float(x) for x in row] for row in m]


# ---------------------------------------------------------------------------
# Sections
# ---------------------------------------------------------------------------


def _planet(sec: Any) -> dict:
    sec = _section(sec, "planet", "a table {mu, radius, rotation_rate}")
    _check_keys(sec, "planet", _PLANET, {})
    out = {
        "mu": _number(sec["mu"], "planet.mu", _PLANET["mu"], "pos"),
        "radius": _number(sec["radius"], "planet.radius", _PLANET["radius"], "pos"),
        "rotation_rate": _number(
            sec["rotation_rate"], "planet.rotation_rate", _PLANET["rotation_rate"]
        ),
    }
    # a planet cannot spin at or past breakup, where its equator would orbit
    # (and the rotating-frame terms of an absurd rate overflow the model)
    breakup = math.sqrt(out["mu"] / out["radius"]) / out["radius"]
    if not abs(out["rotation_rate"]) < breakup:
        raise ModelError(  # three fields in one condition: the section is named
            f"planet: rotation_rate = {out['rotation_rate']:.6g} rad/s is not below the breakup "
            f"rate sqrt(mu / radius^3) = {breakup:.4g} rad/s (mu = {out['mu']:.6g} m^3/s^2, "
            f"radius = {out['radius']:.6g} m), at which the equator would orbit; check the "
            "three and their units (Mars: mu 4.2828e13 m^3/s^2, radius 3397.0e3 m, "
            "rotation_rate 7.0882e-5 rad/s)")
    return out


def _atmosphere(sec: Any) -> dict:
    sec = _section(sec, "atmosphere", "a table {kind, rho_ref, h_ref, scale_height}")
    _check_keys(sec, "atmosphere", _ATMOSPHERE, {})
    kind = sec["kind"]
    if not isinstance(kind, str) or kind != "exponential":
        raise _fail("atmosphere.kind", f"unknown model {kind!r}", 'kind = "exponential"')
    return {
        "kind": "exponential",
        "rho_ref": _number(sec["rho_ref"], "atmosphere.rho_ref", _ATMOSPHERE["rho_ref"], "nonneg"),
        "h_ref": _number(sec["h_ref"], "atmosphere.h_ref", _ATMOSPHERE["h_ref"]),
        "scale_height": _number(
            sec["scale_height"], "atmosphere.scale_height", _ATMOSPHERE["scale_height"], "pos"
        ),
    }


def _body(sec: Any, name: str) -> dict:
    sec = _section(sec, name, "a table {mass, inertia, attach, ...}")
    _check_keys(sec, name, _BODY_REQUIRED, _BODY_OPTIONAL)
    out = {
        "mass": _number(sec["mass"], f"{name}.mass", f"the {name} mass in kg", "pos"),
        "inertia": _inertia(sec["inertia"], f"{name}.inertia"),
    }
    for key in ("attach", "attach_rate"):
        value = sec.get(key)
        out[key] = (
            [0.0, 0.0, 0.0]
            if value is None
            else _vector(value, f"{name}.{key}", _BODY_OPTIONAL[key])
        )
    sphere = sec.get("sphere")
    if sphere is not None:
        p = f"{name}.sphere"
        sphere = _section(sphere, p, _BODY_OPTIONAL["sphere"])
        _check_keys(sphere, p, _SPHERE, {})
        out["sphere"] = {
            "cd": _number(sphere["cd"], f"{p}.cd", _SPHERE["cd"], "nonneg"),
            "area": _number(sphere["area"], f"{p}.area", _SPHERE["area"], "nonneg"),
        }
    plate = sec.get("plate")
    if plate is not None:
        p = f"{name}.plate"
        plate = _section(plate, p, _BODY_OPTIONAL["plate"])
        _check_keys(plate, p, _PLATE, {})
        normal = _vector(plate["normal"], f"{p}.normal", _PLATE["normal"])
        if not any(normal):
            raise _fail(f"{p}.normal", "is the zero vector", _PLATE["normal"])
        out["plate"] = {
            "area": _number(plate["area"], f"{p}.area", _PLATE["area"], "nonneg"),
            "normal": normal,
            "center": _vector(plate["center"], f"{p}.center", _PLATE["center"]),
        }
    return out


def _segment(sec: Any, path: str) -> dict:
    sec = _section(sec, path, "a table {" + ", ".join(_SEGMENT) + "}")
    _check_keys(sec, path, _SEGMENT, {})
    positive = ("mass", "length")
    return {
        key: _number(sec[key], f"{path}.{key}", fix, "pos" if key in positive else "nonneg")
        for key, fix in _SEGMENT.items()
    }


def _tether(sec: Any) -> dict:
    sec = _section(sec, "tether", "a table {cd, segments} or {uniform}")
    if "uniform" in sec:
        for key in sec:
            if key != "uniform":
                raise ModelError(
                    f"tether.{key}: not allowed next to tether.uniform; put cd inside "
                    f"[tether.uniform] and give either uniform or segments, not both"
                )
        return _uniform_from_table(sec["uniform"], "tether.uniform")
    _check_keys(sec, "tether", _TETHER, _TETHER_UNIFORM)
    segs = sec["segments"]
    if isinstance(segs, Mapping) or not isinstance(segs, (list, tuple)):
        raise _fail(
            "tether.segments", f"expected a list of tables, got {_type_name(segs)}",
            _TETHER["segments"],
        )
    if len(segs) == 0:
        raise _fail("tether.segments", "is empty: the tether needs at least one rod",
                    _TETHER["segments"])
    if len(segs) > MAX_RODS:
        raise _fail("tether.segments", f"{len(segs)} segments; at most {MAX_RODS} "
                    "(the dense mass matrix grows as (9 + 3N)^2 doubles)", _TETHER["segments"])
    return {
        "cd": _number(sec["cd"], "tether.cd", _TETHER["cd"], "nonneg"),
        "segments": [_segment(s, f"tether.segments[{i}]") for i, s in enumerate(segs)],
    }


def validate(params: Mapping) -> dict:
    """Check a model parameter dictionary and return its canonical form.

    Parameters
    ----------
    params : Mapping
        The sections ``planet``, ``probe``, ``orbiter``, ``tether`` and
        optionally ``atmosphere`` (module docstring for the schema and units).

    Returns
    -------
    dict
        A new dictionary (nothing shared with ``params``) with floats, lists of
        floats, defaults filled in (``attach``, ``attach_rate`` = [0, 0, 0]),
        the inertia as a symmetric 3x3, a ``tether.uniform`` table expanded into
        ``cd`` and ``segments``, and absent optional sections (``atmosphere``,
        ``sphere``, ``plate``) omitted. ``validate`` of its result is equal to it.

    Raises
    ------
    ModelError
        On the first problem found; the message starts with the field path.
    """
    params = _section(params, "params", "a mapping with the sections " + ", ".join(MODEL_SECTIONS))
    for key in params:
        if key in SCENARIO_SECTIONS:
            raise ModelError(
                f"{key}: not a model section; separate the model from the simulation "
                f"settings with aerotether.params.split_scenario(raw)"
            )
    required = {k: f"the [{k}] section" for k in ("planet", "probe", "orbiter", "tether")}
    _check_keys(params, "", required, {"atmosphere": "the [atmosphere] section"})
    out = {"planet": _planet(params["planet"])}
    if params.get("atmosphere") is not None:
        out["atmosphere"] = _atmosphere(params["atmosphere"])
    out["probe"] = _body(params["probe"], "probe")
    out["orbiter"] = _body(params["orbiter"], "orbiter")
    out["tether"] = _tether(params["tether"])
    return out


# ---------------------------------------------------------------------------
# Uniform tether
# ---------------------------------------------------------------------------


def _keywords_as_table(fn):
    """``fn(**kwargs)`` with its keywords checked as the ``[tether.uniform]``
    table's keys are: an unknown or missing one is a :class:`ModelError`
    naming it (``lenght: unknown key; did you mean 'length'?``, the wording
    of ``fn``'s value errors), not Python's TypeError. The signature shown by
    ``help`` stays ``fn``'s."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        if args:
            raise ModelError(f"{fn.__name__}: takes keyword arguments only, got {len(args)} "
                             f"positional; write e.g. {fn.__name__}(length=..., "
                             "diameter=..., ...)")
        _check_keys(kwargs, "", _UNIFORM_REQUIRED, _UNIFORM_OPTIONAL)
        return fn(**kwargs)

    return wrapper


@_keywords_as_table
def uniform_tether(
    *,
    mass: float | None = None,
    density: float | None = None,
    length: float,
    diameter: float,
    youngs_modulus: float,
    damping_ratio: float,
    n_rods: int,
    cd: float = 2.2,
    unstretched_fraction: float = 0.0,
    end_mass: float | tuple[float, float] | None = None,
) -> dict:
    """The canonical ``tether`` section of a uniform tether cut into N rods.

    Each of the N segments gets an equal share of the mass and of the length
    ``L / N``, split between the rigid rod and the spring's natural length by
    the unstretched fraction f::

        m_i = M / N                      M = mass, or density * A * L
        y_i = L (1 - f) / N              rod length
        u_i = L f / N                    spring natural length
        k_i = E A / (y_i + u_i) = E A N / L,     A = pi d^2 / 4
        c_i = 2 zeta sqrt(k_i m_eff)

    With the default f = 0 the rods carry all the length and the springs have
    zero natural length, so segment i spans ``y_i + x_i`` at stretch x_i;
    ``k_i`` is the axial stiffness of a ``L/N`` piece of tether in either case.

    Choice of m_eff (the mass the damping ratio refers to):

    * ``end_mass`` not given: ``m_eff = m_i``. zeta is the damping ratio of one
      segment's mass on one segment's spring — a local, material-like
      property that does not depend on what hangs at the ends.
    * ``end_mass`` given (a reduced mass m_r, or the pair [m_probe, m_orbiter]
      giving m_r = m_p m_o / (m_p + m_o)): ``m_eff = N m_r``. Then zeta is the
      damping ratio of the tether's fundamental axial mode, the two end
      bodies bouncing against each other (the mode that sets the tension
      peaks). Derivation, for a tether much lighter than the end bodies: N
      identical spring-dampers in series act as one with k = k_i / N and
      c = c_i / N; that mode has omega^2 = k / m_r and
      zeta = c / (2 sqrt(k m_r)) = c_i / (2 sqrt(k_i N m_r)).

    Parameters
    ----------
    mass : float, optional
        Total tether mass in kg. Give exactly one of ``mass`` and ``density``.
    density : float, optional
        Material density in kg/m^3 (carbon fibre ~1800).
    length : float
        Total unstretched length L in m.
    diameter : float
        Tether diameter d in m (> 0).
    youngs_modulus : float
        Young's modulus E in Pa.
    damping_ratio : float
        zeta >= 0 (see m_eff above).
    n_rods : int
        Number of rods N >= 1.
    cd : float
        Tether drag coefficient (default 2.2).
    unstretched_fraction : float
        f in [0, 1) (default 0).
    end_mass : float or (float, float), optional
        See m_eff above.

    Returns
    -------
    dict
        ``{"cd": cd, "segments": [{mass, length, diameter, unstretched,
        stiffness, damping}] * N}`` (canonical, segment 1 at the probe).

    Raises
    ------
    ModelError
        Naming the argument at fault.
    """
    return _uniform(
        dict(
            mass=mass, density=density, length=length, diameter=diameter,
            youngs_modulus=youngs_modulus, damping_ratio=damping_ratio, n_rods=n_rods,
            cd=cd, unstretched_fraction=unstretched_fraction, end_mass=end_mass,
        ),
        "",
    )


def _uniform_from_table(sec: Any, path: str) -> dict:
    sec = _section(sec, path, "a table of uniform_tether() arguments")
    _check_keys(sec, path, _UNIFORM_REQUIRED, _UNIFORM_OPTIONAL)
    args = {"cd": 2.2, "unstretched_fraction": 0.0, "mass": None, "density": None,
            "end_mass": None}
    args.update(sec)
    return _uniform(args, path)


def _uniform(a: dict, path: str) -> dict:
    def p(key: str) -> str:
        return _join(path, key)

    def fix(key: str) -> str:
        return _UNIFORM_REQUIRED.get(key) or _UNIFORM_OPTIONAL[key]

    n = a["n_rods"]
    if isinstance(n, (bool, np.bool_)) or not isinstance(n, numbers.Integral) or n < 1:
        raise _fail(p("n_rods"), f"expected an integer >= 1, got {n!r}", fix("n_rods"))
    if n > MAX_RODS:
        raise _fail(p("n_rods"), f"{n} rods; at most {MAX_RODS} (the dense mass matrix "
                    "grows as (9 + 3N)^2 doubles: 72 MB at 1000 rods)", fix("n_rods"))
    n = int(n)
    length = _number(a["length"], p("length"), fix("length"), "pos")
    d = _number(a["diameter"], p("diameter"), fix("diameter"), "pos")
    e_mod = _number(a["youngs_modulus"], p("youngs_modulus"), fix("youngs_modulus"), "pos")
    zeta = _number(a["damping_ratio"], p("damping_ratio"), fix("damping_ratio"), "nonneg")
    cd = _number(a["cd"], p("cd"), fix("cd"), "nonneg")
    f = _number(a["unstretched_fraction"], p("unstretched_fraction"),
                fix("unstretched_fraction"), "nonneg")
    if not f < 1.0:
        raise _fail(p("unstretched_fraction"), f"must be < 1 (got {f!r})",
                    fix("unstretched_fraction"))
    area = math.pi * d * d / 4.0
    if (a["mass"] is None) == (a["density"] is None):
        both = "both given" if a["mass"] is not None else "neither given"
        raise _fail(p("mass"), f"give exactly one of mass and density ({both})", fix("mass"))
    if a["mass"] is not None:
        total = _number(a["mass"], p("mass"), fix("mass"), "pos")
    else:
        total = _number(a["density"], p("density"), fix("density"), "pos") * area * length

    m_i = total / n
    y_i = length * (1.0 - f) / n
    u_i = length * f / n
    # each rod's share must be a positive, finite number (1e-320 m or kg cut
    # into n underflows to 0; a 1e200 m diameter overflows the stiffness)
    for key, share, what in (("mass", m_i, "mass per rod (kg)"),
                             ("length", y_i, "rod length (m)")):
        if not share > 0.0:
            src = key if a.get(key) is not None or key == "length" else "density"
            raise _fail(p(src), f"gives a {what} of {share!r} with {n} rods: too small",
                        fix(src))
    if not (area > 0.0 or d == 0.0) or not math.isfinite(area):
        raise _fail(p("diameter"), f"{d!r} m gives a cross-section of {area!r} m^2",
                    fix("diameter"))
    k_i = e_mod * area / (y_i + u_i)
    if not (math.isfinite(k_i) and math.isfinite(m_i)):
        raise _fail(p("youngs_modulus"), f"with diameter {d!r} m the spring stiffness "
                    f"E A / (rod + spring length) = {k_i!r} N/m is beyond the float range",
                    fix("youngs_modulus"))

    end = a["end_mass"]
    if end is None:
        m_eff = m_i
    elif _is_number(end):
        m_eff = n * _number(end, p("end_mass"), fix("end_mass"), "pos")
    else:
        pair = _vector(end, p("end_mass"), fix("end_mass"), n=2)
        if not (pair[0] > 0 and pair[1] > 0):
            raise _fail(p("end_mass"), f"masses must be > 0 (got {pair})", fix("end_mass"))
        m_eff = n * pair[0] * pair[1] / (pair[0] + pair[1])
    c_i = 2.0 * zeta * math.sqrt(k_i * m_eff)
    if not math.isfinite(c_i):
        raise _fail(p("damping_ratio"), f"gives a damping of {c_i!r} N s/m: beyond the float "
                    "range", fix("damping_ratio"))

    seg = {"mass": m_i, "length": y_i, "diameter": d, "unstretched": u_i,
           "stiffness": k_i, "damping": c_i}
    return {"cd": cd, "segments": [dict(seg) for _ in range(n)]}


# ---------------------------------------------------------------------------
# TOML
# ---------------------------------------------------------------------------

try:  # Python >= 3.11
    import tomllib as _toml
except ModuleNotFoundError:  # pragma: no cover - Python 3.10
    import tomli as _toml  # type: ignore[no-redef]


def load_toml(path: str | Path, kind: str = "a scenario .toml file") -> dict:
    """Read a scenario TOML file and return its raw contents as a dict.

    Nothing is validated here: pass the model part to :func:`validate` (or
    ``System.from_dict``) after :func:`split_scenario`. Syntax errors raise
    ModelError naming the file, the line number and showing the line; a
    missing file, ModelFileNotFound asking for ``kind``.
    """
    path = Path(path)
    if not path.is_file():
        from aerotether.errors import ModelFileNotFound

        what = "is a directory" if path.is_dir() else "no such file"
        raise ModelFileNotFound(f"{path}: {what}; give the path of {kind} "
                                f"(from {Path.cwd()})")
    data = path.read_bytes()
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ModelError(f"{path}: not UTF-8 text ({exc}); save the file as UTF-8") from None
    try:
        return _toml.loads(text)
    except _toml.TOMLDecodeError as exc:
        msg = str(exc)
        m = re.search(r"line (\d+), column (\d+)", msg)
        if m:
            lineno = int(m.group(1))
            lines = text.splitlines()
            shown = lines[lineno - 1] if 0 < lineno <= len(lines) else ""
            raise ModelError(
                f"{path}:{lineno}: TOML syntax error: {msg}\n    {shown}\n"
                f"    fix the TOML syntax on line {lineno}"
            ) from None
        raise ModelError(f"{path}: TOML syntax error: {msg}; fix the TOML syntax") from None


def split_scenario(raw: Mapping) -> tuple[dict, dict]:
    """Split a raw scenario into (model sections, everything else).

    The model part holds the keys of :data:`MODEL_SECTIONS` that are present,
    the rest (``orbit``, ``initial``, ``simulation``, ...) goes to the
    simulation layer. Both are deep copies; neither is validated.
    """
    raw = _section(raw, "scenario", "a mapping of TOML tables")
    model = {k: copy.deepcopy(v) for k, v in raw.items() if k in MODEL_SECTIONS}
    extras = {k: copy.deepcopy(v) for k, v in raw.items() if k not in MODEL_SECTIONS}
    return model, extras


def toml_value(value: Any) -> str:
    """One value as TOML: booleans, strings, whole numbers, floats (the
    shortest round-trip repr; inf and nan as TOML writes them) and lists of
    these; numpy scalars and arrays too. The one writer behind
    :func:`to_toml`, ``Scenario.to_toml`` and ``aerotether show-scenario``."""
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, (list, tuple, np.ndarray)):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if isinstance(value, numbers.Integral):
        return str(int(value))
    if isinstance(value, numbers.Real):
        return repr(float(value))  # always has "." or "e" (or is inf / nan): a TOML float
    raise TypeError(f"cannot write {value!r} to TOML")


def to_toml(params: Mapping) -> str:
    """Write a model parameter dict (validated first) as TOML text.

    ``validate(tomllib.loads(to_toml(p))) == validate(p)`` exactly: floats are
    written with their shortest round-trip representation.
    """
    p = validate(params)
    out = ["# aerotether model parameters (SI units), written by aerotether.params.to_toml", ""]

    def table(name: str, sec: Mapping) -> None:
        out.append(f"[{name}]")
        for key, value in sec.items():
            if not isinstance(value, Mapping):
                out.append(f"{key} = {toml_value(value)}")
        out.append("")
        for key, value in sec.items():
            if isinstance(value, Mapping):
                table(f"{name}.{key}", value)

    for name in ("planet", "atmosphere", "probe", "orbiter"):
        if name in p:
            table(name, p[name])
    out.append("[tether]")
    out.append(f"cd = {toml_value(p['tether']['cd'])}")
    out.append("")
    for i, seg in enumerate(p["tether"]["segments"], start=1):
        out.append(f"[[tether.segments]]  # {i}" + (" (at the probe)" if i == 1 else ""))
        for key, value in seg.items():
            out.append(f"{key} = {toml_value(value)}")
        out.append("")
    return "\n".join(out)


# ---------------------------------------------------------------------------
# Plausibility (warnings, not errors: toy models stay allowed)
# ---------------------------------------------------------------------------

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
    if atm:
        h = float(atm["scale_height"])
        if not 1e-4 <= h / radius <= 0.1:
            out.append(f"atmosphere.scale_height: {h:.6g} m is {h / radius:.2g} of the planet "
                       "radius, no atmosphere's (1e-3 to 2e-2); give it in m (Mars: 11.1e3)")
    for body in ("probe", "orbiter"):
        moments = np.linalg.eigvalsh(np.asarray(params[body]["inertia"], dtype=float))
        lo2, hi = moments[0] + moments[1], moments[2]
        if lo2 < hi * (1.0 - 1e-9):
            out.append(f"{body}.inertia: principal moments {', '.join(f'{m:.6g}' for m in moments)}"
                       f" kg m^2 break I1 + I2 >= I3 ({lo2:.6g} < {hi:.6g}), which every rigid "
                       "body satisfies; check the entries and their units (kg m^2)")
    tether = _tether_implausible(params["tether"]["segments"])
    if tether:
        out.append(tether)
    for body in ("probe", "orbiter"):
        b = params[body]
        drag = sum(float(b[k]["cd"]) * float(b[k]["area"]) for k in ("sphere", "plate")
                   if b.get(k) and "cd" in b[k])
        beta = float(b["mass"]) / drag if drag > 0.0 else math.nan
        if drag > 0.0 and not 0.01 <= beta <= 1e6:
            out.append(f"{body}: mass {float(b['mass']):.6g} kg over c_D A = {drag:.6g} m^2 is a "
                       f"ballistic coefficient of {beta:.3g} kg/m^2, no vehicle's (a ballute "
                       "~1, the Mars probe 10, a capsule ~100); areas are in m^2")
    return out
