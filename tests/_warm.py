"""Compile the numba kernels into numba's on-disk cache before the test workers start.

On a clean clone the cache is empty, and each of ``pytest -n 2``'s workers would compile the
same kernels (about 90 s of compiling in each worker, measured; benchmarks/runs/tests/). The
session hook in tests/conftest.py runs :func:`part` in as many processes as there are workers,
each compiling a share of the kernels by solving small instances, so every kernel is compiled
once and the workers load it from the cache. A kernel no part reaches is compiled by the first
test that needs it, as before: this saves time, it changes no result.

``python tests/_warm.py K N`` runs part ``K`` of ``N``.
"""

from __future__ import annotations

import sys
from collections.abc import Callable

import numpy as np

from mrta_opt import Instance, lower_bound, solve, uniform


def _ls_dense() -> None:
    for closed in (False, True):
        solve(uniform(30, 3, seed=1, return_to_start=closed), "clustered-ls", seed=0,
              ils_iterations=20)


def _ls_lazy() -> None:
    from mrta_opt.blocks.search.localsearch import LSParams, improve_routes
    from mrta_opt.methods.nearest import nearest_routes

    inst = uniform(30, 3, seed=1)
    improve_routes(inst, nearest_routes(inst), np.random.default_rng(0),
                   LSParams(ils_iterations=20), legs="lazy")


def _ls_fleet(task_fields: dict[str, list[object]]) -> None:
    inst = uniform(12, 3, seed=1)
    solve(Instance(inst.robots, inst.tasks, task_fields=task_fields,
                   robot_fields={"capacity": [6, 6, 6]}), "clustered-ls", seed=0,
          ils_iterations=20)


def _ls_loads() -> None:
    _ls_fleet({"demand": [1] * 12})


def _ls_clock() -> None:
    _ls_fleet({"demand": [1] * 12, "service_time": [1.0] * 12,
               "time_window": [[0, 5000]] * 12})


def _minmax() -> None:
    for objective in ("makespan", "sum+makespan"):
        solve(uniform(30, 3, seed=1, objective=objective), "clustered-ls", seed=0,
              ils_iterations=20)


def _ga() -> None:
    for objective in ("sum", "makespan"):
        inst = uniform(20, 3, seed=1, objective=objective)
        solve(inst, "ga", seed=0, max_iterations=5)
        solve(inst, "clustered-ga", seed=0, max_iterations=5)


def _auctions() -> None:
    for objective in ("sum", "makespan"):
        inst = uniform(20, 3, seed=1, objective=objective)
        for method in ("ssi", "psi", "cbba", "hungarian"):
            solve(inst, method, seed=0)


def _exact() -> None:
    inst = uniform(12, 3, seed=1)
    solve(inst, "milp", seed=0, time_limit=5)
    solve(inst, "milp", seed=0, time_limit=5, engine="bcp")
    lower_bound(uniform(40, 4, seed=1))


#: The warm-ups with the seconds each compiles on a cold cache (measured, one process, load 2;
#: benchmarks/runs/tests/README.md), for the split into parts.
PARTS: tuple[tuple[float, Callable[[], None]], ...] = (
    (47, _ls_clock), (34, _ls_dense), (19, _ls_lazy), (12, _auctions), (11, _ga),
    (7, _ls_loads), (5, _minmax), (4, _exact))


def part(k: int, n: int) -> None:
    """Run the warm-ups of part ``k`` of ``n``: the longest first, each to the part with the
    least work so far, so the parts take about as long as each other."""
    work = [0.0] * n
    for seconds, warm in sorted(PARTS, key=lambda p: -p[0]):
        least = work.index(min(work))
        work[least] += seconds
        if least == k:
            warm()


if __name__ == "__main__":
    part(int(sys.argv[1]), int(sys.argv[2]))
