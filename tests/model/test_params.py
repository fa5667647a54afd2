"""The parameter model (aerotether.model: schema, checks, uniform, tomlio, layout):
validation messages, canonical form, uniform builder, TOML.

Expected numbers are computed by hand in the test that uses them.
"""

from __future__ import annotations

import copy
import math
from pathlib import Path

import numpy as np
import pytest

from aerotether import ModelError, load_toml, uniform_tether, validate
from aerotether.model.tomlio import split_scenario, to_toml

try:
    import tomllib
except ModuleNotFoundError:  # Python 3.10
    import tomli as tomllib

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def seg(**kw):
    s = dict(mass=20.0, length=7000.0, diameter=1.5e-3, unstretched=0.0,
             stiffness=55.0, damping=3.0)
    s.update(kw)
    return s


def base():
    """A valid model with every optional feature on."""
    return {
        "planet": {"mu": 4.2828e13, "radius": 3397.0e3, "rotation_rate": 7.0882e-5},
        "atmosphere": {"kind": "exponential", "rho_ref": 9e-6, "h_ref": 62e3,
                       "scale_height": 11.1e3},
        "probe": {
            "mass": 1000.0,
            "inertia": [[1600.0, 10.0, 0.0], [10.0, 1500.0, 0.0], [0.0, 0.0, 1400.0]],
            "attach": [2.0, 0.0, 0.0],
            "attach_rate": [0.0, 0.1, 0.0],
            "sphere": {"cd": 1.0, "area": 100.0},
            "plate": {"area": 5.0, "normal": [1.0, 0.0, 0.0], "center": [0.5, 0.0, 0.0]},
        },
        "orbiter": {"mass": 1000, "inertia": [1600, 1600, 1600]},
        "tether": {"cd": 2.2, "segments": [seg(), seg(unstretched=10.0), seg()]},
    }


# --------------------------------------------------------------------------
# Canonical form
# --------------------------------------------------------------------------


def test_canonical_types_defaults_and_copy():
    raw = base()
    raw["probe"]["attach"] = np.array([2.0, 0.0, 0.0])
    raw["probe"]["inertia"] = np.array(raw["probe"]["inertia"])
    raw["probe"]["plate"]["center"] = (0.5, 0, 0)
    raw["planet"]["mu"] = np.float64(4.2828e13)
    raw["tether"]["segments"] = tuple(raw["tether"]["segments"])
    v = validate(raw)

    def walk(x, path="."):
        if isinstance(x, dict):
            for k, val in x.items():
                walk(val, f"{path}{k}.")
        elif isinstance(x, list):
            for i, val in enumerate(x):
                walk(val, f"{path}[{i}]")
        else:
            assert type(x) in (float, str), f"{path}: {type(x)}"

    walk(v)
    # Orbiter: ints became floats, attach / attach_rate defaulted, the
    # 3-vector inertia is the diagonal, no sphere / plate keys at all.
    assert v["orbiter"] == {
        "mass": 1000.0,
        "inertia": [[1600.0, 0.0, 0.0], [0.0, 1600.0, 0.0], [0.0, 0.0, 1600.0]],
        "attach": [0.0, 0.0, 0.0],
        "attach_rate": [0.0, 0.0, 0.0],
    }
    assert type(v["tether"]["segments"]) is list
    # A deep copy: mutating the output leaves the input alone and vice versa.
    v["probe"]["attach"][0] = 99.0
    assert raw["probe"]["attach"][0] == 2.0


def test_validate_is_a_fixed_point_and_does_not_alias():
    raw = base()
    v1 = validate(raw)
    v2 = validate(v1)
    assert v2 == v1
    assert v2 is not v1 and v2["probe"] is not v1["probe"]
    assert v2["probe"]["inertia"][0] is not v1["probe"]["inertia"][0]
    assert raw == base()  # input untouched


def test_optional_atmosphere_absent_or_none_is_vacuum():
    raw = base()
    del raw["atmosphere"]
    assert "atmosphere" not in validate(raw)
    raw["atmosphere"] = None
    assert "atmosphere" not in validate(raw)
    raw = base()
    raw["probe"]["sphere"] = None
    assert "sphere" not in validate(raw)["probe"]


def test_nearly_symmetric_inertia_is_symmetrized():
    raw = base()
    # 1e-12 relative asymmetry is inside the 1e-9 tolerance.
    raw["probe"]["inertia"][0][1] = 10.0 * (1 + 1e-12)
    m = np.array(validate(raw)["probe"]["inertia"])
    assert np.array_equal(m, m.T)


# --------------------------------------------------------------------------
# Bad input: every class raises ModelError naming the field
# --------------------------------------------------------------------------


def _set(path, value):
    """Mutation: set the item at a path of keys / indices."""

    def mutate(d):
        *head, last = path
        for k in head:
            d = d[k]
        d[last] = value

    return mutate


def _delete(path):
    def mutate(d):
        *head, last = path
        for k in head:
            d = d[k]
        del d[last]

    return mutate


BAD = [
    # (mutation, field path in the message, phrase in the message)
    # missing keys
    (_delete(("planet",)), "planet", "missing"),
    (_delete(("planet", "mu")), "planet.mu", "missing"),
    (_delete(("atmosphere", "scale_height")), "atmosphere.scale_height", "missing"),
    (_delete(("probe", "inertia")), "probe.inertia", "missing"),
    (_delete(("orbiter", "mass")), "orbiter.mass", "missing"),
    (_delete(("tether", "cd")), "tether.cd", "missing"),
    (_delete(("tether", "segments", 1, "stiffness")), "tether.segments[1].stiffness", "missing"),
    (_delete(("probe", "plate", "center")), "probe.plate.center", "missing"),
    # unknown keys
    (_set(("planett",), {}), "planett", "did you mean 'planet'"),
    (_set(("orbiter", "mas"), 1.0), "orbiter.mas", "did you mean 'mass'"),
    (_set(("probe", "sphere", "Cd"), 1.0), "probe.sphere.Cd", "did you mean 'cd'"),
    (_set(("tether", "segments", 0, "stifness"), 1.0), "tether.segments[0].stifness",
     "did you mean 'stiffness'"),
    (_set(("probe", "colour"), "red"), "probe.colour", "unknown key"),
    (_set(("orbit",), {}), "orbit", "split_scenario"),
    # wrong types
    (_set(("planet", "mu"), "4e13"), "planet.mu", "expected a number"),
    (_set(("probe", "mass"), True), "probe.mass", "bool"),
    (_set(("tether", "cd"), None), "tether.cd", "expected a number"),
    (_set(("probe", "attach"), "0 0 0"), "probe.attach", "expected a list"),
    (_set(("probe", "attach", 1), False), "probe.attach[1]", "bool"),
    (_set(("probe",), [1, 2, 3]), "probe", "expected a table"),
    (_set(("tether", "segments"), {"mass": 1.0}), "tether.segments", "list of tables"),
    (_set(("atmosphere", "kind"), 1), "atmosphere.kind", "exponential"),
    # wrong shapes
    (_set(("probe", "attach"), [1.0, 2.0]), "probe.attach", "expected 3 numbers"),
    (_set(("probe", "attach_rate"), np.zeros(4)), "probe.attach_rate", "shape"),
    (_set(("probe", "inertia"), [[1.0, 0.0], [0.0, 1.0]]), "probe.inertia", "3 rows"),
    (_set(("probe", "inertia"), np.eye(3)[:, :2]), "probe.inertia[0]", "shape"),
    (_set(("probe", "inertia"), np.ones((3, 3, 3))), "probe.inertia", "shape"),
    (_set(("probe", "inertia"), 5.0), "probe.inertia", "3x3"),
    (_set(("probe", "plate", "normal"), [1.0, 0.0, 0.0, 0.0]), "probe.plate.normal",
     "expected 3 numbers"),
    # non-finite
    (_set(("planet", "rotation_rate"), float("nan")), "planet.rotation_rate", "not finite"),
    (_set(("atmosphere", "h_ref"), float("inf")), "atmosphere.h_ref", "not finite"),
    (_set(("probe", "inertia", 2, 2), float("inf")), "probe.inertia[2][2]", "not finite"),
    (_set(("orbiter", "attach"), [0.0, float("nan"), 0.0]), "orbiter.attach[1]", "not finite"),
    # non-positive masses / lengths / scale height / mu / radius
    (_set(("probe", "mass"), 0.0), "probe.mass", "> 0"),
    (_set(("orbiter", "mass"), -1.0), "orbiter.mass", "> 0"),
    (_set(("tether", "segments", 2, "mass"), 0.0), "tether.segments[2].mass", "> 0"),
    (_set(("tether", "segments", 0, "length"), 0.0), "tether.segments[0].length", "> 0"),
    (_set(("atmosphere", "scale_height"), 0.0), "atmosphere.scale_height", "> 0"),
    (_set(("planet", "mu"), -4e13), "planet.mu", "> 0"),
    (_set(("planet", "radius"), 0), "planet.radius", "> 0"),
    # negative diameters, stiffness, damping, areas, cd, unstretched, rho_ref
    (_set(("tether", "segments", 1, "diameter"), -1e-3), "tether.segments[1].diameter", ">= 0"),
    (_set(("tether", "segments", 1, "stiffness"), -1.0), "tether.segments[1].stiffness", ">= 0"),
    (_set(("tether", "segments", 1, "damping"), -1.0), "tether.segments[1].damping", ">= 0"),
    (_set(("tether", "segments", 1, "unstretched"), -1.0), "tether.segments[1].unstretched",
     ">= 0"),
    (_set(("probe", "sphere", "area"), -1.0), "probe.sphere.area", ">= 0"),
    (_set(("probe", "plate", "area"), -1.0), "probe.plate.area", ">= 0"),
    (_set(("probe", "sphere", "cd"), -1.0), "probe.sphere.cd", ">= 0"),
    (_set(("tether", "cd"), -2.2), "tether.cd", ">= 0"),
    (_set(("atmosphere", "rho_ref"), -1e-9), "atmosphere.rho_ref", ">= 0"),
    # inertia: not symmetric beyond 1e-9 relative; not positive definite
    (_set(("probe", "inertia", 0, 1), 10.0 * (1 + 1e-6)), "probe.inertia", "not symmetric"),
    # eigenvalues of [[1,2],[2,1]] block are 3 and -1: indefinite
    (_set(("probe", "inertia"), [[1.0, 2.0, 0.0], [2.0, 1.0, 0.0], [0.0, 0.0, 1.0]]),
     "probe.inertia", "not symmetric positive definite"),
    (_set(("orbiter", "inertia"), [1.0, 0.0, 1.0]), "orbiter.inertia",
     "not symmetric positive definite"),
    # zero plate normal, no rods, unknown atmosphere
    (_set(("probe", "plate", "normal"), [0.0, 0.0, 0.0]), "probe.plate.normal", "zero"),
    (_set(("tether", "segments"), []), "tether.segments", "at least one rod"),
    (_set(("atmosphere", "kind"), "mars-gram"), "atmosphere.kind", "exponential"),
    # tether given both ways
    (_set(("tether", "uniform"), {}), "tether.cd", "not allowed next to tether.uniform"),
]


@pytest.mark.parametrize(("mutate", "field", "phrase"), BAD, ids=[b[1] for b in BAD])
def test_bad_input_names_the_field(mutate, field, phrase):
    raw = base()
    mutate(raw)
    with pytest.raises(ModelError) as info:
        validate(raw)
    msg = str(info.value)
    assert isinstance(info.value, ValueError)
    assert msg.startswith(field + ":"), msg
    assert phrase in msg, msg
    assert "; " in msg, f"no fix suggested: {msg}"


def test_base_is_valid():
    # The mutations above start from a valid dict, so each failure is the mutation's.
    validate(base())


def test_not_spd_message_lists_eigenvalues():
    raw = base()
    raw["probe"]["inertia"] = [[1.0, 2.0, 0.0], [2.0, 1.0, 0.0], [0.0, 0.0, 1.0]]
    with pytest.raises(ModelError, match=r"eigenvalues \[.*-1\..*3\."):
        validate(raw)


def test_not_a_mapping():
    with pytest.raises(ModelError, match="expected a table"):
        validate([1, 2])


# --------------------------------------------------------------------------
# Uniform tether
# --------------------------------------------------------------------------

PAPER = dict(length=21.05e3, diameter=1.472e-3, youngs_modulus=230e9, damping_ratio=0.05)


def test_uniform_mass_length_stiffness_damping_by_hand():
    t = uniform_tether(mass=64.47, n_rods=3, **PAPER)
    segs = t["segments"]
    assert t["cd"] == 2.2 and len(segs) == 3
    assert sum(s["mass"] for s in segs) == pytest.approx(64.47, rel=1e-15)
    assert sum(s["length"] + s["unstretched"] for s in segs) == pytest.approx(21.05e3, rel=1e-15)
    # By hand: A = pi (1.472e-3)^2 / 4 = 0.785398 * 2.166784e-6 = 1.701788e-6 m^2,
    # k = E A / (L/3) = 230e9 * 1.701788e-6 / 7016.667 = 391411.3 / 7016.667 = 55.7831 N/m.
    area = math.pi * 1.472e-3**2 / 4
    assert area == pytest.approx(1.701788e-6, rel=1e-6)
    for s in segs:
        assert s["mass"] == pytest.approx(21.49, rel=1e-12)
        assert s["length"] == pytest.approx(7016.666666666667, rel=1e-15)
        assert s["unstretched"] == 0.0
        assert s["diameter"] == 1.472e-3
        assert s["stiffness"] == pytest.approx(55.7831, rel=1e-5)
        # No end_mass: m_eff = m_i = 21.49, c = 2 * 0.05 * sqrt(55.7831 * 21.49)
        # = 0.1 * sqrt(1198.78) = 0.1 * 34.6234 = 3.46234 N s/m.
        assert s["damping"] == pytest.approx(3.46234, rel=1e-5)


def test_uniform_density_and_unstretched_fraction():
    t = uniform_tether(density=1800.0, n_rods=4, unstretched_fraction=0.25, cd=1.5, **PAPER)
    segs = t["segments"]
    # Mass = 1800 * 1.701788e-6 * 21050 = 64.4808 kg (Table 1: 64.47).
    assert sum(s["mass"] for s in segs) == pytest.approx(64.4808, rel=1e-5)
    # y = 21050 * 0.75 / 4 = 3946.875 m, u = 21050 * 0.25 / 4 = 1315.625 m.
    assert segs[0]["length"] == pytest.approx(3946.875, rel=1e-15)
    assert segs[0]["unstretched"] == pytest.approx(1315.625, rel=1e-15)
    # k = E A / (y + u) = 391411.3 / 5262.5 = 74.3774 N/m.
    assert segs[0]["stiffness"] == pytest.approx(74.3774, rel=1e-5)
    assert t["cd"] == 1.5


def test_uniform_end_mass_gives_damping_ratio_of_axial_mode():
    t = uniform_tether(mass=64.47, n_rods=3, end_mass=(1000.0, 1000.0), **PAPER)
    s = t["segments"][0]
    # m_r = 500 kg, m_eff = 3 * 500: c = 0.1 * sqrt(55.7831 * 1500) = 0.1 * sqrt(83674.6)
    # = 0.1 * 289.266 = 28.9266 N s/m.
    assert s["damping"] == pytest.approx(28.9266, rel=1e-5)
    # The series chain (k/3, c/3) between the end bodies: zeta = c/(2 sqrt(k m_r)) = 0.05.
    k_tot, c_tot = s["stiffness"] / 3, s["damping"] / 3
    assert c_tot / (2 * math.sqrt(k_tot * 500.0)) == pytest.approx(0.05, rel=1e-12)
    # A scalar end_mass is the reduced mass itself.
    t2 = uniform_tether(mass=64.47, n_rods=3, end_mass=500.0, **PAPER)
    assert t2["segments"][0]["damping"] == pytest.approx(s["damping"], rel=1e-15)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        (dict(n_rods=3), "mass"),  # neither mass nor density
        (dict(n_rods=3, mass=64.0, density=1800.0), "mass"),  # both
        (dict(n_rods=0, mass=64.0), "n_rods"),
        (dict(n_rods=2.0, mass=64.0), "n_rods"),
        (dict(n_rods=True, mass=64.0), "n_rods"),
        (dict(n_rods=3, mass=-1.0), "mass"),
        (dict(n_rods=3, density=0.0), "density"),
        (dict(n_rods=3, mass=64.0, unstretched_fraction=1.0), "unstretched_fraction"),
        (dict(n_rods=3, mass=64.0, end_mass=(1000.0, 0.0)), "end_mass"),
        (dict(n_rods=3, mass=64.0, cd=-1.0), "cd"),
    ],
)
def test_uniform_bad_arguments(kwargs, field):
    with pytest.raises(ModelError) as info:
        uniform_tether(**PAPER, **kwargs)
    assert str(info.value).startswith(field + ":"), str(info.value)


def test_too_many_rods_is_refused_before_any_allocation():
    """More than MAX_RODS rods is a ModelError in Python and in Rust alike
    (200 000 rods would abort the process allocating a 2.9 TB mass matrix);
    MAX_RODS itself builds and evaluates."""
    from aerotether import _core, mars_aerocapture
    from aerotether.model.layout import MAX_RODS

    assert _core.MAX_RODS == MAX_RODS
    with pytest.raises(ModelError, match=r"^n_rods: 1001 rods; at most 1000"):
        uniform_tether(**PAPER, n_rods=MAX_RODS + 1, mass=64.0)
    with pytest.raises(ModelError, match=r"^n_rods: 1000000000 rods"):  # not built first
        uniform_tether(**PAPER, n_rods=10**9, mass=64.0)
    sc = mars_aerocapture(MAX_RODS)
    assert np.all(np.isfinite(sc.system.rhs(0.0, sc.y0)))
    p = copy.deepcopy(sc.params)
    p["tether"]["segments"].append(dict(p["tether"]["segments"][0]))
    with pytest.raises(ModelError, match=r"^tether\.segments: 1001 segments; at most 1000"):
        validate(p)
    with pytest.raises(ModelError, match=r"tether\.segments: 1001 segments; at most 1000"):
        _core.System(p)  # the extension's own check, without Python's validate


def test_uniform_tether_keyword_mistakes_are_model_errors_naming_the_keyword():
    """A typo, a missing argument or a positional one gets the same named
    ModelError as the [tether.uniform] table's keys do, not a TypeError."""
    with pytest.raises(ModelError, match=r"^lenght: unknown key; did you mean 'length'\?"):
        uniform_tether(**{**PAPER, "lenght": PAPER["length"]}, n_rods=3, mass=64.0)
    with pytest.raises(ModelError, match=r"^n_rods: missing; give the number of rods"):
        uniform_tether(**PAPER, mass=64.0)
    with pytest.raises(ModelError, match=r"^uniform_tether: takes keyword arguments only"):
        uniform_tether(64.0)


def test_uniform_bad_diameter():
    with pytest.raises(ModelError, match=r"^diameter: must be > 0"):
        uniform_tether(mass=1.0, length=1.0, diameter=0.0, youngs_modulus=1.0,
                       damping_ratio=0.0, n_rods=1)


def test_tether_uniform_table_in_validate():
    raw = base()
    raw["tether"] = {"uniform": dict(mass=64.47, n_rods=3, **PAPER)}
    v = validate(raw)
    assert v["tether"] == uniform_tether(mass=64.47, n_rods=3, **PAPER)
    assert validate(v) == v
    raw["tether"]["uniform"]["lenght"] = 1.0
    with pytest.raises(ModelError, match=r"^tether\.uniform\.lenght: .*did you mean 'length'"):
        validate(raw)
    del raw["tether"]["uniform"]["lenght"]
    raw["tether"]["uniform"]["n_rods"] = 0
    with pytest.raises(ModelError, match=r"^tether\.uniform\.n_rods:"):
        validate(raw)


# --------------------------------------------------------------------------
# TOML
# --------------------------------------------------------------------------


def test_minimal_example_loads():
    raw = load_toml(EXAMPLES / "minimal.toml")
    model, extras = split_scenario(raw)
    v = validate(model)
    assert extras == {}
    segs = v["tether"]["segments"]
    assert len(segs) == 3
    # density 1800 kg/m^3 * 1.701788e-6 m^2 * 21.05 km = 64.48 kg (paper Table 1: 64.47 kg)
    assert sum(s["mass"] for s in segs) == pytest.approx(64.48, abs=0.01)
    assert v["orbiter"]["inertia"][1] == [0.0, 1600.0, 0.0]


def test_every_example_validates():
    # Scenario and model files carry [planet]; sweep files (sweep_*.toml) name
    # a base scenario instead and are checked by the sweep tests.
    files = [p for p in sorted(EXAMPLES.glob("*.toml")) if not p.name.startswith("sweep")]
    assert files, "no examples"
    for path in files:
        validate(split_scenario(load_toml(path))[0])


def test_to_toml_round_trip_is_exact(tmp_path):
    v = validate(base())
    text = to_toml(v)
    assert validate(tomllib.loads(text)) == v
    path = tmp_path / "model.toml"
    path.write_text(text)
    assert validate(load_toml(path)) == v
    # Awkward floats survive: shortest repr round-trips.
    raw = base()
    raw["planet"]["rotation_rate"] = (0.1 + 0.2) * 1e-4  # below breakup (1.0e-3 rad/s here)
    raw["atmosphere"]["rho_ref"] = 1.2345678901234567e-300
    raw["probe"]["attach"] = [-0.0, 1e22, -3.3e-7]
    v = validate(raw)
    assert validate(tomllib.loads(to_toml(v))) == v


def test_toml_value_round_trips_every_kind_of_value():
    """The one TOML writer (model, scenario and show-scenario files): what
    tomllib reads back is the value written, bit for bit, numpy scalars and
    arrays included; anything else is refused."""
    import tomllib

    from aerotether.model.tomlio import toml_value

    for v in [True, np.bool_(False), 'a"b\\c', 3, np.int64(-7), 0.1, np.float64(1e-300),
              -0.0, math.inf, -math.inf, 5e-324, [1.0, 2, "x"], np.array([1e-12, 2.5])]:
        back = tomllib.loads(f"x = {toml_value(v)}")["x"]
        expect = v.tolist() if isinstance(v, np.ndarray) else (
            v.item() if isinstance(v, np.generic) else v)
        assert back == expect and type(back) is type(expect), (v, back)
        if isinstance(expect, float):
            assert math.copysign(1.0, back) == math.copysign(1.0, expect)
    assert math.isnan(tomllib.loads(f"x = {toml_value(math.nan)}")["x"])
    with pytest.raises(TypeError, match="cannot write"):
        toml_value({"a": 1})


def test_dict_to_toml_to_dict_for_the_uniform_form():
    raw = base()
    raw["tether"] = {"uniform": dict(density=1800.0, n_rods=5, **PAPER)}
    v = validate(raw)
    assert validate(tomllib.loads(to_toml(raw))) == v


def test_split_scenario_separates_model_from_extras():
    raw = base()
    raw["orbit"] = {"v_inf": 2649.0}
    raw["simulation"] = {"t_end": 600.0}
    model, extras = split_scenario(raw)
    assert set(model) == {"planet", "atmosphere", "probe", "orbiter", "tether"}
    assert extras == {"orbit": {"v_inf": 2649.0}, "simulation": {"t_end": 600.0}}
    model["planet"]["mu"] = 0.0  # deep copies
    assert raw["planet"]["mu"] == 4.2828e13
    with pytest.raises(ModelError, match=r"^orbit: .*split_scenario"):
        validate(raw)


def test_toml_with_extras_round_trip(tmp_path):
    text = to_toml(base()) + '\n[orbit]\nv_inf = 2649.0\n\n[simulation]\nmethod = "DOP853"\n'
    path = tmp_path / "scenario.toml"
    path.write_text(text)
    model, extras = split_scenario(load_toml(path))
    assert validate(model) == validate(base())
    assert extras == {"orbit": {"v_inf": 2649.0}, "simulation": {"method": "DOP853"}}


def test_toml_parse_error_names_file_and_line(tmp_path):
    path = tmp_path / "broken.toml"
    path.write_text('[planet]\nmu = 4.2828e13\nradius = = 3397e3\n')
    with pytest.raises(ModelError) as info:
        load_toml(path)
    msg = str(info.value)
    assert "broken.toml:3" in msg, msg
    assert "radius = = 3397e3" in msg, msg


def test_toml_not_utf8(tmp_path):
    path = tmp_path / "latin1.toml"
    path.write_bytes(b'# caf\xe9\n[planet]\n')
    with pytest.raises(ModelError, match="latin1.toml: not UTF-8"):
        load_toml(path)


def test_toml_error_in_values_names_the_field(tmp_path):
    path = tmp_path / "typo.toml"
    text = to_toml(base()).replace("scale_height =", "scale_hieght =")
    path.write_text(text)
    with pytest.raises(ModelError, match=r"^atmosphere\.scale_hieght: .*'scale_height'"):
        validate(load_toml(path))


def test_validate_does_not_mutate_nested_input():
    raw = base()
    snapshot = copy.deepcopy(raw)
    validate(raw)
    assert raw == snapshot
