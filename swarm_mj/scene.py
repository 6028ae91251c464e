"""The world as it looks: the full compiled model, posed from the physics for renders.

The physics model (``World.model``) has no robot geom that only renders, and no sensor site or
rangefinder (``robots.robot_spec``): mj_step would place each of them every step for nobody,
which is about a third of a fast foot-bot step; nor the robots' rendering shells, bodies left
empty without them. The ``Scene`` is the same world compiled with all of them
(``builder.scene_spec``: the same joints in the same order, so the physics state carries over;
body ids differ, so look bodies up by name), and ``sync`` brings it to the world's present: the
state (qpos), what the world shows (the robots' LED rings, the floor zones, the lights on or
off), then kinematics. Renders, videos and MuJoCo's own rangefinders
(``sensors.proximity_mujoco``) read the scene; nothing in the loop does.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import mujoco
import numpy as np

from swarm_mj.arena import show_light, show_zones
from swarm_mj.builder import scene_spec

if TYPE_CHECKING:
    from swarm_mj.world import World

#: Colour of an LED ring whose LEDs are off (RGBA).
RING_OFF = np.array([0.9, 0.9, 0.9, 0.3])
#: Alpha of a lit ring: the translucent ring glows in the LEDs' colour in renders.
RING_LIT_ALPHA = 0.85


class Scene:
    """The full model of ``world`` (its spec compiled once) and its own data, kept apart from
    the physics: ``sync`` poses it from the world."""

    def __init__(self, world: World):
        self.world = world
        self.model = scene_spec(world.config).compile()
        self.data = mujoco.MjData(self.model)
        if self.model.nq != world.model.nq or self.model.njnt != world.model.njnt:
            raise RuntimeError("the scene's model must have the physics model's joints")
        m = self.model
        #: per group: (n, n_leds) LED geom ids and (n,) translucent ring ids
        self.leds = [
            np.array([[m.geom(f"{n}/led_{k:02d}").id for k in range(g.rtype.n_leds)] for n in g.names], int)
            for g in world.groups
        ]
        self.rings = [np.array([m.geom(f"{n}/turret").id for n in g.names], int) for g in world.groups]

    def sync(self) -> None:
        """Bring the scene to the world's present: state, LED rings, zones, lights, kinematics."""
        w, m, d = self.world, self.model, self.data
        d.qpos[:] = w.data.qpos
        d.time = w.data.time
        for g, leds, rings in zip(w.groups, self.leds, self.rings, strict=True):
            rgb = g.actuators.led_rgb
            m.geom_rgba[leds, :3] = rgb[:, None, :]
            lit = rgb.max(axis=1) > 0
            m.geom_rgba[rings] = np.where(
                lit[:, None], np.column_stack([rgb, np.full(len(rgb), RING_LIT_ALPHA)]), RING_OFF
            )
        for i, intensity in enumerate(w.senses.light_intensity):
            show_light(m, i, intensity > 0)
        mujoco.mj_kinematics(m, d)
        mujoco.mj_camlight(m, d)
        show_zones(m, d, w.layout)
