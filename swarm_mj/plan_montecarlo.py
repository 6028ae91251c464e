"""Monte-Carlo check of an allocation plan (Khaluf & Rammig, Sect. 5 and Fig. 5).

The swarm is globally synchronised: at the start of every period each robot, on its own, draws
its task for the whole period from that period's probabilities (Eq. 13), then does parts with
normal part times N(mu_i, sigma_i) until the period ends. What happens at a period's end:

- a robot that draws the task it was on goes on with the part it had started; one that draws
  another task (or none) abandons it, since switching costs nothing else;
- parts count where they are finished; a task is accomplished (inactive) once it has S_i
  parts, so a repetition's accomplished parts are min(S_i, parts done by D_i).

How many robots work: with ``surplus="idle"`` (the default) a robot works in period j with
probability Sum_i N_i(pi_j) / N, so that on average the plan's N_i(pi_j) robots are on task T_i
and the rest wait, as the paper's robotic scenario keeps "the fraction of robots which is not
needed in the current period" idle; with ``surplus="work"`` every robot takes a task, so a swarm
larger than the plan's needs (400 robots for 321 in the numerical example) over-staffs every
task in proportion.

Part times are drawn as they are modelled (normal, Eq. 4), not truncated at 0. One generator,
``numpy.random.default_rng(seed)``, drives everything in a fixed order, so a seed repeats exactly.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np

from swarm_mj.planner import Plan

#: random draws per block when robots' parts are simulated (bounds memory)
_BLOCK_ELEMENTS = 1 << 21


@dataclass(frozen=True)
class MonteCarloResult:
    """Parts per task over the repetitions of one seeded Monte-Carlo.

    Attributes:
        accomplished: (R, m) int, parts accomplished by each task's deadline, at most S_i.
        work: (R, m) int, parts the robots finished on each task by its deadline (not capped).
        size: (m,) int, S_i.
        repetitions: R.
        seed: the generator's seed.
        surplus: "idle" or "work" (see the module docstring).
    """

    accomplished: np.ndarray
    work: np.ndarray
    size: np.ndarray
    repetitions: int
    seed: int
    surplus: str

    @property
    def mean(self) -> np.ndarray:
        """(m,) mean accomplished parts."""
        return self.accomplished.mean(axis=0)

    @property
    def std(self) -> np.ndarray:
        """(m,) standard deviation of the accomplished parts over repetitions."""
        return self.accomplished.std(axis=0)

    @property
    def complete_fraction(self) -> np.ndarray:
        """(m,) fraction of repetitions in which the task got all its S_i parts."""
        return (self.accomplished >= self.size).mean(axis=0)

    def as_dict(self) -> dict:
        """JSON-ready summary: settings, sizes and the per-task statistics (task axes in plan order)."""
        return {
            "repetitions": self.repetitions,
            "seed": self.seed,
            "surplus": self.surplus,
            "size": self.size.tolist(),
            "mean": self.mean.tolist(),
            "std": self.std.tolist(),
            "complete_fraction": self.complete_fraction.tolist(),
            "mean_work": self.work.mean(axis=0).tolist(),
        }


def parts_within(
    rng: np.random.Generator, first: np.ndarray, tau: float, mu: float, sigma: float
) -> tuple[np.ndarray, np.ndarray]:
    """Parts each robot finishes within a period, and the time its unfinished part still needs.

    Args:
        rng: the generator (advanced).
        first: (n,) float, time units the first part takes (a fresh draw, or what remains of a
            part carried over).
        tau: period length, time units.
        mu, sigma: the task's part time N(mu, sigma), time units.

    Returns:
        (count, residual): (n,) int parts finished by time tau; (n,) float > 0, time units the
        part in progress at tau still needs.
    """
    n = len(first)
    count = np.zeros(n, dtype=np.int64)
    residual = np.zeros(n)
    elapsed = np.asarray(first, dtype=float).copy()
    over = elapsed > tau
    residual[over] = elapsed[over] - tau
    alive = np.flatnonzero(~over)
    count[alive] = 1
    expected = tau / mu
    block = int(min(4096, max(1, math.ceil(1.1 * expected + 6 * sigma / mu * math.sqrt(expected) + 2))))
    rows = max(1, _BLOCK_ELEMENTS // block)
    while alive.size:
        still = []
        for start in range(0, alive.size, rows):
            ids = alive[start : start + rows]
            cum = elapsed[ids, None] + np.cumsum(rng.normal(mu, sigma, (ids.size, block)), axis=1)
            past = cum > tau
            ends = past.any(axis=1)
            first_past = np.argmax(past, axis=1)
            done = ids[ends]
            count[done] += first_past[ends]
            residual[done] = cum[ends, first_past[ends]] - tau
            count[ids[~ends]] += block
            elapsed[ids[~ends]] = cum[~ends, -1]
            still.append(ids[~ends])
        alive = np.concatenate(still)
    return count, residual


def simulate_plan(
    plan: Plan, repetitions: int, seed: int, surplus: Literal["idle", "work"] = "idle"
) -> MonteCarloResult:
    """Monte-Carlo of a plan's matrices with robots re-drawing at each period's start (Sect. 5).

    Args:
        plan: from ``swarm_mj.planner.plan``.
        repetitions: R >= 1.
        seed: seed of ``numpy.random.default_rng``.
        surplus: "idle" (robots beyond the plan's need wait) or "work" (every robot draws a task).

    Returns:
        The accomplished parts of every repetition and task.
    """
    if surplus not in ("idle", "work"):
        raise ValueError(f"surplus = {surplus!r}; allowed: 'idle', 'work'")
    rng = np.random.default_rng(seed)
    m, n = len(plan.size), plan.swarm_size
    work = np.zeros((repetitions, m), dtype=np.int64)
    rep = np.repeat(np.arange(repetitions), n)  # robots flat, repetition-major
    task = np.full(repetitions * n, -1)  # the task each robot was on in the last period (-1: none)
    residual = np.zeros(repetitions * n)  # time its part in progress still needs
    for j, tau in enumerate(plan.periods):
        share = plan.working_fraction[j] if surplus == "idle" else 1.0
        bounds = np.cumsum(plan.matrices[j] * share)
        drawn = np.searchsorted(bounds, rng.random(repetitions * n), side="right")
        drawn = np.where(drawn < m, drawn, -1)
        on_task = np.maximum(drawn, 0)
        fresh = rng.normal(plan.mu[on_task], plan.sigma[on_task])
        first = np.where((drawn == task) & (drawn >= 0), residual, fresh)
        residual = np.zeros(repetitions * n)
        for i in range(m):
            on = np.flatnonzero(drawn == i)
            if on.size:
                count, left = parts_within(rng, first[on], float(tau), float(plan.mu[i]), float(plan.sigma[i]))
                work[:, i] += np.bincount(rep[on], weights=count, minlength=repetitions).astype(np.int64)
                residual[on] = left
        task = drawn
    return MonteCarloResult(
        accomplished=np.minimum(work, plan.size),
        work=work,
        size=plan.size.copy(),
        repetitions=repetitions,
        seed=seed,
        surplus=surplus,
    )


def write_figure(result: MonteCarloResult, path: Path | str, names: Sequence[str]) -> Path:
    """Bar chart of mean accomplished parts (with their standard deviation) beside the sizes (Fig. 5).

    Args:
        result: from ``simulate_plan``.
        path: the PNG to write (its folder must exist); written aside and moved into place.
        names: (m,) task labels.

    Returns:
        The path written.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = Path(path)
    x = np.arange(len(result.size))
    fig, ax = plt.subplots(figsize=(6.4, 4.0), dpi=100)
    ax.bar(x - 0.2, result.size, width=0.4, color="0.75", label="task size")
    ax.bar(x + 0.2, result.mean, width=0.4, yerr=result.std, color="0.25", capsize=3, label="mean accomplished")
    ax.set_xticks(x, list(names))
    ax.set_ylabel("parts")
    ax.set_title(f"Monte-Carlo, {result.repetitions} repetitions, seed {result.seed}, surplus {result.surplus}")
    ax.legend(loc="upper left")
    fig.tight_layout()
    partial = path.with_name(f".{path.name}.partial")
    try:
        fig.savefig(partial, format="png")
        partial.replace(path)
    finally:
        plt.close(fig)
        partial.unlink(missing_ok=True)
    return path


def format_monte_carlo(result: MonteCarloResult, names: Sequence[str]) -> str:
    """The Monte-Carlo as text: per task its size, mean accomplished parts, their spread, mean / size."""
    lines = [
        f"Monte-Carlo (Fig. 5): {result.repetitions} repetitions, seed {result.seed}, "
        f"robots beyond the plan {'wait' if result.surplus == 'idle' else 'work too'}",
    ]
    rows = [["task", "size", "mean accomplished", "sd", "mean / size", "complete in", "mean work"]]
    for i, name in enumerate(names):
        rows.append(
            [
                name,
                str(result.size[i]),
                f"{result.mean[i]:.1f}",
                f"{result.std[i]:.1f}",
                f"{result.mean[i] / result.size[i]:.1%}",
                f"{result.complete_fraction[i]:.1%}",
                f"{result.work[:, i].mean():.1f}",
            ]
        )
    widths = [max(len(r[c]) for r in rows) for c in range(len(rows[0]))]
    for r in rows:
        lines.append(
            "  ".join(v.ljust(w) if c == 0 else v.rjust(w) for c, (v, w) in enumerate(zip(r, widths, strict=True)))
        )
    lines.append("(mean work: parts the robots finished by the deadline, beyond the size too)")
    return "\n".join(lines)
