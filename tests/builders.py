"""Builders shared by the tests: a canonical parameter dict shaped like the
paper's Mars system (docs/conventions.md §8) with switches for each feature,
random states in the layout of docs/conventions.md §3, and the paper's
Table 2 arrival (orbit, start radius, alpha0, alpha_dot0).  SI units."""

from __future__ import annotations

import numpy as np

from aerotether.model.layout import n_coords

MARS_MU = 4.2828e13
MARS_R = 3397.0e3


def make_params(N=3, *, atmosphere=True, attach=True, rotation=7.0882e-5, stiffness=None,
                damping=0.0, seg_mass=None, length=21.05e3, probe_mass=1000.0,
                orbiter_mass=1000.0, inertia=None, attach_rate=False, sphere=True,
                compression="linear"):
    """A canonical params dict (docs/dev-interfaces.md) shaped like docs/conventions.md §8,
    with the paper's linear spring unless ``compression="slack"``."""
    total = 64.47 if seg_mass is None else seg_mass * N
    L = length / N
    area = np.pi * (1.472e-3) ** 2 / 4
    k = 230e9 * area / L if stiffness is None else stiffness
    I = np.diag([400.0, 500.0, 600.0]).tolist() if inertia is None else inertia
    body = lambda m, a, ar: {  # noqa: E731
        "mass": m, "inertia": I, "attach": a, "attach_rate": ar,
    }
    p = {
        "planet": {"mu": MARS_MU, "radius": MARS_R, "rotation_rate": rotation},
        "probe": body(probe_mass, [1.5, 0.2, -0.1] if attach else [0.0, 0.0, 0.0],
                      [0.01, -0.02, 0.03] if attach_rate else [0.0, 0.0, 0.0]),
        "orbiter": body(orbiter_mass, [2.0, -0.3, 0.25] if attach else [0.0, 0.0, 0.0],
                        [-0.02, 0.01, 0.005] if attach_rate else [0.0, 0.0, 0.0]),
        "tether": {"cd": 2.2, "segments": [
            {"mass": total / N, "length": 0.999 * L, "diameter": 1.472e-3,
             "unstretched": 0.001 * L, "stiffness": k, "damping": damping}
            for _ in range(N)], "compression": compression},
    }
    if sphere:
        p["probe"]["sphere"] = {"cd": 1.5, "area": 100.0}
    if atmosphere:
        p["atmosphere"] = {"kind": "exponential", "rho_ref": 4e-6, "h_ref": 62e3,
                           "scale_height": 11.1e3}
    return p


def random_state(params, rng, *, rate_scale=1.0):
    n = n_coords(params)
    N = (n - 9) // 3
    q = rng.uniform(-1.2, 1.2, n)
    q[0] = MARS_R + 200e3 + rng.uniform(0, 1e5)
    for i in range(N):
        q[8 + 3 * i] = rng.uniform(-5, 5)
    qd = rate_scale * rng.uniform(-1e-2, 1e-2, n)
    qd[0] = rng.uniform(-2e3, 2e3)
    qd[1:3] = rng.uniform(-1e-3, 1e-3, 2)
    for i in range(N):
        qd[8 + 3 * i] = rng.uniform(-0.5, 0.5)
    return np.concatenate([q, qd])


#: The paper's Table 2 arrival: hyperbolic orbit, c.m. start radius (m),
#: alpha0 (rad) and alpha_dot0 (rad/s).
ORBIT = {"kind": "hyperbolic", "v_inf": 2649.0, "r_periapsis": 3472.8e3,
         "inclination": np.radians(24.0), "raan": 0.0, "arg_periapsis": 0.0}
R_CM = 3654.0e3
ALPHA0, ALPHA_DOT0 = np.radians(280.7), -0.01703  # paper Table 2
