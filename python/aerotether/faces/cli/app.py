"""The ``aerotether`` command line.

Commands
    ``aerotether run mars [--rods N] [--rate relative|inertial] [--out run.nc] [--plots DIR]``
        Fly the paper's Mars aerocapture (Biswell et al. 1998, Section VII;
        :func:`aerotether.scenarios.mars_aerocapture`) or
        ``aerotether run scenario.toml [...]`` a scenario file
        (:class:`aerotether.scenarios.Scenario`).  Shows a progress bar,
        writes the trajectory (NetCDF, default ``<scenario name>.nc`` in the
        current directory) and prints a one-screen summary: outcome, final
        eccentricity, inclination change, lowest altitudes, clearance in
        scale heights, peak tension against the breaking load, peak dynamic
        pressure, periapsis time, run time.  ``--plots DIR`` also writes the
        paper's Figs. 3–9 (:mod:`aerotether.plots`).
    ``aerotether plot run.nc [--out DIR]``
        The figures of a saved trajectory.
    ``aerotether show-scenario mars > mars.toml``
        A scenario as an editable TOML file (with the preset's assumptions
        as comments).
    ``aerotether target SCENARIO PATH LO HI --e-final E | --r-apoapsis M``
        Root-solve one parameter in [LO, HI] for a final orbit
        (:func:`aerotether.target`), with the capture margin.
    ``aerotether sweep`` / ``plot-sweep``
        Parameter sweeps (:mod:`aerotether.cli_sweep`), when available.
    ``aerotether --version``

Exit codes
    0 success; 1 the integration failed (its message is printed and the
    partial trajectory saved); 2 a usage error — a missing or unreadable
    file, bad TOML, a bad parameter (the message names the field, e.g.
    ``aerotether: error: probe.mass: ...``), an unknown preset.  User errors
    are one line on stderr, never a traceback.  130 on Ctrl-C and 143 on
    SIGTERM (a batch scheduler's stop): both stop the same way, keeping
    what was done (``run`` saves the trajectory so far, ``sweep`` its
    finished members for ``--resume``) and stopping any worker processes.

Units
    The summary prints km, s, deg, N and Pa; files are SI (m, s, rad).
"""

from __future__ import annotations

import argparse
import contextlib
import math
import sys
import time
import warnings
from collections.abc import Sequence
from pathlib import Path

__all__ = ["main", "load_scenario", "summarize", "scenario_toml", "PRESETS"]

from aerotether.faces.cli.common import PROG
#: Names ``run`` and ``show-scenario`` accept instead of a file.
PRESETS = {"mars": "Preset 'mars': the Mars aerocapture of Biswell, Puig-Suari, Longuski and "
                   "Tragesser (1998), Section VII: Table 1 (tether 64.47 kg, 21.05 km, "
                   "d = 1.472 mm; probe and orbiter 1000 kg; probe area 100 m^2) and Table 2 "
                   "(v_inf 2.649 km/s, r_p 3472.8 km, i = 24 deg, start at r_cm 3654.0 km, "
                   "alpha0 = 280.7 deg, alpha_dot0 = -0.01703 rad/s)."}


class UsageError(Exception):
    """A user mistake the CLI reports in one line (exit code 2)."""


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (usage is one ``--help`` away)."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


# ---------------------------------------------------------------------------
# scenarios
# ---------------------------------------------------------------------------
def load_scenario(name: str, rods: int | None = None, rate: str | None = None):
    """A preset name (:data:`PRESETS`) or a scenario TOML path -> Scenario.

    ``rods`` rebuilds the tether with that many rods (a preset directly, a
    file through the sweep's ``tether.n_rods``, which needs a uniform
    tether); ``rate`` sets ``initial.rate``."""
    from aerotether.scenarios.scenario import mars_aerocapture

    if rods is not None and rods < 1:
        raise UsageError(f"--rods: {rods}; give a whole number of rods >= 1")
    key = name.lower()
    path = Path(name)
    if key in PRESETS and not path.is_file():
        return mars_aerocapture(n_rods=3 if rods is None else rods,
                                rate=rate or "relative")
    if not path.exists():
        if path.suffix.lower() == ".toml" or "/" in name or "\\" in name:
            raise UsageError(f"{name}: no such file")
        raise UsageError(f"{name!r}: unknown scenario; presets: {', '.join(PRESETS)}, "
                         "or give the path of a scenario .toml file")
    if path.is_dir():
        raise UsageError(f"{name}: is a directory; give a scenario .toml file")
    from aerotether.scenarios.scenario import Scenario

    scenario = Scenario.from_toml(path)
    name = scenario.name
    if rods is not None:
        from aerotether.scenarios.paths import member_scenario

        old = len(scenario.params["tether"]["segments"])
        scenario = member_scenario(scenario, {"tether.n_rods": int(rods)})
        if int(rods) != old:  # the name (and the default output file) says so
            name = (name[: -len(f"_{old}rods")] if name.endswith(f"_{old}rods") else name)
            name += f"_{int(rods)}rods"
    if rate is not None and rate != scenario.initial.get("rate", "relative"):
        scenario = scenario.replace(initial={"rate": rate})
        name += f"_{rate}"
    return scenario.replace(name=name) if name != scenario.name else scenario


_UNITS = {
    "orbit": {"kind": '"hyperbolic" (give v_inf) or "elliptic" (give a or r_apoapsis)',
              "v_inf": "m/s, hyperbolic excess speed", "a": "m, semi-major axis",
              "r_apoapsis": "m", "r_periapsis": "m, periapsis radius (from the planet centre)",
              "inclination_deg": "deg", "raan_deg": "deg, longitude of the ascending node",
              "arg_periapsis_deg": "deg, argument of periapsis",
              "inclination": "rad", "raan": "rad", "arg_periapsis": "rad"},
    "initial": {"r_cm": "m, c.m. radius at the start",
                "alpha0_deg": "deg, tether from the local vertical, + along the motion",
                "alpha0": "rad, tether from the local vertical, + along the motion",
                "alpha_dot0": "rad/s, tether rate",
                "rate": '"relative" to the rotating local vertical, or "inertial"',
                "inbound": "start before periapsis", "stretch": '"spin" pre-stretch or "none"'},
    "simulation": {"t_start": "s", "t_end": "s (a run stops earlier on leaving the atmosphere)",
                   "rtol": "relative tolerance", "atol": "absolute tolerance",
                   "stop_on_exit": "stop when the c.m. leaves the atmosphere",
                   "n_output": "output samples (default: every step)",
                   "tension_limit": "N, breaking load (recorded, drawn in Fig. 5)",
                   "method": "scipy solver", "max_step": "s",
                   "max_steps": "most accepted steps (default 1e6)",
                   "engine": '"scipy" (default) or "rust"'},
}


def _as_degrees(rad: float) -> float | None:
    """Degrees that read back as exactly ``rad`` (rounded when that is exact)."""
    deg = math.degrees(rad)
    for cand in (round(deg, 10), deg):
        if math.radians(cand) == rad:
            return cand
    return None


def _uniform_tether_note(params) -> list[str]:
    """Comment lines before the first ``[[tether.segments]]``: the segments'
    stiffness and damping are derived, and the ``[tether.uniform]`` table
    that rebuilds a tether from its length, diameter and material (an
    audit: editing the length meant recomputing k and c by hand). The
    values are this tether's own; the damping ratio is an example."""
    from aerotether.model.plausibility import segment_modulus
    from aerotether.model.tomlio import toml_value

    segs = params["tether"]["segments"]
    d, modulus = float(segs[0]["diameter"]), segment_modulus(segs[0])
    length = sum(float(s["length"]) + float(s["unstretched"]) for s in segs)
    mass = sum(float(s["mass"]) for s in segs)
    ends = [float(params["probe"]["mass"]), float(params["orbiter"]["mass"])]
    unstretched = sum(float(s["unstretched"]) for s in segs) / length if length > 0 else 0.0
    rows = [("n_rods", len(segs), "rods"), ("length", length, "m, the whole tether"),
            ("diameter", d, "m"), ("mass", mass, "kg (or density = ..., kg/m^3)"),
            ("youngs_modulus", float(f"{modulus:.6g}"), "Pa"),
            ("damping_ratio", 0.05, "of the fundamental axial mode (an example)"),
            ("cd", float(params["tether"]["cd"]), "drag coefficient"),
            ("unstretched_fraction", float(f"{unstretched:.6g}"), ""),
            ("end_mass", ends, "kg, [probe, orbiter], for the damping")]
    uniform = all(math.isclose(float(s["diameter"]), d, rel_tol=1e-9)
                  and math.isclose(segment_modulus(s), modulus, rel_tol=1e-9) for s in segs)
    whose = "this tether's values" if uniform else (
        "the first segment's diameter and modulus: this tether's segments differ")
    out = ["# Each [[tether.segments]] below is one rod; its spring's stiffness (E A / L, N/m)",
           "# and damping (N s/m) are derived values. To change the tether's length, diameter,",
           "# material or number of rods, replace [tether] and every [[tether.segments]] with",
           f"# one table, which aerotether.uniform_tether() expands ({whose}):",
           "#   [tether.uniform]"]
    for key, value, note in rows:
        line = f"#   {key} = {toml_value(value)}"
        out.append(f"{line:<40} # {note}" if note else line)
    return out


def scenario_toml(scenario, source: str | None = None) -> str:
    """A scenario as an editable, commented TOML file that
    :meth:`Scenario.from_toml` reads back to the same scenario (angles
    written in degrees where that is exact).  ``source``: a comment line
    saying where the scenario comes from."""
    import textwrap

    from aerotether import __version__
    from aerotether.model.tomlio import to_toml, toml_value

    out = [f"# aerotether scenario {scenario.name!r} (SI units: m, kg, s, rad; *_deg in degrees)",
           f"# written by `aerotether show-scenario` (aerotether {__version__}).",
           "# Run it with:  aerotether run <this file>"]
    if source:
        out += ["#"] + textwrap.wrap(source, 97, initial_indent="# ", subsequent_indent="# ")
    if scenario.assumptions:
        out += ["#", "# Constants the source does not give, assumed here (value: where from):"]
        width = max(len(k) for k in scenario.assumptions)
        for k, (value, why) in scenario.assumptions.items():
            out += textwrap.wrap(f"{k:<{width}}  {value}: {why}", 99,
                                 initial_indent="#   ", subsequent_indent="#" + " " * (width + 5))
    out += ["", f"name = {toml_value(scenario.name)}", ""]
    model = to_toml(scenario.params).splitlines()
    while model and (model[0].startswith("# aerotether model parameters") or not model[0]):
        model = model[1:]
    first = next((k for k, line in enumerate(model) if line.startswith("[[tether.segments]]")),
                 None)
    if first is not None:
        model[first:first] = _uniform_tether_note(scenario.params)
    out += model
    if out[-1] != "":
        out.append("")
    angles = {"orbit": ("inclination", "raan", "arg_periapsis"), "initial": ("alpha0",)}
    for sec_name in ("orbit", "initial", "simulation"):
        sec = dict(getattr(scenario, sec_name))
        out.append(f"[{sec_name}]")
        for k, v in sec.items():
            if v is None:
                continue
            if k in angles.get(sec_name, ()):
                deg = _as_degrees(float(v))
                if deg is not None:
                    k, v = k + "_deg", deg
            line = f"{k} = {toml_value(v)}"
            note = _UNITS[sec_name].get(k)
            out.append(f"{line:<34} # {note}" if note else line)
        out.append("")
    return "\n".join(out)


# ---------------------------------------------------------------------------
# the summary
# ---------------------------------------------------------------------------
def _outcome(traj, row) -> str:
    if row.get("outcome") == "impact":
        return "impact"
    if traj.status == -1:
        return "incomplete (integration failed)"
    so_far = "captured" if row["e_final"] < 1.0 else "escaped"
    return f"undecided, {so_far} so far" if row.get("outcome") == "undecided" else so_far


def _num(x: float, decimals: int) -> str:
    """Fixed decimals, or 3 significant digits when that would show only zeros."""
    if x != 0 and abs(x) < 10.0 ** -decimals:
        return f"{x:.3e}"
    return f"{x:.{decimals}f}"


def _force(f: float) -> str:
    return f"{f:,.0f} N" if abs(f) >= 100 else f"{f:.4g} N"


def _delta_i_label() -> str:
    enc = getattr(sys.stdout, "encoding", None) or "ascii"
    try:
        "Δi".encode(enc)
    except (UnicodeEncodeError, LookupError):
        return "delta i"
    return "Δi"


def summarize(scenario, traj, out_path=None, run_time=None) -> str:
    """The one-screen run summary (text, units in each line)."""
    import numpy as np

    from aerotether.faces.plots import breaking_load_of  # matplotlib-free helpers
    from aerotether.analysis.outcome import NOT_THROUGH, measure

    an = traj.analysis
    ex = an.extremes  # over every accepted step too when the output is a grid
    row = measure(scenario, traj, extremes=ex)
    t = traj.t
    inc = np.atleast_1d(an.elements.i)
    atm = traj.params.get("atmosphere")
    R = float(traj.params["planet"]["radius"])
    outcome = _outcome(traj, row)
    e0 = float(np.atleast_1d(an.elements.e)[0])

    lines = [(f"{PROG}: {scenario.name}: {traj.n_rods} rods, {t.size} samples, "
              f"t = {t[0]:.1f} to {t[-1]:.1f} s"),
             f"  {'stopped':<24}{traj.message or '-'}"]

    def add(label, text):
        lines.append(f"  {label:<24}{text}")

    note = ""
    if row.get("outcome") != "impact" and traj.status != -1:  # captured/escaped (so far)
        bound = row["e_final"] < 1.0
        note = f" (e_final {'<' if bound else '>='} 1"
        note += "; bound from the start)" if e0 < 1.0 and bound else ")"
        if row.get("outcome") == "undecided":  # the pass is not over: drag may still decide
            note += (f"; the run ended before the pass was over ({NOT_THROUGH}): a later "
                     "simulation.t_end (or --t-end) flies it to atmosphere exit")
            note += _periapsis_ahead(traj)
    add("outcome", outcome + note)
    add("e_final", f"{_num(row['e_final'], 6)}   (from {_num(e0, 6)})")
    di = math.degrees(row["delta_i"])
    add(_delta_i_label(), f"{'+' if di >= 0 else '-'}{_num(abs(di), 4)} deg   "
                          f"({math.degrees(inc[0]):.4f} -> {math.degrees(inc[-1]):.4f} deg)")
    add("lowest probe", f"{row['min_alt_probe'] / 1e3:.2f} km altitude at "
                        f"t = {ex['min_probe_radius'][1]:.1f} s")
    add("lowest orbiter", f"{row['min_alt_orbiter'] / 1e3:.2f} km altitude at "
                          f"t = {ex['min_orbiter_radius'][1]:.1f} s")
    r_c, t_c = ex["min_cm_radius"]
    through_periapsis = t.size > 2 and t[0] < t_c < t[-1]  # the c.m.'s lowest point is inside
    if atm:
        H = float(atm["scale_height"])
        gap = row["min_alt_orbiter"] - row["min_alt_probe"]
        partial = "" if through_periapsis else (
            "; the run ended before the c.m.'s periapsis, so these lowest points are not "
            "the pass's")
        add("clearance", f"{gap / H:.2f} scale heights ({gap / 1e3:.2f} km; "
                         f"H = {H / 1e3:.2f} km{partial})")
    limit = breaking_load_of(traj)
    if limit is None:
        limit = scenario.simulation.get("tension_limit")
    peak_orb, t_peak = ex["max_tension_orbiter"]
    add("peak tension, orbiter", f"{_force(peak_orb)} at t = {t_peak:.1f} s "
                                 f"(spring {traj.n_rods})")
    if limit:
        ratio = peak_orb / float(limit)
        verdict = "EXCEEDED" if ratio > 1 else "not reached"
        add("breaking load", f"{_force(float(limit))}: {verdict} (the peak is {ratio:.1%} of it)")
    if traj.n_rods > 1 and row["peak_tension"] > 1.001 * peak_orb:
        add("peak tension, any", f"{_force(row['peak_tension'])} (largest over all springs)")
    tens = np.atleast_2d(an.tensions)
    if tens.size and np.nanmin(tens) < 0.0:  # (output samples)
        i, k = np.unravel_index(int(np.nanargmin(tens)), tens.shape)
        add("COMPRESSED", f"spring {i + 1} at {_force(float(tens[i, k]))} at t = {t[k]:.1f} s: "
                          "the model's springs have no slack, so they push where a real tether "
                          "would go slack (docs/formulation.md §3)")
    if atm:
        add("peak dynamic pressure", f"{row['peak_q_probe']:.2f} Pa at the probe, "
            f"t = {ex['max_probe_q'][1]:.1f} s (orbiter {ex['max_orbiter_q'][0]:.2f} Pa)")
    else:
        add("peak dynamic pressure", "0 Pa (vacuum)")
    if e0 < 1e-3:
        add("periapsis", "- (circular orbit)")
    elif through_periapsis:
        add("periapsis", f"t = {t_c:.1f} s (c.m. altitude {(r_c - R) / 1e3:.2f} km)")
    else:
        add("periapsis", "not reached in this run")
    if traj.settings.get("n_output") is not None or "step_extrema" in traj.settings:
        add("note", f"lowest points and peaks are over all {traj.settings.get('n_steps', '?')} "
                    f"steps; the {t.size} samples are the output grid")
    if run_time is not None:
        add("run time", f"{run_time:.2f} s wall clock")
    if out_path is not None:
        add("trajectory", str(out_path))
    return "\n".join(lines)


# ---------------------------------------------------------------------------
# commands
# ---------------------------------------------------------------------------
def _cmd_run(args) -> int:
    from aerotether.errors import IntegrationError, RunInterrupted

    scenario = load_scenario(args.scenario, rods=args.rods, rate=args.rate)
    out = Path(args.out) if args.out else Path.cwd() / f"{scenario.name}.nc"
    if out.is_dir():
        raise UsageError(f"--out: {out} is a directory; give a file name such as run.nc")
    if out.suffix.lower() not in (".nc", ".nc4", ".cdf", ".netcdf"):
        raise UsageError(f"--out: {out.name}: a trajectory is written as NetCDF; give a .nc "
                         "file name (read it with aerotether.Trajectory.load, xarray or "
                         "netCDF4 to export other formats)")
    if not out.parent.exists():
        raise UsageError(f"--out: directory {out.parent} does not exist")
    if args.plots:
        from aerotether.faces.plots import _plt

        _plt()  # fail before the flight if matplotlib is missing
    overrides = {}
    if args.t_end is not None:
        overrides["t_end"] = args.t_end
    if overrides:
        scenario = scenario.replace(simulation=overrides)
    status = 0
    t0 = time.perf_counter()
    try:
        traj = scenario.run(progress=not args.no_progress)
    except RunInterrupted as exc:  # Ctrl-C: save what was flown, then stop
        if exc.trajectory is not None and exc.trajectory.t.size:
            exc.trajectory.save(out)
            print(f"{PROG}: {exc}; the trajectory so far is in {out}", file=sys.stderr)
        raise
    except IntegrationError as exc:
        traj = exc.trajectory
        print(f"{PROG}: {exc}", file=sys.stderr)
        status = 1
        if traj is None:
            return status
    run_time = time.perf_counter() - t0
    try:
        traj.save(out)
    except OSError as exc:
        raise UsageError(f"--out: cannot write {out}: {exc.strerror or exc}") from None
    if traj.t.size:
        print(summarize(scenario, traj, out_path=out, run_time=run_time))
    else:
        print(f"{PROG}: no samples; trajectory written to {out}")
    if status:
        print(f"{PROG}: the partial trajectory (up to t = {traj.t[-1]:.6g} s) is in {out}"
              if traj.t.size else "", file=sys.stderr)
    if args.plots and traj.t.size > 1:
        _write_plots(traj, Path(args.plots), None)
    return status


def _write_plots(traj, outdir: Path, breaking_load) -> None:
    from aerotether.faces.plots import save_paper_figures

    if outdir.exists() and not outdir.is_dir():
        raise UsageError(f"{outdir}: exists and is not a directory")
    paths = save_paper_figures(traj, outdir, breaking_load=breaking_load)
    print(f"figures ({len(paths)}) in {outdir}/: " + ", ".join(p.name for p in paths))


def _cmd_plot(args) -> int:
    from aerotether.flight.trajectory import Trajectory

    path = Path(args.file)
    if not path.is_file():
        raise UsageError(f"{path}: no such file" if not path.exists() else
                         f"{path}: is not a file")
    try:
        traj = Trajectory.load(path)
    except Exception as exc:  # noqa: BLE001 - scipy's reader raises TypeError/ValueError/...
        raise UsageError(f"{path}: not an aerotether trajectory file "
                         f"({type(exc).__name__}: {exc})") from None
    if traj.t.size < 2:
        raise UsageError(f"{path}: {traj.t.size} sample(s); nothing to plot")
    outdir = Path(args.out) if args.out else path.with_name(path.stem + "_plots")
    _write_plots(traj, outdir, args.breaking_load)
    return 0


def _cmd_target(args) -> int:
    from aerotether.studies.targeting import target

    scenario = load_scenario(args.scenario, rods=args.rods, rate=args.rate)
    res = target(scenario, args.path, (args.lo, args.hi), e_final=args.e_final,
                 r_apoapsis=args.r_apoapsis, margin=not args.no_margin,
                 progress=not args.quiet)
    print(res)
    return 0


def _cmd_show(args) -> int:
    scenario = load_scenario(args.scenario, rods=args.rods, rate=args.rate)
    preset = args.scenario.lower() in PRESETS and not Path(args.scenario).is_file()
    text = scenario_toml(scenario, source=PRESETS[args.scenario.lower()] if preset else None)
    if args.out:
        try:
            Path(args.out).write_text(text, encoding="utf-8")
        except OSError as exc:
            raise UsageError(f"--out: cannot write {args.out}: {exc.strerror or exc}") from None
        print(f"{PROG}: wrote {args.out}", file=sys.stderr)
    else:
        sys.stdout.write(text)
    return 0


def _positive_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"{v}; give a whole number >= 1")
    return v


def _periapsis_ahead(traj) -> str:
    """'; its Kepler orbit reaches periapsis at t = ... s' for a c.m. still
    on its way in at the run's end, else ''."""
    import numpy as np

    from aerotether.geometry.orbits import time_since_periapsis

    kin = traj.analysis.kinematics
    r = np.asarray(kin.cm_r).reshape(3, -1)[:, -1]
    v = np.asarray(kin.cm_v).reshape(3, -1)[:, -1]
    if not float(r @ v) < 0.0:
        return ""
    try:
        ahead = -time_since_periapsis(r, v, float(traj.params["planet"]["mu"]))
    except (ValueError, ArithmeticError):
        return ""
    return (f" (the c.m.'s Kepler orbit reaches periapsis at t = {traj.t[-1] + ahead:.4g} s, "
            f"{ahead:.3g} s after the end)")


def _positive_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not (v > 0 and v < float("inf")):
        raise argparse.ArgumentTypeError(f"{v}; give a force > 0 in N")
    return v


def _parser() -> argparse.ArgumentParser:
    from aerotether import __version__

    p = _Parser(
        prog=PROG,
        description="Elastic aerobraking tethers: the 3-D hinged-rod model of Biswell et al. "
                    "(1998). Fly a scenario, plot it, sweep it.",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="examples:\n"
               "  aerotether run mars --plots figs        fly the paper's Mars aerocapture\n"
               "  aerotether show-scenario mars > my.toml write the preset to edit\n"
               "  aerotether run my.toml --out my.nc      fly a scenario file\n"
               "  aerotether plot my.nc --out figs        the paper's Figs. 3-9 of a run\n"
               "  aerotether target mars initial.alpha0_deg 270 290 --e-final 0.995\n"
               "                                          aim the tether for a final orbit")
    p.add_argument("--version", action="version", version=f"{PROG} {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", required=True)

    def scenario_args(q):
        q.add_argument("scenario", help=f"a preset ({', '.join(PRESETS)}) or a scenario .toml")
        q.add_argument("--rods", type=_positive_int, metavar="N",
                       help="number of rods (default: the scenario's; mars: 3)")
        q.add_argument("--rate", choices=("relative", "inertial"),
                       help="reading of initial.alpha_dot0: relative to the rotating local "
                            "vertical, or inertial (default: the scenario's). mars: each "
                            "reading with its own calibrated density (both end at e 0.9992); "
                            "a file keeps its density. A changed reading is added to the run's "
                            "name (e.g. mars_aerocapture_3rods_inertial)")

    r = sub.add_parser("run", help="fly a scenario, save the trajectory, print a summary",
                       description="Fly a preset or a scenario TOML, write the trajectory "
                                   "(NetCDF) and print a summary. Ctrl-C stops the run and "
                                   "saves the trajectory so far.")
    scenario_args(r)
    r.add_argument("--out", metavar="FILE.nc",
                   help="trajectory file (default: <scenario name>.nc in the current directory)")
    r.add_argument("--plots", metavar="DIR", help="also write the paper's figures into DIR")
    r.add_argument("--t-end", type=float, metavar="S", help="end time, s (overrides the file)")
    r.add_argument("--no-progress", action="store_true", help="no progress bar")
    r.set_defaults(func=_cmd_run)

    q = sub.add_parser("plot", help="figures (paper Figs. 3-9 + overview) of a saved trajectory",
                       description="Write PNGs of the paper's Figs. 3-9 and an overview.")
    q.add_argument("file", help="trajectory file written by `aerotether run`")
    q.add_argument("--out", metavar="DIR", help="output directory (default: <file>_plots/ "
                                                "next to the file)")
    q.add_argument("--breaking-load", type=_positive_float, metavar="N",
                   help="breaking load line in Fig. 5, N (default: the run's tension_limit)")
    q.set_defaults(func=_cmd_plot)

    t = sub.add_parser("target", help="root-solve one parameter for a final orbit",
                       description="Find the value of one scenario parameter (a dotted path, "
                                   "as in a sweep) in a bracket that ends the pass on a given "
                                   "final eccentricity or apoapsis radius, with the capture "
                                   "margin to the escape boundary. Each evaluation is a whole "
                                   "flight (12 for the example below).",
                       epilog="example:\n  aerotether target mars initial.alpha0_deg 270 290 "
                              "--e-final 0.995",
                       formatter_class=argparse.RawDescriptionHelpFormatter)
    scenario_args(t)
    t.add_argument("path", help="the parameter, e.g. initial.alpha0_deg (deg), "
                                "orbit.r_periapsis (m), atmosphere.rho_ref (kg/m^3)")
    t.add_argument("lo", type=float, help="one end of the bracket, in the path's units")
    t.add_argument("hi", type=float, help="the other end")
    goal = t.add_mutually_exclusive_group(required=True)
    goal.add_argument("--e-final", type=float, metavar="E",
                      help="target eccentricity of the c.m. after the pass (< 1: captured)")
    goal.add_argument("--r-apoapsis", type=float, metavar="M",
                      help="target apoapsis radius of the captured orbit, m from the planet "
                           "centre")
    t.add_argument("--no-margin", action="store_true",
                   help="skip the second root solve for the escape boundary")
    t.add_argument("--quiet", action="store_true", help="do not print each flight")
    t.set_defaults(func=_cmd_target)

    s = sub.add_parser("show-scenario", help="print a scenario as an editable TOML file",
                       description="Print a preset (or a scenario file, normalised) as TOML.")
    scenario_args(s)
    s.add_argument("--out", metavar="FILE", help="write to FILE instead of stdout")
    s.set_defaults(func=_cmd_show)

    try:
        from aerotether.faces.cli.sweep import add_commands
    except Exception:  # noqa: BLE001, S110 - the sweep commands are optional
        pass
    else:
        add_commands(sub)
    return p


def _one_line(exc: BaseException) -> str:
    text = str(exc) or type(exc).__name__
    parts = [s.strip() for s in text.splitlines() if s.strip()]
    return "; ".join(parts)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code (module doc)."""
    from aerotether.errors import ModelError, TargetingError

    parser = _parser()
    args = parser.parse_args(argv)
    try:
        with _warnings_as_lines(), _sigterm_as_interrupt():
            return int(args.func(args) or 0)
    except (UsageError, ModelError, TargetingError) as exc:
        print(f"{PROG}: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except FileNotFoundError as exc:
        print(f"{PROG}: error: {exc.filename or ''}: no such file", file=sys.stderr)
        return 2
    except (PermissionError, IsADirectoryError) as exc:
        print(f"{PROG}: error: {exc.filename or ''}: {exc.strerror}", file=sys.stderr)
        return 2
    except ImportError as exc:
        if "aerotether[" in str(exc):  # a missing optional extra
            print(f"{PROG}: error: {_one_line(exc)}", file=sys.stderr)
            return 2
        raise
    except KeyboardInterrupt as exc:
        if _by_sigterm(exc):
            print(f"{PROG}: terminated (SIGTERM)", file=sys.stderr)
            return 143
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # e.g. `aerotether show-scenario mars | head`
        import os

        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 0


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where Ctrl-C's KeyboardInterrupt would be, so that a
    stopped command cleans up as after Ctrl-C (it used to die at once: a
    sweep's worker processes flew on, orphaned, holding its output)."""


def _by_sigterm(exc: BaseException) -> bool:
    """Whether a KeyboardInterrupt came from SIGTERM: a :class:`Terminated`,
    or one raised while handling it (a run's RunInterrupted)."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, Terminated):
            return True
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return False


@contextlib.contextmanager
def _sigterm_as_interrupt():
    """SIGTERM raises :class:`Terminated` while the command runs (main
    thread only: elsewhere the handler cannot be set)."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def stop(signum, frame):
        raise Terminated()

    previous = signal.signal(signal.SIGTERM, stop)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


@contextlib.contextmanager
def _warnings_as_lines():
    """aerotether's warnings (PlausibilityWarning: a unit mix-up, usually;
    RunWarning: a setting that will not do what it seems to) as
    ``aerotether: warning: ...`` lines on stderr, once each."""
    from aerotether.errors import PlausibilityWarning, RunWarning

    seen = set()
    previous = warnings.showwarning

    def show(message, category, filename, lineno, file=None, line=None):
        if issubclass(category, (PlausibilityWarning, RunWarning)):
            text = str(message)
            if text not in seen:
                seen.add(text)
                print(f"{PROG}: warning: {text}", file=sys.stderr)
        else:
            previous(message, category, filename, lineno, file, line)

    with warnings.catch_warnings():
        warnings.simplefilter("always", PlausibilityWarning)
        warnings.simplefilter("always", RunWarning)
        warnings.showwarning = show
        yield


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
