"""swarm_mj.env: a scenario as a dm_control environment. dm_env's own conformance suite on a
foot-bot group in the Pini arena and on the Brutschy s-bots; the action's spec; a constant action
and an observation-driven policy reproduce the controllers' runs bit for bit; seeded episodes
repeat; rewards; plugins; recordings; dm_control's viewer under Xvfb."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import dm_env
import numpy as np
import pandas as pd
import pytest
from absl.testing import absltest
from dm_control.rl import control
from dm_env import test_utils

from swarm_mj.config import read_toml, validate
from swarm_mj.env import episode_seed, make_env
from swarm_mj.runner import OutputExists, RunOptions, run
from swarm_mj.world import World

ROOT = Path(__file__).resolve().parent.parent
PINI = ROOT / "runs" / "bench" / "pini-20.toml"
BRUTSCHY = ROOT / "runs" / "brutschy2012" / "asymmetric.toml"


def random_actions(env, count: int, seed: int = 0):
    spec = env.action_spec()
    rng = np.random.default_rng(seed)
    for _ in range(count):
        yield rng.uniform(spec.minimum, spec.maximum, size=spec.shape)


# --- dm_env's conformance suite ------------------------------------------------------------------


class PiniFootbotsConformance(test_utils.EnvironmentTestMixin, absltest.TestCase):
    """Four foot-bots in the Pini 2013 arena (1 s episodes of 10 steps)."""

    def make_object_under_test(self):
        return make_env(PINI, duration=1.0, swarm__0__count=4)

    def make_action_sequence(self):
        yield from random_actions(self.environment, 25)  # two episode ends within


class BrutschySbotsConformance(test_utils.EnvironmentTestMixin, absltest.TestCase):
    """The 18 s-bots of Brutschy 2012's asymmetric task (1 s episodes of 5 steps)."""

    def make_object_under_test(self):
        return make_env(BRUTSCHY, duration=1.0)

    def make_action_sequence(self):
        yield from random_actions(self.environment, 12)


def test_it_is_a_dm_control_environment():
    env = make_env(PINI, duration=1.0, swarm__0__count=4)
    assert isinstance(env, control.Environment) and isinstance(env, dm_env.Environment)
    assert env.physics.model.ptr is env.world.model and env.physics.data.ptr is env.world.data
    assert env.control_timestep() == pytest.approx(0.1)
    spec = env.action_spec()
    assert spec.shape == (4, 2) and spec.maximum == env.group.rtype.max_speed == -spec.minimum
    obs = env.observation_spec()
    assert list(obs) == ["proximity", "light", "ground", "blob_distance", "blob_bearing", "blob_colour",
                         "blob_valid", "odometry", "holding", "grip_result"]  # fmt: skip
    assert all(s.shape[0] == 4 for s in obs.values())
    ts = env.reset()
    steps = [env.step(np.zeros((4, 2))) for _ in range(10)]
    assert [s.step_type for s in steps] == [dm_env.StepType.MID] * 9 + [dm_env.StepType.LAST]
    assert [s.discount for s in steps] == [1.0] * 10  # the end of run.duration is a truncation
    assert env.world.time == pytest.approx(1.0)
    assert env.step(np.zeros((4, 2))).first() and ts.first()


# --- actions ---------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("action", "message"),
    [
        (np.zeros((3, 2)), r"action has shape \(3, 2\); the spec is \(4, 2\)"),
        (np.zeros(8), r"action has shape \(8,\)"),
        (np.full((4, 2), 0.31), r"action\[0, 0\] = 0.31 is outside the spec: track speeds lie in \[-0.3, 0.3\]"),
        (np.array([[0, 0], [0, 0], [0, np.nan], [0, 0]]), r"action\[2, 1\] = nan is outside the spec"),
        ([["fast", "slow"]] * 4, "cannot be read as an array of track speeds"),
    ],
)
def test_actions_outside_the_spec_raise_a_clear_error(action, message):
    env = make_env(PINI, duration=1.0, swarm__0__count=4)
    env.reset()
    env.step(np.zeros((4, 2)))
    with pytest.raises(ValueError, match=message):
        env.step(action)
    assert env.world.ticks == 1  # nothing ran
    assert env.step(np.zeros((4, 2))).mid()


# --- the same runs as `swarm-mj run` ---------------------------------------------------------------


def two_groups(duration: float = 3.0) -> dict:
    """Pini's arena: three foot-bots on a random walk, then two driven at constant speeds with drift."""
    data = read_toml(PINI)
    data["run"]["duration"] = duration
    data["swarm"][0]["count"] = 3
    data["swarm"].append(
        {
            "name": "pair",
            "robot": "footbot",
            "count": 2,
            "start_zone": "arena",
            "controller": "constant",
            "drift_sigma": 0.0134,
            "params": {"left": 0.08, "right": 0.1},
            "sensors": {"noise": "pini2013"},
        }
    )
    return data


NUMBERS = ["x", "y", "yaw", "odom_x", "odom_y", "odom_yaw", "carrying"]


def assert_same_outputs(run_dir: Path, env_dir: Path) -> None:
    ran, stepped = pd.read_parquet(run_dir / "trajectories.parquet"), pd.read_parquet(env_dir / "trajectories.parquet")
    assert len(ran) == len(stepped) > 0
    assert ran["t"].equals(stepped["t"]) and list(ran["robot"]) == list(stepped["robot"])
    for column in NUMBERS:
        assert np.array_equal(ran[column].to_numpy(), stepped[column].to_numpy()), column  # bit for bit
    pd.testing.assert_frame_equal(pd.read_csv(run_dir / "metrics.csv"), pd.read_csv(env_dir / "metrics.csv"))
    pd.testing.assert_frame_equal(pd.read_csv(run_dir / "events.csv"), pd.read_csv(env_dir / "events.csv"))
    summary = json.loads((env_dir / "summary.json").read_text())
    assert summary["status"] == "ok" and summary["seed"] == json.loads((run_dir / "summary.json").read_text())["seed"]


def test_a_constant_action_reproduces_the_constant_controller_bit_for_bit(tmp_path):
    config = validate(two_groups())
    run(config, RunOptions(out=tmp_path / "run", quiet=True))
    env = make_env(config, group=1, record=tmp_path / "env")
    ts, action = env.reset(), np.tile([0.08, 0.1], (2, 1))
    while not ts.last():
        ts = env.step(action)
    assert_same_outputs(tmp_path / "run", tmp_path / "env" / "episode_000")
    assert sorted(p.name for p in (tmp_path / "env" / "episode_000").iterdir()) == [
        "events.csv", "metrics.csv", "recording.rrd", "summary.json", "trajectories.parquet",
    ]  # fmt: skip


def test_constant_s_bots_as_in_swarm_mj_run(tmp_path):
    data = read_toml(BRUTSCHY)
    data["run"]["duration"] = 4.0
    data["swarm"][0].update(controller="constant", params={"left": 0.05, "right": 0.07})
    config = validate(data)
    run(config, RunOptions(out=tmp_path / "run", quiet=True))
    env = make_env(BRUTSCHY, duration=4.0, record=tmp_path / "env")
    ts = env.reset()
    while not ts.last():
        ts = env.step(np.tile([0.05, 0.07], (18, 1)))
    assert_same_outputs(tmp_path / "run", tmp_path / "env" / "episode_000")


BRAITENBERG = '''
import numpy as np
from swarm_mj.control import Command, Controller


def braitenberg(obs: dict, robot) -> np.ndarray:
    """(n, 2) track speeds from the observation dict: away from obstacles, towards light and blobs."""
    sin = np.sin(robot.proximity_angles)
    close = 1.0 - obs["proximity"] / robot.proximity_range
    seen = np.where(obs["blob_valid"], np.sin(obs["blob_bearing"]) / (1.0 + obs["blob_distance"]), 0.0).sum(1)
    turn = 0.2 * (obs["light"] @ sin) - 0.3 * (close @ sin) + 0.02 * seen + 0.01 * obs["ground"].mean(1)
    v = 0.1 * (1.0 - close.max(1)) + 0.01 * np.cos(obs["odometry"][:, 2])
    return np.clip(np.column_stack([v - turn, v + turn]), -robot.max_speed, robot.max_speed)


class Braitenberg(Controller):
    def step(self, obs):
        d = {"proximity": obs.proximity, "light": obs.light, "ground": obs.ground, "odometry": obs.odometry,
             "blob_distance": obs.blobs.distance, "blob_bearing": obs.blobs.bearing, "blob_valid": obs.blobs.valid}
        a = braitenberg(d, self.robot)
        return Command(left=a[:, 0], right=a[:, 1])


CONTROLLERS = {"env_test_braitenberg": Braitenberg}
'''


def test_a_policy_over_the_observations_sees_what_a_controller_sees(tmp_path):
    """The same Braitenberg vehicle as a controller (``swarm-mj run``) and as a policy over the
    observation dict (noisy senses, another group around): the same trajectories, bit for bit."""
    plugin = tmp_path / "env_braitenberg.py"
    plugin.write_text(BRAITENBERG)
    data = two_groups(duration=4.0)
    data["swarm"][1]["controller"], data["swarm"][1]["params"] = "env_test_braitenberg", {}
    make_env(PINI, plugin=str(plugin), duration=4.0)  # loads the plugin, as --plugin does
    run(validate(data), RunOptions(out=tmp_path / "run", quiet=True))
    import env_braitenberg

    env = make_env(validate(data), group=1, record=tmp_path / "env")
    ts, robot = env.reset(), env.group.rtype
    while not ts.last():
        ts = env.step(env_braitenberg.braitenberg(ts.observation, robot))
    assert_same_outputs(tmp_path / "run", tmp_path / "env" / "episode_000")


# --- episodes and seeds ----------------------------------------------------------------------------


def play(env, episodes: int, seed: int = 0) -> list[dict]:
    """Episodes under a seeded random policy: start and end poses, observations' sums, rewards."""
    rng, spec, out = np.random.default_rng(seed), env.action_spec(), []
    for _ in range(episodes):
        ts = env.reset()
        start, seen, rewards = env.world.poses(), [], []
        while not ts.last():
            ts = env.step(rng.uniform(spec.minimum, spec.maximum, spec.shape))
            seen.append([float(np.nansum(np.where(np.isinf(v), 0, v))) for v in ts.observation.values()])
            rewards.append(ts.reward)
        out.append({"seed": env.world.seed, "start": start, "end": env.world.poses(), "seen": seen, "r": rewards})
    return out


def test_the_same_seed_gives_the_same_episodes_and_episodes_differ():
    a = play(make_env(PINI, seed=3, duration=1.0, swarm__0__count=3), 3)
    b = play(make_env(PINI, seed=3, duration=1.0, swarm__0__count=3), 3)
    for x, y in zip(a, b, strict=True):
        assert x["seed"] == y["seed"] and x["seen"] == y["seen"] and x["r"] == y["r"]
        assert np.array_equal(x["start"], y["start"]) and np.array_equal(x["end"], y["end"])
    assert [x["seed"] for x in a] == [3, episode_seed(3, 1), episode_seed(3, 2)]
    assert len({x["seed"] for x in a}) == 3
    assert not np.array_equal(a[0]["start"], a[1]["start"]) and not np.array_equal(a[1]["start"], a[2]["start"])
    # episode 0 is the run of the seed itself
    world = World(validate({**read_toml(PINI), "swarm": [{**read_toml(PINI)["swarm"][0], "count": 3}]}), 3)
    assert np.array_equal(world.poses(), a[0]["start"])
    other = play(make_env(PINI, seed=4, duration=1.0, swarm__0__count=3), 1)
    assert not np.array_equal(other[0]["start"], a[0]["start"])


# --- rewards ---------------------------------------------------------------------------------------


def test_the_default_reward_is_the_change_of_the_main_metric():
    env = make_env(BRUTSCHY, duration=1.0)
    assert env.task.reward_metric == "objects_collected"
    assert play(env, 1)[0]["r"] == [0.0] * 5


def test_a_reward_by_metric_name_or_function():
    env = make_env(PINI, duration=1.0, swarm__0__count=3, reward="spread")
    ts = env.reset()
    first = env.world.scenario.metrics(env.world)["spread"]
    total = 0.0
    while not ts.last():
        ts = env.step(np.full((3, 2), 0.2))
        total += ts.reward
    assert total == pytest.approx(env.world.scenario.metrics(env.world)["spread"] - first) and total != 0.0
    env = make_env(PINI, duration=1.0, swarm__0__count=3, reward=lambda now, before: -now["spread"])
    env.reset()
    assert env.step(np.zeros((3, 2))).reward == -env.world.scenario.metrics(env.world)["spread"]
    with pytest.raises(ValueError, match=r"reward 'collected': the scenario has no such metric; its metrics are"):
        make_env(PINI, reward="collected")
    with pytest.raises(ValueError, match=r"group 2: the scenario has 1 swarm group"):
        make_env(PINI, group=2)


PLUGIN = """
import numpy as np
from swarm_mj.control import Command, Controller
from swarm_mj.scenarios.base import Scenario


class Forward(Controller):
    PARAMS = {"speed": 0.1}

    def step(self, obs):
        v = np.full(obs.n, self.params["speed"])
        return Command(left=v, right=v)


class Stopwatch(Scenario):
    PARAMS = {"end": 1.0}

    def metrics(self, world):
        return {"t": world.time}

    def reward(self, metrics, previous):
        return 10.0 * (metrics["t"] - previous["t"])

    def is_finished(self, world):
        return world.time >= self.params["end"] - 1e-9


CONTROLLERS = {"env_test_forward": Forward}
SCENARIOS = {"env_test_stopwatch": Stopwatch}
"""

PLUGIN_SCENARIO = """
[run]
duration = 5.0
control_period = 0.1
[arena]
size = [4.0, 3.0]
[[swarm]]
robot = "footbot"
count = 2
fidelity = "fast"
start_poses = [[1.0, 1.0, 0.0], [1.0, 2.0, 0.0]]
controller = "env_test_forward"
[[swarm]]
name = "driven"
robot = "footbot"
count = 1
fidelity = "fast"
start_poses = [[3.0, 1.5, 3.14]]
[scenario]
kind = "env_test_stopwatch"
"""


def test_plugins_load_and_a_scenario_gives_its_reward_and_its_end(tmp_path):
    (tmp_path / "env_test_plugin.py").write_text(PLUGIN)
    (tmp_path / "stopwatch.toml").write_text(PLUGIN_SCENARIO)
    env = make_env(tmp_path / "stopwatch.toml", group="driven", plugin=tmp_path / "env_test_plugin.py")
    assert env.group.label == "driven" and env.action_spec().shape == (1, 2)
    ts, steps = env.reset(), []
    while not ts.last():
        ts = env.step(np.zeros((1, 2)))
        steps.append(ts)
    assert len(steps) == 10 and [s.reward for s in steps] == pytest.approx([1.0] * 10)
    assert steps[-1].discount == 0.0  # the scenario finished: a termination, not a truncation
    assert env.world.groups[0].actuators.odometry[:, 0] == pytest.approx([0.1, 0.1])  # the plugin drove group 0


# --- outputs ---------------------------------------------------------------------------------------


def test_record_writes_each_episode_and_refuses_a_full_folder(tmp_path):
    out = tmp_path / "rec"
    env = make_env(PINI, duration=1.0, swarm__0__count=2, record=out)
    play(env, 2)
    env.reset()
    env.step(np.zeros((2, 2)))
    env.close()  # an episode left half-way is written, marked incomplete
    summaries = [json.loads((out / f"episode_{e:03d}" / "summary.json").read_text()) for e in range(3)]
    assert [s["status"] for s in summaries] == ["ok", "ok", "incomplete"]
    assert [s["seed"] for s in summaries] == [1, episode_seed(1, 1), episode_seed(1, 2)]
    assert pd.read_csv(out / "episode_001" / "metrics.csv")["t"].tolist() == [0.0, 1.0]
    with pytest.raises(OutputExists, match="exists and is not empty"):
        make_env(PINI, record=out)
    make_env(PINI, record=out, force=True)
    assert not out.exists() or not any(out.iterdir())


# --- dm_control's viewer ---------------------------------------------------------------------------

VIEWER = """
import json, sys
import glfw
import numpy as np
from dm_control import viewer
from dm_control.viewer import application
from swarm_mj.env import make_env

frames, seen = int(sys.argv[1]), {"frames": 0, "steps": 0}


class Driven(application.Application):
    # the viewer as a person uses it: the advance key once a frame, then the window closed
    def _tick(self):
        if seen["frames"]:
            self._advance_simulation()
        super()._tick()
        seen["frames"] += 1
        seen["pixels"] = float(self._renderer.pixels.mean())
        if seen["frames"] >= frames:
            glfw.set_window_should_close(self._window._context.window, True)


application.Application = Driven  # what viewer.launch builds
env = make_env(sys.argv[2], duration=60.0, swarm__0__count=4)


def policy(ts):
    seen["steps"] += 1
    return np.tile([0.1, 0.12], (4, 1))


viewer.launch(env, policy=policy, width=320, height=240)
print(json.dumps({**seen, "time": env.physics.data.time}))
"""


@pytest.mark.skipif(shutil.which("Xvfb") is None, reason="Xvfb is not installed (apt-get install xvfb)")
def test_the_viewer_opens_steps_and_closes(tmp_path):
    read, write = os.pipe()
    xvfb = subprocess.Popen(
        ["Xvfb", "-displayfd", str(write), "-screen", "0", "640x480x24", "-nolisten", "tcp"],
        pass_fds=(write,),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    os.close(write)
    try:
        with os.fdopen(read) as f:
            display = f.readline().strip()
        assert display, "Xvfb did not start"
        (tmp_path / "viewer.py").write_text(textwrap.dedent(VIEWER))
        env = {**os.environ, "DISPLAY": f":{display}", "MUJOCO_GL": "glfw"}
        done = subprocess.run(
            [sys.executable, str(tmp_path / "viewer.py"), "6", str(PINI)],
            env=env, capture_output=True, text=True, timeout=300, cwd=ROOT,
        )  # fmt: skip
        assert done.returncode == 0, done.stderr[-3000:]
        seen = json.loads(done.stdout.strip().splitlines()[-1])
        assert seen["frames"] == 6 and seen["steps"] == 5 and seen["time"] == pytest.approx(0.5)
        assert seen["pixels"] > 10  # the arena was drawn
    finally:
        xvfb.terminate()
        xvfb.wait(timeout=30)


# --- the README's loop and the example policy -----------------------------------------------------


def test_the_readme_loop_runs(tmp_path, monkeypatch):
    import re

    readme = (ROOT / "README.md").read_text()
    match = re.search(r"<!-- example: drive.py -->\n```python\n(.*?)```", readme, re.S)
    assert match, "README has no example drive.py"
    monkeypatch.chdir(ROOT)
    code = match.group(1).replace('"out/drive"', repr(str(tmp_path / "drive"))).replace("duration=10.0", "duration=2.0")
    scope: dict = {}
    exec(compile(code, "README drive.py", "exec"), scope)  # noqa: S102 - the README's own example
    assert scope["ts"].last() and (tmp_path / "drive" / "episode_000" / "recording.rrd").is_file()


def test_the_example_policy_gathers_the_swarm_and_writes_a_recording(tmp_path):
    import importlib.util

    found = importlib.util.spec_from_file_location("braitenberg_env", ROOT / "runs" / "examples" / "braitenberg_env.py")
    example = importlib.util.module_from_spec(found)
    found.loader.exec_module(example)
    result = example.main(["--duration", "8", "--out", str(tmp_path / "b")])
    assert result["reward"] > 0  # the spread fell: the robots head for the light
    assert json.loads((tmp_path / "b" / "episode_000" / "summary.json").read_text())["status"] == "ok"
    assert (tmp_path / "b" / "episode_000" / "recording.rrd").stat().st_size > 0


def test_bench_has_the_env_case(tmp_path):
    from conftest import cli

    out = tmp_path / "bench.json"
    assert cli("bench", "--quick", "--case", "env", "--fidelity", "fast", "--json", out) == 0
    (r,) = json.loads(out.read_text())
    assert r["case"] == "env" and r["run_case"] == "pini-20" and r["robots"] == 20
    assert r["real_time_factor"] > 0 and r["run_real_time_factor"] > 0
    assert r["overhead_vs_run"] == pytest.approx(r["run_real_time_factor"] / r["real_time_factor"] - 1)
    assert r["target_real_time_factor"] == pytest.approx(r["run_real_time_factor"] / 1.15)
    assert r["share"]["controllers"] > 0 and r["share"]["physics"] > 0  # the policy is timed as the controllers
