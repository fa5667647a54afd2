"""Integrate the tether equations of motion with scipy's ODE solvers.

``simulate(system, y0, t_span, ...)`` advances ``dy/dt = system.rhs(t, y)``
(SPEC §3 state, SI units) with the same solver classes, step control and
event location as ``scipy.integrate.solve_ivp`` (``DOP853``, ``RK45``,
``RK23``, ``Radau``, ``BDF``, ``LSODA``), driven step by step here so that

* a failure mid-way (solver status −1, or an exception such as
  :class:`~aerotether.errors.ModelError` raised by ``rhs``) keeps every
  accepted step: it raises :class:`~aerotether.errors.IntegrationError`
  whose ``.trajectory`` holds the partial :class:`Trajectory`;
* a progress bar can follow the steps;
* Ctrl-C stops a run with either engine (KeyboardInterrupt): the Rust one
  (``engine="rust"``, :func:`simulate_batch`, sweeps) runs on a helper
  thread while the calling thread watches for the signal, and every Rust
  run in progress stops at its next rhs call. :func:`simulate` raises
  :class:`~aerotether.errors.RunInterrupted` (a KeyboardInterrupt) whose
  ``.trajectory`` holds every step taken; ``aerotether run`` saves it;
* built-in events are available (times in s, altitudes in m):

  ``impact_probe``, ``impact_orbiter``, ``impact_tether``
      a body (probe c.m., orbiter c.m., lowest rod mass point) reaches the
      surface (altitude 0, descending). Terminal.
  ``atmosphere_exit``
      the system c.m. rises through ``atmosphere_top`` (an upward crossing,
      so it was inside before and its radial velocity is > 0).  Recorded;
      terminal when ``stop_on_exit``.  Only with an atmosphere.
  ``tension_limit``
      the largest spring tension rises above ``tension_limit`` (N).
      Recorded, never terminal.

User events follow scipy's protocol: ``event(t, y) -> float`` with optional
attributes ``terminal`` (bool or a count) and ``direction``.  They are named
by ``__name__`` (or ``event_<k>``), work with either engine (the Rust one
calls them back), and one that raises stops the run with IntegrationError
naming it, the steps before kept.
"""

from __future__ import annotations

import math
import os
import sys
from collections.abc import Mapping
from typing import Any, Callable, Sequence

import numpy as np
from scipy import integrate
from scipy.optimize import brentq

from aerotether import _core
from aerotether.flight.progress import MemberProgress
from aerotether.errors import IntegrationError, ModelError, RunInterrupted
from aerotether.geometry.kinematics import n_coords, n_rods, params_of
from aerotether.model.schema import _as_float, _bool, _number, check_cores, plain_copy
from aerotether.flight.trajectory import Trajectory, state_labels

__all__ = ["simulate", "simulate_batch", "simulate_scenarios", "default_atol",
           "atmosphere_top", "METHODS", "DEFAULT_MAX_STEPS", "default_max_steps"]

METHODS = {
    "RK23": integrate.RK23, "RK45": integrate.RK45, "DOP853": integrate.DOP853,
    "Radau": integrate.Radau, "BDF": integrate.BDF, "LSODA": integrate.LSODA,
}
_EPS = np.finfo(float).eps
_EXPLICIT = ("RK23", "RK45", "DOP853")
#: density (kg/m³) below which the atmosphere is taken as negligible for the
#: default ``atmosphere_top``.
RHO_NEGLIGIBLE = 1e-12

#: The built-in surface events, each terminal: the probe's c.m., the
#: orbiter's c.m., or the tether's lowest point reaching the surface.
IMPACT_EVENTS = ("impact_probe", "impact_orbiter", "impact_tether")
#: The default step limit of a trajectory (``max_steps``; both engines) for
#: up to 50 rods; from there on it grows as (N / 50)² (:func:`default_max_steps`),
#: as the steps of a pass do. Measured (DOP853, rtol 1e-9): the Mars preset's
#: pass takes 1 077 accepted steps at N = 3, 47 781 at N = 30 and about 5.3e5
#: at N = 100 (28 054 in its first 30 s; the limit there: 4e6), 2 502 at
#: rtol 1e-12, two days of N = 3 orbit 312 876; so no such run comes near it,
#: while a run whose steps collapse (or a max_step typo) stops within minutes
#: with at most 1e6 states of output at N <= 50: 0.3 GB at N = 3 (2n + 1
#: floats a step).
DEFAULT_MAX_STEPS = 1_000_000


def default_max_steps(n_rods: int) -> int:
    """The step limit when ``max_steps`` is not given: :data:`DEFAULT_MAX_STEPS`
    up to 50 rods, times (N / 50)² beyond (the Mars pass's steps grow about as
    N²: 47 781 at N = 30, ~5.3e5 at N = 100)."""
    return DEFAULT_MAX_STEPS * max(1, math.ceil((n_rods / 50) ** 2))


# ---------------------------------------------------------------------------
# Argument checks (shared with the [simulation] section of a Scenario)
# ---------------------------------------------------------------------------

#: The engines :func:`simulate` knows: scipy's solver stepped in Python with
#: the rhs in Rust, or the whole trajectory in the Rust DOP853.
_ENGINES = ("scipy", "rust")
#: The loosest rtol accepted: at 0.5 the Mars pass ran 9 s and failed with
#: R_p = -1.9e12 m (a user audit), nothing saying the tolerance was why
_RTOL_MAX = 1e-2

#: The smallest rtol the solvers honour: scipy raises a smaller one to this
#: (with a warning), the Rust DOP853 silently.
_RTOL_MIN = 100 * _EPS


def _opt_fail(prefix: str, name: str, value, problem: str, fix: str) -> ModelError:
    return ModelError(f"{prefix}{name}: {value!r} {problem}; give {fix}")


def _check_rtol(rtol, prefix: str = "") -> float:
    """rtol: a real number in [100 eps, 0.01]; ModelError naming ``prefix + "rtol"``."""
    fix = "the relative tolerance, a number in (0, 1), e.g. 1e-9"
    x = _as_float(rtol, prefix + "rtol", fix)
    if not math.isfinite(x):
        raise _opt_fail(prefix, "rtol", x, "is not finite", fix)
    if not 0.0 < x < 1.0:
        raise _opt_fail(prefix, "rtol", x, "is outside (0, 1)", fix)
    if x > _RTOL_MAX:
        raise _opt_fail(prefix, "rtol", x,
                        f"is above {_RTOL_MAX:g}, too loose for this model (the Mars pass at "
                        "0.5 fails within 10 s, the probe at a negative radius)",
                        "rtol <= 0.01: 1e-9 (the default) for results, 1e-6 for a quick look")
    if x < _RTOL_MIN:
        raise _opt_fail(prefix, "rtol", x,
                        f"is below 100 x machine epsilon = {_RTOL_MIN:.3g}, the smallest "
                        "the solvers honour (scipy raises it to that with a warning)",
                        f"rtol >= {_RTOL_MIN:.3g}, e.g. 1e-9")
    return x


def _check_atol(atol, n2: int | None, prefix: str = ""):
    """atol: None, a number > 0, or ``n2`` numbers > 0 (one per state
    component; ``n2=None`` skips the length check). Returns None, a float or
    a list of floats."""
    if atol is None:
        return None
    fix = ("the absolute tolerance, a number > 0 (e.g. 1e-12), a list of one per "
           f"state component{'' if n2 is None else f' ({n2})'}, or leave it out for "
           "aerotether.simulation.default_atol")
    if isinstance(atol, (list, tuple)) or (isinstance(atol, np.ndarray) and atol.ndim > 0):
        arr = np.asarray(atol, dtype=object)
        if arr.ndim != 1 or (n2 is not None and arr.size != n2):
            raise ModelError(f"{prefix}atol: expected {n2 if n2 is not None else 'a list of'} "
                             f"numbers, got shape {arr.shape}; give {fix}")
        out = [_as_float(v, f"{prefix}atol[{i}]", fix) for i, v in enumerate(atol)]
        for i, x in enumerate(out):
            if not (math.isfinite(x) and x > 0.0):
                raise _opt_fail(prefix, f"atol[{i}]", x, "must be finite and > 0", fix)
        return out
    x = _as_float(atol, prefix + "atol", fix)
    if not (math.isfinite(x) and x > 0.0):
        raise _opt_fail(prefix, "atol", x, "must be finite and > 0", fix)
    return x


def _check_max_step(max_step, prefix: str = ""):
    """max_step: None or a number > 0 (s; inf = no limit)."""
    if max_step is None:
        return None
    fix = "the largest step in s, a number > 0 (inf, the default, for no limit)"
    x = _as_float(max_step, prefix + "max_step", fix)
    if not x > 0.0:  # NaN fails too
        raise _opt_fail(prefix, "max_step", x, "must be > 0", fix)
    return x


def _check_max_steps(max_steps, prefix: str = "") -> int | None:
    """max_steps: None (the default, :func:`default_max_steps` of the run's
    rod count) or a whole number >= 1."""
    if max_steps is None:
        return None
    fix = (f"the most accepted steps a run may take, a whole number >= 1 (default "
           f"{DEFAULT_MAX_STEPS} up to 50 rods)")
    n = _whole_number(max_steps, 1, prefix, "max_steps", fix)
    if n > 2**63 - 1:
        raise _opt_fail(prefix, "max_steps", max_steps, "is too large (2**63 - 1 at most)", fix)
    return n


def _whole_number(value, least: int, prefix: str, name: str, fix: str) -> int:
    """An int, or a float holding a whole number (not a bool), >= ``least``;
    else a ModelError naming ``prefix + name``."""
    if isinstance(value, (bool, np.bool_)) or not (
            isinstance(value, (int, np.integer)) or (
                isinstance(value, (float, np.floating)) and float(value).is_integer())):
        raise _opt_fail(prefix, name, value, "is not a whole number", fix)
    if value < least:
        raise _opt_fail(prefix, name, value, f"is < {least}", fix)
    return int(value)


def _state_is_complex(y0) -> bool:
    try:
        return bool(np.iscomplexobj(y0))
    except (TypeError, ValueError):  # ragged: _state_vector says what is wrong
        return False


def _check_n_output(n_output, prefix: str = ""):
    """n_output: None (every accepted step) or a whole number >= 2."""
    if n_output is None:
        return None
    fix = ("the number of equally spaced output samples, a whole number >= 2 "
           "(or leave it out: every step)")
    return _whole_number(n_output, 2, prefix, "n_output", fix)


def _check_method_engine(method, engine, prefix: str = "") -> None:
    """method: a key of METHODS; engine: one of _ENGINES; "rust" only with DOP853."""
    if not isinstance(engine, str) or engine not in _ENGINES:
        raise ModelError(f"{prefix}engine: {engine!r}; use one of "
                         f"{', '.join(repr(e) for e in _ENGINES)}")
    if not isinstance(method, str) or method not in METHODS:
        raise ModelError(f"{prefix}method: {method!r}; use one of "
                         f"{', '.join(repr(m) for m in METHODS)}")
    if engine == "rust" and method != "DOP853":
        raise ModelError(f"{prefix}method: engine='rust' integrates with DOP853 only, got "
                         f"method={method!r}; use method 'DOP853' or engine 'scipy'")


def _state_vector(y0, what: str = "y0") -> np.ndarray:
    """A 1-D float state (a copy), or a ModelError naming ``what``."""
    if _state_is_complex(y0):  # numpy would keep the real parts (a ComplexWarning only)
        raise ModelError(f"{what}: complex values; the state is real (m, rad, m/s, rad/s), "
                         "give a float array (y0.real if the imaginary parts are meant to be "
                         "zero)")
    try:
        y = np.array(y0, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ModelError(f"{what}: expected a 1-D array of 2n numbers (SPEC §3 layout), "
                         f"got {type(y0).__name__} ({exc})") from None
    if y.ndim != 1:
        raise ModelError(f"{what}: expected a 1-D array of 2n numbers (SPEC §3 layout), "
                         f"got shape {y.shape}")
    return y


def _check_finite_state(y, nr: int, what: str = "y0") -> None:
    """ModelError naming the first non-finite entry of a state, by label."""
    bad = np.flatnonzero(~np.isfinite(y))
    if bad.size:
        j = int(bad[0])
        raise ModelError(f"{what}[{j}] ({state_labels(nr)[j]}) is not finite ({y[j]}); "
                         "every entry of the state must be a finite number (SPEC §3 layout)")


def _check_t_span(t_span) -> tuple[float, float]:
    try:
        t0, t1 = t_span
    except (TypeError, ValueError):
        raise ModelError(f"t_span: {t_span!r}; give (t0, t1) in s") from None
    fix = "(t0, t1) in s"
    t0, t1 = _as_float(t0, "t_span[0]", fix), _as_float(t1, "t_span[1]", fix)
    if not (math.isfinite(t0) and math.isfinite(t1)):
        raise ModelError(f"t_span: ({t0!r}, {t1!r}) is not finite; give {fix}")
    return t0, t1


def default_atol(params, rtol: float) -> np.ndarray:
    """Per-component absolute tolerance ``rtol × scale``.

    Scales: R_p → planet radius (m); every angle → 1 rad; x_i → 1e-4 ·
    (y_i + u_i) (m, a strain of 1e-4); Ṙ_p → circular speed at the surface
    √(mu/radius) (m/s); angle rates → surface orbital rate √(mu/radius³)
    (rad/s); ẋ_i → x scale × √(k_i/m_i) (m/s, the axial mode).
    """
    params = params_of(params)
    n = n_coords(params)
    mu, R = float(params["planet"]["mu"]), float(params["planet"]["radius"])
    n0 = np.sqrt(mu / R**3)
    q = np.ones(n)
    qd = np.full(n, n0)
    q[0], qd[0] = R, np.sqrt(mu / R)
    for i, (s, rate) in enumerate(zip(params["tether"]["segments"], _spring_rates(params))):
        xs = 1e-4 * (float(s["length"]) + float(s["unstretched"]))
        q[8 + 3 * i] = xs
        qd[8 + 3 * i] = xs * max(rate, n0)
    return rtol * np.concatenate([q, qd])


def _spring_rates(params) -> np.ndarray:
    """sqrt(k_i / m_i) (rad/s) of each tether segment, its spring on its own
    mass (0 for a segment without a spring): the axial time scale that sets
    the default atol, the step-count floor and the first-step hint."""
    return np.array([math.sqrt(float(s["stiffness"]) / float(s["mass"]))
                     for s in params_of(params)["tether"]["segments"]])


def atmosphere_top(params, rho_negligible: float = RHO_NEGLIGIBLE) -> float | None:
    """Altitude (m) where the exponential density falls to ``rho_negligible``
    (kg/m³): ``h_ref + H ln(rho_ref / rho_negligible)``; None in vacuum,
    and for ``rho_ref = 0`` (an atmosphere of zero density: a vacuum run
    with the atmosphere section kept, e.g. a sweep's baseline member)."""
    atm = params_of(params).get("atmosphere")
    if not atm or not float(atm["rho_ref"]) > 0.0:
        return None
    return float(atm["h_ref"]) + float(atm["scale_height"]) * np.log(
        float(atm["rho_ref"]) / rho_negligible)


class _Event:
    def __init__(self, fn, name, terminal, direction, builtin=False):
        self.fn, self.name, self.builtin = fn, name, builtin
        self.max_count = int(terminal) if terminal is not None and terminal is not False else 0
        self.direction = float(direction or 0.0)
        self.times: list[float] = []
        self.states: list[np.ndarray] = []

    def __call__(self, t, y):
        try:
            g = float(self.fn(t, y))
        except Exception as exc:  # name the function; the engines stop with IntegrationError
            raise _EventError(f"event function '{self.name}' raised "
                              f"{type(exc).__name__}: {exc}") from exc
        if math.isnan(g):  # it could never cross zero: say so instead of never firing
            raise _EventError(f"event function '{self.name}' returned NaN at t = {t:.9g} s; "
                              "an event function must return a number whose sign changes "
                              "when the event happens")
        return g


class _EventError(Exception):
    """A user's event function raised (the message names it)."""


class _Radii:
    """Distances from the planet centre (m) of the orbiter c.m., the lowest
    rod mass point and the system c.m. for one state, computed in p
    components with plain floats (|R| is frame-independent); ~50× cheaper
    than :func:`kinematics` for a single state.  Cached per (t, y): the
    built-in events share one evaluation."""

    def __init__(self, params):
        pr, orb = params["probe"], params["orbiter"]
        self.ap = [float(v) for v in pr.get("attach", (0, 0, 0))]
        self.apr = [float(v) for v in pr.get("attach_rate", (0, 0, 0))]
        self.ao = [float(v) for v in orb.get("attach", (0, 0, 0))]
        self.aor = [float(v) for v in orb.get("attach_rate", (0, 0, 0))]
        segs = params["tether"]["segments"]
        self.segs = [(float(s["length"]), float(s["unstretched"]), 0.5 * float(s["mass"]))
                     for s in segs]
        self.m_p, self.m_o = float(pr["mass"]), float(orb["mass"])
        self.M = self.m_p + self.m_o + sum(2 * m for _, _, m in self.segs)
        self.N = len(segs)
        self.key, self.value = None, None

    @staticmethod
    def _rot(a1, a2, a3, v):
        c1, s1, c2, s2, c3, s3 = (math.cos(a1), math.sin(a1), math.cos(a2), math.sin(a2),
                                  math.cos(a3), math.sin(a3))
        x, y, z = v
        # Rx(a3)
        y, z = c3 * y - s3 * z, s3 * y + c3 * z
        # Ry(a2)
        x, z = c2 * x + s2 * z, -s2 * x + c2 * z
        # Rz(a1)
        x, y = c1 * x - s1 * y, s1 * x + c1 * y
        return x, y, z

    def __call__(self, t, y):
        key = (float(t), y.tobytes())
        if key == self.key:
            return self.value
        q = y.tolist()
        t = float(t)
        rp = [a + r * t for a, r in zip(self.ap, self.apr)]
        bx, by, bz = self._rot(q[3], q[4], q[5], rp)
        bx += q[0]
        m = self.m_p
        cx, cy, cz = m * q[0], 0.0, 0.0
        rmin = math.inf
        f1, f2 = (3.0 - math.sqrt(3.0)) / 6.0, (3.0 + math.sqrt(3.0)) / 6.0
        for i, (yi, ui, mh) in enumerate(self.segs):
            a1, a2, x = q[6 + 3 * i : 9 + 3 * i]
            c2 = math.cos(a2)
            ux, uy, uz = math.cos(a1) * c2, math.sin(a1) * c2, -math.sin(a2)
            for f in (f1, f2):
                px, py, pz = bx + f * yi * ux, by + f * yi * uy, bz + f * yi * uz
                rmin = min(rmin, math.sqrt(px * px + py * py + pz * pz))
                cx, cy, cz = cx + mh * px, cy + mh * py, cz + mh * pz
            L = yi + ui + x
            bx, by, bz = bx + L * ux, by + L * uy, bz + L * uz
        j = 6 + 3 * self.N
        ro = [a + r * t for a, r in zip(self.ao, self.aor)]
        ox, oy, oz = self._rot(q[j], q[j + 1], q[j + 2], ro)
        ox, oy, oz = ox + bx, oy + by, oz + bz
        cx, cy, cz = cx + self.m_o * ox, cy + self.m_o * oy, cz + self.m_o * oz
        r_o = math.sqrt(ox * ox + oy * oy + oz * oz)
        r_cm = math.sqrt(cx * cx + cy * cy + cz * cz) / self.M
        self.key, self.value = key, (r_o, rmin, r_cm)
        return self.value


def _builtin_events(params, stop_on_exit, tension_limit, top):
    R = float(params["planet"]["radius"])
    radii = _Radii(params)
    segs = params["tether"]["segments"]
    n = n_coords(params)
    ix = 8 + 3 * np.arange(len(segs))
    k = np.array([float(s["stiffness"]) for s in segs])
    c = np.array([float(s["damping"]) for s in segs])
    evs = [
        _Event(lambda t, y: y[0] - R, IMPACT_EVENTS[0], True, -1, True),
        _Event(lambda t, y: radii(t, y)[0] - R, IMPACT_EVENTS[1], True, -1, True),
        _Event(lambda t, y: radii(t, y)[1] - R, IMPACT_EVENTS[2], True, -1, True),
    ]
    if top is not None:
        evs.append(_Event(lambda t, y: radii(t, y)[2] - R - top,
                          "atmosphere_exit", bool(stop_on_exit), +1, True))
    if tension_limit is not None:
        lim = float(tension_limit)
        evs.append(_Event(lambda t, y: np.max(k * y[ix] + c * y[n + ix]) - lim,
                          "tension_limit", False, +1, True))
    return evs


def _user_events(events, taken):
    if events is None:
        return []
    if callable(events):
        events = [events]
    out = []
    builtin = set(taken)
    for j, fn in enumerate(events):
        if not callable(fn):
            raise ModelError(f"events[{j}]: {type(fn).__name__} is not callable; give "
                             "functions g(t, y) -> float (scipy's event protocol)")
        name = getattr(fn, "__name__", None) or f"event_{j}"
        if name in builtin:
            raise ModelError(f"events[{j}]: its name {name!r} is a built-in event's; rename the "
                             "function (its results are keyed by name) or pass "
                             "builtin_events=False")
        if name == "<lambda>" or name in taken:
            name = f"event_{j}"
        taken.add(name)
        terminal = getattr(fn, "terminal", False)
        if not (terminal is None or isinstance(terminal, (bool, np.bool_)) or (
                isinstance(terminal, (int, np.integer)) and terminal >= 0)):
            raise ModelError(f"events[{j}] ({name}).terminal: {terminal!r}; give True/False or "
                             "a whole number >= 0 (stop at that occurrence)")
        direction = getattr(fn, "direction", 0.0)
        if isinstance(direction, (bool, np.bool_)) or not isinstance(
                direction, (int, float, np.number)) or not math.isfinite(float(direction)):
            raise ModelError(f"events[{j}] ({name}).direction: {direction!r}; give -1, 0 or 1 "
                             "(descending, either, ascending)")
        out.append(_Event(fn, name, terminal, direction))
    return out


class _Progress:
    """Simulated time done of t_span: a tqdm bar, or without tqdm a stderr
    line (rewritten in place on a terminal; in 10 % steps, one line each,
    into a file or pipe). A run that stops early (atmosphere exit, an event)
    says so when it closes."""

    def __init__(self, enabled, t0, t1):
        self.bar, self.t0, self.span, self.last = None, t0, abs(t1 - t0) or 1.0, -1
        self.t1, self.t, self.enabled = t1, t0, enabled
        if not enabled:
            return
        self.tty = bool(getattr(sys.stderr, "isatty", lambda: False)())
        try:
            from tqdm.auto import tqdm
            self.bar = tqdm(
                total=self.span, desc="simulate", leave=True,
                bar_format="{desc}: {percentage:3.0f}%|{bar}| t = {n:.1f} of {total:.1f} s "
                           "[{elapsed} elapsed]",
            )
            self.pos = 0.0
        except ImportError:
            self.bar = None

    def update(self, t):
        if not self.enabled:
            return
        self.t = t
        done = min(abs(t - self.t0), self.span)
        if self.bar is not None:
            self.bar.update(done - self.pos)
            self.pos = done
        else:
            pct = int(100 * done / self.span)
            if not self.tty:
                pct -= pct % 10
            if pct != self.last:
                self.last = pct
                sys.stderr.write(f"{chr(13) if self.tty else ''}simulate: t = {t:.6g} s "
                                 f"({pct:3d}%){'' if self.tty else chr(10)}")
                sys.stderr.flush()

    def close(self):
        if not self.enabled:
            return
        early = abs(self.t - self.t0) < self.span * (1 - 1e-9)
        if self.bar is not None:
            self.bar.close()
            if early:
                sys.stderr.write(f"simulate: stopped at t = {self.t:.6g} s, before "
                                 f"t_end = {self.t1:.6g} s\n")
        else:
            end = (f", stopped before t_end = {self.t1:.6g} s" if early else "")
            sys.stderr.write(f"{chr(13) if self.tty else ''}simulate: t = {self.t:.6g} s"
                             f"{end}{' ' * 8 if self.tty else ''}\n")
        sys.stderr.flush()


def _output_grid(t_eval, n_output, t0: float, t1: float):
    """Output times: ``t_eval`` as given, ``n_output`` equally spaced, or None
    (every accepted step). A ``t_eval`` must be 1-D, finite, inside t_span
    and ordered in the direction of integration, and not given with
    ``n_output`` (ModelError naming it; scipy itself accepted some and
    returned one sample)."""
    if t_eval is not None:
        if n_output is not None:
            raise ModelError("t_eval: give t_eval or n_output, not both")
        try:
            grid = np.array(t_eval, dtype=float)
        except (TypeError, ValueError):
            raise ModelError(f"t_eval: expected a 1-D array of times (s), got "
                             f"{type(t_eval).__name__}") from None
        if grid.ndim != 1:
            raise ModelError(f"t_eval: expected a 1-D array of times (s), got shape {grid.shape}")
        if not np.all(np.isfinite(grid)):
            raise ModelError("t_eval: not all finite; give times in s")
        lo, hi = min(t0, t1), max(t0, t1)
        if grid.size and (grid.min() < lo or grid.max() > hi):
            raise ModelError(f"t_eval: times from {grid.min():.6g} to {grid.max():.6g} s are not "
                             f"all within t_span = ({t0:.6g}, {t1:.6g}) s")
        steps = np.diff(grid) * (1.0 if t1 >= t0 else -1.0)
        if np.any(steps < 0):
            raise ModelError("t_eval: not in the order of integration; sort it "
                             f"({'increasing' if t1 >= t0 else 'decreasing'})")
        return grid
    if n_output is not None:
        return np.linspace(t0, t1, int(n_output))
    return None


def _check_threshold(value, name: str, fix: str, positive: bool = True):
    """None, or :func:`aerotether.params._number` (finite; > 0 with ``positive``)."""
    return None if value is None else _number(value, name, fix, "pos" if positive else None)


#: What the thresholds of simulate / simulate_batch are, for their messages
_TENSION_FIX = "the tension in N above which tension_limit events are recorded (or None)"
_TOP_FIX = "the c.m. altitude in m of the atmosphere_exit event (or None: density 1e-12 kg/m^3)"
_FIRST_STEP_FIX = "the first step in s (or None: the solver's choice)"


def _check_system(system) -> None:
    """A System (anything with rhs), not its parameter dict."""
    if isinstance(system, Mapping):
        raise ModelError("system: a parameter dict, not a System; build one with "
                         "aerotether.System.from_dict(params)")
    if not callable(getattr(system, "rhs", None)):
        raise ModelError(f"system: {type(system).__name__} has no rhs(t, y); give an "
                         "aerotether.System (or the numpy reference System)")


def simulate(
    system: Any,
    y0,
    t_span: Sequence[float],
    method: str = "DOP853",
    rtol: float = 1e-9,
    atol=None,
    events: Callable | Sequence[Callable] | None = None,
    n_output: int | None = None,
    max_step: float = np.inf,
    engine: str = "scipy",
    progress: bool = False,
    stop_on_exit: bool = False,
    tension_limit: float | None = None,
    *,
    t_eval=None,
    atmosphere_top_altitude: float | None = None,
    builtin_events: bool = True,
    first_step: float | None = None,
    max_steps: int | None = None,
) -> Trajectory:
    """Integrate ``system.rhs`` from ``y0`` over ``t_span = (t0, t1)`` (s).
    ``t1 < t0`` integrates backward in time (as ``solve_ivp`` does), on
    either engine.

    Parameters
    ----------
    system : object with ``rhs(t, y)`` and the canonical params (``to_dict()``
        or ``params``): :class:`aerotether.System`, ``aerotether.reference.System``.
    y0 : initial state (2n,), SPEC §3 (see :func:`aerotether.initial.initial_state`).
    method : scipy solver name (``METHODS``).
    rtol : relative tolerance.  atol : absolute tolerance, scalar or (2n,);
        None → :func:`default_atol` (rtol × a scale per component).
    events : user event function(s), scipy protocol (module doc).
    n_output : if given, output on ``n_output`` equally spaced times over
        t_span (dense output), else at every accepted step.  ``t_eval``
        gives explicit output times instead.  A terminal event's time and
        state is always the last sample.  With a grid, both engines also
        record the lowest radii, peak dynamic pressures and peak spring
        tensions over every accepted step (``settings["step_extrema"]``,
        {name: [value, t]}, :data:`aerotether.analysis.EXTREMES`), which the
        samples can miss; :func:`aerotether.analysis.extremes` combines the
        two, and the run summary and sweep rows use it.
    max_step : s.  first_step : s or None (solver's choice).
    engine : "scipy" (default): scipy's solver stepped here, the rhs in
        Rust; "rust": the whole trajectory in the Rust DOP853 (same steps,
        events and output; method DOP853 only; user event functions are
        called back from Rust, holding the GIL, so only runs without them
        release it; the system must be Rust-backed: :class:`aerotether.System`
        or ``_core.System``).
    progress : show a progress bar (tqdm if installed, else a stderr line).
    stop_on_exit : make ``atmosphere_exit`` terminal.
    tension_limit : N; records ``tension_limit`` events when any spring's
        tension rises above it.
    atmosphere_top_altitude : m; the ``atmosphere_exit`` threshold on the
        c.m. altitude; None → :func:`atmosphere_top` (density 1e-12 kg/m³).
    builtin_events : False switches all built-in events off.
    max_steps : the most accepted steps the run may take (None:
        :func:`default_max_steps`, 1e6 up to 50 rods and (N / 50)² times that
        beyond, which no Mars pass comes near); reaching
        it raises IntegrationError naming it, with the steps so far.  Before
        the first step the run is also refused (IntegrationError naming
        max_steps) when the rounding noise of ``rhs`` at y0 alone would need
        over 100 × max_steps steps over t_span (a step-size collapse,
        typically from masses and a stiffness spanning many orders of
        magnitude; explicit methods only: RK23, RK45, DOP853).  Both start
        checks need a Rust-backed system.  A run that nothing stops early
        (no ``stop_on_exit`` at an atmosphere's top) gets a RunWarning before
        flying when its springs alone need more than max_steps explicit
        steps over t_span: at least |t1 - t0| ω / 6, ω = max sqrt(k_i / m_i).

    Returns
    -------
    Trajectory with ``status`` 0 (reached t1) or 1 (terminal event), the
    events (name → times, s; ``event_states`` name → states).

    Raises
    ------
    IntegrationError : the solver failed, ``rhs`` raised, an event
        function raised (the message names it), or the run reached (or at
        its start was found to need far more than) ``max_steps`` steps; ``.trajectory`` is the
        partial result (status −1) up to the last accepted step (the steps
        before the one whose events could not be evaluated).
    NotImplementedError : engine="rust" with a system that is not Rust-backed.
    ModelError : (a ValueError) a bad argument, before integrating, the
        message naming it: an unknown method or engine, engine="rust" with
        another method, rtol outside [100 eps, 1), atol not > 0 (or not 2n
        long), max_step not > 0, n_output not a whole number >= 2, t_span
        not finite, y0 of the wrong length, complex or not finite (the
        entry named), max_steps not a whole number >= 1, t_eval not 1-D,
        finite, inside t_span and in order (or given with n_output),
        stop_on_exit / builtin_events not booleans, tension_limit or
        first_step not finite and > 0, atmosphere_top_altitude not finite,
        a parameter dict given for the system; or a mass matrix at y0 that cannot be solved to
        working precision (condition number of its diagonally scaled form
        past 1/eps: masses and inertias spanning too many orders of
        magnitude).
    """
    _check_method_engine(method, engine)
    _check_system(system)
    rtol = _check_rtol(rtol)
    stop_on_exit = _bool(stop_on_exit, "stop_on_exit", "True: stop at atmosphere exit")
    builtin_events = _bool(builtin_events, "builtin_events", "False: no built-in events")
    tension_limit = _check_threshold(tension_limit, "tension_limit", _TENSION_FIX)
    atmosphere_top_altitude = _check_threshold(atmosphere_top_altitude,
                                               "atmosphere_top_altitude", _TOP_FIX, positive=False)
    first_step = _check_threshold(first_step, "first_step", _FIRST_STEP_FIX)
    max_step = _check_max_step(max_step)
    max_step = np.inf if max_step is None else max_step
    n_output = _check_n_output(n_output)
    max_steps = _check_max_steps(max_steps)
    params = params_of(system)
    n = n_coords(params)
    if max_steps is None:
        max_steps = default_max_steps(n_rods(params))
    atol = _check_atol(atol, 2 * n)
    y0 = _state_vector(y0)
    if y0.size != 2 * n:
        raise ModelError(f"y0: expected {2 * n} entries for N = {n_rods(params)} rods, "
                         f"got {y0.size}")
    _check_finite_state(y0, n_rods(params))
    t0, t1 = _check_t_span(t_span)
    if atol is None:
        atol = default_atol(params, rtol)
    top = atmosphere_top_altitude if atmosphere_top_altitude is not None else (
        atmosphere_top(params))
    evs = _builtin_events(params, stop_on_exit, tension_limit, top) if builtin_events else []
    if builtin_events and tension_limit is not None:
        _warn_tension_at_start(params, y0, tension_limit)
    if method in _EXPLICIT and not (stop_on_exit and top is not None and builtin_events):
        _warn_steps_past_limit(params, t0, t1, max_steps)
    evs += _user_events(events, {e.name for e in evs})

    counts = {"nfev": 0}
    rhs = system.rhs

    def fun(t, y):
        counts["nfev"] += 1
        return rhs(t, y)

    grid = _output_grid(t_eval, n_output, t0, t1)
    sgn = 1.0 if t1 >= t0 else -1.0

    ts, ys = [], []
    gi = 0  # next grid index

    def emit_grid(sol, t_hi, inclusive=True):
        nonlocal gi
        while gi < grid.size and (sgn * (grid[gi] - t_hi) < 0 or
                                  (inclusive and grid[gi] == t_hi)):
            ts.append(grid[gi])
            ys.append(np.asarray(sol(grid[gi]), dtype=float))
            gi += 1

    if grid is None or (grid.size and grid[0] == t0):
        ts.append(t0)
        ys.append(y0.copy())
        if grid is not None:
            gi = 1

    settings = dict(method=method, rtol=rtol, atol=np.broadcast_to(atol, (2 * n,)).tolist(),
                    max_step=max_step if np.isfinite(max_step) else "inf", engine=engine,
                    t_span=[t0, t1], n_output=n_output, stop_on_exit=stop_on_exit,
                    tension_limit=tension_limit, atmosphere_top=top,
                    events=[e.name for e in evs], state_labels=state_labels(n_rods(params)),
                    max_steps=max_steps)

    if engine == "rust":
        core = _rust_system(system, params)
        if method != "DOP853":
            raise ValueError(f"engine='rust' integrates with DOP853 only, got method={method!r}")
        # user events are called back from Rust (with the GIL, as "user:k")
        user = [e for e in evs if not e.builtin]
        names = [e.name if e.builtin else f"user:{user.index(e)}" for e in evs]
        bar = _Progress(progress, t0, t1)
        try:
            try:
                res = _core.integrate_system(
                    core, y0, t0, t1, rtol=rtol, atol=np.broadcast_to(atol, (2 * n,)).tolist(),
                    max_step=max_step, first_step=first_step,
                    t_eval=_rust_t_eval(grid, t0), events=names,
                    stop_on_exit=stop_on_exit, tension_limit=tension_limit, atmosphere_top=top,
                    user_events=[(e, e.direction, e.max_count or None) for e in user] or None,
                    max_steps=max_steps)
                res["event_names"] = [e.name for e in evs]  # Rust calls user events "user"
                if res.get("terminal_index") is not None:
                    res["terminal_event"] = evs[int(res["terminal_index"])].name
            except ModelError:  # the start check: a mass matrix beyond working precision
                raise
            except ValueError as exc:  # scipy's ValueErrors: non-finite y0, bad options
                res = _failed_start(y0, t0, grid, [e.name for e in evs], str(exc))
            except KeyboardInterrupt as exc:  # Ctrl-C: keep the run up to where it stopped
                part = getattr(exc, "result", None)
                if part is None:
                    raise
                part["event_names"] = [e.name for e in evs]
                try:
                    traj = _rust_trajectory(part, system, params, y0, t0, grid, settings)
                except IntegrationError as stopped:  # (a cancelled run reads as failed)
                    traj = stopped.trajectory
                raise _interrupted(traj) from None
            traj = _rust_trajectory(res, system, params, y0, t0, grid, settings)
            bar.update(traj.t[-1] if traj.t.size else t0)
        finally:
            bar.close()
        return traj

    watch = _StepWatch(system, params) if grid is not None else None
    if watch is not None:
        watch.add(t0, y0)

    def result(status, message):
        settings.update(nfev=counts["nfev"], n_steps=n_steps,
                        njev=getattr(solver, "njev", 0), nlu=getattr(solver, "nlu", 0))
        if watch is not None:
            settings["step_extrema"] = watch.result()
        Y = np.array(ys).T if ys else np.zeros((2 * n, 0))
        return Trajectory(
            t=np.array(ts), y=Y, params=plain_copy(params), settings=settings, status=status,
            message=message, events={e.name: np.array(e.times) for e in evs},
            event_states={e.name: np.array(e.states).T.reshape(2 * n, -1) for e in evs},
            system=system)

    def failed(what, message):
        """IntegrationError with the partial trajectory: every accepted step is
        in ts/ys already; on a grid the solver's last state is added (as the
        Rust engine does)."""
        if grid is not None and (not ts or ts[-1] != solver.t):
            ts.append(solver.t)
            ys.append(solver.y.copy())
        if n_steps == 0:
            what += _first_step_hint(params)
        return IntegrationError(f"integration failed at t = {solver.t:.9g} s: {what}",
                                result(-1, message))

    n_steps = 0
    solver = None
    core = _start_checker(system)
    if core is not None:  # the Rust engine's start checks (ModelError raised)
        # the noise probe estimates an explicit method's steps; an implicit
        # one (Radau, BDF, LSODA), chosen for a stiff model, gets the
        # conditioning check only
        why = core._start_check(y0.tolist(), t0, t1, rtol,
                                np.broadcast_to(atol, (2 * n,)).tolist(),
                                max_steps if method in _EXPLICIT else None)
        if why is not None:
            raise IntegrationError(f"integration could not start at t = {t0} s: {why}",
                                   result(-1, why))
    bar = _Progress(progress, t0, t1)
    try:
        try:
            solver = METHODS[method](fun, t0, y0, t1, rtol=rtol, atol=atol, max_step=max_step,
                                     first_step=first_step)
            g = np.array([e(t0, y0) for e in evs])
        except Exception as exc:
            raise IntegrationError(f"integration could not start at t = {t0} s: {exc}",
                                   result(-1, str(exc))) from exc
        status, message = None, ""
        while status is None:
            t_old = solver.t
            try:
                msg = solver.step()
            except Exception as exc:
                raise failed(f"{type(exc).__name__}: {exc}", str(exc)) from exc
            if solver.status == "failed":
                raise failed(msg, str(msg))
            n_steps += 1
            t_new, y_new = solver.t, solver.y
            sol = None
            t_stop = None
            if evs:
                try:
                    g_new = np.array([e(t_new, y_new) for e in evs])
                except _EventError as exc:
                    raise failed(exc, str(exc)) from exc
                up = (g <= 0) & (g_new >= 0)
                down = (g >= 0) & (g_new <= 0)
                d = np.array([e.direction for e in evs])
                active = np.nonzero((up & (d > 0)) | (down & (d < 0)) | ((up | down) & (d == 0)))[0]
                if active.size:
                    sol = solver.dense_output()
                    roots = []
                    for j in active:
                        ev = evs[j]
                        try:
                            tr = brentq(lambda s: ev(s, sol(s)), t_old, t_new,
                                        xtol=4 * _EPS, rtol=4 * _EPS)
                        except _EventError as exc:
                            raise failed(exc, str(exc)) from exc
                        roots.append((sgn * tr, j, tr))
                    for _, j, tr in sorted(roots):
                        ev = evs[j]
                        ev.times.append(tr)
                        ev.states.append(np.asarray(sol(tr), dtype=float))
                        if ev.max_count and len(ev.times) >= ev.max_count:
                            t_stop = tr
                            message = f"terminal event '{ev.name}' at t = {tr:.9g} s"
                            break
                    if t_stop is not None:  # drop later roots of this step
                        for _, j, tr in sorted(roots):
                            e = evs[j]
                            while e.times and sgn * (e.times[-1] - t_stop) > 0:
                                e.times.pop()
                                e.states.pop()
                g = g_new
            if t_stop is not None:
                if grid is not None:
                    emit_grid(sol, t_stop, inclusive=False)
                ts.append(t_stop)
                ys.append(np.asarray(sol(t_stop), dtype=float))
                if watch is not None:
                    watch.add(t_stop, ys[-1])
                status = 1
            else:
                if watch is not None:
                    watch.add(t_new, y_new)
                if grid is not None:
                    if sol is None and gi < grid.size and sgn * (grid[gi] - t_new) <= 0:
                        sol = solver.dense_output()
                    if sol is not None:
                        emit_grid(sol, t_new)
                else:
                    ts.append(t_new)
                    ys.append(y_new.copy())
                if solver.status == "finished":
                    status, message = 0, "reached the end of t_span"
            bar.update(ts[-1] if t_stop is not None else t_new)
            if status is None and n_steps >= max_steps:
                why = _core._max_steps_message(max_steps, n_steps, t_new - t_old, t_new, (t0, t1))
                raise failed(why, why)
    except KeyboardInterrupt:  # Ctrl-C: keep every step taken so far
        if solver is None:
            raise
        raise _interrupted(failed("interrupted (Ctrl-C)", "interrupted (Ctrl-C)").trajectory
                           ) from None
    finally:
        bar.close()
    return result(status, message)


def _warn_tension_at_start(params, y0, limit: float) -> None:
    """A warning when a spring is already past ``tension_limit`` at the start:
    the event records upward crossings only, so its first time would read as
    the first exceedance when it is not (an API audit's 2,000 N limit on the
    Mars preset, at 2,596 N from t = 0, reported 356.6 s)."""
    from aerotether.analysis.derived import spring_tensions
    from aerotether.errors import RunWarning, warn_user

    peak = float(np.max(spring_tensions(params, y0)))
    if peak > limit:
        warn_user(f"tension_limit: a spring is at {peak:,.1f} N at the start, already above "
                  f"the limit of {limit:,.1f} N; the tension_limit event records upward "
                  "crossings only, so its first time is not when the limit was first exceeded",
                  RunWarning)


#: |ω h| an explicit Runge-Kutta step cannot exceed on an undamped
#: oscillation and stay stable (DOP853's stability interval is shorter);
#: the Mars preset at rtol 1e-9 steps at ω h ≈ 0.9 after its pass.
_STABLE_OMEGA_H = 6.0


def _warn_steps_past_limit(params, t0: float, t1: float, max_steps: int) -> None:
    """A RunWarning, before flying, when the tether's springs alone need
    more than ``max_steps`` steps of an explicit method over the whole
    t_span: at least |t1 - t0| ω / 6 of them, ω = max sqrt(k_i / m_i) of
    the segments (the Mars preset's 1.6 rad/s). Only for a run that nothing
    stops early (no atmosphere exit that ends it). An audit's t_end = 1e9 s
    with stop_on_exit = false ran 2.5 minutes into a max_steps error."""
    omega = float(_spring_rates(params).max())  # 0 without springs: nothing to say
    floor = abs(t1 - t0) * omega / _STABLE_OMEGA_H
    if floor > max_steps:
        from aerotether.errors import RunWarning, warn_user

        warn_user(f"t_span: {abs(t1 - t0):.6g} s with tether springs ringing at up to "
                  f"{omega:.3g} rad/s needs at least {floor:.3g} steps of an explicit method, "
                  f"more than max_steps = {max_steps:,}: the run will stop with a max_steps "
                  "error part way; shorten t_end, stop at atmosphere exit (stop_on_exit), or "
                  "raise max_steps", RunWarning)


def _start_checker(system):
    """The ``_core.System`` whose start checks (conditioning, rounding
    noise) a scipy run gets: the system's own, or for the numpy reference
    one built from its params (the same model); None for any other rhs."""
    core = _core_of(system)
    if core is not None:
        return core
    from aerotether.reference import System as ReferenceSystem

    if isinstance(system, ReferenceSystem):
        try:
            return _core.System(system.params)
        except Exception:  # noqa: BLE001 - params the Rust core refuses: no checks, as before
            return None
    return None


def _interrupted(traj) -> RunInterrupted:
    """The RunInterrupted of a run stopped by Ctrl-C, holding ``traj``."""
    where = f" at t = {traj.t[-1]:.9g} s" if traj is not None and traj.t.size else ""
    return RunInterrupted(f"interrupted{where}", traj)


def _extremes_as_lists(extremes) -> dict:
    """{name: (value, t)} as ``settings["step_extrema"]`` keeps it (JSON: lists of floats)."""
    return {k: [float(v), float(tv)] for k, (v, tv) in extremes.items()}


class _StepWatch:
    """The scipy engine's record of :data:`aerotether.analysis.EXTREMES`
    over the start and every accepted step of a run with an output grid (the
    Rust engine's ``StepExtrema``): steps are kept in blocks of ``BLOCK``
    and reduced (``analysis.sample_extremes``), so memory stays bounded."""

    BLOCK = 2048

    def __init__(self, system, params):
        self.params = params
        self.core = _core_of(system)
        self.ts, self.ys, self.best = [], [], None

    def add(self, t, y):
        self.ts.append(float(t))
        self.ys.append(np.array(y, dtype=float))
        if len(self.ts) >= self.BLOCK:
            self._reduce()

    def _reduce(self):
        from aerotether.analysis.derived import fold_extremes, sample_extremes

        if not self.ts:
            return
        try:
            got = sample_extremes(self.params, np.array(self.ys).T, np.array(self.ts),
                                  core=self.core)
        except (ValueError, FloatingPointError):  # a state the model cannot evaluate
            got = None  # (the Rust engine skips such steps too)
        self.best = got if self.best is None else fold_extremes(self.best, got)
        self.ts, self.ys = [], []

    def result(self) -> dict:
        self._reduce()
        return _extremes_as_lists(self.best or {})


# ---------------------------------------------------------------------------
# The Rust engine (rust/integrate/tether.rs via _core.integrate_system/_batch)
# ---------------------------------------------------------------------------


def _core_of(system):
    """The ``_core.System`` behind ``system`` (itself, or an aerotether.System's
    ``_core``), or None for a Python rhs."""
    core = getattr(system, "_core", system)
    return core if isinstance(core, _core.System) else None


def _rust_system(system, params):
    """The ``_core.System`` behind ``system``; NotImplementedError if it has none
    (a Python rhs cannot run inside the Rust integrator)."""
    core = _core_of(system)
    if core is not None:
        return core
    raise NotImplementedError(
        f"engine='rust' integrates the Rust model itself; {type(system).__name__} is not "
        "Rust-backed (use aerotether.System, or engine='scipy' for a Python rhs)")


def _failed_start(y0, t0, grid, names, message):
    """A result dict for a run that could not start (as _core returns one)."""
    n2 = y0.size
    keep = grid is None  # on a grid, _rust_trajectory adds t0 itself
    return {"t": np.array([t0] if keep else []), "y": y0.reshape(n2, 1) if keep else
            np.zeros((n2, 0)), "nfev": 0, "njev": 0, "n_accepted": 0, "n_rejected": 0,
            "status": -1, "message": message, "start_failed": True,
            "t_events": [np.zeros(0) for _ in names], "y_events": [np.zeros((0, n2)) for _ in names],
            "event_names": list(names), "terminal_event": None, "t_last": t0, "y_last": y0,
            "model_error": None}


def _grid_starts_at(grid, t0) -> bool:
    return grid is not None and grid.size > 0 and grid[0] == t0


def _rust_t_eval(grid, t0):
    """The output times to ask Rust for: the grid without a leading t0 (the
    scipy engine records y0 there without computing a dense output, which
    would cost three rhs evaluations; solve_ivp, whose rules Rust follows,
    interpolates)."""
    if grid is None:
        return None
    return (grid[1:] if _grid_starts_at(grid, t0) else grid).tolist()


def _rust_trajectory(res, system, params, y0, t0, grid, settings):
    """The Trajectory of a ``_core`` result dict, exactly as the scipy engine
    builds it (output rules, events, status and message); raises
    IntegrationError with the partial trajectory when the run failed."""
    n2 = 2 * n_coords(params)

    def rows(a, k):  # (k, 2n) from the dict's array (which has y0's length)
        a = np.asarray(a, dtype=float)
        return a.reshape(k, n2) if a.size else np.zeros((k, n2)) if k == 0 else a

    t = np.asarray(res["t"], dtype=float)
    y = rows(np.asarray(res["y"], dtype=float).T, t.size).T
    names = list(res["event_names"])
    t_events = [np.asarray(v, dtype=float) for v in res["t_events"]]
    y_events = [rows(v, te.size) for v, te in zip(res["y_events"], t_events)]
    status = int(res["status"])
    no_start = status == -1 and bool(res.get("start_failed") or str(res["message"]).startswith(
        ("right-hand side failed at t =", "event function failed at t =")))  # (the Rust
    # driver's words for f(t0, y0) or an event function failing at t0)
    if _grid_starts_at(grid, t0) and y0.size == n2:  # y0 itself, as the scipy engine records it
        t = np.concatenate([[t0], t])
        y = np.column_stack([y0, y])
    message = ""
    if status == 1:
        k = names.index(res["terminal_event"])
        t_stop = float(t_events[k][-1])
        message = f"terminal event '{names[k]}' at t = {t_stop:.9g} s"
        if not t.size or t[-1] != t_stop:  # a grid: the event point is the last sample
            t = np.append(t, t_stop)
            y = np.column_stack([y, y_events[k][-1]])
    elif status == 0:
        message = "reached the end of t_span"
    else:
        t_last = float(res["t_last"])
        if grid is not None and (not t.size or t[-1] != t_last) and not no_start:
            t = np.append(t, t_last)
            y = np.column_stack([y, np.asarray(res["y_last"], dtype=float)])
        message = str(res["model_error"] or res["message"])
    settings = dict(settings)
    settings.update(nfev=int(res["nfev"]), n_steps=int(res["n_accepted"]), njev=0, nlu=0)
    if res.get("step_extrema") is not None:  # a grid: extremes over every accepted step
        settings["step_extrema"] = _extremes_as_lists(res["step_extrema"])
    traj = Trajectory(
        t=t, y=y, params=plain_copy(params), settings=settings, status=status, message=message,
        events=dict(zip(names, t_events)),
        event_states={nm: ye.T.reshape(n2, -1) for nm, ye in zip(names, y_events)},
        system=system)
    if status == -1:
        t_last = float(res["t_last"])
        if no_start:
            raise IntegrationError(f"integration could not start at t = {t0} s: {message}", traj)
        what = (f"ModelError: {res['model_error']}" if res["model_error"] else
                str(res["message"]))
        if int(res["n_accepted"]) == 0:
            what += _first_step_hint(params)
        raise IntegrationError(f"integration failed at t = {t_last:.9g} s: {what}", traj)
    return traj


#: A tether spring ringing faster than this (s) is named when the first step fails.
_FAST_SPRING_PERIOD = 1e-3


def _first_step_hint(params) -> str:
    """For a run that failed before its first step was accepted: the tether
    spring with the shortest period 2 pi sqrt(m / k), named when it rings
    faster than 1 kHz. The explicit integrator's trial stages overshoot such
    a spring, out of the physical region (an audit: a Young's modulus typed
    as the stiffness ended in "R_p must be > 0, got -2.9e7")."""
    rates = _spring_rates(params)
    i = int(np.argmax(rates))
    if not rates[i] > 0.0:  # no springs
        return ""
    period = 2.0 * math.pi / rates[i]
    if period >= _FAST_SPRING_PERIOD:
        return ""
    seg = params["tether"]["segments"][i]
    return (f" (before the first step was accepted; the stiffest spring, tether.segments[{i}]"
            f" with stiffness {float(seg['stiffness']):.6g} N/m on {float(seg['mass']):.6g} kg, "
            f"rings with a period of about {period:.3g} s: check that the stiffness is the "
            "spring constant E A / L in N/m, or fly a model this stiff with method='Radau')")


def simulate_batch(
    systems: Sequence[Any],
    y0s,
    t_span: Sequence[float],
    method: str = "DOP853",
    rtol: float = 1e-9,
    atol=None,
    n_output: int | None = None,
    max_step: float = np.inf,
    stop_on_exit: bool = False,
    tension_limit: float | Sequence[float | None] | None = None,
    *,
    t_eval=None,
    atmosphere_top_altitude: float | Sequence[float | None] | None = None,
    first_step: float | None = None,
    n_threads: int | None = None,
    progress: bool = False,
    max_steps: int | None = None,
) -> list[Trajectory | IntegrationError]:
    """Integrate many systems at once in the Rust DOP853, in parallel.

    Member k is ``(systems[k], y0s[k])``; every member gets
    ``simulate(systems[k], y0s[k], t_span, engine="rust", ...)``'s result
    with the same options — ``rtol``, ``atol``, ``n_output`` / ``t_eval``,
    ``max_step`` / ``first_step`` (s), ``stop_on_exit``, ``max_steps`` as
    there (the built-in events; ``atol=None`` → each
    member's :func:`default_atol`; ``tension_limit`` and
    ``atmosphere_top_altitude`` may also be one value per member; None →
    each member's :func:`atmosphere_top`).  The members run on
    ``n_threads`` threads (None: all cores) with the GIL released, each with
    its own solver and workspace.  ``progress=True`` shows members done and
    the rate (tqdm if installed, else a stderr line); the members then run
    in chunks of at least 4 per thread, one batch call each.

    Returns one entry per member, in order: its :class:`Trajectory`, or the
    :class:`~aerotether.errors.IntegrationError` ``simulate`` would have
    raised (``.trajectory`` the partial result), so a failing member never
    stops the others.  A member whose y0 has the wrong length fails the
    same way (message names y0), and so does one that reaches ``max_steps``
    or is refused by the start checks (a mass matrix beyond working
    precision, rounding noise needing far more than max_steps steps: see
    :func:`simulate`).
    """
    if method != "DOP853":
        raise ModelError(f"method: simulate_batch integrates with DOP853 only, got "
                         f"method={method!r}; use 'DOP853' (or simulate(..., engine='scipy'))")
    rtol = _check_rtol(rtol)
    stop_on_exit = _bool(stop_on_exit, "stop_on_exit", "True: stop at atmosphere exit")
    first_step = _check_threshold(first_step, "first_step", _FIRST_STEP_FIX)
    atol = _check_atol(atol, None)  # the length is checked per member, by the Rust core
    max_step = _check_max_step(max_step)
    max_step = np.inf if max_step is None else max_step
    n_output = _check_n_output(n_output)
    max_steps = _check_max_steps(max_steps)
    check_cores(n_threads, "n_threads")
    systems = list(systems)
    y0s = [_state_vector(v, f"y0s[{k}]") for k, v in enumerate(y0s)]
    m = len(systems)
    if len(y0s) != m:
        raise ModelError(f"y0s: {len(y0s)} initial states for {m} systems; give one each")
    t0, t1 = _check_t_span(t_span)

    def per_member(v, what):
        if v is None or np.isscalar(v):
            return [v] * m
        v = list(v)
        if len(v) != m:
            raise ModelError(f"{what}: {len(v)} values for {m} members; give one each (or "
                             "one value for all)")
        return v

    limits = [_check_threshold(v, f"tension_limit[{k}]", _TENSION_FIX)
              for k, v in enumerate(per_member(tension_limit, "tension_limit"))]
    tops_in = [_check_threshold(v, f"atmosphere_top_altitude[{k}]", _TOP_FIX, positive=False)
               for k, v in enumerate(per_member(atmosphere_top_altitude,
                                                "atmosphere_top_altitude"))]
    for member in systems:
        _check_system(member)
    params = [params_of(s) for s in systems]
    if max_steps is None:  # one limit for the batch: that of its most rods
        max_steps = default_max_steps(max((n_rods(p) for p in params), default=0))
    cores = [_rust_system(s, p) for s, p in zip(systems, params)]
    tops = [float(tp) if tp is not None else atmosphere_top(p) for tp, p in zip(tops_in, params)]
    if atol is None:
        atols = [default_atol(p, rtol).tolist() for p in params]
    else:
        atols = [np.broadcast_to(np.asarray(atol, dtype=float), (2 * n_coords(p),)).tolist()
                 if np.ndim(atol) == 0 or len(atol) == 2 * n_coords(p) else list(atol)
                 for p in params]
    grid = _output_grid(t_eval, n_output, t0, t1)
    y0_lists = [v.tolist() for v in y0s]
    if progress:
        threads = n_threads or os.cpu_count() or 1
        size = max(4 * threads, -(-m // 20))
    else:
        size = max(m, 1)
    bar = MemberProgress(m, 0, progress and m > 0, desc="simulate_batch")
    results = []
    try:
        for a in range(0, m, size):
            sl = slice(a, a + size)
            results += _core.integrate_batch(
                cores[sl], y0_lists[sl], t0, t1, rtol=rtol, atol=atols[sl], max_step=max_step,
                first_step=first_step, stop_on_exit=stop_on_exit, tension_limit=limits[sl],
                atmosphere_top=tops[sl], n_threads=n_threads, t_eval=_rust_t_eval(grid, t0),
                max_steps=max_steps)
            bar.update(len(cores[sl]))
    finally:
        bar.close()
    out: list[Trajectory | IntegrationError] = []
    for sys_, p, y0, res, lim, top, a in zip(systems, params, y0s, results, limits, tops, atols):
        N = n_rods(p)
        settings = {"method": method, "rtol": rtol, "atol": a,
                    "max_step": max_step if np.isfinite(max_step) else "inf", "engine": "rust",
                    "t_span": [t0, t1], "n_output": n_output, "stop_on_exit": stop_on_exit,
                    "tension_limit": lim, "atmosphere_top": top,
                    "events": list(res["event_names"]), "state_labels": state_labels(N),
                    "max_steps": max_steps}
        if y0.size != 2 * n_coords(p):
            res = dict(res, start_failed=True)
        try:
            out.append(_rust_trajectory(res, sys_, p, y0, t0, grid, settings))
        except IntegrationError as exc:
            out.append(exc)
    return out


def simulate_scenarios(scenarios, *, n_threads: int | None = None
                       ) -> list[Trajectory | BaseException]:
    """Fly scenarios as ``Scenario.run()`` would, the Rust-capable ones
    batched in :func:`simulate_batch` (grouped by their shared settings),
    the others (``simulation.engine = "scipy"``, another method, ``atol``
    of their own shape) one by one.  Returns one entry per scenario: its
    Trajectory, or the exception its run raised."""
    scenarios = list(scenarios)
    out: list[Any] = [None] * len(scenarios)
    groups: dict[str, list[int]] = {}
    for k, sc in enumerate(scenarios):
        sim = dict(sc.simulation)
        if sim.get("engine", "rust") not in ("rust", "auto", None) or sim.get(
                "method", "DOP853") != "DOP853":
            try:
                out[k] = sc.run()
            except Exception as exc:  # noqa: BLE001 - one member's failure is its result
                out[k] = exc
            continue
        key = repr([sim.get(name) for name in (
            "t_start", "t_end", "rtol", "atol", "stop_on_exit", "n_output", "max_step",
            "max_steps")])
        groups.setdefault(key, []).append(k)
    for ks in groups.values():
        sim = scenarios[ks[0]].simulation
        members, ok = [], []
        for k in ks:
            try:
                members.append((scenarios[k].system, scenarios[k].y0))
                ok.append(k)
            except Exception as exc:  # noqa: BLE001
                out[k] = exc
        if not ok:
            continue
        kw = {name: sim[name] for name in ("rtol", "atol", "stop_on_exit", "n_output",
                                           "max_step", "max_steps") if sim.get(name) is not None}
        try:
            res = simulate_batch(
                [s for s, _ in members], [y for _, y in members], scenarios[ok[0]].t_span,
                tension_limit=[scenarios[k].simulation.get("tension_limit") for k in ok],
                n_threads=n_threads, **kw)
        except Exception as exc:  # noqa: BLE001 - e.g. a bad atol: every member fails alike
            res = [exc] * len(ok)
        for k, r in zip(ok, res):
            if isinstance(r, Trajectory):
                r.scenario = scenarios[k]._flown()
            out[k] = r
    return out
