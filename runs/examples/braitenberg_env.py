"""Drive a swarm from Python: a hand-written Braitenberg vehicle over ``swarm_mj.env``'s observation
dict steers the ten foot-bots of ``footbots.toml`` (the Pini 2013 arena) for a minute and writes
the run's outputs, a Rerun recording included.

    python runs/examples/braitenberg_env.py            # -> out/braitenberg_env/episode_000/
    swarm-mj view out/braitenberg_env/episode_000/recording.rrd
    python runs/examples/braitenberg_env.py --view     # in dm_control's viewer (needs a display)
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import dm_env

    from swarm_mj.control import RobotType

SCENARIO = Path(__file__).resolve().parent / "footbots.toml"


class Braitenberg:
    """Towards the light, away from obstacles: Braitenberg's vehicles 2b and 3a in one, batched.

    Each robot's turn is the light ring's pull (crossed excitatory: more light on the left turns
    left) minus the proximity ring's push; it slows down as obstacles come close.

    Args:
        robot: the group's ``RobotType`` (``env.group.rtype``): its sensor angles, ranges, speed.
        speed: cruise speed, m/s.
    """

    def __init__(self, robot: RobotType, speed: float = 0.15):
        self.robot, self.speed = robot, speed
        self.sin = np.sin(robot.proximity_angles)  # (n_ir,) > 0 for sensors on the left

    def __call__(self, timestep: dm_env.TimeStep) -> np.ndarray:
        obs = timestep.observation
        close = 1.0 - obs["proximity"] / self.robot.proximity_range  # (n, n_ir) 0 far ... 1 touching
        light = obs["light"]  # (n, n_ir) in [0, 1]
        pull = (light @ self.sin) / (light.sum(axis=1) + 1e-6)  # (n,) in [-1, 1]: where the light is
        push = close @ self.sin  # (n,) obstacles on the left push right
        turn = 0.08 * pull - 0.25 * push  # m/s of track speed difference, per side
        v = self.speed * (1.0 - close.max(axis=1))
        vmax = self.robot.max_speed
        return np.clip(np.column_stack([v - turn, v + turn]), -vmax, vmax)  # (n, 2) left, right


def main(argv: list[str] | None = None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--duration", type=float, default=60.0, help="simulated seconds (default 60)")
    parser.add_argument("--out", type=Path, default=Path("out/braitenberg_env"), help="the recording's folder")
    parser.add_argument("--seed", type=int, default=None)
    parser.add_argument("--view", action="store_true", help="open dm_control's viewer instead of recording")
    args = parser.parse_args(argv)
    if args.view:
        os.environ["MUJOCO_GL"] = "glfw"  # the viewer's window; before swarm_mj picks EGL
    from swarm_mj.env import make_env

    # the swarm gathers under the light: the reward is the fall of its spread (m) per step
    env = make_env(
        SCENARIO,
        seed=args.seed,
        duration=args.duration,
        reward=lambda now, before: before["spread"] - now["spread"],
        record=None if args.view else args.out,
        force=True,
    )
    policy = Braitenberg(env.group.rtype)
    if args.view:
        from dm_control import viewer

        viewer.launch(env, policy=policy)
        return {}
    ts, total = env.reset(), 0.0
    while not ts.last():
        ts = env.step(policy(ts))
        total += ts.reward
    env.close()
    metrics = env.world.scenario.metrics(env.world)
    print(f"{env.world.time:.0f} simulated s: reward {total:+.3f} (spread {metrics['spread']:.2f} m)")
    print(f"outputs in {args.out / 'episode_000'}; swarm-mj view {args.out / 'episode_000' / 'recording.rrd'}")
    return {"reward": total, **metrics}


if __name__ == "__main__":
    main()
