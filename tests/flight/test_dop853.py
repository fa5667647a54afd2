"""The Rust DOP853 (`rust/ode/`, through ``aerotether._core``) against scipy's,
run side by side; at the end, the tether model in it with the built-in
events (aerotether.flight.events) as solve_ivp events.

Expected values come from `scipy.integrate.solve_ivp(method="DOP853")` on
the same toy problems, implemented here with the same expressions in the
same order as `rust/ode/toy.rs`, so both sides evaluate bit-identical
right-hand sides. Accepted and rejected step counts on the scipy side come
from stepping `scipy.integrate.DOP853` by hand: each attempt costs 12
evaluations and the start 2 (1 with a given first step), so
``rejected = (nfev - 2) / 12 - accepted``.

The two solvers run the same algorithm but do not sum in the same order:
numpy hands scipy's stage sums to a BLAS whose order depends on the
library and the CPU, the Rust sums are plain loops. The error estimate
amplifies a one-ulp difference of a stage into a visible change of the
next step size, so step times agree to rounding amplified by the step
control, not bit for bit. Two levels of agreement, each asserted where it
holds on any CPU and BLAS:

* **Every case** (to tolerance): status and message equal; nfev, accepted
  and rejected counts within 5 %; event counts equal and event times
  within 1e-6 (the problems' time unit); the final state, every output
  state, and every Rust step state against scipy's dense output within
  :func:`state_tol` (below).
* **ROBUST cases** (exactly): nfev, accepted and rejected counts equal,
  and for STATE_ROBUST cases the final state to 1e-12 relative: these are
  cases whose every step decision has a margin that no summation order can
  cross. :func:`step_margins` measures it while scipy integrates: for each
  attempted step it bounds how far the error norm could move under any
  summation order of the error sums (|Δ sum| <= γ_m Σ|terms|, m terms,
  times 10 for the same perturbation reaching the stages) and requires
  ``error_norm = 1`` (accept/reject) to lie 1e4 half-widths away, which
  leaves room for the drift of the stages that earlier steps' rounding
  causes; the final step's clipping to t1 needs a 1e-9 relative margin.
  These cases use moderate tolerances, where the error estimate does not
  cancel ulps into its leading digits.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field

import numpy as np
import pytest
from aerotether import _core
from scipy.integrate import DOP853, solve_ivp

# --- the toy problems, as in rust/ode/toy.rs ---------------------------------

ARENSTORF_MU = 0.012277471
ARENSTORF_Y0 = [0.994, 0.0, 0.0, -2.00158510637908252240537862224]
ARENSTORF_T = 17.0652165601579625588917206249


def arenstorf(t, y, mu=ARENSTORF_MU):
    x, yy, vx, vy = y
    mu1 = 1.0 - mu
    a = x + mu
    b = x - mu1
    r1 = a * a + yy * yy
    r2 = b * b + yy * yy
    d1 = r1 * math.sqrt(r1)
    d2 = r2 * math.sqrt(r2)
    return np.array(
        [vx, vy, x + 2.0 * vy - mu1 * a / d1 - mu * b / d2, yy - 2.0 * vx - mu1 * yy / d1 - mu * yy / d2]
    )


def vanderpol(t, y, mu=5.0):
    x, v = y
    return np.array([v, mu * (1.0 - x * x) * v - x])


def kepler(t, y, mu=1.0):
    x, yy = y[0], y[1]
    r2 = x * x + yy * yy
    r3 = r2 * math.sqrt(r2)
    return np.array([y[2], y[3], -mu * x / r3, -mu * yy / r3])


RHS = {"arenstorf": arenstorf, "vanderpol": vanderpol, "kepler": kepler}
DEFAULT_Y0 = {"arenstorf": ARENSTORF_Y0, "vanderpol": [2.0, 0.0]}


def scipy_event(kind, value, direction, terminal):
    """The scipy twin of a `(kind, value, direction, terminal)` Rust event."""
    if kind == "radius":

        def g(t, y):
            return math.sqrt(y[0] * y[0] + y[1] * y[1]) - value

    else:
        k = int(kind[1:])

        def g(t, y):
            return y[k] - value

    g.direction = direction
    g.terminal = terminal
    return g


# --- cases ----------------------------------------------------------------------


@dataclass
class Case:
    id: str
    problem: str
    t_span: tuple[float, float]
    y0: list[float] | None = None
    rtol: float = 1e-3
    atol: float | list[float] = 1e-6
    max_step: float = math.inf
    first_step: float | None = None
    t_eval: list[float] | None = None
    events: list[tuple[str, float, float, int]] = field(default_factory=list)

    @property
    def y0_(self):
        return self.y0 if self.y0 is not None else DEFAULT_Y0[self.problem]

    def options(self):
        return dict(rtol=self.rtol, atol=self.atol, max_step=self.max_step, first_step=self.first_step)


ECCENTRIC = [1.0, 0.0, 0.0, 0.6]  # apoapsis r = 1, periapsis ~0.22, mu = 1

CASES = [
    Case("arenstorf-default-tol", "arenstorf", (0.0, ARENSTORF_T)),
    Case("arenstorf-1e-6", "arenstorf", (0.0, ARENSTORF_T), rtol=1e-6, atol=1e-9),
    Case("arenstorf-1e-10", "arenstorf", (0.0, ARENSTORF_T), rtol=1e-10, atol=1e-12),
    Case("arenstorf-rtol-floor", "arenstorf", (0.0, ARENSTORF_T), rtol=1e-16, atol=1e-14),
    Case("arenstorf-vector-atol", "arenstorf", (0.0, ARENSTORF_T), rtol=1e-8, atol=[1e-10, 1e-11, 1e-8, 1e-9]),
    Case("arenstorf-max-step", "arenstorf", (0.0, ARENSTORF_T), rtol=1e-7, atol=1e-9, max_step=0.05),
    Case("arenstorf-first-step", "arenstorf", (0.0, ARENSTORF_T), rtol=1e-7, atol=1e-9, first_step=1e-3),
    Case("arenstorf-backwards", "arenstorf", (0.0, -ARENSTORF_T), rtol=1e-9, atol=1e-11),
    Case("vanderpol-1e-8", "vanderpol", (0.0, 20.0), rtol=1e-8, atol=1e-10),
    Case("vanderpol-short-1e-6", "vanderpol", (0.0, 3.0), rtol=1e-6, atol=1e-8),
    Case("kepler-circular-1e-6", "kepler", (0.0, 2 * math.pi), y0=[1.0, 0.0, 0.0, 1.0], rtol=1e-6,
         atol=1e-9),
    Case("vanderpol-loose", "vanderpol", (0.0, 20.0), rtol=1e-2, atol=1e-2),
    # Backwards in time the limit cycle repels and the solution blows up:
    # both solvers must fail at the same step with the same message.
    Case("vanderpol-backwards-blowup", "vanderpol", (20.0, 0.0), y0=[-1.5, 0.8], rtol=1e-7, atol=1e-9),
    Case("vanderpol-backwards-max-step", "vanderpol", (5.0, -3.0), rtol=1e-6, atol=1e-8, max_step=0.3),
    Case(
        "vanderpol-t-eval",
        "vanderpol",
        (0.0, 20.0),
        rtol=1e-9,
        atol=1e-11,
        t_eval=list(np.linspace(0.0, 20.0, 57)),
    ),
    Case(
        "vanderpol-t-eval-backwards",
        "vanderpol",
        (10.0, 0.0),
        rtol=1e-6,
        atol=1e-8,
        t_eval=list(np.linspace(10.0, 0.0, 23)),
    ),
    Case(
        "vanderpol-crossings",
        "vanderpol",
        (0.0, 30.0),
        rtol=1e-8,
        atol=1e-10,
        events=[("y0", 0.0, 0.0, 0), ("y1", 0.0, -1.0, 0), ("y0", 1.0, 1.0, 0)],
    ),
    Case(
        "vanderpol-third-crossing-terminal",
        "vanderpol",
        (0.0, 30.0),
        rtol=1e-8,
        atol=1e-10,
        events=[("y0", 0.0, 0.0, 3), ("y1", 0.0, 0.0, 0)],
    ),
    Case(
        "kepler-periapsis-terminal",
        "kepler",
        (0.0, 20.0),
        y0=ECCENTRIC,
        rtol=1e-10,
        atol=1e-12,
        events=[("radius", 0.4, -1.0, 1)],
    ),
    Case(
        "kepler-radius-both-ways",
        "kepler",
        (0.0, 20.0),
        y0=ECCENTRIC,
        rtol=1e-9,
        atol=1e-12,
        events=[("radius", 0.5, 0.0, 0), ("radius", 0.9, 1.0, 0)],
    ),
    Case(
        "kepler-event-and-t-eval",
        "kepler",
        (0.0, 20.0),
        y0=ECCENTRIC,
        rtol=1e-8,
        atol=1e-10,
        t_eval=list(np.linspace(0.0, 20.0, 41)),
        events=[("radius", 0.3, -1.0, 2), ("y1", 0.0, 0.0, 0)],
    ),
    Case(
        "kepler-backwards-terminal",
        "kepler",
        (0.0, -20.0),
        y0=ECCENTRIC,
        rtol=1e-9,
        atol=1e-11,
        events=[("radius", 0.4, 0.0, 1)],
    ),
]


def run_rust(case: Case):
    return _core.dop853_toy(
        case.problem,
        case.t_span,
        case.y0,
        **case.options(),
        t_eval=case.t_eval,
        events=case.events or None,
    )


def run_scipy(case: Case):
    events = [scipy_event(*e) for e in case.events] or None
    return solve_ivp(
        RHS[case.problem],
        case.t_span,
        case.y0_,
        method="DOP853",
        t_eval=case.t_eval,
        events=events,
        **case.options(),
    )


def scipy_step_counts(case: Case, t_stop: float | None):
    """(accepted, rejected) of scipy's DOP853 stepped by hand up to the end
    or to the step that contains `t_stop` (a terminal event)."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", "At least one element of `rtol` is too small")
        s = DOP853(RHS[case.problem], case.t_span[0], case.y0_, case.t_span[1], **case.options())
    accepted = 0
    while s.status == "running":
        s.step()
        if s.status == "failed":
            break
        accepted += 1
        if t_stop is not None and s.direction * (s.t - t_stop) >= 0:
            break
    start = 1 if case.first_step is not None else 2  # f(t0, y0) [+ select_initial_step]
    attempts, rest = divmod(s.nfev - start, 12)
    assert rest == 0
    return accepted, attempts - accepted


def rel(a, b):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.size == 0 and b.size == 0:
        return 0.0
    return float(np.max(np.abs(a - b) / np.maximum(np.abs(b), 1e-300)))


# --- tolerances -------------------------------------------------------------------

#: Event times: the brief's bound for engine agreement (rounding gives ~1e-12).
EVENT_DT = 1e-6

#: nfev and step counts: another summation order moves individual steps,
#: not the number the tolerance needs (measured on four BLAS kernels: equal,
#: or one rejected step apart, 12 rhs calls of 4142).
COUNT_RTOL = 0.05


def state_tol(case: Case) -> float:
    """How far the two solvers' states may be apart, relative to each
    component's largest value along the way: 1e4 times the effective rtol
    (scipy raises it to 100 eps), at least 1e-12.

    Why: both are DOP853 at the same tolerances; another summation order
    changes no step decision's outcome on most cases (the step counts stay
    equal) but shifts the step sizes by rounding amplified through the
    error estimate, which moves the result along the problem's own
    sensitivity. Measured against four BLAS kernels (OpenBLAS SkylakeX,
    Haswell, Sandybridge, Prescott): at most 3.8e3 rtol (Arenstorf at the
    rtol floor, whose close approach to the moon amplifies most), 12 rtol at
    rtol 1e-10, 1e-2 rtol or less at rtol >= 1e-8. A real solver fault (a
    wrong coefficient, a missed rejection) changes the local error's order
    and moves the tight cases by many orders of magnitude more."""
    return max(1e4 * max(case.rtol, 100 * np.finfo(float).eps), 1e-12)


def within_counts(got: int, want: int) -> bool:
    """Counts within COUNT_RTOL (at least 1, for the few rejections of a
    short run)."""
    return abs(got - want) <= max(COUNT_RTOL * want, 1)


class _MarginDOP853(DOP853):
    """scipy's DOP853, recording for every attempted step the interval its
    error norm could take under any summation order (module doc)."""

    def __init__(self, *a, **kw):
        self.intervals: list[tuple[float, float, float]] = []
        self.proposals: list[tuple[float, float, float]] = []
        super().__init__(*a, **kw)

    def _step_impl(self):
        h = min(self.h_abs, self.max_step)
        self.proposals.append((self.t, h, self.t_bound))
        return super()._step_impl()

    def _estimate_error_norm(self, K, h, scale):
        err = super()._estimate_error_norm(K, h, scale)
        m = K.shape[0]
        gamma = 10.0 * m * np.finfo(float).eps / (1 - m * np.finfo(float).eps)
        n5 = np.linalg.norm(np.dot(K.T, self.E5) / scale)
        n3 = np.linalg.norm(np.dot(K.T, self.E3) / scale)
        d5 = gamma * np.linalg.norm(np.dot(np.abs(K.T), np.abs(self.E5)) / scale)
        d3 = gamma * np.linalg.norm(np.dot(np.abs(K.T), np.abs(self.E3)) / scale)
        nn = len(scale)

        def norm(a, b):
            a, b = max(a, 0.0), max(b, 0.0)
            if a == 0 and b == 0:
                return 0.0
            return abs(h) * a * a / math.sqrt((a * a + 0.01 * b * b) * nn)

        corners = [norm(n5 + s5 * d5, n3 + s3 * d3) for s5 in (-1, 1) for s3 in (-1, 1)]
        self.intervals.append((err, min(corners), max(corners)))
        return err


def step_margins(case: Case) -> tuple[float, float]:
    """(smallest ratio of |error_norm - 1| to its rounding interval's half
    width over all attempts, relative margin of the final step's clipping
    to t1) for scipy's integration of `case` (no events, no t_eval)."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", "At least one element of `rtol` is too small")
        s = _MarginDOP853(RHS[case.problem], case.t_span[0], case.y0_, case.t_span[1],
                          **case.options())
    while s.status == "running":
        s.step()
    ratio = min(abs(e - 1.0) / max(hi - lo, 1e-300) * 2 for e, lo, hi in s.intervals)
    t, h, tb = s.proposals[-1]
    rest = abs(tb - t)
    clip = abs(h - rest) / rest
    return ratio, clip


#: Cases whose step decisions no summation order can change (checked by
#: test_robust_cases_have_margin): their counts and final states are
#: asserted on any machine.
ROBUST = ["arenstorf-default-tol", "arenstorf-1e-6", "arenstorf-vector-atol",
          "arenstorf-max-step", "arenstorf-first-step", "vanderpol-1e-8", "vanderpol-loose",
          "vanderpol-backwards-max-step", "vanderpol-short-1e-6", "kepler-circular-1e-6"]

#: Robust cases whose final state is also insensitive to the drift of step
#: sizes that another summation order causes (test_state_robust_cases_are_
#: insensitive): asserted to 1e-12 on any machine. (Arenstorf's orbit
#: amplifies a 1e-12 change of every error norm to ~1e-10 at the end, van
#: der Pol at rtol 1e-2 to ~1e-4: their counts still agree, their final
#: states only to rounding times that.)
STATE_ROBUST = ["vanderpol-1e-8", "vanderpol-backwards-max-step", "vanderpol-short-1e-6",
                "kepler-circular-1e-6"]


def is_robust(case: Case, robust=ROBUST) -> bool:
    """Whether `case` is one whose results no summation order can change."""
    return case.id in robust


class _BiasedDOP853(DOP853):
    """scipy's DOP853 with every error norm scaled by (1 + bias): a stand-in
    for another summation order, which moves each error norm by a relative
    ~1e-13 at these tolerances (so 1e-12 is a tenfold stand-in). Checked
    against three other OpenBLAS kernels (OPENBLAS_CORETYPE=Haswell,
    Sandybridge, Prescott): the final-state drift it predicts is within a
    factor ~10 of the drift they show."""

    bias = 0.0

    def _estimate_error_norm(self, K, h, scale):
        return super()._estimate_error_norm(K, h, scale) * (1.0 + self.bias)


def state_sensitivity(case: Case, bias: float = 1e-12) -> float:
    """Largest relative change of the final state (of each component's
    largest value) when every error norm is scaled by 1 ± bias."""
    def final(b):
        _BiasedDOP853.bias = b
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", "At least one element of `rtol` is too small")
            s = _BiasedDOP853(RHS[case.problem], case.t_span[0], case.y0_, case.t_span[1],
                              **case.options())
        peak = np.abs(s.y)
        while s.status == "running":
            s.step()
            peak = np.maximum(peak, np.abs(s.y))
        return s.y, peak

    y, peak = final(0.0)
    return max(float(np.max(np.abs(final(b)[0] - y) / peak)) for b in (bias, -bias))


@pytest.fixture(scope="module", params=CASES, ids=[c.id for c in CASES])
def pair(request):
    case = request.param
    with warnings.catch_warnings():
        # "arenstorf-rtol-floor": scipy warns that it raises rtol to 100 eps;
        # the Rust side raises it silently, and the results must agree.
        warnings.filterwarnings("ignore", "At least one element of `rtol` is too small")
        return case, run_rust(case), run_scipy(case)


def test_status_and_message(pair):
    case, r, s = pair
    assert r["status"] == s.status
    assert r["message"] == s.message
    assert r["njev"] == 0


def test_nfev(pair):
    """Equal on ROBUST cases, within COUNT_RTOL on all."""
    case, r, s = pair
    if is_robust(case):
        assert r["nfev"] == s.nfev
    assert within_counts(r["nfev"], s.nfev), (r["nfev"], s.nfev)


def test_accepted_and_rejected_step_counts(pair):
    """Equal on ROBUST cases, within COUNT_RTOL on all; without t_eval one
    output per accepted step."""
    case, r, s = pair
    t_stop = None
    if s.status == 1:
        t_stop = max((te[-1] for te in s.t_events if len(te)), key=lambda v: v * np.sign(case.t_span[1] - case.t_span[0]))
    accepted, rejected = scipy_step_counts(case, t_stop)
    if is_robust(case):
        assert (r["n_accepted"], r["n_rejected"]) == (accepted, rejected)
    assert within_counts(r["n_accepted"], accepted), (r["n_accepted"], accepted)
    assert within_counts(r["n_rejected"], rejected), (r["n_rejected"], rejected)
    if case.t_eval is None:
        assert r["n_accepted"] == len(r["t"]) - 1
        assert within_counts(r["n_accepted"], len(s.t) - 1)


def test_output_times(pair):
    """With t_eval, the same output times; without, the same start and
    end (t1, or the terminal event's time to EVENT_DT)."""
    case, r, s = pair
    if case.t_eval is not None:
        np.testing.assert_array_equal(r["t"], s.t)
        return
    assert r["t"][0] == s.t[0] == case.t_span[0]
    if s.status == 0:
        assert r["t"][-1] == s.t[-1] == case.t_span[1]
    else:
        assert abs(r["t"][-1] - s.t[-1]) <= EVENT_DT
    assert np.all(np.diff(r["t"]) * np.sign(case.t_span[1] - case.t_span[0]) > 0)


def test_final_state(pair):
    """The final state to state_tol (1e-12 on STATE_ROBUST cases), relative
    to each component's largest value along the way."""
    case, r, s = pair
    if s.status == -1:
        # a blow-up: the run ends where the step size collapses, at a state
        # that changes faster than any other of the run; the time it ends
        # is what both must agree on
        assert r["status"] == -1 and abs(r["t"][-1] - s.t[-1]) <= EVENT_DT
        return
    scale = np.max(np.abs(s.y), axis=1)
    err = np.max(np.abs(r["y"][:, -1] - s.y[:, -1]) / scale)
    assert err <= (1e-12 if is_robust(case, STATE_ROBUST) else state_tol(case)), err


def test_states(pair):
    """Every output state to state_tol: with t_eval the dense output at the
    same times; without, each Rust step state against scipy's solution
    (its dense output) at the Rust step time."""
    case, r, s = pair
    scale = np.max(np.abs(s.y), axis=1, keepdims=True)
    if case.t_eval is not None:
        assert r["y"].shape == s.y.shape
        assert np.max(np.abs(r["y"] - s.y) / scale) <= state_tol(case)
        return
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", "At least one element of `rtol` is too small")
        dense = solve_ivp(RHS[case.problem], case.t_span, case.y0_, method="DOP853",
                          dense_output=True, **case.options())
    # up to scipy's own last step (a terminal event or a failure may end
    # the two a little apart)
    t_end = dense.t[-1]
    sgn = np.sign(case.t_span[1] - case.t_span[0])
    keep = sgn * (r["t"] - t_end) <= 0
    if s.status == -1:
        # a blow-up (test_final_state): compared while the solution is
        # within 1e3 of its start
        keep &= np.max(np.abs(r["y"]), axis=0) <= 1e3 * np.max(np.abs(case.y0_))
        scale = np.max(np.abs(r["y"][:, keep]), axis=1, keepdims=True)
    assert keep.sum() >= 2
    want = dense.sol(r["t"][keep])
    assert np.max(np.abs(r["y"][:, keep] - want) / scale) <= state_tol(case)


def test_events(pair):
    """The same events in the same order, times to EVENT_DT, states to
    state_tol."""
    case, r, s = pair
    if not case.events:
        assert r["t_events"] == [] and s.t_events is None
        return
    assert len(r["t_events"]) == len(s.t_events)
    scale = np.max(np.abs(s.y), axis=1)
    for te_r, ye_r, te_s, ye_s in zip(r["t_events"], r["y_events"], s.t_events, s.y_events):
        assert te_r.shape == te_s.shape
        np.testing.assert_allclose(te_r, te_s, rtol=0, atol=EVENT_DT)
        assert ye_r.shape == np.asarray(ye_s).reshape(len(te_s), -1).shape
        if len(te_s):
            assert np.max(np.abs(ye_r - ye_s) / scale) <= state_tol(case)


def test_cases_exercise_what_they_claim():
    """Guard against vacuous cases: events occur, terminal ones stop, the
    blow-up fails."""
    by_id = {c.id: c for c in CASES}
    assert run_scipy(by_id["vanderpol-backwards-blowup"]).status == -1
    s = run_scipy(by_id["vanderpol-crossings"])
    assert all(len(te) >= 2 for te in s.t_events)
    assert run_scipy(by_id["kepler-periapsis-terminal"]).status == 1
    assert run_scipy(by_id["vanderpol-third-crossing-terminal"]).status == 1


def test_robust_cases_have_margin():
    """Every ROBUST case's step decisions sit 1e4 times further from the
    threshold than any summation order could move them (module doc), and
    none is vacuous (it takes steps and rejects some)."""
    by_id = {c.id: c for c in CASES}
    assert len(ROBUST) >= 5
    for cid in ROBUST:
        case = by_id[cid]
        assert not case.events and case.t_eval is None, cid
        ratio, clip = step_margins(case)
        assert ratio > 1e4, (cid, ratio)
        assert clip > 1e-9, (cid, clip)
    assert sum(run_rust(by_id[c])["n_rejected"] > 0 for c in ROBUST) >= 3


def test_state_robust_cases_are_insensitive():
    """A 1e-12 change of every error norm moves the final state of the
    STATE_ROBUST cases by < 1e-13 (ten times below the 1e-12 asserted);
    the check can fail: Arenstorf's does not pass it."""
    by_id = {c.id: c for c in CASES}
    assert set(STATE_ROBUST) <= set(ROBUST)
    for cid in STATE_ROBUST:
        assert state_sensitivity(by_id[cid]) < 1e-13, cid
    assert state_sensitivity(by_id["arenstorf-1e-6"]) > 1e-12


# --- invalid input is rejected as scipy rejects it -----------------------------------


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(max_step=0.0), "max_step"),
        (dict(first_step=-1.0), "first_step"),
        (dict(first_step=100.0), "first_step"),
        (dict(atol=[1e-6, 1e-6, 1e-6]), "atol"),
        (dict(atol=-1.0), "atol"),
        (dict(t_eval=[0.0, 30.0]), "t_eval"),
        (dict(t_eval=[2.0, 1.0]), "t_eval"),
    ],
)
def test_invalid_options_raise_value_error(kwargs, match):
    with pytest.raises(ValueError, match=match):
        _core.dop853_toy("arenstorf", (0.0, ARENSTORF_T), **kwargs)


def test_unknown_problem_and_event_kind():
    with pytest.raises(ValueError, match="unknown problem"):
        _core.dop853_toy("lorenz", (0.0, 1.0))
    with pytest.raises(ValueError, match="event kind"):
        _core.dop853_toy("vanderpol", (0.0, 1.0), events=[("speed", 1.0, 0.0, 0)])
    with pytest.raises(ValueError, match="y0"):
        _core.dop853_toy("kepler", (0.0, 1.0))


# --- the tether model in the Rust integrator ------------------------------------------
#
# The impact events' scipy twins are `aerotether.flight.events`'s built-in event
# functions (Python radii of the probe, orbiter and lowest rod point, an
# implementation independent of the Rust chain walk in rust/flight/events.rs),
# given solve_ivp's `terminal`/`direction` attributes.

IMPACTS = ["impact_probe", "impact_orbiter", "impact_tether"]


def _model_case(dive: float):
    """The Mars aerocapture scenario (3 rods, 36 states) with its radial
    speed lowered by `dive` m/s, and scipy twins of the impact events."""
    from aerotether import scenarios
    from aerotether.flight.events import _builtin_events

    sc = scenarios.mars_aerocapture(3)
    params = sc.system.to_dict()
    core = _core.System(params)
    y0 = np.array(sc.y0, dtype=float)
    y0[len(y0) // 2] -= dive
    twins = {}
    for ev in _builtin_events(params, False, None, None):
        if ev.name in IMPACTS:

            def g(t, y, ev=ev):
                return ev(t, y)

            g.terminal, g.direction = True, -1
            twins[ev.name] = g
    return core, y0, twins


#: The Mars flight: final and event states within 1e-8 of each component's
#: largest value (the engines' agreement on any CPU and BLAS; rtol is 1e-9).
MODEL_STATE_TOL = 1e-8


def test_model_trajectory_matches_scipy():
    """36-state model, no event reached in 300 s: the same trajectory to
    MODEL_STATE_TOL, nfev within COUNT_RTOL."""
    core, y0, _ = _model_case(0.0)
    r = _core.integrate_system(core, y0, 0.0, 300.0, rtol=1e-9, atol=1e-6, events=[])
    s = solve_ivp(core.rhs, (0.0, 300.0), y0, method="DOP853", rtol=1e-9, atol=1e-6)
    assert r["status"] == s.status == 0
    assert within_counts(r["nfev"], s.nfev), (r["nfev"], s.nfev)
    assert r["t"][0] == s.t[0] == 0.0 and r["t"][-1] == s.t[-1] == 300.0
    scale = np.abs(s.y).max(axis=1)
    assert np.max(np.abs(r["y"][:, -1] - s.y[:, -1]) / scale) <= MODEL_STATE_TOL


@pytest.mark.parametrize("names", [["impact_probe"], ["impact_tether"], IMPACTS], ids=["probe", "tether", "all"])
def test_model_impact_events_match_scipy(names):
    """A 3 km/s dive: the run ends at the first impact among `names` at the
    same time (within EVENT_DT s), with nfev within COUNT_RTOL and the event
    states to MODEL_STATE_TOL."""
    core, y0, twins = _model_case(3000.0)
    r = _core.integrate_system(core, y0, 0.0, 600.0, rtol=1e-9, atol=1e-6, events=names)
    s = solve_ivp(
        core.rhs, (0.0, 600.0), y0, method="DOP853", rtol=1e-9, atol=1e-6, events=[twins[k] for k in names]
    )
    assert r["status"] == s.status == 1
    assert r["event_names"] == names
    assert within_counts(r["nfev"], s.nfev), (r["nfev"], s.nfev)
    assert [len(t) for t in r["t_events"]] == [len(t) for t in s.t_events]
    assert sum(len(t) for t in r["t_events"]) >= 1
    # event states: MODEL_STATE_TOL of each component's range, plus atol
    # where atol, not rtol, limits the accuracy (the orbiter's spin rate)
    bound = MODEL_STATE_TOL * np.abs(s.y).max(axis=1) + 1e-6
    for a, b, ya, yb in zip(r["t_events"], s.t_events, r["y_events"], s.y_events):
        np.testing.assert_allclose(a, b, rtol=0, atol=EVENT_DT)
        if len(b):
            assert np.all(np.abs(ya - yb) <= bound)
    assert r["t"][-1] == max(t[-1] for t in r["t_events"] if len(t))


def test_model_bad_input():
    core, y0, _ = _model_case(0.0)
    with pytest.raises(ValueError, match="y0"):
        _core.integrate_system(core, y0[:-1], 0.0, 1.0)
    with pytest.raises(ValueError, match="unknown event"):
        _core.integrate_system(core, y0, 0.0, 1.0, events=["impact_moon"])
