"""aerotether: elastic aerobraking tethers.

The 3-D hinged-rod model of Biswell, Puig-Suari, Longuski and Tragesser
(J. Guidance, Control, and Dynamics, 1998): a chain of rigid rods joined by
spring-dampers between a rigid-body probe and orbiter, inverse-square
gravity, drag in a rotating exponential atmosphere.  SI units throughout.

Quick start::

    import aerotether as at
    sc = at.scenarios.mars_aerocapture()      # the paper's example
    traj = sc.run(progress=True)               # a Trajectory
    print(traj.analysis.elements.e[-1])        # final eccentricity
"""

from typing import TYPE_CHECKING

#: Where each public name lives.  ``import aerotether`` loads none of them
#: (nor numpy, scipy or the extension): each is imported on first use, so
#: that the command line's ``--help`` and a script's import are quick.
_EXPORTS = {
    "ModelError": "aerotether.errors",
    "IntegrationError": "aerotether.errors",
    "TargetingError": "aerotether.errors",
    "System": "aerotether.model.system",
    "validate": "aerotether.model.schema",
    "uniform_tether": "aerotether.model.uniform",
    "load_toml": "aerotether.model.tomlio",
    "Orbit": "aerotether.geometry.orbits",
    "initial_state": "aerotether.geometry.initial",
    "cartesian": "aerotether.geometry.initial",
    "simulate": "aerotether.flight.simulation",
    "Trajectory": "aerotether.flight.trajectory",
    "Scenario": "aerotether.scenarios.scenario",
    "mars_aerocapture": "aerotether.scenarios.presets",
    "target": "aerotether.studies.targeting",
    "calibrate_density": "aerotether.studies.calibration",
    "sweep": "aerotether.studies.sweeps",
    "sweep_dataset": "aerotether.studies.sweeps",
    "load_sweep": "aerotether.studies.sweeps",
}

if TYPE_CHECKING:  # what type checkers and editors see: the same names, eagerly
    from aerotether import _core, scenarios
    from aerotether.errors import IntegrationError, ModelError, TargetingError
    from aerotether.flight.simulation import simulate
    from aerotether.flight.trajectory import Trajectory
    from aerotether.geometry.initial import cartesian, initial_state
    from aerotether.geometry.orbits import Orbit
    from aerotether.model.schema import validate
    from aerotether.model.tomlio import load_toml
    from aerotether.model.uniform import uniform_tether
    from aerotether.model.system import System
    from aerotether.scenarios.presets import mars_aerocapture
    from aerotether.scenarios.scenario import Scenario
    from aerotether.studies.calibration import calibrate_density
    from aerotether.studies.sweeps import load_sweep, sweep, sweep_dataset
    from aerotether.studies.targeting import target

__all__ = [
    "ModelError",
    "IntegrationError",
    "TargetingError",
    "System",
    "validate",
    "uniform_tether",
    "load_toml",
    "Orbit",
    "initial_state",
    "cartesian",
    "simulate",
    "Trajectory",
    "Scenario",
    "mars_aerocapture",
    "scenarios",
    "target",
    "calibrate_density",
    "sweep",
    "sweep_dataset",
    "load_sweep",
]
#: Modules read as attributes of the package on first use, so that
#: ``aerotether.reference.System`` works after ``import aerotether`` alone (the
#: numpy reference is not loaded until then).  The flat names on the right of
#: the first block are the layers' own modules; the second block keeps the
#: module names of aerotether 0.1 (``aerotether.simulation.simulate_batch``,
#: ``aerotether.sweeps.measure``, ...) reading the same objects.
_LAZY_MODULES = {
    "analysis": "aerotether.analysis",
    "errors": "aerotether.errors",
    "flight": "aerotether.flight",
    "geometry": "aerotether.geometry",
    "model": "aerotether.model",
    "reference": "aerotether.reference",
    "studies": "aerotether.studies",
    "faces": "aerotether.faces",
    # aerotether 0.1 module names
    "initial": "aerotether.geometry.initial",
    "kinematics": "aerotether.geometry.kinematics",
    "orbits": "aerotether.geometry.orbits",
    "params": "aerotether.model",
    "plots": "aerotether.faces.plots",
    "simulation": "aerotether.flight",
    "sweeps": "aerotether.studies.sweeps",
    "system": "aerotether.model.system",
    "targeting": "aerotether.studies.targeting",
    "trajectory": "aerotether.flight.trajectory",
}


def __getattr__(name):
    import importlib

    if name in _EXPORTS:
        value = getattr(importlib.import_module(_EXPORTS[name]), name)
    elif name == "__version__":
        # The version of the compiled core, written once, in Cargo.toml
        # (pyproject.toml takes it from there: ``dynamic = ["version"]``).
        value = importlib.import_module("aerotether._core").__version__
    elif name in _LAZY_MODULES or name in ("scenarios", "_core"):
        value = importlib.import_module(_LAZY_MODULES.get(name, f"aerotether.{name}"))
    else:
        raise AttributeError(f"module 'aerotether' has no attribute {name!r}")
    globals()[name] = value  # looked up once
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__) | set(_LAZY_MODULES) | {"__version__"})
