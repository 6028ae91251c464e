"""Pini et al. 2013's foraging with task partitioning (ARGoS loop functions, Sect. 4.1).

Physical objects (the foot-bot object). The source (``source``, five positions: one centre,
four at 0.17 m) refills a position when its object has left it and the position is clear of
robots; an object released anywhere stays there and anyone can take it; an object released in
the nest (``nest_zone``: its centre there, or with ``nest_release = "object_or_robot"`` its or the
releasing robot's) is delivered: counted and removed. Removed objects and the spare ones
(the arena's source named ``spares``, moved off the arena at the start) are the stock the
source refills from. At ``camera_change = [t, range]`` every robot's camera range becomes
``range`` m (the exploration study, Sect. 5.4). Grips never take an object out of another
robot's gripper (no direct hand-over in this study).

Metrics every sample: objects_delivered, robots_carrying, objects_on_floor (released outside
the nest and not yet taken again), stock. Final metrics (summary.json): objects_delivered,
objects_delivered_first_half / _second_half, transfers_per_object (mean grips after the first
per delivered object), times_lost and random_walk_time (sums over robots, from the controllers'
reports), selections (count of partition choices) and selected_q<k>_<L> (how often each L was
selected in quarter k of the run; L in cm, "np" for L_np); for cost-based robots
untried_share_q<k> and fewest_share_q<k>: the share of quarter k's choices that went to a length
never updated yet, and to the length with the fewest updates of the robot's table (how much of
the choosing is still exploring).

Events: every partition choice is an event "partition" with detail "L=<m or np> n=<table size>"
(robot, time); grips and drops come from the gripper.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numba
import numpy as np

from swarm_mj.scenarios.base import Scenario, grip_without_handover

if TYPE_CHECKING:
    from swarm_mj.world import World

#: Where objects not in the arena wait: rows south-west of it, off the floor's walls, m.
STOCK_ORIGIN, STOCK_DX, STOCK_PER_ROW = (-3.0, -3.0), 0.25, 10
#: A source position is free once its object is this far from it (m) ...
SLOT_LEFT = 0.05
#: ... and refilled once no robot or object is within this gap of the new object (m).
SLOT_CLEARANCE = 0.02


def selection_key(length: float) -> str:
    """The final-metric suffix of a partition length: cm, zero-padded, or "np" for L_np."""
    return "np" if not np.isfinite(length) else f"{round(length * 100):03d}"


class PartitionForaging(Scenario):
    """Foraging from a refilling source to a nest, objects dropped anywhere (Pini 2013).

    Params:
        source: name of the arena's source whose positions refill.
        spares: name of the source whose objects form the stock ("" for none).
        nest_zone: the zone where a released object is delivered.
        nest_release: which release in the nest delivers: "object" (the object's centre is in
            ``nest_zone``) or "object_or_robot" (the object's or the releasing robot's centre is:
            Sect. 4.1's "a robot releases an object within the nest"; a robot on the patch that
            took an object lying just outside it, facing out, otherwise drops it there, sees it
            and takes it again).
        camera_change: [t s, range m]: the cameras' range changes at t; [] for never.
    """

    PARAMS: dict[str, Any] = {
        "source": "source",
        "spares": "spares",
        "nest_zone": "nest",
        "nest_release": "object",
        "camera_change": [],
    }
    NEST_RELEASE = ("object", "object_or_robot")

    @classmethod
    def check_params(cls, params: dict[str, Any]) -> dict[str, Any]:
        full = super().check_params(params)
        if full["nest_release"] not in cls.NEST_RELEASE:
            allowed = ", ".join(cls.NEST_RELEASE)
            raise ValueError(f"scenario nest_release = {full['nest_release']!r}: allowed {allowed}")
        change = full["camera_change"]
        if change and not (isinstance(change, list | tuple) and len(change) == 2 and change[0] >= 0 and change[1] > 0):
            raise ValueError(f"scenario camera_change = {change!r}: [time >= 0 s, range > 0 m], or [] for none")
        return full

    # --- lifecycle ------------------------------------------------------------------------------

    def initialize_episode(self, world: World) -> None:
        layout = world.layout
        names = [s.name for s in layout.sources]
        for key in ("source",) + (("spares",) if self.params["spares"] else ()):
            if self.params[key] not in names:
                raise ValueError(f"scenario {key} = {self.params[key]!r}: the arena has sources {names}")
        layout.zone(self.params["nest_zone"])
        first, self.slot_pos, self.slot_obj, self.stock = 0, np.zeros((0, 2)), np.zeros(0, int), []
        for src in layout.sources:
            idx = np.arange(first, first + src.count)
            first += src.count
            if src.name == self.params["source"]:
                self.slot_pos = src.object_positions()
                self.slot_obj = idx.copy()
            elif src.name == self.params["spares"]:
                for o in idx:
                    self._to_stock(world, int(o))
        self.delivered = 0
        self.delivery_times: list[float] = []
        self.grips = np.zeros(world.objects.n, int)  # pick-ups of each object since it left the source
        self.transfers: list[int] = []
        self.on_floor = np.zeros(world.objects.n, bool)
        self.changed = False
        self.duration = world.config.run.duration
        self.selections: dict[tuple[int, str], int] = {}
        #: (quarter, report name) -> (cost-based selections, those the report flags)
        self.learning: dict[tuple[int, str], tuple[int, int]] = {}
        self.prev_holding = np.zeros(world.n_robots, bool)

    def _to_stock(self, world: World, o: int) -> None:
        k = o  # each object has its own place in the stock
        x0, y0 = STOCK_ORIGIN
        world.move_object(o, (x0 - STOCK_DX * (k % STOCK_PER_ROW), y0 - STOCK_DX * (k // STOCK_PER_ROW)))
        self.stock.append(o)

    def before_step(self, world: World) -> None:
        change = self.params["camera_change"]
        if change and not self.changed and world.time >= change[0] - 1e-9:
            for g in world.groups:
                g.senses.camera_range = float(change[1])
            self.changed = True
            world.log_event(0, "camera range", f"{change[1]} m")
        self._refill(world)

    def _refill(self, world: World) -> None:
        """A source position whose object has left gets one from the stock once it is clear."""
        pos = world.object_positions()[:, :2]
        # slots whose object is well inside them need no exact test (most slots, most ticks)
        for k in _unsettled(pos, self.slot_obj, self.slot_pos, (0.99 * SLOT_LEFT) ** 2):
            o = self.slot_obj[k]
            if o >= 0 and np.linalg.norm(pos[o] - self.slot_pos[k]) < SLOT_LEFT:
                continue
            self.slot_obj[k] = -1
            if not self.stock:
                continue
            _, shapes = world.shapes()
            gap = np.linalg.norm(shapes.centres - self.slot_pos[k], axis=1) - shapes.radii
            if np.all(gap > world.objects.radius[self.stock[0]] + SLOT_CLEARANCE):
                o = self.stock.pop(0)
                world.move_object(o, self.slot_pos[k])
                self.slot_obj[k] = o
                self.grips[o] = 0
                pos = world.object_positions()[:, :2]

    def after_step(self, world: World) -> None:
        chosen = world.reported("selected_L", np.nan)
        rows = np.flatnonzero(~np.isnan(chosen))
        if len(rows) == 0:
            return
        size = world.reported("table_size", np.nan)
        q = min(int(4 * world.time / self.duration), 3) + 1
        for r in rows:
            length = float(chosen[r])
            shown = "np" if not np.isfinite(length) else f"{length:.1f}"
            world.log_event(int(r), "partition", f"L={shown} n={int(size[r])}")
            key = (q, selection_key(length))
            self.selections[key] = self.selections.get(key, 0) + 1
        for name in ("selected_untried", "selected_fewest"):  # cost_based robots' choices only
            flags = world.reported(name, np.nan)[rows]
            flags = flags[~np.isnan(flags)]
            seen, hits = self.learning.get((q, name), (0, 0))
            self.learning[(q, name)] = (seen + len(flags), hits + int(np.count_nonzero(flags)))

    # --- objects --------------------------------------------------------------------------------

    def grip(self, world: World, group, rows: np.ndarray) -> np.ndarray:
        robots = group.robots[rows]
        before = world.grippers.held[robots].copy()
        result = grip_without_handover(world, group, rows)
        after = world.grippers.held[robots]
        for o in after[(before < 0) & (after >= 0)]:
            self.grips[o] += 1
            self.on_floor[o] = False
        return result

    def release(self, world: World, group, rows: np.ndarray) -> None:
        robots = group.robots[rows]
        held = world.grippers.held[robots].copy()
        super().release(world, group, rows)
        nest = world.layout.zone(self.params["nest_zone"])
        inside = nest.contains(world.object_positions()[np.maximum(held, 0), :2])
        if self.params["nest_release"] == "object_or_robot":
            inside |= nest.contains(world.group_poses(group)[rows, :2])
        for r, o, delivered in zip(robots, held, inside, strict=True):
            if o < 0:
                continue
            if delivered:
                self.delivered += 1
                self.delivery_times.append(world.time)
                self.transfers.append(int(self.grips[o]) - 1)
                world.log_event(int(r), "delivery", f"{world.objects.names[o]}: {self.delivered}")
                self.on_floor[o] = False
                self._to_stock(world, int(o))
            else:
                self.on_floor[o] = True

    # --- metrics --------------------------------------------------------------------------------

    def metrics(self, world: World) -> dict[str, float]:
        return {
            "objects_delivered": float(self.delivered),
            "robots_carrying": float(np.count_nonzero(world.grippers.held >= 0)),
            "objects_on_floor": float(np.count_nonzero(self.on_floor)),
            "stock": float(len(self.stock)),
        }

    def final_metrics(self, world: World) -> dict[str, Any]:
        out: dict[str, Any] = dict(self.metrics(world))
        half = self.duration / 2
        times = np.asarray(self.delivery_times)
        out["objects_delivered_first_half"] = float(np.sum(times < half))
        out["objects_delivered_second_half"] = float(np.sum(times >= half))
        out["transfers_per_object"] = float(np.mean(self.transfers)) if self.transfers else float("nan")
        out["times_lost"] = float(np.nansum(world.reported("lost", np.nan)))
        out["random_walk_time"] = float(np.nansum(world.reported("random_walk_time", np.nan)))
        out["selections"] = float(sum(self.selections.values()))
        for (q, key), count in sorted(self.selections.items()):
            out[f"selected_q{q}_{key}"] = float(count)
        for (q, name), (seen, hits) in sorted(self.learning.items()):
            if seen:
                short = name.removeprefix("selected_")
                out[f"{short}_share_q{q}"] = hits / seen
        return out


@numba.njit(cache=True, nogil=True)
def _unsettled(pos, slot_obj, slot_pos, limit2):
    """The source slots (indices) without an object, or whose object's centre ``pos`` (M, 2) is
    ``limit2`` (squared, m^2) or more from the slot's."""
    out = []
    for k in range(len(slot_obj)):
        o = slot_obj[k]
        if o < 0 or (pos[o, 0] - slot_pos[k, 0]) ** 2 + (pos[o, 1] - slot_pos[k, 1]) ** 2 >= limit2:
            out.append(k)
    return np.array(out, np.int64)
