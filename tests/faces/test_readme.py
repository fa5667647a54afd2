"""The README stays true: its Python quick start runs as written, the figures
its comments state are what the code prints, its command-line table names
commands the CLI has (aerotether.faces.cli.app), and the modules it names
are attributes of the package front (aerotether/__init__.py).

Expected values come from the README's own text (a new user reads them
there), and the README's figures come from the paper: e_final = 0.9992 for
the Mars aerocapture (Biswell et al. 1998, the captured orbit).
"""
from __future__ import annotations

import contextlib
import io
import re
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[2] / "README.md"


def _section(title: str) -> str:
    text = README.read_text(encoding="utf-8")
    m = re.search(rf"^## {re.escape(title)}\n(.*?)(?=^## |\Z)", text, re.S | re.M)
    assert m, f"README.md has no '## {title}' section"
    return m.group(1)


def _blocks(section: str, lang: str) -> list[str]:
    return re.findall(rf"```{lang}\n(.*?)```", section, re.S)


def test_quick_start_runs_as_written_and_prints_what_its_comments_say(tmp_path, monkeypatch):
    pytest.importorskip("pandas")
    pytest.importorskip("pyarrow")
    (code,) = _blocks(_section("Quick start (Python)"), "python")
    monkeypatch.chdir(tmp_path)  # it writes mars.nc and corridor.parquet
    out = io.StringIO()
    ns: dict = {}
    with contextlib.redirect_stdout(out):
        exec(compile(code, "README.md quick start", "exec"), ns)  # noqa: S102 - our own README
    printed = out.getvalue()
    # the comment on the e_final line states the value the line prints
    m = re.search(r'print\(f"e_final = .*?#\s*([0-9.]+)', code)
    assert m, "the quick start no longer prints e_final with its value in a comment"
    assert f"e_final = {m.group(1)}" in printed, printed
    # the files it says it writes are there, and the sweep has every member
    assert (tmp_path / "mars.nc").stat().st_size > 0
    assert (tmp_path / "corridor.parquet").stat().st_size > 0
    df = ns["df"]
    assert len(df) == 9 and set(df["outcome"]) <= {"captured", "bound beyond SOI", "escaped",
                                                "impact"}
    # the targeted alpha0 reaches the e_final the call asked for (its own tolerance)
    res = ns["res"]
    # xtol is 1e-10 of the 20° bracket and de/dα ≈ 1.3e-3 per degree: |Δe| ~ 1e-12
    assert abs(res.e_final - 0.995) < 1e-8, res


def test_every_command_in_the_cli_table_exists():
    from aerotether.faces.cli.app import _parser

    table = _section("Command line")
    named = set(re.findall(r"^\| `aerotether ([a-z-]+)", table, re.M))
    assert named >= {"run", "plot", "sweep", "plot-sweep", "show-scenario", "target"}, named
    parser = _parser()
    sub = next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")
    missing = named - set(sub.choices)
    assert not missing, f"README names commands the CLI lacks: {missing}"


def test_the_modules_the_readme_names_are_attributes_after_import_aerotether():
    """Every ``aerotether.<module>.<name>`` the README names (e.g.
    ``aerotether.reference.System``) is an attribute after ``import
    aerotether`` alone, not an AttributeError. A fresh interpreter, since
    this one has imported the reference already."""
    import subprocess
    import sys

    names = sorted(set(re.findall(r"`aerotether\.([a-z_]+)\.[A-Za-z_]+", README.read_text())))
    assert "reference" in names
    code = ("import aerotether as at\n"
            f"for n in {names!r}:\n"
            "    getattr(at, n)\n"
            "print(at.reference.System.__name__)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0 and out.stdout.strip() == "System", out.stderr[-2000:]
