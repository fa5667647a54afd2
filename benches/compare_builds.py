"""Builds of the extension side by side: old and new (or any number), in alternating rounds.

    python benches/compare_builds.py --old VENV_OLD/bin/python --new VENV_NEW/bin/python
    python benches/compare_builds.py --build thin_cg1=V1/bin/python --build off_cg16=V2/bin/python ...

With ``--build NAME=PYTHON`` (repeated) the first build is the baseline
every ratio is taken against, and each round runs the builds in a rotated
order.

Each interpreter must have an ``aerotether`` wheel installed (e.g. ``pip
install --no-deps`` into a ``--system-site-packages`` venv). The case, the
Mars preset at N = 3 (its parameters, initial state and the exact
``_core.integrate_system`` call ``simulate(..., engine="rust")`` makes), is
recorded once with ``--case-python`` (default: the old one) and replayed
by both builds, which load ``aerotether._core`` alone (not the package), so
only the extension is compared. Every round runs each build in a fresh
process, old and new in alternating order; a round times

* ``rhs``: ``System(params).rhs(t, y)`` per call at the preset's state,
  the best of 7 batches of 20 000 calls;
* ``mars``: the native Mars flight, the best of 3 (wall and CPU time).

Reported: each build's median over the rounds and the new/old ratio of the
medians (with the ratios' quartiles over the rounds).
"""

from __future__ import annotations

import argparse
import json
import pickle
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np


def record_case(path: str) -> None:
    """Run in the case interpreter: the preset's params, y0 and the
    integrate_system call simulate(engine="rust") makes, pickled."""
    import aerotether as at
    from aerotether import _core, scenarios

    sc = scenarios.mars_aerocapture(3)
    calls = []
    real = _core.integrate_system

    def spy(system, *args, **kwargs):
        calls.append((args, kwargs))
        return real(system, *args, **kwargs)

    _core.integrate_system = spy
    try:
        sc.run(engine="rust")
    finally:
        _core.integrate_system = real
    (args, kwargs), = calls
    params = at.System(sc.params).to_dict()

    def plain(v):
        if isinstance(v, np.ndarray):
            return v.tolist()
        if isinstance(v, (list, tuple)):
            return type(v)(plain(x) for x in v)
        if isinstance(v, dict):
            return {k: plain(x) for k, x in v.items()}
        return v

    case = {"params": plain(params), "y0": plain(np.asarray(sc.y0, dtype=float)),
            "args": plain(list(args)), "kwargs": plain(kwargs)}
    with open(path, "wb") as f:
        pickle.dump(case, f)


def load_core():
    """`aerotether._core` of this interpreter, without importing the package."""
    import importlib.machinery
    import importlib.util

    spec = importlib.util.find_spec("aerotether")
    (where,) = spec.submodule_search_locations
    so = next(p for p in Path(where).glob("_core*") if p.suffix in importlib.machinery.EXTENSION_SUFFIXES
              or any(str(p).endswith(s) for s in importlib.machinery.EXTENSION_SUFFIXES))
    spec = importlib.util.spec_from_file_location("aerotether._core", so)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def worker(path: str) -> None:
    """Run in each build's interpreter: one round, JSON on stdout."""
    core = load_core()
    with open(path, "rb") as f:
        case = pickle.load(f)
    sys_ = core.System(case["params"])
    y = np.asarray(case["y0"], dtype=float)
    k = 20_000
    best = np.inf
    for _ in range(7):
        t0 = time.perf_counter()
        for _ in range(k):
            sys_.rhs(0.0, y)
        best = min(best, (time.perf_counter() - t0) / k)
    wall, cpu, nfev = np.inf, np.inf, None
    for _ in range(3):
        t0, c0 = time.perf_counter(), time.process_time()
        d = core.integrate_system(sys_, *case["args"], **case["kwargs"])
        wall = min(wall, time.perf_counter() - t0)
        cpu = min(cpu, time.process_time() - c0)
        nfev = int(d["nfev"])
    print(json.dumps({"rhs": best, "mars": wall, "mars_cpu": cpu, "nfev": nfev,
                      "profile": core.build_profile}))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--old", help="interpreter with the old build")
    ap.add_argument("--new", help="interpreter with the new build")
    ap.add_argument("--build", action="append", default=[], metavar="NAME=PYTHON",
                    help="a build to compare (repeatable; the first is the baseline)")
    ap.add_argument("--case-python", help="interpreter that records the case (default: the "
                                          "first build's)")
    ap.add_argument("--rounds", type=int, default=15)
    ap.add_argument("--worker", help=argparse.SUPPRESS)
    ap.add_argument("--record", help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.worker:
        return worker(a.worker)
    if a.record:
        return record_case(a.record)
    builds = {}
    if a.old or a.new:
        if not (a.old and a.new):
            ap.error("--old and --new go together")
        builds = {"old": a.old, "new": a.new}
    for item in a.build:
        name, eq, exe = item.partition("=")
        if not eq or not name or not exe:
            ap.error(f"--build {item!r}: give NAME=PYTHON")
        builds[name] = exe
    if len(builds) < 2:
        ap.error("give --old and --new, or two or more --build NAME=PYTHON")
    names = list(builds)
    me = str(Path(__file__).resolve())
    with tempfile.TemporaryDirectory() as tmp:
        case = str(Path(tmp) / "case.pkl")
        subprocess.run([a.case_python or builds[names[0]], me, "--record", case], check=True,
                       cwd=tmp)
        runs = {w: [] for w in names}
        for r in range(a.rounds):
            order = names[r % len(names):] + names[:r % len(names)]  # rotated each round
            for which in order:
                out = subprocess.run([builds[which], me, "--worker", case], check=True, cwd=tmp,
                                     capture_output=True, text=True).stdout
                runs[which].append(json.loads(out))
            print(f"round {r + 1:2d}: " + "  ".join(
                f"{w} rhs {runs[w][-1]['rhs'] * 1e6:.3f} µs mars {runs[w][-1]['mars'] * 1e3:.2f} ms"
                for w in names), flush=True)
    for w in names:
        if {x["profile"] for x in runs[w]} != {"release"}:
            sys.exit(f"{w}: not a release build")
    print("nfev: " + ", ".join(f"{w} {runs[w][0]['nfev']}" for w in names))
    base = names[0]
    for key, unit, scale in (("rhs", "µs", 1e6), ("mars", "ms", 1e3), ("mars_cpu", "ms", 1e3)):
        ref = np.array([x[key] for x in runs[base]])
        for w in names[1:]:
            new = np.array([x[key] for x in runs[w]])
            q = np.percentile(new / ref, [25, 75])
            print(f"{key:8s} median {base} {np.median(ref) * scale:8.3f} {unit}  {w} "
                  f"{np.median(new) * scale:8.3f} {unit}  {w}/{base} "
                  f"{np.median(new) / np.median(ref):.3f} (per-round quartiles "
                  f"{q[0]:.3f}-{q[1]:.3f})")


if __name__ == "__main__":
    main()
