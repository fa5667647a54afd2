"""A sweep's checkpoint: finished chunks on disk, written whole, read back on resume."""

from __future__ import annotations

import json
import os
import shutil
import uuid
from collections.abc import Mapping
from pathlib import Path

from aerotether.errors import ModelError
from aerotether.model.checks import plain_value
from aerotether.studies.sweeps.plan import SweepPlan, _stored_json
from aerotether.studies.sweeps.table import _META_KEY, _write_table


class _Checkpoint:
    """``<path>`` (final) and ``<path>.parts/`` (definition + one file per chunk)."""

    def __init__(self, path, plan: SweepPlan, overwrite: bool, flown_by: str = ""):
        self.path = Path(path)
        self.parts = self.path.with_name(self.path.name + ".parts")
        self.plan = plan
        self.flown_by = flown_by  # the engine (or runner): not the sweep's identity
        self.rows: list[dict] = []
        self._lock = self._take_lock()  # before anything is cleared or read
        try:
            if overwrite:
                self._clear()
            self._open()
        except BaseException:
            self.close()
            raise

    def _take_lock(self):
        """An exclusive lock on ``<path>.lock`` for this sweep's life, so a
        second sweep on the same checkpoint is refused instead of racing the
        first (which removes the parts it is writing). POSIX only."""
        try:
            import fcntl
        except ImportError:  # pragma: no cover - Windows: no lock
            return None
        lock = self.path.with_name(self.path.name + ".lock")
        lock.parent.mkdir(parents=True, exist_ok=True)
        fh = open(lock, "a+")
        try:
            fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            fh.close()
            raise ModelError(f"checkpoint {self.path}: another sweep is running on it (it holds "
                             f"{lock.name}); wait for it to finish, or give another checkpoint "
                             "path (--out)") from None
        return fh

    def close(self) -> None:
        """Release the lock (and remove its file)."""
        fh, self._lock = getattr(self, "_lock", None), None
        if fh is not None:
            Path(fh.name).unlink(missing_ok=True)
            fh.close()

    def _clear(self):
        if self.parts.exists():
            shutil.rmtree(self.parts)
        if self.path.exists():
            self.path.unlink()

    def _mismatch(self, where: Path, other: Mapping) -> ModelError:
        mine, theirs = self.plan.definition, other.get("definition", {})
        diff = sorted(k for k in set(mine) | set(theirs) if mine.get(k) != theirs.get(k))
        what = ", ".join(diff) if diff else "the definition hash"
        return ModelError(
            f"checkpoint {where}: holds a different sweep (differs in {what}); "
            "use another checkpoint path, or overwrite=True (--overwrite) to discard it")

    def _open(self):
        import pyarrow.parquet as pq

        if self.path.exists():
            meta = pq.read_schema(self.path).metadata or {}
            stored = json.loads(meta.get(_META_KEY, b"{}"))
            if not self.plan.same_sweep(stored.get("digest")):
                raise self._mismatch(self.path, stored)
            self.rows.extend(_read_rows(self.path))
        self.parts.mkdir(parents=True, exist_ok=True)
        dfile = self.parts / "definition.json"
        before = None
        if dfile.exists():
            stored = json.loads(dfile.read_text())
            if not self.plan.same_sweep(stored.get("digest")):
                raise self._mismatch(self.parts, stored)
            before = stored.get("flown_by")
        else:
            _atomic_write_text(dfile, _stored_json(
                {"digest": self.plan.digest, "definition": self.plan.definition,
                 "flown_by": self.flown_by}))
        for f in sorted(self.parts.glob(".tmp-*")):
            f.unlink(missing_ok=True)  # a write that was cut short
        for f in sorted(self.parts.glob("part-*.parquet")):
            self.rows.extend(_read_rows(f))
        if self.rows and before and before != self.flown_by:
            from aerotether.errors import RunWarning, warn_user

            warn_user(f"checkpoint {self.parts}: resumed with {self.flown_by}; its "
                      f"{len(self.rows)} finished members were flown with {before} (the two "
                      "agree to the integration tolerance, not bit for bit)", RunWarning)

    def done_ids(self) -> set[int]:
        return {int(r["member"]) for r in self.rows}

    def append(self, rows: list[dict]) -> None:
        import pandas as pd

        if not rows:
            return
        first = min(int(r["member"]) for r in rows)
        name = f"part-{first:09d}-{uuid.uuid4().hex[:8]}.parquet"
        tmp = self.parts / f".tmp-{name}"
        pd.DataFrame(rows).to_parquet(tmp, index=False)
        _fsync(tmp)
        os.replace(tmp, self.parts / name)

    def consolidate(self, df) -> None:
        tmp = self.path.with_name(f".{self.path.name}.tmp-{uuid.uuid4().hex[:8]}")
        _write_table(df, tmp, self.plan)
        _fsync(tmp)
        os.replace(tmp, self.path)
        shutil.rmtree(self.parts, ignore_errors=True)


def _fsync(path: Path) -> None:
    with open(path, "rb") as f:
        os.fsync(f.fileno())


def _atomic_write_text(path: Path, text: str) -> None:
    tmp = path.with_name(f".tmp-{path.name}-{uuid.uuid4().hex[:8]}")
    tmp.write_text(text)
    os.replace(tmp, path)


def _read_rows(path: Path) -> list[dict]:
    import pandas as pd

    df = pd.read_parquet(path)
    return [{k: plain_value(v) for k, v in r.items()} for r in df.to_dict("records")]
