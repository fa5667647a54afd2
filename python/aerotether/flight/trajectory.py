"""A computed trajectory: times, states, the model it came from, and files.

``Trajectory`` holds ``t`` (K,) in s, ``y`` (2n, K) in the docs/conventions.md
§3 layout (SI: m, rad, m/s, rad/s), the canonical params dict, the integrator
settings, the solver status/message and the events (name -> times, s).
``.analysis`` gives the derived quantities of :mod:`aerotether.analysis`
(computed on first use, cached).

Files: NetCDF-3 (``scipy.io.netcdf_file``; no extra dependency, readable by
ncdump, xarray, netCDF4).  Layout:

* dimension ``time`` (K); variable ``time`` (s);
* one variable per state entry, named by its label (``R_p``, ``phi1``, …,
  ``x_1_dot``), each with ``units`` and ``long_name``;
* per event k (its index in ``event_names``) that fired: ``event_<k>``
  over dimension ``n_event_<k>`` (times, s; ``long_name`` names the event)
  and ``event_<k>_state`` over (``state``, ``n_event_<k>``) (the states
  there); events that never fired have no variables;
* global attributes: ``title`` (with the scenario's name when there is
  one), ``Conventions``, ``state_labels`` (JSON list), ``params`` /
  ``settings`` / ``event_names`` (JSON), ``status``, ``message``,
  ``aerotether_version``; for a trajectory flown from a Scenario also
  ``scenario_name`` and ``scenario`` (JSON: the ``name``, ``orbit``,
  ``initial`` and ``simulation`` sections it was flown with).

A file names everything needed to fly it again::

    traj = Trajectory.load("run.nc")
    again = Scenario.from_dict({**traj.params, **traj.scenario})
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np

from aerotether.analysis import derived as _an
from aerotether.geometry.kinematics import kinematics
from aerotether.model.layout import free_end, n_coords, n_rods, state_labels, state_units

__all__ = ["Trajectory", "state_labels", "state_units"]


_LONG = {
    "R_p": "probe c.m. distance from the planet centre",
    "phi1": "probe longitude angle phi1 (inertial)",
    "phi2": "probe angle phi2 (= -latitude)",
    "alpha_p": "probe 3-2-1 attitude angle {k} relative to the p frame",
    "alpha_o": "orbiter 3-2-1 attitude angle {k} relative to the p frame",
}


def _long_name(label: str) -> str:
    dot = label.endswith("_dot")
    base = label[:-4] if dot else label
    if base in _LONG:
        s = _LONG[base]
    elif m := re.fullmatch(r"alpha_([po])(\d)", base):
        s = _LONG["alpha_" + m.group(1)].format(k=m.group(2))
    elif m := re.fullmatch(r"alpha_(\d+)_(\d)", base):
        s = f"rod {m.group(1)} angle alpha_{m.group(2)} relative to the p frame"
    elif m := re.fullmatch(r"x_(\d+)", base):
        s = f"stretch of spring {m.group(1)}"
    else:  # pragma: no cover
        s = base
    return f"rate of {s}" if dot else s


class _Analysis:
    """Derived quantities of a trajectory (see :mod:`aerotether.analysis`);
    each computed once and cached.  Arrays have time on the last axis."""

    def __init__(self, traj: "Trajectory", system=None):
        self._t = traj
        self._system = system

    @cached_property
    def kinematics(self):
        """:class:`aerotether.geometry.kinematics.Kinematics` over the trajectory."""
        return kinematics(self._t.params, self._t.y, self._t.t)

    def _args(self):
        return self._t.params, self._t.y, self._t.t

    @cached_property
    def elements(self):
        """Osculating elements of the system c.m. (m, rad, J/kg)."""
        return _an.cm_elements(*self._args(), kin=self.kinematics)

    @cached_property
    def apoapsis(self) -> dict:
        """Of the c.m.'s osculating orbit per sample: ``r_apoapsis`` and
        ``alt_apoapsis`` (m), ``period`` (s); inf where e >= 1."""
        return _an.final_orbit_size(*self._args(), el=self.elements)

    @cached_property
    def altitudes(self) -> dict:
        """Altitudes (m): probe, orbiter, cm, tether_min."""
        return _an.altitudes(*self._args(), kin=self.kinematics)

    @property
    def altitude_probe(self):
        """Probe c.m. altitude above ``planet.radius`` (m), (K,)."""
        return self.altitudes["probe"]

    @property
    def altitude_orbiter(self):
        """Orbiter c.m. altitude above ``planet.radius`` (m), (K,)."""
        return self.altitudes["orbiter"]

    @cached_property
    def tensions(self):
        """Spring tensions k x + c ẋ (N), (N_rods, K)."""
        return _an.spring_tensions(self._t.params, self._t.y)

    @cached_property
    def rod_angles(self):
        """(in_plane, out_of_plane) (rad), (N, K), in-plane unwrapped in time."""
        return _an.rod_angles(*self._args(), unwrap=True, kin=self.kinematics)

    def attitude(self, body="probe") -> dict:
        """Attitude angles of 'probe' or 'orbiter' (rad), unwrapped."""
        return _an.attitude(*self._args(), body=body, unwrap=True, kin=self.kinematics)

    @cached_property
    def aero(self) -> dict:
        """Density (kg/m³), wind (m/s), q (Pa), ρv³ (kg/s³) at probe and orbiter."""
        return _an.aero_loads(*self._args(), kin=self.kinematics)

    @cached_property
    def extremes(self) -> dict:
        """{name: (value, t)} of :data:`aerotether.analysis.EXTREMES` (m, Pa,
        N; t in s): over the samples and, for a run with an output grid, over
        every accepted step (:func:`aerotether.analysis.extremes`)."""
        return _an.extremes(self._t)

    @cached_property
    def energy(self):
        """T + V (J) per sample (``system.energy`` when the System is known)."""
        src = self._system if self._system is not None else self._t.params
        return _an.energy(src, self._t.y, self._t.t, kin=self.kinematics)


@dataclass(eq=False)
class Trajectory:
    """Result of :func:`aerotether.simulate` (or loaded from a file).

    t : (K,) s.  y : (2n, K), docs/conventions.md §3 layout, SI.  params : canonical dict.
    settings : integrator settings (JSON-able).  status : 0 finished,
    1 stopped by a terminal event, -1 failed.  message : solver text.
    events : name -> array of times (s).  event_states : name -> (2n, m).
    system : the System it was flown with (None once loaded from a file).
    scenario : for a run of a Scenario (``Scenario.run``, the CLI), its
    ``name``, ``orbit``, ``initial`` and ``simulation`` sections; else None.

    ``==`` is identity (a trajectory holds arrays); compare two with
    ``np.array_equal(a.t, b.t) and np.array_equal(a.y, b.y)``.
    """

    t: np.ndarray
    y: np.ndarray
    params: dict
    settings: dict = field(default_factory=dict)
    status: int = 0
    message: str = ""
    events: dict = field(default_factory=dict)
    event_states: dict = field(default_factory=dict)
    system: Any = field(default=None, repr=False, compare=False)
    scenario: dict | None = field(default=None, repr=False)
    #: A severed run (``tension_action="sever"``): the two halves flown on
    #: from the cut, {"orbiter": Trajectory, "probe": Trajectory}, and the
    #: cut itself (:func:`aerotether.flight.sever.severed_record`); else None.
    halves: dict | None = field(default=None, repr=False)
    severed: dict | None = field(default=None, repr=False)

    def __post_init__(self):
        self.t = np.asarray(self.t, dtype=float).reshape(-1)
        self.y = np.asarray(self.y, dtype=float)
        if self.y.ndim == 1:
            self.y = self.y[:, None]
        n = n_coords(self.params)
        if self.y.shape != (2 * n, self.t.size):
            raise ValueError(f"y must be (2n, K) = ({2 * n}, {self.t.size}), got {self.y.shape}")
        self.events = {k: np.asarray(v, dtype=float).reshape(-1) for k, v in self.events.items()}
        self.event_states = {k: np.asarray(v, dtype=float).reshape(2 * n, -1)
                             for k, v in self.event_states.items()}

    def __repr__(self) -> str:  # the arrays and parameters are attributes; not dumped
        t = f"t = {self.t[0]:.6g} to {self.t[-1]:.6g} s" if self.t.size else "no samples"
        ev = {k: int(np.size(v)) for k, v in self.events.items() if np.size(v)}
        return (f"Trajectory({self.n_rods} rods, {self.t.size} samples, {t}, status "
                f"{self.status}: {self.message!r}, events {ev})")

    # ------------------------------------------------------------------
    @property
    def n_rods(self) -> int:
        """Number of rods N."""
        return n_rods(self.params)

    @property
    def state_labels(self) -> list[str]:
        """Names of the 2n state entries in docs/conventions.md §3 order (``traj[label]``
        reads one)."""
        return state_labels(self.n_rods, free_end(self.params))

    def __len__(self) -> int:
        return self.t.size

    @property
    def y_final(self) -> np.ndarray:
        """The last sample's state (2n,), a copy."""
        return self.y[:, -1].copy()

    def __getitem__(self, label: str) -> np.ndarray:
        """The time series of one state entry, by label (e.g. ``"x_2"``)."""
        labels = self.state_labels
        if label not in labels:
            from aerotether.model.checks import unknown_key

            raise unknown_key(f"trajectory[{label!r}]", label, labels, what="state label")
        return self.y[labels.index(label)]

    @property
    def transitions(self) -> dict:
        """The slack ↔ taut transitions of a ``tether.compression = "slack"``
        run, in time order: ``{"t": array (s), "segment": array (1-based),
        "kind": list of "slack" | "taut"}`` (empty arrays for none, or for a
        run that did not watch them: the linear law, ``builtin_events=False``).
        ``events["slack"]`` / ``events["taut"]`` hold the same times by kind."""
        tr = (self.settings or {}).get("transitions") or {}
        return {"t": np.asarray(tr.get("t", []), dtype=float),
                "segment": np.asarray(tr.get("segment", []), dtype=int),
                "kind": list(tr.get("kind", []))}

    @cached_property
    def analysis(self) -> _Analysis:
        """Derived quantities (see :class:`_Analysis`)."""
        return _Analysis(self, self.system)

    # ------------------------------------------------------------------
    def save(self, path: str | Path) -> None:
        """Write a self-describing NetCDF-3 file (module doc)."""
        from scipy.io import netcdf_file

        from aerotether._core import __version__

        labels = self.state_labels
        units = state_units(self.n_rods, free_end(self.params))
        with netcdf_file(str(path), "w", version=2) as f:
            name = (self.scenario or {}).get("name")
            f.title = (f"aerotether trajectory{f' of {name}' if name else ''} (Biswell et al. "
                       "1998 hinged-rod tether model)")
            if self.scenario is not None:
                f.scenario = json.dumps(self.scenario, default=_json_default)
                f.scenario_name = str(name or " ")
            f.Conventions = "CF-1.8"
            f.aerotether_version = __version__
            f.state_labels = json.dumps(labels)
            f.params = json.dumps(self.params)
            f.settings = json.dumps(self.settings, default=_json_default)
            f.status = np.int32(self.status)
            f.message = self.message or " "
            if self.halves:
                f.severed = json.dumps({**(self.severed or {}), "files": {
                    name: _half_path(path, name).name for name in self.halves}})
            f.event_names = json.dumps(list(self.events))
            f.createDimension("time", self.t.size)
            v = f.createVariable("time", "d", ("time",))
            v[:] = self.t
            v.units, v.long_name = "s", "time"
            for j, (lab, u) in enumerate(zip(labels, units)):
                v = f.createVariable(lab, "d", ("time",))
                v[:] = self.y[j]
                v.units, v.long_name = u, _long_name(lab)
            for k, (name, times) in enumerate(self.events.items()):
                if times.size == 0:  # a size-0 NetCDF-3 dimension would be the record one
                    continue
                dim = f"n_event_{k}"
                f.createDimension(dim, times.size)
                v = f.createVariable(f"event_{k}", "d", (dim,))
                v[:] = times
                v.units, v.long_name = "s", f"times of event '{name}'"
                if name in self.event_states and times.size:
                    if "state" not in f.dimensions:
                        f.createDimension("state", len(labels))
                    v2 = f.createVariable(f"event_{k}_state", "d", ("state", dim))
                    v2[:] = self.event_states[name]
                    v2.units, v2.long_name = "SI (see state_labels)", f"states at event '{name}'"

        for name, half in (self.halves or {}).items():
            half.save(_half_path(path, name))

    @classmethod
    def load(cls, path: str | Path) -> "Trajectory":
        """Read a file written by :meth:`save` (a severed run's halves from
        their files beside it)."""
        from scipy.io import netcdf_file

        with netcdf_file(str(path), "r", mmap=False) as f:
            a = f._attributes
            text = lambda key: a[key].decode() if isinstance(a[key], bytes) else str(a[key])  # noqa: E731
            labels = json.loads(text("state_labels"))
            t = np.array(f.variables["time"][:], dtype=float)
            y = np.array([np.array(f.variables[lab][:], dtype=float) for lab in labels])
            if t.size == 0:
                y = np.zeros((len(labels), 0))
            names = json.loads(text("event_names"))
            events, states = {}, {}
            for k, name in enumerate(names):
                var = f.variables.get(f"event_{k}")
                events[name] = np.array(var[:], dtype=float) if var is not None else np.zeros(0)
                sv = f.variables.get(f"event_{k}_state")
                # an event that never fired has no variables: (2n, 0), as when flown
                states[name] = (np.array(sv[:], dtype=float) if sv is not None
                                else np.zeros((len(labels), 0)))
            msg = text("message")
            scenario = json.loads(text("scenario")) if "scenario" in a else None  # files since 2026-12-14
            severed = json.loads(text("severed")) if "severed" in a else None
            params = json.loads(text("params"))
            tether = params.get("tether") if isinstance(params, dict) else None
            if isinstance(tether, dict) and "compression" not in tether:
                # written before the slack law existed: flown with the linear spring
                tether["compression"] = "linear"
            return cls(t=t, y=y, params=params,
                       settings=json.loads(text("settings")), status=int(a["status"]),
                       message="" if msg == " " else msg, events=events, event_states=states,
                       scenario=scenario, **_load_halves(path, severed))

    def to_dataframe(self):
        """A pandas DataFrame indexed by time (s), one column per state label
        (plus ``alt_probe``, ``alt_orbiter`` in m, ``tension_i`` in N);
        ``df.attrs["units"]`` gives every column's units (as the sweep
        table's does).  Needs pandas (``pip install aerotether[data]``)."""
        try:
            import pandas as pd
        except ImportError as exc:  # pragma: no cover - depends on environment
            raise ImportError(
                "Trajectory.to_dataframe needs pandas: pip install pandas "
                "(or aerotether[data])") from exc
        data = {lab: self.y[j] for j, lab in enumerate(self.state_labels)}
        data["alt_probe"] = self.analysis.altitude_probe
        data["alt_orbiter"] = self.analysis.altitude_orbiter
        for i, tens in enumerate(np.atleast_2d(self.analysis.tensions), start=1):
            data[f"tension_{i}"] = tens
        df = pd.DataFrame(data, index=pd.Index(self.t, name="t"))
        units = dict(zip(self.state_labels, state_units(self.n_rods, free_end(self.params))))
        units.update({"t": "s", "alt_probe": "m", "alt_orbiter": "m"})
        units.update({c: "N" for c in data if c.startswith("tension_")})
        df.attrs["units"] = units
        return df


def _half_path(path, name: str) -> Path:
    """The file of a severed run's ``name`` half beside ``path``:
    ``run.nc`` -> ``run.orbiter_half.nc``."""
    path = Path(path)
    return path.with_name(f"{path.stem}.{name}_half{path.suffix or '.nc'}")


def _load_halves(path, severed) -> dict:
    """``halves`` and ``severed`` of a file's Trajectory: the halves read from
    the files its ``severed`` attribute names, beside ``path``."""
    if not severed:
        return {}
    files = severed.pop("files", {})
    halves = {}
    for name, file in files.items():
        where = Path(path).with_name(file)
        if not where.exists():
            from aerotether.errors import ModelFileNotFound

            raise ModelFileNotFound(f"{path}: the {name} half of this severed run is in {file}, "
                                    f"which is not beside it ({where}); keep the three files "
                                    "together")
        halves[name] = Trajectory.load(where)
    return {"halves": halves, "severed": severed}


def _json_default(o):
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    return str(o)
