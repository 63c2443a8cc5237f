"""Brute-force optima for tiny instances, independent of every solver in mrta_opt."""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable

import numpy as np

from mrta_opt import Instance


def held_karp_path(dist: np.ndarray, closed: bool = False) -> float:
    """Shortest route from node 0 through all other nodes of ``dist`` (open unless ``closed``)."""
    m = dist.shape[0] - 1
    if m == 0:
        return 0.0
    full = (1 << m) - 1
    dp = np.full((1 << m, m), np.inf)
    for j in range(m):
        dp[1 << j, j] = dist[0, j + 1]
    for s in range(1, 1 << m):
        for j in range(m):
            v = dp[s, j]
            if not np.isfinite(v):
                continue
            for k in range(m):
                if not s >> k & 1:
                    w = v + dist[j + 1, k + 1]
                    if w < dp[s | 1 << k, k]:
                        dp[s | 1 << k, k] = w
    ends = dp[full] + (dist[1:, 0] if closed else 0.0)
    return float(ends.min())


def route_optimum(inst: Instance, robot: int, tasks: tuple[int, ...]) -> float:
    """Best route length for one robot over a set of tasks (by enumeration)."""
    if not tasks:
        return 0.0
    best = math.inf
    for perm in itertools.permutations(tasks):
        x, y = inst.robots[robot]
        total = 0.0
        for t in perm:
            tx, ty = inst.tasks[t]
            total += math.hypot(tx - x, ty - y)
            x, y = tx, ty
        if inst.return_to_start:
            total += math.hypot(inst.robots[robot][0] - x, inst.robots[robot][1] - y)
        best = min(best, total)
    return best


def _best_over_owners(inst: Instance, route: Callable[[Instance, int, tuple[int, ...]], float],
                      value: Callable[[list[float]], float]) -> float:
    """The least ``value(route lengths)`` over every assignment of tasks to robots within the
    cap, each robot's length ``route(inst, robot, its tasks)`` (cached per task set)."""
    n_a, n_t, cap = inst.n_robots, inst.n_tasks, inst.cap
    cache: dict[tuple[int, tuple[int, ...]], float] = {}
    best = math.inf
    for owner in itertools.product(range(n_a), repeat=n_t):
        counts = np.bincount(owner, minlength=n_a)
        if counts.max() > cap:
            continue
        lengths = []
        for i in range(n_a):
            key = (i, tuple(t for t in range(n_t) if owner[t] == i))
            if key not in cache:
                cache[key] = route(inst, *key)
            lengths.append(cache[key])
        best = min(best, value(lengths))
    return best


def _sum_in_order(lengths: list[float]) -> float:
    total = 0.0
    for v in lengths:
        total += v
    return total


def routing_optimum(inst: Instance) -> float:
    """Minimum total cost over all feasible route sets (tiny instances only)."""
    return _best_over_owners(inst, route_optimum, _sum_in_order)


def objective_optimum(inst: Instance) -> float:
    """Minimum of the instance's objective (``inst.objective``: sum, makespan or sum+makespan)
    over all feasible route sets, by the same enumeration (tiny instances only).

    Each robot's route over its task set is the shortest one, which is optimal for every
    objective here: each is non-decreasing in every route's length.
    """
    return _best_over_owners(
        inst, _priced_optimum,
        lambda lengths: inst.objective_value(math.fsum(lengths), max(lengths, default=0.0)))


def _priced_optimum(inst: Instance, robot: int, tasks: tuple[int, ...]) -> float:
    """Best route length for one robot over a set of tasks, every order priced by the
    independent check's ``route_length`` (so a travel-cost matrix is honoured)."""
    from mrta_opt.core.solution import route_length

    if not tasks:
        return 0.0
    return min(route_length(inst, robot, perm) for perm in itertools.permutations(tasks))
