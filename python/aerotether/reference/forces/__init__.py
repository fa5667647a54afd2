"""Generalized forces Q of Eq. (1): gravity (Eqs. 41-48), springs and dampers
(Eqs. 49, 70), drag on spheres, plates and rods (Eqs. 50-71)."""
