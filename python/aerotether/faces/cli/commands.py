"""The commands ``run``, ``plot``, ``target`` and ``show-scenario``: each
takes the parsed arguments and returns an exit code."""

from __future__ import annotations

import sys
import time
from pathlib import Path

from aerotether.faces.cli.common import PROG, UsageError
from aerotether.faces.cli.scenario_file import PRESETS, load_scenario, scenario_toml
from aerotether.faces.cli.summary import summarize

def _scenario(args):
    """The command's scenario: the preset or file, ``--rods``, ``--rate``,
    then each ``--set PATH=VALUE`` (:meth:`Scenario.with_`)."""
    scenario = load_scenario(args.scenario, rods=args.rods, rate=args.rate)
    pairs = getattr(args, "overrides", None) or []
    seen = {}
    for path, value in pairs:
        if path in seen:
            raise UsageError(f"--set: {path} given twice ({seen[path]!r} and {value!r}); "
                             "give it once")
        seen[path] = value
    return scenario.with_(seen) if seen else scenario


def _cmd_run(args) -> int:
    from aerotether.errors import IntegrationError, RunInterrupted

    scenario = _scenario(args)
    out = Path(args.out) if args.out else Path.cwd() / f"{scenario.name}.nc"
    if out.is_dir():
        raise UsageError(f"--out: {out} is a directory; give a file name such as run.nc")
    if out.suffix.lower() not in (".nc", ".nc4", ".cdf", ".netcdf"):
        raise UsageError(f"--out: {out.name}: a trajectory is written as NetCDF; give a .nc "
                         "file name (read it with aerotether.Trajectory.load, xarray or "
                         "netCDF4 to export other formats)")
    if not out.parent.exists():
        raise UsageError(f"--out: directory {out.parent} does not exist")
    if out.exists() and not getattr(args, "overwrite", False):  # as `sweep` does: never lose
        raise UsageError(f"--out: {out} exists; give --overwrite to replace it (it is "  # a run
                         "replaced only once the new trajectory is written whole), or another "
                         "--out")
    if args.plots:
        from aerotether.faces.plots.style import _plt

        _plt()  # fail before the flight if matplotlib is missing
    overrides = {}
    if args.t_end is not None:
        overrides["t_end"] = args.t_end
    if getattr(args, "tension_limit", None) is not None:
        overrides["tension_limit"] = args.tension_limit
    if getattr(args, "tension_action", None) is not None:
        overrides["tension_action"] = args.tension_action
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
        traj.save(out)  # atomic: the old file stays whole until the new one is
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
    from aerotether.faces.plots.paper import save_paper_figures

    if outdir.exists() and not outdir.is_dir():
        raise UsageError(f"{outdir}: exists and is not a directory")
    paths = save_paper_figures(traj, outdir, breaking_load=breaking_load)
    print(f"figures ({len(paths)}) in {outdir}/: " + ", ".join(p.name for p in paths))
    for name, half in (getattr(traj, "halves", None) or {}).items():  # a severed run
        if half.t.size > 1:
            _write_plots(half, outdir / f"{name}_half", breaking_load)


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

    scenario = _scenario(args)
    res = target(scenario, args.path, (args.lo, args.hi), e_final=args.e_final,
                 r_apoapsis=args.r_apoapsis, period=args.period, margin=not args.no_margin,
                 progress=not args.no_progress)
    print(res)
    return 0


def _cmd_show(args) -> int:
    scenario = _scenario(args)
    preset = args.scenario.lower() in PRESETS and not Path(args.scenario).is_file()
    text = scenario_toml(scenario, source=PRESETS[args.scenario.lower()] if preset else None)
    if args.out:
        try:
            Path(args.out).write_text(text, encoding="utf-8")
        except OSError as exc:
            raise UsageError(f"--out: cannot write {args.out}: {exc.strerror or exc}") from None
        if not args.quiet:
            print(f"{PROG}: wrote {args.out}", file=sys.stderr)
    else:
        sys.stdout.write(text)
    return 0
