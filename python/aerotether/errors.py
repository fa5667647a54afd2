"""Exceptions raised by aerotether.

Every problem with user input — a parameter dictionary, a TOML file, a state
vector handed to ``rhs`` — is a :class:`ModelError`, a ``ValueError``
subclass whose message names the offending field and says how to fix it.
The Rust core raises this same class (it imports it from here).
"""

from __future__ import annotations

__all__ = ["ModelError", "ModelFileNotFound", "IntegrationError", "RunInterrupted",
           "TargetingError", "PlausibilityWarning"]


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
