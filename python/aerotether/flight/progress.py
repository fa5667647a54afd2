"""Progress over a count of members (sweeps, batches): a tqdm bar when tqdm is
installed (the ``progress`` extra), else one stderr line at most every 2 s."""

from __future__ import annotations

import sys
import time

__all__ = ["MemberProgress"]


class MemberProgress:
    """tqdm when installed, else one stderr line at most every 2 s."""

    def __init__(self, total: int, done: int, enabled: bool, desc: str = "sweep"):
        self.total, self.done, self.enabled, self.desc = total, done, enabled, desc
        self._bar = None
        self._t0 = time.monotonic()
        self._last = 0.0
        self._start_done = done
        if not enabled:
            return
        try:
            from tqdm.auto import tqdm
        except ImportError:
            self._line()
            return
        class _Bar(tqdm):
            monitor_interval = 0  # no monitor thread: worker processes may be forked

        self._bar = _Bar(total=total, initial=done, desc=desc, unit="member",
                         dynamic_ncols=True)

    def _line(self, final=False):
        dt = time.monotonic() - self._t0
        rate = (self.done - self._start_done) / dt if dt > 0 else 0.0
        print(f"{self.desc}: {self.done}/{self.total} members ({rate:.2f}/s)",
              file=sys.stderr, flush=True, end="\n" if final else "\r")

    def update(self, n: int) -> None:
        self.done += n
        if not self.enabled:
            return
        if self._bar is not None:
            self._bar.update(n)
        elif time.monotonic() - self._last > 2.0 or self.done == self.total:
            self._last = time.monotonic()
            self._line()

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
        elif self.enabled:
            self._line(final=True)
