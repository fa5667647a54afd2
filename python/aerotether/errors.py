"""Exceptions raised by aerotether.

Every problem with user input — a parameter dictionary, a TOML file, a state
vector handed to ``rhs`` — is a :class:`ModelError`, a ``ValueError``
subclass whose message names the offending field and says how to fix it.
The Rust core raises this same class (it imports it from here).
"""

from __future__ import annotations

__all__ = ["ModelError", "ModelFileNotFound", "IntegrationError", "RunInterrupted",
           "TargetingError", "PlausibilityWarning", "RunWarning"]


class ModelError(ValueError):
    """Bad parameters or a bad state: the message names the field."""


class ModelFileNotFound(ModelError, FileNotFoundError):
    """A scenario or parameter file that does not exist (both a ModelError
    and a FileNotFoundError, so either ``except`` catches it)."""


class IntegrationError(RuntimeError):
    """An integration stopped early. ``.trajectory`` holds what was computed."""

    def __init__(self, message: str, trajectory=None):
        super().__init__(message)
        self.trajectory = trajectory


class RunInterrupted(KeyboardInterrupt):
    """Ctrl-C stopped a run. ``.trajectory`` holds what was computed up to
    there; a KeyboardInterrupt, so whatever stops on one still does."""

    def __init__(self, message: str, trajectory=None):
        super().__init__(message)
        self.trajectory = trajectory


class TargetingError(ValueError):
    """A targeting problem has no solution in the bracket that was given."""


class PlausibilityWarning(UserWarning):
    """Valid parameters no real planet, atmosphere or body has (a unit
    mix-up, usually): the run goes ahead, the message names the field."""


class RunWarning(UserWarning):
    """A run's setting that will not do what it seems to (e.g. a
    tension_limit already exceeded at the start): the run goes ahead."""


def warn_plausibility(message: str) -> None:
    """Issue a PlausibilityWarning attributed to the first caller outside
    the aerotether package (the user's line, not the library's)."""
    warn_user(message, PlausibilityWarning)


def warn_user(message: str, category: type[Warning] = UserWarning) -> None:
    """``warnings.warn`` attributed to the first caller outside the
    aerotether package (the user's line, not the library's)."""
    import os
    import sys
    import warnings

    here = os.path.dirname(os.path.abspath(__file__))
    level, frame = 2, sys._getframe(1)  # stacklevel 2: the caller of this function

    def inside(code) -> bool:  # aerotether's own code, or a dataclass's generated __init__
        return os.path.abspath(code.co_filename).startswith(here) or (
            code.co_filename == "<string>" and code.co_name == "__init__")

    while frame is not None and inside(frame.f_code):
        frame, level = frame.f_back, level + 1
    warnings.warn(message, category, stacklevel=level)
