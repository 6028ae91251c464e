"""Khaluf & Rammig: allocation of a swarm to time-constrained tasks, one function per equation.

A task T_i has a size S_i (parts), a soft deadline D_i (time units from the start) and a
single-robot part time that is normal, N(mu_i, sigma_i). The plan is computed before the swarm
starts and is pure arithmetic (numpy and scipy only; nothing here touches the simulator):

- the time up to the last deadline is cut into periods at the deadlines (Eq. 1); task T_i is
  active in every period that ends at or before D_i (Fig. 1);
- per task, the probability that one robot does k parts within D_i (Eqs. 2-4), the trials n_i
  that make one such robot expected (Eq. 5), the robots N_i(k) that make S_i parts expected
  (Eq. 6), and the least of them over k = 1..S_i, N_i^opt (Eq. 8), checked against the swarm
  size in every period (Eq. 7);
- per period, in priority order (earlier deadline first), the robots each active task gets:
  N_i^opt plus make-up robots for earlier lack, or what is left of the swarm (Eqs. 9-12);
- per period, the probability that a robot takes each task (Eq. 13).

Indexing: task arrays are in the caller's order (a plan file's order), never re-sorted; period
arrays are in time order. Priority (who is served first in a period) follows the deadline,
ties in the caller's order. Tasks with equal deadlines share one period, so there are as many
periods as distinct deadlines.

Readings where the paper leaves a choice (see each function):

- Eq. 13 as printed divides N_i(pi_j) by a sum over periods of the same task; both worked
  examples (72/321, 72/249, ...; 6/20, 7/14, 7/7) divide by the sum over the period's active
  tasks, Sum_{k=j}^{m} N_k(pi_j), which is the printed sum with its indices swapped. We follow
  the examples, so each period's probabilities sum to 1 over its active tasks.
- N_current in Eq. 12 is the part of the swarm not yet given to a task of higher priority in
  the same period ("the allocation strategy starts, for each period, to satisfy the robot needs
  of the tasks according to their priorities"), so a period never plans more robots than N.
- delta_i(pi_j) in Eqs. 9-10 is N_i^opt - N_i(pi_j): the robots missing against the work
  planned for N_i^opt robots, negative in a period that received make-up robots. Eq. 10's sum
  over all earlier periods is then the lack still owed; counting only positive lacks would ask
  again, in every later period, for a lack already made up.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.special import ndtr

#: ceilings ignore floating-point round-off below this relative size (e.g. 2.0000000000000004 -> 2)
_ROUND_OFF = 1e-9
#: N_i^opt above this is no plan (and would not fit an int64 once multiplied out)
_MAX_ROBOTS = 1e15


def _ceil(x: ArrayLike) -> np.ndarray:
    """Ceiling that ignores round-off: ceil(x - 1e-9 max(1, |x|)); inf stays inf."""
    x = np.asarray(x, dtype=float)
    finite = np.isfinite(x)
    shifted = x - _ROUND_OFF * np.maximum(1.0, np.abs(np.where(finite, x, 0.0)))
    return np.where(finite, np.ceil(shifted), x)


def period_lengths(deadlines: ArrayLike) -> np.ndarray:
    """Lengths of the periods between consecutive deadlines (Khaluf & Rammig, Eq. 1).

    pi_1 = D_1 and pi_j = D_j - D_{j-1} over the distinct deadlines in increasing order; tasks
    with equal deadlines share one period.

    Args:
        deadlines: (m,) float, time units from the start, each > 0, any order.

    Returns:
        (P,) float, time units, P = the number of distinct deadlines; they sum to max(D).
    """
    ends = np.unique(np.asarray(deadlines, dtype=float))
    return np.diff(ends, prepend=0.0)


def active_tasks(deadlines: ArrayLike) -> np.ndarray:
    """Which tasks are active in which period (Khaluf & Rammig, Fig. 1 and Sect. 4).

    A task is active from the start up to its deadline: in period j iff the period ends at or
    before D_i. (Completing a task early also makes it inactive; the plan cannot know when.)

    Args:
        deadlines: (m,) float, time units.

    Returns:
        (P, m) bool, periods in time order, tasks in the given order.
    """
    d = np.asarray(deadlines, dtype=float)
    ends = np.unique(d)
    return ends[:, None] <= d[None, :]


def success_probability(k: ArrayLike, deadline: float, mu: float, sigma: float) -> np.ndarray:
    """Probability that one robot does k parts within the deadline (Khaluf & Rammig, Eqs. 2-4).

    The time for k parts is the sum of k normal part times, N(k mu, sqrt(k) sigma), so
    Pr(tau_i(k) <= D_i) = 1/2 [1 + erf((D_i - k mu_i) / (sqrt(2k) sigma_i))]. For k = 0 it is 1
    (no parts take no time); for sigma = 0 it is 1 if k mu <= D, else 0.

    Args:
        k: parts, any shape, integers >= 0.
        deadline: D_i, time units.
        mu: mean time per part, time units, > 0.
        sigma: standard deviation of the time per part, time units, >= 0.

    Returns:
        P(E_i(k)), float, the shape of ``k``, in [0, 1].
    """
    k = np.asarray(k, dtype=float)
    if sigma == 0:
        return (k * mu <= deadline).astype(float)
    with np.errstate(divide="ignore", invalid="ignore"):
        z = (deadline - k * mu) / (np.sqrt(k) * sigma)
    return np.where(k == 0, 1.0, ndtr(z))


def trials_for_one_success(p: ArrayLike) -> np.ndarray:
    """Robots (binomial trials) among which one is expected to succeed (Khaluf & Rammig, Eq. 5).

    E[X] = n p set to 1 gives n_i = 1 / P(E_i(k_i)); inf where p = 0.

    Args:
        p: success probability, any shape, in [0, 1].

    Returns:
        n_i, float, the shape of ``p``, >= 1.
    """
    p = np.asarray(p, dtype=float)
    with np.errstate(divide="ignore"):
        return 1.0 / p


def robots_required(size: int, k: ArrayLike, n: ArrayLike) -> np.ndarray:
    """Robots that make S_i parts expected when each does k parts (Khaluf & Rammig, Eq. 6).

    N_i = ceil(n_i S_i / k_i); inf where k = 0 or n is inf.

    Args:
        size: S_i, parts, >= 1.
        k: parts per robot, any shape, >= 0.
        n: n_i of Eq. 5 for each k, the shape of ``k``.

    Returns:
        N_i(k), float (whole numbers or inf), the shape of ``k``.
    """
    k = np.asarray(k, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        value = np.where(k > 0, np.asarray(n, dtype=float) * size / k, np.inf)
    return _ceil(value)


def optimal_robots(size: int, deadline: float, mu: float, sigma: float) -> tuple[float, int]:
    """The least number of robots over the parts per robot (Khaluf & Rammig, Eq. 8).

    N_i^opt = min over k = 1..S_i of ceil(n_i(k) S_i / k) with n_i(k) = 1 / P(E_i(k)) (Eqs. 4-6).
    Where several k give the minimum, the smallest k is reported (the most likely to succeed).
    Eq. 7 cannot change this minimum: each task's count is minimised on its own, so when the
    minima do not fit the swarm no other k would; ``swarm_size_constraint`` reports it and
    Eqs. 9-12 deal with the shortage.

    Args:
        size: S_i, parts, >= 1.
        deadline: D_i, time units, > 0.
        mu: mean time per part, time units, > 0.
        sigma: standard deviation of the time per part, time units, >= 0.

    Returns:
        (N_i^opt, k_i): robots (a whole number, or inf when no robot can do one part within the
        deadline) and the parts per robot that gives it.
    """
    k = np.arange(1, size + 1)
    n = robots_required(size, k, trials_for_one_success(success_probability(k, deadline, mu, sigma)))
    best = int(np.argmin(n))
    return float(n[best]), int(k[best])


def swarm_size_constraint(n_opt: ArrayLike, active: ArrayLike, swarm_size: int) -> np.ndarray:
    """Whether the active tasks' N_i^opt fit the swarm in each period (Khaluf & Rammig, Eq. 7).

    Sum over the tasks active in period j of N_i^opt <= N.

    Args:
        n_opt: (m,) robots per task.
        active: (P, m) bool, from ``active_tasks``.
        swarm_size: N, robots.

    Returns:
        (P,) bool, True where the period's tasks fit.
    """
    need = np.asarray(active, dtype=bool) @ np.asarray(n_opt, dtype=float)
    return need <= swarm_size


def lack_density(delta: ArrayLike, tau: ArrayLike) -> np.ndarray:
    """Robot lack over a period as robot-time (Khaluf & Rammig, Eq. 9).

    alpha_i(pi_j) = delta_i(pi_j) tau(pi_j), with delta_i(pi_j) = N_i^opt - N_i(pi_j) (negative
    where the period got make-up robots; see the module docstring).

    Args:
        delta: robots missing, any shape.
        tau: period length, time units, broadcast against ``delta``.

    Returns:
        alpha_i(pi_j), robot-time units, the broadcast shape.
    """
    return np.asarray(delta, dtype=float) * np.asarray(tau, dtype=float)


def accumulated_lack_density(delta: ArrayLike, tau: ArrayLike) -> float:
    """Lack density owed at the start of period j (Khaluf & Rammig, Eq. 10).

    alpha_i^{pi_j} = Sum_{k=1}^{j-1} delta_i(pi_k) tau(pi_k). Because delta is negative where
    make-up robots were given, this is the lack still owed, which may be negative (round-up
    surplus in Eq. 11).

    Args:
        delta: (j-1,) robots missing on task T_i in each earlier period.
        tau: (j-1,) those periods' lengths, time units.

    Returns:
        alpha_i^{pi_j}, robot-time units.
    """
    return float(np.sum(lack_density(delta, tau)))


def make_up_robots(alpha: float, tau: float) -> int:
    """Extra robots that repay the owed lack within period j (Khaluf & Rammig, Eq. 11).

    delta_i^{pi_j} = ceil(alpha_i^{pi_j} / tau(pi_j)); a surplus (alpha < 0) asks for none.

    Args:
        alpha: lack density owed, robot-time units.
        tau: length of period j, time units, > 0.

    Returns:
        delta_i^{pi_j}, robots, >= 0.
    """
    return int(_ceil(max(alpha, 0.0) / tau))


def robots_in_period(n_opt: int, make_up: int, n_current: int) -> int:
    """Robots planned for task T_i in period j (Khaluf & Rammig, Eq. 12).

    N_i(pi_j) = N_i^opt + delta_i^{pi_j} if N_current >= N_i^opt + delta_i^{pi_j}, else
    N_current, where N_current is the swarm not yet given to a task of higher priority in this
    period (see the module docstring).

    Args:
        n_opt: N_i^opt, robots.
        make_up: delta_i^{pi_j} of Eq. 11, robots.
        n_current: robots still free in this period.

    Returns:
        N_i(pi_j), robots.
    """
    want = n_opt + make_up
    return int(want) if n_current >= want else int(n_current)


def robots_per_period(n_opt: ArrayLike, deadlines: ArrayLike, swarm_size: int) -> tuple[np.ndarray, np.ndarray]:
    """Robots per task and period with lacks made up (Khaluf & Rammig, Eqs. 9-12).

    Period by period, and within a period task by task in priority order (earlier deadline
    first, ties in the given order): the owed lack (Eq. 10, from Eq. 9), its make-up robots
    (Eq. 11), and the robots granted out of those still free (Eq. 12).

    Args:
        n_opt: (m,) N_i^opt, robots (finite whole numbers).
        deadlines: (m,) D_i, time units.
        swarm_size: N, robots.

    Returns:
        (robots, delta): (m, P) int, N_i(pi_j), 0 where the task is inactive; and (m, P) int,
        delta_i(pi_j) = N_i^opt - N_i(pi_j) where active, 0 elsewhere.
    """
    d = np.asarray(deadlines, dtype=float)
    if not np.all(np.isfinite(np.asarray(n_opt, dtype=float))):
        raise ValueError(f"n_opt = {list(n_opt)} must be finite")
    want_opt = [int(x) for x in n_opt]
    tau = period_lengths(d)
    active = active_tasks(d)
    order = np.argsort(d, kind="stable")
    robots = np.zeros((len(d), len(tau)), dtype=np.int64)
    delta = np.zeros_like(robots)
    for j in range(len(tau)):
        free = swarm_size
        for i in order:
            if not active[j, i]:
                continue
            alpha = accumulated_lack_density(delta[i, :j], tau[:j])
            robots[i, j] = robots_in_period(want_opt[i], make_up_robots(alpha, tau[j]), free)
            delta[i, j] = want_opt[i] - robots[i, j]
            free -= robots[i, j]
    return robots, delta


def allocation_probabilities(robots: ArrayLike, active: ArrayLike) -> np.ndarray:
    """Probability that a robot takes each task in each period (Khaluf & Rammig, Eq. 13).

    P_i(pi_j) = N_i(pi_j) / Sum_{k active in pi_j} N_k(pi_j): the worked examples' denominator
    (72/321, 72/249, ... and 6/20, 7/14, 7/7), the sum over the period's active tasks, not the
    printed sum over periods (see the module docstring). Rows sum to 1 (0 where no robot is
    planned at all); inactive tasks get 0.

    Args:
        robots: (m, P) N_i(pi_j), robots.
        active: (P, m) bool, from ``active_tasks``.

    Returns:
        (P, m) float, periods by tasks.
    """
    n = np.asarray(robots, dtype=float).T * np.asarray(active, dtype=bool)
    total = n.sum(axis=1, keepdims=True)
    return np.divide(n, total, out=np.zeros_like(n), where=total > 0)


@dataclass(frozen=True)
class Plan:
    """A complete allocation plan; task axes in the input order, period axes in time order.

    Attributes:
        size, deadline, mu, sigma: (m,) the tasks (parts; time units).
        swarm_size: N, robots.
        periods: (P,) period lengths, time units (Eq. 1).
        active: (P, m) bool, tasks active per period.
        n_opt: (m,) int, N_i^opt (Eq. 8).
        k_opt: (m,) int, parts per robot at N_i^opt.
        fits: (P,) bool, Eq. 7 per period.
        robots: (m, P) int, N_i(pi_j) (Eqs. 9-12).
        delta: (m, P) int, N_i^opt - N_i(pi_j) where active.
        lack_at_deadline: (m,) robot-time units still owed when each task's deadline passes (> 0
            only when the swarm is too small for it).
        matrices: (P, m) P_i(pi_j) (Eq. 13).
    """

    size: np.ndarray
    deadline: np.ndarray
    mu: np.ndarray
    sigma: np.ndarray
    swarm_size: int
    periods: np.ndarray
    active: np.ndarray
    n_opt: np.ndarray
    k_opt: np.ndarray
    fits: np.ndarray
    robots: np.ndarray
    delta: np.ndarray
    lack_at_deadline: np.ndarray
    matrices: np.ndarray

    @property
    def working_fraction(self) -> np.ndarray:
        """(P,) the planned robots of each period over the swarm size, in [0, 1]."""
        return self.robots.sum(axis=0) / self.swarm_size

    def as_dict(self) -> dict:
        """JSON-ready: ``periods`` (P,), ``n_opt`` (m,), ``robots`` (m x P), ``matrices`` (P x m)."""
        return {
            "periods": self.periods.tolist(),
            "n_opt": self.n_opt.tolist(),
            "robots": self.robots.tolist(),
            "matrices": self.matrices.tolist(),
        }


def plan(size: ArrayLike, deadline: ArrayLike, mu: ArrayLike, sigma: ArrayLike, swarm_size: int) -> Plan:
    """The whole strategy for m tasks and a swarm of N robots (Khaluf & Rammig, Eqs. 1-13).

    Args:
        size: (m,) S_i, parts, integers >= 1.
        deadline: (m,) D_i, time units, > 0.
        mu: (m,) mean time per part, time units, > 0.
        sigma: (m,) standard deviation of the time per part, time units, >= 0.
        swarm_size: N, robots, >= 1.

    Returns:
        The plan.

    Raises:
        ValueError: if the arrays differ in length, or a task would need more than 1e15 robots
            (e.g. no robot can do one part within its deadline; ``swarm_mj.plan_file`` says so
            for user input before planning).
    """
    size = np.asarray(size, dtype=np.int64)
    deadline, mu, sigma = (np.asarray(a, dtype=float) for a in (deadline, mu, sigma))
    tasks = zip(size, deadline, mu, sigma, strict=True)
    best = [optimal_robots(int(s), float(d), float(u), float(g)) for s, d, u, g in tasks]
    for i, (n, _) in enumerate(best):
        if not n <= _MAX_ROBOTS:
            raise ValueError(f"task {i}: more than {_MAX_ROBOTS:.0e} robots would be needed to do its size in time")
    n_opt = np.array([int(n) for n, _ in best], dtype=np.int64)
    k_opt = np.array([k for _, k in best], dtype=np.int64)
    active = active_tasks(deadline)
    tau = period_lengths(deadline)
    robots, delta = robots_per_period(n_opt, deadline, swarm_size)
    owed = np.maximum(lack_density(delta, tau).sum(axis=1), 0.0)
    return Plan(
        size=size,
        deadline=deadline,
        mu=mu,
        sigma=sigma,
        swarm_size=int(swarm_size),
        periods=tau,
        active=active,
        n_opt=n_opt,
        k_opt=k_opt,
        fits=swarm_size_constraint(n_opt, active, swarm_size),
        robots=robots,
        delta=delta,
        lack_at_deadline=owed,
        matrices=allocation_probabilities(robots, active),
    )
