"""Brute-force optima of tiny fleet instances (loads, capacities, skills, per-robot caps),
independent of every solver in mrta_opt: the limits are read from the raw field lists the
instance was built from, each robot's tasks priced in their best order by Held-Karp over the
coordinates, and every task-to-robot assignment tried. Shared by the exact methods' fleet
tests (tests/blocks/exact/test_routing_fleet.py, tests/methods/test_assignment_fleet.py).
:func:`optimum_by_the_check` is the other kind, for the clock as well: every route set the
independent check accepts (test_ortools_fleet.py, test_clustered_ls_fleet.py)."""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from mrta_opt import Instance, evaluate, uniform

#: The relative slack of the check (docs/PROBLEM.md: loads compare within 1e-9 relative).
_SLACK = 1e-9


@dataclass(frozen=True)
class FleetCase:
    """One tiny fleet instance and the raw fields it was built from."""

    name: str
    instance: Instance
    task_fields: dict[str, Any]
    robot_fields: dict[str, Any]


def _path_costs(inst: Instance, robot: int) -> dict[int, float]:
    """The cheapest route of ``robot`` through exactly the tasks of each bitmask (Held-Karp
    over straight-line legs; closed routes add the leg back)."""
    n, start, pts = inst.n_tasks, np.asarray(inst.robots[robot]), np.asarray(inst.tasks)

    def leg(a: np.ndarray, b: np.ndarray) -> float:
        return math.hypot(float(a[0] - b[0]), float(a[1] - b[1]))

    dp: dict[tuple[int, int], float] = {(1 << j, j): leg(start, pts[j]) for j in range(n)}
    for mask in range(1, 1 << n):
        for last in range(n):
            c = dp.get((mask, last))
            if c is None:
                continue
            for nxt in range(n):
                if not mask >> nxt & 1:
                    key = (mask | 1 << nxt, nxt)
                    dp[key] = min(dp.get(key, math.inf), c + leg(pts[last], pts[nxt]))
    best: dict[int, float] = {0: 0.0}
    for (mask, last), c in dp.items():
        c += leg(pts[last], start) if inst.return_to_start else 0.0
        best[mask] = min(best.get(mask, math.inf), c)
    return best


def _limits(case: FleetCase) -> tuple[np.ndarray, np.ndarray, list[set[Any]], list[set[Any]],
                                      list[int]]:
    inst, tf, rf = case.instance, case.task_fields, case.robot_fields
    n_t, n_a = inst.n_tasks, inst.n_robots
    demand = np.array(tf.get("demand", [0.0] * n_t), dtype=float).reshape(n_t, -1)
    cap_raw = rf.get("capacity")
    capacity = (np.full((n_a, demand.shape[1]), math.inf) if cap_raw is None
                else np.array(cap_raw, dtype=float).reshape(n_a, -1))
    needs = [set(s) for s in tf.get("skills", [[]] * n_t)]
    has = [set(s) for s in rf.get("skills", [[]] * n_a)]
    shared = inst.max_tasks_per_robot if inst.max_tasks_per_robot is not None else n_t
    own = rf.get("max_tasks", [None] * n_a)
    caps = [min(shared, n_t if c is None else c) for c in own]
    return demand, capacity, needs, has, caps


def _fits(load: np.ndarray, cap: np.ndarray) -> bool:
    return bool(np.all(load <= cap + _SLACK * np.maximum(np.abs(load), np.abs(cap))))


def _feasible_owners(case: FleetCase) -> list[tuple[int, ...]]:
    """Every assignment of tasks to robots within each robot's cap, capacity and skills."""
    inst = case.instance
    demand, capacity, needs, has, caps = _limits(case)
    out = []
    for owner in itertools.product(range(inst.n_robots), repeat=inst.n_tasks):
        ok = True
        for i in range(inst.n_robots):
            mine = [t for t, o in enumerate(owner) if o == i]
            if (len(mine) > caps[i] or not all(needs[t] <= has[i] for t in mine)
                    or not _fits(demand[mine].sum(axis=0), capacity[i])):
                ok = False
                break
        if ok:
            out.append(owner)
    return out


def fleet_routing_optimum(case: FleetCase) -> float:
    """The least total route length over every feasible route set (``inf``: none)."""
    inst = case.instance
    paths = [_path_costs(inst, i) for i in range(inst.n_robots)]
    best = math.inf
    for owner in _feasible_owners(case):
        masks = [0] * inst.n_robots
        for t, i in enumerate(owner):
            masks[i] |= 1 << t
        best = min(best, sum(paths[i][m] for i, m in enumerate(masks)))
    return best


def fleet_assignment_optimum(case: FleetCase) -> float:
    """The least eqs. 3-5 objective (star distances) over every feasible assignment."""
    c = case.instance.robot_task
    return min((float(sum(c[i, t] for t, i in enumerate(owner)))
                for owner in _feasible_owners(case)), default=math.inf)


def fleet_cases() -> list[FleetCase]:
    """Tiny instances (5-7 tasks, 2-3 robots, open and closed) with each limit alone and all
    together, the robots' limits unequal so that the per-robot ones bind."""
    out: list[FleetCase] = []
    rng = np.random.default_rng(20261222)
    for k in range(12):
        n_t = int(rng.integers(5, 8))
        n_a = int(rng.integers(2, 4))
        closed = bool(k % 2)
        base = uniform(n_t, n_a, 300 + k, box=100.0, return_to_start=closed)
        demand = rng.integers(1, 4, size=n_t).tolist()
        total = sum(demand)
        capacity = [math.ceil(total / n_a) + int(rng.integers(0, 3)) for _ in range(n_a)]
        capacity[0] = max(capacity[0], max(demand))
        skills_t = [["a"] if rng.random() < 0.4 else [] for _ in range(n_t)]
        skills_r = [["a"]] + [["a"] if rng.random() < 0.3 else [] for _ in range(n_a - 1)]
        caps: list[int | None] = [math.ceil(n_t / n_a) + (i == n_a - 1) for i in range(n_a)]
        caps[int(rng.integers(0, n_a))] = None
        groups: dict[str, tuple[dict[str, Any], dict[str, Any]]] = {
            "loads": ({"demand": demand}, {"capacity": capacity}),
            "skills": ({"skills": skills_t}, {"skills": skills_r}),
            "max_tasks": ({}, {"max_tasks": caps}),
            "together": ({"demand": demand, "skills": skills_t},
                         {"capacity": [c + 1 for c in capacity], "skills": skills_r,
                          "max_tasks": caps}),
        }
        if k % 4 == 0:
            second = [(d * 7 + t) % 3 for t, d in enumerate(demand)]
            q2 = max(max(second), math.ceil(sum(second) / n_a))
            groups["vector loads"] = (
                {"demand": [[d, e] for d, e in zip(demand, second, strict=True)]},
                {"capacity": [[c + 2, q2 + i] for i, c in enumerate(capacity)]})
        name = ["loads", "skills", "max_tasks", "together"][k % 4]
        picks = [name] + (["vector loads"] if "vector loads" in groups else [])
        for g in picks:
            tf, rf = groups[g]
            inst = base.with_(name=f"{base.name}-{g.replace(' ', '-')}",
                              task_fields=tf or None, robot_fields=rf or None)
            out.append(FleetCase(inst.name, inst, tf, rf))
    return out


def optimum_by_the_check(inst: Instance) -> float:
    """The cheapest route set that :func:`mrta_opt.evaluate` calls feasible, by enumerating every
    assignment and every order (the check decides feasibility; no solver code)."""
    best = math.inf
    n_t, n_a = inst.n_tasks, inst.n_robots
    for owner in itertools.product(range(n_a), repeat=n_t):
        groups = [[t for t in range(n_t) if owner[t] == i] for i in range(n_a)]
        for orders in itertools.product(*(itertools.permutations(g) for g in groups)):
            ev = evaluate(inst, [list(o) for o in orders])
            if ev.feasible:
                best = min(best, ev.cost)
    return best
