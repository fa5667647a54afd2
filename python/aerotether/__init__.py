"""aerotether: elastic aerobraking tethers (Biswell et al. 1998 hinged-rod model)."""
from aerotether.errors import IntegrationError, ModelError, TargetingError
from aerotether.params import load_toml, uniform_tether, validate
from aerotether.system import System

__all__ = [
    "ModelError",
    "IntegrationError",
    "TargetingError",
    "System",
    "validate",
    "uniform_tether",
    "load_toml",
]
__version__ = "0.1.0"
