"""The keys of a scenario file's own sections ([orbit], [initial], [simulation]).

One definition, read by :mod:`aerotether.scenarios.scenario` (which checks
the sections) and :mod:`aerotether.scenarios.paths` (whose dotted paths name
them), in the order messages list them.  The model sections' keys are the
schema's (:mod:`aerotether.model.schema`).
"""

__all__ = ["ORBIT_ANGLES", "ORBIT_KEYS", "INITIAL_KEYS", "OUTCOME_KEYS", "SIM_KEYS"]

#: The angles of [orbit] (rad; each also as ``<name>_deg`` in degrees).
ORBIT_ANGLES = ("inclination", "raan", "arg_periapsis")
ORBIT_KEYS = ("kind", "r_periapsis", "inclination", "raan", "arg_periapsis", "v_inf", "a",
              "r_apoapsis")
INITIAL_KEYS = ("r_cm", "alpha0", "alpha_dot0", "rate", "inbound", "stretch")
SIM_KEYS = ("t_end", "t_start", "rtol", "atol", "stop_on_exit", "n_output", "tension_limit",
            "tension_action", "method", "max_step", "max_steps", "engine", "apoapsis_limit")
#: Keys of [simulation] that the outcome reads and the integrator does not.
OUTCOME_KEYS = ("apoapsis_limit",)
