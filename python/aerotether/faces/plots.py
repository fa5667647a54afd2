"""Figures of a trajectory: the paper's Figs. 3–9 and an overview.

What it shows
    Biswell et al. (1998), Section VII, plot the Mars aerocapture of their
    three-rod tether in seven figures; each function here draws one of them
    from a :class:`~aerotether.trajectory.Trajectory` (computed or loaded
    from a file) and returns a :class:`matplotlib.figure.Figure`:

    =====================  =====  ============================================
    :func:`fig_in_plane`    3     rod angles from the local vertical in the
                                  c.m. orbit plane, + towards the motion (deg)
    :func:`fig_out_of_plane` 4    rod angles out of that plane (deg)
    :func:`fig_tension`     5     tension of spring N, at the orbiter (N),
                                  with the breaking load (dash-dot) if known
    :func:`fig_probe_attitude` 6  probe 1-axis in and out of the orbit plane,
                                  and relative to rod 1 (deg)
    :func:`fig_radius`      7     distance of probe and orbiter c.m. from the
                                  planet centre (km; altitude on the right)
    :func:`fig_inclination` 8     c.m. osculating inclination (deg)
    :func:`fig_eccentricity` 9    c.m. osculating eccentricity
    :func:`fig_overview`    —     six panels: radius, rod angles, tension,
                                  dynamic pressure, eccentricity, inclination
    =====================  =====  ============================================

    The quantities are those of :mod:`aerotether.analysis` (docs/conventions.md §6); the
    breaking load defaults to the trajectory's ``settings["tension_limit"]``
    (N), which :func:`aerotether.simulate` stores.  A vertical
    dotted line marks periapsis (the sample of least c.m. radius) when the
    orbit has one.

Backend
    This is the only module that imports matplotlib, and only when a figure
    is drawn.  Without a display (no ``DISPLAY``/``WAYLAND_DISPLAY`` on Linux
    and no ``MPLBACKEND``) it selects the non-interactive Agg backend.
    Install with ``pip install 'aerotether[plot]'``.

Units
    Time in s; angles in degrees; lengths in km; forces in N; pressure in Pa.
"""

from __future__ import annotations

import math
import os
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from aerotether.errors import ModelError

__all__ = [
    "corridor_map",
    "fig_in_plane",
    "fig_out_of_plane",
    "fig_tension",
    "fig_probe_attitude",
    "fig_radius",
    "fig_inclination",
    "fig_eccentricity",
    "fig_overview",
    "PAPER_FIGURES",
    "save_paper_figures",
    "breaking_load_of",
]

PROBE_COLOUR = "#c0392b"
ORBITER_COLOUR = "#1f5fa8"
LIMIT_COLOUR = "#333333"
_FIGSIZE = (8.5, 4.2)


# ---------------------------------------------------------------------------
# matplotlib, lazily
# ---------------------------------------------------------------------------
def _plt():
    """pyplot, imported on first use (Agg when there is no display)."""
    try:
        import matplotlib
    except ImportError as exc:
        raise ImportError(
            "aerotether.faces.plots needs matplotlib: pip install 'aerotether[plot]'") from exc
    if "matplotlib.pyplot" not in sys.modules and not os.environ.get("MPLBACKEND"):
        headless = sys.platform.startswith("linux") and not (
            os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
        if headless:
            matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


_RC = {
    "axes.grid": True,
    "grid.alpha": 0.3,
    "grid.linewidth": 0.6,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "axes.titlesize": 11,
    "axes.titleweight": "bold",
    "axes.labelsize": 9.5,
    "xtick.labelsize": 8.5,
    "ytick.labelsize": 8.5,
    "legend.fontsize": 8.5,
    "legend.frameon": False,
    "lines.linewidth": 1.5,
    "figure.dpi": 100,
}


def _figure(nrows=1, ncols=1, figsize=_FIGSIZE, **kw):
    plt = _plt()
    with plt.rc_context(_RC):
        fig, axes = plt.subplots(nrows, ncols, figsize=figsize, squeeze=False,
                                 layout="constrained", **kw)
        for ax in axes.flat:  # rc_context only lasts for this block: set the look now
            ax.grid(True, alpha=_RC["grid.alpha"], linewidth=_RC["grid.linewidth"])
            for side in ("top", "right"):
                ax.spines[side].set_visible(False)
            ax.tick_params(labelsize=_RC["xtick.labelsize"])
    return fig, axes


def _finish(ax, title=None, xlabel="time (s)", ylabel=None):
    if title:
        ax.set_title(title, fontsize=_RC["axes.titlesize"], fontweight="bold", loc="left")
    if xlabel:
        ax.set_xlabel(xlabel, fontsize=_RC["axes.labelsize"])
    if ylabel:
        ax.set_ylabel(ylabel, fontsize=_RC["axes.labelsize"])


def _legend(ax, figure_level: bool = False, handles=None):
    """The panel's legend to the right of its plot area, outside the axes,
    so it never covers a curve whatever the run's curves do (a legend inside,
    at a fixed or "best" place, would sit on the curves of some runs). One column,
    more when there are many entries (rods) so it stays as tall as the panel.
    ``figure_level``: right of everything in the figure instead (a panel with
    a secondary axis on the right, whose labels an axes legend would cover).
    ``handles``: these labelled artists (e.g. colour patches) instead of the
    panel's own."""
    if handles is None:
        handles, labels = ax.get_legend_handles_labels()
    else:
        labels = [h.get_label() for h in handles]
    if not handles:
        return
    kw = dict(ncol=math.ceil(len(handles) / 12), frameon=False,
              fontsize=_RC["legend.fontsize"], handlelength=1.6, columnspacing=1.0)
    if figure_level:
        ax.figure.legend(handles, labels, loc="outside right upper", **kw)
    else:
        ax.legend(handles, labels, loc="upper left", bbox_to_anchor=(1.01, 1.0),
                  borderaxespad=0.0, **kw)


def _rod_colours(N):
    """Rod 1 (probe end) to rod N (orbiter end): probe red to orbiter blue."""
    from matplotlib.colors import LinearSegmentedColormap

    cmap = LinearSegmentedColormap.from_list("rods", [PROBE_COLOUR, "#8e44ad", ORBITER_COLOUR])
    return [cmap(0.5 if N == 1 else i / (N - 1)) for i in range(N)]


# ---------------------------------------------------------------------------
# quantities
# ---------------------------------------------------------------------------
def breaking_load_of(traj) -> float | None:
    """The breaking load (N) a trajectory carries: ``settings["tension_limit"]``."""
    settings = getattr(traj, "settings", None) or {}
    v = settings.get("tension_limit")
    try:
        v = float(v)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) and v > 0 else None


def _periapsis_time(traj) -> float | None:
    """Time (s) of the sample of least c.m. radius, if it is an interior sample
    of a non-circular orbit; else None."""
    if traj.t.size < 3:
        return None
    e0 = float(np.atleast_1d(traj.analysis.elements.e)[0])
    t_c = float(traj.analysis.extremes["min_cm_radius"][1])  # every step when gridded
    if e0 < 1e-3 or not traj.t[0] < t_c < traj.t[-1]:
        return None
    return t_c


def _mark_periapsis(ax, traj, label=True):
    """A dotted vertical line at periapsis; in the legend when ``label``."""
    tp = _periapsis_time(traj)
    if tp is None:
        return
    ax.axvline(tp, color="0.55", linestyle=":", linewidth=1.1, zorder=0,
               label=f"periapsis {tp:.0f} s" if label else "_periapsis")


def _in_plane_deg(traj):
    """Rod in-plane angles (deg), unwrapped in time and shifted by one multiple
    of 360° (for all rods) so that rod 1 starts in [0°, 360°) as the paper's
    α0 = 280.7°."""
    ip, _ = traj.analysis.rod_angles
    deg = np.degrees(np.atleast_2d(ip))
    shift = 360.0 * math.floor(deg[0, 0] / 360.0) if deg.size else 0.0
    return deg - shift, shift


def _force(f: float) -> str:
    return f"{f:,.0f} N" if abs(f) >= 100 else f"{f:.3g} N"


def _pad_ylim(ax, lo, hi, frac=0.08, min_span=None):
    span = hi - lo
    if min_span is not None and span < min_span:
        mid = 0.5 * (hi + lo)
        lo, hi, span = mid - min_span / 2, mid + min_span / 2, min_span
    if span <= 0:
        span = abs(hi) or 1.0
    ax.set_ylim(lo - frac * span, hi + frac * span)


# ---------------------------------------------------------------------------
# the paper's figures
# ---------------------------------------------------------------------------
def _draw_in_plane(ax, traj, annotate=True):
    deg, _ = _in_plane_deg(traj)
    for i, (row, c) in enumerate(zip(deg, _rod_colours(deg.shape[0])), start=1):
        ax.plot(traj.t, row, color=c, label=f"rod {i}")
    _mark_periapsis(ax, traj, label=annotate)


def fig_in_plane(traj):
    """Fig. 3: in-plane angle of every rod from the local vertical (deg).

    One line per rod (labels ``rod i``), rod 1 at the probe."""
    fig, axes = _figure()
    ax = axes[0, 0]
    _draw_in_plane(ax, traj)
    _finish(ax, "Fig. 3  In-plane orientation of the rods",
            ylabel="angle from local vertical, + along motion (deg)")
    _legend(ax)
    return fig


def fig_out_of_plane(traj):
    """Fig. 4: angle of every rod out of the c.m.'s osculating orbit plane (deg).

    One line per rod (labels ``rod i``)."""
    fig, axes = _figure()
    ax = axes[0, 0]
    _, op = traj.analysis.rod_angles
    deg = np.degrees(np.atleast_2d(op))
    for i, (row, c) in enumerate(zip(deg, _rod_colours(deg.shape[0])), start=1):
        ax.plot(traj.t, row, color=c, label=f"rod {i}")
    ax.axhline(0.0, color="0.3", linewidth=0.6, zorder=0, label="_zero")
    _mark_periapsis(ax, traj)
    if deg.size:
        _pad_ylim(ax, float(deg.min()), float(deg.max()), min_span=0.01)
    _finish(ax, "Fig. 4  Out-of-plane orientation of the rods",
            ylabel="angle out of the orbit plane (deg)")
    _legend(ax)
    return fig


def _draw_tension(ax, traj, breaking_load, annotate=True):
    tens = np.atleast_2d(traj.analysis.tensions)[-1]
    ax.plot(traj.t, tens, color=ORBITER_COLOUR, label=f"spring {traj.n_rods} (at the orbiter)")
    if breaking_load is not None:
        ax.axhline(breaking_load, color=LIMIT_COLOUR, linestyle="-.", linewidth=1.2,
                   label=f"breaking load {_force(breaking_load)}")
    if tens.size:
        # the peak over every step (a gridded run's samples can miss it)
        peak, t_peak = traj.analysis.extremes["max_tension_orbiter"]
        ax.plot(t_peak, peak, "o", color=ORBITER_COLOUR, markersize=4, label="_peak")
        ax.annotate(f"peak {_force(peak)} at {t_peak:.0f} s", xy=(t_peak, peak),
                    xytext=(8, 0), textcoords="offset points", va="center", fontsize=8,
                    color=ORBITER_COLOUR)
        top = max(float(tens.max()), peak, breaking_load or 0.0)
        ax.set_ylim(min(0.0, float(tens.min())) - 0.03 * top, 1.12 * top if top > 0 else 1.0)
    _mark_periapsis(ax, traj, label=annotate)


def fig_tension(traj, breaking_load: float | None = None):
    """Fig. 5: tension of spring N, the tether force at the orbiter (N).

    ``breaking_load`` (N) draws a dash-dot line; default
    :func:`breaking_load_of` (the trajectory's ``tension_limit``)."""
    if breaking_load is None:
        breaking_load = breaking_load_of(traj)
    fig, axes = _figure()
    ax = axes[0, 0]
    _draw_tension(ax, traj, breaking_load)
    _finish(ax, "Fig. 5  Tether force at the orbiter", ylabel="tension k x + c ẋ (N)")
    _legend(ax)
    return fig


def fig_probe_attitude(traj):
    """Fig. 6: probe orientation (deg), two panels.

    Top: in-plane angle of the probe's 1-axis (the axis the tether leaves
    along) from the local vertical, with rod 1 for comparison.  Bottom: the
    probe 1-axis relative to rod 1, in plane and out of plane."""
    fig, axes = _figure(2, 1, figsize=(8.5, 5.6), sharex=True)
    ax1, ax2 = axes[:, 0]
    att = traj.analysis.attitude("probe")
    rod_deg, _ = _in_plane_deg(traj)
    ip = np.degrees(att["in_plane"])
    # put the probe's unwrapped angle on the same branch as rod 1
    if ip.size:
        ip = ip - 360.0 * np.round((ip[0] - rod_deg[0, 0]) / 360.0)
    ax1.plot(traj.t, ip, color=PROBE_COLOUR, label="probe 1-axis")
    ax1.plot(traj.t, rod_deg[0], color="0.5", linestyle="--", linewidth=1.0, label="rod 1")
    _mark_periapsis(ax1, traj)
    _finish(ax1, "Fig. 6  Rigid-body probe orientation", xlabel=None,
            ylabel="in-plane angle (deg)")
    _legend(ax1)
    _, rod_op = traj.analysis.rod_angles
    rel_ip = ip - rod_deg[0]
    rel_op = np.degrees(att["out_of_plane"] - np.atleast_2d(rod_op)[0])
    ax2.plot(traj.t, rel_ip, color=PROBE_COLOUR, label="in plane")
    ax2.plot(traj.t, rel_op, color="#e67e22", linestyle="--", label="out of plane")
    ax2.axhline(0.0, color="0.3", linewidth=0.6, zorder=0, label="_zero")
    _mark_periapsis(ax2, traj, label=False)
    _finish(ax2, None, ylabel="probe 1-axis − rod 1 (deg)")
    _legend(ax2)
    return fig


def _draw_radius(ax, traj, annotate=True):
    R_km = float(traj.params["planet"]["radius"]) / 1e3
    alts = traj.analysis.altitudes
    for key, colour in (("orbiter", ORBITER_COLOUR), ("probe", PROBE_COLOUR)):
        r = alts[key] / 1e3 + R_km
        ax.plot(traj.t, r, color=colour, label=key)
        if annotate and r.size:
            low, t_low = traj.analysis.extremes[f"min_{key}_radius"]  # over every step
            low /= 1e3
            if traj.t[0] < t_low < traj.t[-1]:
                ax.plot(t_low, low, "o", color=colour, markersize=4, label="_min")
                ax.annotate(f"lowest {low:.1f} km ({low - R_km:.1f} km alt.) at {t_low:.0f} s",
                            xy=(t_low, low), xytext=(0, 16 if key == "orbiter" else -9),
                            textcoords="offset points", ha="center",
                            va="bottom" if key == "orbiter" else "top", fontsize=7.5,
                            color=colour, bbox={"boxstyle": "round,pad=0.2", "fc": "white",
                                                  "ec": "none", "alpha": 0.85},
                            arrowprops={"arrowstyle": "-", "color": colour, "lw": 0.6})
    _mark_periapsis(ax, traj, label=annotate)
    return R_km


def fig_radius(traj):
    """Fig. 7: distance of the probe and orbiter c.m. from the planet centre (km).

    Two lines (``probe``, ``orbiter``) with their lowest points marked; a
    secondary axis on the right reads altitude above ``planet.radius``."""
    fig, axes = _figure()
    ax = axes[0, 0]
    R_km = _draw_radius(ax, traj)
    lo, hi = ax.get_ylim()
    ax.set_ylim(lo - 0.06 * (hi - lo), hi)
    sec = ax.secondary_yaxis("right", functions=(lambda r: r - R_km, lambda h: h + R_km))
    sec.set_ylabel("altitude (km)", fontsize=_RC["axes.labelsize"])
    sec.tick_params(labelsize=_RC["ytick.labelsize"])
    _finish(ax, "Fig. 7  Radius of probe and orbiter", ylabel="radius (km)")
    _legend(ax, figure_level=True)
    return fig


def fig_inclination(traj):
    """Fig. 8: osculating inclination of the system c.m. orbit (deg)."""
    fig, axes = _figure()
    ax = axes[0, 0]
    inc = np.degrees(np.atleast_1d(traj.analysis.elements.i))
    ax.plot(traj.t, inc, color="#2c3e50", label="c.m. inclination")
    if inc.size:
        _pad_ylim(ax, float(inc.min()), float(inc.max()), min_span=1e-4)
        ax.annotate(f"Δi = {inc[-1] - inc[0]:+.4f}°".replace("-", "−"), xy=(0.98, 0.9),
                    xycoords="axes fraction", ha="right", va="top", fontsize=9)
    ax.ticklabel_format(axis="y", useOffset=False)
    _mark_periapsis(ax, traj)
    _finish(ax, "Fig. 8  Orbital inclination", ylabel="inclination (deg)")
    _legend(ax)
    return fig


def _draw_eccentricity(ax, traj, annotate=True):
    e = np.atleast_1d(traj.analysis.elements.e)
    final = (f"{e[-1]:.4f}" if e[-1] >= 1e-3 else f"{e[-1]:.3g}") if e.size else "-"
    ax.plot(traj.t, e, color="#2c3e50", label=f"c.m. eccentricity (final {final})")
    if e.size and (e.min() < 1.0 < e.max() or abs(e.min() - 1) < 0.1):
        ax.axhline(1.0, color=LIMIT_COLOUR, linestyle="--", linewidth=0.9,
                   label="e = 1 (capture boundary)")
    ax.ticklabel_format(axis="y", useOffset=False)
    _mark_periapsis(ax, traj, label=annotate)


def fig_eccentricity(traj):
    """Fig. 9: osculating eccentricity of the system c.m. orbit (e = 1 dashed).

    When the run ends within 0.02 of e = 1 after a large change, an inset
    (a second axes) zooms on the end, where capture is decided."""
    fig, axes = _figure()
    ax = axes[0, 0]
    _draw_eccentricity(ax, traj)
    e = np.atleast_1d(traj.analysis.elements.e)
    if e.size > 2 and abs(e[-1] - 1.0) < 0.02 and np.ptp(e) > 0.1:
        near = np.nonzero(np.abs(e - e[-1]) < 0.01)[0]
        j0 = int(near[0]) if near.size else 0
        ins = ax.inset_axes([0.07, 0.1, 0.36, 0.42])
        ins.plot(traj.t[j0:], e[j0:], color="#2c3e50")
        ins.axhline(1.0, color=LIMIT_COLOUR, linestyle="--", linewidth=0.9)
        ins.ticklabel_format(axis="y", useOffset=False)
        ins.tick_params(labelsize=7)
        ins.grid(True, alpha=0.3, linewidth=0.5)
        ins.set_title("end of the pass", fontsize=8, loc="left")
        lo, hi = min(float(e[j0:].min()), 1.0), max(float(e[j0:].max()), 1.0)
        _pad_ylim(ins, lo, hi, frac=0.15)
    _finish(ax, "Fig. 9  Orbital eccentricity", ylabel="eccentricity")
    _legend(ax)
    return fig


def fig_overview(traj, breaking_load: float | None = None):
    """Six panels (3 × 2): radius, rod in-plane angles, tension at the orbiter,
    dynamic pressure at probe and orbiter, eccentricity, inclination."""
    if breaking_load is None:
        breaking_load = breaking_load_of(traj)
    fig, axes = _figure(3, 2, figsize=(13.0, 9.0), sharex=True)
    (a_r, a_ang), (a_t, a_q), (a_e, a_i) = axes
    _draw_radius(a_r, traj, annotate=False)
    _finish(a_r, "Radius", xlabel=None, ylabel="radius (km)")
    _legend(a_r)
    _draw_in_plane(a_ang, traj, annotate=False)
    _finish(a_ang, "Rod in-plane angles", xlabel=None, ylabel="from local vertical (deg)")
    _legend(a_ang)
    _draw_tension(a_t, traj, breaking_load, annotate=False)
    _finish(a_t, "Tension at the orbiter", xlabel=None, ylabel="tension (N)")
    _legend(a_t)
    aero = traj.analysis.aero
    for key, colour in (("orbiter", ORBITER_COLOUR), ("probe", PROBE_COLOUR)):
        a_q.plot(traj.t, aero[f"{key}_q"], color=colour, label=key)
    if not traj.params.get("atmosphere"):
        a_q.text(0.5, 0.6, "vacuum: no atmosphere", transform=a_q.transAxes, ha="center",
                 va="center", fontsize=10, color="0.45")
    _mark_periapsis(a_q, traj, label=False)
    _finish(a_q, "Dynamic pressure ½ρ|v − Ω×r|²", xlabel=None, ylabel="q (Pa)")
    _legend(a_q)
    _draw_eccentricity(a_e, traj, annotate=False)
    _finish(a_e, "Eccentricity", ylabel="e")
    _legend(a_e)
    inc = np.degrees(np.atleast_1d(traj.analysis.elements.i))
    a_i.plot(traj.t, inc, color="#2c3e50", label="c.m. inclination")
    if inc.size:
        _pad_ylim(a_i, float(inc.min()), float(inc.max()), min_span=1e-4)
    a_i.ticklabel_format(axis="y", useOffset=False)
    _mark_periapsis(a_i, traj, label=False)
    _finish(a_i, "Inclination", ylabel="i (deg)")
    status = {0: "reached t_end", 1: "stopped by an event", -1: "integration failed"}.get(
        traj.status, "")
    tp = _periapsis_time(traj)
    peri = f"; dotted: periapsis at {tp:.0f} s" if tp is not None else ""
    name = (getattr(traj, "scenario", None) or {}).get("name")
    who = f"{name}, " if isinstance(name, str) and name else ""
    fig.suptitle(f"aerotether: {who}{traj.n_rods}-rod tether, {traj.t[0]:.0f}–{traj.t[-1]:.0f} s "
                 f"({status}{peri})" if traj.t.size else "aerotether: empty trajectory",
                 fontsize=12, fontweight="bold")
    return fig


#: File stem -> figure function, in the paper's order, then the overview.
PAPER_FIGURES = {
    "fig3_in_plane": fig_in_plane,
    "fig4_out_of_plane": fig_out_of_plane,
    "fig5_tension": fig_tension,
    "fig6_probe_attitude": fig_probe_attitude,
    "fig7_radius": fig_radius,
    "fig8_inclination": fig_inclination,
    "fig9_eccentricity": fig_eccentricity,
    "overview": fig_overview,
}
_TAKES_LOAD = {"fig5_tension", "overview"}


def save_paper_figures(traj, outdir, breaking_load: float | None = None,
                       dpi: int = 150, fmt: str = "png") -> list[Path]:
    """Write every figure of :data:`PAPER_FIGURES` as ``outdir/<stem>.<fmt>``
    (the directory is created) and return the paths, in that order.
    ``breaking_load`` (N) as in :func:`fig_tension`."""
    if traj.t.size < 2:
        from aerotether.errors import ModelError

        raise ModelError(f"trajectory: {traj.t.size} sample(s); nothing to plot")
    plt = _plt()
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    paths = []
    for stem, fn in PAPER_FIGURES.items():
        kw: dict[str, Any] = {"breaking_load": breaking_load} if stem in _TAKES_LOAD else {}
        fig = fn(traj, **kw)
        path = outdir / f"{stem}.{fmt}"
        try:
            fig.savefig(path, dpi=dpi)
        finally:
            plt.close(fig)
        paths.append(path)
    return paths


# ---------------------------------------------------------------------------
# Sweeps: the capture-corridor map (``aerotether plot-sweep``)
# ---------------------------------------------------------------------------
_OUTCOME_COLOURS = {"captured": "#2ca02c", "escaped": "#1f77b4", "impact": "#d62728",
                    "undecided": "#ff7f0e", "error": "#7f7f7f"}

_LABELS = {
    "orbit.r_periapsis": "periapsis radius r_p (km)",
    "initial.alpha0_deg": "initial tether angle α0 (deg)",
    "initial.alpha0": "initial tether angle α0 (rad)",
    "atmosphere.rho_ref": "reference density ρ_ref (kg/m³)",
}
_SCALE = {"orbit.r_periapsis": 1e-3}
RP_PATH = "orbit.r_periapsis"
#: Outcomes whose e_final is the orbit after the pass (the others' is an
#: osculating value in mid-pass: undecided, impact; or none: error).
_FINAL_E = ("captured", "escaped")


def _image_file_problem(out, field: str = "out") -> str | None:
    """Why matplotlib cannot write a figure to the file name ``out``, as a
    ``"<field>: ..."`` message, or None when it can: an extension it has no
    format for (or none at all), a directory, a directory that does not
    exist.  A file object (not a str or path) is left to matplotlib."""
    if not isinstance(out, (str, os.PathLike)):
        return None
    from matplotlib.backend_bases import FigureCanvasBase

    path = Path(out)
    if path.is_dir():
        return f"{field}: {path} is a directory; give an image file name such as corridor.png"
    formats = sorted(FigureCanvasBase.get_supported_filetypes())
    ext = path.suffix.lower().lstrip(".")
    if ext not in formats:
        what = f"unsupported extension .{ext}" if ext else "no file extension"
        return (f"{field}: {path.name}: {what}; give one of "
                + ", ".join(f".{f}" for f in formats))
    parent = path.parent
    if not parent.exists():
        return f"{field}: directory {parent} does not exist"
    if not parent.is_dir():
        return f"{field}: {parent} is not a directory"
    return None


def corridor_map(df, out, x: str | None = None, y: str | None = None):
    """Capture-corridor map: outcome colour per member, e_final contours (PNG etc.).

    Axes default to the first two swept columns with more than one value.
    A grid with one member per cell: each cell coloured by its outcome, and
    contours of e_final through the captured and escaped cells only (an
    undecided or impact member's e_final is a mid-pass osculating value, not
    the orbit after the pass); a grid with several (Monte Carlo samples or
    more swept axes): coloured by the fraction of its members captured,
    written in the cell; anything else: a scatter.  ``out``: the image file
    (its extension gives the format) in an existing directory.  Returns the
    matplotlib Figure.
    """
    plt = _plt()
    from matplotlib.colors import ListedColormap
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    problem = _image_file_problem(out)
    if problem:
        raise ModelError(problem)

    info = df.attrs.get("sweep", {})
    grid: Mapping[str, Any] = info.get("grid") or {}
    cols = [c for c in info.get("columns", []) if df[c].nunique() > 1] or [
        c for c in grid if df[c].nunique() > 1]
    x = x or next((c for c in cols if c != y), None)
    y = y or next((c for c in cols if c != x), None)
    if x is None or y is None:
        raise ModelError("plot-sweep: need two swept columns with more than one value; "
                         "give --x and --y")
    if x == y:
        raise ModelError(f"plot-sweep: x and y are both {x!r} (x and y must differ); give "
                         "two different columns with --x and --y")
    for c in (x, y):
        if c not in df.columns:
            raise ModelError(f"plot-sweep: {c!r} is not a column; columns: {list(df.columns)}")
    sx, sy = _SCALE.get(x, 1.0), _SCALE.get(y, 1.0)
    fig, ax = plt.subplots(figsize=(8.0, 5.5), constrained_layout=True)
    contours = None  # the legend's line for the e_final contours, if any are drawn
    broken = None  # ... and the mark of members above simulation.tension_limit
    names = list(_OUTCOME_COLOURS)
    xs = np.sort(df[x].unique())
    ys = np.sort(df[y].unique())
    cells = df.drop_duplicates([x, y])
    is_grid = x in grid and y in grid and len(xs) * len(ys) == len(cells)
    base = info.get("base_name")
    of = f" of {base}" if isinstance(base, str) and base else ""
    title = f"capture corridor{of}: {len(df)} members"
    fraction_map = is_grid and len(cells) < len(df)  # several members per cell
    ix = {v: i for i, v in enumerate(xs)}
    iy = {v: i for i, v in enumerate(ys)}
    if fraction_map:  # (Monte Carlo samples, or more swept axes)
        per_cell = df.groupby([y, x])["outcome"].agg(
            captured=lambda o: float(np.mean(o == "captured")), n="size")
        frac = np.full((len(ys), len(xs)), np.nan)
        for (vy, vx), r in per_cell.iterrows():
            frac[iy[vy], ix[vx]] = r["captured"]
            ax.annotate(f"{r['captured']:.0%}", (vx * sx, vy * sy), ha="center", va="center",
                        fontsize=7)
        mesh = ax.pcolormesh(_edges(xs * sx), _edges(ys * sy), frac, cmap="RdYlGn", vmin=0.0,
                             vmax=1.0, shading="flat")
        fig.colorbar(mesh, ax=ax, label="fraction of the cell's members captured")
        n_cell = per_cell["n"]
        many = f"{n_cell.min()}" if n_cell.min() == n_cell.max() else \
            f"{n_cell.min()}-{n_cell.max()}"
        counts = ", ".join(f"{n} {(df['outcome'] == n).sum()}" for n in names
                           if (df["outcome"] == n).any())
        title = f"capture corridor{of}: {len(df)} members, {many} per cell\n({counts})"
    elif is_grid:
        code = np.full((len(ys), len(xs)), np.nan)
        e = np.full((len(ys), len(xs)), np.nan)
        for _, r in cells.iterrows():
            code[iy[r[y]], ix[r[x]]] = names.index(r["outcome"])
            if r["outcome"] in _FINAL_E:  # others keep their outcome colour only
                e[iy[r[y]], ix[r[x]]] = r["e_final"]
        ax.pcolormesh(_edges(xs * sx), _edges(ys * sy), code,
                      cmap=ListedColormap([_OUTCOME_COLOURS[n] for n in names]),
                      vmin=-0.5, vmax=len(names) - 0.5, shading="flat", alpha=0.55)
        if len(xs) > 1 and len(ys) > 1 and np.isfinite(e).sum() >= 4:
            levels, one = _levels(e)
            X, Y, E = xs * sx, ys * sy, np.ma.masked_invalid(e)
            if levels:
                cs = ax.contour(X, Y, E, levels=levels, colors="k", linewidths=0.8)
                ax.clabel(cs, fmt="e=%.3g", fontsize=8)
            if one:  # the capture boundary
                cs = ax.contour(X, Y, E, levels=[1.0], colors="k", linewidths=2.0)
                ax.clabel(cs, fmt="e=1", fontsize=9)
            if levels or one:
                contours = Line2D([], [], color="k", linewidth=0.8,
                                  label="e_final (captured,\nescaped members only)")
        gx, gy = np.meshgrid(xs * sx, ys * sy)
        ax.plot(gx.ravel(), gy.ravel(), "k.", ms=3, alpha=0.5)
        over = _over_limit(cells)
        if len(over):  # hatch the cells whose tether would have broken
            from matplotlib.patches import Rectangle

            ex, ey = _edges(xs * sx), _edges(ys * sy)
            for _, r in over.iterrows():
                i, j = ix[r[x]], iy[r[y]]
                ax.add_patch(Rectangle((ex[i], ey[j]), ex[i + 1] - ex[i], ey[j + 1] - ey[j],
                                       fill=False, hatch="///", edgecolor="0.15",
                                       linewidth=0.0))
            broken = Patch(facecolor="none", edgecolor="0.15", hatch="///",
                           label=f"peak tension above\ntension_limit ({len(over)})")
    else:
        for n in names:
            sel = df[df["outcome"] == n]
            if len(sel):
                ax.scatter(sel[x] * sx, sel[y] * sy, s=14, color=_OUTCOME_COLOURS[n], label=n)
        over = _over_limit(df)
        if len(over):
            ax.scatter(over[x] * sx, over[y] * sy, s=30, marker="x", color="0.15",
                       linewidths=0.8)
            broken = Line2D([], [], marker="x", color="0.15", linestyle="none",
                            label=f"peak tension above\ntension_limit ({len(over)})")
    ax.set_xlabel(_LABELS.get(x, x))
    ax.set_ylabel(_LABELS.get(y, y))
    # a periapsis radius axis also reads as altitude (what a designer thinks in)
    radius = info.get("planet_radius")
    right = False
    if radius and RP_PATH in (x, y):
        r_km = float(radius) * 1e-3
        to_alt = (lambda r: r - r_km, lambda h: h + r_km)
        if x == RP_PATH:
            sec = ax.secondary_xaxis("top", functions=to_alt)
            sec.set_xlabel("periapsis altitude (km)")
        else:
            sec = ax.secondary_yaxis("right", functions=to_alt)
            sec.set_ylabel("periapsis altitude (km)")
            right = True
    if not fraction_map:  # outcome colours (a fraction map has its colour bar)
        handles = [Patch(color=_OUTCOME_COLOURS[n], label=f"{n} ({(df['outcome'] == n).sum()})")
                   for n in names if (df["outcome"] == n).any()]
        _legend(ax, figure_level=right, handles=handles + [h for h in (contours, broken) if h])
    ax.set_title(title)
    fig.savefig(out, dpi=120)
    plt.close(fig)
    return fig


def _over_limit(df):
    """The members whose peak tension exceeded ``simulation.tension_limit``
    (``tension_ratio`` > 1; none in a table from before that column)."""
    if "tension_ratio" not in df.columns:
        return df.iloc[:0]
    return df[df["tension_ratio"].astype(float) > 1.0]


def _edges(v):
    v = np.asarray(v, dtype=float)
    if len(v) == 1:
        d = abs(v[0]) * 0.01 or 1.0
        return np.array([v[0] - d, v[0] + d])
    mid = 0.5 * (v[1:] + v[:-1])
    return np.concatenate([[2 * v[0] - mid[0]], mid, [2 * v[-1] - mid[-1]]])


def _levels(e):
    """Round e_final contour levels inside the data, and whether e = 1 is crossed."""
    from matplotlib.ticker import MaxNLocator

    finite = e[np.isfinite(e)]
    lo, hi = float(finite.min()), float(finite.max())
    if not hi > lo:
        return [], False
    one = lo < 1.0 < hi
    gap = (hi - lo) / 20.0
    levels = [float(v) for v in MaxNLocator(nbins=6).tick_values(lo, hi)
              if lo < v < hi and not (one and abs(v - 1.0) < gap)]
    return levels, one
