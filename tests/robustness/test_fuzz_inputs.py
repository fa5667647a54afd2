"""Property-based fuzzing of the input boundary (docs/conventions.md §3 state layout, §4 schema):
System.from_dict and the System's methods (aerotether.model.system, checked by
aerotether.model.schema and aerotether.model.uniform; the numpy twin
aerotether.reference.System), and aerotether.simulate / simulate_batch
(aerotether.flight) on the Rust engine.

The project's rule for bad input: a :class:`~aerotether.errors.ModelError`
(a ValueError) whose message starts with the offending field's path — never
a Rust panic (``pyo3_runtime.PanicException``, a BaseException), never
another exception type, never a NaN/inf result, never a hang, never a
silently wrong answer. Three boundaries are fuzzed here:

1. ``System.from_dict`` on mutated copies of valid canonical dictionaries
   (the Mars preset, ``uniform_tether`` tethers, a ``tether.uniform`` table,
   a body with a plate): leaves replaced by extreme floats, wrong types,
   keys deleted or added, lists resized or retyped. Property: a System with
   finite canonical parameters, or a ModelError whose message starts with a
   field path that is related to the mutated field (for a single mutation).
   Systems that build are also evaluated at a plausible state.
2. ``rhs``, ``mass_matrix``, ``energy``, ``spring_tensions`` on perturbed
   preset states, states with extreme entries, and states of wrong shape or
   type. Property: a finite result of the right shape, or a ModelError that
   names the entry (``y...``, ``t...``, or a named coordinate singularity).
3. The Rust DOP853 (``simulate(engine="rust")``, ``simulate_batch``) on short
   spans with fuzzed but valid-looking parameters. Property: a Trajectory
   with finite samples, or ModelError/IntegrationError with a message,
   within the wall-clock budget (a step limit, ``max_steps``, bounds every run).

Known findings (inputs that break the rule today) are pinned by the
``test_finding_*`` cases at the bottom, each ``xfail(strict=True)``: they
flip to XPASS (a failure, with xfail_strict) when the code is fixed. The
property tests tolerate exactly those findings (``_KNOWN``), so that they
keep hunting for new ones; when a finding is fixed, delete its xfail case
and its entry in ``_KNOWN``.

Runtime: about 15 s in total on a 2-core machine, examples derandomized
(deterministic in CI). To hunt with more examples locally::

    AEROTETHER_FUZZ_SCALE=20 AEROTETHER_FUZZ_RANDOM=1 python -m pytest tests/robustness/test_fuzz_inputs.py
"""

from __future__ import annotations

import collections
import copy
import functools
import math
import os
import re
import signal
import subprocess
import sys
import time
import warnings

import aerotether as at
import numpy as np
import pytest
from aerotether.errors import IntegrationError, ModelError
from aerotether.model.schema import validate
from aerotether.model.uniform import uniform_tether
from aerotether.flight import default_atol, simulate_batch
from hypothesis import HealthCheck, assume, given, note, settings
from hypothesis import strategies as st

# fuzzed inputs are implausible on purpose: their warnings are expected noise
pytestmark = pytest.mark.filterwarnings("ignore::aerotether.errors.PlausibilityWarning")

# ---------------------------------------------------------------------------
# Settings
# ---------------------------------------------------------------------------

_SCALE = max(1, int(os.environ.get("AEROTETHER_FUZZ_SCALE", "1")))
_RANDOM = os.environ.get("AEROTETHER_FUZZ_RANDOM", "") not in ("", "0")


def _fuzz(max_examples: int, deadline_ms: int | None = 20_000):
    return settings(
        max_examples=max_examples * _SCALE,
        deadline=deadline_ms,
        derandomize=not _RANDOM,
        database=None,
        suppress_health_check=[
            HealthCheck.too_slow,
            HealthCheck.filter_too_much,
            HealthCheck.data_too_large,
        ],
    )


# ---------------------------------------------------------------------------
# Base inputs
# ---------------------------------------------------------------------------


@functools.cache
def _preset():
    sc = at.mars_aerocapture(3)
    return sc.params, tuple(float(v) for v in sc.y0)


def _preset_params() -> dict:
    return copy.deepcopy(_preset()[0])


def _preset_y0() -> np.ndarray:
    return np.array(_preset()[1])


_UNIFORM_ARGS = {"mass": 64.47, "length": 21050.0, "diameter": 1.472e-3,
                 "youngs_modulus": 230e9, "damping_ratio": 0.1, "n_rods": 3}


def _state_for(n_rods: int, stretch: float = 0.0) -> np.ndarray:
    """A plausible state for an N-rod tether: the preset's probe, orbiter and
    rod-1 angles and rates, every rod like rod 1, spring stretch ``stretch``."""
    y3 = _preset_y0()
    n3 = 18
    q3, qd3 = y3[:n3], y3[n3:]
    rod_q, rod_qd = q3[6:9].copy(), qd3[6:9].copy()
    rod_q[2], rod_qd[2] = stretch, 0.0
    q = np.concatenate([q3[:6], np.tile(rod_q, n_rods), q3[15:18]])
    qd = np.concatenate([qd3[:6], np.tile(rod_qd, n_rods), qd3[15:18]])
    return np.concatenate([q, qd])


def _base_dicts():
    """(name, dict) pairs of valid inputs the mutations start from."""
    p = _preset_params()
    out = [("preset", p)]
    u = _preset_params()
    u["tether"] = uniform_tether(**{**_UNIFORM_ARGS, "n_rods": 2, "unstretched_fraction": 0.1})
    out.append(("uniform_tether", u))
    t = _preset_params()
    t["tether"] = {"uniform": dict(_UNIFORM_ARGS, cd=2.2, end_mass=[1000.0, 1000.0])}
    out.append(("tether.uniform", t))
    pl = _preset_params()
    pl["orbiter"]["plate"] = {"area": 10.0, "normal": [1.0, 0.5, 0.0], "center": [0.1, 0.0, 0.0]}
    pl["orbiter"]["sphere"] = {"cd": 1.2, "area": 3.0}
    pl["probe"]["attach_rate"] = [0.0, 0.01, 0.0]
    out.append(("plate", pl))
    return out


# ---------------------------------------------------------------------------
# Known findings (see the test_finding_* cases): tolerated by the properties
# ---------------------------------------------------------------------------

_KNOWN_EXC: dict = {  # open findings that raise a non-ModelError (none is open: int
    # overflow, inertia overflow and the uniform tether's zero division are test_fixed_* cases)
}


_SEEN: collections.Counter = collections.Counter()


def _known(name: str, detail: object = "") -> None:
    """Record that an example hit a known finding (shown by hypothesis on a
    failure; counted for AEROTETHER_FUZZ_REPORT=1)."""
    _SEEN[name] += 1
    note(f"known finding {name}: {detail}")


@pytest.fixture(scope="module", autouse=True)
def _report_known_findings():
    yield
    if os.environ.get("AEROTETHER_FUZZ_REPORT"):
        print("\nknown findings hit by the fuzzers:", dict(_SEEN), file=sys.stderr)


def _known_exc(exc: BaseException) -> str | None:
    for name, test in _KNOWN_EXC.items():
        if test(exc):
            return name
    return None


def _known_message(msg: str, mutated: list | None) -> str | None:
    # no message finding is open, so none is tolerated (the plate-normal and
    # empty-key cases are test_fixed_* cases)
    return None


# ---------------------------------------------------------------------------
# Checks
# ---------------------------------------------------------------------------

_SEG = r"[^\s.\[\]:]*"
_PATH_RE = re.compile(rf"^({_SEG}(\[\d+\])*(\.{_SEG}(\[\d+\])*)*): ")


def _path_of(msg: str) -> list[str] | None:
    """The field path a message starts with, split into components."""
    m = _PATH_RE.match(msg)
    if not m or not m.group(1):
        return None
    return [c for c in re.split(r"[.\[\]]+", m.group(1)) if c != ""]


def _call(fn):
    """(result, None) or (None, exception), catching BaseException (a pyo3
    PanicException is one) but letting KeyboardInterrupt/SystemExit through."""
    try:
        return fn(), None
    except (KeyboardInterrupt, SystemExit):
        raise
    except BaseException as exc:  # noqa: BLE001 - the point is to see everything
        return None, exc


def _fail_exc(what: str, exc: BaseException):
    raise AssertionError(
        f"{what}: {type(exc).__module__}.{type(exc).__name__}: {exc}"
    ) from exc


def _all_finite(obj) -> bool:
    if isinstance(obj, dict):
        return all(_all_finite(v) for v in obj.values())
    if isinstance(obj, (list, tuple)):
        return all(_all_finite(v) for v in obj)
    if isinstance(obj, float):
        return math.isfinite(obj)
    return True


def _check_param_error(exc: BaseException, mutated: list | None, action: str | None) -> None:
    """The from_dict property for an exception: ModelError, path first, and
    (single mutation) the path is related to the field that was mutated."""
    if _known_exc(exc):
        _known(_known_exc(exc), f"{exc!r}")
        return
    if not isinstance(exc, ModelError):
        _fail_exc("from_dict raised a non-ModelError", exc)
    msg = str(exc)
    if _known_message(msg, mutated):
        _known(_known_message(msg, mutated), f"{msg}")
        return
    path = _path_of(msg)
    assert path is not None, f"ModelError message does not start with a field path: {msg!r}"
    if mutated is not None:
        mp = [str(c) for c in mutated]
        # a deleted or added key may surface as its sibling ("missing", "not allowed next to")
        need = min(len(mp) - (1 if action in ("delete", "add_key") else 0), len(path), 2)
        common = 0
        for a, b in zip(mp, path):
            if a != b:
                break
            common += 1
        assert common >= need, (
            f"mutated {'.'.join(mp)} ({action}) but the message blames {'.'.join(path)}: {msg!r}"
        )


_SINGULAR_RE = re.compile(r"^(probe over a pole|(probe|orbiter|rod \d+): body 1-axis)")
# rhs messages that name neither the state entry nor a parameter. For a
# state of the state fuzzers none is tolerated: a failure at an absurd entry
# names it (test_fixed_rhs_nonfinite_message_unnamed, ..._mass_matrix_...).
# At the plausible state of a System built from mutated parameters, an
# absurd parameter is named (a rotation past breakup, masses or moments of
# inertia spanning 1e8 / 1e16, lengths of 1e8 planet radii or 1e-8 of one,
# attachments at 1e8 circular speeds, an attach point 1e4 radii of gyration
# out, an overflowing density or gravity): a message that blames M or q̈
# instead fails (test_fixed_param_caused_failure_names_the_parameter)
_PARAM_NAMED = re.compile(r"^(planet|atmosphere|probe|orbiter|tether)([.\[]|: )")


def _check_state_error(exc: BaseException, what: str, mutated_params: bool = False) -> None:
    if not isinstance(exc, ModelError):
        _fail_exc(f"{what} raised a non-ModelError", exc)
    msg = str(exc)
    assert msg, f"{what}: empty ModelError message"
    if re.match(r"^(y|t)\b", msg) or _SINGULAR_RE.match(msg):
        return
    if mutated_params and _PARAM_NAMED.match(msg):
        return
    raise AssertionError(f"{what}: ModelError does not name the state entry: {msg!r}")


def _eval_methods(system: at.System, y, mutated_params: bool = False) -> None:
    """The state property for all four methods at (t = 0, y)."""
    n2, n, nr = system.state_size, system.n_coords, system.n_rods
    cases = [
        ("rhs", lambda: system.rhs(0.0, y), (n2,)),
        ("mass_matrix", lambda: system.mass_matrix(y), (n, n)),
        ("energy", lambda: system.energy(y), ()),
        ("spring_tensions", lambda: system.spring_tensions(y), (nr,)),
    ]
    for name, fn, shape in cases:
        res, exc = _call(fn)
        if exc is not None:
            _check_state_error(exc, name, mutated_params)
            continue
        arr = np.asarray(res)
        assert arr.shape == shape, f"{name}: shape {arr.shape}, expected {shape}"
        assert arr.dtype == np.float64 or name == "energy", f"{name}: dtype {arr.dtype}"
        # every method checks its own result (a non-finite one is a ModelError)
        assert np.all(np.isfinite(arr)), (
            f"{name} returned a non-finite result without an error: {arr!r}")


# ---------------------------------------------------------------------------
# 1. System.from_dict on mutated dictionaries
# ---------------------------------------------------------------------------

_EXTREME_FLOATS = [0.0, -0.0, 5e-324, 1e-300, -1e-300, 1e-20, 1e300, -1e300,
                   1.7976931348623157e308, -1.0, math.inf, -math.inf, math.nan]

_WEIRD = st.one_of(
    st.sampled_from(_EXTREME_FLOATS),
    st.sampled_from([
        0, 1, -1, True, False, None, "", "1.0", "exponential", "nan", b"1",
        [], {}, (), [1.0, 2.0], [0.0, 0.0, 0.0], [1.0, 2.0, 3.0], [1.0, 2.0, 3.0, 4.0],
        [[1.0, 0.0], [0.0, 1.0]], [[1.0, 0.0, 0.0]] * 4, [math.nan] * 3, [[math.inf] * 3] * 3,
        [1.0, [2.0], 3.0], {"cd": 1.0}, {"area": 1.0, "normal": [0.0, 0.0, 0.0], "center": [0, 0, 0]},
        np.float64(math.nan), np.float32(1e30), np.int64(3), np.array(2.0), np.array([1.0, 2.0, 3.0]),
        np.eye(3), np.zeros((3, 3)), np.bool_(True), 10**400, -(10**400), complex(1.0, 0.0),
        object(),
    ]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(-(10**20), 10**20),
    st.lists(st.floats(-1e6, 1e6), max_size=4),
    st.text(max_size=3),
).map(copy.deepcopy)  # the sampled containers are mutated later: never share them
_NEW_KEYS = st.sampled_from(["zzz", "Mass", "stiffnes", "orbit", "uniform", "segments", "cd",
                             "kind", "", "1", 1, None, ("a",)])


def _nodes(obj, path=()):
    """Every (path, value) below obj (dict entries and list items)."""
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield path + (k,), v
            yield from _nodes(v, path + (k,))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            yield path + (i,), v
            yield from _nodes(v, path + (i,))


def _parent(root, path):
    node = root
    for k in path[:-1]:
        node = node[k]
    return node


def _to_array(v: list) -> np.ndarray:
    try:
        return np.array(v, dtype=float)
    except (TypeError, ValueError):  # ragged or non-numeric: an object array
        out = np.empty(len(v), dtype=object)
        out[:] = v
        return out


def _mutate(data, root: dict) -> tuple[list, str]:
    """Apply one random mutation to root in place; return (path, action)."""
    nodes = list(_nodes(root))
    containers = [((), root)] + [(p, v) for p, v in nodes if isinstance(v, (dict, list))]
    action = data.draw(st.sampled_from(["replace", "replace", "replace", "scale", "delete",
                                        "add_key", "resize", "retype"]))
    if action == "scale":
        nums = [(p, v) for p, v in nodes if isinstance(v, float)]
        path, v = data.draw(st.sampled_from(nums))
        factor = data.draw(st.sampled_from([0.0, -1.0, 1e-300, 1e-20, 1e20, 1e300, math.inf]))
        _parent(root, path)[path[-1]] = v * factor if factor != math.inf else math.inf
        return list(path), action
    if action in ("replace", "delete"):
        path, _ = data.draw(st.sampled_from(nodes))
        parent = _parent(root, path)
        if action == "delete":
            del parent[path[-1]]
        else:
            parent[path[-1]] = data.draw(_WEIRD)
        return list(path), action
    if action == "add_key":
        dicts = [(p, v) for p, v in containers if isinstance(v, dict)]
        path, d = data.draw(st.sampled_from(dicts))
        key = data.draw(_NEW_KEYS)
        d[key] = data.draw(_WEIRD)
        return list(path) + [key], action
    lists = [(p, v) for p, v in containers if isinstance(v, list)]
    path, lst = data.draw(st.sampled_from(lists))
    if action == "resize":
        how = data.draw(st.sampled_from(["append_copy", "append_weird", "pop", "clear", "double"]))
        if how == "append_copy" and lst:
            lst.append(copy.deepcopy(lst[-1]))
        elif how == "append_weird":
            lst.append(data.draw(_WEIRD))
        elif how == "pop" and lst:
            lst.pop()
        elif how == "clear":
            lst.clear()
        elif how == "double":
            lst.extend(copy.deepcopy(lst))
        return list(path), action
    # retype: list -> tuple / ndarray / dict / str
    new = data.draw(st.sampled_from(["tuple", "array", "dict", "str", "set"]))
    conv = {
        "tuple": tuple,
        "array": _to_array,
        "dict": lambda v: {str(i): x for i, x in enumerate(v)},
        "str": str,
        "set": lambda v: set(map(repr, v)),
    }[new]
    if path:
        _parent(root, path)[path[-1]] = conv(lst)
    return list(path), action


def _check_built(system: at.System) -> None:
    p = system.params
    assert _all_finite(p), f"a System built with non-finite canonical parameters: {p}"
    assert validate(p) == p, "canonical parameters are not a fixed point of validate"
    # a plausible state for this parameter set: the preset's attitude
    _eval_methods(system, _state_for(system.n_rods), mutated_params=True)


@_fuzz(800, deadline_ms=None)
@given(data=st.data())
def test_from_dict_mutations(data):
    bases = _base_dicts()
    name, params = data.draw(st.sampled_from(bases), label="base")
    n_mut = data.draw(st.integers(1, 3), label="n_mutations")
    muts = []
    for _ in range(n_mut):
        muts.append(_mutate(data, params))
    note(f"base {name}, mutations {muts}")
    system, exc = _call(lambda: at.System.from_dict(params))
    if exc is not None:
        mutated, action = muts[0] if n_mut == 1 else (None, None)
        _check_param_error(exc, mutated, action)
        return
    _check_built(system)


_POS_EXTREME = st.sampled_from([5e-324, 1e-300, 1e-30, 1e-6, 1.0, 1e6, 1e30, 1e150, 1e300,
                                1.7976931348623157e308])


@_fuzz(150, deadline_ms=None)
@given(
    mass=_POS_EXTREME, length=_POS_EXTREME, diameter=_POS_EXTREME, youngs=_POS_EXTREME,
    zeta=st.sampled_from([0.0, 1e-300, 0.1, 1.0, 1e300]),
    n_rods=st.sampled_from([1, 2, 3, 8, 1000]),
    frac=st.sampled_from([0.0, 0.5, 1.0 - 2**-53]),
    end_mass=st.sampled_from([None, 1e-300, 1000.0, 1e300, [1000.0, 1e-300], [1e300, 1e300]]),
    as_table=st.booleans(),
)
def test_uniform_tether_extremes(mass, length, diameter, youngs, zeta, n_rods, frac, end_mass,
                                 as_table):
    """uniform_tether / tether.uniform with extreme but individually valid
    arguments: a finite canonical tether, or a ModelError naming an argument."""
    if n_rods == 1000 and not as_table:
        n_rods = 1  # building 1000 rods is cheap; evaluating them is not
    args = {"mass": mass, "length": length, "diameter": diameter, "youngs_modulus": youngs,
            "damping_ratio": zeta, "n_rods": n_rods, "unstretched_fraction": frac,
            "end_mass": end_mass}
    if as_table:
        p = _preset_params()
        p["tether"] = {"uniform": args}
        res, exc = _call(lambda: validate(p))
        prefix = "tether.uniform."
    else:
        res, exc = _call(lambda: uniform_tether(**args))
        prefix = ""
    if exc is not None:
        if _known_exc(exc):
            _known(_known_exc(exc), repr(exc))
            return
        if not isinstance(exc, ModelError):
            _fail_exc("uniform tether raised a non-ModelError", exc)
        msg = str(exc)
        assert msg.startswith(prefix) and _path_of(msg), msg
        return
    tether = res["tether"] if as_table else res
    valid = _all_finite(tether) and all(s["mass"] > 0 and s["length"] > 0
                                        for s in tether["segments"])
    if not valid:
        # finding uniform-invalid: uniform_tether returns segments with an inf
        # stiffness/damping or a zero mass/length (validate() then blames
        # tether.segments[i], a field the user never wrote)
        # finding validate-uniform-unchecked: validate() expands a
        # tether.uniform table into such segments and returns them unchecked
        _known("validate-uniform-unchecked" if as_table else "uniform-invalid")
        return


# ---------------------------------------------------------------------------
# 2. Model evaluations on random states
# ---------------------------------------------------------------------------


@functools.cache
def _systems():
    """name -> System: the preset (N = 3), a 1-rod and a 9-rod uniform tether
    (N >= 8 takes the chain solve, rust/linalg/chain_solve.rs), all features on."""
    out = {"preset": at.System.from_dict(_preset_params())}
    for n in (1, 9):
        p = _base_dicts()[3][1]  # the one with plates, spheres, attach_rate
        p["tether"] = uniform_tether(**{**_UNIFORM_ARGS, "n_rods": n}, end_mass=[1000.0, 1000.0])
        out[f"uniform{n}"] = at.System.from_dict(p)
    return out


# per-entry perturbation scale of a sensible state: R_p, phi, alpha, x, rates
def _scales(n_rods: int) -> np.ndarray:
    q = [1e4, 0.3, 0.3, 1.0, 0.5, 1.0] + [1.0, 0.5, 50.0] * n_rods + [1.0, 0.5, 1.0]
    qd = [100.0, 1e-3, 1e-3, 0.05, 0.05, 0.05] + [0.05, 0.05, 1.0] * n_rods + [0.05] * 3
    return np.array(q + qd)


_EXTREME_ENTRY = st.sampled_from(_EXTREME_FLOATS + [1e155, -1e155, 1e17, math.pi / 2,
                                                    -math.pi / 2, 3 * math.pi / 2])


@_fuzz(400, deadline_ms=None)
@given(
    which=st.sampled_from(["preset", "uniform1", "uniform9"]),
    data=st.data(),
)
def test_methods_on_random_states(which, data):
    system = _systems()[which]
    n2 = system.state_size
    y = _state_for(system.n_rods, stretch=10.0) if which != "preset" else _preset_y0()
    delta = np.array(data.draw(st.lists(st.floats(-1.0, 1.0), min_size=n2, max_size=n2),
                               label="delta"))
    y = y + delta * _scales(system.n_rods)
    n_extreme = data.draw(st.integers(0, 3), label="n_extreme")
    for _ in range(n_extreme):
        j = data.draw(st.integers(0, n2 - 1), label="index")
        y[j] = data.draw(_EXTREME_ENTRY, label="value")
    note(f"y = {y.tolist()}")
    _eval_methods(system, y)
    if n_extreme == 0:
        # a sensible state: everything must simply work
        for name, fn in [("rhs", lambda: system.rhs(0.0, y)), ("energy", lambda: system.energy(y)),
                         ("mass_matrix", lambda: system.mass_matrix(y))]:
            res, exc = _call(fn)
            assert exc is None, f"{name} failed on a sensible state: {exc!r}"
            assert np.all(np.isfinite(res)), name


def _odd_states(n2: int):
    y = _preset_y0()
    return [
        ("short", y[:-1]), ("long", np.append(y, 1.0)), ("empty", np.array([])),
        ("double", np.tile(y, 2)), ("2-D column", y.reshape(-1, 1)), ("2-D row", y.reshape(1, -1)),
        ("2-D square", y.reshape(6, 6)), ("3-D", y.reshape(2, 3, 6)), ("0-D", np.array(1.0)),
        ("scalar", 3.0), ("None", None), ("str", "abc"), ("list of str", ["a"] * n2),
        ("object array", np.array([object()] * n2)), ("dict", {"y": 1}),
        ("ragged", [1.0, [2.0, 3.0]] + [0.0] * (n2 - 2)),
        ("list", list(y)), ("tuple", tuple(y)), ("int array", np.round(y).astype(np.int64)),
        ("float32", y.astype(np.float32)), ("non-contiguous", np.repeat(y, 2)[::2]),
        ("read-only", np.frombuffer(y.tobytes())), ("big-endian", y.astype(">f8")),
        ("fortran 1-D view", np.asfortranarray(y)),
    ]


@pytest.mark.parametrize("which", ["preset", "uniform9"])
def test_methods_on_odd_shapes(which):
    system = _systems()[which]
    n2 = system.state_size
    for label, y in _odd_states(n2):
        if label in ("list", "tuple", "int array", "float32", "non-contiguous", "read-only",
                     "big-endian", "fortran 1-D view") and which != "preset":
            continue
        _eval_methods(system, y)
        for name, fn in [("rhs", lambda y=y: system.rhs(0.0, y)),
                         ("energy", lambda y=y: system.energy(y))]:
            _, exc = _call(fn)
            if exc is None:
                # only same-length 1-D array-likes of numbers may succeed
                assert np.asarray(y, dtype=float).shape == (n2,), (label, name)


@_fuzz(60, deadline_ms=None)
@given(t=st.one_of(st.sampled_from([math.nan, math.inf, -math.inf, 1e300, -1e300, 0.0, -0.0,
                                    5e-324]), st.floats()))
def test_methods_at_odd_times(t):
    system = _systems()["uniform1"]  # attach_rate: t matters
    y = _state_for(1, stretch=10.0)
    for name, fn in [("rhs", lambda: system.rhs(t, y)),
                     ("mass_matrix", lambda: system.mass_matrix(y, t)),
                     ("energy", lambda: system.energy(y, t))]:
        res, exc = _call(fn)
        if exc is not None:
            _check_state_error(exc, name)
        else:
            assert np.all(np.isfinite(res)), f"{name} at t={t} is not finite"


# ---------------------------------------------------------------------------
# 3. The Rust integrator on short spans, fuzzed valid-looking parameters
# ---------------------------------------------------------------------------


def _log(lo, hi):
    return st.floats(lo, hi).map(lambda e: float(10.0**e))


_SEGMENT_ST = st.fixed_dictionaries({
    "mass": _log(-6, 3), "length": _log(0, 4), "diameter": st.one_of(st.just(0.0), _log(-4, -1)),
    "unstretched": st.one_of(st.just(0.0), _log(-2, 3)), "stiffness": _log(-3, 9),
    "damping": st.one_of(st.just(0.0), _log(-3, 6)),
})


# simulate_batch takes no event functions (no watchdog): its members are kept
# to mass ratios <= 1e4 and moderate stiffness, away from step-collapse
_MILD_SEGMENT_ST = st.fixed_dictionaries({
    "mass": _log(0, 2), "length": _log(0, 3), "diameter": st.one_of(st.just(0.0), _log(-4, -2)),
    "unstretched": st.one_of(st.just(0.0), _log(-2, 2)), "stiffness": _log(-3, 5),
    "damping": st.one_of(st.just(0.0), _log(-3, 2)),
})


@st.composite
def _fuzzed_model(draw, mild=False):
    """A valid-looking parameter set around the preset, plus the longest
    explicit-integration time constant's inverse (for the span budget)."""
    p = _preset_params()
    n_rods = draw(st.integers(1, 4))
    same = draw(st.booleans())
    seg_st = _MILD_SEGMENT_ST if mild else _SEGMENT_ST
    seg = draw(seg_st)
    segs = [dict(seg) if same else draw(seg_st) for _ in range(n_rods)]
    p["tether"]["segments"] = segs
    for body in ("probe", "orbiter"):
        m = draw(_log(2, 4) if mild else _log(-6, 6))
        r = draw(_log(-1, 1))
        p[body]["mass"] = m
        p[body]["inertia"] = [m * r * r, m * r * r, 1.5 * m * r * r]
        p[body]["attach"] = [draw(st.floats(-2.0, 2.0)), 0.0, 0.0]
    if draw(st.booleans()):
        p.pop("atmosphere")
    # stiffest explicit rates: sqrt(k / m) and c / m over the lightest neighbour
    m_min = min([s["mass"] for s in segs] + [p["probe"]["mass"], p["orbiter"]["mass"]])
    rate = max(max(math.sqrt(s["stiffness"] / m_min), s["damping"] / m_min) for s in segs)
    return p, rate


# A span that needs more than this many stiff time constants is legitimately
# slow for an explicit solver (not a bug); such examples are skipped.
_MAX_STIFF_CYCLES = 2e4
# Wall-clock budget of one fuzzed run (s), and a step limit that keeps every
# run well inside it. The step limit bounds the work; the budget only has to
# exceed that bound on a slow spell of a shared machine: the watchdog is a
# Python event function called back at every step, and a legitimate
# 50 000-step run was measured at 4.74 s (about 10 000 steps/s) on one, so
# a 5 s budget would fire on it. A hang is unbounded, so 15 s still
# tells one apart.
_RUN_BUDGET = 15.0  # below the examples' 20 s hypothesis deadline (_fuzz)
_FUZZ_MAX_STEPS = 50_000


class _Watchdog:
    """A user event function that raises once the run exceeds its wall-clock
    budget: the only way to stop a Rust-engine run from inside the process
    (the engine calls user events back, holding the GIL; an exception ends
    the run with an IntegrationError)."""

    __name__ = "watchdog"

    def __init__(self, budget: float):
        self.deadline = time.monotonic() + budget
        self.fired = False

    def __call__(self, t, y):
        if time.monotonic() > self.deadline:
            self.fired = True
            raise TimeoutError(f"watchdog: still integrating at t = {t!r} s")
        return 1.0


@_fuzz(25)
@given(model=_fuzzed_model(), t1=_log(-3, -0.7), rtol=st.sampled_from([1e-6, 1e-9]),
       stretch=st.sampled_from([0.0, 1.0, -0.5]))
def test_rust_simulate_short_span(model, t1, rtol, stretch):
    params, rate = model
    assume(rate * t1 < _MAX_STIFF_CYCLES)
    system = at.System.from_dict(params)
    y0 = _state_for(system.n_rods, stretch=stretch)
    start = time.monotonic()
    dog = _Watchdog(_RUN_BUDGET)
    traj, exc = _call(lambda: at.simulate(system, y0, (0.0, t1), engine="rust", rtol=rtol,
                                          events=[dog], max_steps=_FUZZ_MAX_STEPS))
    note(f"{time.monotonic() - start:.2f} s")
    # max_steps bounds every run (a step collapse is refused at the start,
    # test_fixed_step_size_collapse): the watchdog is a safety net only
    assert not dog.fired, f"a run still going after {_RUN_BUDGET} s: {exc}"
    if exc is not None:
        if not isinstance(exc, (ModelError, IntegrationError)):
            _fail_exc("simulate(engine='rust') raised", exc)
        assert str(exc), "empty error message"
        part = getattr(exc, "trajectory", None)
        if part is not None:
            assert np.all(np.isfinite(part.y)), "a partial trajectory with non-finite states"
        return
    assert np.all(np.isfinite(traj.t)) and np.all(np.isfinite(traj.y)), "non-finite trajectory"
    assert traj.y.shape == (system.state_size, traj.t.size)
    assert traj.t[0] == 0.0 and (traj.status == 1 or traj.t[-1] == t1)


@_fuzz(12)
@given(models=st.lists(_fuzzed_model(mild=True), min_size=1, max_size=3), t1=_log(-3, -1.5),
       bad=st.sampled_from([None, "short", "nan", "inf", "R_p<0", "pole"]),
       n_threads=st.sampled_from([None, 1, 2]))
def test_rust_simulate_batch(models, t1, bad, n_threads):
    for _, rate in models:
        assume(rate * t1 < _MAX_STIFF_CYCLES)
    systems = [at.System.from_dict(p) for p, _ in models]
    y0s = [_state_for(s.n_rods) for s in systems]
    if bad is not None:
        y = y0s[-1]
        if bad == "short":
            y0s[-1] = y[:-1]
        else:
            j, v = {"nan": (3, math.nan), "inf": (systems[-1].n_coords, math.inf),
                    "R_p<0": (0, -1.0), "pole": (2, math.pi / 2)}[bad]
            y[j] = v
    res, exc = _call(lambda: simulate_batch(systems, y0s, (0.0, t1), rtol=1e-6,
                                            n_threads=n_threads))
    if exc is not None:
        _fail_exc("simulate_batch raised (members should fail individually)", exc)
    assert len(res) == len(systems)
    for k, r in enumerate(res):
        if isinstance(r, IntegrationError):
            assert str(r)
            if r.trajectory is not None:
                assert np.all(np.isfinite(r.trajectory.y))
            continue
        assert isinstance(r, at.Trajectory), type(r)
        assert not (bad is not None and k == len(res) - 1), f"bad y0 ({bad}) integrated"
        assert np.all(np.isfinite(r.y)), f"member {k}: non-finite trajectory"


# ---------------------------------------------------------------------------
# Findings: minimal reproducers; test_finding_* (xfail, strict) while open,
# test_fixed_* (pinning the rule) once fixed
# ---------------------------------------------------------------------------


def _expect_model_error(fn, prefix: str):
    with pytest.raises(ModelError) as info:
        fn()
    assert str(info.value).startswith(prefix), str(info.value)


def _with(path, value):
    p = _preset_params()
    node = p
    for k in path[:-1]:
        node = node[k]
    node[path[-1]] = value
    return p


def test_fixed_huge_int_parameter():
    _expect_model_error(lambda: at.System.from_dict(_with(("probe", "mass"), 10**400)),
                        "probe.mass")


def test_fixed_inertia_overflow():
    big = 1.7976931348623157e308
    inertia = [[big, big, 0.0], [big, big, 0.0], [0.0, 0.0, 1.0]]
    _expect_model_error(lambda: at.System.from_dict(_with(("probe", "inertia"), inertia)),
                        "probe.inertia")


def test_fixed_uniform_zero_division():
    _expect_model_error(lambda: uniform_tether(**{**_UNIFORM_ARGS, "length": 5e-324}), "length")


def test_fixed_uniform_tether_nonfinite():
    _expect_model_error(lambda: uniform_tether(**{**_UNIFORM_ARGS, "diameter": 1e200}),
                        "diameter")


def test_fixed_uniform_tether_zero_mass():
    _expect_model_error(lambda: uniform_tether(**{**_UNIFORM_ARGS, "mass": 5e-324}), "mass")


def test_fixed_uniform_table_path():
    p = _preset_params()
    p["tether"] = {"uniform": {**_UNIFORM_ARGS, "diameter": 1e200}}
    _expect_model_error(lambda: at.System.from_dict(p), "tether.uniform")


def test_fixed_uniform_table_mass_underflow():
    p = _preset_params()
    p["tether"] = {"uniform": {**_UNIFORM_ARGS, "mass": 5e-324}}
    _expect_model_error(lambda: at.System.from_dict(p), "tether.uniform.mass")


def test_fixed_validate_uniform_unchecked():
    p = _preset_params()
    p["tether"] = {"uniform": {**_UNIFORM_ARGS, "length": 5e-324, "n_rods": 1,
                               "unstretched_fraction": 1.0 - 2**-53}}
    res, exc = _call(lambda: validate(p))
    if exc is not None:
        assert isinstance(exc, ModelError) and str(exc).startswith("tether.uniform"), repr(exc)
        return
    assert validate(res) == res  # today: ModelError tether.segments[0].length: must be > 0


def test_fixed_plate_normal_norm_overflow():
    plate = {"area": 1.0, "normal": [1e200, 0.0, 0.0], "center": [0.0, 0.0, 0.0]}
    p = _with(("probe", "plate"), plate)
    # either accepted (the direction is all the core uses) or a message that is true
    _, exc = _call(lambda: at.System.from_dict(p))
    assert exc is None or "non-zero" not in str(exc), str(exc)


def test_fixed_empty_key_message():
    p = _preset_params()
    p["probe"][""] = 1.0
    _expect_model_error(lambda: at.System.from_dict(p), "probe.''")


def test_fixed_energy_nonfinite():
    system = _systems()["preset"]
    y = _preset_y0()
    y[0] = 1e-300  # probe at the planet centre: V = -inf
    _expect_model_error(lambda: system.energy(y), "y")


def test_fixed_mass_matrix_nonfinite():
    system = _systems()["preset"]
    y = _preset_y0()
    y[8] = 1e300  # spring 1 stretch
    _expect_model_error(lambda: system.mass_matrix(y), "y")


def test_fixed_spring_tensions_nonfinite():
    system = _systems()["preset"]
    y = _preset_y0()
    y[8] = 1e308
    _expect_model_error(lambda: system.spring_tensions(y), "y")


def test_fixed_rhs_nonfinite_message_unnamed():
    # R_p_dot = 1e300 m/s: the centripetal terms overflow (q̈ not finite);
    # the message blames the entry, not q̈ ("the derivative is not finite at R_p_ddot")
    system = _systems()["preset"]
    y = _preset_y0()
    y[18] = 1e300  # R_p_dot
    _expect_model_error(lambda: system.rhs(0.0, y), "y[18] (R_p_dot) = 1e300 is far outside")


def test_fixed_rhs_mass_matrix_message_unnamed():
    # R_p = 1e300 m: M's m R_p² entries overflow; the entry is named, not M
    # ("mass matrix is not positive definite (its factorization failed at phi1)")
    system = _systems()["preset"]
    y = _preset_y0()
    y[0] = 1e300
    _expect_model_error(lambda: system.rhs(0.0, y), "y[0] (R_p) = 1e300 is far outside")


def test_fixed_absurd_time_is_named():
    # attach_rate 0.01 m/s at t = 1e300 s: the attachment is 1e298 m out
    system = _systems()["uniform1"]
    _expect_model_error(lambda: system.rhs(1e300, _state_for(1, stretch=10.0)),
                        "t = 1e300 is far outside")


def test_fixed_probe_underground_is_named():
    # a planet of radius 11 192 km (a test_from_dict_mutations input) puts the
    # preset's probe (R_p = 3 652 km) 7 540 km deep, where the exponential
    # density exp(7.5e6 m / 11.1 km) overflows: the depth is named, not q̈
    # ("the derivative is not finite at R_p_ddot")
    system = at.System.from_dict(_with(("planet", "radius"), 11191659.0))
    _expect_model_error(lambda: system.rhs(0.0, _preset_y0()), "y: the state puts the probe "
                        f"{11191659.0 - _preset_y0()[0]:.4e}".replace("e+0", "e") + " m below")


def test_fixed_plausible_failure_keeps_its_cause():
    # an entry 1e7 times its scale (below the 1e8 that blames it) is not
    # named; a sensible state still evaluates
    system = _systems()["preset"]
    y = _preset_y0()
    assert np.all(np.isfinite(system.rhs(0.0, y)))
    y[18] = 1e7 * math.sqrt(4.2828e13 / 3397.0e3)  # 1e7 circular speeds: finite
    assert np.all(np.isfinite(system.rhs(0.0, y)))


_COMPLEX_STATE_MSG = "y: complex values; the state is real"


@pytest.mark.parametrize("method", ["rhs", "energy", "mass_matrix", "spring_tensions"])
@pytest.mark.parametrize("form", ["array", "list", "numpy scalars", "zero imaginary"])
def test_fixed_complex_state(method, form):
    # numpy's cast to float64 keeps the real parts with only a ComplexWarning:
    # every method refuses a complex state instead, warning-free
    system = _systems()["preset"]
    y = _preset_y0().astype(complex) + (0j if form == "zero imaginary" else 1j)
    arg = {"list": list(y), "numpy scalars": [np.complex128(v) for v in y]}.get(form, y)
    call = {"rhs": lambda: system.rhs(0.0, arg), "energy": lambda: system.energy(arg),
            "mass_matrix": lambda: system.mass_matrix(arg),
            "spring_tensions": lambda: system.spring_tensions(arg)}[method]
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a ComplexWarning would fail the test
        _expect_model_error(call, _COMPLEX_STATE_MSG)


@pytest.mark.parametrize("engine", ["scipy", "rust"])
def test_fixed_complex_y0(engine):
    system = _systems()["preset"]
    y0 = _preset_y0().astype(complex) + 1j
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        _expect_model_error(lambda: at.simulate(system, y0, (0.0, 1.0), engine=engine), "y0: complex")
        _expect_model_error(lambda: simulate_batch([system], [y0], (0.0, 1.0)), "y0s[0]: complex")


@pytest.mark.parametrize("path, value, named", [
    (("planet", "rotation_rate"), 7.0882e295, "planet: rotation_rate"),  # refused when built
    (("orbiter", "mass"), 1e100, "orbiter.mass"),
    (("probe", "mass"), 1e300, "probe.mass"),
    (("probe", "attach"), [1e300, 0.0, 0.0], "probe.attach"),
    (("orbiter", "attach"), [1e150, 0.0, 0.0], "orbiter.attach"),
    (("atmosphere", "h_ref"), 6.2e24, "atmosphere: its density"),  # h_ref ~2e18 radii up
    (("atmosphere", "rho_ref"), 1e305, "atmosphere: its density"),
    (("probe", "attach_rate"), [1e300, 0.0, 0.0], "probe.attach_rate"),
    (("atmosphere", "scale_height"), 1.11e-296, "atmosphere.scale_height"),  # subnormal H
    (("orbiter", "inertia"), [[667.0, 0.0, 0.0], [0.0, 667.0, 0.0], [0.0, 0.0, 6.67e22]],
     "orbiter.inertia"),  # I33 scaled by 1e20
    # each plausible, together no body: an attach point 8.2e6 m
    # out on an orbiter whose radius of gyration is 0.82 m
    (("orbiter", "attach"), [1.0, 0.0, 8235334.0], "orbiter.attach: the attach point is"),
    (("planet", "mu"), 1.7e308, "planet.mu: 1.7e308 m^3/s^2 overflows"),  # gravity overflows
    (("tether", "cd"), 1e308, "tether.segments[0]: its drag area"),  # cd A overflows
])
def test_fixed_param_caused_failure_names_the_parameter(path, value, named):
    """An absurd parameter that makes the model fail at a plausible state is
    named, not q̈ or M ('the derivative is not finite at R_p_ddot'). A
    rotation past breakup is refused when the System is built; body masses
    spanning 1e8 or more and lengths of 1e8 planet radii are named when the
    model fails."""
    def go():
        system = at.System.from_dict(_with(path, value))
        system.rhs(0.0, _preset_y0())
    _expect_model_error(go, named)


def test_fixed_drag_overflow_names_the_drag_area():
    """A probe sphere's cd of 1.5e149 in an atmosphere whose rho_ref is
    8.7e150 kg/m^3, each finite, their drag force not: the drag area is
    named, not q̈ ('the derivative is not finite at R_p_ddot')."""
    p = _with(("probe", "sphere"), {"cd": 1.4995005174847914e149, "area": 100.0})
    p["atmosphere"]["rho_ref"] = 8.65081904531025e150
    p["planet"]["rotation_rate"] = 0.0
    _expect_model_error(lambda: at.System.from_dict(p).rhs(0.0, _preset_y0()),
                        "probe.sphere: its drag area cd A = 1.4995e151 m^2")
    # and no blame where the drag is plausible: the preset at its lowest point
    sc = at.mars_aerocapture(3)
    traj = sc.run(engine="rust")
    assert np.isfinite(traj.analysis.elements.e[-1])


def test_attach_blame_only_on_failure():
    """The attach-arm rule (|attach| over 1e4 radii of gyration across it)
    only words a failure: the same orbiter with its attach point 4e6 m out,
    5e6 radii of gyration (m |a|^2 / I = 2.4e13, as measured short of
    where M's factorization fails), still evaluates, and the probe's arm of
    2e7 m (I = 8000 kg m^2) too; with no arm the rule cannot fire."""
    for path, value in ((("orbiter", "attach"), [1.0, 0.0, 4e6]),
                        (("probe", "attach"), [1.0, 0.0, -2e7])):
        system = at.System.from_dict(_with(path, value))
        assert np.all(np.isfinite(system.rhs(0.0, _preset_y0())))


def test_rotation_up_to_breakup_only():
    """A planet spinning at its breakup rate sqrt(mu/R^3) (its equator in
    orbit) is refused, and just below it accepted: the bound is physics."""
    p = _preset_params()
    breakup = math.sqrt(p["planet"]["mu"] / p["planet"]["radius"] ** 3)
    for sign in (1.0, -1.0):
        at.System.from_dict(_with(("planet", "rotation_rate"), sign * 0.999 * breakup))
        for k in (1.0001, 1.001):
            with pytest.raises(ModelError, match=r"^planet: rotation_rate = .*breakup"):
                at.System.from_dict(_with(("planet", "rotation_rate"), sign * k * breakup))
            with pytest.raises(ModelError, match=r"^planet: rotation_rate = .*breakup"):
                validate(_with(("planet", "rotation_rate"), sign * k * breakup))
    # and the Rust core on its own (the canonical dict is not re-validated there)
    from aerotether import _core
    p["planet"]["rotation_rate"] = 1.001 * breakup
    with pytest.raises(ModelError, match=r"^planet: rotation_rate = .*breakup"):
        _core.System(p)


def test_fixed_simulate_y0_strings():
    system = _systems()["preset"]
    with pytest.raises(ModelError):
        at.simulate(system, ["a"] * system.state_size, (0.0, 1.0), engine="rust")


def test_fixed_simulate_batch_length_mismatch():
    system = _systems()["preset"]
    with pytest.raises(ModelError):
        simulate_batch([system, system], [_preset_y0()], (0.0, 1.0))


def test_fixed_simulate_2d_y0():
    system = _systems()["preset"]
    with pytest.raises(ModelError):
        at.simulate(system, _preset_y0().reshape(6, 6), (0.0, 0.01), engine="rust")


_LONG_RUN = """
import signal, numpy as np, aerotether as at
signal.signal(signal.SIGINT, signal.default_int_handler)
sc = at.mars_aerocapture(3)
print("ready", flush=True)
try:
    # 1e12 steps: a typo in max_step (1e-12 for 1e-2); the default max_steps
    # (1e6) stops it after ~20 s, Ctrl-C at once
    at.simulate(at.System.from_dict(sc.params), sc.y0, (0.0, 1.0), engine="rust",
                max_step=1e-12, builtin_events=False)
except KeyboardInterrupt:
    print("interrupted", flush=True)
except Exception as exc:
    print("error", type(exc).__name__, exc, flush=True)
"""


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")
def test_fixed_rust_engine_run_stops_on_ctrl_c():
    proc = subprocess.Popen([sys.executable, "-c", _LONG_RUN], stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "ready"
        time.sleep(1.0)
        proc.send_signal(signal.SIGINT)
        out, _ = proc.communicate(timeout=3.0)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.communicate()
        raise AssertionError("simulate(engine='rust') still running 3 s after SIGINT") from None
    finally:
        if proc.poll() is None:
            proc.kill()
    assert out.strip(), out


def _collapse_params() -> dict:
    """A system within test_rust_simulate_short_span's fuzzed ranges (every
    value), mass ratio ~4e7, cond(M) ~ 1e21 at the start state."""
    p = _preset_params()
    p["probe"].update(mass=1.0, inertia=[0.01714, 0.01714, 0.02571], attach=[0.2889, 0.0, 0.0])
    p["orbiter"].update(mass=431064.3, inertia=[331566.9, 331566.9, 497350.3],
                        attach=[-1.938, 0.0, 0.0])
    seg = {"diameter": 0.0, "unstretched": 0.0, "damping": 0.0}
    p["tether"]["segments"] = [
        {**seg, "mass": 1000.0, "length": 10.656, "stiffness": 0.03162},
        {**seg, "mass": 0.13736, "length": 1.0, "diameter": 0.0285, "unstretched": 1000.0,
         "stiffness": 0.005133, "damping": 1.0},
        {**seg, "mass": 0.01103, "length": 1.0, "unstretched": 1.0, "stiffness": 6.546e8,
         "damping": 127870.2},
    ]
    return p


@pytest.mark.parametrize("engine", ["rust", "scipy"])
def test_fixed_step_size_collapse(engine):
    """Refused at the start, where it would take steps of ~1e-14 s and never
    end a 1 us span. Not the mass matrix alone (cond 6.5e8 with its diagonal
    scaled to 1, no worse than systems that integrate well; the same M with
    a soft third spring takes 2 steps):
    the stiff spring turns the rounding noise of the solve into accelerations
    that fill the error tolerance at ~1e-15 s steps. The start check measures
    that noise and refuses the run at once, naming max_steps."""
    system = at.System.from_dict(_collapse_params())
    y0 = _state_for(3, stretch=1.0)
    dog = _Watchdog(3.0)
    with pytest.raises(IntegrationError) as info:
        at.simulate(system, y0, (0.0, 1e-6), engine=engine, events=[dog])
    assert not dog.fired
    msg = str(info.value)
    assert msg.startswith("integration could not start at t = 0.0 s: max_steps = 1000000 "
                          "cannot be enough: 0 steps taken"), msg
    assert "rounding noise" in msg and "condition number of the diagonally scaled mass " \
        "matrix 6.5" in msg and "raise max_steps" in msg, msg
    part = info.value.trajectory
    assert part.status == -1 and part.t.tolist() == [0.0]
    np.testing.assert_array_equal(part.y[:, 0], y0)
    # a member of a batch fails alike, the others unaffected
    good = _systems()["preset"]
    res = simulate_batch([system, good], [y0, _preset_y0()], (0.0, 1e-3))
    assert isinstance(res[0], IntegrationError) and "max_steps = 1000000 cannot" in str(res[0])
    assert isinstance(res[1], at.Trajectory) and res[1].status == 0


def test_reference_system_gets_the_start_checks_too():
    """The numpy reference System (scipy engine) gets the start checks of a
    Rust System of the same params; without them it would crawl at ~1e-15 s
    steps on the collapse case."""
    from aerotether.reference import System as ReferenceSystem

    ref = ReferenceSystem.from_dict(_collapse_params())
    with pytest.raises(IntegrationError, match="max_steps = 1000000 cannot be enough"):
        at.simulate(ref, _state_for(3, stretch=1.0), (0.0, 1e-6), engine="scipy")


@pytest.mark.parametrize("method", ["Radau", "BDF", "LSODA"])
def test_noise_probe_leaves_implicit_methods_alone(method):
    """The noise probe estimates an explicit method's steps (DOP853's error
    estimate is h times a combination of f values); an implicit method, the
    one a user picks for a stiff model, is not refused by it. On the
    collapse case it starts and stops at its step limit instead."""
    system = at.System.from_dict(_collapse_params())
    y0 = _state_for(3, stretch=1.0)
    args = (y0.tolist(), 0.0, 1e-6, 1e-9, default_atol(system.to_dict(), 1e-9).tolist())
    assert "cannot be enough" in system._core._start_check(*args, 10**6)
    assert system._core._start_check(*args, None) is None
    dog = _Watchdog(30.0)
    try:
        at.simulate(system, y0, (0.0, 1e-6), engine="scipy", method=method, max_steps=3,
                    events=[dog])
    except IntegrationError as exc:
        assert "cannot be enough" not in str(exc), str(exc)
    assert not dog.fired


def test_fixed_singular_mass_matrix_is_refused():
    """A mass matrix that cannot be solved to working precision (its
    diagonally scaled condition number past 1/eps) is a ModelError at the
    start, naming the masses: a 1e18 kg orbiter (inertia alike) on the
    1000 kg probe and 21 kg rods of the preset."""
    p = _preset_params()
    p["orbiter"]["mass"] *= 1e15
    p["orbiter"]["inertia"] = (np.array(p["orbiter"]["inertia"]) * 1e15).tolist()
    system = at.System.from_dict(p)
    y0 = _preset_y0()
    assert system._core.mass_matrix_condition(y0) > 1 / np.finfo(float).eps
    for engine in ("rust", "scipy"):
        with pytest.raises(ModelError, match=r"^mass matrix: its condition number at the "
                                             r"initial state .* span too many orders of "
                                             r"magnitude .* heaviest orbiter = 1\.0000e18 kg"):
            at.simulate(system, y0, (0.0, 1.0), engine=engine)
    res = simulate_batch([system], [y0], (0.0, 1.0))
    assert isinstance(res[0], IntegrationError) and "span too many orders" in str(res[0])


# ---------------------------------------------------------------------------
# 4. Scenario sections and scenario TOML files
# ---------------------------------------------------------------------------
#
# ``Scenario.from_dict`` with a mutated orbit / initial / simulation section,
# then its System, y0 and t_span; and ``Scenario.from_toml`` on mutated TOML
# text (cut, spliced, deeply nested, huge numbers, a byte order mark).
# Property: a Scenario whose y0 is finite, or a ModelError (never an
# OverflowError, RecursionError, bare ValueError or a traceback of another
# type).

_EXTREME_VALUES = st.one_of(
    st.sampled_from([1e308, -1e308, math.inf, -math.inf, math.nan, 0.0, -0.0, 1e-308, 5e-324,
                     10**400, -(10**30), True, False, None, "", "mars", [], {}, [1.0, 2.0],
                     {"x": 1}]),
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(10**30), max_value=10**30),
    st.text(max_size=8),
)


@functools.cache
def _scenario_raw() -> dict:
    import tomllib

    return tomllib.loads(at.mars_aerocapture(2).to_toml())


def _check_scenario(build) -> None:
    try:
        sc = build()
        y0 = sc.y0
        sc.t_span  # noqa: B018 - evaluated for its checks
    except ModelError as exc:
        assert str(exc), "a ModelError without a message"
        return
    except Exception as exc:  # noqa: BLE001 - the property under test
        _fail_exc("scenario", exc)
    assert np.all(np.isfinite(y0)), y0


@_fuzz(150, deadline_ms=None)
@given(section=st.sampled_from(["orbit", "initial", "simulation"]), data=st.data(),
       value=_EXTREME_VALUES)
def test_scenario_section_mutations(section, data, value):
    raw = copy.deepcopy(_scenario_raw())
    keys = sorted(raw[section]) + ["not_a_key"]
    key = data.draw(st.sampled_from(keys), label="key")
    raw[section][key] = value
    note(f"{section}.{key} = {value!r}")
    _check_scenario(lambda: at.Scenario.from_dict(raw))


def _deep(k: int) -> str:
    return "x = " + "[" * k + "]" * k + "\n"


@_fuzz(120, deadline_ms=None)
@given(data=st.data())
def test_scenario_toml_mutations(data):
    import tempfile

    text = at.mars_aerocapture(2).to_toml()
    how = data.draw(st.sampled_from(["cut", "splice", "deep", "digits", "bom", "junk"]),
                    label="how")
    if how == "cut":
        a = data.draw(st.integers(0, len(text)), label="a")
        text = text[:a] + text[a + data.draw(st.integers(0, 80), label="n"):]
    elif how == "splice":
        a = data.draw(st.integers(0, len(text)), label="a")
        text = text[:a] + data.draw(st.text(alphabet="[]{}=\",.0123456789e+-\n #'xyz\\",
                                            max_size=20), label="junk") + text[a:]
    elif how == "deep":
        text = _deep(data.draw(st.sampled_from([100, 1000, 50_000]), label="depth")) + text
    elif how == "digits":
        text = text.replace("r_cm = ", "r_cm = " + "9" * data.draw(
            st.sampled_from([20, 400, 5000]), label="digits") + " # ", 1)
    elif how == "bom":
        text = "\ufeff" + text
    else:
        text = data.draw(st.text(max_size=200), label="text")
    note(repr(text[:200]))
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "s.toml")
        with open(path, "w", encoding="utf-8") as f:
            f.write(text)
        _check_scenario(lambda: at.Scenario.from_toml(path))
