//! Whole-trajectory integrators (owned by the integrator work).
