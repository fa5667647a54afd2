"""``tether.free_end`` (docs/conventions.md §3-4): validation, the canonical
form, the state layout on both sides, and bad input.

Expected values come from the layout as docs/conventions.md §3 writes it
(the label lists below are typed out from that page), not from the code.
"""
from __future__ import annotations

import copy
import warnings

import numpy as np
import pytest
from aerotether import System, _core, validate
from aerotether.errors import ModelError
from aerotether.model.layout import Layout, layout_of, state_labels
from aerotether.model.tomlio import to_toml
from builders import make_params


def _free(free_end, N=2):
    p = make_params(N)
    if free_end != "none":
        del p[free_end]
        p["tether"]["free_end"] = free_end
    return p


def test_labels_of_each_layout_as_the_conventions_write_them():
    assert Layout(2).state_labels()[:15] == [
        "R_p", "phi1", "phi2", "alpha_p1", "alpha_p2", "alpha_p3",
        "alpha_1_1", "alpha_1_2", "x_1", "alpha_2_1", "alpha_2_2", "x_2",
        "alpha_o1", "alpha_o2", "alpha_o3"]
    assert Layout(2, "probe").state_labels()[:12] == [
        "R_f", "phi1", "phi2", "alpha_1_1", "alpha_1_2", "x_1", "alpha_2_1", "alpha_2_2",
        "x_2", "alpha_o1", "alpha_o2", "alpha_o3"]
    assert Layout(2, "orbiter").state_labels()[:11] == [
        "R_p", "phi1", "phi2", "alpha_p1", "alpha_p2", "alpha_p3",
        "alpha_1_1", "alpha_1_2", "x_1", "alpha_2_1", "alpha_2_2"]
    assert Layout(0, "probe").state_labels()[:6] == [
        "R_f", "phi1", "phi2", "alpha_o1", "alpha_o2", "alpha_o3"]
    assert Layout(0, "orbiter").state_labels()[:6] == [
        "R_p", "phi1", "phi2", "alpha_p1", "alpha_p2", "alpha_p3"]
    for N in (0, 1, 3):
        assert Layout(N, "probe").n_coords == 6 + 3 * N
        assert Layout(N, "orbiter").n_coords == (5 + 3 * N if N else 6)
        for fe in ("probe", "orbiter"):
            lab = Layout(N, fe).state_labels()
            n = len(lab) // 2
            assert lab[n:] == [s + "_dot" for s in lab[:n]]
            units = Layout(N, fe).state_units()
            assert units[0] == "m" and units[n] == "m/s"
    # the old signatures keep meaning both end bodies
    assert state_labels(3) == Layout(3, "none").state_labels()
    assert Layout(3, "orbiter").rod_x(2) is None and Layout(3, "orbiter").rod_x(1) == 11
    assert Layout(3, "probe").rod_x(0) == 5 and Layout(3, "probe").orbiter_alpha == (12, 13, 14)


@pytest.mark.parametrize("free_end", ["none", "probe", "orbiter"])
@pytest.mark.parametrize("N", [0, 1, 3])
def test_rust_and_python_layouts_are_one(free_end, N):
    if N == 0 and free_end == "none":
        return
    p = _free(free_end, max(N, 1))
    p["tether"]["segments"] = p["tether"]["segments"][:N]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        s = System.from_dict(p)
    lay = Layout(N, free_end)
    assert s.free_end == free_end and s.layout() == lay == layout_of(s)
    assert s.state_labels() == lay.state_labels()
    assert s.n_coords == lay.n_coords and s.state_size == 2 * lay.n_coords
    import aerotether.reference as ref

    assert ref.System(s.to_dict()).state_labels() == lay.state_labels()
    if free_end != "none":
        assert f"free_end={free_end}" in repr(s._core) and "free end" in repr(s)


def test_canonical_form_keeps_free_end_only_when_set():
    plain = validate(make_params(2))
    assert "free_end" not in plain["tether"]
    explicit = make_params(2)
    explicit["tether"]["free_end"] = "none"
    assert validate(explicit) == plain  # "none" is the default, written nowhere
    for fe in ("probe", "orbiter"):
        v = validate(_free(fe))
        assert v["tether"]["free_end"] == fe and fe not in v
        assert validate(v) == v  # a fixed point


def test_uniform_tether_with_a_free_end():
    p = make_params(2)
    del p["probe"]
    p["tether"] = {"uniform": {"length": 2000.0, "diameter": 1e-3, "youngs_modulus": 1e11,
                               "damping_ratio": 0.0, "n_rods": 4, "mass": 10.0},
                   "free_end": "probe"}
    v = validate(p)
    assert len(v["tether"]["segments"]) == 4 and v["tether"]["free_end"] == "probe"


@pytest.mark.parametrize("free_end", ["probe", "orbiter"])
def test_toml_round_trip(free_end, tmp_path):
    p = _free(free_end)
    path = tmp_path / "m.toml"
    path.write_text(to_toml(p))
    assert System.from_toml(path).to_dict() == validate(p)
    lone = copy.deepcopy(p)
    lone["tether"]["segments"] = []
    path.write_text(to_toml(lone))
    assert System.from_toml(path).n_rods == 0


# --------------------------------------------------------------------------
# bad input: a ModelError naming the key
# --------------------------------------------------------------------------
def test_unknown_free_end_names_the_key_and_the_choices():
    p = make_params(2)
    p["tether"]["free_end"] = "top"
    with pytest.raises(ModelError, match=r"^tether\.free_end: .*'top'.*\"none\".*\"probe\".*\"orbiter\""):
        validate(p)
    p["tether"]["free_end"] = 3
    with pytest.raises(ModelError, match=r"^tether\.free_end"):
        validate(p)
    # the Rust side refuses it too (a canonical dict edited by hand)
    v = validate(make_params(2))
    v["tether"]["free_end"] = "top"
    with pytest.raises(ModelError, match=r"tether\.free_end.*\"none\""):
        _core.System(v)


@pytest.mark.parametrize("free_end", ["probe", "orbiter"])
def test_a_section_at_the_free_end_is_refused(free_end):
    p = make_params(2)
    p["tether"]["free_end"] = free_end
    with pytest.raises(ModelError, match=rf"^{free_end}: not allowed with tether\.free_end"):
        validate(p)
    v = validate(_free(free_end))
    v[free_end] = copy.deepcopy(make_params(2)[free_end])
    with pytest.raises(ModelError, match=rf"{free_end}: not allowed with tether\.free_end"):
        _core.System(v)


@pytest.mark.parametrize("free_end", ["probe", "orbiter"])
def test_the_other_body_is_still_required(free_end):
    other = "orbiter" if free_end == "probe" else "probe"
    p = _free(free_end)
    del p[other]
    with pytest.raises(ModelError, match=rf"^{other}: missing"):
        validate(p)


def test_no_rods_needs_a_free_end():
    p = make_params(1)
    p["tether"]["segments"] = []
    with pytest.raises(ModelError, match=r"^tether\.segments: .*free_end"):
        validate(p)
    v = validate(make_params(1))
    v["tether"]["segments"] = []
    with pytest.raises(ModelError, match=r"tether\.segments"):
        _core.System(v)


def test_states_of_the_wrong_layout_are_refused_naming_y():
    s = System.from_dict(_free("orbiter", 2))
    with pytest.raises(ModelError, match=r"^y"):
        s.rhs(0.0, np.zeros(2 * (9 + 3 * 2)))
    with pytest.raises(ModelError, match=r"R_f"):
        System.from_dict(_free("probe", 2)).rhs(0.0, np.full(2 * 12, np.nan))


def test_initial_state_from_an_orbit_refuses_a_free_end():
    from aerotether.geometry.initial import initial_state
    from builders import ORBIT, R_CM

    with pytest.raises(ModelError, match=r"^tether\.free_end = 'probe'"):
        initial_state(System.from_dict(_free("probe")), ORBIT, R_CM, 0.0, 0.0)


def test_guards_name_the_free_foot():
    s = System.from_dict(_free("probe", 2))
    y = np.zeros(s.state_size)
    y[0] = -1.0
    with pytest.raises(ModelError, match=r"^y\[0\] \(R_f\): the free foot's distance"):
        s.rhs(0.0, y)
    y[0] = 7e6
    y[2] = np.pi / 2
    with pytest.raises(ModelError, match=r"^the chain's free foot over a pole"):
        s.energy(y)
    with pytest.raises(ModelError, match=r"^the chain's free foot over a pole"):
        s.rhs(0.0, y)
