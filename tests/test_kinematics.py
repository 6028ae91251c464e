"""Drive kinematics against the differential-drive model, both robots at both fidelities."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import drive, make_world


def test_straight_20s_covers_2m(robot_fidelity):
    robot, fidelity = robot_fidelity
    world = make_world(robot=robot, fidelity=fidelity, poses=[[0.5, 2.5, 0.0]])
    drive(world, 0.1, 0.1, 20.0)
    x, y, yaw = world.poses()[0]
    assert (x - 0.5) == pytest.approx(2.0, rel=0.03)
    assert abs(y - 2.5) < 0.02 and abs(yaw) < 0.02


@pytest.mark.parametrize("sign", [1, -1])
def test_turn_on_spot_rate(robot_fidelity, sign):
    """+-0.05 m/s per side: yaw rate within 15 % of 2v/b (measured ratio printed)."""
    robot, fidelity = robot_fidelity
    world = make_world(robot=robot, fidelity=fidelity, poses=[[2.5, 2.5, 0.0]])
    b = world.groups[0].rtype.wheel_separation
    drive(world, -0.05 * sign, 0.05 * sign, 1.0)  # settle into the turn
    yaw0 = world.poses()[0, 2]
    turned = 0.0
    for _ in range(20):  # 2 s, unwrapping
        drive(world, -0.05 * sign, 0.05 * sign, 0.1)
        yaw = world.poses()[0, 2]
        turned += np.angle(np.exp(1j * (yaw - yaw0)))
        yaw0 = yaw
    rate = turned / 2.0
    expected = sign * 2 * 0.05 / b
    ratio = rate / expected
    print(f"{robot}/{fidelity}: turn-rate ratio {ratio:.3f}")
    assert ratio == pytest.approx(1.0, abs=0.15)
    centre = world.poses()[0, :2]
    assert np.linalg.norm(centre - [2.5, 2.5]) < 0.02  # on the spot


def test_speed_is_clipped_to_max(robot_fidelity):
    robot, fidelity = robot_fidelity
    world = make_world(robot=robot, fidelity=fidelity, poses=[[0.5, 2.5, 0.0]])
    vmax = world.groups[0].rtype.max_speed
    drive(world, 5.0, 5.0, 5.0)
    assert (world.poses()[0, 0] - 0.5) == pytest.approx(5 * vmax, rel=0.03)
