"""Checks of a scenario's [orbit], [initial] and [simulation] sections
(aerotether.scenarios.scenario, aerotether.scenarios.paths), the arguments
of aerotether.flight's simulate / simulate_batch, sweep and scenario files
mistaken for each other (aerotether.faces.cli.sweep), and the plausibility
warnings of aerotether.model.plausibility.

A bad field is a ModelError raised when the scenario is built (Scenario(),
from_dict, from_toml, replace, the overrides of run()), whose message
starts with the field's dotted path: never a raw traceback, a NaN, a hang
or a silently different run. The bad inputs are the mistakes a new user
makes (strings for numbers and booleans, degrees in a radian field, km for
m, out-of-range angles and tolerances, misspelled choices); unchecked, each
would be accepted, or fail only at run time without naming the field.
Good inputs (numpy scalars, ints) are numbers like any other: they give
exactly the scenario the same values as plain floats give.
"""

from __future__ import annotations

import copy
import math
import warnings

import numpy as np
import pytest
from aerotether.studies import sweeps
from aerotether.errors import ModelError
from aerotether.scenarios.presets import mars_aerocapture
from aerotether.scenarios.scenario import Scenario
from aerotether.flight import simulate, simulate_batch

N2 = 36  # state length of the 3-rod preset: 2 (6 + 3 N + 3)
NAN = float("nan")


def _without(section: dict, key: str) -> dict:
    return {k: v for k, v in section.items() if k != key}


def build(base: Scenario, section: str, changes: dict, drop: str | None = None) -> Scenario:
    """``base`` with ``changes`` applied to one section (``drop`` removed first)."""
    secs = {"orbit": dict(base.orbit), "initial": dict(base.initial),
            "simulation": dict(base.simulation)}
    if drop is not None:
        secs[section] = _without(secs[section], drop)
    secs[section].update(changes)
    return Scenario(params=base.params, **secs)


# (section, changes, key dropped first (the rad form when giving *_deg), field path)
BAD = [
    # real booleans and real numbers only
    ("simulation", {"stop_on_exit": "false"}, None, "simulation.stop_on_exit"),
    ("simulation", {"stop_on_exit": 1}, None, "simulation.stop_on_exit"),
    ("initial", {"inbound": "false"}, None, "initial.inbound"),
    ("initial", {"alpha0_deg": True}, "alpha0", "initial.alpha0_deg"),
    ("initial", {"alpha0_deg": "280"}, "alpha0", "initial.alpha0_deg"),
    ("initial", {"alpha0": "4.9"}, None, "initial.alpha0"),
    ("initial", {"r_cm": "3654e3"}, None, "initial.r_cm"),
    ("simulation", {"t_end": "1200"}, None, "simulation.t_end"),
    # angle ranges, in the unit given
    ("initial", {"alpha0": 280.7}, None, "initial.alpha0"),
    ("initial", {"alpha0_deg": 500.0}, "alpha0", "initial.alpha0_deg"),
    ("orbit", {"inclination_deg": 400.0}, "inclination", "orbit.inclination_deg"),
    ("orbit", {"inclination_deg": -10.0}, "inclination", "orbit.inclination_deg"),
    ("orbit", {"inclination": 4.0}, None, "orbit.inclination"),
    ("orbit", {"raan": 7.0}, None, "orbit.raan"),
    ("orbit", {"raan_deg": 720.0}, "raan", "orbit.raan_deg"),
    ("orbit", {"arg_periapsis": -7.0}, None, "orbit.arg_periapsis"),
    # radii in m, above the surface, r_cm on the conic; finite orbit numbers
    ("orbit", {"r_periapsis": 3472.8}, None, "orbit.r_periapsis"),
    ("orbit", {"r_periapsis": 3000e3}, None, "orbit.r_periapsis"),
    ("initial", {"r_cm": 3000e3}, None, "initial.r_cm"),
    ("initial", {"r_cm": 3654.0}, None, "initial.r_cm"),
    ("orbit", {"inclination_deg": NAN}, "inclination", "orbit.inclination_deg"),
    ("orbit", {"inclination": NAN}, None, "orbit.inclination"),
    ("orbit", {"v_inf": NAN}, None, "orbit.v_inf"),
    ("orbit", {"v_inf": -2649.0}, None, "orbit.v_inf"),
    ("orbit", {"v_inf": math.inf}, None, "orbit.v_inf"),
    ("orbit", {"a": 1e7}, None, "orbit.a"),  # a hyperbola has no a to give
    ("orbit", {"kind": "elliptic", "a": 3e6}, "v_inf", "orbit.a"),
    ("orbit", {"kind": "elliptic", "r_apoapsis": NAN}, "v_inf", "orbit.r_apoapsis"),
    ("orbit", {"kind": "elliptic", "r_apoapsis": 3.0e6}, "v_inf", "orbit.r_apoapsis"),
    ("orbit", {"kind": "hyperbolc"}, None, "orbit.kind"),
    # tension_limit > 0; n_output a whole number >= 2
    ("simulation", {"tension_limit": 0.0}, None, "simulation.tension_limit"),
    ("simulation", {"tension_limit": -5.0}, None, "simulation.tension_limit"),
    ("simulation", {"n_output": 0}, None, "simulation.n_output"),
    ("simulation", {"n_output": 1}, None, "simulation.n_output"),
    ("simulation", {"n_output": -5}, None, "simulation.n_output"),
    ("simulation", {"n_output": 10.5}, None, "simulation.n_output"),
    ("simulation", {"n_output": True}, None, "simulation.n_output"),
    # types, choices, tolerances
    ("initial", {"alpha_dot0": "x"}, None, "initial.alpha_dot0"),
    ("simulation", {"rtol": "1e-9"}, None, "simulation.rtol"),
    ("orbit", {"inclination_deg": [24.0]}, "inclination", "orbit.inclination_deg"),
    ("simulation", {"method": "DOP835"}, None, "simulation.method"),
    ("simulation", {"engine": "rsut"}, None, "simulation.engine"),
    ("simulation", {"engine": "rust", "method": "RK45"}, None, "simulation.method"),
    ("simulation", {"rtol": 0.0}, None, "simulation.rtol"),
    ("simulation", {"rtol": -1e-9}, None, "simulation.rtol"),
    ("simulation", {"rtol": 1.0}, None, "simulation.rtol"),
    ("simulation", {"rtol": 1e-16}, None, "simulation.rtol"),  # scipy: < 100 eps
    ("simulation", {"rtol": NAN}, None, "simulation.rtol"),
    ("simulation", {"atol": 0.0}, None, "simulation.atol"),
    ("simulation", {"atol": -1e-9}, None, "simulation.atol"),
    ("simulation", {"atol": NAN}, None, "simulation.atol"),
    ("simulation", {"atol": [1e-9] * (N2 - 1)}, None, "simulation.atol"),
    ("simulation", {"atol": [1e-9] * (N2 - 1) + [0.0]}, None, "simulation.atol[35]"),
    ("simulation", {"max_step": 0.0}, None, "simulation.max_step"),
    ("simulation", {"max_step": -1.0}, None, "simulation.max_step"),
    ("simulation", {"max_step": NAN}, None, "simulation.max_step"),
    ("simulation", {"max_steps": 0}, None, "simulation.max_steps"),
    ("simulation", {"max_steps": -3}, None, "simulation.max_steps"),
    ("simulation", {"max_steps": 10.5}, None, "simulation.max_steps"),
    ("simulation", {"max_steps": True}, None, "simulation.max_steps"),
    ("simulation", {"max_steps": "1000"}, None, "simulation.max_steps"),
    ("simulation", {"max_steps": math.inf}, None, "simulation.max_steps"),
    # C4
    ("initial", {"stretch": "spn"}, None, "initial.stretch"),
    ("initial", {"rate": "absolute"}, None, "initial.rate"),
    # t_end
    ("simulation", {"t_end": NAN}, None, "simulation.t_end"),
    ("simulation", {"t_end": -1.0}, None, "simulation.t_end"),
    ("simulation", {"t_start": math.inf}, None, "simulation.t_start"),
]


@pytest.mark.parametrize("section, changes, drop, field", BAD,
                         ids=[f"{f}={list(c.values())[-1]!r}" for _, c, _, f in BAD])
def test_bad_field_is_a_model_error_naming_it(mars, section, changes, drop, field):
    with pytest.raises(ModelError) as info:
        build(mars, section, changes, drop)
    msg = str(info.value)
    assert msg.startswith(field + ":"), msg
    assert "\n" not in msg  # the CLI prints it as one line


def test_the_messages_say_what_to_give(mars):
    def message(section, changes, drop=None):
        with pytest.raises(ModelError) as info:
            build(mars, section, changes, drop)
        return str(info.value)

    assert "alpha0_deg" in message("initial", {"alpha0": 280.7})  # looks like degrees
    msg = message("orbit", {"r_periapsis": 3472.8})
    assert "3472.8 m" in msg and "3397000.0 m" in msg  # both numbers, in m
    assert "deg" in message("orbit", {"inclination_deg": 400.0}, "inclination")
    assert "rad" in message("orbit", {"inclination": 4.0})
    msg = message("initial", {"r_cm": 3000e3})
    assert "3e+06 m" in msg and "periapsis" in msg and "in m" in msg  # units hint
    assert "not finite" in message("simulation", {"t_end": NAN})
    assert "'spin' or 'none'" in message("initial", {"stretch": "spn"})
    assert "e.g. 1e-9" in message("simulation", {"rtol": 0.0})
    assert "2.22e-14" in message("simulation", {"rtol": 1e-16})
    for name in ("'DOP853'", "'RK45'", "'Radau'", "'LSODA'"):
        assert name in message("simulation", {"method": "DOP835"})
    assert "'scipy'" in message("simulation", {"engine": "rsut"})
    assert "expected a number, got str" in message("simulation", {"rtol": "1e-9"})
    assert "expected a number, got a bool" in message("initial", {"alpha0_deg": True}, "alpha0")


def test_bad_fields_in_a_toml_file_name_the_field(mars, tmp_path):
    text = mars.to_toml()
    for old, new, field in [
        ("stop_on_exit = true", 'stop_on_exit = "false"', "simulation.stop_on_exit"),
        ("inbound = true", 'inbound = "false"', "initial.inbound"),
        ("t_end = 1200.0", 't_end = "1200"', "simulation.t_end"),
        ('stretch = "spin"', 'stretch = "spn"', "initial.stretch"),
        ("r_periapsis = 3472800.0", "r_periapsis = 3472.8", "orbit.r_periapsis"),
    ]:
        assert old in text
        path = tmp_path / "bad.toml"
        path.write_text(text.replace(old, new, 1))
        with pytest.raises(ModelError, match="^" + field.replace(".", r"\.") + ":"):
            Scenario.from_toml(path)


def test_a_misspelled_table_or_a_model_only_file(mars, tmp_path):
    """A misspelled table gets a did-you-mean; a model-only file (no [orbit],
    [initial]) is told what a scenario adds and where to start from."""
    from pathlib import Path

    path = tmp_path / "typo.toml"
    path.write_text(mars.to_toml().replace("[initial]", "[inital]", 1))
    with pytest.raises(ModelError, match=r"^inital: unknown section; did you mean \[initial\]"):
        Scenario.from_toml(path)
    minimal = Path(__file__).resolve().parents[2] / "examples" / "minimal.toml"
    with pytest.raises(ModelError, match=r"^orbit: missing section; .*model-only file.*"
                                         r"show-scenario mars"):
        Scenario.from_toml(minimal)


def test_replace_checks_too(mars):
    with pytest.raises(ModelError, match=r"^simulation\.rtol:"):
        mars.replace(simulation={"rtol": 0.0})
    # rtol = 0.5 would fly 9 s and fail at R_p = -1.9e12 m
    for loose in (0.5, 0.0101):
        with pytest.raises(ModelError, match=r"^simulation\.rtol: .* is above 0\.01, too loose"):
            mars.replace(simulation={"rtol": loose})
    assert mars.replace(simulation={"rtol": 0.01}).simulation["rtol"] == 0.01
    with pytest.raises(ModelError, match=r"^initial\.alpha0:"):
        mars.replace(initial={"alpha0": 280.7})
    # a new angle in degrees replaces the old one in rad (not "not both")
    sc = mars.replace(initial={"alpha0_deg": 270.0})
    assert sc.initial["alpha0"] == math.radians(270.0) and "alpha0_deg" not in sc.initial


# ---------------------------------------------------------------------------
# run() overrides
# ---------------------------------------------------------------------------


def test_run_honours_t_end_and_t_start_overrides(mars):
    traj = mars.run(engine="rust", t_end=10.0)
    assert traj.status == 0 and traj.t[0] == 0.0 and traj.t[-1] == 10.0
    traj = mars.run(engine="rust", t_start=5.0, t_end=8.0, n_output=4)
    np.testing.assert_array_equal(traj.t, [5.0, 6.0, 7.0, 8.0])
    assert mars.simulation["t_end"] == 1200.0  # the scenario itself is unchanged


@pytest.mark.parametrize("overrides, field", [
    ({"t_end": NAN}, "simulation.t_end"),
    ({"t_end": -1.0}, "simulation.t_end"),
    ({"t_start": 2000.0}, "simulation.t_end"),
    ({"rtol": 0.0}, "simulation.rtol"),
    ({"atol": -1.0}, "simulation.atol"),
    ({"n_output": 0}, "simulation.n_output"),
    ({"max_step": 0.0}, "simulation.max_step"),
    ({"max_steps": 0}, "simulation.max_steps"),
    ({"engine": "rsut"}, "simulation.engine"),
    ({"method": "DOP835"}, "simulation.method"),
    ({"stop_on_exit": "no"}, "simulation.stop_on_exit"),
    ({"tension_limit": -1.0}, "simulation.tension_limit"),
    ({"t_edn": 10.0}, "run"),
])
def test_run_overrides_are_checked_like_the_section(mars, overrides, field):
    with pytest.raises(ModelError) as info:
        mars.run(**overrides)
    assert str(info.value).startswith(field + ":"), str(info.value)


# ---------------------------------------------------------------------------
# the direct API: simulate() and simulate_batch() name the argument
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("kwargs, name", [
    ({"rtol": 0.0}, "rtol"),
    ({"rtol": -1.0}, "rtol"),
    ({"rtol": 2.0}, "rtol"),
    ({"rtol": NAN}, "rtol"),
    ({"rtol": "1e-9"}, "rtol"),
    ({"atol": 0.0}, "atol"),
    ({"atol": NAN}, "atol"),
    ({"atol": np.full(N2 - 1, 1e-9)}, "atol"),
    ({"max_step": 0.0}, "max_step"),
    ({"max_step": NAN}, "max_step"),
    ({"max_steps": 0}, "max_steps"),
    ({"max_steps": 2.5}, "max_steps"),
    ({"max_steps": NAN}, "max_steps"),
    ({"max_steps": np.bool_(True)}, "max_steps"),
    ({"method": "DOP835"}, "method"),
    ({"engine": "rsut"}, "engine"),
    ({"engine": "rust", "method": "RK45"}, "method"),
    ({"n_output": -5}, "n_output"),
])
def test_simulate_names_the_bad_argument(mars, kwargs, name):
    with pytest.raises(ModelError) as info:
        simulate(mars.system, mars.y0, (0.0, 1.0), **kwargs)
    assert str(info.value).startswith(name), str(info.value)


@pytest.mark.parametrize("kwargs, name", [
    ({"rtol": 0.0}, "rtol"),
    ({"atol": -1.0}, "atol"),
    ({"max_step": 0.0}, "max_step"),
    ({"max_steps": -1}, "max_steps"),
    ({"method": "RK45"}, "method"),
    ({"n_output": 0}, "n_output"),
])
def test_simulate_batch_names_the_bad_argument(mars, kwargs, name):
    with pytest.raises(ModelError) as info:
        simulate_batch([mars.system], [mars.y0], (0.0, 1.0), **kwargs)
    assert str(info.value).startswith(name), str(info.value)


# ---------------------------------------------------------------------------
# good inputs give the same scenario as plain floats
# ---------------------------------------------------------------------------


def test_numpy_scalars_and_ints_are_numbers(mars):
    orbit = {"kind": "hyperbolic", "v_inf": np.float64(2649.0), "r_periapsis": 3472800,
             "inclination_deg": np.float64(24.0), "raan": np.float32(0.0),
             "arg_periapsis": 0}
    initial = {"r_cm": np.int64(3654000), "alpha0_deg": np.float64(280.7),
               "alpha_dot0": np.float64(-0.01703), "rate": "relative",
               "inbound": np.bool_(True), "stretch": "spin"}
    simulation = {"t_start": 0, "t_end": np.int64(1200), "rtol": np.float64(1e-9),
                  "stop_on_exit": np.bool_(True), "tension_limit": np.float64(5956.0),
                  "n_output": np.int64(50), "atol": np.full(N2, 1e-9),
                  "max_step": math.inf, "engine": "rust", "method": "DOP853",
                  "max_steps": np.int64(5000)}
    sc = Scenario(params=mars.params, orbit=orbit, initial=initial, simulation=simulation)
    assert sc.orbit["inclination"] == math.radians(24.0)
    assert sc.initial["alpha0"] == math.radians(280.7)
    assert sc.initial["inbound"] is True and sc.simulation["stop_on_exit"] is True
    assert sc.simulation["n_output"] == 50 and type(sc.simulation["n_output"]) is int
    assert sc.simulation["atol"] == [1e-9] * N2
    assert sc.simulation["max_steps"] == 5000 and type(sc.simulation["max_steps"]) is int
    np.testing.assert_array_equal(sc.y0, mars.y0)  # the same start as the preset
    back = Scenario.from_dict(_toml_dict(sc.to_toml()))  # writable and read back
    assert (back.orbit, back.initial, back.simulation) == (sc.orbit, sc.initial, sc.simulation)
    assert sc.replace(simulation={"n_output": 50.0}).simulation["n_output"] == 50


def _toml_dict(text: str) -> dict:
    import tomllib

    return tomllib.loads(text)


def test_presets_examples_and_round_trip_still_work(mars):
    from pathlib import Path

    from aerotether.faces.cli.sweep import load_sweep_file

    root = Path(__file__).resolve().parents[2]
    for name in ("mars.toml", "vacuum_spin.toml"):
        sc = Scenario.from_toml(root / "examples" / name)
        back = Scenario.from_dict(_toml_dict(sc.to_toml()))
        assert (back.params, back.orbit, back.initial, back.simulation) == (
            sc.params, sc.orbit, sc.initial, sc.simulation)
        np.testing.assert_array_equal(back.y0, sc.y0)
    from_file = Scenario.from_toml(root / "examples" / "mars.toml")
    assert (from_file.orbit, from_file.initial, from_file.simulation) == (
        mars.orbit, mars.initial, mars.simulation)
    spec = load_sweep_file(root / "examples" / "sweep_corridor.toml")
    plan = sweeps.plan_sweep(spec["base"], spec["grid"])
    assert len(plan) == 25
    for ov in plan.members:
        sweeps.member_scenario(spec["base"], ov)  # every member builds


# members fail on purpose: the sweep warns about them
@pytest.mark.filterwarnings("ignore:sweep. .* failed:aerotether.errors.RunWarning")
def test_sweep_members_with_numpy_values_build_and_bad_ones_are_error_rows(mars):
    sc = sweeps.member_scenario(mars, {"initial.alpha0_deg": np.float64(270.0),
                                       "orbit.r_periapsis": np.float64(3470e3),
                                       "simulation.t_end": np.float64(600.0),
                                       "simulation.stop_on_exit": np.bool_(False)})
    assert sc.initial["alpha0"] == math.radians(270.0) and sc.simulation["t_end"] == 600.0
    with pytest.raises(ModelError, match=r"^simulation\.rtol:"):
        sweeps.member_scenario(mars, {"simulation.rtol": 0.0})
    pytest.importorskip("pandas")
    pytest.importorskip("pyarrow")

    def runner(scn):  # physics-free: only members that build get here
        return {"e_final": 0.5, "min_alt_probe": 1e5, "min_alt_orbiter": 1e5}

    df = sweeps.sweep(mars, {"orbit.r_periapsis": [3472.8e3, 3472.8, 3000e3]},
                      runner=runner, workers=1, progress=False)
    assert list(df["outcome"]) == ["captured", "error", "error"]
    assert all("orbit.r_periapsis" in m for m in df["message"][1:])


def test_a_bad_field_message_in_the_cli_is_one_line(tmp_path, capsys):
    from aerotether.faces.cli.app import main

    text = mars_aerocapture(3).to_toml().replace("rtol = 1e-09", "rtol = 0.0", 1)
    bad = tmp_path / "bad.toml"
    bad.write_text(text)
    try:
        rc = main(["run", str(bad), "--no-progress"])
    except SystemExit as exc:
        rc = exc.code
    err = capsys.readouterr().err.strip()
    assert rc == 2 and len(err.splitlines()) == 1 and "simulation.rtol" in err, err
    assert not list(tmp_path.glob("*.nc"))



def test_a_sweep_file_given_as_a_scenario_says_how_to_fly_it():
    """`aerotether run examples/sweep_corridor.toml` (or Scenario.from_toml /
    System.from_toml on it) is refused as a sweep definition, with the advice
    to use `aerotether sweep`, rather than a bare "base: unknown section"."""
    from pathlib import Path

    import aerotether as at

    path = Path(__file__).resolve().parents[2] / "examples" / "sweep_corridor.toml"
    for load in (Scenario.from_toml, at.System.from_toml):
        with pytest.raises(ModelError, match=r"base: this file is a sweep definition.*"
                                             r"aerotether sweep FILE"):
            load(path)


def test_a_scenario_file_given_as_a_sweep_says_how_to_sweep_it():
    """The reverse: `aerotether sweep examples/mars.toml` is refused as a
    scenario, rather than a bare "planet: unknown key": the error says how to
    run it and how a sweep file points at it."""
    from pathlib import Path

    from aerotether.faces.cli.sweep import load_sweep_file

    path = Path(__file__).resolve().parents[2] / "examples" / "mars.toml"
    with pytest.raises(ModelError, match=r"base: missing; this file is a scenario.*"
                                         r"aerotether run FILE.*base = \"mars.toml\""):
        load_sweep_file(path)


# ---------------------------------------------------------------------------
# Plausibility: valid, but no real system (unit mix-ups that would otherwise
# fly without a word: a radius in km, a scale height in km, impossible inertia)
# ---------------------------------------------------------------------------


def _implausible_with(mars, section, key, value):
    from aerotether.model.plausibility import implausible

    p = copy.deepcopy(mars.params)
    p[section][key] = value
    return implausible(p)


def test_the_preset_is_plausible(mars):
    from aerotether.model.plausibility import implausible

    assert implausible(mars.params) == []
    # a flat disc, I1 + I2 = I3 exactly (the preset's probe), is a real body
    assert mars.params["probe"]["inertia"][2][2] == 16000.0


@pytest.mark.parametrize("section, key, value, field", [
    ("planet", "radius", 3397.0, "planet: mu = "),  # km: mean density 3.9e12 kg/m^3
    ("planet", "mu", 42828.0, "planet: mu = "),  # km^3/s^2
    ("atmosphere", "scale_height", 11.1, "atmosphere.scale_height: 11.1 m"),  # km
    ("probe", "inertia", [[1.0, 0, 0], [0, 1.0, 0], [0, 0, 16000.0]], "probe.inertia: "),
])
def test_implausible_parameters_are_named(mars, section, key, value, field):
    msgs = _implausible_with(mars, section, key, value)
    assert len(msgs) >= 1 and msgs[0].startswith(field), msgs


@pytest.mark.parametrize("where, value, field", [
    # the Mars tether's 1.472 mm written as 1.472 (m): 0.0018 kg/m^3
    ("diameter", 1.472, "tether.segments[0]: 21.49 kg over 7016.67 m of diameter 1.472 m"),
    # ... and as 1.472e-6 (µm read as mm): 1.8e9 kg/m^3
    ("diameter", 1.472e-6, "tether.segments[0]: "),
    # π d²/4 underflows to 0: inf, not ZeroDivisionError
    ("diameter", 1e-170, "tether.segments[0]: 21.49 kg over 7016.67 m of diameter 1e-170 m "
                         "is a material density of inf"),
])
def test_an_implausible_tether_material_density_is_named(mars, where, value, field):
    """mass / (π d²/4 · length): the preset's 1,800 kg/m^3 (carbon fibre) is
    quiet; a diameter off by 1e3 either way is not."""
    p = copy.deepcopy(mars.params)
    for seg in p["tether"]["segments"]:
        seg[where] = value
    from aerotether.model.plausibility import implausible

    msgs = implausible(p)
    assert len(msgs) == 1 and msgs[0].startswith(field), msgs


def test_a_length_in_km_or_a_modulus_as_the_stiffness_is_named(mars):
    """Two slips that would otherwise fly without a word: every segment length
    in km (7.0167 for 7016.7 m: 1.8e6 kg/m^3, 80 times osmium) and the
    carbon fibre's Young's modulus typed as the spring constant (230e9 N/m
    for 55.8: E = k L / A = 9.5e20 Pa). The preset's own modulus, 230e9 Pa
    (k L / A from its 55.78 N/m), is quiet (test_the_preset_is_plausible)."""
    from aerotether.model.plausibility import implausible

    seg = mars.params["tether"]["segments"][0]
    area = np.pi * seg["diameter"] ** 2 / 4.0
    assert seg["stiffness"] * seg["length"] / area == pytest.approx(230e9, rel=1e-12)
    p = copy.deepcopy(mars.params)
    for s in p["tether"]["segments"]:
        s["length"] = 7.0167
    (msg,) = implausible(p)
    assert msg.startswith("tether.segments[0]: 21.49 kg over 7.0167 m") and "1.8e+06" in msg
    p = copy.deepcopy(mars.params)
    for s in p["tether"]["segments"]:
        s["stiffness"] = 230e9
    (msg,) = implausible(p)
    assert msg.startswith("tether.segments[0].stiffness: 2.3e+11 N/m") and "9.48e+20 Pa" in msg
    p["tether"]["segments"][0]["stiffness"] = 55.78  # the first is right: the second is named
    assert implausible(p)[0].startswith("tether.segments[1].stiffness")


@pytest.mark.parametrize("area, flagged", [(1e6, True), (1e-5, True), (100.0, False),
                                            (1000.0, False)])
def test_an_implausible_ballistic_coefficient_is_named(mars, area, flagged):
    """m / (c_D A) of the 1000 kg probe (c_D = 1): 10 kg/m^2 for the preset's
    100 m^2; an area in mm^2 or km^2 lands far outside 0.01..1e6."""
    p = copy.deepcopy(mars.params)
    p["probe"]["sphere"]["area"] = area
    from aerotether.model.plausibility import implausible

    msgs = [m for m in implausible(p) if m.startswith("probe: mass 1000 kg over c_D A")]
    assert bool(msgs) == flagged, msgs


def test_alpha_dot0_deg_is_the_rate_in_degrees_per_second(mars):
    """initial.alpha_dot0_deg (deg/s), a path the sweeps accept, is a key a
    Scenario takes too, so such sweep members fly instead of being error
    rows."""
    rate = mars.initial["alpha_dot0"]  # rad/s
    sc = Scenario(mars.params, mars.orbit, {**{k: v for k, v in mars.initial.items()
                                               if k != "alpha_dot0"},
                                            "alpha_dot0_deg": math.degrees(rate)})
    assert sc.initial["alpha_dot0"] == pytest.approx(rate, rel=1e-15)
    assert np.array_equal(sc.y0, mars.y0)
    with pytest.raises(ModelError, match=r"^initial\.alpha_dot0_deg: give alpha_dot0 \(rad/s\) "
                                         r"or alpha_dot0_deg"):
        Scenario(mars.params, mars.orbit, {**mars.initial, "alpha_dot0_deg": -1.0})
    row = sweeps.sweep(mars, {"initial.alpha_dot0_deg": [math.degrees(rate)]},
                       progress=False).iloc[0]
    # e = 0.9992, but an apoapsis ~15 times Mars's sphere of influence
    assert row["outcome"] == "bound beyond SOI", row["message"]


def test_a_v_inf_in_km_per_s_warns(mars):
    """2.649 (km/s) read as m/s is 5e-4 of the 4,966 m/s escape speed at the
    3472.8 km periapsis, sqrt(2 mu / r_p): valid (a near-parabola) but
    almost certainly a unit slip. The preset's 2649 m/s is quiet."""
    from aerotether.errors import PlausibilityWarning

    with pytest.warns(PlausibilityWarning, match=r"^orbit\.v_inf: 2\.649 m/s is 0\.00053 of "
                                                  r"the escape speed at periapsis \(4966\.37"):
        mars.replace(orbit={"v_inf": 2.649})
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        mars.replace(orbit={"v_inf": 2649.0})


def test_a_scenario_warns_and_the_cli_says_it_on_one_line(mars, tmp_path, capsys):
    from aerotether.faces.cli.app import main
    from aerotether.errors import PlausibilityWarning

    p = copy.deepcopy(mars.params)
    p["atmosphere"]["scale_height"] = 11.1
    with pytest.warns(PlausibilityWarning, match="scale_height"):
        sc = mars.replace(params=p)
    path = tmp_path / "h.toml"
    path.write_text(sc.to_toml())
    assert main(["run", str(path), "--t-end", "1", "--no-progress",
                 "--out", str(tmp_path / "h.nc")]) == 0
    err = capsys.readouterr().err
    assert err.count("aerotether: warning: atmosphere.scale_height: 11.1 m") == 1


def test_edits_after_first_use_are_flown_and_checked():
    """An edit to a Scenario's section after its first run is validated
    again and flown: a System and y0 cached at first use would ignore it
    silently (r_periapsis 3475 km flying the old orbit: e 0.9992 instead of
    escaping). The expected e comes from a scenario built with the same
    value."""
    sc = mars_aerocapture(3)
    sc.run(engine="rust")
    sc.orbit["r_periapsis"] = 3475e3
    want = mars_aerocapture(3).replace(orbit={"r_periapsis": 3475e3}).run(engine="rust")
    got = sc.run(engine="rust")
    assert got.analysis.elements.e[-1] == want.analysis.elements.e[-1] > 1.0
    sc.params["atmosphere"]["rho_ref"] *= 1.5
    tr = sc.run(engine="rust", t_end=5.0)
    assert tr.params["atmosphere"]["rho_ref"] == sc.params["atmosphere"]["rho_ref"]
    sc.initial["alpha0"] = "abc"
    with pytest.raises(ModelError, match=r"^initial\.alpha0: expected a number"):
        sc.y0
    sc = mars_aerocapture(3)
    sc.simulation["stop_on_exit"] = "no"
    with pytest.raises(ModelError, match=r"^simulation\.stop_on_exit: 'no' is not a boolean"):
        sc.run()


def test_plausibility_warning_from_system_too_and_at_the_users_line(mars):
    """A scale height in km warns from System.from_dict as well as from a
    Scenario, and the warning points at the user's line, not aerotether's."""
    from aerotether.errors import PlausibilityWarning
    from aerotether.model.system import System

    p = copy.deepcopy(mars.params)
    p["atmosphere"]["scale_height"] = 11.1
    for build in (lambda: System.from_dict(p), lambda: mars.replace(params=p)):
        with pytest.warns(PlausibilityWarning, match="scale_height") as rec:
            build()
        assert rec[0].filename == __file__, rec[0].filename


@pytest.mark.parametrize("radius", [1e-110, 1e200])
def test_implausible_survives_extreme_radii(mars, radius):
    """radius**3 under- or overflows: still a message, not ZeroDivisionError
    (System.from_dict checks plausibility on any radius it accepts)."""
    msgs = _implausible_with(mars, "planet", "radius", radius)
    assert msgs and msgs[0].startswith("planet: mu = ")
