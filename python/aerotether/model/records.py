"""Named results: dataclasses whose fields carry units, and that read as dicts too.

Every quantity the analysis returns (elements, altitudes, attitudes, loads,
extremes) is a :class:`Record`: a dataclass with one documented field per
quantity (``alt.probe``), its units in ``UNITS`` and in the class
docstring.  A record also reads as the dict it replaced (``alt["probe"]``,
``alt.keys()``, ``dict(alt)``, ``for name in alt``), so code written for
those dicts keeps working.  ``repr`` is one line (names, shapes, units);
``_repr_html_`` is a table of each field's units, shape and range, for
Jupyter.
"""

from __future__ import annotations

import difflib
from dataclasses import fields
from typing import Any, ClassVar

import numpy as np

__all__ = ["Record", "describe", "html_table"]


def describe(value: Any) -> str:
    """A short text for a value: a number, or an array's shape and range."""
    if isinstance(value, tuple) and hasattr(value, "_fields"):  # a named tuple
        return "(" + ", ".join(f"{k}={describe(v)}" for k, v in zip(value._fields, value)) + ")"
    arr = np.asarray(value) if not isinstance(value, str) else None
    if arr is None or arr.dtype == object:
        return repr(value)
    if arr.ndim == 0:
        return f"{float(arr):.6g}" if arr.dtype.kind in "fiu" else repr(value)
    shape = str(arr.shape).replace(" ", "")
    if arr.size and arr.dtype.kind in "fiu":
        finite = arr[np.isfinite(arr)]
        if finite.size:
            return f"{shape} {finite.min():.4g} .. {finite.max():.4g}"
    return shape


def html_table(title: str, rows: list[tuple[str, str, str]],
               head: tuple[str, str, str] = ("name", "value", "units")) -> str:
    """A small HTML table: a caption and (name, value, units) rows."""
    from html import escape

    cells = "".join(f"<tr><td style='text-align:left'><code>{escape(a)}</code></td>"
                    f"<td style='text-align:left'>{escape(b)}</td>"
                    f"<td style='text-align:left'>{escape(c)}</td></tr>" for a, b, c in rows)
    th = "".join(f"<th style='text-align:left'>{escape(h)}</th>" for h in head)
    return (f"<table><caption style='text-align:left'><b>{escape(title)}</b></caption>"
            f"<thead><tr>{th}</tr></thead><tbody>{cells}</tbody></table>")


class Record:
    """The mixin of every named result (module doc).  Subclasses are
    dataclasses that set ``UNITS = {field: units}``."""

    UNITS: ClassVar[dict[str, str]] = {}

    # -- the dict it replaced ----------------------------------------------
    def keys(self) -> list[str]:
        """The names of the fields present, in order: a field left None is
        absent (a chain with a free end has no such body)."""
        return [f.name for f in fields(self) if getattr(self, f.name) is not None]

    def values(self) -> list:
        return [getattr(self, k) for k in self.keys()]

    def items(self) -> list[tuple[str, Any]]:
        return [(k, getattr(self, k)) for k in self.keys()]

    def __getitem__(self, key: str):
        if isinstance(key, str) and key in self.keys():
            return getattr(self, key)
        close = difflib.get_close_matches(str(key), self.keys(), n=1)
        hint = f"; did you mean {close[0]!r}?" if close else f"; fields: {', '.join(self.keys())}"
        raise KeyError(f"{type(self).__name__} has no field {key!r}{hint}")

    def __iter__(self):
        return iter(self.keys())

    def __len__(self) -> int:
        return len(self.keys())

    def __contains__(self, key) -> bool:
        return key in self.keys()

    def get(self, key: str, default=None):
        return getattr(self, key) if key in self.keys() else default

    def as_dict(self) -> dict:
        """The fields by name, as a plain dict."""
        return dict(self.items())

    # -- display -------------------------------------------------------------
    def units_of(self, key: str) -> str:
        """The units of one field ("" if it has none)."""
        return self.UNITS.get(key, "")

    def __repr__(self) -> str:
        parts = []
        for k, v in self.items():
            u = self.units_of(k)
            parts.append(f"{k}={describe(v)}" + (f" {u}" if u and u != "1" else ""))
        return f"{type(self).__name__}({', '.join(parts)})"

    def _repr_html_(self) -> str:
        rows = [(k, describe(v), self.units_of(k)) for k, v in self.items()]
        doc = (type(self).__doc__ or "").strip().splitlines()
        return html_table(f"{type(self).__name__}: {doc[0] if doc else ''}", rows)
