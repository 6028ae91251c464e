"""A scenario as a dm_control environment: an outside policy drives one swarm group.

``make_env(scenario, group=0)`` returns a ``dm_control.rl.control.Environment`` (a
``dm_env.Environment``): its physics is a ``dm_control.mujoco.Physics`` over the world's own
compiled model and data, and its task runs the world's control loop, the same phases as
``swarm-mj run`` (``World._phases``): the scenario's ``before_step``, every group's sensors,
controllers and actuation (gripper, LEDs, odometry, clipping, drift, drive), the physics and the
scenario's ``after_step``. The chosen group's controller is replaced by the action: one
``step`` is one control period, and a tick is split where the chosen group decides, so the
policy sees exactly the ``Observation`` a controller would see at that moment, and a constant
action reproduces the ``constant`` controller's run bit for bit.

Specs, batched over the group's n robots (``RobotType``: ``n_proximity`` IR sensors,
``n_ground`` ground sensors; ``k`` = the group's ``sensors.max_blobs``):

    action:  (n, 2) float64 in [-max_speed, max_speed]: left and right track speeds, m/s.
    observation, an ordered dict (the fields of ``swarm_mj.control.Observation``):
        proximity      (n, n_proximity) float64, m, in [0, proximity_range] (the range: nothing seen)
        light          (n, n_proximity) float64 in [0, 1]
        ground         (n, n_ground)    float64 in [0, 1], 0 black ... 1 white
        blob_distance  (n, k)           float64, m, nearest first; inf where no blob
        blob_bearing   (n, k)           float64 in [-pi, pi], rad CCW from forward; 0 where no blob
        blob_colour    (n, k, 3)        float64 RGB in [0, 1] (LEDs and objects seen); 0 where no blob
        blob_valid     (n, k)           bool
        odometry       (n, 3)           float64: x, y (m), yaw (rad), the robot's own estimate
        holding        (n,)             bool: the gripper holds an object
        grip_result    (n,)             int8: GRIP_OK 1, GRIP_NOTHING_IN_REACH -1, GRIP_NONE 0
    reward: float, ``reward(metrics, previous)`` of the scenario's metrics after and before the
        step (default: the change of the scenario's main metric, e.g. objects collected).
    discount: 1.0; the episode ends (``StepType.LAST``) at ``run.duration`` with discount 1
        (a truncation), or where the scenario says it is finished with discount 0.

Episode e is the run of seed ``seed`` for e = 0 and of a seed derived from (``seed``, e)
after that (``episode_seed``): episodes differ, and a seeded sequence of episodes repeats
exactly. ``record=DIR`` writes each episode's ``swarm-mj run`` outputs (summary.json,
metrics.csv, trajectories.parquet, events.csv, recording.rrd; video.mp4 with ``video``) to
``DIR/episode_NNN``.
"""

from __future__ import annotations

import collections
import contextlib
import json
import shutil
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import dm_env
import numpy as np
import pandas as pd
from dm_control import mujoco as dm_mujoco
from dm_control.mujoco import wrapper
from dm_control.rl import control
from dm_env import specs

from swarm_mj import mujoco_log, seeding
from swarm_mj.bodies import Group
from swarm_mj.config import Config, apply_override, load_config, read_toml, set_dotted, validate
from swarm_mj.control import GRIP_NOTHING_IN_REACH, GRIP_OK, Command, Controller, Observation, RobotType
from swarm_mj.physics_check import PhysicsError
from swarm_mj.registry import load_plugins
from swarm_mj.runner import OutputExists, Sampler, json_default, sample_stages, summarize
from swarm_mj.sensors import last_readings
from swarm_mj.world import World

#: ``reward(metrics, previous) -> float``: the scenario's metrics after and before one step.
RewardFn = Callable[[Mapping[str, float], Mapping[str, float]], float]

OBSERVATIONS = (
    "proximity",
    "light",
    "ground",
    "blob_distance",
    "blob_bearing",
    "blob_colour",
    "blob_valid",
    "odometry",
    "holding",
    "grip_result",
)


class SwarmPhysicsError(control.PhysicsError, PhysicsError):
    """The physics failed during a step (``swarm_mj.physics_check``): the episode is over and the
    next ``step`` starts a new one. Both dm_control's and swarm_mj's ``PhysicsError``."""


def episode_seed(seed: int, episode: int) -> int:
    """The run seed of episode ``episode`` (0, 1, ...) of an environment seeded ``seed``: ``seed``
    itself for episode 0 (the run ``swarm-mj run --seed SEED`` makes), then one derived from both."""
    if episode == 0:
        return int(seed)
    return int(seeding.stream(int(seed), f"env/episode/{episode}").integers(2**31 - 1))


class SwarmPhysics(dm_mujoco.Physics):
    """dm_control's ``Physics`` over a ``World``'s own ``MjModel`` and ``MjData`` (shared, not
    copied: the world's phases and dm_control's tools see one state).

    ``step`` is the world's physics phase (``World.advance``: ``substeps`` calls of mj_step and
    the physics checks); ``reset`` and ``after_reset`` leave the state to ``World.reset``.
    """

    world: World

    @classmethod
    def from_world(cls, world: World) -> SwarmPhysics:
        physics = cls(wrapper.MjData(world.data))
        physics.world = world
        return physics

    def reload_world(self, world: World) -> None:
        """Take over ``world`` (a new episode's): dm_control's viewer sees the new data and reloads."""
        self.world = world
        self._reload_from_data(wrapper.MjData(world.data))

    def step(self, nstep: int = 1) -> None:
        world = self.world
        if nstep != world.substeps:
            raise ValueError(f"a step of this physics is one control period ({world.substeps} steps), not {nstep}")
        if world.timer is None:
            world.advance()
            return
        t0 = time.perf_counter()
        world.advance()
        world.timer["physics"] = world.timer.get("physics", 0.0) + time.perf_counter() - t0

    def reset(self, keyframe_id: int | None = None) -> None:
        """Nothing: the task's ``initialize_episode`` resets the world (``World.reset``)."""

    def after_reset(self) -> None:
        """Nothing: ``World.reset`` ends with the forward pass."""


class _PolicyController(Controller):
    """Stands in for the group's controller: returns the command the environment set from the action."""

    STATES = ("policy",)

    def __init__(self, n: int, robot: RobotType):
        super().__init__(n, robot, {}, np.random.default_rng(0))
        self.command = Command.stop(n)

    def step(self, obs: Observation) -> Command:
        return self.command


class _EpisodeOutputs:
    """One episode's ``swarm-mj run`` outputs, written into ``folder`` as the episode goes."""

    def __init__(self, world: World, folder: Path, senses: bool, video: bool, video_fps: float):
        from swarm_mj.recorder import Recorder  # Rerun's import only where a recording is asked for

        self.world, self.folder = world, folder
        shutil.rmtree(folder, ignore_errors=True)
        folder.mkdir(parents=True)
        self._stack = contextlib.ExitStack()
        self.messages = self._stack.enter_context(mujoco_log.collect())
        self.t0 = time.perf_counter()
        self.video = None
        if video:
            from swarm_mj.render import VideoWriter

            self.video = VideoWriter(world, folder / "video.mp4", video_fps)
        self.recorder = Recorder(world, folder / "recording.rrd", senses, with_video=video)
        self.sampler = Sampler(world, folder / "trajectories.parquet", folder / "metrics.csv")

    def sample(self, metrics: dict[str, float]) -> dict[str, float]:
        poses, states, metrics = self.sampler.sample(metrics)
        self.recorder.sample(self.world.time, poses, states, metrics, last_readings(self.world.groups))
        self.recorder.events(self.world.events[self.recorder.events_sent :])
        return metrics

    def tick(self) -> None:
        if self.video is not None:
            self.video.capture(self.world.time)

    def close(self, failure: str = "", complete: bool = True) -> None:
        world, folder = self.world, self.folder
        try:
            self.sampler.close()
            pd.DataFrame(world.events, columns=["t", "robot", "kind", "detail"]).to_csv(
                folder / "events.csv", index=False
            )
            if self.video is not None:
                self.video.close()
                self.recorder.video(folder / "video.mp4", self.video.times)
            self.recorder.close()
        finally:
            self._stack.close()
        summary = summarize(
            world.config, world, time.perf_counter() - self.t0, self.messages, failure, self.sampler.last_metrics
        )
        if not failure and not complete:
            summary["status"] = "incomplete"
            summary["error"] = f"the episode was left at t = {world.time:g} s (reset or close before its end)"
        (folder / "summary.json").write_text(json.dumps(summary, indent=2, default=json_default) + "\n")


class SwarmTask(control.Task):
    """The task of ``make_env``: one scenario, one group driven by the action (see the module).

    Attributes:
        world: the current episode's world (rebuilt for every episode from ``config`` and the
            episode's seed).
        group: the driven group of ``world``.
        episode: episodes started so far.
    """

    def __init__(
        self,
        config: Config,
        group: int | str,
        seed: int,
        reward: str | RewardFn | None = None,
        record: Path | None = None,
        record_senses: bool = False,
        video: bool = False,
        video_fps: float = 5.0,
    ):
        self.config, self.seed = config, int(seed)
        self.record, self.record_senses, self.video, self.video_fps = record, record_senses, video, video_fps
        self.episode = 0
        self._group_index = self._find_group(group)
        self._adopt(self._build(self.seed))
        self._fresh = True  # self.world is as built: episode 0 runs it without a second reset
        self._outputs: _EpisodeOutputs | None = None
        #: the metric whose change is the reward (None: a reward function)
        self.reward_metric: str | None = None
        self._reward_fn = self._make_reward(reward, self.world.scenario.metrics(self.world))
        self._action_spec = self._make_action_spec()
        self._observation_spec = self._make_observation_spec()
        run = config.run
        self.ticks = round(run.duration / run.control_period)
        self._per_sample = round(run.sample_period / run.control_period)
        self._reward, self._discount = 0.0, None
        self._metrics: dict[str, float] = {}

    # --- set-up ----------------------------------------------------------------------------------

    def _find_group(self, group: int | str) -> int:
        labels = [sw.label for sw in self.config.swarm]
        if isinstance(group, str):
            if group not in labels:
                raise ValueError(f"group {group!r}: no such swarm group; the groups are {labels}")
            return labels.index(group)
        if not 0 <= int(group) < len(labels):
            raise ValueError(f"group {group}: the scenario has {len(labels)} swarm group(s), 0 ... {len(labels) - 1}")
        return int(group)

    def _build(self, seed: int) -> World:
        """The world of run seed ``seed``, its chosen group driven by the policy's stand-in."""

        def stand_in(group: Group) -> Controller:
            self._policy = _PolicyController(group.n, group.rtype)
            return self._policy

        return World(self.config, seed, controllers={self._group_index: stand_in})

    def _make_reward(self, reward: str | RewardFn | None, metrics: dict[str, float]) -> RewardFn:
        if callable(reward):
            return reward
        scenario = self.world.scenario
        if reward is None and callable(getattr(scenario, "reward", None)):
            return scenario.reward  # the scenario's own: reward(metrics, previous) -> float
        name = reward if reward is not None else getattr(scenario, "MAIN_METRIC", None) or next(iter(metrics), None)
        if name not in metrics:
            raise ValueError(f"reward {name!r}: the scenario has no such metric; its metrics are {sorted(metrics)}")
        self.reward_metric = name

        def change(now: Mapping[str, float], before: Mapping[str, float]) -> float:
            return float(now[name]) - float(before[name])

        return change

    def _adopt(self, world: World) -> None:
        """Make ``world`` (built by ``_build``) the episode's: the phases split at the policy's decision."""
        self.world = world
        self.group = group = world.groups[self._group_index]
        phases, d = world._phases, world.decision_phase[group.index]
        names = [name for name, _ in phases]
        p = names.index("physics")
        self._before_decision = phases[:d]  # ... the chosen group's sensors: run before an action comes
        self._acting = phases[d:p]  # its decision (the action), its actuation, the later groups'
        self._after_physics = phases[p + 1 :]  # the scenario's after_step

    def _make_action_spec(self) -> specs.BoundedArray:
        g = self.group
        v = g.rtype.max_speed
        return specs.BoundedArray((g.n, 2), np.float64, -v, v, name="tracks")

    def _make_observation_spec(self) -> collections.OrderedDict:
        g = self.group
        n, rt, k = g.n, g.rtype, g.senses.max_blobs
        f8 = np.float64
        return collections.OrderedDict(
            proximity=specs.BoundedArray((n, rt.n_proximity), f8, 0.0, rt.proximity_range, name="proximity"),
            light=specs.BoundedArray((n, rt.n_proximity), f8, 0.0, 1.0, name="light"),
            ground=specs.BoundedArray((n, rt.n_ground), f8, 0.0, 1.0, name="ground"),
            blob_distance=specs.BoundedArray((n, k), f8, 0.0, np.inf, name="blob_distance"),
            blob_bearing=specs.BoundedArray((n, k), f8, -np.pi, np.pi, name="blob_bearing"),
            blob_colour=specs.BoundedArray((n, k, 3), f8, 0.0, 1.0, name="blob_colour"),
            blob_valid=specs.Array((n, k), bool, name="blob_valid"),
            odometry=specs.Array((n, 3), f8, name="odometry"),
            holding=specs.Array((n,), bool, name="holding"),
            grip_result=specs.BoundedArray((n,), np.int8, GRIP_NOTHING_IN_REACH, GRIP_OK, name="grip_result"),
        )

    # --- dm_control's Task ------------------------------------------------------------------------

    def initialize_episode(self, physics: SwarmPhysics) -> None:
        self.close_outputs(complete=False)
        seed = episode_seed(self.seed, self.episode)
        if not (self._fresh and self.world.seed == seed):
            timer = self.world.timer
            world = self._build(seed)
            world.timer = timer
            self._adopt(world)
            physics.reload_world(world)
        self._fresh = False
        if self.record is not None:
            folder = Path(self.record) / f"episode_{self.episode:03d}"
            self._outputs = _EpisodeOutputs(self.world, folder, self.record_senses, self.video, self.video_fps)
        self.episode += 1
        self._metrics = self._sample()
        if self._outputs is not None:
            self._outputs.tick()
        self._reward, self._discount = 0.0, None
        self._run(self._before_decision)

    def before_step(self, action: Any, physics: SwarmPhysics) -> None:
        a = self.check_action(action)
        self._policy.command = Command(left=a[:, 0], right=a[:, 1])
        self._run(self._acting)

    def after_step(self, physics: SwarmPhysics) -> None:
        world = self.world
        self._run(self._after_physics)
        if self._outputs is not None:
            self._outputs.tick()
        k = world.ticks
        finished = world.scenario.is_finished(world)
        last = finished or k >= self.ticks
        if k % self._per_sample == 0 or last:
            metrics = self._sample()
        else:
            metrics = world.scenario.metrics(world)
        self._reward = float(self._reward_fn(metrics, self._metrics))
        self._metrics = metrics
        if last:
            self._discount = 0.0 if finished else 1.0
            world.observe(self.group)  # the final state's readings (no next tick begins)
            self.close_outputs()
        else:
            self._run(self._before_decision)

    def get_observation(self, physics: SwarmPhysics) -> collections.OrderedDict:
        obs = self.group.last_obs
        b = obs.blobs
        return collections.OrderedDict(
            proximity=obs.proximity,
            light=obs.light,
            ground=obs.ground,
            blob_distance=b.distance,
            blob_bearing=b.bearing,
            blob_colour=b.colour,
            blob_valid=b.valid,
            odometry=obs.odometry,
            holding=np.asarray(obs.holding, bool),
            grip_result=np.asarray(obs.grip_result, np.int8),
        )

    def get_reward(self, physics: SwarmPhysics) -> float:
        return self._reward

    def get_termination(self, physics: SwarmPhysics) -> float | None:
        return self._discount

    def action_spec(self, physics: SwarmPhysics) -> specs.BoundedArray:
        return self._action_spec

    def observation_spec(self, physics: SwarmPhysics) -> collections.OrderedDict:
        return self._observation_spec

    # --- the loop ---------------------------------------------------------------------------------

    def check_action(self, action: Any) -> np.ndarray:
        """The action as an (n, 2) float array; ValueError naming the spec if it is not in it."""
        spec = self._action_spec
        try:
            a = np.array(action, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"action: cannot be read as an array of track speeds ({exc})") from None
        if a.shape != spec.shape:
            raise ValueError(
                f"action has shape {a.shape}; the spec is {spec.shape}: left and right track speeds (m/s) "
                f"of the {spec.shape[0]} robots of group {self.group.label!r}"
            )
        v = float(spec.maximum)
        if not np.all(np.abs(a) <= v):  # nan fails too
            bad = np.argwhere(~(np.abs(a) <= v))[0]
            raise ValueError(
                f"action[{bad[0]}, {bad[1]}] = {float(a[tuple(bad)])!r} is outside the spec: track speeds lie in "
                f"[{-v:g}, {v:g}] m/s ({self.group.rtype.name} max_speed)"
            )
        return a

    def _run(self, phases: list) -> None:
        timer = self.world.timer
        if timer is None:
            for _, phase in phases:
                phase()
            return
        clock = time.perf_counter
        for name, phase in phases:
            t0 = clock()
            phase()
            timer[name] = timer.get(name, 0.0) + clock() - t0

    def _sample(self) -> dict[str, float]:
        """A sample as ``swarm-mj run`` takes it (the bodies' check; the outputs when recording)."""
        outputs = self._outputs
        return sample_stages(self.world, lambda metrics: metrics if outputs is None else outputs.sample(metrics))

    def fail(self, message: str) -> None:
        """The physics failed: write the outputs up to the last good sample, marked failed."""
        if self._outputs is not None:
            outputs, self._outputs = self._outputs, None
            outputs.close(failure=message)

    def close_outputs(self, complete: bool = True) -> None:
        """Finish the episode's outputs, if any are being written."""
        if self._outputs is not None:
            t0, timer = time.perf_counter(), self.world.timer
            outputs, self._outputs = self._outputs, None
            outputs.close(complete=complete)
            if timer is not None:
                timer["recording"] = timer.get("recording", 0.0) + time.perf_counter() - t0


class SwarmEnv(control.Environment):
    """``control.Environment`` over a ``SwarmTask``: a physics failure ends the episode with
    ``SwarmPhysicsError``, and ``close`` finishes the outputs of an episode left unfinished."""

    def __init__(self, physics: SwarmPhysics, task: SwarmTask):
        super().__init__(physics, task, n_sub_steps=task.world.substeps)

    @property
    def world(self) -> World:
        """The current episode's world (world truth: ``world.poses()``, ``world.scenario``...)."""
        return self._task.world

    @property
    def group(self) -> Group:
        """The group the actions drive."""
        return self._task.group

    def step(self, action: Any) -> dm_env.TimeStep:
        try:
            return super().step(action)
        except PhysicsError as exc:
            self._reset_next_step = True
            self._task.fail(str(exc))
            raise SwarmPhysicsError(str(exc)) from exc

    def close(self) -> None:
        self._task.close_outputs(complete=False)
        super().close()


def _load(scenario: str | Path | Config, sets: Sequence[str], overrides: dict[str, Any]) -> Config:
    """The scenario with ``--set``-style assignments and keyword overrides ("__" for ".")."""
    if not sets and not overrides:
        return scenario if isinstance(scenario, Config) else load_config(scenario)
    data = scenario.model_dump(mode="json") if isinstance(scenario, Config) else read_toml(Path(scenario))
    for assignment in sets:
        apply_override(data, assignment)
    for key, value in overrides.items():
        set_dotted(data, key.replace("__", "."), value, origin="make_env")
    return validate(data)


def make_env(
    scenario: str | Path | Config,
    group: int | str = 0,
    seed: int | None = None,
    *,
    duration: float | None = None,
    sets: Sequence[str] = (),
    reward: str | RewardFn | None = None,
    record: str | Path | None = None,
    record_senses: bool = False,
    video: bool = False,
    video_fps: float = 5.0,
    force: bool = False,
    plugin: str | Path | Sequence[str | Path] = (),
    **overrides: Any,
) -> SwarmEnv:
    """A dm_control environment (``dm_env.Environment``) over ``scenario`` whose actions drive the
    robots of swarm group ``group`` (see the module for the specs).

    Args:
        scenario: a scenario file (TOML) or a ``Config``.
        group: the driven group, by index in ``[[swarm]]`` or by label (its ``name``, else robot).
        seed: the run seed of the first episode (default: the file's ``run.seed``).
        duration: ``run.duration`` (s): where episodes end.
        sets: ``--set``-style ``"dotted.key=value"`` overrides (values in TOML syntax).
        reward: the name of a metric (reward: its change per step), a function
            ``reward(metrics, previous) -> float`` of the scenario's metrics after and before the
            step, or None: the scenario class's own ``reward`` method if it has one, else the
            change of its ``MAIN_METRIC`` (else of the first metric it names).
        record: a folder: each episode writes ``swarm-mj run --record``'s outputs into
            ``record/episode_NNN`` (a non-empty folder is refused unless ``force``).
        record_senses: also record the sensor readings (``--record-senses``).
        video: also write video.mp4 (``--video``, ``video_fps`` frames per simulated second).
        plugin: plugin modules or ``.py`` files to load first (as the CLI's ``--plugin``).
        **overrides: keyword overrides, "__" standing for ".": ``swarm__0__count=4``,
            ``run__sample_period=0.5`` (values as Python values).

    Raises:
        ConfigError: a bad scenario or override; PluginError: a plugin that cannot be loaded;
        OutputExists: ``record`` is not empty; ValueError: no such group or reward metric.
    """
    plugins = [plugin] if isinstance(plugin, str | Path) else list(plugin)
    load_plugins([str(p) for p in plugins])
    sets = list(sets)
    if duration is not None:
        sets.append(f"run.duration={float(duration)!r}")
    config = _load(scenario, sets, overrides)
    if record is not None:
        record = Path(record)
        if record.exists() and (not record.is_dir() or any(record.iterdir())) and not force:
            raise OutputExists(f"record folder {record} exists and is not empty (use force=True to replace it)")
        if force and record.exists():
            shutil.rmtree(record) if record.is_dir() else record.unlink()
    task = SwarmTask(
        config,
        group,
        config.run.seed if seed is None else seed,
        reward=reward,
        record=record,
        record_senses=record_senses,
        video=video,
        video_fps=video_fps,
    )
    return SwarmEnv(SwarmPhysics.from_world(task.world), task)
