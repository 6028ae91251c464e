"""``swarm-mj bench``: real-time factors and where the time goes, for the studies' scenes and
for 18 ... 1000 robots, at both fidelity levels.

The cases are the scenario files of ``runs/bench/``. Each runs in a fresh process (so its peak
memory is its own): a warm-up (through the same loop, sampling and recording into throwaway
files, so every phase's first-use costs fall before the timing), then the scenario's duration
through the same loop as ``swarm-mj run`` (``runner.simulate``) with every phase of the tick
timed (physics, sensors, controllers, actuation, scenario), and at each sample the bodies' check
(checks), the scenario's metrics (scenario) and the outputs written as ``swarm-mj run --record``
writes them: trajectories, metrics and the Rerun recording (recording).

Each run case also measures its **physics floor**: a fresh world of the same scenario and seed,
the same warm-up, then the timed stretch stepped by ``mj_step`` alone, each control period's
drive inputs replayed as the run wrote them (no sensors, controllers, scenario, checks or
recording). Replayed inputs give the same trajectories as the run whenever the scenario changes
no body (no grips, teleports or welds): ``floor_replay_exact`` says whether the final state
matched bit for bit. ``of_floor`` is the run's real-time factor as a fraction of the floor's.
Each case times its stretch ``REPEATS`` times, the run and its floor alternately, and reports the
fastest of each (and that run's phase shares).

The ``env`` case steps ``pini-20`` through ``swarm_mj.env.make_env`` instead, its group driven
by a numpy policy over the observation dict (recording as the run case does), and times the
``pini-20`` run case in the same process, alternately, best of ``REPEATS`` each: its target
is at most ``ENV_OVERHEAD_TARGET`` more wall time per simulated second than that run.
"""

from __future__ import annotations

import json
import multiprocessing as mp
import os
import platform
import resource
import subprocess
import tempfile
import time
from collections import defaultdict
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from queue import Empty

import numpy as np

from swarm_mj.config import Config, load_config
from swarm_mj.fidelity import LEVELS, Drive

#: Real-time factors each case should reach (the speed issue's targets, round two; the fast
#: cases should also reach 65 % of their physics floor, the ``of fl.`` column).
TARGETS = {
    ("brutschy-18", "full"): 120,
    ("brutschy-18", "fast"): 800,
    ("pini-20", "full"): 120,
    ("pini-20", "fast"): 600,
    ("scale-100", "full"): 30,
    ("scale-100", "fast"): 150,
    ("scale-1000", "full"): 3,
    ("scale-1000", "fast"): 15,
}
#: Warm-up before the timed stretch (caches, first contacts), simulated s.
WARM_UP = 10.0
#: ``--quick`` times this fraction of each case's duration.
QUICK_FRACTION = 0.2
#: The case that steps a scenario as a dm_env environment, and the case it is compared with.
ENV_CASE, ENV_BASE = "env", "pini-20"
#: The env case may take this much more wall time per simulated second than its run case.
ENV_OVERHEAD_TARGET = 0.15
#: Timed stretches of each case: a run case alternates its run and its floor, the env case its
#: env and its run case; the best of each counts (timeit's reading: on a shared machine noise
#: only adds time, and a machine's speed may swing between two stretches a second apart).
REPEATS = 3


@dataclass(frozen=True)
class Case:
    """A bench case: a scenario file of ``runs/bench/`` (installed as ``swarm_mj.bench_cases``)."""

    name: str
    path: Path

    def config(self, fidelity: str | None = None) -> Config:
        """The case's scenario, at ``fidelity`` (default: the file's)."""
        return load_config(self.path, [] if fidelity is None else [f"swarm.0.fidelity={fidelity}"])


def cases() -> list[Case]:
    """The bench cases: the studies' scenes first, then the scale cases by robot count."""
    folder = Path(str(resources.files("swarm_mj.bench_cases")))
    found = [Case(p.stem, p) for p in folder.glob("*.toml")]
    found.append(Case(ENV_CASE, folder / f"{ENV_BASE}.toml"))
    return sorted(
        found, key=lambda c: (c.name == ENV_CASE, c.name.startswith("scale-"), sum(s.count for s in c.config().swarm))
    )


def commit() -> str:
    """The git commit the package runs from ("+changes" when tracked files differ from it), or
    "unknown" outside a git checkout."""
    here = Path(__file__).resolve().parent
    try:
        head = subprocess.run(
            ["git", "-C", str(here), "rev-parse", "--short", "HEAD"], capture_output=True, text=True, check=True
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "-C", str(here), "status", "--porcelain", "--untracked-files=no"],
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return head + ("+changes" if dirty else "")


#: numpy's vector extensions, oldest first: the newest the CPU has is the one numpy's maths dispatch to
#: (two CPUs that report the same model name can differ here, and so in speed and in the last bit)
SIMD_LEVELS = ("SSE42", "AVX2", "AVX512F", "AVX512_SKX", "AVX512_ICL", "AVX512_SPR")


def simd() -> str:
    """The newest of ``SIMD_LEVELS`` that numpy finds on this CPU ("unknown" if numpy does not say)."""
    try:
        from numpy._core._multiarray_umath import __cpu_features__ as features
    except ImportError:
        return "unknown"
    found = [level for level in SIMD_LEVELS if features.get(level)]
    return found[-1] if found else "none"


def machine() -> dict:
    cpu = platform.processor() or ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "simd": simd(),
        "python": platform.python_version(),
        "system": platform.system(),
        "commit": commit(),
    }


class _LoggedDrive(Drive):
    """A group's drive that keeps what it writes each control period (the floor replays it)."""

    def __init__(self, inner: Drive):
        self.inner = inner
        self.log: list[tuple[np.ndarray, np.ndarray]] = []

    def apply(self, model, data, left, right) -> None:
        self.log.append((left.copy(), right.copy()))
        self.inner.apply(model, data, left, right)

    def stop(self, model, data) -> None:
        self.inner.stop(model, data)


@dataclass
class _Timed:
    """A timed stretch: simulated s, wall s, the phases' wall s, physics steps, robots, and (run
    cases) each group's drive inputs per control period and the final qpos."""

    seconds: float
    wall: float
    timer: dict
    steps: int
    robots: int
    inputs: list[list[tuple[np.ndarray, np.ndarray]]] | None = None
    qpos: np.ndarray | None = None


def _time_run(config: Config, quick: bool) -> _Timed:
    """A warm-up, then the timed stretch as ``swarm-mj run --record`` runs it."""
    from swarm_mj.recorder import Recorder
    from swarm_mj.runner import Sampler, simulate
    from swarm_mj.world import World

    world = World(config)
    run = config.run
    seconds = run.duration * (QUICK_FRACTION if quick else 1.0)
    with tempfile.TemporaryDirectory() as tmp:
        # the warm-up goes through the timed loop, sampling and recording into throwaway files, so
        # that every phase's first use (numba's cached kernels, pyarrow's Parquet writer, pandas'
        # CSV writer, Rerun's encoders) falls before the timed stretch, the recording's as well
        # as the senses'; it reads the world only, so the floor's plain warm-up ends in the same state
        warm = Recorder(world, Path(tmp) / "warm-up.rrd")
        sampler = Sampler(world, Path(tmp) / "warm-up.parquet", Path(tmp) / "warm-up.csv")
        simulate(world, sampler, lambda *sample: warm.sample(world.time, *sample), duration=min(WARM_UP, run.duration))
        sampler.close()
        warm.close()
        logged = []
        for g in world.groups:
            g.actuators.drive = _LoggedDrive(g.actuators.drive)
            logged.append(g.actuators.drive)
        world.timer = timer = defaultdict(float)
        steps0 = world.physics_steps
        recorder = Recorder(world, Path(tmp) / "bench.rrd")
        t0 = time.perf_counter()
        sampler = Sampler(world, Path(tmp) / "trajectories.parquet", Path(tmp) / "metrics.csv")  # as `run` writes
        simulate(world, sampler, lambda *sample: recorder.sample(world.time, *sample), duration=seconds)
        r0 = time.perf_counter()
        sampler.close()
        recorder.close()
        timer["recording"] += time.perf_counter() - r0
        wall = time.perf_counter() - t0
    inputs = [d.log for d in logged]
    return _Timed(seconds, wall, timer, world.physics_steps - steps0, world.n_robots, inputs, world.data.qpos.copy())


def _time_floor(config: Config, run: _Timed) -> tuple[float, bool]:
    """The physics floor of a timed run: (wall s of ``mj_step`` alone over the same stretch,
    whether the replay ended in the run's state bit for bit)."""
    import mujoco

    from swarm_mj.world import World

    world = World(config)
    world.run(min(WARM_UP, config.run.duration))
    m, d, substeps = world.model, world.data, world.substeps
    drives = [g.actuators.drive for g in world.groups]
    clock, wall = time.perf_counter, 0.0
    for k in range(len(run.inputs[0]) if run.inputs else 0):
        for drive, log in zip(drives, run.inputs, strict=True):
            drive.apply(m, d, *log[k])
        t0 = clock()
        mujoco.mj_step(m, d, substeps)
        wall += clock() - t0
    return wall, bool(np.array_equal(d.qpos, run.qpos))


def _env_policy(robot):
    """A Braitenberg vehicle in numpy over the env's observation dict: forward, away from obstacles."""
    sin = np.sin(robot.proximity_angles)

    def policy(obs: dict) -> np.ndarray:
        close = 1.0 - obs["proximity"] / robot.proximity_range  # (n, n_ir) 0 far ... 1 touching
        turn = -0.3 * (close @ sin)
        v = 0.1 * (1.0 - close.max(axis=1))
        return np.clip(np.column_stack([v - turn, v + turn]), -robot.max_speed, robot.max_speed)

    return policy


def _time_env(config: Config, quick: bool) -> _Timed:
    """``_time_run``'s stretch, stepped through ``make_env`` with a numpy policy (timed as the
    "controllers" phase) and its ``record`` outputs."""
    from swarm_mj.env import make_env

    run = config.run
    warm, seconds = min(WARM_UP, run.duration), run.duration * (QUICK_FRACTION if quick else 1.0)
    with tempfile.TemporaryDirectory() as tmp:
        env = make_env(config, duration=warm + seconds, record=Path(tmp) / "env")
        policy = _env_policy(env.group.rtype)
        ts = env.reset()
        for _ in range(round(warm / run.control_period)):
            ts = env.step(policy(ts.observation))
        world = env.world
        world.timer = timer = defaultdict(float)
        steps0 = world.physics_steps
        t0 = time.perf_counter()
        while not ts.last():
            c0 = time.perf_counter()
            action = policy(ts.observation)
            timer["controllers"] += time.perf_counter() - c0
            ts = env.step(action)
        wall = time.perf_counter() - t0
        env.close()
    return _Timed(seconds, wall, timer, world.physics_steps - steps0, world.n_robots)


def _measure(case: Case, fidelity: str, quick: bool, queue, plugins: tuple[str, ...] = ()) -> None:
    from swarm_mj.registry import load_plugins

    load_plugins(list(plugins))
    config = case.config(fidelity)
    run = config.run
    extra, target = {}, TARGETS.get((case.name, fidelity))
    if case.name == ENV_CASE:
        runs, envs = [], []
        for _ in range(REPEATS):
            runs.append(_time_run(config, quick))
            envs.append(_time_env(config, quick))
        timed = min(envs, key=lambda r: r.wall)
        run_wall = min(r.wall for r in runs)
        run_rtf = timed.seconds / run_wall
        extra = {"run_case": ENV_BASE, "run_real_time_factor": run_rtf, "overhead_vs_run": timed.wall / run_wall - 1.0}
        target = run_rtf / (1.0 + ENV_OVERHEAD_TARGET)
    else:
        runs, floors = [], []
        for _ in range(REPEATS):
            runs.append(_time_run(config, quick))
            floors.append(_time_floor(config, runs[-1]))
        timed = min(runs, key=lambda r: r.wall)
        floor_wall, exact = min(f for f, _ in floors), all(e for _, e in floors)
        extra = {
            "floor_real_time_factor": timed.seconds / floor_wall,
            "of_floor": floor_wall / timed.wall,
            "floor_replay_exact": exact,
        }
    seconds, wall, timer, steps, robots = timed.seconds, timed.wall, timed.timer, timed.steps, timed.robots
    share = {k: v / wall for k, v in sorted(timer.items())}
    share["other"] = max(0.0, 1.0 - sum(share.values()))
    queue.put(
        {
            "case": case.name,
            "fidelity": fidelity,
            "robots": robots,
            "sim_seconds": seconds,
            "wall_seconds": wall,
            "real_time_factor": seconds / wall,
            "us_per_step": timer["physics"] / steps * 1e6,
            "physics_dt": run.physics_dt,
            "control_period": run.control_period,
            "share": share,
            "peak_memory_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
            "target_real_time_factor": target,
            **extra,
        }
    )


def run_bench(
    names: list[str] | None = None,
    quick: bool = False,
    fidelities: tuple[str, ...] = tuple(LEVELS),
    progress=print,
    plugins: list[str] = (),
) -> list[dict]:
    """Run the selected cases (all by default), each in its own process (which loads ``plugins``
    first); returns the results."""
    known = cases()
    for name in names or []:
        if name not in [c.name for c in known]:
            raise ValueError(f"--case {name!r}: no such case; allowed: {', '.join(c.name for c in known)}")
    ctx = mp.get_context("spawn")
    results = []
    info = machine()
    for case in known:
        if names and case.name not in names:
            continue
        for fidelity in fidelities:
            queue = ctx.Queue()
            proc = ctx.Process(target=_measure, args=(case, fidelity, quick, queue, tuple(plugins)))
            proc.start()
            result = _result(queue, proc, f"{case.name} ({fidelity})")
            result["machine"] = info
            results.append(result)
            progress(format_row(result))
    return results


def _result(queue, proc, what: str) -> dict:
    """The measurement a case's process sends; RuntimeError if the process dies first."""
    while True:
        try:
            result = queue.get(timeout=1.0)
        except Empty:
            if not proc.is_alive():
                raise RuntimeError(f"bench case {what} failed (exit code {proc.exitcode})") from None
            continue
        proc.join()
        return result


HEADER = (
    f"{'case':<12} {'fidelity':<5} {'robots':>6} {'RTF':>8} {'target':>6} {'floor':>8} {'of fl.':>6} {'us/step':>8} "
    f"{'physics':>7} {'sensors':>7} {'control':>7} {'actuat.':>7} {'scen.':>6} {'checks':>6} {'record':>6} {'MB':>6}"
)


def format_row(r: dict) -> str:
    s = r["share"]
    target = f"{r['target_real_time_factor']:.3g}" if r["target_real_time_factor"] else "–"
    floor = f"{r['floor_real_time_factor']:>8.1f} {r['of_floor']:>6.0%}" if "of_floor" in r else f"{'–':>8} {'–':>6}"
    env = (
        f"  {r['overhead_vs_run']:+.0%} wall per sim s vs {r['run_case']} ({r['run_real_time_factor']:.1f}x)"
        if "overhead_vs_run" in r
        else ""
    )
    return (
        f"{r['case']:<12} {r['fidelity']:<5} {r['robots']:>6} {r['real_time_factor']:>8.1f} {target:>6} {floor} "
        f"{r['us_per_step']:>8.0f} {s.get('physics', 0):>7.0%} {s.get('sensors', 0):>7.0%} "
        f"{s.get('controllers', 0):>7.0%} {s.get('actuation', 0):>7.0%} {s.get('scenario', 0):>6.0%} "
        f"{s.get('checks', 0):>6.0%} {s.get('recording', 0):>6.0%} {r['peak_memory_mb']:>6.0f}{env}"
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
