"""Method ``milp`` under ``objective: sum``: the routing optimum, by branch and cut.

- :mod:`.model` the formulation in HiGHS (two-index arcs, the cut families), its cuts and its
  root LP loop;
- :mod:`.start` the starting incumbent (the warm start, nearest routes, a local search);
- :mod:`.run` the run: the model's units, the root, the reduced-cost fixing, the engine;
- :mod:`.engine_highs` whole MIP rounds in HiGHS, the cuts added between them;
- :mod:`.engine_scip` SCIP's branch and cut (:mod:`mrta_opt.blocks.exact.scip`) from the root.

:func:`lower_bound` is the cheap certified bound of this formulation's LP at any size
(:mod:`mrta_opt.blocks.exact.bound`).
"""

from __future__ import annotations

import math
import time
from typing import Any

from mrta_opt.blocks.exact.options import MilpOptions
from mrta_opt.blocks.exact.routing.run import run_milp
from mrta_opt.core.instance import Instance

__all__ = ["MilpOptions", "lower_bound", "run_milp"]


def lower_bound(instance: Instance, *, time_limit: float | None = 10.0, threads: int = 1,
                loads: tuple[Any, Any] | None = None,
                routes: list[list[int]] | None = None) -> float:
    """A proven lower bound on the routing optimum, at any size: the LP relaxation of this
    formulation with its cut families, on a sparse arc set priced out over all arcs.

    See :func:`mrta_opt.blocks.exact.bound.certified_bound` (why the bound holds for the full
    arc set: the module docstring of :mod:`mrta_opt.blocks.exact.bound.pricing`); the benchmarks
    use it for a gap column when the MILP is not run (the compare harness takes the bound of
    its warm-started, time-limited MILP instead). Any travel costs: a metric or a matrix,
    asymmetric included. ``loads`` (demands and the largest capacity per dimension) add the
    loads to the rounded capacity cuts; ``routes`` (default: a heuristic's), whose arcs the
    first LP holds, must then keep them.
    """
    from mrta_opt.blocks.exact.bound import certified_bound

    if instance.n_tasks == 0:
        return 0.0
    deadline = None if time_limit is None else time.perf_counter() + time_limit
    lb = certified_bound(instance, deadline=deadline, threads=threads, loads=loads,
                         routes=routes).bound
    return float(lb) if math.isfinite(lb) else 0.0
