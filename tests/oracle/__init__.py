"""Independent oracle for the aerotether equations of motion (see lagrangian.py)."""
from .lagrangian import (  # noqa: F401
    angular_momentum,
    angular_momentum_parts,
    generalized_forces,
    lagrange_terms,
    model_from_params,
    oracle_energy,
    oracle_kinetic_potential,
    oracle_mass_matrix,
    oracle_qdd,
    oracle_qdd_with_scale,
    oracle_rhs,
    positions,
)
