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

from aerotether import scenarios
from aerotether.errors import IntegrationError, ModelError, TargetingError
from aerotether.initial import cartesian, initial_state
from aerotether.orbits import Orbit
from aerotether.params import load_toml, uniform_tether, validate
from aerotether.scenarios import Scenario, mars_aerocapture
from aerotether.simulation import simulate
from aerotether.sweeps import load_sweep, sweep, sweep_dataset
from aerotether.system import System
from aerotether.targeting import target
from aerotether.trajectory import Trajectory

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
    "sweep",
    "sweep_dataset",
    "load_sweep",
]
__version__ = "0.1.0"

#: Modules read as attributes of the package on first use (``aerotether.reference.System``
#: without its own import; the numpy reference is not loaded until then).
_LAZY_MODULES = ("analysis", "kinematics", "orbits", "plots", "reference", "simulation",
                 "sweeps", "targeting", "trajectory", "initial", "params", "errors", "system")


def __getattr__(name):
    if name in _LAZY_MODULES:
        import importlib

        return importlib.import_module(f"aerotether.{name}")
    raise AttributeError(f"module 'aerotether' has no attribute {name!r}")

