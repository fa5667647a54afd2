"""The Rust-native engine against the scipy engine, and the parallel batch
(aerotether.flight: simulation, rust_engine, scipy_engine, events, batch;
the batch as the sweeps use it, aerotether.studies.sweeps.run / drivers).

`simulate(..., engine="rust")` runs the whole trajectory in the Rust DOP853
(`rust/flight/`, `rust/ode/`) with `simulate`'s built-in events computed in
Rust; `engine="scipy"` steps scipy's DOP853 on the same Rust rhs with the
events in Python (`aerotether.flight.events._Radii`, an independent
implementation of the radii). Both are scipy's algorithm, so the expected
values are the scipy engine's own results on the same scenario.

Tolerances: the engines sum in different orders (numpy's BLAS against
plain Rust loops, tests/flight/test_dop853.py), so they take the same steps only
to rounding amplified over the flight; the bounds here hold on any CPU and
BLAS: event times within 1e-6 s (rounding gives ~1e-12 s), final and grid
states within 1e-8 of each component's range (rtol is 1e-9), nfev and step
counts within 5 %, eccentricity within 1e-6, sampled extrema (lowest
altitudes, peak tension: taken over different steps) within 50 m and 1e-2
relative, tensions at one state within 1e-6 relative. Batch versus single
runs and 1 versus 2 threads run the same code on the same inputs, so those
are compared bit for bit.
"""

from __future__ import annotations

import itertools
import math
import os
import sys
import time

import numpy as np
import pytest
from aerotether import _core, scenarios
from aerotether.studies import sweeps
from aerotether.studies.sweeps import drivers as sweep_drivers
from aerotether.studies.sweeps import run as sweep_run
from aerotether.errors import IntegrationError, RunWarning
from aerotether.model.uniform import uniform_tether
from aerotether.scenarios.scenario import Scenario
from aerotether.flight import simulate, simulate_batch, simulate_scenarios

EVENT_DT = 1e-6  # s
STATE_TOL = 1e-8  # of each component's range
COUNT_RTOL = 0.05  # nfev, accepted steps
#: Extrema over the output samples (the accepted steps): the two engines'
#: steps fall at slightly different times, so their sampled minima and
#: maxima agree to how far a step moves (~1e-3 relative for the tension).
TOL_ALT, TOL_TENSION = 50.0, 1e-2  # m, relative


def run(sc: Scenario, engine: str, **over):
    """`sc.run()` with one engine (the scenario's settings, `over` on top)."""
    return sc.run(engine=engine, **over)


def mars(**sim) -> Scenario:
    sc = scenarios.mars_aerocapture(3)
    return sc.replace(simulation=sim) if sim else sc


def vacuum_spin() -> Scenario:
    """A 2 km two-rod tether spinning at 0.01 rad/s on a circular 400 km
    Earth orbit, no atmosphere (the values of examples/vacuum_spin.toml).
    rtol = 1e-10: the tension changes slowly (~0.01 N/s), so its events'
    times are only as good as the tension (1e-8 N at rtol 1e-9 gives 1e-6 s
    on another BLAS; 1e-10 keeps that at ~1e-7 s)."""
    params = {
        "planet": {"mu": 3.986004418e14, "radius": 6378.137e3, "rotation_rate": 7.2921159e-5},
        "probe": {"mass": 100.0, "inertia": [[20.0, 0, 0], [0, 20.0, 0], [0, 0, 20.0]],
                  "attach": [0.5, 0.0, 0.0]},
        "orbiter": {"mass": 200.0, "inertia": [[50.0, 0, 0], [0, 50.0, 0], [0, 0, 50.0]],
                    "attach": [0.5, 0.0, 0.0]},
        "tether": uniform_tether(density=1500.0, length=2000.0, diameter=1e-3,
                                 youngs_modulus=100e9, damping_ratio=0.05,
                                 end_mass=(100.0, 200.0), n_rods=2),
    }
    orbit = {"kind": "elliptic", "r_periapsis": 6778.137e3, "r_apoapsis": 6778.137e3,
             "inclination": math.radians(51.6), "raan": 0.0, "arg_periapsis": 0.0}
    initial = {"r_cm": 6778.137e3, "alpha0": 0.0, "alpha_dot0": 0.01}
    return Scenario(params=params, orbit=orbit, initial=initial,
                    simulation={"t_end": 600.0, "rtol": 1e-10, "tension_limit": 16.4})


def dive(dv: float = 3000.0) -> tuple[Scenario, np.ndarray]:
    """The Mars preset with its radial speed lowered by `dv` m/s: it hits
    the surface within a few minutes."""
    sc = mars()
    y0 = sc.y0
    y0[len(y0) // 2] -= dv
    return sc, y0


def assert_same_trajectory(r, s):
    """Everything simulate promises, engine against engine; the step
    sequence itself (nfev, number of steps) to COUNT_RTOL and, on an output
    grid, the same sample times (the last one the terminal event's, to
    EVENT_DT)."""
    assert r.status == s.status
    # "terminal event 'x' at t = 571.034383 s": the time printed to 1e-6 s
    assert r.message.split(" at t =")[0] == s.message.split(" at t =")[0]
    assert r.settings["engine"] == "rust" and s.settings["engine"] == "scipy"
    assert r.settings.keys() == s.settings.keys()
    for key in ("events", "rtol", "atol", "t_span", "atmosphere_top", "tension_limit",
                "stop_on_exit", "n_output", "max_step", "state_labels", "method"):
        assert r.settings[key] == s.settings[key], key
    assert list(r.events) == list(s.events)
    for name in s.events:
        assert r.events[name].shape == s.events[name].shape, name
        np.testing.assert_allclose(r.events[name], s.events[name], rtol=0, atol=EVENT_DT,
                                   err_msg=name)
        assert r.event_states[name].shape == s.event_states[name].shape
    for key in ("nfev", "n_steps"):
        assert abs(r.settings[key] - s.settings[key]) <= COUNT_RTOL * s.settings[key], key
    if s.settings["n_output"] is not None:
        assert r.t.shape == s.t.shape
        np.testing.assert_array_equal(r.t[:-1], s.t[:-1])
        assert abs(r.t[-1] - s.t[-1]) <= EVENT_DT
    assert r.y.shape[0] == s.y.shape[0]


def metrics(sc, traj):
    return sweeps.measure(sc, traj)


# --- single runs: Rust engine vs scipy engine ------------------------------------


@pytest.fixture(scope="module")
def mars_pair():
    sc = mars()
    return sc, run(sc, "rust"), run(sc, "scipy")


def test_mars_preset_matches_scipy_engine(mars_pair):
    """Atmosphere exit (terminal: the preset stops on exit) and the tension
    limit events, final e, lowest altitudes and peak tension."""
    sc, r, s = mars_pair
    assert s.status == 1 and s.message.startswith("terminal event 'atmosphere_exit'")
    assert s.events["atmosphere_exit"].size == 1 and s.events["tension_limit"].size >= 1
    assert_same_trajectory(r, s)
    assert r.t[-1] == r.events["atmosphere_exit"][-1]
    mr, ms = metrics(sc, r), metrics(sc, s)
    assert abs(mr["e_final"] - ms["e_final"]) <= 1e-6
    assert 0.99 < ms["e_final"] < 1.0  # captured (the calibrated preset: 0.9992)
    # lowest altitudes and the peak tension are extrema over the output
    # samples (the accepted steps), which fall at different times
    for key in ("min_alt_probe", "min_alt_orbiter"):
        assert abs(mr[key] - ms[key]) <= TOL_ALT, key
    assert mr["peak_tension"] == pytest.approx(ms["peak_tension"], rel=TOL_TENSION)
    scale = np.abs(s.y).max(axis=1)
    assert np.max(np.abs(r.y[:, -1] - s.y[:, -1]) / scale) <= STATE_TOL


def test_mars_exit_recorded_when_not_terminal():
    """stop_on_exit=False: atmosphere_exit is recorded, the run goes on to t_end."""
    sc = mars(t_end=700.0, stop_on_exit=False)
    r, s = run(sc, "rust"), run(sc, "scipy")
    assert s.status == 0 and s.events["atmosphere_exit"].size == 1
    assert_same_trajectory(r, s)
    assert r.t[-1] == s.t[-1] == 700.0


def test_mars_on_an_output_grid():
    """n_output: the same samples, the terminal event as the last one."""
    sc = mars()
    r, s = run(sc, "rust", n_output=101), run(sc, "scipy", n_output=101)
    assert_same_trajectory(r, s)
    assert r.t[-1] == r.events["atmosphere_exit"][0]
    assert np.all(np.diff(r.t) > 0) and r.t.size < 101  # stopped before t_end
    scale = np.abs(s.y).max(axis=1, keepdims=True)
    assert np.max(np.abs(r.y - s.y) / scale) <= STATE_TOL


def test_vacuum_spinning_tether_matches_scipy_engine():
    sc = vacuum_spin()
    # the spin starts at 17.0 N, above the 16.4 N limit: both engines say so
    with pytest.warns(RunWarning, match="tension_limit: a spring is at 17.0 N at the start"):
        r = run(sc, "rust")
    with pytest.warns(RunWarning, match="tension_limit: a spring is at 17.0 N at the start"):
        s = run(sc, "scipy")
    assert s.status == 0 and "atmosphere_exit" not in s.events
    # the spin tension oscillates between 15.9 and 17.0 N: 16.4 N is crossed
    # steeply (a limit near an extremum would make the event time ill-conditioned)
    assert s.events["tension_limit"].size >= 1
    assert_same_trajectory(r, s)
    # to 1e-9 of each component's range, or 100 atol where atol (not rtol)
    # limits the accuracy (the stretch rates of the tiny axial oscillation)
    bound = 1e-9 * np.abs(s.y).max(axis=1) + 100 * np.asarray(s.settings["atol"])
    assert np.all(np.abs(r.y[:, -1] - s.y[:, -1]) <= bound)
    tr = np.max(sc.system.spring_tensions(r.y[:, -1]))
    ts = np.max(sc.system.spring_tensions(s.y[:, -1]))
    assert tr == pytest.approx(ts, rel=1e-6)


def test_impact_matches_scipy_engine():
    sc, y0 = dive()
    kw = {"rtol": 1e-9, "tension_limit": sc.simulation["tension_limit"]}
    r = simulate(sc.system, y0, (0.0, 600.0), engine="rust", **kw)
    s = simulate(sc.system, y0, (0.0, 600.0), **kw)
    assert s.status == 1 and "impact" in s.message
    assert_same_trajectory(r, s)
    hit = [k for k, v in s.events.items() if k.startswith("impact") and v.size]
    assert hit and [k for k, v in r.events.items() if k.startswith("impact") and v.size] == hit
    assert metrics(sc, r)["outcome"] == metrics(sc, s)["outcome"] == "impact"


def pole_state():
    """The Mars state moved 2 mrad from the pole, heading into it at
    0.01 rad/s with 5 % of its longitude rate: the rhs meets the
    |cos phi2| < 1e-6 guard within a second (where exactly depends on
    rounding: the motion near the singularity is very sensitive)."""
    sc = mars()
    y0 = sc.y0
    n = len(y0) // 2
    y0[2] = math.pi / 2 - 2e-3
    y0[n + 1] *= 0.05
    y0[n + 2] = 1e-2
    return sc, y0


def test_model_error_mid_flight_keeps_the_partial_trajectory_like_scipy():
    sc, y0 = pole_state()
    errs = {}
    for engine in ("rust", "scipy"):
        with pytest.raises(IntegrationError, match="integration failed at t = .* s: "
                           "ModelError: probe over a pole") as ei:
            simulate(sc.system, y0, (0.0, 60.0), rtol=1e-9, engine=engine)
        errs[engine] = ei.value
    r, s = errs["rust"].trajectory, errs["scipy"].trajectory
    assert r.status == s.status == -1
    assert r.message.startswith("probe over a pole") and s.message.startswith("probe over a pole")
    assert r.t.size > 3 and s.t.size > 3 and np.all(np.isfinite(r.y))


def test_failure_at_the_start_like_scipy():
    sc, y0 = pole_state()
    y0[2] = math.pi / 2  # on the pole
    for engine in ("rust", "scipy"):
        with pytest.raises(IntegrationError, match="could not start.*pole") as ei:
            simulate(sc.system, y0, (0.0, 60.0), engine=engine)
        assert ei.value.trajectory.status == -1


def test_user_events_match_the_scipy_engine():
    """User event functions (scipy's protocol: direction, terminal) in the Rust
    engine: called back from Rust, located and recorded as the scipy engine
    does (same times to EVENT_DT, same stop), on a grid and on the steps."""
    sc = mars()
    R = sc.params["planet"]["radius"]

    def probe_below_100km(t, y):
        return y[0] - R - 100e3

    probe_below_100km.direction = -1

    def probe_back_at_90km(t, y):  # terminal, on the way up
        return y[0] - R - 90e3

    probe_back_at_90km.direction = 1
    probe_back_at_90km.terminal = True

    def orbiter_spring_stretched(t, y):  # both directions, many crossings
        return y[14] - 46.0

    for n_output in (None, 200):
        kw = dict(rtol=1e-9, stop_on_exit=True, n_output=n_output,
                  events=[probe_below_100km, orbiter_spring_stretched, probe_back_at_90km])
        r = simulate(sc.system, sc.y0, sc.t_span, engine="rust", **kw)
        s = simulate(sc.system, sc.y0, sc.t_span, engine="scipy", **kw)
        assert s.status == 1 and s.message.startswith("terminal event 'probe_back_at_90km'")
        assert s.events["probe_below_100km"].size == 1
        assert s.events["orbiter_spring_stretched"].size >= 2
        assert_same_trajectory(r, s)
        assert r.t[-1] == r.events["probe_back_at_90km"][-1]


def test_a_failing_user_event_keeps_the_partial_trajectory_in_both_engines():
    sc = mars()

    def flaky(t, y):
        if t > 100.0:
            raise ZeroDivisionError("no more")
        return 1.0

    out = {}
    for engine in ("scipy", "rust"):
        with pytest.raises(IntegrationError) as info:
            simulate(sc.system, sc.y0, sc.t_span, engine=engine, rtol=1e-9, events=flaky)
        msg = str(info.value)
        assert "event function 'flaky' raised ZeroDivisionError: no more" in msg, msg
        out[engine] = info.value.trajectory
    r, s = out["rust"], out["scipy"]
    assert r.status == s.status == -1
    # both keep every step up to the one whose events could not be evaluated
    assert 90.0 < s.t[-1] <= 100.0 and 90.0 < r.t[-1] <= 100.0
    assert abs(r.t.size - s.t.size) <= COUNT_RTOL * s.t.size
    assert r.t[0] == s.t[0] == sc.t_span[0]

    def not_a_number(t, y):
        return "high"

    with pytest.raises(IntegrationError, match="not_a_number"):
        simulate(sc.system, sc.y0, (0.0, 10.0), engine="rust", events=not_a_number)


def test_rust_engine_refuses_what_it_cannot_do():
    sc = mars()
    with pytest.raises(ValueError, match="DOP853"):
        simulate(sc.system, sc.y0, (0.0, 10.0), engine="rust", method="RK45")
    with pytest.raises(ValueError, match="engine"):
        simulate(sc.system, sc.y0, (0.0, 10.0), engine="fortran")


def test_progress_with_the_rust_engine(capsys):
    sc = mars()
    traj = simulate(sc.system, sc.y0, (0.0, 50.0), engine="rust", progress=True)
    assert traj.status == 0
    capsys.readouterr()  # a bar or a stderr line, either is fine; it must not raise


def test_core_events_follow_simulates_definitions():
    """integrate_system's events=None list is simulate's built-in list."""
    sc = mars()
    top = 120e3
    res = _core.integrate_system(sc.system._core, sc.y0, 0.0, 1.0, rtol=1e-6,
                                 atmosphere_top=top, tension_limit=1e3)
    assert res["event_names"] == ["impact_probe", "impact_orbiter", "impact_tether",
                                  "atmosphere_exit", "tension_limit"]
    with pytest.raises(ValueError, match="atmosphere_top"):
        _core.integrate_system(sc.system._core, sc.y0, 0.0, 1.0, events=["atmosphere_exit"])


# --- the batch --------------------------------------------------------------------


def members():
    """Three Mars variants (density, entry angle, rods): different systems."""
    base = mars()
    out = [base, base.with_rho_ref(1.2 * scenarios.MARS_RHO_REF),
           scenarios.mars_aerocapture(2).replace(initial={"alpha0": math.radians(300.0)})]
    return out


def batch_args(scs):
    sim = scs[0].simulation
    return ([s.system for s in scs], [s.y0 for s in scs], scs[0].t_span,
            {"rtol": sim["rtol"], "stop_on_exit": True,
             "tension_limit": [s.simulation["tension_limit"] for s in scs]})


def assert_identical(a, b):
    assert a.status == b.status and a.message == b.message
    np.testing.assert_array_equal(a.t, b.t)
    np.testing.assert_array_equal(a.y, b.y)
    assert a.events.keys() == b.events.keys()
    for k in a.events:
        np.testing.assert_array_equal(a.events[k], b.events[k])
        np.testing.assert_array_equal(a.event_states[k], b.event_states[k])
    assert a.settings == b.settings


def test_batch_equals_one_by_one():
    scs = members()
    systems, y0s, span, kw = batch_args(scs)
    out = simulate_batch(systems, y0s, span, **kw)
    assert len(out) == 3
    for sc, got in zip(scs, out):
        assert_identical(got, run(sc, "rust"))


def test_batch_progress_runs_in_chunks_with_the_same_results(capsys, monkeypatch):
    """progress=True runs the members in chunks of 4 per thread (one batch call
    each) and reports them; every member's trajectory is the one the single
    batch call gives, bit for bit."""
    import aerotether.flight.batch as sim_mod

    scs = members()
    systems, y0s, span, kw = batch_args(scs)
    calls = []
    real = sim_mod._core.integrate_batch

    def spy(cores, *a, **k):
        calls.append(len(cores))
        return real(cores, *a, **k)

    monkeypatch.setattr(sim_mod._core, "integrate_batch", spy)
    monkeypatch.setattr(sim_mod.os, "cpu_count", lambda: 1)
    monkeypatch.setitem(sys.modules, "tqdm", None)  # the plain stderr line
    monkeypatch.setitem(sys.modules, "tqdm.auto", None)
    ref = simulate_batch(systems, y0s, span, **kw)
    assert calls == [3]
    out = simulate_batch(systems, y0s, span, progress=True, n_threads=None, **kw)
    assert calls == [3, 3]  # 3 members <= 4 per thread: one chunk
    for a, b in zip(out, ref):
        assert_identical(a, b)
    assert "simulate_batch: 3/3 members" in capsys.readouterr().err
    more = members() + members()
    s2, y2, _, kw2 = batch_args(more)
    calls.clear()
    simulate_batch(s2, y2, span, progress=True, n_threads=1, **kw2)
    assert calls == [4, 2]  # 6 members, chunks of 4 (4 per thread, 1 thread)


@pytest.mark.parametrize("n_threads", [0, -1, 2.0, "4"])
def test_batch_bad_thread_count_is_a_clear_error(n_threads):
    from aerotether.errors import ModelError

    scs = members()
    systems, y0s, span, kw = batch_args(scs)
    with pytest.raises(ModelError, match="n_threads"):
        simulate_batch(systems, y0s, span, n_threads=n_threads, **kw)


def test_batch_member_failures_stay_with_their_member():
    scs = members()
    systems, y0s, span, kw = batch_args(scs)
    _, pole = pole_state()
    systems = systems + [scs[0].system, scs[0].system]
    y0s = y0s + [y0s[0][:-1], pole]  # a bad length; a state that runs into the pole
    kw["tension_limit"] = kw["tension_limit"] + [None, None]
    out = simulate_batch(systems, y0s, span, **kw)
    assert [type(x).__name__ for x in out] == ["Trajectory"] * 3 + ["IntegrationError"] * 2
    assert "y0 has 35 components" in str(out[3]) and out[3].trajectory.t.size == 0
    assert "pole" in str(out[4]) and out[4].trajectory.t.size > 3
    single = simulate_batch(systems[:3], y0s[:3], span, **{**kw, "tension_limit": kw[
        "tension_limit"][:3]})
    for a, b in zip(out[:3], single):
        assert_identical(a, b)
    # the same at the _core level: status -1 and the reason, nothing raised
    res = _core.integrate_batch([s.system._core for s in scs[:1]] * 2,
                                [y0s[0], [float("nan")] * len(y0s[0])], 0.0, 10.0, rtol=1e-6)
    assert [r["status"] for r in res] == [0, -1]
    assert "finite" in res[1]["message"] and res[1]["t"].size == 0


def test_two_threads_equal_one_thread_member_for_member():
    scs = members() * 2
    systems, y0s, span, kw = batch_args(scs)
    one = simulate_batch(systems, y0s, span, n_threads=1, **kw)
    two = simulate_batch(systems, y0s, span, n_threads=2, **kw)
    for a, b in zip(one, two):
        assert_identical(a, b)


def test_simulate_scenarios_honours_each_scenarios_settings():
    """Grouped by settings; an explicit scipy scenario is flown by scipy."""
    a = mars()
    b = mars(t_end=300.0, stop_on_exit=False)
    c = mars(engine="scipy")
    out = simulate_scenarios([a, b, c])
    assert [o.settings["engine"] for o in out] == ["rust", "rust", "scipy"]
    assert_identical(out[0], run(a, "rust"))
    assert_identical(out[1], run(b, "rust"))
    assert out[1].t[-1] == 300.0
    # each trajectory names its own scenario, as Scenario.run's do
    assert [o.scenario["simulation"].get("t_end") for o in out] == [
        s.simulation.get("t_end") for s in (a, b, c)]
    assert out[0].scenario == {"name": a.name, "orbit": a.orbit, "initial": a.initial,
                               "simulation": a.simulation}


# --- sweeps --------------------------------------------------------------------------

GRID = {"orbit.r_periapsis": [3466.8e3, 3478.8e3], "initial.alpha0_deg": [270.0, 290.0]}


def test_sweep_rows_equal_whichever_engine(monkeypatch):
    """The default (auto: the native batch), engine="rust" (one by one) and
    engine="scipy" give the same rows up to integrator differences."""
    base = mars()
    calls = []
    real = sweeps.native_batch

    threads, spans = [], []

    def counting():
        fn = real()

        def batch(scs, n_threads=None, **kw):  # (kw: the sweep's cancel token)
            calls.append(len(scs))
            threads.append(n_threads)
            t0 = time.perf_counter()
            out = fn(scs, n_threads=n_threads, **kw)
            spans.append((t0, time.perf_counter()))
            return out

        return batch

    monkeypatch.setattr(sweep_run, "native_batch", counting)
    auto = sweeps.sweep(base, grid=GRID, progress=False)
    assert calls == [1, 1, 1, 1]  # every member through the batch, each flown on its own
    assert set(threads) == {1}
    if (os.cpu_count() or 1) > 1:  # default: on every core, i.e. flights overlap in time
        spans.sort()
        assert any(b[0] < a[1] for a, b in itertools.pairwise(spans)), spans
    k = len(threads)
    one = sweeps.sweep(base, grid=GRID, progress=False, workers=1)
    assert sum(calls) == 8 and set(threads[k:]) == {1}  # workers=1: the batch on one thread
    cols = [c for c in auto.columns if c != "run_time"]
    assert one[cols].equals(auto[cols])  # same members, same results, bit for bit
    monkeypatch.setattr(sweep_run, "native_batch", real)
    rust = sweeps.sweep(base, grid=GRID, progress=False, engine="rust", workers=1)
    scipy_ = sweeps.sweep(base, grid=GRID, progress=False, engine="scipy", workers=1)
    assert set(scipy_["outcome"]) == {"captured", "escaped"}  # the grid straddles capture
    for df in (auto, rust):
        assert list(df["outcome"]) == list(scipy_["outcome"])
        assert list(df["message"]) == list(scipy_["message"])
        np.testing.assert_allclose(df["e_final"], scipy_["e_final"], rtol=0, atol=1e-6)
        np.testing.assert_allclose(df["t_final"], scipy_["t_final"], rtol=0, atol=EVENT_DT)
        for key in ("min_alt_probe", "min_alt_orbiter"):  # sampled extrema
            np.testing.assert_allclose(df[key], scipy_[key], rtol=0, atol=TOL_ALT)
        np.testing.assert_allclose(df["peak_tension"], scipy_["peak_tension"], rtol=TOL_TENSION)


# members fail on purpose: the sweep warns about them
@pytest.mark.filterwarnings("ignore:sweep. .* failed:aerotether.errors.RunWarning")
def test_sweep_member_failure_in_the_batch_is_an_error_row(monkeypatch):
    """A member that is built but fails in flight (an IntegrationError from
    the batch) is an error row carrying the message, on the one-thread and
    the all-core paths; the other members are unaffected. A member with a bad
    setting (max_step = 0) fails when it is built, as a ModelError naming the
    field, in both engines."""
    base = mars(t_end=100.0)
    real = sweeps.native_batch()

    def batch(scns, n_threads=None, **kw):  # the real batch, with member 0's flight failed
        out = real(scns, n_threads=n_threads, **kw)
        return [IntegrationError("integration failed at t = 1.5 s: boom")
                if abs(sc.initial["alpha0"] - math.radians(279.0)) < 1e-12 else r
                for sc, r in zip(scns, out)]

    monkeypatch.setattr(sweep_run, "native_batch", lambda: batch)
    grid = {"initial.alpha0_deg": [279.0, 280.7, 282.0]}
    for workers in (1, None):
        df = sweeps.sweep(base, grid=grid, progress=False, chunk_size=3, workers=workers)
        assert list(df["outcome"] == "error") == [True, False, False]
        assert df["message"][0] == "IntegrationError: integration failed at t = 1.5 s: boom"
        assert np.isnan(df["e_final"][0]) and np.isfinite(df["e_final"][1:]).all()
    monkeypatch.undo()
    grid = {"simulation.max_step": [0.0, 50.0]}
    auto = sweeps.sweep(base, grid=grid, progress=False, chunk_size=2)
    scipy_ = sweeps.sweep(base, grid=grid, progress=False, engine="scipy", workers=1)
    assert list(auto["outcome"]) == list(scipy_["outcome"])
    assert auto["outcome"][0] == "error"
    for df in (auto, scipy_):
        assert df["message"][0].startswith("ModelError: simulation.max_step: "), df["message"][0]
    assert auto["outcome"][1] != "error"
    assert abs(auto["e_final"][1] - scipy_["e_final"][1]) <= 1e-6
    # a member that cannot be built (bad parameter) on the default all-core
    # path: its error row names the field, the members around it fly
    bad = sweeps.sweep(base, grid={"atmosphere.rho_ref": [1.4e-5, -1.0, 1.5e-5]},
                       progress=False, chunk_size=2)
    assert list(bad["outcome"] == "error") == [False, True, False]
    assert "rho_ref" in bad["message"][1]


def test_all_core_driver_hands_on_whole_chunks_in_order():
    """The all-core driver flies members on several threads, so they land out
    of order; what it hands on (what the checkpoint writes) must still be
    whole chunks, in chunk order, with the serial loop's rows."""
    base = mars()
    # flights of very different lengths so members land out of order
    grid = {"simulation.t_end": [60.0, 2.0, 40.0, 2.5, 3.0, 30.0, 3.5]}  # no repeats
    plan = sweeps.plan_sweep(base, grid=grid)
    chunks = sweep_drivers._chunks(plan, list(range(len(plan))), 2, None, "auto")
    handed = []
    sweep_run._drive_native_pipelined(chunks, handed.append, 2)
    assert [[r["member"] for r in rows] for rows in handed] == [
        [m for m, _ in c.members] for c in chunks]
    serial = [sweeps.run_chunk(c) for c in chunks]
    cols = [k for k in serial[0][0] if k != "run_time"]
    for got, want in zip(handed, serial):
        assert [[r[k] for k in cols] for r in got] == [[r[k] for k in cols] for r in want]


@pytest.mark.skipif(not os.path.isdir("/proc/self/task"), reason="Linux /proc")
def test_a_batch_leaves_no_thread_behind_when_it_returns(mars):
    """The batch's pool threads are joined before the call returns, so the
    very next line (a sweep forking its workers, say) sees the process's
    threads as they were before. Dropping the rayon pool alone only tells
    them to end: with the other core busy, 83 of 300 batches would return
    with a pool thread still listed in /proc/self/task, and a fork right
    after (test_sweep's unguarded-script test) would fail."""
    before = len(os.listdir("/proc/self/task"))
    after = []
    for _ in range(60):
        simulate_batch([mars.system] * 2, [mars.y0] * 2, (0.0, 0.5), n_threads=2)
        after.append(len(os.listdir("/proc/self/task")))
    assert after == [before] * 60
