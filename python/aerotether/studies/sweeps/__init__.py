"""Parameter sweeps: plan (grid or samples over dotted paths), run (one
member, a chunk, the native batch), checkpoints, the result table, and the
drivers that spread chunks over processes, threads or a dask cluster."""

from aerotether.studies.sweeps.core import *  # noqa: F401,F403
from aerotether.studies.sweeps.core import __all__  # noqa: F401
