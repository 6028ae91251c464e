"""Constant track speeds: for calibration and physics tests."""

from __future__ import annotations

import numpy as np

from swarm_mj.control import Command, Controller, Observation


class Constant(Controller):
    """Every robot drives its tracks at fixed speeds.

    Params:
        left, right: track speeds, m/s.
    """

    STATES = ("driving",)
    PARAMS = {"left": 0.0, "right": 0.0}
    # SENSES stays None (every sense is cast): calibration and tests read what it does not

    def step(self, obs: Observation) -> Command:
        n = obs.n
        return Command(
            left=np.full(n, float(self.params["left"])),
            right=np.full(n, float(self.params["right"])),
        )
