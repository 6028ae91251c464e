"""From a controller's commands to the physics: LEDs, odometry, clipping, drift and the drive.

``Actuators`` holds one group's actuator state (the drift mu of each robot, the odometry
estimate, the LED colours, the last commanded speeds and the gripper's last result) and applies
one tick's ``Command`` except gripping, which the scenario decides (``Scenario.grip``).
"""

from __future__ import annotations

import mujoco
import numba
import numpy as np

from swarm_mj import odometry
from swarm_mj.control import GRIP_NONE, Command, RobotType
from swarm_mj.fidelity import Drive

#: The readings of Algorithm 1's line 5 (``SwarmConfig.drift_model``): as printed (a left speed
#: < 0 is changed) or a left speed > 0 (the drift per metre of straight motion doubles).
DRIFT_MODELS = ("as_printed", "left_forward")


def apply_drift(
    left: np.ndarray, right: np.ndarray, mu: np.ndarray, model: str = "as_printed"
) -> tuple[np.ndarray, np.ndarray]:
    """Pini 2013, Algorithm 1 (lines 2-7): the speeds the tracks actually get.

    A right speed > 0 becomes v (1 + mu); a left speed < 0 becomes v (1 - mu); the others are
    unchanged. The robot drifts to the left of its direction of motion and does not know it.
    With ``model`` "left_forward" line 5 reads "a left speed > 0" instead: a left speed > 0
    becomes v (1 - mu), the others are unchanged.

    Args:
        left, right: (n,) commanded track speeds, m/s.
        mu: (n,) mu_noise of each robot.
        model: one of ``DRIFT_MODELS``.
    """
    return _drift(
        np.ascontiguousarray(left, float),
        np.ascontiguousarray(right, float),
        np.ascontiguousarray(mu, float),
        model == "left_forward",
    )


@numba.njit(cache=True, nogil=True)
def _drift(left, right, mu, left_forward):
    """``apply_drift``'s speeds, robot by robot."""
    out_l, out_r = left.copy(), right.copy()
    for i in range(len(left)):
        if right[i] > 0:
            out_r[i] = right[i] * (1 + mu[i])
        if (left[i] > 0) if left_forward else (left[i] < 0):
            out_l[i] = left[i] * (1 - mu[i])
    return out_l, out_r


@numba.njit(cache=True, nogil=True)
def clip_speeds(speed: np.ndarray, max_speed: float) -> np.ndarray:
    """Track speeds (n,) float clipped to [-max_speed, max_speed], m/s (a copy)."""
    out = np.empty(len(speed))
    for i in range(len(speed)):
        out[i] = min(max(speed[i], -max_speed), max_speed)
    return out


def sample_mu(rng: np.random.Generator, sigma: float, n: int) -> np.ndarray:
    """Pini 2013, Algorithm 1 (line 9): mu_noise ~ Rayleigh(sigma); zeros when sigma = 0."""
    if sigma <= 0:
        return np.zeros(n)
    return rng.rayleigh(sigma, size=n)


class Actuators:
    """One group's actuators.

    Args:
        rtype: the group's robot type (speed limit, wheel separation).
        drive: the fidelity level's drive of the group's robots.
        n: robots in the group.
        drift_sigma: Rayleigh sigma of mu; drift_mu: a fixed mu instead (calibration), or None.
        drift_model: which speeds the drift changes (``DRIFT_MODELS``; ``apply_drift``).
        rng: the group's drift stream.
        period: the control period, s (odometry integrates over it).
    """

    def __init__(
        self,
        rtype: RobotType,
        drive: Drive,
        n: int,
        drift_sigma: float,
        drift_mu: float | None,
        rng: np.random.Generator,
        period: float,
        drift_model: str = "as_printed",
    ):
        self.rtype, self.drive = rtype, drive
        self.drift_sigma, self.drift_mu, self.drift_model = drift_sigma, drift_mu, drift_model
        self.rng = rng
        self.period = period
        self.mu = np.zeros(n)  # (n,) drift mu_noise
        self.odometry = np.zeros((n, 3))  # (n, 3) x, y (m), yaw (rad): the robot's own estimate
        #: (n, 3) world pose where each robot's odometry frame starts (its pose at the last reset);
        #: the world keeps it, for recordings (controllers never see it)
        self.odometry_origin = np.zeros((n, 3))
        #: (n, 3) ring colour, RGB in [0, 1]; all zero: off (renders show it: ``swarm_mj.scene``)
        self.led_rgb = np.zeros((n, 3))
        self.left = np.zeros(n)  # (n,) commanded (clipped) track speeds of the last tick, m/s
        self.right = np.zeros(n)
        self.grip_result = np.full(n, GRIP_NONE, dtype=np.int8)  # the gripper's last outcome

    def reset(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        n = len(self.mu)
        self.mu = np.zeros(n)
        self.resample_mu(np.arange(n))
        self.odometry = np.zeros((n, 3))
        self.grip_result = np.full(n, GRIP_NONE, dtype=np.int8)
        self.led_rgb = np.zeros((n, 3))
        self.left, self.right = np.zeros(n), np.zeros(n)
        self.drive.stop(model, data)

    def resample_mu(self, rows: np.ndarray) -> None:
        """Pini 2013, Algorithm 1 (lines 8-10): new mu at start and at every grip."""
        if self.drift_mu is not None:
            self.mu[rows] = self.drift_mu
        else:
            self.mu[rows] = sample_mu(self.rng, self.drift_sigma, len(rows))

    def set_leds(self, leds: np.ndarray) -> None:
        """Colour every robot's ring (leds (n, 3) or (3,) RGB)."""
        self.led_rgb[:] = leds

    def apply(self, model: mujoco.MjModel, data: mujoco.MjData, cmd: Command) -> None:
        """LEDs, odometry reset, then the track speeds: clipped, integrated by odometry as
        commanded, perturbed by drift, written to the drive."""
        if cmd.leds is not None:
            self.set_leds(cmd.leds)
        if cmd.odometry_reset is not None and np.any(cmd.odometry_reset):
            self.odometry[np.asarray(cmd.odometry_reset, bool)] = 0.0
        vmax = float(self.rtype.max_speed)
        self.left = clip_speeds(np.ascontiguousarray(cmd.left, float), vmax)
        self.right = clip_speeds(np.ascontiguousarray(cmd.right, float), vmax)
        b = self.rtype.wheel_separation
        self.odometry = odometry.integrate(self.odometry, self.left, self.right, b, self.period)
        applied_l, applied_r = _drift(self.left, self.right, self.mu, self.drift_model == "left_forward")
        self.drive.apply(model, data, applied_l, applied_r)

    @property
    def moving(self) -> np.ndarray:
        """(n,) bool: whether the last tick commanded any track speed."""
        return (np.abs(self.left) + np.abs(self.right)) > 1e-6
