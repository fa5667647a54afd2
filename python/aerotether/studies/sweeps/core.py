"""Parameter sweeps over a scenario: grids and Monte Carlo, parallel, resumable.

What it models
    Nothing new: each *member* of a sweep is the base
    :class:`~aerotether.scenarios.Scenario` with some parameters replaced,
    flown to the end and reduced to one table row.  The module is the
    orchestration around it — expanding the members, running them on local
    cores, an Executor or a Dask cluster, checkpointing finished members so a
    killed sweep resumes without losing or repeating any, and assembling the
    table.

Members
    A parameter is named by a *dotted path* into the scenario:

    ========================================  =================================
    ``atmosphere.rho_ref``, ``probe.sphere.cd``  the model (SPEC §4 canonical dict)
    ``tether.segments[2].diameter``              one segment (0-based index)
    ``tether.segments[*].diameter``              every segment
    ``tether.n_rods``                            rebuild a uniform tether with N rods
    ``orbit.r_periapsis``, ``orbit.v_inf``       the arrival conic (m, m/s, rad)
    ``initial.alpha0``, ``initial.alpha_dot0``   the initial tether state (rad, rad/s)
    ``simulation.rtol``, ``simulation.t_end``    run settings
    ``initial.alpha0_deg``, ``orbit.inclination_deg``, ...
                                                 the same angle in degrees
                                                 (``alpha_dot0_deg``: deg/s)
    ========================================  =================================

    ``tether.n_rods`` keeps total mass, total length, unstretched fraction,
    diameter and Young's modulus (``k_i = E A N / L``), and scales the
    per-segment damping as ``c_i ∝ N``: N dampers in series then keep the
    same whole-tether damping coefficient ``c_i / N`` (a Kelvin–Voigt
    material, and the fundamental-mode damping ratio the Mars preset uses).
    It is applied before the other paths of a member.  A segment's
    ``diameter`` sets its drag area only: ``stiffness`` and ``mass`` are
    fields of their own, and ``simulation.tension_limit`` is not rescaled.

    ``grid={path: values}`` is the full Cartesian product (first path
    slowest); ``samples={path: ("lognormal", mean, sigma) | ("uniform", lo,
    hi) | ("normal", mu, sd) | values}`` draws ``n_samples`` Monte Carlo
    members from ``numpy.random.Generator(PCG64(seed))``, one vector per path
    in the order given (lognormal: numpy's convention, ``mean`` and
    ``sigma`` of the underlying normal, so the median is ``exp(mean)``).
    With both, every grid point is flown with the same samples (member id =
    grid index × n_samples + sample index).  The member id is its index in
    this expansion, stable across reruns.

Rows (units SI)
    ``member``, one column per varied path (the value as given, e.g. degrees
    for ``*_deg``), ``outcome`` (captured | escaped | impact | undecided | error),
    ``message`` (the error text of a failed member, else ""), ``e_final``
    (c.m. osculating eccentricity at the end), ``delta_i`` (rad, final minus
    initial c.m. inclination), ``min_alt_probe``, ``min_alt_orbiter`` (m,
    above ``planet.radius``), ``peak_tension`` (N, largest spring tension),
    ``peak_q_probe`` (Pa, ½ρ|v − Ω×r|² at the probe) — lowest points and
    peaks over every accepted step, also when ``simulation.n_output`` makes
    the output coarser (:func:`aerotether.analysis.extremes`), ``t_final`` (s),
    ``tension_ratio`` (``peak_tension`` / ``simulation.tension_limit``, the
    breaking load in the Mars preset: above 1 the tether would have broken,
    whatever the outcome; NaN without a limit), ``run_time`` (s, wall clock
    of the member); ``df.attrs["units"]`` gives these units by column.
    Outcome: impact if a body reached the surface; else undecided if the
    run ended before the pass was over (the c.m. still in the atmosphere,
    or above it but still coming in: give a later ``simulation.t_end``);
    else captured if e_final < 1, else escaped. Any exception is ``error``
    and never stops the sweep.

Checkpoints
    ``checkpoint="sweep.parquet"`` keeps ``sweep.parquet.parts/``: a
    ``definition.json`` (the sweep's definition and its SHA-256) and one
    parquet file per finished chunk, each written to a temporary name and
    renamed, so a file there is always whole.  A rerun of the same call
    reads them and runs only the missing members; a different definition is
    refused (``overwrite=True`` starts afresh).  At the end the parts are
    consolidated into ``sweep.parquet`` (definition in the schema metadata)
    and the directory is removed.

Runners
    ``runner(scenario) -> mapping`` (or a Trajectory, measured here) is
    injected so the orchestration is testable without the physics; it must
    be picklable (a module-level function or class) to run in other
    processes.  Local workers are forked while this process has one Python
    thread (so runners from ``__main__`` or a notebook work); otherwise they
    are started by forkserver/spawn, and a script must guard its call with
    ``if __name__ == "__main__":``.  The default, :class:`ScenarioRunner`, flies
    ``scenario.run()`` and measures the trajectory with
    :mod:`aerotether.analysis`.  A Rust batch integrator, when the extension
    provides one, is used by :func:`run_chunk` (see :func:`native_batch`).
"""

from __future__ import annotations

import contextlib
import copy
import difflib
import hashlib
import itertools
import json
import math
import numbers
import os
import re
import shutil
import signal
import sys
import time
import uuid
from collections.abc import Callable, Iterable, Mapping, Sequence
from concurrent.futures import Executor, ThreadPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from aerotether.flight.progress import MemberProgress
from aerotether.errors import ModelError, warn_plausibility
from aerotether.model.schema import check_cores, plain_copy, plain_value

__all__ = [
    "METRICS",
    "NOT_THROUGH",
    "OUTCOMES",
    "SWEEP_ENGINES",
    "pass_undecided",
    "ScenarioRunner",
    "SweepPlan",
    "apply_overrides",
    "load_sweep",
    "measure",
    "member_scenario",
    "native_batch",
    "plan_sweep",
    "run_chunk",
    "sweep",
    "sweep_dataset",
]

#: Possible values of the ``outcome`` column.
OUTCOMES = ("captured", "escaped", "impact", "undecided", "error")
#: ``sweep(engine=...)``: the Rust batch when present (else the scenario's
#: own engine), the Rust batch or an error row, or Scenario.run's engines.
SWEEP_ENGINES = ("auto", "native", "scipy", "rust")
#: Numeric result columns, in table order (``run_time`` comes last).
METRICS = ("e_final", "delta_i", "min_alt_probe", "min_alt_orbiter", "peak_tension",
           "peak_q_probe", "t_final", "tension_ratio")
#: Units of the result columns (also in ``df.attrs["units"]``).
UNITS = {"e_final": "1", "delta_i": "rad", "min_alt_probe": "m", "min_alt_orbiter": "m",
         "peak_tension": "N", "peak_q_probe": "Pa", "t_final": "s", "tension_ratio": "1",
         "run_time": "s"}

_FORMAT = 1  # checkpoint / definition format
_META_KEY = b"aerotether.sweep"
_MODEL_SECTIONS = ("planet", "atmosphere", "probe", "orbiter", "tether")
_ORBIT_KEYS = ("kind", "r_periapsis", "inclination", "raan", "arg_periapsis", "v_inf", "a",
               "r_apoapsis")
_INITIAL_KEYS = ("r_cm", "alpha0", "alpha_dot0", "rate", "inbound", "stretch")
_SIM_KEYS = ("t_end", "t_start", "rtol", "atol", "stop_on_exit", "n_output", "tension_limit",
             "method", "max_step", "max_steps", "engine")
#: Angle paths that also take a ``_deg`` form (degrees; alpha_dot0_deg in deg/s).
_ANGLE_PATHS = ("orbit.inclination", "orbit.raan", "orbit.arg_periapsis", "initial.alpha0",
                "initial.alpha_dot0")
_TOKEN = re.compile(r"^([A-Za-z_]\w*)(?:\[(\*|\d+)\])?$")
#: Units of the scenario-section paths (angles: rad; their ``_deg`` forms: deg).
_SECTION_UNITS = {
    "orbit": {"r_periapsis": "m", "a": "m", "r_apoapsis": "m", "v_inf": "m/s",
              "inclination": "rad", "raan": "rad", "arg_periapsis": "rad"},
    "initial": {"r_cm": "m", "alpha0": "rad", "alpha_dot0": "rad/s"},
    "simulation": {"t_end": "s", "t_start": "s", "max_step": "s", "tension_limit": "N"},
}
#: Units of the model's fields, by key (aerotether.params schema).
_PARAM_UNITS = {"mu": "m^3/s^2", "radius": "m", "rotation_rate": "rad/s", "rho_ref": "kg/m^3",
                "h_ref": "m", "scale_height": "m", "mass": "kg", "inertia": "kg m^2",
                "attach": "m", "attach_rate": "m/s", "area": "m^2", "center": "m",
                "length": "m", "diameter": "m", "unstretched": "m", "stiffness": "N/m",
                "damping": "N s/m"}


# ---------------------------------------------------------------------------
# Scenario specs and dotted paths
# ---------------------------------------------------------------------------


def _base_spec(base) -> Mapping:
    """A sweep's base as a scenario spec: a Scenario's, or a spec dict as given."""
    if not isinstance(base, Mapping):
        return scenario_spec(base)
    missing = [k for k in ("params", "orbit", "initial", "simulation") if k not in base]
    if missing:
        hint = (" (this looks like a model's parameter dict: a sweep needs a whole scenario)"
                if "planet" in base else "")
        raise ModelError(f"base: a dict without {', '.join(missing)}{hint}; give a Scenario "
                         "(aerotether.mars_aerocapture(), Scenario.from_toml(...)) or "
                         "sweeps.scenario_spec(scenario)")
    return base


def scenario_spec(scenario) -> dict:
    """The plain-data form of a Scenario shipped to workers (no Rust objects)."""
    if not all(hasattr(scenario, k) for k in ("params", "orbit", "initial", "simulation")):
        raise ModelError(f"base: {type(scenario).__name__} is not a Scenario; sweep a Scenario "
                         "(aerotether.mars_aerocapture(), Scenario.from_toml(...)) or a scenario "
                         "spec dict with params, orbit, initial and simulation")
    return {
        "params": plain_copy(scenario.params),
        "orbit": plain_copy(scenario.orbit),
        "initial": plain_copy(scenario.initial),
        "simulation": plain_copy(scenario.simulation),
        "name": scenario.name,
    }


def _spec_scenario(spec: Mapping, copy_spec: bool = True):
    """The Scenario of a spec; ``copy_spec=False`` when the spec is a fresh
    copy of the caller's own (it then becomes the Scenario's data)."""
    from aerotether.scenarios.scenario import Scenario

    dup = plain_copy if copy_spec else (lambda v: v)
    return Scenario(params=dup(spec["params"]), orbit=dup(spec["orbit"]),
                    initial=dup(spec["initial"]), simulation=dup(spec["simulation"]),
                    name=spec.get("name", "member"))


@dataclass(frozen=True)
class _Path:
    text: str  # as the user wrote it
    section: str  # params | orbit | initial | simulation
    tokens: tuple  # ((name, index | "*" | None), ...) below the section root
    degrees: bool = False
    n_rods: bool = False


def _known_paths(spec: Mapping) -> list[str]:
    """Every path a member can vary in this base (for did-you-mean)."""
    out: list[str] = []

    def walk(node, prefix):
        if isinstance(node, Mapping):
            for k, v in node.items():
                walk(v, f"{prefix}.{k}" if prefix else k)
        elif isinstance(node, list) and node and isinstance(node[0], Mapping):
            for k in node[0]:
                out.append(f"{prefix}[*].{k}")
        else:
            out.append(prefix)

    walk(spec["params"], "")
    out.append("tether.n_rods")
    for sec, keys in (("orbit", _ORBIT_KEYS), ("initial", _INITIAL_KEYS),
                      ("simulation", _SIM_KEYS)):
        out.extend(f"{sec}.{k}" for k in keys)
    out.extend(p + "_deg" for p in _ANGLE_PATHS)
    return out


def _path_error(path: str, problem: str, spec: Mapping) -> ModelError:
    close = difflib.get_close_matches(path, _known_paths(spec), n=1, cutoff=0.6)
    hint = f"; did you mean {close[0]!r}?" if close else (
        "; a path names a scenario field, e.g. 'atmosphere.rho_ref', "
        "'tether.segments[*].diameter', 'orbit.r_periapsis', 'initial.alpha0_deg'")
    return ModelError(f"{path}: {problem}{hint}")


def parse_path(path: str, spec: Mapping) -> _Path:
    """Check ``path`` against the base ``spec``; ModelError (with a did-you-mean) if bad."""
    if not isinstance(path, str) or not path:
        raise ModelError(f"{path!r}: a parameter path must be a non-empty string")
    parts = path.split(".")
    tokens = []
    for part in parts:
        m = _TOKEN.match(part)
        if not m:
            raise _path_error(path, f"cannot read {part!r} (names, [i] or [*] only)", spec)
        idx = m.group(2)
        tokens.append((m.group(1), None if idx is None else ("*" if idx == "*" else int(idx))))
    head = tokens[0][0]
    if path == "tether.n_rods":
        _uniform_segments(spec["params"]["tether"])  # fails early if not uniform
        return _Path(path, "params", tuple(tokens), n_rods=True)
    if head in ("orbit", "initial", "simulation"):
        allowed = {"orbit": _ORBIT_KEYS, "initial": _INITIAL_KEYS,
                   "simulation": _SIM_KEYS}[head]
        if len(tokens) != 2 or tokens[1][1] is not None:
            raise _path_error(path, f"{head} takes one key, e.g. {head}.{allowed[1]}", spec)
        key = tokens[1][0]
        degrees = False
        if key.endswith("_deg") and f"{head}.{key[:-4]}" in _ANGLE_PATHS:
            key, degrees = key[:-4], True
        if key not in allowed:
            raise _path_error(path, f"unknown {head} key", spec)
        return _Path(path, head, ((key, None),), degrees=degrees)
    if head not in _MODEL_SECTIONS:
        raise _path_error(path, "unknown section", spec)
    node: Any = spec["params"]
    where = ""
    for i, (name, idx) in enumerate(tokens):
        where = f"{where}.{name}" if where else name
        if not isinstance(node, Mapping):
            raise _path_error(path, f"{where.rsplit('.', 1)[0]} is a value, not a table", spec)
        if name not in node:
            what = "not in the base scenario" if i == 0 else "unknown key"
            if i == 0 and head == "atmosphere":
                what = "the base scenario is in vacuum (no atmosphere section)"
            raise _path_error(path, what, spec)
        node = node[name]
        if idx is not None:
            if not isinstance(node, list):
                raise _path_error(path, f"{where} is not a list; drop the [{idx}]", spec)
            if idx != "*" and not 0 <= idx < len(node):
                raise _path_error(path, f"{where} has {len(node)} entries (0-based index)",
                                  spec)
            node = node[0] if idx == "*" else node[idx]
            where += f"[{idx}]"
    if isinstance(node, Mapping):
        raise _path_error(path, "names a table; name one of its values", spec)
    if isinstance(node, list) and node and isinstance(node[0], Mapping):
        raise _path_error(path, "names a list of tables; use [i] or [*] and a key", spec)
    return _Path(path, "params", tuple(tokens))


def _base_value(parsed: _Path, spec: Mapping):
    """The value a parsed model path (``section == "params"``) has in the base
    ``spec`` (for ``[*]``, the first entry's)."""
    node: Any = spec["params"]
    for name, idx in parsed.tokens:
        node = node[name]
        if idx is not None:
            node = node[0 if idx == "*" else idx]
    return node


def _set_in(node, tokens, value, path: str = ""):
    (name, idx), rest = tokens[0], tokens[1:]
    if idx is None:
        if rest:
            _set_in(node[name], rest, value, path)
        else:
            node[name] = copy.deepcopy(value)
        return
    seq = node[name]
    if idx != "*" and not idx < len(seq):  # the base had it; a re-cut tether may not
        raise ModelError(f"{path}: this member's {name} has {len(seq)} entries (0-based "
                         f"index), fewer than the base's; with tether.n_rods swept, set "
                         f"every rod with {name}[*]")
    for j in (range(len(seq)) if idx == "*" else [idx]):
        if rest:
            _set_in(seq[j], rest, value, path)
        else:
            seq[j] = copy.deepcopy(value)


_SEG_KEYS = ("mass", "length", "diameter", "unstretched", "stiffness", "damping")


def _uniform_segments(tether: Mapping) -> dict:
    segs = tether["segments"]
    first = segs[0]
    for i, s in enumerate(segs[1:], start=1):
        for key in _SEG_KEYS:
            if not math.isclose(float(s[key]), float(first[key]), rel_tol=1e-9, abs_tol=0.0):
                raise ModelError(
                    f"tether.n_rods: the base tether is not uniform (segments[{i}].{key} = "
                    f"{s[key]!r}, segments[0].{key} = {first[key]!r}), so there is no single "
                    "tether to re-cut; vary tether.segments[...] instead")
    return first


def _rebuild_n_rods(tether: dict, n_new) -> dict:
    """The same uniform tether cut into ``n_new`` rods (module doc for what is kept)."""
    if isinstance(n_new, bool) or not float(n_new).is_integer() or int(n_new) < 1:
        raise ModelError(f"tether.n_rods: {n_new!r}; give a whole number of rods >= 1")
    n_new = int(n_new)
    from aerotether.model.schema import MAX_RODS

    if n_new > MAX_RODS:  # (the segments check said it of tether.segments, not swept)
        raise ModelError(f"tether.n_rods: {n_new} rods; at most {MAX_RODS}")
    seg = _uniform_segments(tether)
    n_old = len(tether["segments"])
    r = n_old / n_new
    new = {
        "mass": float(seg["mass"]) * r,
        "length": float(seg["length"]) * r,
        "diameter": float(seg["diameter"]),
        "unstretched": float(seg["unstretched"]) * r,
        "stiffness": float(seg["stiffness"]) / r,  # E A N / L
        "damping": float(seg["damping"]) / r,  # c_i / N fixed
    }
    out = copy.deepcopy(tether)
    out["segments"] = [dict(new) for _ in range(n_new)]
    return out


#: Scenario keys that give the same quantity as another (the orbit's size)
_SAME_QUANTITY = {("orbit", "r_apoapsis"): ("orbit", "a")}


def _check_distinct_targets(paths: Mapping[str, _Path]) -> None:
    """Refuse two swept paths that set the same value (``initial.alpha0``
    and ``initial.alpha0_deg``; ``orbit.a`` and ``orbit.r_apoapsis``;
    ``tether.segments[*].mass`` and ``tether.segments[0].mass``): one would
    silently win over the other in every member."""
    items = list(paths.items())
    for i, (p1, a) in enumerate(items):
        for p2, b in items[i + 1:]:
            if a.section != b.section:
                continue
            if a.section == "params":
                same = a.n_rods == b.n_rods and (a.n_rods or (
                    len(a.tokens) == len(b.tokens) and all(
                        n1 == n2 and (i1 == i2 or "*" in (i1, i2))
                        for (n1, i1), (n2, i2) in zip(a.tokens, b.tokens))))
            else:
                ka, kb = ((x.section, x.tokens[0][0]) for x in (a, b))
                same = _SAME_QUANTITY.get(ka, ka) == _SAME_QUANTITY.get(kb, kb)
            if same:
                raise ModelError(f"{p1} and {p2}: both set the same value, so one would be "
                                 "ignored in every member; sweep one of them")


def _check_rod_indices(parsed: Mapping[str, _Path], members) -> None:
    """With ``tether.n_rods`` swept, refuse before flying a ``segments[i]``
    path that some member's re-cut tether does not reach (each such member
    would fail alike)."""
    n_path = next((p for p, x in parsed.items() if x.n_rods), None)
    if n_path is None:
        return
    for p, x in parsed.items():
        idx = [i for name, i in x.tokens if name == "segments" and isinstance(i, int)]
        if not idx:
            continue
        few = [m[n_path] for m in members
               if isinstance(m[n_path], numbers.Real) and not isinstance(m[n_path], bool)
               and m[n_path] <= idx[0]]
        if few:
            raise ModelError(f"{p}: a member with {n_path} = {min(few)!r} has no segment "
                             f"[{idx[0]}] (0-based); set every rod with segments[*], or "
                             f"sweep {n_path} over values above {idx[0]}")


def apply_overrides(spec: Mapping, overrides: Mapping[str, Any]) -> dict:
    """A new scenario spec with each ``path: value`` applied (``tether.n_rods`` first)."""
    out = plain_copy(dict(spec))
    parsed = [(parse_path(p, spec), plain_value(v)) for p, v in overrides.items()]
    parsed.sort(key=lambda pv: not pv[0].n_rods)  # stable: n_rods first
    for path, value in parsed:
        if path.n_rods:
            out["params"]["tether"] = _rebuild_n_rods(out["params"]["tether"], value)
            continue
        if path.section == "params":
            _set_in(out["params"], path.tokens, value, path.text)
        else:
            key = path.tokens[0][0]
            sec = out[path.section]
            if path.degrees:  # the scenario converts (and range-checks) <key>_deg itself
                sec.pop(key, None)
                key += "_deg"
            else:  # a value in rad replaces the base's in degrees
                sec.pop(key + "_deg", None)
            sec[key] = value
            if path.section == "orbit" and key in ("a", "r_apoapsis"):
                sec.pop("r_apoapsis" if key == "a" else "a", None)
    return out


def member_scenario(base, overrides: Mapping[str, Any]):
    """The base Scenario (or spec dict) with ``overrides`` applied, as a new Scenario."""
    spec = _base_spec(base)
    return _spec_scenario(apply_overrides(spec, overrides), copy_spec=False)  # a fresh copy


# ---------------------------------------------------------------------------
# Expansion and the sweep's definition
# ---------------------------------------------------------------------------


def _draw(rng, path: str, how, n: int) -> list:
    if isinstance(how, (list, tuple)) and how and isinstance(how[0], str):
        kind, *args = how
        try:
            args = [float(a) for a in args]
        except (TypeError, ValueError):
            raise ModelError(f"samples[{path!r}]: {how!r}; the parameters must be numbers")
        if len(args) == 2 and kind in ("lognormal", "uniform", "normal"):
            if not all(math.isfinite(a) for a in args):
                raise ModelError(f"samples[{path!r}]: {how!r}; the parameters must be finite")
            if kind == "uniform" and not args[0] <= args[1]:
                raise ModelError(f"samples[{path!r}]: {how!r}; give ('uniform', lo, hi) with "
                                 "lo <= hi")
            if kind != "uniform" and args[1] < 0:
                raise ModelError(f"samples[{path!r}]: {how!r}; the spread (the second "
                                 "parameter: sigma or sd) must be >= 0")
        if kind == "lognormal" and len(args) == 2:
            return rng.lognormal(args[0], args[1], n).tolist()
        if kind == "uniform" and len(args) == 2:
            return rng.uniform(args[0], args[1], n).tolist()
        if kind == "normal" and len(args) == 2:
            return rng.normal(args[0], args[1], n).tolist()
        raise ModelError(f"samples[{path!r}]: {how!r}; use ('lognormal', mean, sigma), "
                         "('uniform', lo, hi), ('normal', mu, sd) or an array of values")
    values = plain_value(list(np.asarray(how).ravel()) if isinstance(how, np.ndarray) else how)
    if not isinstance(values, list) or len(values) != n:
        got = len(values) if isinstance(values, list) else type(values).__name__
        raise ModelError(f"samples[{path!r}]: an array of values must have n_samples = {n} "
                         f"entries; got {got}")
    return values


def _warn_linear_lognormal(parsed: _Path, how, spec: Mapping) -> None:
    """A PlausibilityWarning for ('lognormal', mean, sigma) whose mean is
    about the base value itself, not its log (the audit's ('lognormal',
    1.46e-5, 0.1) drew densities of 1 kg/m^3 for a base of 1.46e-5)."""
    if not (isinstance(how, (list, tuple)) and len(how) == 3 and how[0] == "lognormal"):
        return
    path = parsed.text
    if parsed.section != "params" or parsed.n_rods:
        return
    node = _base_value(parsed, spec)
    mean, sigma = float(how[1]), float(how[2])
    if not isinstance(node, (int, float)) or isinstance(node, bool) or not node > 0:
        return
    base, median = float(node), math.exp(min(mean, 700.0))
    if abs(mean / base - 1.0) < 0.5 and not 1e-2 <= median / base <= 1e2:
        warn_plausibility(
            f"samples[{path!r}]: ('lognormal', {mean:g}, {sigma:g}) draws around "
            f"e^{mean:g} = {median:.4g} (the mean is that of log(value)), {median / base:.2g} "
            f"times the base's {base:g}; for a median of {base:g} give ('lognormal', "
            f"{math.log(base):.4f}, {sigma:g})")


def _n_from_arrays(samples: Mapping) -> int | None:
    for how in samples.values():
        if not (isinstance(how, (list, tuple)) and how and isinstance(how[0], str)):
            return len(np.ravel(np.asarray(how, dtype=object)))
    return None


@dataclass(frozen=True)
class SweepPlan:
    """The expanded sweep: every member's overrides, and the sweep's identity.

    ``members[i]`` is the ``{path: value}`` of member ``i``; ``grid`` holds
    the axis values; ``definition`` is JSON-ready and ``digest`` its SHA-256
    (the checkpoint identity).
    """

    base: dict
    columns: tuple
    grid: dict
    samples: dict
    n_samples: int | None
    seed: int | None
    members: tuple
    definition: dict = field(repr=False)
    digest: str = ""

    def __len__(self) -> int:
        return len(self.members)


def plan_sweep(base, grid=None, samples=None, *, n_samples=None, seed=None) -> SweepPlan:
    """Expand a sweep (see :func:`sweep`) without running it; bad paths raise here."""
    spec = _base_spec(base)
    grid = dict(grid or {})
    samples = dict(samples or {})
    if not grid and not samples:
        raise ModelError("sweep: give a grid {path: values} and/or samples {path: distribution}")
    both = set(grid) & set(samples)
    if both:
        raise ModelError(f"{min(both)}: in both grid and samples; give it once")
    parsed = {p: parse_path(p, spec) for p in list(grid) + list(samples)}
    _check_distinct_targets(parsed)
    axes = {}
    for p, values in grid.items():
        vals = plain_value(list(np.asarray(values).ravel()) if isinstance(values, np.ndarray)
                      else values)
        if isinstance(vals, (str, bytes)) or not isinstance(vals, Iterable):
            raise ModelError(f"grid[{p!r}]: give a list of values, got {values!r}")
        vals = [plain_value(v) for v in vals]
        if not vals:
            raise ModelError(f"grid[{p!r}]: no values")
        seen: dict[str, Any] = {}
        for v in vals:  # a repeated value flies twice and makes the grid ragged
            key = _canonical_json(v)
            if key in seen:
                raise ModelError(f"grid[{p!r}]: {v!r} appears twice; give each value once")
            seen[key] = v
        axes[p] = vals
    drawn: dict[str, list] = {}
    if samples:
        if n_samples is None:
            n_samples = _n_from_arrays(samples)
            if n_samples is None:
                raise ModelError("n_samples: give the number of Monte Carlo members")
        if isinstance(n_samples, bool) or int(n_samples) != n_samples or n_samples < 1:
            raise ModelError(f"n_samples: {n_samples!r}; give a whole number >= 1")
        n_samples = int(n_samples)
        if seed is None:
            seed = int(np.random.SeedSequence().entropy % (2**63))
        elif isinstance(seed, float) and seed.is_integer() and seed >= 0:
            seed = int(seed)  # 2.0 is 2, as a TOML file's seed = 2.0 is for the CLI
        elif not (isinstance(seed, numbers.Integral) and not isinstance(seed, bool)
                  and seed >= 0):  # 1.5 was truncated to 1, -1 reached numpy's own error
            raise ModelError(f"seed: {seed!r}; give a whole number >= 0")
        rng = np.random.Generator(np.random.PCG64(int(seed)))
        for p, how in samples.items():
            drawn[p] = _draw(rng, p, how, n_samples)
            _warn_linear_lognormal(parsed[p], how, spec)
    elif n_samples is not None:
        raise ModelError("n_samples: only with samples= (a Monte Carlo sweep)")
    grid_points = list(itertools.product(*axes.values())) if axes else [()]
    members = []
    for g in grid_points:
        point = dict(zip(axes, g))
        for s in range(n_samples if samples else 1):
            m = dict(point)
            for p in drawn:
                m[p] = drawn[p][s]
            members.append(m)
    columns = tuple(axes) + tuple(drawn)
    _check_rod_indices(parsed, members)
    definition = {
        "format": _FORMAT,
        "base": {k: spec[k] for k in ("params", "orbit", "initial", "simulation")},
        "grid": axes,
        "samples": {p: plain_value(list(h)) if isinstance(h, (tuple, list, np.ndarray)) else h
                    for p, h in samples.items()},
        "n_samples": n_samples if samples else None,
        "seed": int(seed) if samples else None,
        "columns": list(columns),
        "members": hashlib.sha256(_canonical_json(members).encode()).hexdigest(),
        "n_members": len(members),
    }
    digest = hashlib.sha256(_canonical_json(definition).encode()).hexdigest()
    return SweepPlan(base=copy.deepcopy(dict(spec)), columns=columns, grid=axes,
                     samples=dict(samples), n_samples=definition["n_samples"],
                     seed=definition["seed"], members=tuple(members), definition=definition,
                     digest=digest)


def _canonical_json(obj) -> str:
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), default=plain_value,
                      allow_nan=True)


def _stored_json(obj) -> str:
    """JSON for the files a sweep writes: keys in their own order, because the
    order of ``samples`` is the order of the draws (sorted keys gave a
    definition that, run again, drew different values)."""
    return json.dumps(obj, separators=(",", ":"), default=plain_value, allow_nan=True)


# ---------------------------------------------------------------------------
# Running members
# ---------------------------------------------------------------------------


def measure(scenario, traj, *, extremes: Mapping | None = None) -> dict:
    """Reduce a trajectory (``.t`` (K,), ``.y`` (2n, K)) to the row metrics (module doc).

    Lowest altitudes and peaks are :func:`aerotether.analysis.extremes`:
    over the samples and, for a run with an output grid (``n_output``),
    over every accepted step too. ``outcome`` is ``impact`` when the
    trajectory reports a surface event or a body's altitude reaches zero;
    otherwise left to the e rule. ``extremes``: the trajectory's, if the
    caller has them already (``traj.analysis.extremes``).
    """
    from aerotether.analysis import derived as analysis
    from aerotether.geometry.kinematics import kinematics
    from aerotether.geometry.orbits import eccentricity_inclination

    params = scenario.params
    t = np.atleast_1d(np.asarray(traj.t, dtype=float))
    y = np.asarray(traj.y, dtype=float)
    n2 = 2 * (9 + 3 * len(params["tether"]["segments"]))  # 2n, SPEC §3
    if y.ndim == 2 and y.shape[0] != n2 and y.shape[1] == n2:
        y = y.T
    y = y.reshape(n2, -1)
    core = getattr(_scenario_system(scenario), "_core", None)
    core = core if hasattr(core, "sample_summary") else None
    ex = extremes if extremes is not None else analysis.fold_extremes(
        analysis.sample_extremes(params, y, t, core=core),
        (getattr(traj, "settings", None) or {}).get("step_extrema"))
    ends = [0, -1] if t.size else []
    if core is not None:  # the c.m. at the two ends (the Rust chain walk)
        s = core.sample_summary(t[ends], y[:, ends])
        cm_r, cm_v = s["cm_r"], s["cm_v"]
    else:
        kin = kinematics(params, y[:, ends], t[ends])
        cm_r, cm_v = np.asarray(kin.cm_r).reshape(3, -1), np.asarray(kin.cm_v).reshape(3, -1)
    e, inc = eccentricity_inclination(cm_r, cm_v, float(params["planet"]["mu"]))
    e, inc = np.atleast_1d(e), np.atleast_1d(inc)
    radius = float(params["planet"]["radius"])
    row = {
        "e_final": float(e[-1]),
        "delta_i": float(inc[-1] - inc[0]),
        "min_alt_probe": ex["min_probe_radius"][0] - radius,
        "min_alt_orbiter": ex["min_orbiter_radius"][0] - radius,
        "peak_tension": ex["max_tension"][0],
        "peak_q_probe": ex["max_probe_q"][0],
        "t_final": float(t[-1]),
        "tension_ratio": _tension_ratio(ex["max_tension"][0], scenario),
    }
    if _reports_surface(traj) or min(row["min_alt_probe"], row["min_alt_orbiter"]) <= 0.0:
        row["outcome"] = "impact"
    elif pass_undecided(params, traj, cm_r[:, -1], cm_v[:, -1]):
        row["outcome"] = "undecided"
    return row


def _tension_ratio(peak: float, scenario) -> float:
    """``peak`` (N) over the scenario's ``simulation.tension_limit``; NaN
    when it sets none (or is not a Scenario)."""
    limit = (getattr(scenario, "simulation", None) or {}).get("tension_limit")
    return float(peak) / float(limit) if limit else math.nan


#: Why a pass is undecided, as the messages say it (:func:`pass_undecided`).
NOT_THROUGH = "the c.m. still in, or not yet through, the atmosphere"


def pass_undecided(params, traj, r_end, v_end) -> bool:
    """Whether the atmospheric pass is not over when the run ends, so that
    e_final is not yet the pass's outcome: the c.m. is still inside the
    atmosphere (below ``simulation.atmosphere_top``), or above it but still
    coming in (r · v < 0), and no ``atmosphere_exit`` was recorded. Never in
    vacuum."""
    from aerotether.flight.events import atmosphere_top

    top = atmosphere_top(params)
    if top is None:
        return False
    exits = (getattr(traj, "events", None) or {}).get("atmosphere_exit")
    if exits is not None and np.size(exits):
        return False
    r_end, v_end = np.asarray(r_end, dtype=float), np.asarray(v_end, dtype=float)
    altitude = float(np.linalg.norm(r_end)) - float(params["planet"]["radius"])
    return altitude < top or float(r_end @ v_end) < 0.0


def _scenario_system(scenario):
    """The scenario's System if it is built or buildable, else None."""
    try:
        return scenario.system
    except Exception:  # noqa: BLE001 - only picks the faster summary path
        return None


def _reports_surface(traj) -> bool:
    """Whether a trajectory says a terminal surface/impact event ended it."""
    for name in ("event", "terminal_event", "stop_reason", "reason", "status_message",
                 "message", "termination"):
        v = getattr(traj, name, None)
        if isinstance(v, str) and any(w in v.lower() for w in ("surface", "impact")):
            return True
    events = getattr(traj, "events", None)
    if isinstance(events, Mapping):
        for k, v in events.items():
            if any(w in str(k).lower() for w in ("surface", "impact")) and np.size(
                    getattr(v, "t", v)) > 0:
                return True
    return False


@dataclass(frozen=True)
class ScenarioRunner:
    """The default member runner: fly ``scenario.run()`` and :func:`measure` it.

    ``engine`` ("auto" = the scenario's own setting) is passed on to
    ``Scenario.run(engine=...)`` otherwise.
    """

    engine: str = "auto"

    def __call__(self, scenario) -> dict:
        kw = {} if self.engine in (None, "auto") else {"engine": self.engine}
        return measure(scenario, scenario.run(**kw))


def native_batch():
    """The Rust batch integrator when the extension provides one, else None.

    Returns ``aerotether.simulation.simulate_scenarios``: ``batch(scenarios)
    -> list[Trajectory | Exception]``, each scenario flown as
    ``Scenario.run()`` would (same settings, built-in events), the members
    integrated by ``_core.integrate_batch`` on all cores (rayon, GIL
    released, one solver and workspace per member).  :func:`run_chunk`
    hands it a whole chunk; a scenario whose ``simulation.engine`` is
    "scipy" (or whose method is not DOP853) is flown by scipy instead.
    """
    try:
        from aerotether import _core
        from aerotether.flight.batch import simulate_scenarios
    except ImportError:
        return None
    if not hasattr(_core, "integrate_batch"):
        return None
    return simulate_scenarios


def _nan_row() -> dict:
    return {k: math.nan for k in METRICS}


def _finish_row(mid: int, inputs: Mapping, result, scenario, t0: float) -> dict:
    row = {"member": int(mid), **{k: plain_value(v) for k, v in inputs.items()}}
    row.update(outcome="error", message="", **_nan_row())
    if hasattr(result, "t") and hasattr(result, "y") and not isinstance(result, Mapping):
        result = measure(scenario, result)
    if not isinstance(result, Mapping):
        raise TypeError(f"runner returned {type(result).__name__}; expected a mapping of "
                        f"metrics ({', '.join(METRICS)}) or a Trajectory")
    extra = {k: plain_value(v) for k, v in result.items() if k not in ("outcome", "message")}
    row.update(extra)
    outcome = result.get("outcome")
    if outcome is None:
        e = float(row["e_final"])
        if math.isnan(e):
            raise ValueError("runner gave neither an outcome nor e_final")
        alts = [float(row[k]) for k in ("min_alt_probe", "min_alt_orbiter")]
        outcome = "impact" if any(a <= 0.0 for a in alts) else (
            "captured" if e < 1.0 else "escaped")
    if outcome not in OUTCOMES:
        raise ValueError(f"runner gave outcome {outcome!r}; expected one of {OUTCOMES}")
    row["outcome"] = outcome
    row["message"] = str(result.get("message") or "")
    row["run_time"] = time.perf_counter() - t0
    return row


def _error_row(mid: int, inputs: Mapping, exc: BaseException, t0: float) -> dict:
    row = {"member": int(mid), **{k: plain_value(v) for k, v in inputs.items()}}
    msg = str(exc)
    row.update(outcome="error", message=f"{type(exc).__name__}: {msg}" if msg
               else type(exc).__name__, **_nan_row())
    row["run_time"] = time.perf_counter() - t0
    return row


@dataclass(frozen=True)
class Chunk:
    """A task: some members of one sweep (plain data, picklable)."""

    base: dict
    members: tuple  # ((member id, {path: value}), ...)
    runner: Any = None  # None: ScenarioRunner(engine)
    engine: str = "auto"
    threads: Any = None  # Rust batch threads (None: all cores of the machine running it)


def run_member(base: Mapping, mid: int, overrides: Mapping, runner: Callable) -> dict:
    """One row; every exception becomes an ``error`` row (never raised)."""
    t0 = time.perf_counter()
    try:
        scn = member_scenario(base, overrides)
        return _finish_row(mid, overrides, runner(scn), scn, t0)
    except Exception as exc:  # noqa: BLE001 - a failed member must not stop the sweep
        return _error_row(mid, overrides, exc, t0)


def run_chunk(chunk: Chunk) -> list[dict]:
    """Run a chunk's members (on a worker); returns their rows in chunk order."""
    if chunk.runner is None and chunk.engine in ("auto", "native"):
        batch = native_batch()
        if batch is not None:
            return _run_chunk_native(chunk, batch)
        if chunk.engine == "native":
            return [_error_row(mid, ov, RuntimeError(
                "engine='native': this build of aerotether._core has no batch integrator"),
                time.perf_counter()) for mid, ov in chunk.members]
    runner = chunk.runner if chunk.runner is not None else ScenarioRunner(
        "auto" if chunk.engine == "native" else chunk.engine)
    return [run_member(chunk.base, mid, ov, runner) for mid, ov in chunk.members]


def _run_chunk_native(chunk: Chunk, batch) -> list[dict]:
    """All of a chunk's members in one batch call (rayon-parallel in Rust).

    Rows are those :func:`run_member` would give (the same :func:`measure`
    of each trajectory; a member's exception, e.g. IntegrationError, is its
    ``error`` row); ``run_time`` is the member's share of the batch's wall
    time plus its own measuring."""
    prep = _prepare_native(chunk)
    return _finish_native(chunk, prep, _fly_native(prep, batch, chunk.threads))


@dataclass
class _Prepared:
    """A chunk's members built for the batch: scenarios with their System and
    initial state computed (the Python work before the flight)."""

    seconds: float  # spent building them
    rows: dict  # member id -> error row (members that could not be built)
    scns: list  # (member id, overrides, Scenario)


def _prepare_native(chunk: Chunk) -> _Prepared:
    t0 = time.perf_counter()
    rows: dict[int, dict] = {}
    scns = []
    for mid, ov in chunk.members:
        try:
            scn = member_scenario(chunk.base, ov)
            _ = (scn.system, scn.y0)  # built here, not inside the flight
            scns.append((mid, ov, scn))
        except Exception as exc:  # noqa: BLE001
            rows[mid] = _error_row(mid, ov, exc, t0)
    return _Prepared(time.perf_counter() - t0, rows, scns)


def _fly_native(prep: _Prepared, batch, threads):
    """(results, seconds) of the batch call, or the exception it raised."""
    t0 = time.perf_counter()
    try:
        results = list(batch([s for _, _, s in prep.scns], n_threads=threads))
        if len(results) != len(prep.scns):
            raise RuntimeError(f"batch returned {len(results)} results for {len(prep.scns)} "
                               "members")
    except Exception as exc:  # noqa: BLE001 - handled per member in _finish_native
        return exc
    return results, time.perf_counter() - t0


def _finish_native(chunk: Chunk, prep: _Prepared, flown) -> list[dict]:
    if isinstance(flown, BaseException):  # the whole call failed: per member instead
        return [run_member(chunk.base, mid, ov, ScenarioRunner("auto"))
                for mid, ov in chunk.members]
    results, flight = flown
    rows = dict(prep.rows)
    share = (prep.seconds + flight) / max(1, len(prep.scns))  # of building and flying
    for (mid, ov, scn), res in zip(prep.scns, results):
        t1 = time.perf_counter()
        try:
            if isinstance(res, BaseException):
                raise res
            row = _finish_row(mid, ov, res, scn, t1)
            row["run_time"] += share
            rows[mid] = row
        except Exception as exc:  # noqa: BLE001
            rows[mid] = _error_row(mid, ov, exc, t1)
    return [rows[mid] for mid, _ in chunk.members]


@contextlib.contextmanager
def _cancel_flights_on_interrupt():
    """On Ctrl-C in this (main) thread, stop the flights the helper threads
    are running (signals never reach them), so the pool shuts down at once;
    finished chunks are already handed on (and checkpointed)."""
    try:
        yield
    except KeyboardInterrupt:
        from aerotether import _core

        _core.cancel_running()
        raise


def _drive_native_pipelined(chunks, on_rows, threads: int) -> None:
    """The chunks in this process with the Python work overlapped and the
    cores kept busy to the last member: each member is built here, then
    flown on its own (a one-thread Rust batch call, GIL released) by a pool
    of ``threads`` helper threads as soon as it is built, while this thread
    builds the next members and measures finished ones. A chunk's rows are
    handed on, in chunk order, once all of its members have landed.

    (Flying a whole chunk per batch call instead left a core idle while the
    chunk's last member finished, up to one flight per chunk: 8-member chunks
    on 2 cores ran ~15 % over the ideal.)"""
    batch = native_batch()

    def finish(flights):  # [(single-member chunk, prepared, future), ...] of one chunk
        rows = []
        for single, prep, fut in flights:
            rows += _finish_native(single, prep, fut.result())
        on_rows(rows)

    pending = None
    with ThreadPoolExecutor(max_workers=max(1, threads)) as ex, _cancel_flights_on_interrupt():
        for c in chunks:
            flights = []
            for single in _singletons(c):
                prep = _prepare_native(single)
                flights.append((single, prep, ex.submit(_fly_native, prep, batch, 1)))
            if pending is not None:
                finish(pending)
            pending = flights
        if pending is not None:
            finish(pending)


# ---------------------------------------------------------------------------
# Checkpoints
# ---------------------------------------------------------------------------


class _Checkpoint:
    """``<path>`` (final) and ``<path>.parts/`` (definition + one file per chunk)."""

    def __init__(self, path, plan: SweepPlan, overwrite: bool, flown_by: str = ""):
        self.path = Path(path)
        self.parts = self.path.with_name(self.path.name + ".parts")
        self.plan = plan
        self.flown_by = flown_by  # the engine (or runner): not the sweep's identity
        self.rows: list[dict] = []
        self._lock = self._take_lock()  # before anything is cleared or read
        try:
            if overwrite:
                self._clear()
            self._open()
        except BaseException:
            self.close()
            raise

    def _take_lock(self):
        """An exclusive lock on ``<path>.lock`` for this sweep's life, so a
        second sweep on the same checkpoint is refused instead of racing the
        first (which removes the parts it is writing). POSIX only."""
        try:
            import fcntl
        except ImportError:  # pragma: no cover - Windows: no lock
            return None
        lock = self.path.with_name(self.path.name + ".lock")
        lock.parent.mkdir(parents=True, exist_ok=True)
        fh = open(lock, "a+")
        try:
            fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            fh.close()
            raise ModelError(f"checkpoint {self.path}: another sweep is running on it (it holds "
                             f"{lock.name}); wait for it to finish, or give another checkpoint "
                             "path (--out)") from None
        return fh

    def close(self) -> None:
        """Release the lock (and remove its file)."""
        fh, self._lock = getattr(self, "_lock", None), None
        if fh is not None:
            Path(fh.name).unlink(missing_ok=True)
            fh.close()

    def _clear(self):
        if self.parts.exists():
            shutil.rmtree(self.parts)
        if self.path.exists():
            self.path.unlink()

    def _mismatch(self, where: Path, other: Mapping) -> ModelError:
        mine, theirs = self.plan.definition, other.get("definition", {})
        diff = sorted(k for k in set(mine) | set(theirs) if mine.get(k) != theirs.get(k))
        what = ", ".join(diff) if diff else "the definition hash"
        return ModelError(
            f"checkpoint {where}: holds a different sweep (differs in {what}); "
            "use another checkpoint path, or overwrite=True (--overwrite) to discard it")

    def _open(self):
        import pyarrow.parquet as pq

        if self.path.exists():
            meta = pq.read_schema(self.path).metadata or {}
            stored = json.loads(meta.get(_META_KEY, b"{}"))
            if stored.get("digest") != self.plan.digest:
                raise self._mismatch(self.path, stored)
            self.rows.extend(_read_rows(self.path))
        self.parts.mkdir(parents=True, exist_ok=True)
        dfile = self.parts / "definition.json"
        before = None
        if dfile.exists():
            stored = json.loads(dfile.read_text())
            if stored.get("digest") != self.plan.digest:
                raise self._mismatch(self.parts, stored)
            before = stored.get("flown_by")
        else:
            _atomic_write_text(dfile, _stored_json(
                {"digest": self.plan.digest, "definition": self.plan.definition,
                 "flown_by": self.flown_by}))
        for f in sorted(self.parts.glob(".tmp-*")):
            f.unlink(missing_ok=True)  # a write that was cut short
        for f in sorted(self.parts.glob("part-*.parquet")):
            self.rows.extend(_read_rows(f))
        if self.rows and before and before != self.flown_by:
            from aerotether.errors import RunWarning, warn_user

            warn_user(f"checkpoint {self.parts}: resumed with {self.flown_by}; its "
                      f"{len(self.rows)} finished members were flown with {before} (the two "
                      "agree to the integration tolerance, not bit for bit)", RunWarning)

    def done_ids(self) -> set[int]:
        return {int(r["member"]) for r in self.rows}

    def append(self, rows: list[dict]) -> None:
        import pandas as pd

        if not rows:
            return
        first = min(int(r["member"]) for r in rows)
        name = f"part-{first:09d}-{uuid.uuid4().hex[:8]}.parquet"
        tmp = self.parts / f".tmp-{name}"
        pd.DataFrame(rows).to_parquet(tmp, index=False)
        _fsync(tmp)
        os.replace(tmp, self.parts / name)

    def consolidate(self, df) -> None:
        tmp = self.path.with_name(f".{self.path.name}.tmp-{uuid.uuid4().hex[:8]}")
        _write_table(df, tmp, self.plan)
        _fsync(tmp)
        os.replace(tmp, self.path)
        shutil.rmtree(self.parts, ignore_errors=True)


def _fsync(path: Path) -> None:
    with open(path, "rb") as f:
        os.fsync(f.fileno())


def _atomic_write_text(path: Path, text: str) -> None:
    tmp = path.with_name(f".tmp-{path.name}-{uuid.uuid4().hex[:8]}")
    tmp.write_text(text)
    os.replace(tmp, path)


def _read_rows(path: Path) -> list[dict]:
    import pandas as pd

    df = pd.read_parquet(path)
    return [{k: plain_value(v) for k, v in r.items()} for r in df.to_dict("records")]


def _write_table(df, path: Path, plan: SweepPlan) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.Table.from_pandas(df, preserve_index=False)
    meta = dict(table.schema.metadata or {})
    meta[_META_KEY] = _stored_json({"digest": plan.digest, "definition": plan.definition,
                                    "grid": plan.grid, "columns": list(plan.columns),
                                    "base_name": _base_name(plan)}).encode()
    pq.write_table(table.replace_schema_metadata(meta), path)


# ---------------------------------------------------------------------------
# The table
# ---------------------------------------------------------------------------


def _table(rows: Iterable[dict], plan: SweepPlan):
    import pandas as pd

    by_id: dict[int, dict] = {}
    for r in rows:
        by_id.setdefault(int(r["member"]), r)  # first finished copy wins
    recs = [by_id[k] for k in sorted(by_id)]
    fixed = ["member", *plan.columns, "outcome", "message", *METRICS]
    seen = dict.fromkeys(fixed)  # ordered: the fixed columns, then a runner's extras
    for r in recs:
        seen.update(dict.fromkeys(r))
    extra = [c for c in seen if c not in {*fixed, "run_time"}]
    # built column by column with the dtypes set here (10x faster than
    # pandas inferring them from the row dicts: the table is built after the
    # last flight, while the other cores wait)
    cols: dict[str, Any] = {}
    for c in (*fixed, *extra, "run_time"):
        vals = [r.get(c, math.nan) for r in recs]
        if c == "member":
            cols[c] = np.array(vals, dtype=np.int64)
        elif c in METRICS or c == "run_time":
            cols[c] = np.array(vals, dtype=np.float64)
        elif c in ("outcome", "message"):
            cols[c] = np.array(["" if v is None or v is math.nan else str(v) for v in vals],
                               dtype=object)
        else:
            cols[c] = vals
    df = pd.DataFrame(cols)
    df.attrs["units"] = {**dict(UNITS), **{c: axis_units(c) for c in plan.columns}}
    df.attrs["sweep"] = _sweep_attrs(plan.digest, plan.grid, plan.columns, plan.definition,
                                     _base_name(plan))
    return df


def _sweep_attrs(digest, grid, columns, definition: Mapping, base_name) -> dict:
    """``df.attrs["sweep"]`` of a sweep table, from its definition: the same
    keys for a table just computed and one read back by :func:`load_sweep`."""
    return {"digest": digest, "grid": grid, "columns": list(columns),
            "seed": definition.get("seed"), "n_samples": definition.get("n_samples"),
            "samples": definition.get("samples", {}),
            "planet_radius": _planet_radius(definition), "base_name": base_name}


def _base_name(plan: SweepPlan) -> str | None:
    """The base scenario's name, for titles (not part of the sweep's identity:
    renaming a scenario file does not change what its members fly)."""
    name = plan.base.get("name")
    return name if isinstance(name, str) else None


def _planet_radius(definition: Mapping) -> float | None:
    """The base scenario's planet radius (m), for altitudes on a corridor map."""
    try:
        return float(definition["base"]["params"]["planet"]["radius"])
    except (KeyError, TypeError, ValueError):
        return None


def _need_data_extra(what: str, parquet: bool) -> None:
    """pandas (and pyarrow for parquet files) or an ImportError that says
    which extra to install, before any work is done."""
    names = ("pandas", "pyarrow") if parquet else ("pandas",)
    for name in names:
        try:
            __import__(name)
        except ImportError as exc:
            raise ImportError(f"{what} needs {' and '.join(names)}: pip install "
                              "'aerotether[data]'") from exc


def load_sweep(path):
    """Read a consolidated sweep parquet file, restoring ``df.attrs["sweep"]``."""
    _need_data_extra("reading a sweep file", parquet=True)
    import pandas as pd
    import pyarrow as pa
    import pyarrow.parquet as pq

    path = Path(path)
    if not path.is_file():
        from aerotether.errors import ModelFileNotFound

        raise ModelFileNotFound(f"{path}: no such file; give the .parquet table written by "
                                "aerotether.sweep (checkpoint=) or `aerotether sweep --out`")
    try:
        df = pd.read_parquet(path)
    except (pa.ArrowException, OSError) as exc:
        raise ModelError(f"{path}: not a parquet file written by aerotether sweep "
                         f"({type(exc).__name__}: {exc})") from exc
    meta = pq.read_schema(path).metadata or {}
    stored = json.loads(meta.get(_META_KEY, b"{}"))
    if stored:
        d = stored.get("definition", {})
        cols = stored.get("columns", [])
        # files before 2026-12-14 stored the keys sorted: back in the sweep's order
        # (for samples, the order of the draws), which "columns" keeps
        def in_order(table):
            return {**{c: table[c] for c in cols if c in table}, **table}

        df.attrs["sweep"] = _sweep_attrs(
            stored.get("digest"), in_order(stored.get("grid", {})), cols,
            {**d, "samples": in_order(d.get("samples", {}))}, stored.get("base_name"))
    return df


def axis_units(path: str) -> str:
    """The SI units of a swept path's values ("m", "deg", "kg/m^3", ...; ""
    if unknown), from its last key: ``*_deg`` paths are in degrees
    (``alpha_dot0_deg`` in deg/s), everything else as the parameter schema
    has it."""
    if path == "tether.n_rods":
        return "1"
    head = path.split(".", 1)[0]
    key = re.sub(r"\[.*?\]", "", path.rsplit(".", 1)[-1])
    if key.endswith("_deg"):
        return "deg/s" if key == "alpha_dot0_deg" else "deg"
    if head in _SECTION_UNITS:
        return _SECTION_UNITS[head].get(key, "")
    return _PARAM_UNITS.get(key, "")


def sweep_dataset(df, grid: Mapping[str, Sequence] | None = None):
    """A grid sweep's table as an ``xarray.Dataset`` over the grid axes.

    Axes come from ``df.attrs["sweep"]["grid"]`` (set by :func:`sweep` and
    :func:`load_sweep`) unless ``grid`` gives them.  Every other column
    becomes a data variable (``outcome``/``message`` as strings).  A Monte
    Carlo sweep over a grid also gets a ``sample`` dimension.
    """

    info = df.attrs.get("sweep", {})
    axes = dict(grid if grid is not None else info.get("grid") or {})
    if not axes:
        raise ModelError("sweep_dataset: this table has no grid axes (a Monte Carlo sweep); "
                         "give grid= or use the DataFrame")
    frame = df.copy()
    dims = list(axes)
    n_s = info.get("n_samples")
    if n_s and len(frame):
        frame["sample"] = frame["member"] % int(n_s)
        dims.append("sample")
    ds = frame.set_index(dims).to_xarray()
    for p, vals in axes.items():
        if len(ds[p]) != len(vals):
            ds = ds.reindex({p: vals})
    units = dict(df.attrs.get("units") or {})  # as the table's columns have them
    units.update({p: u for p in axes if (u := axis_units(p))})
    for name, unit in units.items():
        if name in ds.variables:
            ds[name].attrs["units"] = unit
    return ds.transpose(*dims)


# ---------------------------------------------------------------------------
# Drivers
# ---------------------------------------------------------------------------


def _chunks(plan: SweepPlan, todo: list[int], size: int, runner, engine,
            threads=None) -> list[Chunk]:
    out = []
    for i in range(0, len(todo), size):
        ids = todo[i:i + size]
        out.append(Chunk(base=plan.base, members=tuple((m, plan.members[m]) for m in ids),
                         runner=runner, engine=engine, threads=threads))
    return out


def _singletons(chunk: Chunk) -> list[Chunk]:
    return [Chunk(chunk.base, (m,), chunk.runner, chunk.engine, chunk.threads)
            for m in chunk.members]


def _broken_rows(chunk: Chunk, exc: BaseException) -> list[dict]:
    t0 = time.perf_counter()
    hint = ""
    if type(exc).__name__ == "BrokenProcessPool" and _start_method() != "fork":
        hint = ("; the workers start by re-importing __main__, so a script must run its "
                "sweep under `if __name__ == \"__main__\":`")
    return [_error_row(mid, ov, RuntimeError(f"worker failed running this member: "
                                             f"{type(exc).__name__}: {exc}{hint}"), t0)
            for mid, ov in chunk.members]


def _drive_executor(make_executor, chunks, on_rows, own: bool):
    """Submit every chunk and collect them as they finish.

    A chunk whose task failed (not a member: members never raise) — a worker
    process that died takes every pending task of a ProcessPoolExecutor with
    it — is rerun afterwards member by member, one at a time on a fresh pool,
    so a crash implicates only the member that caused it; that member's row
    is ``error``.
    """
    ex = make_executor()
    suspects: list[Chunk] = []
    try:
        pending = {ex.submit(run_chunk, c): c for c in chunks}
        for fut in as_completed(list(pending)):
            chunk = pending.pop(fut)
            try:
                on_rows(fut.result())
            except Exception:  # noqa: BLE001 - infrastructure, not the member
                suspects.append(chunk)
        for chunk in suspects:
            for single in _singletons(chunk):
                if own and _is_broken(ex):
                    ex.shutdown(wait=False, cancel_futures=True)
                    ex = make_executor()
                try:
                    rows = ex.submit(run_chunk, single).result()
                except Exception as exc:  # noqa: BLE001
                    rows = _broken_rows(single, exc)
                on_rows(rows)
    finally:
        if own:
            ex.shutdown(wait=True, cancel_futures=True)


def _is_broken(ex) -> bool:
    return bool(getattr(ex, "_broken", False))


def _drive_dask(client, chunks, on_rows):
    from distributed import as_completed as dask_as_completed

    futs = {}
    for c in chunks:
        futs[client.submit(run_chunk, c, pure=False)] = c
    ac = dask_as_completed(list(futs))
    for fut in ac:
        chunk = futs.pop(fut)
        try:
            on_rows(fut.result())
        except Exception as exc:  # noqa: BLE001
            if len(chunk.members) > 1:
                for c in _singletons(chunk):
                    f2 = client.submit(run_chunk, c, pure=False)
                    futs[f2] = c
                    ac.add(f2)
            else:
                on_rows(_broken_rows(chunk, exc))
        finally:
            fut.release()


def _start_method() -> str:
    """``fork`` while this process runs a single Python thread (workers start
    at once, and runners defined in ``__main__`` or a notebook work);
    otherwise ``forkserver``/``spawn``, since forking a threaded process can
    deadlock (then a script must guard its sweep with ``if __name__ ==
    "__main__":``).

    The Rust batch runs on a thread pool of each call's own, which ends with
    the call, so no Rust threads outlive it to make a fork unsafe (forking
    was refused whenever the extension had a batch integrator, so every
    unguarded script's scipy sweep with workers >= 2 broke its workers)."""
    import multiprocessing as mp
    import threading

    methods = mp.get_all_start_methods()
    if "fork" in methods and threading.active_count() == 1 and sys.platform != "darwin":
        return "fork"
    return "forkserver" if "forkserver" in methods else "spawn"


def _die_with(parent: int) -> None:
    """A forked pool worker's initializer (Linux): be sent SIGTERM when the
    sweep's process dies, so a sweep killed with SIGKILL leaves no workers
    behind (they kept flying, holding its stdout, for minutes); and exit at
    once if it died before this ran."""
    try:
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):  # not Linux: workers end when their queue closes
        return
    if os.getppid() != parent:
        os._exit(1)


def _pool_factory(workers: int):
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor

    method = _start_method()
    ctx = mp.get_context(method)
    if method != "fork":  # forkserver's workers are the server's children, not ours
        return lambda: ProcessPoolExecutor(max_workers=workers, mp_context=ctx)
    return lambda: ProcessPoolExecutor(max_workers=workers, mp_context=ctx,
                                       initializer=_die_with, initargs=(os.getpid(),))


def sweep(base, grid=None, samples=None, *, n_samples=None, seed=None, checkpoint=None,
          overwrite=False, client=None, executor: Executor | None = None, workers=None,
          chunk_size=None, progress=True, runner=None, engine="auto"):
    """Fly every member of a grid and/or Monte Carlo sweep; one row each (module doc).

    Parameters
    ----------
    base : Scenario
        What every member starts from.
    grid : {path: values}, optional
        Full Cartesian product over the paths (first path slowest).
    samples : {path: ("lognormal", mean, sigma) | ("uniform", lo, hi) |
              ("normal", mu, sd) | values}, optional
        Monte Carlo draws from ``Generator(PCG64(seed))``.
    n_samples, seed : int
        Number of draws, and the seed (required to resume a checkpointed
        Monte Carlo sweep; drawn at random and recorded otherwise).
    checkpoint : path, optional
        Parquet file; finished chunks go to ``<checkpoint>.parts/`` as they
        complete and a rerun of the same call resumes (module doc). A sweep
        holds ``<checkpoint>.lock`` while it runs: a second one on the same
        checkpoint is refused.
    overwrite : bool
        Discard a checkpoint of a different (or the same) sweep.
    client : dask.distributed.Client, optional
        Run chunks as Dask tasks on its workers.
    executor : concurrent.futures.Executor, optional
        Run chunks on it (you own its lifetime).
    workers : int, optional
        Local processes (default: all cores); 1 runs in this process.  With
        the Rust batch integrator (``engine="auto"``/``"native"``) the
        members run in this process on ``workers`` threads instead: each
        member is flown in Rust (GIL released) by one of ``workers`` helper
        threads as soon as this thread has built it, while this thread builds
        the next ones and measures finished ones.
    chunk_size : int, optional
        Members per task (default: ~4 tasks per worker, at most 16 members;
        with the Rust batch in this process, at least 4 members per thread,
        up to 1/20 of the sweep (at most 256)). A chunk is also the unit of
        the checkpoint and of the bar's steps.
    progress : bool
        tqdm bar, or a stderr line without tqdm.
    runner : callable(Scenario) -> mapping, optional
        Replaces :class:`ScenarioRunner` (must be picklable for other processes).
    engine : str
        "auto": the Rust batch integrator when present, else the scenario's
        own engine; "native": require the batch integrator; any other value
        is passed to ``Scenario.run(engine=...)``.

    Returns
    -------
    pandas.DataFrame
        One row per member, sorted by ``member``; ``df.attrs["sweep"]``
        describes the sweep (:func:`sweep_dataset` and the corridor map use
        it): ``grid``, ``columns``, ``seed``, ``n_samples``, ``samples``,
        ``digest`` (the checkpoint identity), ``planet_radius`` (m, the
        base's) and ``base_name`` (the base scenario's name, or None).
    """
    if engine not in SWEEP_ENGINES:
        raise ModelError(f"engine: {engine!r}; use one of "
                         f"{', '.join(repr(e) for e in SWEEP_ENGINES)} (module doc)")
    _need_data_extra("aerotether.sweep", parquet=checkpoint is not None)
    plan = plan_sweep(base, grid, samples, n_samples=n_samples, seed=seed)
    if checkpoint is not None and plan.samples and seed is None:
        raise ModelError("seed: a checkpointed Monte Carlo sweep needs a seed, or a rerun "
                         "could not draw the same members")
    if client is not None and executor is not None:
        raise ModelError("sweep: give client= or executor=, not both")
    check_cores(workers, "workers")  # before a checkpoint is made
    if chunk_size is not None and not (
            isinstance(chunk_size, numbers.Real) and not isinstance(chunk_size, bool)
            and float(chunk_size).is_integer() and chunk_size >= 1):
        raise ModelError(f"chunk_size: {chunk_size!r}; give a whole number >= 1")
    flown_by = (f"runner {getattr(runner, '__qualname__', type(runner).__qualname__)}"
                if runner is not None else f"engine={engine!r}")
    ckpt = (_Checkpoint(checkpoint, plan, overwrite, flown_by) if checkpoint is not None
            else None)
    try:
        return _sweep_run(plan, ckpt, workers, client, executor, runner, engine, chunk_size,
                          progress)
    finally:
        if ckpt is not None:
            ckpt.close()


def _sweep_run(plan, ckpt, workers, client, executor, runner, engine, chunk_size, progress):
    """:func:`sweep` once its arguments are checked and its checkpoint opened."""
    rows: list[dict] = list(ckpt.rows) if ckpt else []
    done = ckpt.done_ids() if ckpt else set()
    todo = [m for m in range(len(plan)) if m not in done]

    n_workers = int(workers) if workers else (os.cpu_count() or 1)
    if client is not None:
        try:
            n_workers = max(1, sum(client.nthreads().values()))
        except Exception:  # noqa: BLE001, S110 - only sizes the chunks; keep the default
            pass
    local_native = (client is None and executor is None and runner is None
                    and engine in ("auto", "native") and native_batch() is not None)
    if chunk_size is None:
        if local_native:  # in this process: checkpoint and bar steps as it goes
            chunk_size = max(4 * n_workers, min(256, len(todo) // 20))
        else:
            chunk_size = max(1, min(16, len(todo) // (4 * max(1, n_workers)) or 1))
    chunk_size = int(chunk_size)
    # workers=k on this machine also bounds the Rust batch's threads
    threads = int(workers) if workers and client is None and executor is None else None
    chunks = _chunks(plan, todo, chunk_size, runner, engine, threads)

    bar = MemberProgress(len(plan), len(plan) - len(todo), progress and bool(todo))

    def on_rows(new_rows):
        if ckpt is not None:
            ckpt.append(new_rows)
        rows.extend(new_rows)
        bar.update(len(new_rows))

    try:
        if not chunks:
            pass
        elif client is not None:
            _drive_dask(client, chunks, on_rows)
        elif executor is not None:
            _drive_executor(lambda: executor, chunks, on_rows, own=False)
        elif local_native and n_workers > 1:  # members flown in parallel in Rust
            _drive_native_pipelined(chunks, on_rows, n_workers)
        elif n_workers == 1:
            for c in chunks:  # in this process
                on_rows(run_chunk(c))
        else:
            _drive_executor(_pool_factory(min(n_workers, len(chunks))), chunks, on_rows,
                            own=True)
    finally:
        bar.close()
    df = _table(rows, plan)
    if len(df) != len(plan):  # cannot happen unless a driver lost a chunk
        raise RuntimeError(f"sweep: {len(plan) - len(df)} members missing from the table")
    if ckpt is not None:
        ckpt.consolidate(df)
    _warn_failed(df)
    return df


def _warn_failed(df) -> None:
    """A RunWarning when members failed (``error`` rows): a table of NaNs
    came back without a word, even when every member failed (a swept value
    in km, say). The message counts them and quotes the first."""
    failed = df[df["outcome"] == "error"]
    if len(failed):
        from aerotether.errors import RunWarning, warn_user

        first = failed.iloc[0]
        every = "every member" if len(failed) == len(df) else f"{len(failed)} of {len(df)} members"
        warn_user(f"sweep: {every} failed (outcome 'error', message column); member "
                  f"{int(first['member'])}: {first['message']}", RunWarning)
