"""Method ``nearest``: the greedy nearest-neighbour construction, cap respected.

Deterministic, so the seed is unused; it takes no options and no warm start, and needs no time
limit (it is one pass).
"""

from __future__ import annotations

import time

from mrta_opt.blocks.constructive import nearest_routes
from mrta_opt.core.budget import Budget
from mrta_opt.core.instance import Instance
from mrta_opt.core.options import NoOptions
from mrta_opt.core.result import Result
from mrta_opt.core.solution import Solution
from mrta_opt.core.status import Status
from mrta_opt.methods.spec import MethodSpec

__all__ = ["SPEC"]


def run(instance: Instance, budget: Budget, options: NoOptions,
        warm_start: Solution | None) -> Result:
    """:func:`~mrta_opt.blocks.constructive.nearest_routes`, as a result."""
    t0 = time.perf_counter()
    routes = nearest_routes(instance)
    return Result("nearest", Status.FEASIBLE, Solution(routes),
                  runtime_s=time.perf_counter() - t0, seed=budget.seed)


SPEC = MethodSpec("nearest", run, takes_warm_start=False,
                  summary="greedy nearest-neighbour routes (one pass, deterministic)")
