"""The ``aerotether`` command line: run, show-scenario, plot, target, sweep,
plot-sweep.  :func:`main` is the console entry point."""

from aerotether.faces.cli.app import main

__all__ = ["main"]
