"""``swarm-mj bench``: real-time factors and where the time goes, for the studies' scenes and
for 18 ... 1000 robots, at both fidelity levels.

Each case runs in a fresh process (so its peak memory is its own): a warm-up, then a timed
stretch with every phase of the control loop timed (physics, sensors, controllers, actuation,
scenario) and a recording taken as ``swarm-mj run --record`` would (recording).
"""

from __future__ import annotations

import json
import multiprocessing as mp
import os
import platform
import resource
import tempfile
import time
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from swarm_mj.config import validate

#: Robots per square metre in the scale cases (20 foot-bots in Pini's 6.7 x 4.5 m arena).
SCALE_DENSITY = 20 / (6.7 * 4.5)
TARGETS = {
    ("brutschy-18", "full"): 60,
    ("brutschy-18", "fast"): 300,
    ("pini-20", "full"): 40,
    ("pini-20", "fast"): 200,
    ("scale-1000", "fast"): 2,
}


@dataclass(frozen=True)
class Case:
    name: str
    robots: int
    sim_seconds: float
    quick_seconds: float

    def scenario(self, fidelity: str) -> dict:
        if self.name == "brutschy-18":
            return {
                "run": {"control_period": 0.2, "sample_period": 5.0},
                "arena": {"preset": "brutschy2012-asymmetric"},
                "swarm": [
                    {
                        "robot": "sbot",
                        "count": 18,
                        "fidelity": fidelity,
                        "start_zone": "nest",
                        "controller": "interface_delay",
                        "sensors": {"noise": "brutschy2012"},
                        "params": {"speed": 0.09},
                    }
                ],
                "scenario": {"kind": "harvest_store"},
            }
        walk = {
            "robot": "footbot",
            "fidelity": fidelity,
            "start_zone": "arena",
            "controller": "random_walk",
            "sensors": {"noise": "pini2013"},
        }
        run = {"control_period": 0.1, "sample_period": 1.0}  # physics_dt: by fidelity
        if self.name == "pini-20":
            return {"run": run, "arena": {"preset": "pini2013"}, "swarm": [{**walk, "count": 20}]}
        side = float(np.sqrt(self.robots / SCALE_DENSITY))
        return {
            "run": run,
            "arena": {"size": [side, side], "lights": [{"pos": [side / 2, 0.05, 0.4]}]},
            "swarm": [{**walk, "count": self.robots}],
        }


CASES = [Case("brutschy-18", 18, 600.0, 120.0), Case("pini-20", 20, 300.0, 60.0)] + [
    Case(f"scale-{n}", n, t, q)
    for n, t, q in ((18, 300.0, 60.0), (100, 120.0, 30.0), (500, 30.0, 10.0), (1000, 20.0, 5.0))
]


def machine() -> dict:
    cpu = platform.processor() or ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {"cpu": cpu, "cores": os.cpu_count(), "python": platform.python_version(), "system": platform.system()}


def _measure(case: Case, fidelity: str, quick: bool, queue) -> None:
    from swarm_mj.recorder import Recorder
    from swarm_mj.runner import Sampler
    from swarm_mj.world import World

    config = validate(case.scenario(fidelity))
    world = World(config)
    run = config.run
    world.run(min(10.0, case.quick_seconds))  # warm-up: caches, first contacts
    seconds = case.quick_seconds if quick else case.sim_seconds
    ticks = round(seconds / run.control_period)
    per_sample = round(run.sample_period / run.control_period)
    timing: dict[str, float] = defaultdict(float)
    world.timing = timing
    steps0 = world.physics_steps
    with tempfile.TemporaryDirectory() as tmp:
        sampler = Sampler(world)
        recorder = Recorder(world, Path(tmp) / "bench.rrd")
        t0 = time.perf_counter()
        for k in range(1, ticks + 1):
            world.tick()
            if k % per_sample == 0:
                r0 = time.perf_counter()
                poses, states, metrics = sampler.sample()
                recorder.sample(world.time, poses, states, metrics)
                timing["recording"] += time.perf_counter() - r0
        r0 = time.perf_counter()
        recorder.close()
        timing["recording"] += time.perf_counter() - r0
        wall = time.perf_counter() - t0
    steps = world.physics_steps - steps0
    share = {k: v / wall for k, v in sorted(timing.items())}
    share["other"] = max(0.0, 1.0 - sum(share.values()))
    queue.put(
        {
            "case": case.name,
            "fidelity": fidelity,
            "robots": world.n_robots,
            "sim_seconds": seconds,
            "wall_seconds": wall,
            "real_time_factor": seconds / wall,
            "us_per_step": timing["physics"] / steps * 1e6,
            "physics_dt": run.physics_dt,
            "control_period": run.control_period,
            "share": share,
            "peak_memory_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
            "target_real_time_factor": TARGETS.get((case.name, fidelity)),
        }
    )


def run_bench(
    cases: list[str] | None = None, quick: bool = False, fidelities=("full", "fast"), progress=print
) -> list[dict]:
    """Run the selected cases (all by default), each in its own process; returns the results."""
    names = [c.name for c in CASES]
    for name in cases or []:
        if name not in names:
            raise ValueError(f"--case {name!r}: no such case; allowed: {', '.join(names)}")
    ctx = mp.get_context("spawn")
    results = []
    info = machine()
    for case in CASES:
        if cases and case.name not in cases:
            continue
        for fidelity in fidelities:
            queue = ctx.Queue()
            proc = ctx.Process(target=_measure, args=(case, fidelity, quick, queue))
            proc.start()
            result = queue.get()
            proc.join()
            result["machine"] = info
            results.append(result)
            progress(format_row(result))
    return results


HEADER = (
    f"{'case':<12} {'fidelity':<5} {'robots':>6} {'RTF':>8} {'target':>6} {'us/step':>8} "
    f"{'physics':>7} {'sensors':>7} {'control':>7} {'actuat.':>7} {'scen.':>6} {'record':>6} {'MB':>6}"
)


def format_row(r: dict) -> str:
    s = r["share"]
    target = f"{r['target_real_time_factor']:g}" if r["target_real_time_factor"] else "–"
    return (
        f"{r['case']:<12} {r['fidelity']:<5} {r['robots']:>6} {r['real_time_factor']:>8.1f} {target:>6} "
        f"{r['us_per_step']:>8.0f} {s.get('physics', 0):>7.0%} {s.get('sensors', 0):>7.0%} "
        f"{s.get('controllers', 0):>7.0%} {s.get('actuation', 0):>7.0%} {s.get('scenario', 0):>6.0%} "
        f"{s.get('recording', 0):>6.0%} {r['peak_memory_mb']:>6.0f}"
    )


def scaling_exponent(results: list[dict], fidelity: str) -> float | None:
    """Exponent p of us_per_step ~ N^p over the scale cases at one fidelity (least squares)."""
    rows = [
        (r["robots"], r["us_per_step"]) for r in results if r["case"].startswith("scale-") and r["fidelity"] == fidelity
    ]
    if len(rows) < 2:
        return None
    n, us = np.log(np.array(rows, float)).T
    return float(np.polyfit(n, us, 1)[0])


def write_json(results: list[dict], path: Path) -> None:
    path.write_text(json.dumps(results, indent=2) + "\n")
