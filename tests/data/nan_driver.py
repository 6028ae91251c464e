import numpy as np

from swarm_mj.control import Command, Controller


class NanDriver(Controller):
    """Drives straight, then commands NaN track speeds (a controller bug).

    Params:
        nan_after: s of simulated time before the NaN commands start.
    """

    PARAMS = {"nan_after": 1.0}

    def step(self, obs):
        v = np.full(self.n, np.nan if obs.t >= self.params["nan_after"] else 0.1)
        return Command(left=v, right=v)


CONTROLLERS = {"nan_driver": NanDriver}
