"""Targeting: the value of one scenario parameter that reaches a final orbit.

Aerocapture is steered by a handful of numbers fixed before arrival: the
tether's angle α0 at the entry radius, the periapsis radius of the arrival
conic, and the atmosphere the designer assumes.  :func:`target` finds, for
one such parameter (a dotted path, as in :mod:`aerotether.scenarios.paths`), the value
that ends the flight at a target eccentricity or apoapsis radius, by a
bracketing root solve (Brent) where each evaluation is a whole flight.

It also reports the *capture margin*: the distance, in the same parameter,
from the solution to the escape boundary (the value at which e_final = 1),
found by a second root solve in the same bracket when the bracket holds it.
The margin is in the path's own units (``TargetResult.units``); a relative
figure is given only where one means something (``margin_relative_to``: a
density, a mass, a drag coefficient, ...), not for angles or for radii from
the planet centre (``orbit.r_periapsis``: km of periapsis altitude).
Units: SI throughout (m, rad, kg/m³); ``*_deg`` paths take degrees.

Only a parameter that varies continuously can be root-solved: whole numbers
(``tether.n_rods``, ``simulation.n_output``, ``simulation.max_steps``) and
choices (``orbit.kind``, ``simulation.engine``, ...) are refused before any
flight; sweep them instead (:func:`aerotether.sweep`).
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field

import numpy as np

from aerotether.errors import TargetingError

__all__ = ["TargetResult", "target", "final_orbit"]


@dataclass(repr=False)
class TargetResult:
    """The outcome of :func:`target` (SI units; the parameter in its path's units)."""

    path: str
    value: float  # the parameter value that reaches the target
    e_final: float  # c.m. osculating eccentricity at the end of that flight
    r_apoapsis: float  # m; inf when not captured
    escape_value: float | None  # where e_final = 1 (None: not inside the bracket)
    margin: float | None  # |value - escape_value|, in ``units``
    # margin / |value|: kept for existing callers, but it means something only
    # when ``margin_relative_to`` is not None (not for an angle, whose zero is
    # a choice of axis, nor for a radius from the planet centre)
    relative_margin: float | None
    runs: list = field(default_factory=list)  # (value, e_final, r_apoapsis) of each flight, each value once
    scenario: object = None  # the targeted Scenario
    units: str = ""  # of value, escape_value and margin ("deg", "m", "kg/m^3", ...)
    # what relative_margin is a fraction of, where that is meaningful
    # ("the density", ...); None where it is not (angles, radii, offsets)
    margin_relative_to: str | None = None
    period: float = math.nan  # s, of the final orbit at ``value``; inf when not captured

    def _altitude(self, radius_value: float) -> float | None:
        """``radius_value`` (m from the planet centre) as an altitude, m."""
        try:
            return radius_value - float(self.scenario.params["planet"]["radius"])
        except (AttributeError, KeyError, TypeError, ValueError):
            return None

    def margin_text(self) -> str:
        """The capture margin in words, in the path's units."""
        if self.margin is None:
            return "capture margin: the escape boundary is outside the bracket"
        escape = f"{self.path} = {self.escape_value:.8g}" + (f" {self.units}" if self.units else "")
        alt = self._altitude(self.escape_value) if self.path in _ALTITUDE_NAMES else None
        if alt is not None:  # a radius: the same distance, read as altitude
            name = _ALTITUDE_NAMES[self.path]
            return (f"capture margin: {self.margin / 1e3:.4g} km of {name} (escape at {name} "
                    f"{alt / 1e3:.4f} km, {escape})")
        if self.units == "m":
            size = f"{self.margin / 1e3:.4g} km"
        else:
            size = f"{self.margin:.4g}" + (f" {self.units}" if self.units else "")
            if self.units in ("rad", "rad/s"):  # an angle: also in degrees, never a %
                size += f" = {math.degrees(self.margin):.4g} {self.units.replace('rad', 'deg')}"
        if self.margin_relative_to is not None and self.relative_margin is not None:
            size += f", {100 * self.relative_margin:.3g} % of {self.margin_relative_to}"
        return f"capture margin: {size} (escape at {escape})"

    def __repr__(self) -> str:
        units = f" {self.units}" if self.units else ""
        margin = ("escape outside the bracket" if self.margin is None else
                  f"margin {self.margin:.4g}{units}")
        return (f"TargetResult({self.path} = {self.value:.8g}{units} -> e_final "
                f"{self.e_final:.6f}, {margin}, {len(self.runs)} flights)")

    def _repr_html_(self) -> str:
        from aerotether.model.records import html_table

        u = self.units
        rows = [(self.path, f"{self.value:.8g}", u),
                ("e_final", f"{self.e_final:.6f}", "1"),
                ("r_apoapsis", f"{self.r_apoapsis:.6g}", "m"),
                ("escape_value", "outside the bracket" if self.escape_value is None
                 else f"{self.escape_value:.8g}", u),
                ("margin", "-" if self.margin is None else f"{self.margin:.4g}", u),
                ("flights", str(len(self.runs)), "")]
        return html_table(f"TargetResult: {self.margin_text()}", rows)

    def __str__(self) -> str:
        value = f"{self.path} = {self.value:.8g}" + (f" {self.units}" if self.units else "")
        alt = self._altitude(self.value) if self.path in _ALTITUDE_NAMES else None
        if alt is not None:
            value += f" ({_ALTITUDE_NAMES[self.path]} {alt / 1e3:.4f} km)"
        lines = [f"{value}  ->  e_final = {self.e_final:.6f}"]
        if math.isfinite(self.r_apoapsis):
            lines.append(f"apoapsis radius = {self.r_apoapsis / 1e3:.1f} km")
        if math.isfinite(self.period):
            lines.append(f"period = {self.period:.6g} s ({self.period / 3600.0:.4g} h)")
        lines.append(self.margin_text())
        lines.append(f"{len(self.runs)} flights")
        return "\n".join(lines)


#: Radius paths whose margin reads as a change of altitude (km).
_ALTITUDE_NAMES = {"orbit.r_periapsis": "periapsis altitude",
                   "initial.r_cm": "starting altitude"}
#: Quantities measured from a true zero (a fraction of them means something),
#: and what to call them: not angles, radii from the planet centre, offsets
#: (h_ref, attach, center) or signed rates.
_RATIO_QUANTITIES = {"rho_ref": "the density", "scale_height": "the scale height",
                     "mu": "mu", "mass": "the mass", "inertia": "the inertia",
                     "cd": "the drag coefficient", "area": "the area", "length": "the length",
                     "diameter": "the diameter", "unstretched": "the unstretched length",
                     "stiffness": "the stiffness", "damping": "the damping",
                     "orbit.v_inf": "v_inf", "simulation.tension_limit": "the tension limit"}
#: Paths that are not a continuous number: there is no root between two values.
_WHOLE_NUMBER_PATHS = {"tether.n_rods": "a whole number of rods",
                       "simulation.n_output": "a whole number of output samples",
                       "simulation.max_steps": "a whole number of steps"}
_CHOICE_PATHS = ("orbit.kind", "initial.rate", "initial.inbound", "initial.stretch",
                 "simulation.stop_on_exit", "simulation.method", "simulation.engine")


def _path_units(parsed) -> tuple[str, str | None]:
    """(units, what a fraction of the value is of, or None) of a parsed path."""
    from aerotether.scenarios.paths import axis_units

    key = parsed.tokens[-1][0]
    name = key if parsed.section == "params" else f"{parsed.section}.{key}"
    return axis_units(parsed.text), None if parsed.degrees else _RATIO_QUANTITIES.get(name)


def final_orbit(scenario, **run_kw) -> tuple[float, float, object]:
    """Fly ``scenario``; return (e_final, r_apoapsis in m (inf if e >= 1), trajectory)."""
    e, ra, traj, problem = _fly_to_final_orbit(scenario, **run_kw)
    if problem is not None:
        _, what, fix = problem
        raise TargetingError(f"{what}; {fix}")
    return e, ra, traj


def _fly_to_final_orbit(scenario, **run_kw):
    """(e_final, r_apoapsis, trajectory, problem): problem is None, or
    ("impact" | "undecided", what happened, how to fix it) when the flight
    has no final orbit."""
    from aerotether.analysis.derived import elements_of
    from aerotether.analysis.outcome import NOT_THROUGH, pass_undecided
    from aerotether.flight.events import IMPACT_EVENTS
    from aerotether.geometry.kinematics import kinematics

    traj = scenario.run(**run_kw)
    if any(traj.events.get(k, np.empty(0)).size for k in IMPACT_EVENTS):
        return math.nan, math.nan, traj, (
            "impact", f"the flight hit the surface at t = {traj.t[-1]:.1f} s",
            "no final orbit to target")
    end = kinematics(traj.params, traj.y[:, -1], float(traj.t[-1]))
    if pass_undecided(traj.params, traj, end.cm_r, end.cm_v):
        return math.nan, math.nan, traj, (
            "undecided", (f"the flight ended at t = {traj.t[-1]:.1f} s before its pass was "
                          f"over ({NOT_THROUGH}): its e is not the final orbit's"),
            "give a later simulation.t_end")
    el = elements_of(traj)
    e, a = float(el.e[-1]), float(el.a[-1])
    ra = a * (1.0 + e) if e < 1.0 else math.inf
    return e, ra, traj, None


def _real(value, name: str):
    """None or a finite real number; TargetingError naming ``name``."""
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(
            float(value)):
        raise TargetingError(f"{name} = {value!r}: give a finite number")
    return float(value)


def _check_path(spec, path: str, bracket):
    """The parsed ``path`` if it is one continuous number of the scenario;
    TargetingError (before any flight) for a whole number or a choice."""
    from aerotether.scenarios.paths import _base_value, parse_path

    parsed = parse_path(path, spec)  # ModelError, with a did-you-mean, if unknown
    values = "[...]"
    try:
        lo, hi = (float(v) for v in bracket)
        if 0 <= math.floor(hi) - math.ceil(lo) <= 20:
            values = str(list(range(math.ceil(lo), math.floor(hi) + 1)))
    except (TypeError, ValueError, OverflowError):
        pass
    def sweep_it(values):
        return (f"sweep it instead and compare the members' e_final: "
                f"aerotether.sweep(scenario, grid={{{path!r}: {values}}})")

    if parsed.n_rods or path in _WHOLE_NUMBER_PATHS:
        raise TargetingError(
            f"{path}: {_WHOLE_NUMBER_PATHS.get(path, 'a whole number')}, which a root solve "
            f"cannot target (it would ask for fractional values between the bracket's ends); "
            f"{sweep_it(values)}")
    if path in _CHOICE_PATHS:
        raise TargetingError(f"{path}: a choice, not a number a root solve can target; "
                             f"{sweep_it('[...]')}")
    if parsed.section == "params":  # the base's value must be one number
        node = _base_value(parsed, spec)
        if isinstance(node, bool) or not isinstance(node, numbers.Real):
            if isinstance(node, (list, tuple)):
                one = (f" (e.g. {path}[0])" if parsed.tokens[-1][1] is None and node
                       and isinstance(node[0], numbers.Real) else "")
                raise TargetingError(f"{path}: a list in the scenario, not one number a root "
                                     f"solve can target; name one of its entries{one}")
            raise TargetingError(f"{path}: {node!r} in the scenario, not a number a root solve "
                                 "can target; sweep it (aerotether.sweep)")
    return parsed


def _check_apoapsis_target(r_apoapsis: float, spec, path: str, lo: float) -> None:
    """An apoapsis radius the final orbit can have: above the planet's surface
    and not below the periapsis (the bracket's lowest, when ``path`` is one)."""
    def radius_of(section, key, dotted):
        if path == dotted:
            return lo, f"{dotted} = {lo:.8g} m, the bracket's lower end"
        try:
            value = float(spec[section][key] if section != "planet"
                          else spec["params"]["planet"][key])
        except (KeyError, TypeError, ValueError):
            return None, ""
        return value, f"{dotted} = {value:.8g} m"

    radius, r_text = radius_of("planet", "radius", "planet.radius")
    r_p, p_text = radius_of("orbit", "r_periapsis", "orbit.r_periapsis")
    if radius is not None and not r_apoapsis > radius:
        floor = max(radius, r_p if r_p is not None else radius)  # what a radius must exceed
        hints = [f"; if you meant {v_text}, give r_apoapsis = {v:.8g}" for v, v_text in (
            (r_apoapsis * 1e3, f"{r_apoapsis:.8g} km"),
            (r_apoapsis + radius, f"an altitude of {r_apoapsis:.8g} m")) if v >= floor]
        raise TargetingError(
            f"r_apoapsis = {r_apoapsis:.8g} m is inside the planet ({r_text}): give the "
            "apoapsis radius in m from the planet centre, not km or an altitude"
            + "".join(hints))
    if r_p is not None and r_apoapsis < r_p:
        raise TargetingError(
            f"r_apoapsis = {r_apoapsis:.8g} m is below the periapsis radius ({p_text}), and "
            "an apoapsis is at least the periapsis: give the apoapsis radius in m from the "
            f"planet centre, >= {r_p:.8g} m (not an altitude)")


def _period_of(e: float, ra: float, mu: float) -> float:
    """Period (s) of the orbit of eccentricity ``e`` and apoapsis radius
    ``ra`` (m): 2 pi sqrt(a^3 / mu), a = ra / (1 + e); inf when open."""
    if not (e < 1.0 and math.isfinite(ra)):
        return math.inf
    return 2.0 * math.pi * math.sqrt((ra / (1.0 + e)) ** 3 / mu)


def _apoapsis_text(ra: float) -> str:
    return "inf (escaped)" if math.isinf(ra) else f"{ra:.7g} m"


def target(scenario, path: str, bracket, *, e_final: float | None = None,
           r_apoapsis: float | None = None, period: float | None = None,
           xtol: float | None = None,
           margin: bool = True, progress: bool = False, **run_kw) -> TargetResult:
    """Find the value of ``path`` in ``bracket`` that reaches the target orbit.

    Parameters
    ----------
    scenario : :class:`aerotether.scenarios.Scenario`
    path : dotted path of the parameter (``initial.alpha0_deg``,
        ``orbit.r_periapsis``, ``atmosphere.rho_ref``, ...; see
        :mod:`aerotether.scenarios.paths`): one continuous number (not
        ``tether.n_rods`` or another whole number or choice: sweep those).
    bracket : (lo, hi) values of the parameter; the target must lie between
        the final orbits they give.
    e_final : target eccentricity (< 1 for a capture).  Or
    r_apoapsis : target apoapsis radius of the captured orbit, m from the
        planet centre (above the planet's radius and the periapsis radius).  Or
    period : target period of the captured orbit, s (longer than that of the
        circular orbit at the periapsis radius is not checked before flying;
        a period no bracket reaches is reported after the two end flights).
    xtol : absolute tolerance on the parameter (default 1e-10 of the bracket).
    margin : also locate the escape boundary (e_final = 1) for the margin.
    progress : print each flight as it starts (the value flown) and its
        e_final when it lands.
    run_kw : passed to ``Scenario.run`` (rtol, engine, ...).

    Raises
    ------
    TargetingError : before any flight, for a bad target, bracket or path
        (a whole number such as ``tether.n_rods``, a choice, an r_apoapsis
        inside the planet or below the periapsis); when no bracket exists
        (both ends on the same side of the target), naming the two final
        orbits; a flight hit the surface; or a flight ended before its pass
        was over (``simulation.t_end`` too early: its e is not yet the final
        orbit's) -- these two name the path's value that was flown.
    ModelError : a bad path, bracket end or run setting (naming it).
    """
    from scipy.optimize import brentq

    from aerotether.scenarios.paths import _base_spec
    from aerotether.scenarios.scenario import member_scenario

    if sum(x is not None for x in (e_final, r_apoapsis, period)) != 1:
        raise TargetingError("give exactly one of e_final=, r_apoapsis= or period= as the target")
    e_final = _real(e_final, "e_final")
    r_apoapsis = _real(r_apoapsis, "r_apoapsis")
    period = _real(period, "period")
    if period is not None and not period > 0:
        raise TargetingError(f"period = {period}: give the orbit's period in s (> 0)")
    if e_final is not None and not (0.0 <= e_final < 1.0):
        raise TargetingError(f"e_final = {e_final}: a captured orbit has 0 <= e < 1")
    if r_apoapsis is not None and not r_apoapsis > 0:
        raise TargetingError(f"r_apoapsis = {r_apoapsis}: give a radius in m (> 0)")
    spec = _base_spec(scenario)
    parsed = _check_path(spec, path, bracket)
    try:
        lo, hi = (float(v) for v in bracket)
    except (TypeError, ValueError):
        raise TargetingError(f"bracket = {bracket!r}: give two numbers (lo, hi), the values "
                             f"of {path} between which to search") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise TargetingError(f"bracket = {bracket}: give (lo, hi) with lo < hi, both finite")
    if r_apoapsis is not None:
        _check_apoapsis_target(r_apoapsis, spec, path, lo)
    if xtol is None:
        xtol = 1e-10 * (hi - lo)
    xtol = _real(xtol, "xtol")
    if not xtol > 0:
        raise TargetingError(f"xtol = {xtol}: give a tolerance > 0 in the units of {path}")
    units, relative_to = _path_units(parsed)
    # value -> (e_final, r_apoapsis), in the order flown: Brent's method asks for
    # the bracket ends again, the root once more, and the escape solve the ends
    # a third time
    flown: dict = {}

    def fly(x):
        if x in flown:
            return flown[x]
        sc = member_scenario(scenario, {path: x})
        if progress:  # the value as the flight starts, its e_final when it lands
            print(f"  flight {len(flown) + 1}: {path} = {x:.10g} ...", end="", flush=True)
        try:
            e, ra, _, problem = _fly_to_final_orbit(sc, **run_kw)
        except BaseException:
            if progress:
                print(" failed", flush=True)
            raise
        if progress:
            print(" failed" if problem is not None else f" e_final = {e:.6f}", flush=True)
        if problem is not None:
            kind, what, fix = problem
            where = {lo: " (the bracket's lower end)", hi: " (the bracket's upper end)"}.get(x, "")
            if kind == "impact":
                fix = "narrow the bracket"
            raise TargetingError(f"{path} = {x:.10g}{where}: {what}; {fix}")
        flown[x] = (e, ra)
        return e, ra

    mu = float(_base_spec(scenario)["params"]["planet"]["mu"])

    def miss(x):  # monotone through capture: 1/r_a and 1/T are 0 at escape
        e, ra = fly(x)
        if e_final is not None:
            return e - e_final
        if period is not None:
            return 1.0 / period - 1.0 / _period_of(e, ra, mu)
        return 1.0 / r_apoapsis - (0.0 if math.isinf(ra) else 1.0 / ra)

    m_lo, m_hi = miss(lo), miss(hi)
    if m_lo == 0.0:
        x = lo
    elif m_hi == 0.0:
        x = hi
    elif m_lo * m_hi > 0:
        (x0, (e0, ra0)), (x1, (e1, ra1)) = (lo, flown[lo]), (hi, flown[hi])
        side = "above" if m_lo > 0 else "below"  # a larger e, or apoapsis (or an escape)
        if e_final is not None:
            found = f"e_final = {e0:.6f} at {x0:.8g} and {e1:.6f} at {x1:.8g}"
            goal = f"e_final = {e_final}"
        elif period is not None:
            found = (f"period = {_period_of(e0, ra0, mu):.7g} s at {x0:.8g} and "
                     f"{_period_of(e1, ra1, mu):.7g} s at {x1:.8g}")
            goal = f"period = {period:.8g} s"
        else:
            found = (f"r_apoapsis = {_apoapsis_text(ra0)} at {x0:.8g} and "
                     f"{_apoapsis_text(ra1)} at {x1:.8g}")
            goal = f"r_apoapsis = {r_apoapsis:.8g} m"
        raise TargetingError(
            f"{path}: no bracket: {found}, both on the same side of {goal} (both {side} it). "
            "Widen or move the bracket."
        )
    else:
        x = brentq(miss, lo, hi, xtol=xtol, rtol=4 * np.finfo(float).eps)
    e_x, ra_x = fly(x)
    xe = gap = relative = None
    if margin and (flown[lo][0] - 1.0) * (flown[hi][0] - 1.0) < 0:  # the bracket holds escape
        xe = brentq(lambda v: fly(v)[0] - 1.0, lo, hi, xtol=xtol, rtol=4 * np.finfo(float).eps)
        gap = abs(x - xe)
        relative = gap / abs(x) if x != 0 else math.inf
    return TargetResult(path=path, value=x, e_final=e_x, r_apoapsis=ra_x, escape_value=xe,
                        margin=gap, relative_margin=relative,
                        runs=[(v, e, ra) for v, (e, ra) in flown.items()],
                        scenario=member_scenario(scenario, {path: x}), units=units,
                        margin_relative_to=relative_to, period=_period_of(e_x, ra_x, mu))
