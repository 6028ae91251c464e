"""What a recording holds, read back from the .rrd: the arena's walls (interior ones included),
hulls sized from the robot models, metrics and events on the timeline, and a task interface
that moves during the run (Brutschy 2012, Fig. 13) logged where it moves."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import cli

from swarm_mj.arena import brutschy2012
from swarm_mj.robots import robot_type

ADAPTIVITY = """
[run]
duration = 20.0
control_period = 0.2
sample_period = 1.0
[arena]
preset = "brutschy2012-symmetric"
walls = [{ start = [1.0, 0.5], end = [1.0, 1.0], thickness = 0.04, height = 0.1 }]
[[swarm]]
robot = "sbot"
count = 4
fidelity = "fast"
start_zone = "nest"
controller = "interface_delay"
[scenario]
kind = "harvest_store"
interface_move_time = 10.0
interface_move_to = 1.5
"""


def _store(path):
    import rerun.chunk as rc

    return rc.RrdReader(path).stream().collect()


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("rec")
    scenario = tmp / "adaptivity.toml"
    scenario.write_text(ADAPTIVITY)
    out = tmp / "out"
    assert cli("run", scenario, "--out", out, "--record", "--quiet") == 0
    return _store(out / "recording.rrd"), out


def _column(df, entity: str, component: str) -> list:
    return [np.asarray(v.tolist()) for v in df[f"{entity}:{component}"].dropna()]


def test_walls_include_the_interior_wall(recording):
    store, _ = recording
    df = store.reader(None, contents="/world/arena/walls").to_pandas()
    centres = _column(df, "/world/arena/walls", "Boxes3D:centers")[0]
    labels = list(df["/world/arena/walls:Boxes3D:labels"].iloc[0])
    assert labels == ["wall_south", "wall_north", "wall_west", "wall_east", "wall_0"]
    # the interior wall's box: centred on its segment, half its length along it
    np.testing.assert_allclose(centres[4], [1.0, 0.75, 0.05])
    halves = _column(df, "/world/arena/walls", "Boxes3D:half_sizes")[0]
    np.testing.assert_allclose(halves[4], [0.25, 0.02, 0.05])


def test_hull_sized_from_the_model(recording):
    store, _ = recording
    entity = "/world/robots"
    df = store.reader(None, contents=entity).to_pandas()
    bottom, top = robot_type("sbot").hull
    lengths = np.ravel(df[f"{entity}:Cylinders3D:lengths"].dropna().iloc[0])
    radii = np.ravel(df[f"{entity}:Cylinders3D:radii"].dropna().iloc[0])
    assert len(lengths) == len(radii) == 4  # one hull per robot
    np.testing.assert_allclose(lengths, top - bottom, atol=1e-6)
    np.testing.assert_allclose(radii, robot_type("sbot").body_radius, atol=1e-6)


def test_the_interface_is_logged_where_it_moves(recording):
    store, _ = recording
    entity = "/world/arena/zones/interface"
    df = store.reader("sim_time", contents=entity).to_pandas()
    times = df["sim_time"].dt.total_seconds().to_numpy()
    centres = [c[0] for c in _column(df, entity, "Boxes3D:centers")]
    before, after = brutschy2012(2.25).zone("interface").rect, brutschy2012(1.5).zone("interface").rect
    np.testing.assert_allclose(times, [0.0, 10.0], atol=1e-6)
    assert centres[0][0] == pytest.approx((before[0] + before[2]) / 2)
    assert centres[1][0] == pytest.approx((after[0] + after[2]) / 2)


def test_metrics_and_events_are_on_the_timeline(recording):
    import pandas as pd

    store, out = recording
    df = store.reader("sim_time", contents="/metrics/**").to_pandas()
    expected = pd.read_csv(out / "metrics.csv")
    for name in ("objects_collected", "n_harvest", "n_store", "allocation_ratio", "switches"):
        values = np.concatenate([np.ravel(v) for v in df[f"/metrics/{name}:Scalars:scalars"].dropna()])
        np.testing.assert_allclose(values, expected[name].to_numpy())
    events = store.reader("sim_time", contents="/events").to_pandas()
    text = [str(np.ravel(v)[0]) for v in events["/events:TextLog:text"].dropna()]
    written = pd.read_csv(out / "events.csv")
    assert len(text) == len(written) > 0
    assert any("interface moved" in t for t in text)


def test_a_finished_recording_passes_rerun_verify(recording):
    import subprocess
    from pathlib import Path

    import rerun_cli

    _, out = recording
    binary = Path(rerun_cli.__file__).parent / "rerun"
    if not binary.is_file():
        pytest.skip("the rerun binary is not installed with rerun-sdk here")
    done = subprocess.run([str(binary), "rrd", "verify", str(out / "recording.rrd")], capture_output=True, text=True)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "verified without error" in done.stdout + done.stderr


def test_state_text_names_each_robots_state_and_numbers_what_it_does_not_name():
    from conftest import make_world

    world = make_world(poses=[[1.0, 2.5, 0.0], [1.5, 2.5, 0.0]])
    names = world.groups[0].controller.STATES
    text = world.state_text(np.array([[0, 0], [0, len(names) + 2]]))
    assert text.tolist() == [[names[0], names[0]], [names[0], str(len(names) + 2)]]
