"""Odometry: the robot's own pose estimate, integrated from the speeds it commanded.

The robot does not know its drift (Pini 2013, Sect. 4.3): odometry integrates the commanded,
clipped speeds, not the speeds applied to the tracks.
"""

from __future__ import annotations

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
    v = 0.5 * (left + right)
    w = (right - left) / b
    yaw = pose[:, 2]
    dyaw = w * dt
    small = np.abs(dyaw) < 1e-9
    safe_w = np.where(small, 1.0, w)
    # exact arc; straight-line limit where the turn is negligible
    dx = np.where(small, v * dt * np.cos(yaw + dyaw / 2), v / safe_w * (np.sin(yaw + dyaw) - np.sin(yaw)))
    dy = np.where(small, v * dt * np.sin(yaw + dyaw / 2), -v / safe_w * (np.cos(yaw + dyaw) - np.cos(yaw)))
    out = pose.copy()
    out[:, 0] += dx
    out[:, 1] += dy
    out[:, 2] = np.angle(np.exp(1j * (yaw + dyaw)))
    return out
