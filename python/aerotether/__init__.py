"""aerotether: elastic aerobraking tethers (Biswell et al. 1998 hinged-rod model)."""
from aerotether.errors import ModelError

__all__ = ["ModelError"]
__version__ = "0.1.0"
