"""Bad input to the public Python API (aerotether.analysis, Trajectory of
aerotether.flight.trajectory, aerotether.sweep / load_sweep, aerotether.target,
System of aerotether.model.system, Orbit of aerotether.geometry.orbits, the
tension_limit warning of aerotether.flight): each mistake is a ValueError
subclass (ModelError, TargetingError) naming what was wrong, never a bare
TypeError, KeyError, IndexError, FileNotFoundError or a silent wrong answer."""

from __future__ import annotations

import numpy as np
import pytest

import aerotether as at
from aerotether.errors import ModelError, TargetingError


def test_spring_tensions_checks_the_state_shape(mars):
    y0 = mars.y0
    for bad in (y0[:-1], y0[:30], np.stack([y0, y0])):  # (K, 2n) by mistake too
        with pytest.raises(ModelError, match=r"^state: expected shape \(2n,\) or \(2n, K\)"):
            at.analysis.spring_tensions(mars.system, bad)


def test_trajectory_label_lookup_suggests(mars):
    traj = mars.run(engine="rust", t_end=1.0)
    with pytest.raises(ModelError, match=r"^trajectory\['x_9'\]: unknown state label; "
                                         r"did you mean 'x_3'\?"):
        traj["x_9"]
    assert np.array_equal(traj["x_3"], traj.y[traj.state_labels.index("x_3")])


def test_sweep_of_a_params_dict_says_it_needs_a_scenario(mars):
    with pytest.raises(ModelError, match=r"^base: a dict without params.*parameter dict"):
        at.sweep(mars.params, grid={"orbit.r_periapsis": [3470e3]}, progress=False)
    with pytest.raises(ModelError, match=r"^base: list is not a Scenario"):
        at.sweep([1, 2], grid={"orbit.r_periapsis": [3470e3]}, progress=False)


def test_load_sweep_of_a_missing_file(tmp_path):
    pytest.importorskip("pyarrow")
    with pytest.raises(ModelError, match="nope.parquet: no such file") as info:
        at.load_sweep(tmp_path / "nope.parquet")
    assert isinstance(info.value, FileNotFoundError)


@pytest.mark.parametrize("kwargs, said", [
    ({"bracket": 5}, r"^bracket = 5: give two numbers"),
    ({"bracket": (1, 2, 3)}, r"^bracket = \(1, 2, 3\): give two numbers"),
    ({"bracket": (270.0, float("inf"))}, r"both finite"),
    ({"e_final": "0.99"}, r"^e_final = '0\.99': give a finite number"),
    ({"xtol": -1.0}, r"^xtol = -1\.0: give a tolerance > 0"),
])
def test_target_arguments_are_checked(mars, kwargs, said):
    args = {"bracket": (270.0, 290.0), "e_final": 0.995, **kwargs}
    bracket = args.pop("bracket")
    with pytest.raises(TargetingError, match=said):
        at.target(mars, "initial.alpha0_deg", bracket, **args)


def test_system_methods_name_a_bad_time(mars):
    """System.rhs('0', y) is a ModelError naming t, not pyo3's TypeError
    ('must be real number')."""
    s, y0 = mars.system, mars.y0
    for call in (lambda: s.rhs("0", y0), lambda: s.rhs(None, y0),
                 lambda: s.energy(y0, "x"), lambda: s.mass_matrix(y0, [1.0])):
        with pytest.raises(ModelError, match=r"^t: expected a real number \(s\)"):
            call()
    # ints and numpy floats are times too, and give the float's result exactly
    assert np.array_equal(s.rhs(0, y0), s.rhs(0.0, y0))
    assert np.array_equal(s.rhs(np.float64(1.5), y0), s.rhs(1.5, y0))
    assert s.energy(y0) == s.energy(y0, 0.0)


def test_orbit_constructors_check_like_from_dict():
    """Orbit.hyperbolic(v_inf=-1, r_periapsis=-5) and Orbit.elliptic(3.5e6)
    are refused as from_dict would refuse them; an Orbit whose fields were
    set by hand is checked again by from_dict."""
    import dataclasses

    from aerotether.geometry.orbits import Orbit

    with pytest.raises(ModelError, match=r"^orbit\.r_periapsis: -5\.0 m must be > 0"):
        Orbit.hyperbolic(v_inf=-1.0, r_periapsis=-5.0)
    with pytest.raises(ModelError, match=r"^orbit\.v_inf: -1\.0 m/s must be > 0"):
        Orbit.hyperbolic(v_inf=-1.0, r_periapsis=3.47e6)
    with pytest.raises(ModelError, match=r"^orbit\.a: an elliptic orbit needs exactly one"):
        Orbit.elliptic(3.5e6)
    good = Orbit.hyperbolic(2649.0, 3.4728e6)
    assert Orbit.from_dict(good) == good
    with pytest.raises(ModelError, match=r"^orbit\.inclination"):
        Orbit.from_dict(dataclasses.replace(good, inclination=7.0))


def test_tension_limit_already_exceeded_at_the_start_warns(mars):
    """The event records upward crossings only: a limit below the start's
    tension (2,596 N on the preset) would make its first time read as the
    first exceedance, so such a limit warns."""
    from aerotether.errors import RunWarning

    with pytest.warns(RunWarning, match=r"tension_limit: a spring is at 2,595\.7 N at the start"):
        mars.run(engine="rust", t_end=1.0, tension_limit=2000.0)
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        mars.run(engine="rust", t_end=1.0)  # the breaking load, 5,956 N: above the start's


def test_analysis_of_a_non_finite_state_names_the_entry(mars):
    """altitudes / cm_elements / aero_loads of a state with a NaN entry name
    the entry, rather than returning NaN silently."""
    y = mars.y0
    y[4] = np.nan
    for fn in (at.analysis.altitudes, at.analysis.cm_elements, at.analysis.aero_loads):
        with pytest.raises(ModelError, match=r"^state: y\[4\] \(alpha_p2\) of sample 0 is not "
                                             r"finite"):
            fn(mars.system, y)
