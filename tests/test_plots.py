"""aerotether.plots: the paper's Figs. 3-9 and the overview from a Trajectory.

The figures are checked for what they draw (number of axes and data lines,
the data behind the lines against aerotether.analysis, the breaking-load
line) and save_paper_figures for the files it writes.  One Mars flight (the
preset, ~1 s) and one short vacuum spin are shared by the module.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("matplotlib")

from aerotether import plots
from aerotether.scenarios import Scenario, mars_aerocapture, mars_breaking_load

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


@pytest.fixture(scope="module")
def mars():
    return mars_aerocapture().run()


@pytest.fixture(scope="module")
def spin():
    """The vacuum example, 300 s, without a tension_limit."""
    sc = Scenario.from_toml(EXAMPLES / "vacuum_spin.toml")
    return sc.replace(simulation={"t_end": 300.0}).run()


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    import matplotlib.pyplot as plt

    plt.close("all")


def data_lines(ax):
    """Lines with a legend label, without the periapsis marker (helpers start with '_')."""
    return [ln for ln in ax.get_lines()
            if not ln.get_label().startswith(("_", "periapsis"))]


def test_periapsis_marker_in_the_legend(mars, spin):
    """Dotted line at the least c.m. radius (the paper: near 250 s); none on a circle."""
    fig = plots.fig_radius(mars)
    (mark,) = [ln for ln in fig.axes[0].get_lines() if ln.get_label().startswith("periapsis")]
    assert mark.get_linestyle() == ":"
    assert 200.0 < mark.get_xdata()[0] < 300.0
    fig = plots.fig_radius(spin)
    assert not [ln for ln in fig.axes[0].get_lines() if "periapsis" in ln.get_label()]


def test_in_plane_one_line_per_rod_in_degrees(mars):
    fig = plots.fig_in_plane(mars)
    assert len(fig.axes) == 1
    lines = data_lines(fig.axes[0])
    assert [ln.get_label() for ln in lines] == ["rod 1", "rod 2", "rod 3"]
    ip, _ = mars.analysis.rod_angles
    y = lines[0].get_ydata()
    # the paper's alpha0 = 280.7 deg: rod 1 starts in [0, 360) deg, and the
    # curve is the analysis angle in degrees up to that one 360 deg shift
    assert 0.0 <= y[0] < 360.0
    assert y[0] == pytest.approx(280.7, abs=0.5)
    shift = y[0] - np.degrees(ip[0, 0])
    assert shift / 360.0 == pytest.approx(round(shift / 360.0), abs=1e-9)
    np.testing.assert_allclose(y, np.degrees(ip[0]) + shift, atol=1e-9)
    assert fig.axes[0].get_xlabel() == "time (s)"
    assert "(deg)" in fig.axes[0].get_ylabel()
    assert "Fig. 3" in fig.axes[0].get_title(loc="left")


def test_out_of_plane_one_line_per_rod(mars):
    fig = plots.fig_out_of_plane(mars)
    (ax,) = fig.axes
    lines = data_lines(ax)
    assert len(lines) == mars.n_rods
    _, op = mars.analysis.rod_angles
    np.testing.assert_allclose(lines[2].get_ydata(), np.degrees(op[2]))
    assert "(deg)" in ax.get_ylabel()


def test_tension_draws_spring_n_and_the_breaking_load_dash_dot(mars):
    fig = plots.fig_tension(mars)  # breaking load read from the trajectory's settings
    (ax,) = fig.axes
    lines = data_lines(ax)
    assert len(lines) == 2
    spring, limit = lines
    np.testing.assert_allclose(spring.get_ydata(), mars.analysis.tensions[-1])
    assert limit.get_linestyle() == "-."
    assert limit.get_ydata()[0] == pytest.approx(mars_breaking_load())
    assert ax.get_ylabel().endswith("(N)")


def test_tension_without_a_breaking_load_has_no_limit_line(spin):
    assert plots.breaking_load_of(spin) is None
    fig = plots.fig_tension(spin)
    lines = data_lines(fig.axes[0])
    assert len(lines) == 1
    assert all(ln.get_linestyle() != "-." for ln in fig.axes[0].get_lines())
    # an explicit load draws it
    fig2 = plots.fig_tension(spin, breaking_load=20.0)
    assert [ln.get_linestyle() for ln in data_lines(fig2.axes[0])] == ["-", "-."]


def test_probe_attitude_two_panels(mars):
    fig = plots.fig_probe_attitude(mars)
    assert len(fig.axes) == 2
    assert len(data_lines(fig.axes[0])) == 2  # probe 1-axis, rod 1
    assert len(data_lines(fig.axes[1])) == 2  # relative in plane, out of plane
    # before the atmosphere the probe hangs along rod 1 (initial attitude: 1-axis along the tether)
    rel = data_lines(fig.axes[1])[0].get_ydata()
    assert abs(rel[0]) < 1e-6


def test_radius_in_km_for_probe_and_orbiter(mars):
    fig = plots.fig_radius(mars)
    (ax,) = fig.axes
    lines = {ln.get_label(): ln for ln in data_lines(ax)}
    assert set(lines) == {"probe", "orbiter"}
    R = mars.params["planet"]["radius"]
    np.testing.assert_allclose(lines["probe"].get_ydata(),
                               (mars.analysis.altitude_probe + R) / 1e3)
    assert ax.get_ylabel() == "radius (km)"
    # the paper: the orbiter hovers near 3480 km
    assert lines["orbiter"].get_ydata().min() == pytest.approx(3480.0, abs=10.0)


def test_inclination_and_eccentricity(mars):
    fi = plots.fig_inclination(mars)
    (line,) = data_lines(fi.axes[0])
    np.testing.assert_allclose(line.get_ydata(), np.degrees(mars.analysis.elements.i))
    assert "(deg)" in fi.axes[0].get_ylabel()
    fe = plots.fig_eccentricity(mars)
    ecc, boundary = data_lines(fe.axes[0])
    np.testing.assert_allclose(ecc.get_ydata(), mars.analysis.elements.e)
    assert boundary.get_ydata()[0] == 1.0


def test_overview_six_panels(mars, spin):
    for traj in (mars, spin):
        fig = plots.fig_overview(traj)
        assert len(fig.axes) == 6
        assert all(len(data_lines(ax)) >= 1 for ax in fig.axes)


def test_save_paper_figures_writes_the_pngs(spin, tmp_path):
    out = tmp_path / "figs"
    paths = plots.save_paper_figures(spin, out)
    assert [p.name for p in paths] == [f"{stem}.png" for stem in plots.PAPER_FIGURES]
    assert len(paths) >= 8
    for p in paths:
        assert p.parent == out
        data = p.read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000


def test_missing_matplotlib_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "matplotlib", None)
    with pytest.raises(ImportError, match=r"aerotether\[plot\]"):
        plots._plt()


def test_only_plots_imports_matplotlib():
    """Importing the package, the CLI and plots (without drawing) loads no matplotlib."""
    code = ("import sys, aerotether, aerotether.cli, aerotether.plots, aerotether.scenarios; "
            "sys.exit(int('matplotlib' in sys.modules))")
    assert subprocess.run([sys.executable, "-c", code], check=False).returncode == 0


@pytest.mark.parametrize("name", sorted(plots.PAPER_FIGURES))
def test_no_legend_covers_a_plot_area_or_a_secondary_axis(mars, spin, name):
    """Every legend sits outside every plot area (so no curve of any run lies
    under it) and clear of secondary axes and insets with their labels. The
    vacuum spin's curves fill its panels, where legends inside used to cover
    them."""
    fn = plots.PAPER_FIGURES[name]
    for traj in (mars, spin):
        fig = fn(traj)
        fig.canvas.draw()
        renderer = fig.canvas.get_renderer()
        legends = [ax.get_legend() for ax in fig.axes if ax.get_legend()] + list(fig.legends)
        assert legends, f"{name}: no legend at all"
        areas = [ax.get_window_extent(renderer) for ax in fig.axes]
        areas += [c.get_tightbbox(renderer) for ax in fig.axes for c in ax.child_axes]
        for leg in legends:
            box = leg.get_window_extent(renderer)
            for area in areas:
                assert not box.overlaps(area), (name, [t.get_text() for t in leg.get_texts()])
