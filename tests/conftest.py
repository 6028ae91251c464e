"""Shared helpers: the command line, worlds built from a scenario dict, direct driving, and a
throw-away models folder for bad-model tests."""

from __future__ import annotations

import socket
import sys
from pathlib import Path

import numpy as np
import pytest

from swarm_mj import registry, robots
from swarm_mj.cli import main
from swarm_mj.config import validate
from swarm_mj.control import Command
from swarm_mj.registry import CONTROLLERS, SCENARIOS
from swarm_mj.world import World

#: The repository, and the tests' data files.
ROOT = Path(__file__).resolve().parent.parent
DATA = ROOT / "tests" / "data"

ROBOT_FIDELITY = [("footbot", "full"), ("footbot", "fast"), ("sbot", "full"), ("sbot", "fast")]


def cli(*args) -> int:
    """Run ``swarm-mj ARGS`` in this process; its exit status."""
    with pytest.raises(SystemExit) as exc:
        main([str(a) for a in args])
    return exc.value.code


def free_port() -> int:
    """A TCP port on the loopback that nothing listens on now."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_for_port(port: int, what: str, seconds: float = 60.0) -> None:
    """Wait until something listens on loopback ``port`` (a server a test started)."""
    import time

    deadline = time.monotonic() + seconds
    while True:
        with socket.socket() as s:
            if s.connect_ex(("127.0.0.1", port)) == 0:
                return
        assert time.monotonic() < deadline, f"{what} did not start on port {port}"
        time.sleep(0.2)


def default_sigint() -> None:
    """``preexec_fn`` for a child a test interrupts with SIGINT: restore the default action. A
    shell without job control starts background commands with SIGINT ignored (POSIX), and Python
    keeps an inherited SIG_IGN instead of installing its KeyboardInterrupt handler, so a suite run
    as ``.ci/run &`` would see the child ignore the test's Ctrl-C."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_DFL)


def stop_all(procs: list) -> None:
    """Terminate server processes (last started first), killing any that do not stop in 20 s."""
    import subprocess

    for p in reversed(procs):
        p.terminate()
    for p in procs:
        try:
            p.wait(timeout=20)
        except subprocess.TimeoutExpired:
            p.kill()


def scenario(
    robot: str = "footbot",
    fidelity: str = "full",
    poses=None,
    count: int | None = None,
    size=(5.0, 5.0),
    params=None,
    control_period: float = 0.1,
    **swarm,
) -> dict:
    poses = [[1.0, 2.5, 0.0]] if poses is None and "start_zone" not in swarm else poses
    entry = {
        "robot": robot,
        "fidelity": fidelity,
        "count": count or len(poses),
        "controller": "constant",
        "params": params or {},
        **swarm,
    }
    if poses is not None:
        entry["start_poses"] = poses
    return {"run": {"control_period": control_period}, "arena": {"size": list(size)}, "swarm": [entry]}


def make_world(**kwargs) -> World:
    arena = kwargs.pop("arena", None)
    data = scenario(**kwargs)
    if arena is not None:
        data["arena"] = arena
    return World(validate(data))


def drive(world: World, left, right, seconds: float, group: int = 0, **cmd) -> None:
    """Bypass the controller: command the group directly for ``seconds``."""
    g = world.groups[group]
    first = True
    for _ in range(round(seconds / world.control_period)):
        extra = cmd if first else {}
        world.actuate(
            g,
            Command(
                left=np.broadcast_to(left, (g.n,)).astype(float),
                right=np.broadcast_to(right, (g.n,)).astype(float),
                **extra,
            ),
        )
        first = False
        world.advance()


@pytest.fixture(params=ROBOT_FIDELITY, ids=lambda p: f"{p[0]}-{p[1]}")
def robot_fidelity(request):
    return request.param


@pytest.fixture
def model_dir(monkeypatch, tmp_path):
    """A models folder of its own: ``add(name, xml)`` writes models/<name>/<name>.xml there and
    registers it as a robot type (the robot-type cache is cleared before and after)."""

    def add(name: str, xml: str) -> None:
        (tmp_path / name).mkdir()
        (tmp_path / name / f"{name}.xml").write_text(xml)
        monkeypatch.setitem(robots.ROBOTS, name, name)

    monkeypatch.setattr(robots, "models_dir", lambda: tmp_path)
    robots.robot_type.cache_clear()
    yield add
    robots.robot_type.cache_clear()


@pytest.fixture(autouse=True)
def clean_registry():
    """Every test sees the registries as installed: plugins a test loads (``--plugin`` in this
    process) are forgotten after it, their modules dropped from ``sys.modules``."""
    saved = dict(CONTROLLERS.entries), dict(SCENARIOS.entries), dict(registry._loaded)
    yield
    for name in set(registry._loaded.values()) - set(saved[2].values()):
        sys.modules.pop(name, None)
    CONTROLLERS._entries, SCENARIOS._entries = saved[0], saved[1]
    registry._loaded.clear()
    registry._loaded.update(saved[2])
