"""Lowest points and peaks of a run with an output grid (``n_output``,
``t_eval``) are taken over every accepted step, not only over the grid's
samples, which can miss them (with ``n_output = 50`` the grid alone would
turn the Mars pass's 6,320 N peak tension, 106 % of the breaking load, into
5,561 N, "not reached").  Under test: the step extrema of both engines
(aerotether.flight.scipy_engine, rust/flight/extrema.rs), their use in
aerotether.analysis.extremes and aerotether.analysis.outcome.measure, the
sweep table (aerotether.sweep), a saved Trajectory, and the breaking-load
figures of aerotether.faces.plots.

The reference is the same flight without a grid: DOP853's steps do not
depend on the output times, so its samples are exactly the steps the gridded
run watched, and their extremes are computed here by the Python kinematics
(``aerotether.geometry.kinematics``), an implementation independent of the
Rust chain walk (``equations::energy::sample``, rust/equations/energy.rs)
that the Rust engine watches with.
"""

from __future__ import annotations

import numpy as np
import pytest

import aerotether as at
from aerotether.analysis import derived as analysis
from aerotether.analysis.outcome import measure


@pytest.fixture(scope="module")
def every_step(mars):
    """The pass with a sample at every accepted step, per engine."""
    return {eng: mars.run(engine=eng) for eng in ("rust", "scipy")}


def _reference(traj):
    # core=None: the Python kinematics, not the Rust chain walk
    return analysis.sample_extremes(traj.params, traj.y, traj.t, core=None)


@pytest.mark.parametrize("engine", ["rust", "scipy"])
@pytest.mark.parametrize("n_output", [5, 50])
def test_grid_run_reports_the_extremes_of_every_step(mars, every_step, engine, n_output):
    full = every_step[engine]
    coarse = mars.run(engine=engine, n_output=n_output)
    assert coarse.settings["n_steps"] == full.settings["n_steps"]  # the same steps
    assert coarse.t.size < 0.1 * full.t.size
    want = _reference(full)
    got = coarse.settings["step_extrema"]
    assert set(got) == set(analysis.EXTREMES)
    for k in analysis.EXTREMES:
        (v, tv), (w, tw) = got[k], want[k]
        assert v == pytest.approx(w, rel=1e-12, abs=1e-9), k
        assert tv == pytest.approx(tw, rel=1e-12), k
    # and what the user reads: the same row as the every-step run
    row, ref = measure(mars, coarse), measure(mars, full)
    for k in ("min_alt_probe", "min_alt_orbiter", "peak_tension", "peak_q_probe", "e_final"):
        assert row[k] == pytest.approx(ref[k], rel=1e-9, abs=1e-6), k


def test_the_grid_alone_misses_the_peak(mars):
    """The reason for the above: the samples of a 50-point grid miss the
    peak tension by over 10 % (so the test above can tell)."""
    coarse = mars.run(engine="rust", n_output=50)
    on_grid = analysis.sample_extremes(coarse.params, coarse.y, coarse.t)
    watched = coarse.settings["step_extrema"]
    assert on_grid["max_tension_orbiter"][0] < 0.9 * watched["max_tension_orbiter"][0]
    assert analysis.extremes(coarse)["max_tension_orbiter"] == tuple(
        watched["max_tension_orbiter"])


def test_no_grid_no_step_record(every_step):
    for traj in every_step.values():
        assert "step_extrema" not in traj.settings


def test_step_extrema_survive_save_and_load(mars, tmp_path):
    coarse = mars.run(engine="rust", n_output=20)
    path = tmp_path / "coarse.nc"
    coarse.save(path)
    back = at.Trajectory.load(path)
    got, want = analysis.extremes(back), analysis.extremes(coarse)
    for k in analysis.EXTREMES:
        assert got[k] == pytest.approx(want[k], rel=1e-15), k
    assert measure(mars, back)["peak_tension"] == measure(mars, coarse)["peak_tension"]


def test_sweep_with_n_output_reports_every_step(mars, every_step):
    pytest.importorskip("pandas")
    grid = {"simulation.n_output": [50]}
    df = at.sweep(mars, grid=grid, workers=1, progress=False)
    ref = measure(mars, every_step["rust"])
    assert df["peak_tension"].iloc[0] == pytest.approx(ref["peak_tension"], rel=1e-9)
    assert df["min_alt_probe"].iloc[0] == pytest.approx(ref["min_alt_probe"], rel=1e-9)


def test_fold_extremes_keeps_the_more_extreme():
    a = {k: (1.0, 10.0) for k in analysis.EXTREMES}
    b = {k: (2.0, 20.0) for k in analysis.EXTREMES}
    b["min_cm_radius"] = (np.nan, np.nan)
    out = analysis.fold_extremes(a, b)
    assert out["min_probe_radius"] == (1.0, 10.0)  # min: a's
    assert out["max_tension"] == (2.0, 20.0)  # max: b's
    assert out["min_cm_radius"] == (1.0, 10.0)  # NaN loses
    assert analysis.fold_extremes(a, None) == a


def test_figures_mark_the_peak_of_every_step(mars, every_step):
    """Fig. 5's peak and Fig. 7's lowest points of a 50-sample run are those
    of the every-step run (the samples alone put the peak near 5,561 N)."""
    pytest.importorskip("matplotlib")
    from aerotether.faces.plots import fig_radius, fig_tension

    coarse = mars.run(engine="rust", n_output=50)
    ref = analysis.extremes(every_step["rust"])
    fig = fig_tension(coarse)
    texts = [t.get_text() for t in fig.axes[0].texts]
    peak = ref["max_tension_orbiter"]
    assert f"peak {peak[0]:,.0f} N at {peak[1]:.0f} s" in texts, texts
    fig = fig_radius(coarse)
    texts = " ".join(t.get_text() for t in fig.axes[0].texts)
    low = ref["min_probe_radius"][0] / 1e3
    assert f"lowest {low:.1f} km" in texts, texts
