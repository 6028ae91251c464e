"""Bad input raises errors that name what is wrong and where."""

from __future__ import annotations

import pytest
from conftest import scenario

from swarm_mj import robots
from swarm_mj.config import ConfigError, validate
from swarm_mj.world import World


def test_missing_model_file(monkeypatch):
    monkeypatch.setitem(robots.ROBOTS, "ghostbot", "ghostbot")
    with pytest.raises(FileNotFoundError, match=r"models/ghostbot/ghostbot\.xml"):
        robots.robot_type("ghostbot")


def test_malformed_model_file(model_dir):
    model_dir("brokenbot", "<mujoco><worldbody><body name='a'><geom size=")
    with pytest.raises(ValueError, match=r"cannot load model .*brokenbot\.xml"):
        robots.robot_type("brokenbot")


def test_model_without_constants(model_dir):
    model_dir(
        "plainbot",
        "<mujoco><worldbody><body name='plainbot'><freejoint/><geom name='track_left' size='0.1'/>"
        "<geom name='track_right' size='0.1'/></body></worldbody></mujoco>",
    )
    with pytest.raises(ValueError, match=r'plainbot\.xml lacks <custom><numeric name="wheel_separation">'):
        robots.robot_type("plainbot")


def test_model_without_a_chassis(model_dir):
    numerics = "".join(
        f'<numeric name="{k}" data="0.1"/>'
        for k in ("wheel_separation", "max_speed", "body_radius", "proximity_range", "camera_range", "gripper_reach",
                  "height")
    )  # fmt: skip
    model_dir(
        "hullless",
        f"<mujoco><custom>{numerics}</custom><worldbody><body name='hullless'><freejoint/>"
        "<geom name='track_left' size='0.1'/><geom name='track_right' size='0.1'/></body></worldbody></mujoco>",
    )
    with pytest.raises(ValueError, match=r'hullless\.xml needs its collision hull as a geom named "chassis"'):
        robots.robot_type("hullless")


def test_arena_too_small_for_its_robots():
    data = scenario(poses=None, count=60, start_zone="arena", size=(1.0, 1.0))
    with pytest.raises(ValueError, match=r"swarm\.0: 60 robots .* do not fit in zone 'arena'"):
        World(validate(data))


def test_zone_outside_arena():
    data = scenario()
    data["arena"]["zones"] = [{"name": "nest", "rect": [4.0, 0.0, 6.0, 1.0], "grey": 0.0}]
    with pytest.raises(ConfigError, match=r"zone 'nest': rect = \[4\.0, 0\.0, 6\.0, 1\.0\] must satisfy"):
        validate(data)


def test_start_pose_outside_arena():
    data = scenario(poses=[[7.0, 1.0, 0.0]])
    with pytest.raises(ConfigError, match=r"swarm\.0\.start_poses\.0 = \[7\.0, 1\.0\] lies outside"):
        validate(data)


def test_unknown_start_zone():
    data = scenario(poses=None, count=2, start_zone="nowhere")
    with pytest.raises(ConfigError, match=r"swarm\.0\.start_zone: .*no zone named 'nowhere'"):
        validate(data)


def test_control_period_not_multiple_of_physics_dt():
    data = scenario()
    data["run"].update(physics_dt=0.003, control_period=0.1)
    with pytest.raises(ConfigError, match=r"control_period = 0\.1 must be a whole multiple of run\.physics_dt"):
        validate(data)


@pytest.mark.parametrize("count", [10**9, 5001])
def test_a_swarm_too_large_for_memory_is_refused_naming_the_key(count):
    """Counts beyond the schema's 5000 robots per swarm never reach the builder (no allocation)."""
    with pytest.raises(ConfigError, match=r"swarm\.0\.count: .*less than or equal to 5000"):
        validate(scenario(count=count, start_zone="arena", poses=None))


def test_a_swarm_that_does_not_fit_its_start_zone_is_refused_before_any_physics(tmp_path):
    from conftest import cli

    path = tmp_path / "crowd.toml"
    path.write_text('[arena]\nsize = [2.0, 2.0]\n[[swarm]]\nrobot = "footbot"\ncount = 5000\nstart_zone = "arena"\n')
    assert cli("run", path, "--out", tmp_path / "out") == 2
    assert not (tmp_path / "out").exists()
