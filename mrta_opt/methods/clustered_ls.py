"""Method ``clustered-ls``: the paper's decomposition for speed, then a repair across clusters.

The clustered GA (k-means, robots assigned to clusters, one route per cluster) is fast but
cannot move a task between clusters, and its clusters ignore where the robots start. This
method takes its route set (or the caller's warm start, when that is cheaper) and improves the
whole set at once with :func:`mrta_opt.blocks.search.localsearch.improve_routes`: granular inter-
and intra-route moves under the cap ``L_t``, then seeded ruin-and-recreate rounds. Without a time
limit the stop is a round budget (1000 rounds unless ``ils_iterations`` says otherwise), so the
same seed gives the same routes. With ``time_limit`` and no ``ils_iterations`` it is anytime:
rounds run until the limit (the acceptance bar falling with the time used), so a longer limit
buys a better route set and the routes depend on the machine's speed; the clustered-ga start
then gets at most 15% of the limit (half under a round budget). With both, the rounds are
a budget again and ``time_limit`` only caps it.

Big instances (``regions``, by default one region per 20,000 tasks) are improved region by
region (:func:`mrta_opt.blocks.search.regions.improve_in_regions`: the robots grouped by where their
routes lie, each group's routes searched on its own, on ``n_jobs`` local processes or on an
``executor`` such as a Dask client, then one search over everything repairs the borders); the
regions and their streams follow from the seed, so the routes do not depend on the workers.

Under ``objective: makespan`` or ``sum+makespan`` the moves are priced on the longest route:
the min-sum result above (run on the instance with ``objective: sum``) and the balancing greedy
(:func:`~mrta_opt.blocks.search.constructive.balanced_greedy`), and the warm start when given,
are each improved by :func:`~mrta_opt.blocks.search.minmax.improve_minmax` (2-opt, relocate,
swap and tail exchange accepted lexicographically: the objective first, then the total
length, so moves on the other routes still count), then seeded ruin-and-recreate rounds
(:func:`~mrta_opt.blocks.search.minmax.iterated_minmax`) from the best of them: 100, or until the
time limit when one is given and no ``ils_iterations`` (anytime, as the min-sum search). With a
round budget, deterministic for a seed, like the min-sum search. Above
:data:`mrta_opt.blocks.search.lengths.DENSE_MAX_NODES` nodes the min-max search is granular (legs
computed when asked for, moves among each task's nearest tasks and starts), and only the
cheapest of the starts is descended.

Fleets (docs/METHODS.md, "Fleets in clustered-ls"): under ``objective: sum`` the search keeps
the loads, skills, per-robot caps and clocks (windows, service times, speeds, shifts;
:data:`HONOURS`; :mod:`mrta_opt.blocks.search.limits`). The start is computed without them and
repaired (:func:`~mrta_opt.blocks.search.limits.repair_routes`), or replaced by the repaired
plain ``nearest`` routes, or by ``nearest``'s fleet greedy, when the repair strands a task;
when all strand one, the status is ``no_solution``. Under the makespan objectives a fleet
field is refused, naming it; end points always are.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, fields, replace
from typing import Any

import numpy as np

from mrta_opt.blocks.decomposition.decompose import DECOMPOSITIONS
from mrta_opt.blocks.search.constructive import balanced_greedy
from mrta_opt.blocks.search.lengths import lazy_legs
from mrta_opt.blocks.search.limits import repair_routes
from mrta_opt.blocks.search.localsearch import (
    LSParams,
    improve_routes,
)
from mrta_opt.blocks.search.minmax import improve_minmax, iterated_minmax
from mrta_opt.blocks.search.regions import improve_in_regions
from mrta_opt.core.budget import Budget
from mrta_opt.core.errors import CheckFailedError, InputError
from mrta_opt.core.instance import Instance
from mrta_opt.core.options import Nested, Options, option, same_as
from mrta_opt.core.result import Info, Result
from mrta_opt.core.solution import Solution, evaluate
from mrta_opt.core.status import Status
from mrta_opt.core.validate import Choice, OrNone, Whole
from mrta_opt.methods.clustered_ga import EXECUTOR, ClusteredGAOptions
from mrta_opt.methods.clustered_ga import SPEC as CLUSTERED_GA
from mrta_opt.methods.spec import ALL_OBJECTIVES, MethodSpec

__all__ = ["ANYTIME_START_SHARE", "HONOURS", "REGION_TASKS", "SPEC", "START_METHODS",
           "START_SHARE", "ClusteredLSInfo", "ClusteredLSMinmaxInfo", "ClusteredLSNoStartInfo",
           "ClusteredLSOptions", "n_regions"]

#: Where the improvement can start: the paper's method (the default) or the greedy heuristic.
START_METHODS: tuple[str, ...] = ("clustered-ga", "nearest")


#: The fleet fields the min-sum search keeps (the spec's ``honours``): each move and
#: reinsertion checked against each robot's cap, loads and skills, and its clock (windows,
#: service times, speed, shift) (:mod:`mrta_opt.blocks.search.limits`); refused under the
#: makespan objectives. End points (``end``) are refused.
HONOURS = ("demand", "capacity", "service_time", "time_window", "skills", "max_tasks", "speed",
           "shift")


#: Tasks per region when ``regions`` is not given: one region (one search) below twice this
REGION_TASKS = 20_000
#: The start's share of a time limit at most: under a round budget, and when anytime (where the
#: rounds, not the GA, make the route set: at 1,000 and 5,000 tasks with 1-60 s the lower share
#: ended 0.1-0.8% cheaper, benchmarks/runs/bench_pyvrp/README.md)
START_SHARE = 0.5
ANYTIME_START_SHARE = 0.15
#: What ``ga_options`` accepts: clustered-ga's options, or a mapping of them (so a misspelt one
#: is refused before any solving).
GA_OPTIONS = OrNone(Nested(ClusteredGAOptions, "clustered-ga"))


@dataclass(frozen=True)
class ClusteredLSOptions(Options):
    """Options of ``clustered-ls``: where to start, and the
    :class:`~mrta_opt.blocks.search.localsearch.LSParams` of the improvement (same names and
    defaults)."""

    start: str = option("clustered-ga", Choice(START_METHODS), "the route set to improve")
    # option() returns a dataclasses.field, whatever ruff infers from the annotation
    ga_options: ClusteredGAOptions | None = option(
        None, GA_OPTIONS, "options of the clustered-ga start")
    decomposition: str = option("kmeans", Choice(DECOMPOSITIONS),
                                "the clustered-ga start's decomposition (when not kmeans, "
                                "it replaces ga_options')")
    # the improvement's settings, under LSParams' names, defaults and checks
    n_neighbours: int = same_as(LSParams, "n_neighbours")
    n_start_neighbours: int = same_as(LSParams, "n_start_neighbours")
    max_segment: int = same_as(LSParams, "max_segment")
    ils_iterations: int | None = same_as(LSParams, "ils_iterations")
    ruin_min: int = same_as(LSParams, "ruin_min")
    ruin_max: int = same_as(LSParams, "ruin_max")
    accept_threshold: float | None = same_as(LSParams, "accept_threshold")
    merge_share: float = same_as(LSParams, "merge_share")
    moves: tuple[str, ...] = same_as(LSParams, "moves")
    regions: int | None = option(
        None, OrNone(Whole(1)), f"regions searched apart, then repaired together (none: one "
                                f"per {REGION_TASKS:,} tasks)")
    executor: Any = option(None, EXECUTOR, "run the regions and the clustered-ga start's GAs "
                                           "on this executor (concurrent.futures, dask)")

    def check_together(self) -> None:
        self.ls_params()  # LSParams' own rules across its fields (ruin_max >= ruin_min)

    def ls_params(self) -> LSParams:
        """The improvement's settings."""
        return LSParams(**{f.name: getattr(self, f.name) for f in fields(LSParams)})


def _ga_options(opts: ClusteredLSOptions) -> ClusteredGAOptions | None:
    """The clustered-ga start's options, with the shared ``decomposition`` and ``executor``
    forwarded (unless ``ga_options`` names its own)."""
    ga = opts.ga_options
    if opts.decomposition != "kmeans":
        ga = replace(ga or ClusteredGAOptions(), decomposition=opts.decomposition)
    if opts.executor is not None and (ga is None or ga.executor is None):
        ga = replace(ga or ClusteredGAOptions(), executor=opts.executor)
    return ga


def n_regions(instance: Instance, opts: ClusteredLSOptions) -> int:
    """How many regions the search is split into: ``regions``, else one per
    :data:`REGION_TASKS` tasks (rounded down, at least one); one without coordinates."""
    if not instance.has_coordinates:
        return 1
    if opts.regions is not None:
        return min(opts.regions, instance.n_robots)
    return max(1, instance.n_tasks // REGION_TASKS)


@dataclass(frozen=True)
class ClusteredLSInfo(Info):
    """The facts of ``clustered-ls`` under ``objective: sum`` (``Result.info``).

    Attributes
    ----------
    start
        The start method (one of :data:`START_METHODS`).
    clustered_ga_cost, nearest_cost
        The start's checked cost, under its name (the other ``None``).
    warm_start_cost
        The warm start's cost, or ``None`` without one.
    started_from
        What the search improved: the start method, or ``"warm_start"`` when that was cheaper.
    regions, region_sizes, region_rounds
        With more than one region: their number, tasks and rounds each ran; else ``None``.
    descent_cost, final_cost
        The cost after the first descent, and at the end.
    iterations
        Ruin-and-recreate rounds run (over every region and the repair).
    anytime
        Whether the rounds ran to the deadline (:attr:`Result.stop_reason` ``"time_limit"``).
    legs
        How leg lengths were held: ``dense`` or ``lazy``.
    ls_history
        ``[rounds, best cost]`` pairs (``Result.history`` is the start method's own).
    improvement
        ``(start cost - final cost) / start cost``.
    start_repair
        On a fleet instance: ``"kept"`` (the start kept every cap, load, skill and clock),
        ``"repaired"`` (:func:`~mrta_opt.blocks.search.limits.repair_routes` made it, or the
        plain ``nearest`` routes, keep them) or ``"nearest"`` (both repairs failed;
        ``nearest``'s fleet routes, which keep them, were improved instead); ``None`` without
        fleet fields.
    """

    start: str
    clustered_ga_cost: float | None
    nearest_cost: float | None
    warm_start_cost: float | None
    started_from: str
    descent_cost: float
    final_cost: float
    iterations: int
    anytime: bool
    legs: str
    ls_history: list[list[float]]
    improvement: float
    regions: int | None = None
    region_sizes: list[int] | None = None
    region_rounds: list[int] | None = None
    start_repair: str | None = None


@dataclass(frozen=True)
class ClusteredLSNoStartInfo(Info):
    """The facts of ``clustered-ls`` when it found no route set that keeps the fleet's limits
    (status ``no_solution``).

    Attributes
    ----------
    start
        The start method.
    note
        What failed.
    """

    start: str
    note: str


@dataclass(frozen=True)
class ClusteredLSMinmaxInfo(Info):
    """The facts of ``clustered-ls`` under the makespan objectives (``Result.info``).

    Attributes
    ----------
    objective
        The instance's objective.
    clustered_ls_sum_cost, balanced_greedy_cost, warm_start_cost
        Each start's cost under the objective (the warm start's ``None`` without one).
    clustered_ls_sum_minmax_cost, balanced_greedy_minmax_cost, warm_start_minmax_cost
        Each start's cost after the min-max descent; ``None`` for a start not descended (above
        the dense size only the cheapest is).
    final_cost, started_from
        The result's cost, and the start it came from (``+ruin_recreate`` when the rounds
        improved it).
    minmax_rounds, minmax_anytime
        Ruin-and-recreate rounds run, and whether they ran to the deadline.
    """

    objective: str
    clustered_ls_sum_cost: float
    balanced_greedy_cost: float
    warm_start_cost: float | None
    clustered_ls_sum_minmax_cost: float | None
    balanced_greedy_minmax_cost: float | None
    warm_start_minmax_cost: float | None
    final_cost: float
    started_from: str
    minmax_rounds: int
    minmax_anytime: bool


def _start(instance: Instance, start: str, budget: Budget,
           ga_options: ClusteredGAOptions | None, *, plain: bool = True) -> Result:
    """The start method's checked result within ``budget`` (the start's share); with
    ``plain``, on the instance without its fleet fields (clustered-ga knows none of them: the
    repair of :func:`_fleet_start` makes its routes keep the fleet's limits)."""
    from mrta_opt.methods.registry import check_result

    if plain and instance.fields_used:
        instance = instance.with_(task_fields=None, robot_fields=None)
    if start == "clustered-ga":
        res = CLUSTERED_GA.run(instance, budget, ga_options or ClusteredGAOptions(), None)
    else:
        from mrta_opt.core.options import NoOptions
        from mrta_opt.methods.nearest import SPEC as NEAREST

        res = NEAREST.run(instance, budget, NoOptions(), None)
    # the start's cost comes from the independent check, like every reported cost
    return check_result(instance, replace(res, method=start))


def _run(instance: Instance, budget: Budget, opts: ClusteredLSOptions,
         warm_start: Solution | None) -> Result:
    """``SPEC.run``: the start, then the search over all routes together.

    With ``budget.time_limit`` the improvement runs rounds until the deadline (anytime) when
    ``ils_iterations`` is not given, the start then getting :data:`ANYTIME_START_SHARE` of the
    time at most, or stops its round budget short when it is, the start getting
    :data:`START_SHARE` at most. A warm start replaces the start's routes when it is cheaper.
    The result is never costlier than the start; ``info`` holds ``clustered_ga_cost`` (or
    ``nearest_cost``), ``warm_start_cost``, ``descent_cost``, ``final_cost``, ``iterations``
    (rounds run), ``anytime`` (whether they ran to the deadline), ``legs`` (``dense`` or
    ``lazy``) and ``ls_history`` (``[rounds, best cost]`` pairs; ``history`` is the start
    method's own); ``stage_times`` the seconds of the start method's stages and of
    ``local_search``.
    """
    if instance.objective != "sum":
        if instance.fields_used:
            first = instance.fields_used[0]
            raise InputError(first, f"is given, but clustered-ls honours it only under "
                                    f"objective 'sum' (the min-max search keeps no fleet "
                                    f"field), not {instance.objective!r}")
        return _run_minmax(instance, budget, opts, warm_start)
    return _run_sum(instance, budget, opts, warm_start)


#: Ruin-and-recreate rounds of the min-max search (a round budget: the same seed, the same routes)
MINMAX_ROUNDS = 100


def _run_minmax(instance: Instance, budget: Budget, opts: ClusteredLSOptions,
                warm_start: Solution | None) -> Result:
    """The makespan objectives: the min-sum search's routes, the balancing greedy's and the
    warm start, each improved by the min-max descent; the best by the objective."""
    t0 = time.perf_counter()
    limit, deadline = budget.time_limit, budget.deadline
    # the min-sum search gets half of a time limit, the min-max descents the rest
    base = _run_sum(instance.with_(objective="sum", makespan_weight=1.0), budget.share(0.5),
                    opts, None)
    assert base.solution is not None
    starts: list[tuple[str, list[list[int]]]] = [
        ("clustered_ls_sum", [list(r) for r in base.solution.routes]),
        ("balanced_greedy", balanced_greedy(instance))]
    if warm_start is not None:
        starts.append(("warm_start", [list(r) for r in warm_start.routes]))
    start_costs: dict[str, float] = {}
    minmax_costs: dict[str, float] = {}
    best: tuple[float, str, list[list[int]]] | None = None
    t1 = time.perf_counter()
    for name, routes in starts:
        start_costs[name] = evaluate(instance, routes).cost
    if lazy_legs(instance):
        # above lengths.DENSE_MAX_NODES nodes only the cheapest start is descended: a descent
        # scans every route, and the granular search's time goes to the rounds instead
        starts = [min(starts, key=lambda s: start_costs[s[0]])]
    for name, routes in starts:
        improved = improve_minmax(instance, routes, deadline=deadline)
        ev = evaluate(instance, improved)
        if not ev.feasible:
            raise CheckFailedError(f"clustered-ls: the min-max search broke the routes: "
                                   f"{ev.reason}")
        if ev.cost > start_costs[name]:
            improved, cost = routes, start_costs[name]  # rounding: keep the start then
        else:
            cost = ev.cost
        minmax_costs[name] = cost
        if best is None or cost < best[0]:
            best = (cost, name, improved)
    assert best is not None
    # then ruin and recreate from the best of them, seeded: the descent alone stalled about 10%
    # above the proven optimum on Table 1 case 1 (benchmarks/runs/bench_makespan/README.md)
    rng = np.random.default_rng(np.random.SeedSequence([budget.seed, 2]))
    # a round budget, unless a time limit is given and no round budget (anytime, as the
    # min-sum search): then rounds until the limit (mTSPLib's eil76 m=2 is 4.7% above its
    # optimum after 100 rounds, 1.5% after 1000; benchmarks/bench_mtsplib.py)
    anytime = limit is not None and opts.ils_iterations is None
    ran: dict[str, int] = {}
    routes = iterated_minmax(instance, best[2], rng, deadline=deadline, stats=ran,
                             rounds=sys.maxsize if anytime else MINMAX_ROUNDS)
    cost = evaluate(instance, routes).cost
    if cost < best[0]:
        best = (cost, f"{best[1]}+ruin_recreate", routes)
    info = ClusteredLSMinmaxInfo(
        objective=instance.objective,
        clustered_ls_sum_cost=start_costs["clustered_ls_sum"],
        balanced_greedy_cost=start_costs["balanced_greedy"],
        warm_start_cost=start_costs.get("warm_start"),
        clustered_ls_sum_minmax_cost=minmax_costs.get("clustered_ls_sum"),
        balanced_greedy_minmax_cost=minmax_costs.get("balanced_greedy"),
        warm_start_minmax_cost=minmax_costs.get("warm_start"),
        final_cost=best[0], started_from=best[1], minmax_rounds=ran["rounds"],
        minmax_anytime=anytime)
    stage_times = {f"sum/{k}": v for k, v in base.stage_times.items()}
    stage_times["minmax_search"] = time.perf_counter() - t1
    return Result("clustered-ls", Status.FEASIBLE, Solution(best[2]),
                  runtime_s=time.perf_counter() - t0, seed=budget.seed, stage_times=stage_times,
                  history=base.history, info=info,
                  stop_reason="time_limit" if anytime else None)


def _run_sum(instance: Instance, budget: Budget, opts: ClusteredLSOptions,
             warm_start: Solution | None) -> Result:
    """The min-sum search (the paper's objective), as it always was."""
    t0 = time.perf_counter()
    seed, n_jobs, deadline = budget.seed, budget.n_jobs, budget.deadline
    start, params = opts.start, opts.ls_params()

    # the start gets a share of a time limit at most, so the repair always has time left
    anytime = params.ils_iterations is None and budget.time_limit is not None
    start_budget = budget.share(ANYTIME_START_SHARE if anytime else START_SHARE)
    base = _start(instance, start, start_budget, _ga_options(opts))
    assert base.solution is not None and base.cost is not None
    routes: list[list[int]] | tuple[tuple[int, ...], ...] = base.solution.routes
    start_cost = base.cost
    repair = None
    if instance.fields_used:
        found = _fleet_start(instance, routes, start_budget)
        if found is None:
            return Result("clustered-ls", Status.NO_SOLUTION, runtime_s=time.perf_counter() - t0,
                          seed=seed, info=ClusteredLSNoStartInfo(
                              start=start, note="the start's repair and nearest's greedy both "
                                                "stranded a task: no route set that keeps the "
                                                "caps, loads, skills and clocks was found"))
        routes, repair = found
        start_cost = evaluate(instance, routes).cost
        base = replace(base, cost=start_cost)
    t_start = time.perf_counter() - t0
    warm_cost, started_from = None, start
    if warm_start is not None:
        ev = evaluate(instance, warm_start)
        warm_cost = ev.cost
        if ev.feasible and ev.cost < start_cost:
            routes, start_cost = warm_start.routes, ev.cost
            started_from = "warm_start"

    t1 = time.perf_counter()
    k = n_regions(instance, opts)
    if k > 1:
        new_routes, by_region = improve_in_regions(instance, routes, seed, params, k,
                                                   n_jobs=n_jobs, executor=opts.executor,
                                                   deadline=deadline)
        stats = dict(by_region["repair"])
        stats["iterations"] = int(stats["iterations"]) + sum(by_region["region_rounds"])
        regions: dict[str, Any] = {k: by_region[k]
                                   for k in ("regions", "region_sizes", "region_rounds")}
    else:
        # a stream of its own: SeedSequence(seed).spawn(k)[i] would repeat cluster i's GA
        # stream
        rng = np.random.default_rng(np.random.SeedSequence([seed, 1]))
        new_routes, stats = improve_routes(instance, routes, rng, params, deadline=deadline)
        regions = {}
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
    info = ClusteredLSInfo(
        start=start,
        clustered_ga_cost=base.cost if start == "clustered-ga" else None,
        nearest_cost=base.cost if start == "nearest" else None,
        warm_start_cost=warm_cost, started_from=started_from, **regions,
        descent_cost=float(stats["descent_cost"]), final_cost=final,
        iterations=int(stats["iterations"]), anytime=bool(stats["anytime"]),
        legs=str(stats["legs"]),
        ls_history=[[int(k), float(c)] for k, c in stats["trace"]],
        improvement=(start_cost - final) / start_cost if start_cost > 0 else 0.0,
        start_repair=repair)
    stage_times = {f"{start}/{k}": v for k, v in base.stage_times.items()}
    stage_times[start] = t_start
    stage_times["local_search"] = t_ls
    return Result("clustered-ls", Status.FEASIBLE, solution, runtime_s=time.perf_counter() - t0,
                  seed=seed, stage_times=stage_times, history=base.history, info=info,
                  stop_reason="time_limit" if info.anytime else None)


def _fleet_start(instance: Instance, routes: list[list[int]] | tuple[tuple[int, ...], ...],
                 budget: Budget) -> tuple[list[list[int]], str] | None:
    """The start's routes made to keep the fleet's caps, loads, skills and clocks, and how
    (:attr:`ClusteredLSInfo.start_repair`): repaired, or else the plain ``nearest`` routes
    repaired, or else ``nearest``'s fleet greedy; ``None`` when that strands a task too."""
    fixed = repair_routes(instance, routes)
    if fixed is None:
        # the plain greedy's routes are another start to repair
        plain = _start(instance, "nearest", budget, None)
        assert plain.solution is not None
        fixed = repair_routes(instance, plain.solution.routes)
    if fixed is not None:
        ev = evaluate(instance, fixed)
        if not ev.feasible:
            raise CheckFailedError(f"clustered-ls: the start's repair broke the routes: "
                                   f"{ev.reason}")
        kept = [list(r) for r in routes] == fixed
        return fixed, "kept" if kept else "repaired"
    near = _start(instance, "nearest", budget, None, plain=False)
    if near.solution is None:
        return None
    return [list(r) for r in near.solution.routes], "nearest"


# no default time limit: a round budget ends the search, so a seed fixes the routes (a time
# limit without ils_iterations makes the search anytime)
SPEC: MethodSpec = MethodSpec(
    "clustered-ls", _run, options=ClusteredLSOptions, takes_warm_start=True,
    default_time_limit=None, reproducible=True, objectives=ALL_OBJECTIVES,
    preload=("sklearn.cluster",), honours=HONOURS,
    summary="clustered-ga, then local search and ruin-and-recreate over all routes together; "
            "under a makespan objective, moves priced on the longest route")
