"""Geometry of the chain: rotations, positions and velocities of every body
(kinematics), two-body orbits, and initial states built from an orbit."""
