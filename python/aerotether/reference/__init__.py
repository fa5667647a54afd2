"""Pure-numpy reference implementation of the hinged-rod tether model.

The executable form of Biswell et al. (1998), Eqs. (1)-(71) as corrected in
docs/conventions.md §9: Lagrange's equations with the paper's partial-velocity tables,
module for module like the Rust core (``rust/``).  Slow and readable: it is
the test oracle and the benchmark baseline, not the production path.
"""

from aerotether.reference.rhs import System

__all__ = ["System"]
