"""The ``aerotether`` command line: the parser and :func:`main`.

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
        paper's Figs. 3–9 (:mod:`aerotether.faces.plots`).
    ``aerotether plot run.nc [--out DIR]``
        The figures of a saved trajectory.
    ``aerotether show-scenario mars > mars.toml``
        A scenario as an editable TOML file (with the preset's assumptions
        as comments).
    ``aerotether target SCENARIO PATH LO HI --e-final E | --r-apoapsis M | --period S``
        Root-solve one parameter in [LO, HI] for a final orbit
        (:func:`aerotether.target`), with the capture margin.
    ``aerotether sweep`` / ``plot-sweep``
        Parameter sweeps (:mod:`aerotether.faces.cli.sweep`).
    ``aerotether --version``

Every command takes ``--no-progress`` (no progress bar), ``--quiet``
(nothing but warnings, errors and the answer of a command that writes no
file) and ``--strict`` (a plausibility warning is an error, exit 2); the
scenario commands take ``--set PATH=VALUE`` (repeatable: one field each, by
the dotted paths of a sweep, :meth:`aerotether.Scenario.with_`).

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
import sys
from collections.abc import Sequence

from aerotether.faces.cli.common import (
    PRESET_NAMES,
    PROG,
    UsageError,
    _by_sigterm,
    _one_line,
    _output_flags,
    _Parser,
    _positive_float,
    _positive_int,
    _set_pair,
    _sigterm_as_interrupt,
    _warnings_as_lines,
)

#: ``run --tension-action``'s choices: aerotether.flight.simulation.TENSION_ACTIONS,
#: written out so that the parser loads no numerics (tests/faces/test_slack_and_sever_examples.py
#: holds the two equal)
_TENSION_ACTIONS = ("record", "stop", "sever")

# main is the console entry point; the others are kept importable from here
# for scripts that drive the CLI's pieces (read on first use, below).
__all__ = ["main", "load_scenario", "summarize", "scenario_toml", "PRESETS"]


# Each command's module is imported when the command runs, not for the
# parser: ``aerotether --help`` loads neither numpy nor scipy.
def _run(args):
    from aerotether.faces.cli.commands import _cmd_run

    return _cmd_run(args)


def _plot(args):
    from aerotether.faces.cli.commands import _cmd_plot

    return _cmd_plot(args)


def _target(args):
    from aerotether.faces.cli.commands import _cmd_target

    return _cmd_target(args)


def _show(args):
    from aerotether.faces.cli.commands import _cmd_show

    return _cmd_show(args)


def __getattr__(name):
    if name in ("load_scenario", "scenario_toml", "PRESETS"):
        from aerotether.faces.cli import scenario_file

        return getattr(scenario_file, name)
    if name == "summarize":
        from aerotether.faces.cli.summary import summarize

        return summarize
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def _parser() -> argparse.ArgumentParser:
    from aerotether._core import __version__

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
        q.add_argument("scenario", help=f"a preset ({', '.join(PRESET_NAMES)}) or a scenario "
                                        ".toml")
        q.add_argument("--rods", type=_positive_int, metavar="N",
                       help="number of rods (default: the scenario's; mars: 3)")
        q.add_argument("--rate", choices=("relative", "inertial"),
                       help="reading of initial.alpha_dot0: relative to the rotating local "
                            "vertical, or inertial (default: the scenario's). mars: each "
                            "reading with its own calibrated density (both end at e 0.9992); "
                            "a file keeps its density. A changed reading is added to the run's "
                            "name (e.g. mars_aerocapture_3rods_inertial)")
        q.add_argument("--set", dest="overrides", action="append", type=_set_pair, default=[],
                       metavar="PATH=VALUE",
                       help="change one scenario field, as a dotted path (those of a sweep "
                            "file) and a TOML value, e.g. --set probe.mass=900 --set "
                            "initial.alpha0_deg=275 --set 'tether.segments[*].diameter=2e-3' "
                            "(repeatable; applied after --rods and --rate, in SI units)")

    r = sub.add_parser("run", help="fly a scenario, save the trajectory, print a summary",
                       description="Fly a preset or a scenario TOML, write the trajectory "
                                   "(NetCDF) and print a summary. Ctrl-C stops the run and "
                                   "saves the trajectory so far.")
    scenario_args(r)
    r.add_argument("--out", metavar="FILE.nc",
                   help="trajectory file (default: <scenario name>.nc in the current directory)")
    r.add_argument("--overwrite", action="store_true",
                   help="replace an existing --out file (refused otherwise)")
    r.add_argument("--plots", metavar="DIR", help="also write the paper's figures into DIR")
    r.add_argument("--t-end", type=float, metavar="S", help="end time, s (overrides the file)")
    r.add_argument("--tension-limit", type=float, metavar="N",
                   help="the tether's breaking load, N (overrides simulation.tension_limit)")
    r.add_argument("--tension-action", choices=_TENSION_ACTIONS,
                   help="what reaching the tension limit does: record it (default), stop the "
                        "run there (the tether broke), or sever the segment and fly the two "
                        "halves on (overrides simulation.tension_action)")
    _output_flags(r)
    r.set_defaults(func=_run)

    q = sub.add_parser("plot", help="figures (paper Figs. 3-9 + overview) of a saved trajectory",
                       description="Write PNGs of the paper's Figs. 3-9 and an overview.")
    q.add_argument("file", help="trajectory file written by `aerotether run`")
    q.add_argument("--out", metavar="DIR", help="output directory (default: <file>_plots/ "
                                                "next to the file)")
    q.add_argument("--breaking-load", type=_positive_float, metavar="N",
                   help="breaking load line in Fig. 5, N (default: the run's tension_limit)")
    _output_flags(q)
    q.set_defaults(func=_plot)

    t = sub.add_parser("target", help="root-solve one parameter for a final orbit",
                       description="Find the value of one scenario parameter (a dotted path, "
                                   "as in a sweep) in a bracket that ends the pass on a given "
                                   "final eccentricity, apoapsis radius or period, with the capture "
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
    goal.add_argument("--period", type=float, metavar="S",
                      help="target period of the captured orbit, s")
    t.add_argument("--no-margin", action="store_true",
                   help="skip the second root solve for the escape boundary")
    _output_flags(t, progress="do not print each flight as it starts and lands")
    t.set_defaults(func=_target)

    s = sub.add_parser("show-scenario", help="print a scenario as an editable TOML file",
                       description="Print a preset (or a scenario file, normalised) as TOML.")
    scenario_args(s)
    s.add_argument("--out", metavar="FILE", help="write to FILE instead of stdout")
    _output_flags(s)
    s.set_defaults(func=_show)

    from aerotether.faces.cli.sweep import add_commands

    add_commands(sub)  # sweep, plot-sweep (their extras are checked when they run)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit code (module doc)."""
    from aerotether.errors import ModelError, TargetingError

    import contextlib
    import os

    parser = _parser()
    args = parser.parse_args(argv)
    from aerotether.errors import PlausibilityWarning

    args.no_progress = args.no_progress or args.quiet
    # --quiet: a command whose result is a file prints nothing but warnings
    # and errors; target and show-scenario still print their answer
    silent = args.quiet and args.command not in ("target", "show-scenario")
    try:
        with contextlib.ExitStack() as stack:
            stack.enter_context(_warnings_as_lines(strict=args.strict))
            stack.enter_context(_sigterm_as_interrupt())
            if silent:
                sink = stack.enter_context(open(os.devnull, "w", encoding="utf-8"))
                stack.enter_context(contextlib.redirect_stdout(sink))
            return int(args.func(args) or 0)
    except PlausibilityWarning as exc:  # --strict: a unit slip stops the command
        print(f"{PROG}: error: {_one_line(exc)} (--strict: plausibility warnings are errors)",
              file=sys.stderr)
        return 2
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


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
