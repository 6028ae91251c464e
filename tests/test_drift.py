"""Odometry drift (Pini 2013, Algorithm 1) and odometry."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import drive, make_world

from swarm_mj import actuation, odometry


def test_apply_drift_algorithm_1():
    left = np.array([0.1, -0.1, 0.1, -0.1])
    right = np.array([0.1, 0.1, -0.1, -0.1])
    mu = np.full(4, 0.2)
    al, ar = actuation.apply_drift(left, right, mu)
    np.testing.assert_allclose(ar, [0.12, 0.12, -0.1, -0.1])
    np.testing.assert_allclose(al, [0.1, -0.08, 0.1, -0.08])  # v (1 - mu) with v < 0


def test_apply_drift_line_5_read_as_a_left_speed_above_0():
    left = np.array([0.1, -0.1, 0.1, -0.1])
    right = np.array([0.1, 0.1, -0.1, -0.1])
    mu = np.full(4, 0.2)
    al, ar = actuation.apply_drift(left, right, mu, "left_forward")
    np.testing.assert_allclose(ar, [0.12, 0.12, -0.1, -0.1])  # lines 2-4 as printed
    np.testing.assert_allclose(al, [0.08, -0.1, 0.08, -0.1])  # v (1 - mu) with v > 0
    # the default is Alg. 1 as printed, the same arrays bit for bit
    default, printed = actuation.apply_drift(left, right, mu), actuation.apply_drift(left, right, mu, "as_printed")
    for got, want in zip(default, printed, strict=True):
        np.testing.assert_array_equal(got, want)


def test_drift_model_reaches_the_actuators_and_doubles_the_curvature():
    mu, b = 0.05, None
    radius = {}
    for model in ("as_printed", "left_forward"):
        world = make_world(fidelity="fast", poses=[[2.5, 1.5, 0.0]], drift_mu=mu, drift_model=model)
        assert world.groups[0].actuators.drift_model == model
        b = world.groups[0].rtype.wheel_separation
        radius[model] = _fit_circle(_straight_path(world))[1]
    # kinematic radii: b (1 + mu / 2) / mu as printed, b / (2 mu) with both tracks changed
    assert radius["as_printed"] == pytest.approx(b * (1 + mu / 2) / mu, rel=0.15)
    assert radius["left_forward"] == pytest.approx(b / (2 * mu), rel=0.15)
    with pytest.raises(Exception, match="drift_model = 'both': allowed as_printed, left_forward"):
        make_world(fidelity="fast", drift_model="both")


def test_mu_is_rayleigh():
    rng = np.random.default_rng(3)
    mu = actuation.sample_mu(rng, 0.0134, 200_000)
    assert mu.mean() == pytest.approx(0.0134 * np.sqrt(np.pi / 2), rel=0.01)
    assert mu.std() == pytest.approx(0.0134 * np.sqrt((4 - np.pi) / 2), rel=0.01)
    assert np.all(actuation.sample_mu(rng, 0.0, 5) == 0)


def _straight_path(world) -> np.ndarray:
    """(60, 2) positions of robot 0, 0.1 s apart, commanded straight at 0.1 m/s after 0.5 s."""
    drive(world, 0.1, 0.1, 0.5)
    path = []
    for _ in range(60):
        drive(world, 0.1, 0.1, 0.1)
        path.append(world.poses()[0, :2].copy())
    return np.asarray(path)


def _fit_circle(xy: np.ndarray) -> tuple[np.ndarray, float]:
    a = np.column_stack([2 * xy, np.ones(len(xy))])
    sol = np.linalg.lstsq(a, (xy**2).sum(axis=1), rcond=None)[0]
    centre = sol[:2]
    return centre, float(np.sqrt(sol[2] + centre @ centre))


@pytest.mark.parametrize("mu", [0.05, 0.2])
def test_fixed_mu_curves_left_with_kinematic_radius(robot_fidelity, mu):
    robot, fidelity = robot_fidelity
    world = make_world(robot=robot, fidelity=fidelity, poses=[[2.5, 1.5, 0.0]], drift_mu=mu)
    b = world.groups[0].rtype.wheel_separation
    centre, radius = _fit_circle(_straight_path(world))
    expected = b * (1 + mu / 2) / mu
    print(f"{robot}/{fidelity} mu={mu}: radius {radius:.4f} m, kinematic {expected:.4f} m")
    assert radius == pytest.approx(expected, rel=0.15)
    # curves to the left: the centre lies on the robot's left (+y at start)
    assert centre[1] > 1.5
    # odometry, integrating the commanded speeds, reports a straight line along x
    odo = world.groups[0].actuators.odometry[0]
    assert odo[0] == pytest.approx(0.1 * 6.5, rel=1e-6)
    assert abs(odo[1]) < 1e-9 and abs(odo[2]) < 1e-9


def test_odometry_arc_is_exact():
    pose = np.zeros((1, 3))
    b, v = 0.14, 0.1
    # a full circle of radius R = b (vl + vr) / (2 (vr - vl)) closes on itself
    left, right = np.array([v]), np.array([2 * v])
    w = (right - left) / b
    period = 2 * np.pi / w[0]
    steps = 100
    for _ in range(steps):
        pose = odometry.integrate(pose, left, right, b, period / steps)
    np.testing.assert_allclose(pose[0, :2], [0, 0], atol=1e-12)
    half = odometry.integrate(np.zeros((1, 3)), left, right, b, period / 2)
    radius = 0.5 * (left + right) / w
    np.testing.assert_allclose(half[0, :2], [0, 2 * radius[0]], atol=1e-12)


def test_odometry_reset_and_unaware_of_drift(robot_fidelity):
    robot, fidelity = robot_fidelity
    world = make_world(robot=robot, fidelity=fidelity, poses=[[1.0, 2.5, 0.0]], drift_mu=0.1)
    drive(world, 0.1, 0.1, 2.0)
    assert world.groups[0].actuators.odometry[0, 0] == pytest.approx(0.2)
    drive(world, 0.0, 0.0, 0.1, odometry_reset=np.array([True]))
    np.testing.assert_allclose(world.groups[0].actuators.odometry[0], 0.0)
