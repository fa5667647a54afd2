"""The typed stubs of the Rust extension (``python/aerotether/_core.pyi``)
against the compiled module: mypy's stubtest compares every name, signature
and type the extension exposes with the stub, and a plain name check says
which names one side lacks even where stubtest is not installed."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

import aerotether._core as core

STUB = Path(__file__).resolve().parents[2] / "python" / "aerotether" / "_core.pyi"


def _stub_names() -> set[str]:
    tree = ast.parse(STUB.read_text())
    names = set()
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            names.add(node.name)
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            names.add(node.target.id)
        elif isinstance(node, ast.Assign):
            names.update(t.id for t in node.targets if isinstance(t, ast.Name))
    return {n for n in names if not n.startswith("_") or n == "__version__"}


def test_the_stub_names_what_the_extension_exports():
    exported = {n for n in dir(core) if not n.startswith("_") or n == "__version__"}
    assert exported - _stub_names() == set(), "in the extension, missing from _core.pyi"
    assert _stub_names() - exported == set(), "in _core.pyi, not in the extension"


def test_stubtest_finds_no_difference():
    pytest.importorskip("mypy", reason="mypy (the test extra) runs stubtest")
    run = subprocess.run([sys.executable, "-m", "mypy.stubtest", "aerotether._core"],
                         capture_output=True, text=True, check=False)
    assert run.returncode == 0, run.stdout + run.stderr
