"""Odometry: the robot's own pose estimate, integrated from the speeds it commanded.

The robot does not know its drift (Pini 2013, Sect. 4.3): odometry integrates the commanded,
clipped speeds, not the speeds applied to the tracks.
"""

from __future__ import annotations

import math

import numba
import numpy as np


def integrate(pose: np.ndarray, left: np.ndarray, right: np.ndarray, b: float, dt: float) -> np.ndarray:
    """Differential-drive pose after ``dt`` s at constant track speeds (exact arc).

    Args:
        pose: (n, 3) x, y (m), yaw (rad).
        left, right: (n,) track speeds, m/s.
        b: wheel separation, m.
        dt: duration, s.

    Returns:
        (n, 3) new poses.
    """
    return _integrate(np.ascontiguousarray(pose, float), np.asarray(left, float), np.asarray(right, float), b, dt)


@numba.njit(cache=True, nogil=True)
def _integrate(pose, left, right, b, dt):
    out = pose.copy()
    for i in range(len(pose)):
        v = 0.5 * (left[i] + right[i])
        w = (right[i] - left[i]) / b
        dyaw = w * dt
        yaw = pose[i, 2]
        if abs(dyaw) < 1e-9:  # straight-line limit where the turn is negligible
            out[i, 0] += v * dt * math.cos(yaw + dyaw / 2)
            out[i, 1] += v * dt * math.sin(yaw + dyaw / 2)
        else:  # exact arc of radius v / w
            out[i, 0] += v / w * (math.sin(yaw + dyaw) - math.sin(yaw))
            out[i, 1] += -v / w * (math.cos(yaw + dyaw) - math.cos(yaw))
        out[i, 2] = math.atan2(math.sin(yaw + dyaw), math.cos(yaw + dyaw))
    return out


@numba.njit(cache=True, nogil=True)
def in_world(origin: np.ndarray, pose: np.ndarray) -> np.ndarray:
    """(n, 3) odometry poses (x, y, yaw) of frames that started at world poses ``origin`` (n, 3),
    composed into the world frame (yaw wrapped to [-pi, pi])."""
    out = np.empty_like(pose)
    for i in range(len(pose)):
        c, s = math.cos(origin[i, 2]), math.sin(origin[i, 2])
        out[i, 0] = origin[i, 0] + c * pose[i, 0] - s * pose[i, 1]
        out[i, 1] = origin[i, 1] + s * pose[i, 0] + c * pose[i, 1]
        yaw = origin[i, 2] + pose[i, 2]
        out[i, 2] = math.atan2(math.sin(yaw), math.cos(yaw))
    return out
