"""The package's import structure: layers that import only downwards, and no
import circles, read from the source with :mod:`ast` (every ``import``
statement counts, those inside functions too: a lazy import is still a
dependency).

The layers, lowest first, follow the data (docs/architecture.md)::

    errors, _core        leaves
    model                parameters, the System, the state layout
    reference            the numpy implementation (model's layout, never _core)
    geometry             rotations, kinematics, orbits, initial states
    analysis             quantities derived from states, pass outcomes
    flight               simulate, engines, events, batches, Trajectory
    scenarios            Scenario, dotted paths, presets
    studies              targeting, calibration, sweeps
    faces                plots, the command line
    aerotether           the package front (__init__, __main__)

A module may import its own layer and those below it.  The test fails on an
upward import or on any circle among modules, naming the modules and lines.
The Rust crate is held to its own order (``RUST_USES``, read from the
``crate::`` paths of each module): model, geometry, linalg (a leaf),
equations, ode (generic), flight, bindings (the only one that knows Python).
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PKG = Path(__file__).resolve().parents[2] / "python" / "aerotether"

LAYERS = ["errors", "_core", "model", "reference", "geometry", "analysis", "flight",
          "scenarios", "studies", "faces", "__init__", "__main__"]
RANK = {"errors": 0, "_core": 0, "model": 1, "reference": 2, "geometry": 3, "analysis": 4,
        "flight": 5, "scenarios": 6, "studies": 7, "faces": 8, "__init__": 9, "__main__": 9}


def _module_name(path: Path) -> str:
    rel = path.relative_to(PKG.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def _modules() -> dict[str, Path]:
    return {_module_name(p): p for p in sorted(PKG.rglob("*.py"))}


def _layer(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def _imports(path: Path, known: set[str]) -> list[tuple[str, int]]:
    """(imported aerotether module, line) for every import in the file; a
    ``from pkg import name`` counts as an import of ``pkg.name`` when that
    is a module, else of ``pkg``."""
    out = []
    tree = ast.parse(path.read_text(), filename=str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.split(".")[0] == "aerotether":
                    out.append((alias.name, node.lineno))
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            if node.module.split(".")[0] != "aerotether":
                continue
            for alias in node.names:
                sub = f"{node.module}.{alias.name}"
                out.append((sub if sub in known else node.module, node.lineno))
    return out


def _graph():
    mods = _modules()
    known = set(mods) | {"aerotether._core"}
    edges = {}
    for name, path in mods.items():
        edges[name] = [(m, line) for m, line in _imports(path, known) if m != name]
    return mods, edges


def test_every_module_sits_in_a_known_layer():
    mods, _ = _graph()
    unknown = sorted(m for m in mods if _layer(m) not in RANK)
    assert not unknown, f"modules outside every layer (add them to a layer): {unknown}"


def test_no_module_imports_a_layer_above_its_own():
    mods, edges = _graph()
    bad = []
    for name, targets in edges.items():
        for target, line in targets:
            if RANK[_layer(target)] > RANK[_layer(name)]:
                bad.append(f"{mods[name].relative_to(PKG.parent)}:{line}: {name} "
                           f"({_layer(name)}) imports {target} ({_layer(target)})")
    assert not bad, "upward imports:\n" + "\n".join(bad)


def test_the_reference_never_imports_the_rust_side():
    """The reference is the oracle of the Rust core: it must not share code
    with it (no ``_core``, no ``System`` that wraps it)."""
    mods, edges = _graph()
    bad = [f"{name} imports {t} (line {line})" for name, targets in edges.items()
           if _layer(name) == "reference" for t, line in targets
           if t in ("aerotether._core", "aerotether.model.system")]
    assert not bad, bad


def test_no_import_circles():
    mods, edges = _graph()
    graph = {n: sorted({t for t, _ in ts if t in mods}) for n, ts in edges.items()}
    # Tarjan's strongly connected components
    index, low, stack, on, comps = {}, {}, [], set(), []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                comps.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    # A package __init__ that re-exports its submodules is an edge one way
    # only; a submodule importing its own package's __init__ back would close
    # a circle and is reported like any other.
    assert not comps, "import circles:\n" + "\n".join(" <-> ".join(c) for c in comps)


@pytest.mark.parametrize("name", sorted(_modules()))
def test_every_module_says_what_it_holds(name):
    """Each module and package opens with a docstring (its first line says
    what it holds)."""
    tree = ast.parse(_modules()[name].read_text())
    doc = ast.get_docstring(tree)
    assert doc and doc.strip().splitlines()[0].strip(), f"{name}: no module docstring"


def test_the_checker_sees_an_upward_import(tmp_path, monkeypatch):
    """The checker itself fails on a planted upward import (so the layer
    tests above can fail)."""
    fake = tmp_path / "aerotether"
    (fake / "model").mkdir(parents=True)
    (fake / "faces").mkdir()
    (fake / "__init__.py").write_text('"""x"""\n')
    (fake / "model" / "__init__.py").write_text('"""x"""\n')
    (fake / "faces" / "__init__.py").write_text('"""x"""\n')
    (fake / "model" / "bad.py").write_text('"""x"""\ndef f():\n    from aerotether.faces import x\n')
    (fake / "faces" / "x.py").write_text('"""x"""\nfrom aerotether.model import bad\n')
    monkeypatch.setitem(globals(), "PKG", fake)
    with pytest.raises(AssertionError, match="aerotether.model.bad .model. imports aerotether.faces.x"):
        test_no_module_imports_a_layer_above_its_own()
    with pytest.raises(AssertionError, match="import circles"):
        test_no_import_circles()


# --- the Rust crate ------------------------------------------------------------------
RUST = Path(__file__).resolve().parents[2] / "rust"

#: What each top-level module of the crate may use (``crate::X``), lowest
#: first: linalg is a leaf and ode a generic solver, so neither uses the
#: tether's modules; only bindings knows Python.
RUST_USES = {
    "model": {"model"},
    "geometry": {"model", "geometry"},
    "linalg": {"linalg"},
    "equations": {"model", "geometry", "linalg", "equations"},
    "ode": {"ode"},
    "flight": {"model", "geometry", "linalg", "equations", "ode", "flight", "alloc_count"},
    "bindings": {"model", "geometry", "linalg", "equations", "ode", "flight", "bindings"},
}


def _rust_violations(root: Path) -> list[str]:
    import re

    bad = []
    for path in sorted(root.rglob("*.rs")):
        rel = path.relative_to(root)
        if len(rel.parts) < 2:  # lib.rs, alloc_count.rs
            continue
        top = rel.parts[0]
        allowed = RUST_USES.get(top)
        if allowed is None:
            bad.append(f"{rel}: module {top} is in no layer (add it to RUST_USES)")
            continue
        for n, line in enumerate(path.read_text().splitlines(), 1):
            code = line.split("//", 1)[0]
            for used in re.findall(r"crate::([a-z_]+)", code):
                if used not in allowed:
                    bad.append(f"{rel}:{n}: {top} uses crate::{used}")
            if top != "bindings" and re.search(r"\b(pyo3|numpy)::", code):
                bad.append(f"{rel}:{n}: {top} knows Python ({code.strip()})")
    return bad


def test_the_rust_modules_use_only_those_below_them():
    bad = _rust_violations(RUST)
    assert not bad, "Rust layer violations:\n" + "\n".join(bad)


def test_the_rust_checker_sees_an_upward_use(tmp_path):
    (tmp_path / "linalg").mkdir()
    (tmp_path / "linalg" / "mod.rs").write_text("use crate::model::params::Params;\n")
    (tmp_path / "equations").mkdir()
    (tmp_path / "equations" / "rhs.rs").write_text("use pyo3::prelude::*;\n")
    bad = _rust_violations(tmp_path)
    assert any("linalg uses crate::model" in b for b in bad), bad
    assert any("equations knows Python" in b for b in bad), bad
