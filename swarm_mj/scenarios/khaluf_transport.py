"""Khaluf & Rammig, Sect. 6: time-constrained transport tasks on three arenas (loop functions).

Task k (0-based) belongs to arena k: its production area (zone ``production_zones[k]``), its
object repository (zone ``repository_zones[k]``), its light (``arena.lights[k]``) and its
objects (``arena.sources[k]``: the first object stands at the source's position, the pick spot;
the others wait off the arena). A robot grips the object at the pick spot (the physical
gripper); the repository puts the next object there once the spot is clear. An object released
in its own production area while its task is active is one transported part; any released
object goes back to the repository's stock.

A task stops being active when it is done (``sizes[k]`` objects) or its deadline passes
(``deadlines[k]`` s). The environment then switches its light off and paints its production
area and its repository black (``closed_grey``): that is how robots learn it (they sense the
floor at either end of the track). The scenario never decides for a robot; it places the
robots in their bays of the robot repository at the start (``place_in_bays``).

Metrics every sample: delivered_T<k>, active_T<k>, robots_T<k> (robots reporting task k),
robots_waiting. Final metrics add, per task, the single-robot times per object (the time from
one delivery to the next by the same robot on the same task): trip_mean_T<k>, trip_sd_T<k>,
trips_T<k> (seconds), and done_at_T<k> (s, nan if never done).
"""

from __future__ import annotations

import dataclasses
from typing import TYPE_CHECKING, Any

import numpy as np

from swarm_mj.arena import Zone
from swarm_mj.controllers.khaluf_transport import bay_poses
from swarm_mj.scenarios.base import Scenario, grip_without_handover

if TYPE_CHECKING:
    from swarm_mj.world import World

#: where objects not in use wait: a row south of the arena, on the floor's margin (y, x0, dx), m
STOCK_Y, STOCK_X0, STOCK_DX = -0.5, 0.2, 0.2


class KhalufTransport(Scenario):
    """Three time-constrained transport tasks (Khaluf & Rammig, Sect. 6).

    Params:
        sizes: objects each task needs (S_i).
        deadlines: s, each task's soft deadline (D_i).
        production_zones: zone names, one per task.
        repository_zones: zone names, one per task.
        closed_grey: floor grey of a closed task's production area and repository.
        place_in_bays: put robot r in bay r of the robot repository at the start.
        hub: [w, h] m, the robot repository (for the bays).
    """

    PARAMS: dict[str, Any] = {
        "sizes": [70, 90, 110],
        "deadlines": [3000.0, 5000.0, 9000.0],
        "production_zones": ["production_1", "production_2", "production_3"],
        "repository_zones": ["repository_1", "repository_2", "repository_3"],
        "closed_grey": 0.0,
        "place_in_bays": True,
        "hub": [3.0, 2.1],
    }

    @classmethod
    def check_params(cls, params: dict[str, Any]) -> dict[str, Any]:
        full = super().check_params(params)
        m = len(full["sizes"])
        for key in ("deadlines", "production_zones", "repository_zones"):
            if len(full[key]) != m:
                raise ValueError(f"scenario {key}: {len(full[key])} entries for {m} tasks (sizes)")
        if any(s < 1 for s in full["sizes"]) or any(d <= 0 for d in full["deadlines"]):
            raise ValueError("scenario sizes must be >= 1 and deadlines > 0 s")
        return full

    @property
    def m(self) -> int:
        return len(self.params["sizes"])

    # --- lifecycle ------------------------------------------------------------------------------

    def initialize_episode(self, world: World) -> None:
        layout = world.layout
        if len(layout.sources) < self.m or len(layout.lights) < self.m:
            raise ValueError(f"scenario khaluf_transport: the arena needs {self.m} sources and {self.m} lights")
        for name in self.params["production_zones"] + self.params["repository_zones"]:
            layout.zone(name)
        if self.params["place_in_bays"]:
            for g in world.groups:
                world.set_poses(g, bay_poses(g.n, tuple(self.params["hub"])))
        self.delivered = np.zeros(self.m, int)
        self.active = np.ones(self.m, bool)
        self.ended_at = np.full(self.m, np.nan)
        self.done_at = np.full(self.m, np.nan)
        self.obj_task = np.full(world.objects.n, -1)
        self.spot = np.array([s.pos for s in layout.sources[: self.m]], float)
        self.stock: list[list[int]] = [[] for _ in range(self.m)]
        first = 0
        for k, src in enumerate(layout.sources):
            idx = np.arange(first, first + src.count)
            first += src.count
            if k >= self.m:
                continue
            self.obj_task[idx] = k
            world.move_object(int(idx[0]), self.spot[k])
            for o in idx[1:]:
                self._to_stock(world, int(o))
        self.on_spot = np.array([self._first_of(k) for k in range(self.m)])
        self.last_delivery: dict[int, tuple[int, float]] = {}
        self.trips: list[list[float]] = [[] for _ in range(self.m)]

    def _first_of(self, k: int) -> int:
        return int(np.flatnonzero(self.obj_task == k)[0])

    def _to_stock(self, world: World, o: int) -> None:
        world.move_object(o, (STOCK_X0 + STOCK_DX * o, STOCK_Y))
        self.stock[self.obj_task[o]].append(o)

    def before_step(self, world: World) -> None:
        for k in np.flatnonzero(self.active):
            if world.time >= self.params["deadlines"][k] - 1e-9:
                self._deactivate(world, int(k), "deadline")
        self._replenish(world)

    def _replenish(self, world: World) -> None:
        """The repository puts a fresh object on the pick spot once the last one was taken and the
        spot is clear of robots."""
        held = world.grippers.holder
        for k in np.flatnonzero(self.active):
            o = self.on_spot[k]
            if o >= 0 and held[o] < 0:
                continue
            if not self.stock[k]:
                self.on_spot[k] = -1
                continue
            poses, shapes = world.shapes()
            gap = np.linalg.norm(shapes.centres - self.spot[k], axis=1) - shapes.radii
            if np.all(gap > 0.06):
                o = self.stock[k].pop(0)
                world.move_object(o, self.spot[k])
                self.on_spot[k] = o

    def _deactivate(self, world: World, k: int, why: str) -> None:
        """Task k ends: its light goes off, its production area and repository turn black."""
        self.active[k] = False
        self.ended_at[k] = world.time
        world.switch_light(k, on=False)
        names = {self.params["production_zones"][k], self.params["repository_zones"][k]}
        grey = self.params["closed_grey"]
        zones = tuple(Zone(z.name, z.rect, grey) if z.name in names else z for z in world.layout.zones)
        world.set_layout(dataclasses.replace(world.layout, zones=zones))
        world.log_event(0, "task ended", f"T{k + 1} ({why}): {self.delivered[k]} of {self.params['sizes'][k]}")

    # --- objects --------------------------------------------------------------------------------

    def grip(self, world: World, group, rows: np.ndarray) -> np.ndarray:
        """The physical gripper, but no hand-overs: an object another robot holds is not taken."""
        return grip_without_handover(world, group, rows)

    def release(self, world: World, group, rows: np.ndarray) -> None:
        robots = group.robots[rows]
        held = world.grippers.held[robots].copy()
        super().release(world, group, rows)
        positions = world.object_positions()
        for r, o in zip(robots, held, strict=True):
            if o < 0:
                continue
            k = int(self.obj_task[o])
            zone = world.layout.zone(self.params["production_zones"][k])
            r = int(r)
            if self.active[k] and zone.contains(positions[o, :2][None])[0]:
                self.delivered[k] += 1
                world.log_event(r, "delivery", f"T{k + 1}: {self.delivered[k]}")
                last = self.last_delivery.get(r)
                if last is not None and last[0] == k:
                    self.trips[k].append(world.time - last[1])
                self.last_delivery[r] = (k, world.time)
                if self.delivered[k] >= self.params["sizes"][k]:
                    self.done_at[k] = world.time
                    self._deactivate(world, k, "done")
            else:
                self.last_delivery.pop(r, None)
            if self.on_spot[k] == o:
                self.on_spot[k] = -1
            self._to_stock(world, int(o))

    # --- metrics --------------------------------------------------------------------------------

    def metrics(self, world: World) -> dict[str, float]:
        task = world.reported("task", -1)
        out: dict[str, float] = {}
        for k in range(self.m):
            out[f"delivered_T{k + 1}"] = float(self.delivered[k])
            out[f"active_T{k + 1}"] = float(self.active[k])
            out[f"robots_T{k + 1}"] = float(np.sum(task == k))
        out["robots_waiting"] = float(np.sum(task < 0))
        return out

    def final_metrics(self, world: World) -> dict[str, Any]:
        out: dict[str, Any] = dict(self.metrics(world))
        for k in range(self.m):
            trips = np.asarray(self.trips[k])
            out[f"trips_T{k + 1}"] = float(len(trips))
            out[f"trip_mean_T{k + 1}"] = float(trips.mean()) if len(trips) else float("nan")
            out[f"trip_sd_T{k + 1}"] = float(trips.std(ddof=1)) if len(trips) > 1 else float("nan")
            out[f"done_at_T{k + 1}"] = float(self.done_at[k])
        return out
