"""What the slack law's transition events cost: one run, side by side.

    python benches/bench_slack.py [--rounds 5]

The case: a one-rod dumbbell in vacuum (1 km rod, 391 N/m, 1000 kg ends,
rtol 1e-10) whose tether starts slack and closing, so that it snaps taut and
goes slack again about every 90 s, flown natively (``engine="rust"``) for
3000 s, max_step 2 s. Each round flies it, alternating:

* ``events``: ``tether.compression = "slack"`` with its transitions located
  and the step restarted at each (the default);
* ``no events``: the same law with ``builtin_events=False``: no transition
  events, the step control alone meets the kinks;
* ``linear``: the paper's law, no transitions at all (the spring pushes).

Reported: the median wall time and rhs count of each, and per transition
the extra rhs calls and time of ``events`` over ``no events``. Run against a
release build (``pip install .``), on an otherwise idle machine if the
absolute times matter; the ratios are what to read.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

import aerotether as at

MU, R = 4.2828e13, 3397.0e3


def _case(law: str):
    seg = {"mass": 0.5, "length": 999.0, "diameter": 1.472e-3, "unstretched": 5.0,
           "stiffness": 391.0, "damping": 0.0}
    body = {"mass": 1000.0, "inertia": [400.0, 500.0, 600.0]}
    p = {"planet": {"mu": MU, "radius": R, "rotation_rate": 0.0}, "probe": dict(body),
         "orbiter": dict(body), "tether": {"cd": 2.2, "segments": [seg], "compression": law}}
    system = at.System.from_dict(p)
    n = system.n_coords
    y = np.zeros(2 * n)
    r0 = R + 300e3
    y[0], y[n + 1] = r0, np.sqrt(MU / r0**3)
    y[system.index("x_1")], y[n + system.index("x_1")] = -2.0, -0.05
    return system, y


def _fly(law: str, events: bool):
    system, y = _case(law)
    t0 = time.perf_counter()
    traj = at.simulate(system, y, (0.0, 3000.0), rtol=1e-10, engine="rust", max_step=2.0,
                       builtin_events=events)
    return time.perf_counter() - t0, traj.settings["nfev"], len(traj.transitions["t"])


def measure(rounds: int = 5) -> dict:
    """{case: {"time": median s, "nfev": rhs calls, "transitions": count}} and
    the per-transition cost of the events, from ``rounds`` alternating rounds."""
    cases = {"events": ("slack", True), "no events": ("slack", False), "linear": ("linear", True)}
    got: dict[str, list] = {k: [] for k in cases}
    for r in range(rounds):
        order = list(cases) if r % 2 == 0 else list(cases)[::-1]
        for k in order:
            got[k].append(_fly(*cases[k]))
    out = {k: {"time": statistics.median(x[0] for x in v), "nfev": v[0][1],
               "transitions": v[0][2]} for k, v in got.items()}
    e, f = out["events"], out["no events"]
    out["per_transition"] = {"nfev": (e["nfev"] - f["nfev"]) / e["transitions"],
                             "time": (e["time"] - f["time"]) / e["transitions"],
                             "time_ratio": e["time"] / f["time"], "rounds": rounds}
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--rounds", type=int, default=5)
    args = ap.parse_args()
    res = measure(args.rounds)
    med = {k: (v["time"], v["nfev"], v["transitions"]) for k, v in res.items()
           if k != "per_transition"}
    for k, (t, nfev, ntr) in med.items():
        print(f"{k:>10}: {t * 1e3:8.2f} ms  {nfev:7d} rhs calls  {ntr:3d} transitions")
    (te, fe, n), (tn, fn, _) = med["events"], med["no events"]
    print(f"per transition: {(fe - fn) / n:+.1f} rhs calls, {(te - tn) / n * 1e6:+.1f} us "
          f"(events / no events: time {te / tn:.3f}x, rhs calls {fe / fn:.3f}x)")


if __name__ == "__main__":
    main()
