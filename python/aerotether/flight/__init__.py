"""Flight: :func:`simulate` (one front, two engines: scipy on the Rust rhs
and the Rust-native DOP853), the built-in and user events, batches of
scenarios on all cores, and the :class:`Trajectory` a run returns."""

from aerotether.flight.batch import simulate_batch, simulate_scenarios
from aerotether.flight.events import atmosphere_top
from aerotether.flight.options import DEFAULT_MAX_STEPS, METHODS, default_atol, default_max_steps
from aerotether.flight.simulation import simulate
from aerotether.flight.trajectory import Trajectory

__all__ = ["DEFAULT_MAX_STEPS", "METHODS", "Trajectory", "atmosphere_top", "default_atol",
           "default_max_steps", "simulate", "simulate_batch", "simulate_scenarios"]
