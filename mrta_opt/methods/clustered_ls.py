"""Method ``clustered-ls``: the paper's decomposition for speed, then a repair across clusters.

The clustered GA (k-means, robots assigned to clusters, one route per cluster) is fast but
cannot move a task between clusters, and its clusters ignore where the robots start. This
method takes its route set (or the caller's warm start, when that is cheaper) and improves the
whole set at once with :func:`mrta_opt.blocks.localsearch.improve_routes`: granular inter- and
intra-route moves under the cap ``L_t``, then seeded ruin-and-recreate rounds. The default stop
is a round budget, so the same seed gives the same routes; ``time_limit`` only caps it.
"""

from __future__ import annotations

import time
from dataclasses import replace
from typing import Any

import numpy as np

from mrta_opt.blocks.localsearch import LSParams, improve_routes
from mrta_opt.core.errors import CheckFailedError, InputError
from mrta_opt.core.instance import Instance
from mrta_opt.core.result import Result
from mrta_opt.core.solution import Solution, evaluate
from mrta_opt.core.status import Status
from mrta_opt.methods.spec import MethodSpec, function_method

__all__ = ["SPEC", "START_METHODS", "solve_clustered_ls"]

#: Where the improvement can start: the paper's method (the default) or the greedy heuristic.
START_METHODS: tuple[str, ...] = ("clustered-ga", "nearest")


def _start(instance: Instance, start: str, seed: int, time_limit: float | None, n_jobs: int,
           ga_options: dict[str, Any]) -> Result:
    from mrta_opt.methods.registry import check_result

    if start == "clustered-ga":
        from mrta_opt.methods.clustered_ga import solve_clustered_ga

        res = solve_clustered_ga(instance, seed=seed, time_limit=time_limit, n_jobs=n_jobs,
                                 **ga_options)
    else:
        from mrta_opt.core.budget import Budget
        from mrta_opt.core.options import NoOptions
        from mrta_opt.methods.nearest import SPEC as NEAREST

        res = NEAREST.run(instance, Budget(seed=seed), NoOptions(), None)
    # the start's cost comes from the independent check, like every reported cost
    return check_result(instance, replace(res, method=start))


def solve_clustered_ls(
    instance: Instance,
    *,
    seed: int = 0,
    time_limit: float | None = None,
    n_jobs: int = 1,
    warm_start: Solution | None = None,
    start: str = "clustered-ga",
    ga_options: dict[str, Any] | None = None,
    **options: Any,
) -> Result:
    """Clustered GA, then local search and ruin-and-recreate over all routes together.

    Parameters
    ----------
    instance
        The problem.
    seed
        Seeds the clustered GA (as given) and the improvement (its own stream spawned from it).
    time_limit
        Seconds for the whole solve, a cap only: the start method gets half of it, and the
        improvement stops starting new rounds when it runs out. ``None`` runs the full round
        budget.
    n_jobs
        Passed to the clustered GA.
    warm_start
        A feasible route set; used as the start instead of the GA's when it is cheaper.
    start
        ``"clustered-ga"`` (default) or ``"nearest"``, the route set to improve.
    ga_options
        Options for :func:`mrta_opt.methods.clustered_ga.solve_clustered_ga`.
    **options
        :class:`~mrta_opt.blocks.localsearch.LSParams` fields (``ils_iterations``, ``n_neighbours``,
        ``moves``, ...).

    Returns
    -------
    Result
        Never costlier than the start; ``info`` holds ``clustered_ga_cost`` (or
        ``nearest_cost``), ``warm_start_cost``, ``descent_cost``, ``final_cost``,
        ``iterations`` and ``ls_history`` (``[rounds, best cost]`` pairs; ``history`` is the
        start method's own); ``stage_times`` the seconds of the start method's stages and of
        ``local_search``.

    Raises
    ------
    InputError
        On an unknown option or start.
    """
    t0 = time.perf_counter()
    unknown = sorted(set(options) - set(LSParams.field_names()))
    if unknown:
        raise InputError("option", f"{unknown} not understood by clustered-ls; expected some of "
                                   f"{['start', 'ga_options', *LSParams.field_names()]}")
    if start not in START_METHODS:
        raise InputError("start", f"is {start!r}; expected one of {list(START_METHODS)}")
    if "moves" in options and isinstance(options["moves"], list):
        options["moves"] = tuple(options["moves"])
    params = LSParams(**options)
    if ga_options is not None and not isinstance(ga_options, dict):
        raise InputError("ga_options", f"is {ga_options!r:.60}; expected a dict of clustered-ga "
                                       "options")
    ga_opts = dict(ga_options or {})
    deadline = None if time_limit is None else t0 + time_limit

    # the start gets half of a time limit at most, so the repair always has time left
    base = _start(instance, start, seed, None if time_limit is None else 0.5 * time_limit,
                  n_jobs, ga_opts)
    t_start = time.perf_counter() - t0
    assert base.solution is not None and base.cost is not None
    routes = base.solution.routes
    start_cost = base.cost
    info: dict[str, Any] = {"start": start, f"{start.replace('-', '_')}_cost": base.cost}
    if warm_start is not None:
        ev = evaluate(instance, warm_start)
        info["warm_start_cost"] = ev.cost
        if ev.feasible and ev.cost < start_cost:
            routes, start_cost = warm_start.routes, ev.cost
            info["started_from"] = "warm_start"
    info.setdefault("started_from", start)

    t1 = time.perf_counter()
    # a stream of its own: SeedSequence(seed).spawn(k)[i] would repeat cluster i's GA stream
    rng = np.random.default_rng(np.random.SeedSequence([seed, 1]))
    new_routes, stats = improve_routes(instance, routes, rng, params, deadline=deadline)
    t_ls = time.perf_counter() - t1
    solution = Solution(new_routes)
    ev = evaluate(instance, solution)
    if not ev.feasible:
        raise CheckFailedError(f"clustered-ls: the local search broke the routes: {ev.reason}")
    if ev.cost > start_cost:
        # the search's matrix and the check may disagree in the last bits; keep the start then
        solution, final = Solution(routes), start_cost
    else:
        final = ev.cost
    info.update(descent_cost=float(stats["descent_cost"]), final_cost=final,
                iterations=int(stats["iterations"]),
                ls_history=[[int(k), float(c)] for k, c in stats["trace"]],
                improvement=(start_cost - final) / start_cost if start_cost > 0 else 0.0)
    stage_times = {f"{start}/{k}": v for k, v in base.stage_times.items()}
    stage_times[start] = t_start
    stage_times["local_search"] = t_ls
    return Result("clustered-ls", Status.FEASIBLE, solution, runtime_s=time.perf_counter() - t0,
                  seed=seed, stage_times=stage_times, history=base.history, info=info)


SPEC: MethodSpec = function_method(
    "clustered-ls", solve_clustered_ls, summary="clustered-ga, then local search and "
    "ruin-and-recreate over all routes together")
