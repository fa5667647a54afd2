"""Flight: :func:`simulate` (one front, two engines: scipy on the Rust rhs
and the Rust-native DOP853), the built-in and user events, batches of
scenarios on all cores, and the :class:`Trajectory` a run returns."""

from aerotether.flight.simulation import simulate, simulate_batch, simulate_scenarios
from aerotether.flight.trajectory import Trajectory

__all__ = ["simulate", "simulate_batch", "simulate_scenarios", "Trajectory"]
