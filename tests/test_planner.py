"""Khaluf & Rammig's planner, equation by equation against hand-computed values, both worked
examples exactly, a swarm too small for its tasks (Eqs. 9-12), and the seeded Monte-Carlo."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from swarm_mj.plan_montecarlo import parts_within, simulate_plan
from swarm_mj.planner import (
    accumulated_lack_density,
    active_tasks,
    allocation_probabilities,
    lack_density,
    make_up_robots,
    optimal_robots,
    period_lengths,
    plan,
    robots_in_period,
    robots_per_period,
    robots_required,
    success_probability,
    swarm_size_constraint,
    trials_for_one_success,
)

# Sect. 5, the numerical example
NUMERICAL = dict(
    size=[1000, 2000, 3000, 4000, 5000],
    deadline=[30, 90, 150, 250, 500],
    mu=[2, 3, 4, 2, 6],
    sigma=[0.2, 0.3, 0.1, 0.01, 0.5],
    swarm_size=400,
)
# Sect. 6, the robotic scenario (time unit 0.1 s)
ROBOTIC = dict(
    size=[70, 90, 110],
    deadline=[30000, 50000, 90000],
    mu=[2238, 3297.7, 4482],
    sigma=[427.44, 576.69, 1071.9],
    swarm_size=20,
)


def fractions(rows: list[list[tuple[int, int]]]) -> np.ndarray:
    return np.array([[a / b for a, b in row] for row in rows])


# --- Eq. 1 and Fig. 1 ----------------------------------------------------------------------------


def test_periods_are_the_gaps_between_deadlines():
    np.testing.assert_array_equal(period_lengths([30, 90, 150, 250, 500]), [30, 60, 60, 100, 250])
    np.testing.assert_array_equal(period_lengths([250, 30, 500, 90, 150]), [30, 60, 60, 100, 250])


def test_equal_deadlines_share_a_period():
    np.testing.assert_array_equal(period_lengths([10, 30, 10]), [10, 20])
    np.testing.assert_array_equal(active_tasks([10, 30, 10]), [[True, True, True], [False, True, False]])


def test_a_task_is_active_up_to_its_deadline():
    np.testing.assert_array_equal(
        active_tasks([20, 10, 40]), [[True, True, True], [True, False, True], [False, False, True]]
    )


# --- Eqs. 2-8 ------------------------------------------------------------------------------------


def test_success_probability_is_the_normal_cdf_of_k_part_times():
    # (D - k mu) / (sqrt(k) sigma) = 1 in both: Phi(1) = 0.8413447460685429
    assert success_probability(1, 10.0, 8.0, 2.0) == pytest.approx(0.8413447460685429, abs=1e-15)
    assert success_probability(4, 10.0, 2.0, 1.0) == pytest.approx(0.8413447460685429, abs=1e-15)
    # the printed form, 1/2 [1 + erf((D - k mu) / (sqrt(2k) sigma))]
    k, d, mu, sigma = 13, 30000.0, 2238.0, 427.44
    printed = 0.5 * (1 + math.erf((d - k * mu) / (math.sqrt(2 * k) * sigma)))
    assert success_probability(k, d, mu, sigma) == pytest.approx(printed, rel=1e-12)
    assert success_probability(5, 10.0, 2.0, 0.01) == 0.5  # the mean time is the deadline


def test_success_probability_edge_cases():
    np.testing.assert_array_equal(success_probability(np.arange(5), 10.0, 3.0, 0.0), [1, 1, 1, 1, 0])
    assert success_probability(0, 10.0, 3.0, 1.0) == 1.0
    p = success_probability(np.arange(1, 50), 30.0, 2.0, 0.2)
    assert np.all(np.diff(p) <= 0) and p[-1] == pytest.approx(0.0, abs=1e-300)


def test_trials_are_one_over_the_success_probability():
    np.testing.assert_array_equal(trials_for_one_success([0.5, 0.25, 1.0, 0.0]), [2.0, 4.0, 1.0, np.inf])


def test_robots_required_rounds_up():
    np.testing.assert_array_equal(robots_required(10, [4, 3, 5, 0], [2.0, 1.1, 1.0, 1.0]), [5, 4, 2, np.inf])
    assert robots_required(10, 5, 1.0000000000000002) == 2  # float round-off is no extra robot


def test_optimal_robots_of_the_papers_single_task_example():
    # Sect. 4.1: S = 10, D = 10, sigma = 0.01; with mu = 2: N(4) = ceil(10/4) = 3, N(5) = ceil(2 * 10/5) = 4
    assert optimal_robots(10, 10.0, 2.0, 0.01) == (3.0, 4)
    assert optimal_robots(10, 10.0, 4.0, 0.01) == (5.0, 2)
    assert optimal_robots(10, 10.0, 6.0, 0.01) == (10.0, 1)


def test_optimal_robots_by_hand():
    # S = 6, D = 10, mu = 4, sigma = 1: k = 1 gives 6; k = 2: P = Phi(sqrt(2)) = 0.92135, 6 / (2 P) = 3.26 -> 4;
    # k = 3: P = Phi(-2 / sqrt(3)) = 0.12411, 6 / (3 P) = 16.1 -> 17
    assert optimal_robots(6, 10.0, 4.0, 1.0) == (4.0, 2)
    k = np.arange(1, 4)
    n = robots_required(6, k, trials_for_one_success(success_probability(k, 10.0, 4.0, 1.0)))
    np.testing.assert_array_equal(n, [6, 4, 17])


def test_no_robot_can_do_a_part_in_time():
    assert optimal_robots(5, 1.0, 2.0, 0.0) == (math.inf, 1)
    with pytest.raises(ValueError, match="task 0"):
        plan([5], [1.0], [2.0], [0.0], 10)


def test_swarm_size_constraint_per_period():
    active = active_tasks(NUMERICAL["deadline"])
    n_opt = [72, 72, 82, 33, 62]
    assert swarm_size_constraint(n_opt, active, 400).all()
    np.testing.assert_array_equal(swarm_size_constraint(n_opt, active, 200), [False, False, True, True, True])


# --- the worked examples --------------------------------------------------------------------------


def test_numerical_example():
    p = plan(**NUMERICAL)
    np.testing.assert_array_equal(p.periods, [30, 60, 60, 100, 250])
    np.testing.assert_array_equal(p.n_opt, [72, 72, 82, 33, 62])
    assert p.fits.all()
    np.testing.assert_array_equal(p.robots, np.tril(np.repeat([[72], [72], [82], [33], [62]], 5, axis=1)))
    expected = fractions(
        [
            [(72, 321), (72, 321), (82, 321), (33, 321), (62, 321)],
            [(0, 1), (72, 249), (82, 249), (33, 249), (62, 249)],
            [(0, 1), (0, 1), (82, 177), (33, 177), (62, 177)],
            [(0, 1), (0, 1), (0, 1), (33, 95), (62, 95)],
            [(0, 1), (0, 1), (0, 1), (0, 1), (62, 62)],
        ]
    )
    np.testing.assert_allclose(p.matrices, expected, rtol=1e-14, atol=0)
    np.testing.assert_array_equal(p.lack_at_deadline, 0)


def test_robotic_example():
    p = plan(**ROBOTIC)
    np.testing.assert_array_equal(p.n_opt, [6, 7, 7])
    np.testing.assert_array_equal(p.periods, [30000, 20000, 40000])
    np.testing.assert_array_equal(p.robots, [[6, 0, 0], [7, 7, 0], [7, 7, 7]])
    expected = fractions([[(6, 20), (7, 20), (7, 20)], [(0, 1), (7, 14), (7, 14)], [(0, 1), (0, 1), (7, 7)]])
    np.testing.assert_allclose(p.matrices, expected, rtol=1e-14, atol=0)
    np.testing.assert_allclose(p.working_fraction, [1.0, 0.7, 0.35])


def test_task_order_is_free_priority_follows_the_deadline():
    order = [3, 0, 4, 2, 1]
    shuffled = {k: [v[i] for i in order] if isinstance(v, list) else v for k, v in NUMERICAL.items()}
    a, b = plan(**NUMERICAL), plan(**shuffled)
    np.testing.assert_array_equal(b.n_opt, a.n_opt[order])
    np.testing.assert_array_equal(b.matrices, a.matrices[:, order])
    np.testing.assert_array_equal(b.robots, a.robots[order])


# --- Eqs. 9-13 -----------------------------------------------------------------------------------


def test_lack_equations_by_hand():
    assert lack_density(2, 30.0) == 60.0  # Eq. 9
    assert accumulated_lack_density([4, 0], [10.0, 10.0]) == 40.0  # Eq. 10
    assert accumulated_lack_density([1, -1], [10.0, 10.0]) == 0.0  # a lack made up is not owed again
    assert accumulated_lack_density([], []) == 0.0
    assert make_up_robots(40.0, 20.0) == 2  # Eq. 11
    assert make_up_robots(41.0, 20.0) == 3
    assert make_up_robots(-5.0, 10.0) == 0
    assert robots_in_period(6, 1, 10) == 7  # Eq. 12: enough robots left
    assert robots_in_period(6, 1, 5) == 5  # too few: what is left


def test_a_swarm_too_small_makes_up_its_lacks_later():
    """N = 10 for N_opt = 6, 5, 4 with deadlines 10, 20, 40 (periods 10, 10, 20), by hand.

    pi_1: T1 gets 6, T2 the 4 left (lack 1), T3 none (lack 4).
    pi_2: T2 is owed 1 x 10 -> 1 make-up robot: 6; T3 is owed 4 x 10 = 40 -> 4 make-up: wants 8, gets the 4 left.
    pi_3: T3 is still owed 40 - 0 = 40 robot-time over 20 -> 2 make-up robots: 6.
    """
    robots, delta = robots_per_period([6, 5, 4], [10, 20, 40], 10)
    np.testing.assert_array_equal(robots, [[6, 0, 0], [4, 6, 0], [0, 4, 6]])
    np.testing.assert_array_equal(delta, [[0, 0, 0], [1, -1, 0], [4, 0, -2]])
    assert (robots.sum(axis=0) <= 10).all()  # N_current: a period never plans more than the swarm
    probabilities = allocation_probabilities(robots, active_tasks([10, 20, 40]))
    np.testing.assert_allclose(probabilities, [[0.6, 0.4, 0.0], [0.0, 0.6, 0.4], [0.0, 0.0, 1.0]], rtol=1e-15)


def test_a_lack_that_cannot_be_made_up_is_reported():
    # sigma = 0: N_opt = S / floor(D / mu) = 60 / 10 = 6 and 100 / 20 = 5; N = 7
    # pi_1: T1 6, T2 1 (lack 4 x 10 = 40); pi_2: T2 wants 5 + 4, gets 7 (repays 2 x 10): 20 owed at its deadline
    p = plan([60, 100], [10, 20], [1.0, 1.0], [0.0, 0.0], 7)
    np.testing.assert_array_equal(p.n_opt, [6, 5])
    np.testing.assert_array_equal(p.fits, [False, True])
    np.testing.assert_array_equal(p.robots, [[6, 0], [1, 7]])
    np.testing.assert_array_equal(p.lack_at_deadline, [0, 20])
    np.testing.assert_allclose(p.matrices, [[6 / 7, 1 / 7], [0, 1]], rtol=1e-15)


def test_a_task_larger_than_the_swarm_gets_the_whole_swarm():
    p = plan([1000], [10], [1.0], [0.0], 50)
    assert p.n_opt[0] == 100 and p.robots[0, 0] == 50 and p.lack_at_deadline[0] == 500


# --- the Monte-Carlo ------------------------------------------------------------------------------


def test_parts_within_a_period_deterministic():
    count, left = parts_within(np.random.default_rng(0), np.array([2.0, 11.0, 0.5]), 10.0, 2.0, 0.0)
    np.testing.assert_array_equal(count, [5, 0, 5])  # 2, 4, .., 10; none; 0.5, 2.5, .., 8.5
    np.testing.assert_allclose(left, [2.0, 1.0, 0.5])


def test_parts_within_match_eq4():
    """E[parts within tau] = Sum_k Pr(tau(k) <= tau): the simulated part times agree with Eq. 4."""
    rng = np.random.default_rng(3)
    for tau, mu, sigma in [(30.0, 2.0, 0.2), (250.0, 6.0, 0.5), (60.0, 3.0, 1.0)]:
        count, _ = parts_within(rng, rng.normal(mu, sigma, 100_000), tau, mu, sigma)
        expected = success_probability(np.arange(1, 400), tau, mu, sigma).sum()
        assert count.mean() == pytest.approx(expected, abs=0.02)


def test_robots_that_keep_their_task_finish_their_part():
    # sigma = 0, mu = 4: period 1 (10) gives 2 parts to T1 or T2; a robot that stays on T2 in period 2 finishes
    # the part it started (2, 6, 10: 3 more), one that comes from T1 starts afresh (4, 8: 2)
    p = plan([10, 25], [10, 20], [4.0, 4.0], [0.0, 0.0], 10)
    r = simulate_plan(p, 20, seed=5, surplus="work")
    on_t2_first = 10 - r.work[:, 0] // 2
    np.testing.assert_array_equal(r.work[:, 1], 5 * on_t2_first + 2 * (10 - on_t2_first))


def test_monte_carlo_repeats_with_its_seed():
    p = plan(**NUMERICAL)
    a, b, c = (simulate_plan(p, 5, seed) for seed in (7, 7, 8))
    np.testing.assert_array_equal(a.accomplished, b.accomplished)
    np.testing.assert_array_equal(a.work, b.work)
    assert not np.array_equal(a.work, c.work)


def test_monte_carlo_reaches_the_sizes_of_the_numerical_example():
    """Fig. 5: mean accomplished parts within 5 % of each size (they were 97-99 % over 500
    repetitions); the parts done, cap aside, within -3 % .. +8 %. Ten per cent fewer robots
    than planned misses the first bound."""
    p = plan(**NUMERICAL)
    r = simulate_plan(p, 200, seed=1)
    assert np.all(r.mean >= 0.95 * r.size) and np.all(r.mean <= r.size), r.mean / r.size
    work = r.work.mean(axis=0) / r.size
    assert np.all((work >= 0.97) & (work <= 1.08)), work
    short = dataclasses.replace(p, robots=np.floor(0.9 * p.robots).astype(np.int64))
    assert np.any(simulate_plan(short, 200, seed=1).mean < 0.95 * r.size)


def test_monte_carlo_with_every_robot_working_overstaffs():
    r = simulate_plan(plan(**NUMERICAL), 20, seed=1, surplus="work")
    np.testing.assert_array_equal(r.accomplished, np.broadcast_to(r.size, r.accomplished.shape))
    assert np.all(r.work.mean(axis=0) > 1.2 * r.size)
