"""What every command shares: the program name, one-line usage errors,
argument types, and the handling of SIGTERM and of aerotether's warnings."""

from __future__ import annotations

import argparse
import contextlib
import sys
import warnings

PROG = "aerotether"


class UsageError(Exception):
    """A user mistake the CLI reports in one line (exit code 2)."""


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (usage is one ``--help`` away)."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _positive_int(text: str) -> int:
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"{v}; give a whole number >= 1")
    return v


def _positive_float(text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not (v > 0 and v < float("inf")):
        raise argparse.ArgumentTypeError(f"{v}; give a force > 0 in N")
    return v


def _one_line(exc: BaseException) -> str:
    text = str(exc) or type(exc).__name__
    parts = [s.strip() for s in text.splitlines() if s.strip()]
    return "; ".join(parts)


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where Ctrl-C's KeyboardInterrupt would be, so that a
    stopped command cleans up as after Ctrl-C: a run saves what it flew, a
    sweep stops its worker processes and keeps its finished members."""


def _by_sigterm(exc: BaseException) -> bool:
    """Whether a KeyboardInterrupt came from SIGTERM: a :class:`Terminated`,
    or one raised while handling it (a run's RunInterrupted)."""
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, Terminated):
            return True
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return False


@contextlib.contextmanager
def _sigterm_as_interrupt():
    """SIGTERM raises :class:`Terminated` while the command runs (main
    thread only: elsewhere the handler cannot be set)."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def stop(signum, frame):
        raise Terminated()

    previous = signal.signal(signal.SIGTERM, stop)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


@contextlib.contextmanager
def _warnings_as_lines():
    """aerotether's warnings (PlausibilityWarning: a unit mix-up, usually;
    RunWarning: a setting that will not do what it seems to) as
    ``aerotether: warning: ...`` lines on stderr, once each."""
    from aerotether.errors import PlausibilityWarning, RunWarning

    seen = set()
    previous = warnings.showwarning

    def show(message, category, filename, lineno, file=None, line=None):
        if issubclass(category, (PlausibilityWarning, RunWarning)):
            text = str(message)
            if text not in seen:
                seen.add(text)
                print(f"{PROG}: warning: {text}", file=sys.stderr)
        else:
            previous(message, category, filename, lineno, file, line)

    with warnings.catch_warnings():
        warnings.simplefilter("always", PlausibilityWarning)
        warnings.simplefilter("always", RunWarning)
        warnings.showwarning = show
        yield
