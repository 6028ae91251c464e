"""Brutschy et al. 2012's foraging task partitioned at a task interface (ARGoS loop functions).

Objects are abstract by default, as in the paper's simulation: a robot carries one or none, a
flag that reaches its controller as the gripper's reading. A harvester that grips in the source
gets an object (the source never empties); a robot that releases an object in the nest stores
it (P += 1); a storer that grips in the interface next to a stationary robot carrying an object
takes it after ``transfer_time`` seconds (a transfer). The transfer goes on only while the
taker keeps gripping (gaps of at most ``transfer_grace``), reports the store subtask and stays
within reach of a giver that stands still, holds the object and does not report the store
subtask; else it is cancelled (event "transfer cancelled") and the giver is free for another
storer. With
``objects = "physical"`` real object bodies are gripped, handed over and dropped through the
gripper; dropped in the nest, an object is counted and goes back to the source.

Metrics every sample (metrics.csv): objects_collected (P), n_harvest, n_store,
allocation_ratio (R = N_s / N), switches (cumulative). Final metrics (summary.json):
objects_collected, allocation_ratio_final, mae (Eq. 6 against ``r_opt``), switches_total
(S_tot), switches_per_window (S_dt, windows of ``switch_window`` seconds) and, with an
interface move, mae before and after it.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from swarm_mj.arena import brutschy2012
from swarm_mj.control import GRIP_NONE, GRIP_NOTHING_IN_REACH, GRIP_OK
from swarm_mj.scenarios.base import Scenario

if TYPE_CHECKING:
    from swarm_mj.world import World


def mean_absolute_error(ratios: np.ndarray, r_opt: float | np.ndarray) -> float:
    """Brutschy 2012, Eq. 6: MAE = (1/M) sum_t |R_t - R_opt| over the M samples R_t (nan for none).

    ``r_opt`` may be one value per sample (R_opt changes when the interface moves, Fig. 13). The
    paper's sum runs over i = 0..M with 1/M; we take the mean of the M samples."""
    ratios = np.asarray(ratios, float)
    return float(np.mean(np.abs(ratios - r_opt))) if len(ratios) else float("nan")


class HarvestStore(Scenario):
    """Brutschy 2012's harvest-and-store task at a task interface.

    Params:
        objects: "abstract" (a flag per robot, as in the paper's simulation) or "physical".
        r_opt: the optimal allocation ratio R_opt for the MAE (Eq. 6).
        transfer_time: s a transfer takes.
        transfer_reach: m, centre distance of giver and taker.
        transfer_grace: s a taker may go without gripping and keep its pending transfer (its
            controller's grip flickers with the camera's noise near the reach; assumed: the paper
            does not model this); longer, the transfer is cancelled.
        interface_margin: m, transfers happen in the interface grown by this much.
        interface_move_time: s, when the interface moves (Fig. 13); none: never.
        interface_move_to: m, the harvest length after the move.
        r_opt_after: R_opt after the move.
        switch_window: s, the S_dt window (S_2min).
        ratio_period: s between samples of R for the MAE (the paper's 5 s).
    """

    PARAMS: dict[str, Any] = {
        "objects": "abstract",
        "r_opt": 0.67,
        "transfer_time": 2.0,
        "transfer_reach": 0.2,
        "transfer_grace": 1.0,
        "interface_margin": 0.15,
        "interface_move_time": None,
        "interface_move_to": 1.5,
        "r_opt_after": 0.67,
        "switch_window": 120.0,
        "ratio_period": 5.0,
    }

    @classmethod
    def check_params(cls, params: dict[str, Any]) -> dict[str, Any]:
        full = super().check_params(params)
        if full["objects"] not in ("abstract", "physical"):
            raise ValueError(f"scenario objects = {full['objects']!r}: allowed abstract, physical")
        if not float(full["transfer_grace"]) >= 0.0:
            raise ValueError(f"scenario transfer_grace = {full['transfer_grace']!r}: must be >= 0 s")
        return full

    # --- lifecycle ----------------------------------------------------------------------------

    def initialize_episode(self, world: World) -> None:
        n = world.n_robots
        self.collected = 0
        self.switch_times: list[float] = []
        self.ratios: list[tuple[float, float]] = []
        self.pending: dict[int, tuple[int, float]] = {}  # taker -> (giver, time the transfer completes)
        self.last_ask = np.full(n, -2, dtype=np.int64)  # world.ticks of each robot's last grip in the interface
        self.moved = False
        self.prev_task = self._tasks(world)
        self.next_ratio = 0.0
        self.returning: list[int] = []  # stored physical objects waiting for room at the source
        self.abstract_holding = np.zeros(n, bool)  # abstract objects: whether each robot carries one

    @staticmethod
    def _tasks(world: World) -> np.ndarray:
        """(N,) each robot's subtask as its controller reports it: 0 harvest, 1 store, -1 none."""
        return world.reported("task", -1)

    def before_step(self, world: World) -> None:
        if self.pending:
            self._cancel_stale(world)
        if self.returning:
            self._replenish(world)
        t = self.params["interface_move_time"]
        if t is not None and not self.moved and world.time >= t - 1e-9:
            world.set_layout(brutschy2012(self.params["interface_move_to"], *world.layout.size))
            self.moved = True
            world.log_event(0, "interface moved", f"harvest length {self.params['interface_move_to']} m")

    def after_step(self, world: World) -> None:
        task = self._tasks(world)
        switched = np.flatnonzero((task != self.prev_task) & (self.prev_task >= 0))
        for r in switched:
            self.switch_times.append(world.time)
            world.log_event(int(r), "task switch", "to store" if task[r] == 1 else "to harvest")
        self.prev_task = task.copy()
        if world.time >= self.next_ratio - 1e-9:
            self.ratios.append((world.time, self._ratio(task)))
            self.next_ratio += self.params["ratio_period"]
        delays = world.reported("last_delay", np.nan)
        for r in np.flatnonzero(np.isfinite(delays)):
            task_name = "harvest" if task[r] == 0 else "store"
            world.log_event(int(r), "interface delay", f"{delays[r]:.1f} s ({task_name})")

    @staticmethod
    def _ratio(task: np.ndarray) -> float:
        known = task >= 0
        return float(np.mean(task[known] == 1)) if np.any(known) else float("nan")

    # --- objects --------------------------------------------------------------------------------

    def holding(self, world: World) -> np.ndarray:
        if self.params["objects"] == "physical":
            return super().holding(world)
        return self.abstract_holding.copy()

    def _in_zone(self, world: World, robots: np.ndarray, zone: str, margin: float = 0.0) -> np.ndarray:
        poses, _ = world.shapes()
        return world.layout.zone(zone).contains(poses[robots, :2], margin=-margin)

    def grip(self, world: World, group, rows: np.ndarray) -> np.ndarray:
        if self.params["objects"] == "physical":
            return super().grip(world, group, rows)
        robots = group.robots[rows]
        holding = self.abstract_holding
        result = np.full(len(rows), GRIP_NOTHING_IN_REACH, dtype=np.int8)
        result[holding[robots]] = GRIP_OK
        free = ~holding[robots]
        in_source = self._in_zone(world, robots, "source") & free
        holding[robots[in_source]] = True
        result[in_source] = GRIP_OK
        for r in robots[in_source]:
            world.log_event(int(r), "harvest")
        in_iface = np.flatnonzero(self._in_zone(world, robots, "interface", self.params["interface_margin"]) & free)
        if self.pending:  # judged on the grips before this one
            self._cancel_stale(world)
        self.last_ask[robots[in_iface]] = world.ticks
        if len(in_iface):
            poses, _ = world.shapes()
            moving = self._moving(world)
            for i in in_iface:
                r = int(robots[i])
                result[i] = self._transfer(world, r, poses, moving)
        return result

    def _replenish(self, world: World) -> None:
        """The source never empties: a stored object reappears at its place there when no robot
        or object is on that place."""
        poses, shapes = world.shapes()
        for o in list(self.returning):
            home = world.objects.home[o]
            gap = np.linalg.norm(shapes.centres - home, axis=1) - shapes.radii
            if np.all(gap > world.objects.radius[o] + 0.01):
                world.move_object(o, home)
                self.returning.remove(o)

    @staticmethod
    def _moving(world: World) -> np.ndarray:
        """(N,) whether each robot's tracks were commanded to move at the last tick."""
        return np.concatenate([g.actuators.moving for g in world.groups])

    def _cancel_stale(self, world: World) -> None:
        """Cancel every pending transfer that one side has left (``_left_by``); its giver is then
        free for another storer."""
        poses, _ = world.shapes()
        task, moving = self._tasks(world), self._moving(world)
        for taker, (giver, _) in list(self.pending.items()):
            why = self._left_by(world, taker, giver, poses, task, moving)
            if why:
                self._cancel(world, taker, why)

    def _left_by(
        self, world: World, taker: int, giver: int, poses: np.ndarray, task: np.ndarray, moving: np.ndarray
    ) -> str:
        """Why the transfer from ``giver`` to ``taker`` cannot go on ("" if it can): the taker has not
        gripped in the interface for more than ``transfer_grace`` (beyond the last control tick and
        this one), or reports a subtask other than store (it switched), or is out of reach; the
        giver moved, holds nothing or reports the store subtask. A robot whose controller reports
        no subtask (-1) is judged by its grip, place and motion alone."""
        grace = round(self.params["transfer_grace"] / world.control_period)
        if self.last_ask[taker] < world.ticks - 1 - grace:
            return "the taker stopped gripping"
        if task[taker] == 0:
            return "the taker switched to harvest"
        if np.linalg.norm(poses[giver, :2] - poses[taker, :2]) > self.params["transfer_reach"]:
            return "out of reach"
        if not self.abstract_holding[giver]:
            return "the giver holds nothing"
        if moving[giver]:
            return "the giver moved"
        if task[giver] == 1:
            return "the giver switched to store"
        return ""

    def _cancel(self, world: World, taker: int, why: str) -> None:
        giver, _ = self.pending.pop(taker)
        world.log_event(taker, "transfer cancelled", f"from {world.robot_name(giver)}: {why}")

    def _transfer(self, world: World, taker: int, poses: np.ndarray, moving: np.ndarray) -> int:
        """Taker's grip in the interface (abstract objects): go on with its pending transfer, or
        start one from the nearest stationary robot in reach that holds an object, reports no
        store subtask and gives to nobody else; the grip result."""
        holding = self.abstract_holding
        reach = self.params["transfer_reach"]
        task = self._tasks(world)
        if taker in self.pending:
            giver, done_at = self.pending[taker]
            why = self._left_by(world, taker, giver, poses, task, moving)
            if why:
                self._cancel(world, taker, why)
                return GRIP_NOTHING_IN_REACH
            if world.time + 1e-9 >= done_at:
                del self.pending[taker]
                holding[giver], holding[taker] = False, True
                world.log_event(taker, "transfer", f"from {world.robot_name(giver)}")
                return GRIP_OK
            return GRIP_NONE
        dist = np.linalg.norm(poses[:, :2] - poses[taker, :2], axis=1)
        busy = {g for g, _ in self.pending.values()}
        ok = holding & ~moving & (dist <= reach) & (np.arange(len(dist)) != taker) & (task != 1)
        ok &= self._in_zone(world, np.arange(len(dist)), "interface", self.params["interface_margin"])
        ok[list(busy)] = False
        if not np.any(ok):
            return GRIP_NOTHING_IN_REACH
        giver = int(np.argmin(np.where(ok, dist, np.inf)))
        self.pending[taker] = (giver, world.time + self.params["transfer_time"])
        return self._transfer(world, taker, poses, moving) if self.params["transfer_time"] <= 0 else GRIP_NONE

    def release(self, world: World, group, rows: np.ndarray) -> None:
        robots = group.robots[rows]
        in_nest = self._in_zone(world, robots, "nest")
        if self.params["objects"] == "physical":
            held = world.grippers.held[robots]
            super().release(world, group, rows)
            for r, o, nest in zip(robots, held, in_nest, strict=True):
                if o >= 0 and nest:
                    self.collected += 1
                    world.log_event(int(r), "store", world.objects.names[o])
                    # stored: out of the arena until there is room for it at its source
                    world.move_object(int(o), (-1.0 - 0.2 * int(o), -1.0))
                    self.returning.append(int(o))
            return
        holding = self.abstract_holding
        for r, nest in zip(robots, in_nest, strict=True):
            if holding[r]:
                holding[r] = False
                if nest:
                    self.collected += 1
                    world.log_event(int(r), "store")
                else:
                    world.log_event(int(r), "drop", "outside the nest: lost")

    # --- metrics --------------------------------------------------------------------------------

    def metrics(self, world: World) -> dict[str, float]:
        task = self._tasks(world)
        return {
            "objects_collected": float(self.collected),
            "n_harvest": float(np.sum(task == 0)),
            "n_store": float(np.sum(task == 1)),
            "allocation_ratio": self._ratio(task),
            "switches": float(len(self.switch_times)),
        }

    def final_metrics(self, world: World) -> dict[str, Any]:
        out: dict[str, Any] = dict(self.metrics(world))
        t = np.array([r[0] for r in self.ratios])
        ratio = np.array([r[1] for r in self.ratios])
        out["allocation_ratio_final"] = out["allocation_ratio"]
        move = self.params["interface_move_time"]
        if move is None:
            out["mae"] = mean_absolute_error(ratio, self.params["r_opt"])
        else:
            before = t < move
            out["mae_before"] = mean_absolute_error(ratio[before], self.params["r_opt"])
            out["mae_after"] = mean_absolute_error(ratio[~before], self.params["r_opt_after"])
            out["mae"] = mean_absolute_error(ratio, np.where(before, self.params["r_opt"], self.params["r_opt_after"]))
            out["allocation_ratio_before_move"] = float(ratio[before][-1]) if np.any(before) else np.nan
        out["switches_total"] = float(len(self.switch_times))
        window = self.params["switch_window"]
        edges = np.arange(0.0, world.time + window, window)
        counts, _ = np.histogram(self.switch_times, bins=edges) if len(edges) > 1 else (np.array([]), None)
        out["switches_per_window"] = counts.astype(int).tolist()
        return out
