"""Calibration: the atmosphere density at which a scenario's flight ends at a target e."""

from __future__ import annotations

from aerotether.errors import ModelError
from aerotether.studies.targeting import target

__all__ = ["calibrate_density"]


def calibrate_density(scenario, target_e: float = 0.9992, bracket=(0.5, 2.0),
                      xtol: float = 1e-9, progress: bool = False, **run_kw):
    """Find the ``atmosphere.rho_ref`` (kg/m^3) that ends the run at ``target_e``.

    A bracketing root solve (:func:`aerotether.target`) on
    rho_ref between ``bracket[0]`` and ``bracket[1]`` times the scenario's
    current value; each evaluation is a whole flight.  Returns the
    :class:`~aerotether.studies.targeting.TargetResult` (``.value`` is rho_ref; its
    margin is the density deficit that would let the system escape).
    ``xtol`` is relative to the current rho_ref (unlike ``target``'s absolute
    one); ``run_kw`` go to each flight (``engine="rust"``, ...).
    Raises TargetingError when the bracket does not contain the target.
    """
    if "atmosphere" not in scenario.params:
        raise ModelError("atmosphere: this scenario is in vacuum; there is no density to calibrate")
    if scenario.params["atmosphere"].get("kind") == "table":
        raise ModelError("atmosphere.kind: a table has no rho_ref to calibrate; scale its density "
                         "column instead (or calibrate an exponential atmosphere)")
    rho0 = scenario.params["atmosphere"]["rho_ref"]
    lo, hi = bracket
    return target(scenario, "atmosphere.rho_ref", (rho0 * lo, rho0 * hi), e_final=target_e,
                  xtol=xtol * rho0, progress=progress, **run_kw)
