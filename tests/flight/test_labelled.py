"""A trajectory as labelled data (aerotether.flight.labelled): to_xarray,
the file save() writes (through xarray, and without it), the state at any
time (``sol``) and the OdeResult fields.

Expected values come from the state layout (docs/conventions.md §3: the
probe's radius is the state's R_p, a spring's tension is k x + c ẋ of its
stretch entries), from the run's own samples and event records, and, for
``sol``, from the engine's own dense output (``t_eval``): DOP853's
interpolant is of order 7, one below the step's, and its error is not
what the step control bounds, so the two agree to a few tens of the
tolerance's units (atol + rtol |y|); 11 is measured on the Mars pass.
"""

from __future__ import annotations

import sys

import numpy as np
import pytest
from aerotether.errors import IntegrationError, ModelError
from aerotether.flight.labelled import event_variable
from aerotether.flight.trajectory import Trajectory
from aerotether.scenarios.presets import mars_aerocapture

xr = pytest.importorskip("xarray")


@pytest.fixture(scope="module")
def mars():
    return mars_aerocapture(n_rods=3)


@pytest.fixture(scope="module")
def traj(mars):
    return mars.run(engine="rust", n_output=120)  # ends at atmosphere exit


def test_the_state_is_under_a_labelled_coordinate(traj):
    ds = traj.to_xarray()
    assert list(ds["state"].values) == traj.state_labels
    np.testing.assert_array_equal(ds["y"].values, traj.y)
    np.testing.assert_array_equal(ds["y"].sel(state="x_2").values, traj["x_2"])
    assert ds["state_units"].sel(state="R_p").item() == "m"
    assert ds["state_units"].sel(state="phi1_dot").item() == "rad/s"
    assert list(ds["rod"].values) == [1, 2, 3]


def test_every_variable_has_units_and_the_derived_ones_are_right(traj):
    ds = traj.to_xarray()
    for name, var in ds.data_vars.items():
        assert var.attrs.get("units") and var.attrs.get("long_name"), name
    R = traj.params["planet"]["radius"]
    np.testing.assert_allclose(ds["radius_probe"].values, traj["R_p"], rtol=1e-13)
    np.testing.assert_allclose(ds["altitude_probe"].values, traj["R_p"] - R, rtol=0, atol=1e-6)
    n = traj.y.shape[0] // 2
    for i, s in enumerate(traj.params["tether"]["segments"]):
        want = s["stiffness"] * traj[f"x_{i + 1}"] + s["damping"] * traj.y[n + 8 + 3 * i]
        np.testing.assert_allclose(ds["tension"].sel(rod=i + 1).values, want, rtol=1e-12,
                                   atol=1e-9)
    assert ds["cm_e"].values[-1] == pytest.approx(0.9992, abs=5e-5)  # the paper's capture
    for name in ("cm_i", "rod_in_plane", "probe_euler_321", "probe_q", "probe_rho_v3",
                 "energy", "altitude_tether_min", "orbiter_wind"):
        assert name in ds, name
    assert ds["probe_q"].attrs["units"] == "Pa" and ds["cm_i"].attrs["units"] == "rad"


def test_events_are_keyed_by_name(traj):
    ds = traj.to_xarray()
    assert "atmosphere_exit" in traj.message
    exit_t = traj.events["atmosphere_exit"]
    np.testing.assert_array_equal(ds["event_atmosphere_exit"].values, exit_t)
    np.testing.assert_array_equal(ds["event_atmosphere_exit_state"].values,
                                  traj.event_states["atmosphere_exit"])
    assert not [k for k in ds.variables if k.startswith("event_") and k[6:7].isdigit()]
    assert event_variable("user:0") == "event_user_0"


def test_the_file_is_the_dataset_and_loads_back(traj, tmp_path):
    path = tmp_path / "run.nc"
    traj.save(path)
    with xr.open_dataset(path) as plain:  # xarray alone, no aerotether
        xr.testing.assert_identical(plain.load(), traj.to_xarray())
    back = Trajectory.load(path)
    np.testing.assert_array_equal(back.t, traj.t)
    np.testing.assert_array_equal(back.y, traj.y)
    assert back.events.keys() == traj.events.keys()
    for k in traj.events:
        np.testing.assert_array_equal(back.events[k], traj.events[k])
        np.testing.assert_array_equal(back.event_states[k], traj.event_states[k])
    assert (back.status, back.message, back.scenario) == (traj.status, traj.message,
                                                         traj.scenario)
    assert back.nfev == traj.nfev and back.params == traj.params


def test_without_xarray_the_same_file(traj, tmp_path, monkeypatch):
    with_xr = tmp_path / "xr.nc"
    traj.save(with_xr)
    monkeypatch.setitem(sys.modules, "xarray", None)  # import xarray fails
    without = tmp_path / "plain.nc"
    traj.save(without)
    with pytest.raises(ImportError, match="needs xarray"):
        traj.to_xarray()
    monkeypatch.undo()
    with xr.open_dataset(with_xr) as a, xr.open_dataset(without) as b:
        xr.testing.assert_identical(a.load(), b.load())
    back = Trajectory.load(without)
    np.testing.assert_array_equal(back.y, traj.y)


def test_a_failing_derived_quantity_still_saves_the_rest(traj, tmp_path, monkeypatch):
    from aerotether.flight import labelled

    def broken(traj, an):
        raise FloatingPointError("a singular frame")

    monkeypatch.setitem(labelled._DERIVED, "elements", broken)
    path = tmp_path / "s.nc"
    traj.save(path)
    back = Trajectory.load(path)
    np.testing.assert_array_equal(back.y, traj.y)
    with xr.open_dataset(path) as ds:
        assert "elements: FloatingPointError: a singular frame" in ds.attrs["derived_errors"]
        assert "cm_e" not in ds and "tension" in ds and "altitude_probe" in ds


def test_an_old_file_still_loads():
    from pathlib import Path

    old = Path(__file__).resolve().parents[1] / "data" / "v0.1" / "mars_v0.1.nc"
    traj = Trajectory.load(old)
    np.testing.assert_array_equal(traj.y, np.load(old.with_name("mars_v0.1_y.npy")))


# --- OdeResult fields -------------------------------------------------------------------
def test_ode_result_fields(traj, mars):
    assert traj.success and traj.status == 1 and "atmosphere_exit" in traj.message
    assert traj.nfev == traj.settings["nfev"] > traj.t.size
    assert [len(t) for t in traj.t_events] == [len(v) for v in traj.events.values()]
    (k,) = [i for i, name in enumerate(traj.events) if name == "atmosphere_exit"]
    np.testing.assert_array_equal(traj.y_events[k][0], traj.event_states["atmosphere_exit"][:, 0])
    short = mars.run(engine="scipy", t_end=5.0)
    assert short.success and short.status == 0 and short.nfev > 0
    with pytest.raises(IntegrationError) as info:
        mars.run(engine="rust", max_steps=20)
    assert not info.value.trajectory.success and info.value.trajectory.status == -1


# --- sol: the state at any time ---------------------------------------------------------
@pytest.mark.parametrize("engine", ["scipy", "rust"])
def test_sol_is_the_engines_dense_output(mars, engine):
    run = mars.run(engine=engine)  # a sample at every accepted step
    mid = 0.5 * (run.t[200:230] + run.t[201:231])
    got = run.sol(mid)
    ref = mars.run(engine=engine, t_eval=mid)
    want = ref.y[:, np.isin(ref.t, mid)]
    assert got.shape == want.shape == (run.y.shape[0], mid.size)
    scale = np.asarray(run.settings["atol"])[:, None] + run.settings["rtol"] * np.abs(want)
    assert np.max(np.abs(got - want) / scale) < 50.0
    # at a sample: the sample itself; one time: one state
    np.testing.assert_array_equal(run.sol(run.t[17]), run.y[:, 17])
    assert run.sol(float(mid[0])).shape == (run.y.shape[0],)


def test_sol_of_a_loaded_file_is_the_same(traj, tmp_path):
    path = tmp_path / "r.nc"
    traj.save(path)
    back = Trajectory.load(path)
    t = np.linspace(traj.t[0], traj.t[-1], 7)
    np.testing.assert_allclose(back.sol(t), traj.sol(t), rtol=1e-13, atol=0)


def test_sol_outside_the_run_names_the_time(traj):
    with pytest.raises(ModelError, match=r"sol: t = .* outside the run's"):
        traj.sol(traj.t[-1] + 1.0)
    with pytest.raises(ModelError, match="outside"):
        traj.sol([0.0, np.nan])
