"""What every command shares: ``--set``, ``--no-progress``/``--quiet``/
``--strict`` on every subcommand, the sweep-file grammar in ``sweep
--help``, a light parser (``--help`` and ``import aerotether`` load neither
numpy nor scipy), and a progress bar that ends at 100 % when a run ends at
a terminal event.

Expected values: the values set on the command line; the preset's fields
(Mars, the paper's Tables 1-2); the sweep file's keys as the sweep module
documents them.  Speed is not asserted here (benches/); what is asserted is
which modules a light import loads.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

import pytest
from aerotether.faces.cli.app import _parser, main
from aerotether.faces.cli.common import _set_pair
from aerotether.scenarios.scenario import Scenario

REPO = Path(__file__).resolve().parents[2]
SPIN = REPO / "examples" / "vacuum_spin.toml"


def _subparsers(parser):
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return action.choices


@pytest.mark.parametrize("text, expected", [
    ("probe.mass=900", ("probe.mass", 900)),
    ("probe.mass = 2.5e3", ("probe.mass", 2500.0)),
    ("initial.rate=inertial", ("initial.rate", "inertial")),
    ('initial.rate="inertial"', ("initial.rate", "inertial")),
    ("simulation.stop_on_exit=false", ("simulation.stop_on_exit", False)),
    ("probe.mass=.5", ("probe.mass", 0.5)),  # not TOML, but a number
    ("tether.segments[*].diameter=2e-3", ("tether.segments[*].diameter", 2e-3)),
])
def test_set_pair_reads_toml_values(text, expected):
    assert _set_pair(text) == expected


@pytest.mark.parametrize("text", ["probe.mass", "=900", "probe.mass="])
def test_set_pair_refuses_what_is_not_path_value(text):
    with pytest.raises(argparse.ArgumentTypeError, match="PATH=VALUE"):
        _set_pair(text)


def test_set_on_show_scenario_reads_back(tmp_path, capsys):
    out = tmp_path / "m.toml"
    assert main(["show-scenario", "mars", "--set", "probe.mass=900",
                 "--set", "initial.alpha0_deg=275", "--out", str(out)]) == 0
    sc = Scenario.from_toml(out)
    assert sc.params["probe"]["mass"] == 900
    assert sc.initial["alpha0"] == pytest.approx(275.0 * 3.141592653589793 / 180, abs=1e-15)


def test_set_on_run_flies_the_changed_scenario(tmp_path, capsys):
    from aerotether.flight.trajectory import Trajectory

    out = tmp_path / "spin.nc"
    assert main(["run", str(SPIN), "--t-end", "2", "--no-progress", "--out", str(out),
                 "--set", "probe.mass=123.5"]) == 0
    assert Trajectory.load(out).params["probe"]["mass"] == 123.5


@pytest.mark.parametrize("argv, needle", [
    (["--set", "probe.mas=1"], "probe.mas: unknown key; did you mean 'probe.mass'?"),
    (["--set", "probe.mass=-5"], "probe.mass"),
    (["--set", "probe.mass=1", "--set", "probe.mass=2"], "--set: probe.mass given twice"),
])
def test_set_errors_are_one_line(capsys, argv, needle):
    rc = main(["show-scenario", "mars", *argv])
    err = capsys.readouterr().err
    assert rc == 2 and len(err.strip().splitlines()) == 1 and needle in err, err


def test_every_subcommand_takes_the_same_output_flags():
    subs = _subparsers(_parser())
    assert set(subs) == {"run", "plot", "target", "show-scenario", "sweep", "plot-sweep"}
    for name, sub in subs.items():
        flags = {s for a in sub._actions for s in a.option_strings}
        assert {"--no-progress", "--quiet", "-q", "--strict"} <= flags, name
    for name in ("run", "target", "show-scenario"):
        assert "--set" in {s for a in subs[name]._actions for s in a.option_strings}


def test_sweep_help_gives_the_sweep_file_grammar(capsys):
    with pytest.raises(SystemExit):
        main(["sweep", "--help"])
    text = capsys.readouterr().out
    for key in ('base = "mars"', "seed =", "n_samples =", "[set]", "[grid]",
                "[grid.linspace]", "[samples]", "lognormal", "uniform"):
        assert key in text, key
    assert ":mod:" not in text and "``" not in text


def test_the_parsers_preset_names_are_the_presets():
    from aerotether.faces.cli.common import PRESET_NAMES
    from aerotether.faces.cli.scenario_file import PRESETS

    assert tuple(PRESETS) == PRESET_NAMES


def test_the_parsers_engine_choices_are_the_sweeps():
    from aerotether.faces.cli.sweep import SWEEP_ENGINES as cli
    from aerotether.studies.sweeps.drivers import SWEEP_ENGINES

    assert tuple(cli) == tuple(SWEEP_ENGINES)


def _modules_after(code: str) -> set[str]:
    res = subprocess.run([sys.executable, "-c", code + "\nimport sys\n"
                          "print(' '.join(m for m in ('numpy', 'scipy', 'matplotlib', "
                          "'pandas') if m in sys.modules))"],
                         capture_output=True, text=True, check=True)
    return set(res.stdout.split())


def test_import_aerotether_loads_no_heavy_module():
    assert _modules_after("import aerotether") == set()


def test_cli_help_loads_no_heavy_module():
    assert _modules_after("from aerotether.faces.cli.app import _parser\n"
                          "_parser().format_help()\n"
                          "import contextlib, io\n"
                          "from aerotether.faces.cli.app import main\n"
                          "with contextlib.redirect_stdout(io.StringIO()):\n"
                          "    try: main(['sweep', '--help'])\n"
                          "    except SystemExit: pass\n") == set()


def test_every_public_name_resolves():
    import aerotether as at

    for name in at.__all__:
        assert getattr(at, name) is not None, name
        assert name in dir(at)
    assert at.Scenario is Scenario
    assert isinstance(at.__version__, str) and at.__version__
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        at.nope  # noqa: B018


def _implausible_file(tmp_path):
    text = Scenario.from_toml(SPIN).to_toml()
    sc = Scenario.from_toml(SPIN)
    radius = sc.params["planet"]["radius"]
    path = tmp_path / "km.toml"
    # the planet radius in km (a unit slip the plausibility check names)
    path.write_text(text.replace(f"radius = {radius!r}", f"radius = {radius / 1e3!r}", 1))
    return path


def test_strict_turns_plausibility_warnings_into_errors(tmp_path, capsys):
    path = _implausible_file(tmp_path)
    rc = main(["show-scenario", str(path)])
    err = capsys.readouterr().err
    assert rc == 0 and err.startswith("aerotether: warning: planet: "), err  # flies anyway
    rc = main(["show-scenario", str(path), "--strict"])
    out, err = capsys.readouterr()
    assert rc == 2 and out == ""
    assert err.startswith("aerotether: error: planet: ") and "--strict" in err, err
    assert len(err.strip().splitlines()) == 1


def test_quiet_run_prints_nothing(tmp_path, capsys):
    out = tmp_path / "q.nc"
    assert main(["run", str(SPIN), "--t-end", "2", "--quiet", "--out", str(out)]) == 0
    o, e = capsys.readouterr()
    assert o == "" and e == "" and out.exists()


# --- the progress bar --------------------------------------------------------------------
def _line_bar(monkeypatch):
    """The plain-line bar (no tqdm), writing into a pipe (not a terminal)."""
    from aerotether.flight import progress

    monkeypatch.setitem(sys.modules, "tqdm", None)
    monkeypatch.setitem(sys.modules, "tqdm.auto", None)
    return progress._Progress(True, 0.0, 1200.0)


def test_line_bar_ends_at_100_percent_at_a_terminal_event(monkeypatch, capsys):
    bar = _line_bar(monkeypatch)
    bar.update(300.0)
    bar.update(571.0)
    bar.finished(1, "terminal event 'atmosphere_exit' at t = 571 s")
    bar.close()
    last = capsys.readouterr().err.strip().splitlines()[-1]
    assert "t = 571 s (100%), done, before t_end = 1200 s: terminal event 'atmosphere_exit'" \
        in last, last


def test_line_bar_says_stopped_when_a_run_fails(monkeypatch, capsys):
    bar = _line_bar(monkeypatch)
    bar.update(300.0)
    bar.finished(-1, "step size too small")
    bar.close()
    last = capsys.readouterr().err.strip().splitlines()[-1]
    assert last.endswith("t = 300 s, stopped before t_end = 1200 s"), last


@pytest.mark.parametrize("engine", ["scipy", "rust"])
def test_tqdm_bar_of_mars_ends_at_100_percent(engine, capsys):
    pytest.importorskip("tqdm")
    from aerotether.scenarios.presets import mars_aerocapture

    traj = mars_aerocapture(n_rods=3).run(progress=True, engine=engine)
    assert traj.status == 1 and "atmosphere_exit" in traj.message  # the pass ended there
    err = capsys.readouterr().err
    frames = [f for f in err.replace("\r", "\n").splitlines() if "simulate:" in f]
    bar_frames = [f for f in frames if "|" in f]
    assert " 100%|" in bar_frames[-1], bar_frames[-1]
    assert frames[-1].startswith(f"simulate: done at t = {traj.t[-1]:.6g} s, before t_end = "
                                 "1200 s: terminal event 'atmosphere_exit'"), frames[-1]


def test_the_readme_sweep_file_is_a_sweep_file(tmp_path):
    """The README's sweep-file block reads as a sweep file: its grid, linspace
    and samples as written there."""
    import re

    from aerotether.faces.cli.sweep import load_sweep_file

    text = (REPO / "README.md").read_text(encoding="utf-8")
    m = re.search(r"### A sweep file\n.*?```toml\n(.*?)```", text, re.S)
    assert m, "README.md has no '### A sweep file' TOML block"
    path = tmp_path / "s.toml"
    path.write_text(m.group(1))
    spec = load_sweep_file(path)
    assert spec["grid"]["initial.alpha0_deg"] == [270.0, 280.7, 290.0]
    assert spec["grid"]["orbit.r_periapsis"] == pytest.approx([3.4678e6 + 2500.0 * k
                                                               for k in range(5)], rel=1e-12)
    assert spec["samples"] == {"atmosphere.rho_ref": ["lognormal", -11.13, 0.1]}
    assert (spec["seed"], spec["n_samples"]) == (1, 100)
    assert spec["base"].simulation["t_end"] == 900.0
