"""The house style of every figure: colours, the lazy matplotlib import
(Agg without a display), figure, axis, legend and limit helpers."""

from __future__ import annotations

import math
import os
import sys

PROBE_COLOUR = "#c0392b"


ORBITER_COLOUR = "#1f5fa8"


LIMIT_COLOUR = "#333333"


_FIGSIZE = (8.5, 4.2)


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
