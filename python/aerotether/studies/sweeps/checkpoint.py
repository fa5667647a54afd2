"""A sweep's checkpoint: finished chunks on disk, written whole, checked and read back on resume."""

from __future__ import annotations

import json
import os
import shutil
import uuid
from collections.abc import Mapping
from pathlib import Path

from aerotether.errors import ModelError
from aerotether.model.checks import plain_value
from aerotether.model.files import fsync_dir
from aerotether.studies.sweeps.plan import SweepPlan, _stored_json
from aerotether.studies.sweeps.table import _META_KEY, _content_sha, _write_table

#: The parquet schema-metadata key of a part's identity: the sweep's digest,
#: the member ids it holds and the SHA-256 of its content.
_PART_KEY = b"aerotether.part"


class _Checkpoint:
    """``<path>`` (final) and ``<path>.parts/`` (definition + one file per chunk).

    Every file is written to a temporary name in the same folder, fsynced and
    renamed over its place (``os.replace``), so a kill leaves either the old
    file or the new one, whole. Each part carries its identity in its
    metadata (the sweep's digest, its member ids, the SHA-256 of its
    content); on resume a part that is unreadable, truncated, of another
    sweep, edited or holding member ids outside the sweep is reported by
    name (RunWarning), set aside as ``damaged-<name>`` and its members are
    flown again; so is an unreadable final table or ``definition.json``.
    Nothing on disk is trusted without an identity (a part of aerotether <=
    0.1, which has none of its own, on the word of an intact definition.json
    of this sweep), and none of it is fatal (a whole, valid file of a
    *different* sweep is still refused, to keep it).
    """

    def __init__(self, path, plan: SweepPlan, overwrite: bool, flown_by: str = ""):
        self.path = Path(path)
        self.parts = self.path.with_name(self.path.name + ".parts")
        self.plan = plan
        self.flown_by = flown_by  # the engine (or runner): not the sweep's identity
        self.rows: list[dict] = []
        try:
            self._lock = self._take_lock()  # before anything is cleared or read
        except OSError as exc:
            raise _unwritable(self.path, exc) from None
        try:
            if overwrite:
                self._clear()
            self._open()
            self.saved = self.done_ids()  # members on disk, whole (append adds to it)
        except OSError as exc:
            self.close()
            raise _unwritable(self.path, exc) from None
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
        # the lock is the kernel's (flock ends with its process), so a file
        # left by a killed sweep is stale once we hold it: say so, and write
        # our own pid in its place
        fh.seek(0)
        before = fh.read().strip()
        if before and before != str(os.getpid()):
            from aerotether.errors import RunWarning, warn_user

            alive = _pid_alive(int(before)) if before.isdigit() else False
            who = f"pid {before}" + ("" if alive else ", no longer running")
            warn_user(f"checkpoint {self.path}: cleared the stale lock {lock.name} left by a "
                      f"sweep that was killed ({who}); resuming", RunWarning)
        fh.seek(0)
        fh.truncate()
        fh.write(str(os.getpid()))
        fh.flush()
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
        if self.path.exists():
            self._open_table()
        self.parts.mkdir(parents=True, exist_ok=True)
        dfile = self.parts / "definition.json"
        before = None
        stored = None
        if dfile.exists():
            try:
                stored = json.loads(dfile.read_text(encoding="utf-8"))
                if not isinstance(stored, dict):
                    raise ValueError("not a JSON object")
            except (ValueError, UnicodeDecodeError) as exc:
                self._report(dfile, f"unreadable ({type(exc).__name__}); written again (each "
                             "part is checked against its own identity)")
                stored = None
        # parts of aerotether <= 0.1 carry no identity of their own: they are
        # this sweep's only on the word of an intact definition.json
        self._legacy_ok = stored is not None
        if stored is not None:
            if not self.plan.same_sweep(stored.get("digest")):
                raise self._mismatch(self.parts, stored)
            before = stored.get("flown_by")
        else:
            _atomic_write_text(dfile, _stored_json(
                {"digest": self.plan.digest, "definition": self.plan.definition,
                 "flown_by": self.flown_by}))
        for f in sorted(self.parts.glob(".tmp-*")):
            f.unlink(missing_ok=True)  # a write that was cut short
        seen = {int(r["member"]) for r in self.rows}
        for f in sorted(self.parts.glob("part-*.parquet")):
            rows, why = self._read_part(f)
            if why is not None:
                self._set_aside(f, why)
                continue
            self.rows.extend(r for r in rows if int(r["member"]) not in seen)
            seen.update(int(r["member"]) for r in rows)
        if self.rows and before and before != self.flown_by:
            from aerotether.errors import RunWarning, warn_user

            warn_user(f"checkpoint {self.parts}: resumed with {self.flown_by}; its "
                      f"{len(self.rows)} finished members were flown with {before} (the two "
                      "agree to the integration tolerance, not bit for bit)", RunWarning)

    def _open_table(self):
        """The rows of a final table of this sweep at ``path``; a damaged one
        is set aside (its members are flown again), one of another sweep
        refused."""
        import pyarrow as pa
        import pyarrow.parquet as pq

        try:
            table = pq.read_table(self.path)
            stored = json.loads((table.schema.metadata or {}).get(_META_KEY, b"{}"))
            if not isinstance(stored, dict):
                raise ValueError("its sweep metadata is not a JSON object")
        except (pa.ArrowException, OSError, ValueError) as exc:
            self._set_aside(self.path, f"unreadable ({type(exc).__name__}: {exc})")
            return
        if not self.plan.same_sweep(stored.get("digest")):
            raise self._mismatch(self.path, stored)
        why = None
        if "sha256" in stored and _content_sha(table) != stored["sha256"]:
            why = "its content does not match its checksum (damaged or edited)"
        rows = _table_rows(table)
        why = why or self._bad_rows(rows, None)
        if why is not None:
            self._set_aside(self.path, why)
            return
        self.rows.extend(rows)

    def _read_part(self, f: Path):
        """(rows, None) of a part that is whole and this sweep's, or (None, why not)."""
        import pyarrow as pa
        import pyarrow.parquet as pq

        try:
            table = pq.read_table(f)
        except (pa.ArrowException, OSError) as exc:
            return None, f"unreadable or truncated ({type(exc).__name__})"
        raw = (table.schema.metadata or {}).get(_PART_KEY)
        if raw is None:  # a part of aerotether <= 0.1
            if not self._legacy_ok:
                return None, ("it carries no identity (written by aerotether <= 0.1) and no "
                              "intact definition.json vouches for it")
            rows = _table_rows(table)
            return (None, why) if (why := self._bad_rows(rows, None)) else (rows, None)
        try:
            ident = json.loads(raw)
            members = [int(m) for m in ident["members"]]
        except (ValueError, TypeError, KeyError):
            return None, "its identity is unreadable"
        if not self.plan.same_sweep(ident.get("digest")):
            return None, "it belongs to another sweep (its digest differs)"
        if _content_sha(table) != ident.get("sha256"):
            return None, "its content does not match its checksum (damaged or edited)"
        rows = _table_rows(table)
        return (None, why) if (why := self._bad_rows(rows, members)) else (rows, None)

    def _bad_rows(self, rows: list[dict], members) -> str | None:
        """Why rows cannot be this sweep's (None if they can): missing
        columns, member ids outside the sweep or not those the part names."""
        need = ["member", "outcome", *self.plan.columns]
        for r in rows[:1]:
            missing = [c for c in need if c not in r]
            if missing:
                return f"it lacks the column(s) {', '.join(missing)}"
        try:
            ids = [int(r["member"]) for r in rows]
        except (TypeError, ValueError):
            return "its member ids are not whole numbers"
        out = [i for i in ids if not 0 <= i < len(self.plan)]
        if out:
            return (f"it holds member id(s) {', '.join(map(str, out[:5]))} outside this sweep "
                    f"(0 to {len(self.plan) - 1})")
        if members is not None and sorted(ids) != sorted(members):
            return "its rows are not the members its identity names"
        return None

    def _report(self, what: Path, why: str) -> None:
        from aerotether.errors import RunWarning, warn_user

        warn_user(f"checkpoint {what}: {why}", RunWarning)

    def _set_aside(self, f: Path, why: str) -> None:
        """Report a damaged file by name and move it out of the way (kept
        as ``damaged-<name>`` until the sweep consolidates)."""
        aside = f.with_name(f"damaged-{f.name}")
        try:
            os.replace(f, aside)
            where = f"; set aside as {aside.name}"
        except OSError:
            where = ""
        self._report(f, f"{why}; its members are flown again{where}")

    def done_ids(self) -> set[int]:
        return {int(r["member"]) for r in self.rows}

    def append(self, rows: list[dict]) -> None:
        import pandas as pd
        import pyarrow as pa
        import pyarrow.parquet as pq

        rows = [r for r in rows if int(r["member"]) not in self.saved]  # (an interrupted
        if not rows:  # driver may hand a row on twice)
            return
        ids = sorted(int(r["member"]) for r in rows)
        name = f"part-{ids[0]:09d}-{uuid.uuid4().hex[:8]}.parquet"
        tmp = self.parts / f".tmp-{name}"
        table = pa.Table.from_pandas(pd.DataFrame(rows), preserve_index=False)
        meta = dict(table.schema.metadata or {})
        meta[_PART_KEY] = json.dumps({"digest": self.plan.digest, "members": ids,
                                      "sha256": _content_sha(table)}).encode()
        pq.write_table(table.replace_schema_metadata(meta), tmp)
        _fsync(tmp)
        os.replace(tmp, self.parts / name)
        self.saved.update(ids)
        fsync_dir(self.parts)

    def consolidate(self, df) -> None:
        tmp = self.path.with_name(f".{self.path.name}.tmp-{uuid.uuid4().hex[:8]}")
        _write_table(df, tmp, self.plan)
        _fsync(tmp)
        os.replace(tmp, self.path)
        fsync_dir(self.path.parent)
        shutil.rmtree(self.parts, ignore_errors=True)


def _fsync(path: Path) -> None:
    with open(path, "rb") as f:
        os.fsync(f.fileno())


def _atomic_write_text(path: Path, text: str) -> None:
    tmp = path.with_name(f".tmp-{path.name}-{uuid.uuid4().hex[:8]}")
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(text)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def _table_rows(table) -> list[dict]:
    df = table.to_pandas()
    return [{k: plain_value(v) for k, v in r.items()} for r in df.to_dict("records")]


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError, ValueError):
        return pid > 0
    return True


def _unwritable(path: Path, exc: OSError) -> ModelError:
    return ModelError(f"checkpoint {path}: cannot write there ({exc.strerror or exc}); give a "
                      "path in a writable folder (--out)")
