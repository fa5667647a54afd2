"""Studies built from many flights of a scenario: targeting one parameter
to a final orbit, calibration, and grid / Monte Carlo sweeps."""
