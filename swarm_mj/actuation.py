"""From commanded track speeds to the physics: clipping, drift, and the two drive models."""

from __future__ import annotations

import math

import mujoco
import numba
import numpy as np


def clip_speeds(speed: np.ndarray, max_speed: float) -> np.ndarray:
    """Track speeds clipped to [-max_speed, max_speed], m/s."""
    return np.minimum(np.maximum(speed, -max_speed), max_speed)


def apply_drift(left: np.ndarray, right: np.ndarray, mu: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pini 2013, Algorithm 1 (lines 2-7): the speeds the tracks actually get.

    A right speed > 0 becomes v (1 + mu); a left speed < 0 becomes v (1 - mu); the others are
    unchanged. The robot drifts to the left of its direction of motion and does not know it.

    Args:
        left, right: (n,) commanded track speeds, m/s.
        mu: (n,) mu_noise of each robot.
    """
    right = np.where(right > 0, right * (1 + mu), right)
    left = np.where(left < 0, left * (1 - mu), left)
    return left, right


def sample_mu(rng: np.random.Generator, sigma: float, n: int) -> np.ndarray:
    """Pini 2013, Algorithm 1 (line 9): mu_noise ~ Rayleigh(sigma); zeros when sigma = 0."""
    if sigma <= 0:
        return np.zeros(n)
    return rng.rayleigh(sigma, size=n)


class TrackDrive:
    """Writes a group's applied track speeds into the model once per control tick.

    Full fidelity: the speed is the surface velocity of each side's track (and wheel) geoms along
    their axis. Fast fidelity: the planar body's joint servos get the yaw rate w = (v_r - v_l)/b
    and the velocity v = (v_l + v_r)/2 along the heading the robot will have half-way through
    the control period, so that over the period it moves along the chord of the kinematic arc.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        fidelity: str,
        wheel_separation: float,
        left_geoms: np.ndarray,
        right_geoms: np.ndarray,
        actuators: np.ndarray,
        period: float,
    ):
        self.model = model
        self.fidelity = fidelity
        self.b = wheel_separation
        self.left_geoms = left_geoms  # (n, k) geom ids, full fidelity
        self.right_geoms = right_geoms
        self.actuators = actuators  # (n, 3) x, y, yaw servo ids, fast fidelity
        self.period = period

    def apply(self, data: mujoco.MjData, left: np.ndarray, right: np.ndarray, yaw: np.ndarray) -> None:
        """Applied track speeds (n,) m/s; ``yaw`` (n,) the robots' headings now (fast fidelity)."""
        if self.fidelity == "full":
            sv = self.model.geom_surfacevel
            sv[self.left_geoms, 2] = left[:, None]
            sv[self.right_geoms, 2] = right[:, None]
        else:
            _servo_targets(data.ctrl, self.actuators, left, right, yaw, self.b, self.period)


@numba.njit(cache=True, nogil=True)
def _servo_targets(ctrl, actuators, left, right, yaw, b, period):
    """Fast fidelity's joint velocity targets: v along the mid-period heading, and w."""
    for i in range(len(left)):
        v = 0.5 * (left[i] + right[i])
        w = (right[i] - left[i]) / b
        heading = yaw[i] + 0.5 * w * period
        ctrl[actuators[i, 0]] = v * math.cos(heading)
        ctrl[actuators[i, 1]] = v * math.sin(heading)
        ctrl[actuators[i, 2]] = w
