"""A sweep's table: rows to a DataFrame with its attrs, the parquet file, and the xarray view."""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from aerotether.analysis.outcome import METRICS, UNITS
from aerotether.errors import ModelError
from aerotether.scenarios.paths import axis_units
from aerotether.studies.sweeps.plan import SweepPlan, _stored_json

__all__ = ["load_sweep", "sweep_dataset"]

#: The parquet schema-metadata key of a sweep table's definition.
_META_KEY = b"aerotether.sweep"


def _content_sha(table) -> str:
    """SHA-256 of a pyarrow table's columns (names, order and values; not
    its metadata): what a sweep file carries to prove it is whole and
    unedited. Parquet keeps the arrow types, so the table read back hashes
    the same."""
    import hashlib

    return hashlib.sha256(_stored_json(table.to_pydict()).encode()).hexdigest()


def _write_table(df, path: Path, plan: SweepPlan) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.Table.from_pandas(df, preserve_index=False)
    meta = dict(table.schema.metadata or {})
    meta[_META_KEY] = _stored_json({"digest": plan.digest, "definition": plan.definition,
                                    "grid": plan.grid, "columns": list(plan.columns),
                                    "base_name": _base_name(plan),
                                    "sha256": _content_sha(table)}).encode()
    pq.write_table(table.replace_schema_metadata(meta), path)


def _table(rows: Iterable[dict], plan: SweepPlan):
    import pandas as pd

    by_id: dict[int, dict] = {}
    for r in rows:
        by_id.setdefault(int(r["member"]), r)  # first finished copy wins
    recs = [by_id[k] for k in sorted(by_id)]
    fixed = ["member", *plan.columns, "outcome", "message", *METRICS]
    seen = dict.fromkeys(fixed)  # ordered: the fixed columns, then a runner's extras
    for r in recs:
        seen.update(dict.fromkeys(r))
    extra = [c for c in seen if c not in {*fixed, "run_time"}]
    # built column by column with the dtypes set here (10x faster than
    # pandas inferring them from the row dicts: the table is built after the
    # last flight, while the other cores wait)
    cols: dict[str, Any] = {}
    for c in (*fixed, *extra, "run_time"):
        vals = [r.get(c, math.nan) for r in recs]
        if c == "member":
            cols[c] = np.array(vals, dtype=np.int64)
        elif c in METRICS or c == "run_time":
            cols[c] = np.array(vals, dtype=np.float64)
        elif c in ("outcome", "message"):
            cols[c] = np.array(["" if v is None or v is math.nan else str(v) for v in vals],
                               dtype=object)
        else:
            cols[c] = vals
    df = pd.DataFrame(cols)
    df.attrs["units"] = {**dict(UNITS), **{c: axis_units(c) for c in plan.columns}}
    df.attrs["sweep"] = _sweep_attrs(plan.digest, plan.grid, plan.columns, plan.definition,
                                     _base_name(plan))
    return df


def _sweep_attrs(digest, grid, columns, definition: Mapping, base_name) -> dict:
    """``df.attrs["sweep"]`` of a sweep table, from its definition: the same
    keys for a table just computed and one read back by :func:`load_sweep`."""
    return {"digest": digest, "grid": grid, "columns": list(columns),
            "seed": definition.get("seed"), "n_samples": definition.get("n_samples"),
            "samples": definition.get("samples", {}),
            "planet_radius": _planet_radius(definition), "base_name": base_name}


def _base_name(plan: SweepPlan) -> str | None:
    """The base scenario's name, for titles (not part of the sweep's identity:
    renaming a scenario file does not change what its members fly)."""
    name = plan.base.get("name")
    return name if isinstance(name, str) else None


def _planet_radius(definition: Mapping) -> float | None:
    """The base scenario's planet radius (m), for altitudes on a corridor map."""
    try:
        return float(definition["base"]["params"]["planet"]["radius"])
    except (KeyError, TypeError, ValueError):
        return None


def _need_data_extra(what: str, parquet: bool) -> None:
    """pandas (and pyarrow for parquet files) or an ImportError that says
    which extra to install, before any work is done."""
    names = ("pandas", "pyarrow") if parquet else ("pandas",)
    for name in names:
        try:
            __import__(name)
        except ImportError as exc:
            raise ImportError(f"{what} needs {' and '.join(names)}: pip install "
                              "'aerotether[data]'") from exc


def load_sweep(path):
    """Read a consolidated sweep parquet file, restoring ``df.attrs["sweep"]``."""
    _need_data_extra("reading a sweep file", parquet=True)
    import pandas as pd
    import pyarrow as pa
    import pyarrow.parquet as pq

    path = Path(path)
    if not path.is_file():
        from aerotether.errors import ModelFileNotFound

        raise ModelFileNotFound(f"{path}: no such file; give the .parquet table written by "
                                "aerotether.sweep (checkpoint=) or `aerotether sweep --out`")
    try:
        df = pd.read_parquet(path)
    except (pa.ArrowException, OSError) as exc:
        raise ModelError(f"{path}: not a parquet file written by aerotether sweep "
                         f"({type(exc).__name__}: {exc})") from exc
    meta = pq.read_schema(path).metadata or {}
    stored = json.loads(meta.get(_META_KEY, b"{}"))
    if stored:
        d = stored.get("definition", {})
        cols = stored.get("columns", [])
        # files before 2026-12-14 stored the keys sorted: back in the sweep's order
        # (for samples, the order of the draws), which "columns" keeps
        def in_order(table):
            return {**{c: table[c] for c in cols if c in table}, **table}

        df.attrs["sweep"] = _sweep_attrs(
            stored.get("digest"), in_order(stored.get("grid", {})), cols,
            {**d, "samples": in_order(d.get("samples", {}))}, stored.get("base_name"))
    return df


def sweep_dataset(df, grid: Mapping[str, Sequence] | None = None):
    """A grid sweep's table as an ``xarray.Dataset`` over the grid axes.

    Axes come from ``df.attrs["sweep"]["grid"]`` (set by :func:`sweep` and
    :func:`load_sweep`) unless ``grid`` gives them.  Every other column
    becomes a data variable (``outcome``/``message`` as strings).  A Monte
    Carlo sweep over a grid also gets a ``sample`` dimension.
    """

    info = df.attrs.get("sweep", {})
    axes = dict(grid if grid is not None else info.get("grid") or {})
    if not axes:
        raise ModelError("sweep_dataset: this table has no grid axes (a Monte Carlo sweep); "
                         "give grid= or use the DataFrame")
    frame = df.copy()
    dims = list(axes)
    n_s = info.get("n_samples")
    if n_s and len(frame):
        frame["sample"] = frame["member"] % int(n_s)
        dims.append("sample")
    ds = frame.set_index(dims).to_xarray()
    for p, vals in axes.items():
        if len(ds[p]) != len(vals):
            ds = ds.reindex({p: vals})
    units = dict(df.attrs.get("units") or {})  # as the table's columns have them
    units.update({p: u for p in axes if (u := axis_units(p))})
    for name, unit in units.items():
        if name in ds.variables:
            ds[name].attrs["units"] = unit
    return ds.transpose(*dims)
