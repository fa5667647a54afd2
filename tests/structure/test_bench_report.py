"""The benchmark's speed-up arithmetic (benches/bench_python.py), on timings
whose answer is known by construction. The benchmark itself is not run here:
speed is measured by benches/, never asserted in tests."""
from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

_PATH = Path(__file__).resolve().parents[2] / "benches" / "bench_python.py"


@pytest.fixture(scope="module")
def bench():
    spec = importlib.util.spec_from_file_location("bench_python", _PATH)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_speedup_is_the_median_of_per_round_ratios(bench):
    # rounds: ratios 2.0, 1.5, 1.0 -> median 1.5; the bests give 2/1 = 2.0
    rec = bench.paired_speedup([2.0, 3.0, 2.0], [1.0, 2.0, 2.0])
    assert rec["speedup"] == pytest.approx(1.5, rel=1e-15)
    assert rec["speedup_of_bests"] == pytest.approx(2.0, rel=1e-15)
    assert "busy_cores" not in rec  # no CPU times given, no split


def test_speedup_splits_into_busy_cores_over_cpu_time_ratio(bench):
    # 2 s of work on 1 core (fully busy); on 2 cores the same flights take
    # 2.4 CPU-s (each core 20 % slower) in 1.25 s: 1.92 cores busy, speed-up
    # 2 / 1.25 = 1.6 = 1.92 / 1.2.
    rec = bench.paired_speedup([2.0] * 3, [1.25] * 3, [2.0] * 3, [2.4] * 3)
    assert rec["speedup"] == pytest.approx(1.6, rel=1e-14)
    assert rec["busy_cores"] == pytest.approx(1.92, rel=1e-14)
    assert rec["cpu_time_ratio"] == pytest.approx(1.2, rel=1e-14)
    assert rec["busy_cores"] / rec["cpu_time_ratio"] == pytest.approx(rec["speedup"], rel=1e-14)


def test_idle_second_core_shows_as_one_busy_core(bench):
    # all-core run no faster and no more CPU: the code keeps one core busy
    rec = bench.paired_speedup([1.0, 1.1], [1.0, 1.1], [1.0, 1.1], [1.0, 1.1])
    assert rec["busy_cores"] == pytest.approx(1.0, rel=1e-14)
    assert rec["cpu_time_ratio"] == pytest.approx(1.0, rel=1e-14)
