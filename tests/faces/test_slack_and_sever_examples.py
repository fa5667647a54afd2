"""The two example scenarios of a tether that goes slack and one that breaks,
flown by ``aerotether run`` as a user would (examples/mars_slack.toml,
examples/mars_sever.toml).

The expected facts are physics the run must show, not numbers it printed
before: the slack example's tension-only tether goes slack and comes taut
again in pairs (every slack spell ends with a snap before atmosphere exit)
and still captures; the sever example breaks where its tension first
reaches the breaking load, which the same scenario with the limit only
recorded reports as its first tension_limit event.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import aerotether as at
from aerotether.faces.cli import main

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def test_the_slack_example_goes_slack_and_still_captures(tmp_path, capsys):
    out = tmp_path / "slack.nc"
    rc = main(["run", str(EXAMPLES / "mars_slack.toml"), "--out", str(out), "--no-progress"])
    text = capsys.readouterr().out
    assert rc == 0
    assert "captured, slack" in text and "  slack  " in text
    traj = at.Trajectory.load(out)
    tr = traj.transitions
    assert tr["kind"] and tr["kind"][0] == "slack"
    assert tr["kind"].count("slack") == tr["kind"].count("taut")  # each spell ends in a snap
    assert np.all(np.diff(tr["t"]) > 0)
    assert traj.params["tether"]["compression"] == "slack"
    assert float(traj.analysis.elements.e[-1]) < 1.0


def test_the_sever_example_breaks_where_the_limit_is_first_reached(tmp_path, capsys):
    sc = at.Scenario.from_toml(EXAMPLES / "mars_sever.toml")
    first = sc.run(engine="rust", tension_action="record").events["tension_limit"][0]
    pytest.importorskip("matplotlib")
    out = tmp_path / "sever.nc"
    rc = main(["run", str(EXAMPLES / "mars_sever.toml"), "--out", str(out), "--no-progress",
               "--plots", str(tmp_path / "figs")])
    text = capsys.readouterr().out
    assert rc == 0
    assert "tether severed at" in text and "orbiter half" in text and "probe half" in text
    traj = at.Trajectory.load(out)
    assert traj.severed["t"] == pytest.approx(first, abs=1e-6)
    assert set(traj.halves) == {"orbiter", "probe"}
    # the halves' own figures: the probe half has rods and a probe; the lone
    # orbiter half (the top segment broke) only its orbit
    probe_figs = {p.name for p in (tmp_path / "figs" / "probe_half").iterdir()}
    orbiter_figs = {p.name for p in (tmp_path / "figs" / "orbiter_half").iterdir()}
    assert {"fig3_in_plane.png", "fig6_probe_attitude.png", "fig7_radius.png"} <= probe_figs
    assert orbiter_figs == {"fig7_radius.png", "fig8_inclination.png", "fig9_eccentricity.png"}


def test_the_cli_offers_every_tension_action():
    """``run --tension-action``'s choices are written out in the parser (which
    loads no numerics); they must be simulate's."""
    from aerotether.faces.cli.app import _TENSION_ACTIONS
    from aerotether.flight.simulation import TENSION_ACTIONS

    assert _TENSION_ACTIONS == TENSION_ACTIONS
