"""Progress bars: simulated time of one run, members done of a sweep or batch (stderr).

Each is a tqdm bar when tqdm is installed (the ``progress`` extra), else a
plain stderr line."""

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


class _Progress:
    """Simulated time done of t_span: a tqdm bar, or without tqdm a stderr
    line (rewritten in place on a terminal; in 10 % steps, one line each,
    into a file or pipe).  A run that ends at a terminal event (atmosphere
    exit, impact: the pass is over) is complete: :meth:`finished` fills the
    bar to 100 % and the closing line names the event.  A run that stops
    otherwise (a failed step, Ctrl-C) keeps the bar where it stopped and
    says that it stopped before t_end."""

    def __init__(self, enabled, t0, t1):
        self.bar, self.t0, self.span, self.last = None, t0, abs(t1 - t0) or 1.0, -1
        self.t1, self.t, self.enabled = t1, t0, enabled
        self.ended_by = None  # the terminal event's message, once finished() says so
        if not enabled:
            return
        self.tty = bool(getattr(sys.stderr, "isatty", lambda: False)())
        try:
            from tqdm.auto import tqdm
            self.bar = tqdm(
                total=self.span, desc="simulate", leave=True,
                bar_format="{desc}: {percentage:3.0f}%|{bar}| t = {n:.1f} of {total:.1f} s "
                           "[{elapsed} elapsed]",
            )
            self.pos = 0.0
        except ImportError:
            self.bar = None

    def update(self, t):
        if not self.enabled:
            return
        self.t = t
        done = min(abs(t - self.t0), self.span)
        if self.bar is not None:
            self.bar.update(done - self.pos)
            self.pos = done
        else:
            pct = int(100 * done / self.span)
            if not self.tty:
                pct -= pct % 10
            if pct != self.last:
                self.last = pct
                sys.stderr.write(f"{chr(13) if self.tty else ''}simulate: t = {t:.6g} s "
                                 f"({pct:3d}%){'' if self.tty else chr(10)}")
                sys.stderr.flush()

    def finished(self, status: int, message: str) -> None:
        """The run returned: ``status`` 1 (a terminal event ended it) marks
        the run complete, whatever t it reached."""
        if status == 1:
            self.ended_by = message or "a terminal event"

    def close(self):
        if not self.enabled:
            return
        early = abs(self.t - self.t0) < self.span * (1 - 1e-9)
        done = abs(self.t - self.t0)
        if self.bar is not None:
            if early and self.ended_by is not None and done > 0:
                self.bar.total = done  # complete: 100 % of the time this run needed
                self.bar.update(done - self.pos)
                self.bar.refresh()
            self.bar.close()
            if early:
                sys.stderr.write(f"simulate: {self._closing_words()}\n")
        else:
            end = f", {self._closing_words(line=True)}" if early else ""
            sys.stderr.write(f"{chr(13) if self.tty else ''}simulate: t = {self.t:.6g} s"
                             f"{' (100%)' if early and self.ended_by else ''}"
                             f"{end}{' ' * 8 if self.tty else ''}\n")
        sys.stderr.flush()

    def _closing_words(self, line: bool = False) -> str:
        where = "" if line else f" at t = {self.t:.6g} s"
        if self.ended_by is not None:
            return f"done{where}, before t_end = {self.t1:.6g} s: {self.ended_by}"
        return f"stopped{where} before t_end = {self.t1:.6g} s"
