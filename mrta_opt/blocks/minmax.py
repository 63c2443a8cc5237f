"""Min-max routing heuristics: a greedy that balances finish times, and a local search whose
moves are priced on the longest route (issue 16; docs/PROBLEM.md "The objective").

Both work on the instance's own cost matrices (``robot_task``, ``task_task`` and the closing
legs), so they price a leg exactly as :func:`~mrta_opt.core.solution.evaluate` does, up to
rounding. The search compares route sets lexicographically: first the instance's objective
(``Instance.objective_value`` of total length and longest route), then the total length, so a
move on a route that is not the longest still counts when it shortens the total without
lengthening the longest.
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from mrta_opt.core.instance import Instance

__all__ = ["balanced_greedy", "closing_legs", "improve_minmax", "iterated_minmax", "route_lengths",
           "shortest_order"]

_EPS = 1e-9  # relative: a move must gain more than rounding to be taken
_RECORD = 0.03  # iterated_minmax walks on rounds within 3% of the best objective


def closing_legs(instance: Instance) -> NDArray[np.float64]:
    """Cost from task ``j`` back to robot ``i``'s start, ``(N_a, N_t)``: the closing legs."""
    # task_robot is (N_t, N_a), each leg priced in its own direction (asymmetric costs)
    return np.asarray(instance.task_robot).T


def route_lengths(instance: Instance, routes: Sequence[Sequence[int]]) -> list[float]:
    """Each robot's route length from the cost matrices."""
    c, d = instance.robot_task, instance.task_task
    back = closing_legs(instance) if instance.return_to_start else None
    out = []
    for i, r in enumerate(routes):
        if not r:
            out.append(0.0)
            continue
        total = float(c[i, r[0]]) + sum(float(d[a, b]) for a, b in itertools.pairwise(r))
        if back is not None:
            total += float(back[i, r[-1]])
        out.append(total)
    return out


def shortest_order(instance: Instance, robot: int, tasks: Sequence[int]) -> list[int]:
    """The shortest order for ``robot`` to visit ``tasks`` (Held and Karp's dynamic program:
    exact, ``2^m m^2`` for ``m`` tasks, so for small sets only)."""
    t = list(tasks)
    m = len(t)
    if m <= 1:
        return t
    d = instance.task_task[np.ix_(t, t)]
    dp = np.full((1 << m, m), np.inf)
    parent = np.full((1 << m, m), -1, dtype=np.int64)
    for j in range(m):
        dp[1 << j, j] = instance.robot_task[robot, t[j]]
    for s in range(1, 1 << m):
        row = dp[s]
        if not np.isfinite(row).any():
            continue
        for j in range(m):
            if s >> j & 1:
                continue
            cand = row + d[:, j]
            i = int(np.argmin(cand))
            if cand[i] < dp[s | 1 << j, j]:
                dp[s | 1 << j, j] = cand[i]
                parent[s | 1 << j, j] = i
    end = dp[(1 << m) - 1].copy()
    if instance.return_to_start:
        end += closing_legs(instance)[robot, t]
    j, s = int(np.argmin(end)), (1 << m) - 1
    order = []
    while j >= 0:
        order.append(t[j])
        s, j = s & ~(1 << j), int(parent[s, j])
    return order[::-1]


def balanced_greedy(instance: Instance) -> list[list[int]]:
    """The makespan-aware greedy of method ``nearest``: the robot that would finish earliest
    takes the task.

    At each step, over every robot under the cap and every unassigned task, the pair whose
    robot's route would end soonest once the task is appended (closing leg included for closed
    routes) is taken; ties go to the lower robot, then the lower task. Deterministic.
    """
    n_a, n_t, cap = instance.n_robots, instance.n_tasks, instance.cap
    c, d = instance.robot_task, instance.task_task
    back = closing_legs(instance) if instance.return_to_start else None
    routes: list[list[int]] = [[] for _ in range(n_a)]
    open_len = np.zeros(n_a)  # each route's length without its closing leg
    left = np.ones(n_t, dtype=bool)
    for _ in range(n_t):
        best: tuple[float, int, int] | None = None
        for i in range(n_a):
            if len(routes[i]) >= cap:
                continue
            leg = c[i] if not routes[i] else d[routes[i][-1]]
            finish = open_len[i] + leg
            if back is not None:
                finish = finish + back[i]
            finish = np.where(left, finish, np.inf)
            j = int(np.argmin(finish))
            if best is None or finish[j] < best[0]:
                best = (float(finish[j]), i, j)
        assert best is not None  # N_a * L_t >= N_t, checked by Instance
        _, i, j = best
        leg = c[i, j] if not routes[i] else d[routes[i][-1], j]
        open_len[i] += leg
        routes[i].append(j)
        left[j] = False
    return routes


class _Search:
    """Route lengths kept up to date, and the lexicographic price of a route set."""

    def __init__(self, instance: Instance, routes: Sequence[Sequence[int]]) -> None:
        self.inst = instance
        self.c, self.d = instance.robot_task, instance.task_task
        self.back = closing_legs(instance) if instance.return_to_start else None
        self.routes = [list(r) for r in routes]
        self.len = route_lengths(instance, self.routes)

    def length(self, i: int, r: Sequence[int]) -> float:
        if not r:
            return 0.0
        total = float(self.c[i, r[0]])
        d = self.d
        for a, b in itertools.pairwise(r):
            total += float(d[a, b])
        if self.back is not None:
            total += float(self.back[i, r[-1]])
        return total

    def price(self, lengths: Sequence[float]) -> tuple[float, float]:
        total = math.fsum(lengths)
        return self.inst.objective_value(total, max(lengths, default=0.0)), total

    def better(self, new: tuple[float, float], old: tuple[float, float]) -> bool:
        tol = _EPS * max(1.0, abs(old[1]))
        return new[0] < old[0] - tol or (new[0] <= old[0] + tol and new[1] < old[1] - tol)

    def try_routes(self, changed: dict[int, list[int]]) -> bool:
        """Take ``changed`` (robot -> new route) if it improves the price."""
        lengths = list(self.len)
        for i, r in changed.items():
            if len(r) > self.inst.cap:
                return False
            lengths[i] = self.length(i, r)
        if self.better(self.price(lengths), self.price(self.len)):
            for i, r in changed.items():
                self.routes[i] = r
            self.len = lengths
            return True
        return False

    def two_opt(self, i: int) -> bool:
        r = self.routes[i]
        for a in range(len(r) - 1):
            for b in range(a + 1, len(r)):
                if self.try_routes({i: r[:a] + r[a:b + 1][::-1] + r[b + 1:]}):
                    return True
        return False

    def relocate(self, i: int) -> bool:
        """Move one task of route ``i`` to its best place in another route (or its own)."""
        r = self.routes[i]
        for p, t in enumerate(r):
            rest = r[:p] + r[p + 1:]
            for k in range(self.inst.n_robots):
                base = rest if k == i else self.routes[k]
                if k != i and len(base) >= self.inst.cap:
                    continue
                for q in range(len(base) + 1):
                    if k == i and q == p:
                        continue
                    new = [*base[:q], t, *base[q:]]
                    if self.try_routes({i: new} if k == i else {i: rest, k: new}):
                        return True
        return False

    def tails(self, i: int) -> bool:
        """Exchange the tail of route ``i`` with the tail of another route (2-opt*)."""
        r = self.routes[i]
        for k in range(self.inst.n_robots):
            if k == i:
                continue
            s = self.routes[k]
            for p in range(len(r) + 1):
                for q in range(len(s) + 1):
                    if p == len(r) and q == len(s):
                        continue  # no change; p = q = 0 swaps whole routes between robots
                    if self.try_routes({i: r[:p] + s[q:], k: s[:q] + r[p:]}):
                        return True
        return False

    def swap(self, i: int) -> bool:
        """Exchange a task of route ``i`` with one of another route, each in the other's place."""
        r = self.routes[i]
        for p, t in enumerate(r):
            for k in range(self.inst.n_robots):
                if k == i:
                    continue
                s = self.routes[k]
                for q, u in enumerate(s):
                    if self.try_routes({i: [*r[:p], u, *r[p + 1:]], k: [*s[:q], t, *s[q + 1:]]}):
                        return True
        return False


def improve_minmax(instance: Instance, routes: Sequence[Sequence[int]], *,
                   deadline: float | None = None, max_passes: int = 10_000) -> list[list[int]]:
    """First-improvement descent (2-opt, relocate, swap, tail exchange) on the instance's
    objective, then the
    total length; never returns a worse route set than it was given.

    The routes are tried longest first, since only moves touching the longest route can lower
    the makespan; the others still take moves that shorten the total.

    Parameters
    ----------
    instance
        The problem; its ``objective`` prices the moves.
    routes
        A feasible route set.
    deadline
        A :func:`time.perf_counter` time to stop by, or ``None``.
    max_passes
        At most this many improving moves.
    """
    s = _Search(instance, routes)
    for _ in range(max_passes):
        if deadline is not None and time.perf_counter() > deadline:
            break
        order = sorted(range(instance.n_robots), key=lambda i: -s.len[i])
        if not any(s.two_opt(i) or s.relocate(i) or s.swap(i) or s.tails(i) for i in order):
            break
    return s.routes


def _recreate(s: _Search, removed: list[int]) -> None:
    """Insert each removed task where the price rises least (the cap kept)."""
    for t in removed:
        best: tuple[tuple[float, float], int, list[int]] | None = None
        for k in range(s.inst.n_robots):
            r = s.routes[k]
            if len(r) >= s.inst.cap:
                continue
            for q in range(len(r) + 1):
                new = [*r[:q], t, *r[q:]]
                lengths = list(s.len)
                lengths[k] = s.length(k, new)
                price = s.price(lengths)
                if best is None or s.better(price, best[0]):
                    best = (price, k, new)
        assert best is not None  # N_a * L_t >= N_t, so some route has room
        _, k, new = best
        s.routes[k] = new
        s.len[k] = s.length(k, new)


def iterated_minmax(instance: Instance, routes: Sequence[Sequence[int]],
                    rng: np.random.Generator, *, rounds: int = 300,
                    deadline: float | None = None) -> list[list[int]]:
    """:func:`improve_minmax`, then ``rounds`` of ruin and recreate: a seed task (from the
    longest route half of the time) and its nearest tasks, up to a tenth of them, are taken out
    and put back where the price rises least, then the descent again; a round is kept when it
    improves the price. Never worse than ``routes``; the same ``rng`` state gives the same
    routes (when no deadline cuts the rounds)."""
    n_t = instance.n_tasks
    cur = best = _Search(instance, improve_minmax(instance, routes, deadline=deadline))
    if n_t < 2:
        return cur.routes
    near = np.argsort(instance.task_task, axis=1, kind="stable")
    size = max(2, min(n_t // 4 + 1, 15))
    for _ in range(rounds):
        if deadline is not None and time.perf_counter() > deadline:
            break
        trial = _Search(instance, cur.routes)
        longest = int(np.argmax(trial.len))
        if rng.random() < 0.5 and trial.routes[longest]:
            seed_task = int(rng.choice(trial.routes[longest]))
        else:
            seed_task = int(rng.integers(n_t))
        k = int(rng.integers(2, size + 1))
        out = [int(t) for t in near[seed_task, :k]]
        gone = set(out)
        trial.routes = [[t for t in r if t not in gone] for r in trial.routes]
        trial.len = route_lengths(instance, trial.routes)
        rng.shuffle(out)
        _recreate(trial, out)
        improved = _Search(instance, improve_minmax(instance, trial.routes, deadline=deadline))
        price = improved.price(improved.len)
        if improved.better(price, best.price(best.len)):
            best = cur = improved
        elif price[0] <= best.price(best.len)[0] * (1.0 + _RECORD):
            # record-to-record travel: a round within _RECORD of the best is walked on, so the
            # search leaves a local optimum the descent cannot (strict acceptance stalled 10%
            # above the proven min-max optimum on Table 1 case 1)
            cur = improved
    return best.routes
