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

from mrta_opt import lower_bound, solve, uniform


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


#: The parts, heaviest first; part ``k`` of ``n`` runs every ``n``-th from ``k``. The first two
#: are about the same work (compile times measured on a cold cache).
PARTS: tuple[Callable[[], None], ...] = (_ls_dense, _ls_lazy, _ga, _minmax, _auctions, _exact)


def part(k: int, n: int) -> None:
    """Run the warm-ups ``k, k + n, k + 2n, ...`` of :data:`PARTS`."""
    for warm in PARTS[k::n]:
        warm()


if __name__ == "__main__":
    part(int(sys.argv[1]), int(sys.argv[2]))
