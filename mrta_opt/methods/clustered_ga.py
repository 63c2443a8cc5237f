"""The paper's method: cluster the tasks, assign robots to clusters, then a GA per cluster.

Three stages, timed as in the paper's Table 2:

1. ``clustering``: :func:`mrta_opt.blocks.decomposition.cluster.partition` splits the tasks
   into ``N_a`` clusters, none larger than ``L_t``;
2. ``assigning``: :func:`mrta_opt.blocks.decomposition.assign.assign_robots` gives each robot
   one cluster (distance to the cluster's nearest task, linear sum assignment);
3. ``algorithm``: :func:`mrta_opt.blocks.ga.clustered.solve_route` orders each robot's tasks, the
   clusters independently and, when worth it, in parallel
   (:func:`mrta_opt.blocks.ga.stage.run_stage`).

This module holds the method's options, the stopping criterion built from them, the split of
the :class:`~mrta_opt.core.budget.Budget` between the decompositions' stages
(:meth:`~mrta_opt.core.budget.Budget.share`) and the result; the stages themselves are the
building blocks named here.

Travel costs: each cluster's GA prices its route from a local ``(m+1, m+1)`` matrix over the
robot's start and the cluster's tasks, built in the worker from the coordinates for a metric
(straight lines by default, today's arithmetic bit for bit) or cut from a ``travel_costs``
matrix for the cluster alone (:func:`mrta_opt.blocks.ga.clustered.local_costs`): never an
``N x N`` array. An instance without coordinates is clustered on its matrix (the
decomposition's k-medoids, :mod:`mrta_opt.blocks.decomposition.decompose`).

Objectives: under ``makespan`` and ``sum+makespan`` a fourth stage, ``balancing``, moves
boundary tasks off the robot whose route is estimated longest
(:func:`mrta_opt.blocks.decomposition.balance.balance`: nearest-neighbour estimates, one task at
a time while the estimated objective falls) before the GAs; each cluster's GA still minimises its
one route's length, which for one robot is the same as its makespan. Then, without a time limit,
up to :data:`~mrta_opt.blocks.ga.stage.REBALANCE_ROUNDS` rounds of the same moves on the GAs' own
routes re-run the GA of each cluster a round changed, from its maintained tour (the longest route
never grows). The ``balance`` option turns the stage on or off whatever the objective (default:
on for the makespan objectives only).

Fleet fields (docs/PROBLEM.md, "Fleets"): the per-robot caps, capacities and skills are kept in
the assignment (:func:`fit_limits`: a decomposition that breaks one is moved, as little as the
limits ask, by the assignment within them); each GA orders one robot's tasks, which changes no
load. The clock fields and end points are refused, and the fleet fields under balancing.

Stages 1 and 2 are the building block :func:`mrta_opt.blocks.decomposition.decompose.decompose`
(re-exported here), shared with ``clustered-mmp``. With ``decomposition="best"`` clustered-ga does
not take the decomposition's estimate-based choice: it decomposes with each of
:data:`~mrta_opt.blocks.decomposition.decompose.BEST_OF` (``kmeans`` and ``robots``, each exactly as
when named alone), runs everything after the decomposition (balancing, the GAs, the rebalancing
rounds) on each, and keeps the routes that :func:`~mrta_opt.core.solution.evaluate` finds cheaper
under the instance's objective, ties to ``kmeans``: so for a seed and a deterministic budget
its routes are ``kmeans``' or ``robots``', never worse than ``kmeans``', at about twice the
GA time.

Each cluster's GA draws from its own stream, ``SeedSequence(seed).spawn(N_a)[cluster]``, so the
result is the same whatever the number of workers and whatever order they finish in, as long as
no wall-clock limit (``time_limit``) cuts a GA short.
"""

from __future__ import annotations

import time
from collections import Counter
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from mrta_opt.blocks.decomposition.decompose import (
    BEST_OF,
    DECOMPOSITIONS,
    Decomposition,
    decompose,
)
from mrta_opt.blocks.exact.assignment import assign_within_limits
from mrta_opt.blocks.ga.clustered import GAParams, as_params
from mrta_opt.blocks.ga.stage import Stage, run_stage, sum_history
from mrta_opt.blocks.ga.termination import (
    Criterion,
    MaxIterations,
    MultipleCriteria,
    NoImprovement,
    default_rule,
    stop_reason,
)
from mrta_opt.core.budget import Budget
from mrta_opt.core.feasibility import refuse_fields
from mrta_opt.core.instance import Instance
from mrta_opt.core.options import Nested, Options, option
from mrta_opt.core.result import Info, Result
from mrta_opt.core.solution import Solution, evaluate
from mrta_opt.core.status import Status
from mrta_opt.core.validate import Anything, Choice, Flag, OrNone, Whole
from mrta_opt.core.workers import executor_workers, n_workers
from mrta_opt.methods.spec import ALL_OBJECTIVES, MethodSpec

__all__ = ["CRITERION", "EXECUTOR", "PARALLEL_MIN_TASKS", "PARAMS", "SPEC", "ClusteredGAInfo",
           "ClusteredGAOptions", "Decomposition", "decompose"]

#: Below this many tasks the GA stage runs in-process even when workers are allowed: starting or
#: feeding a process pool costs more than the GAs themselves (case 5, 200 tasks, takes ~0.1 s).
PARALLEL_MIN_TASKS = 1000


def _is_executor(value: Any) -> bool:
    return callable(getattr(value, "submit", None))


#: What ``params``, ``stop`` and ``executor`` accept (a lower level uses them as they are).
PARAMS = OrNone(Nested(GAParams, "params"))
CRITERION = OrNone(Anything("a stopping criterion", callable))
EXECUTOR = OrNone(Anything("an object with submit()", _is_executor))


@dataclass(frozen=True)
class ClusteredGAOptions(Options):
    """Options of ``clustered-ga``."""

    # option() returns a dataclasses.field, whatever ruff infers from the annotation
    params: GAParams | None = option(
        None, PARAMS, "the GA's parameters (None: GAParams' defaults)")
    n_init: int = option(10, Whole(1), "k-means restarts")
    decomposition: str = option("kmeans", Choice(DECOMPOSITIONS),
                                "how tasks are split among the robots (kmeans: the paper's; "
                                "best: the whole method on kmeans and on robots, keeping the "
                                "cheaper routes, ties to kmeans; about twice the GA time)")
    stop: Criterion | None = option(
        None, CRITERION, "a criterion replacing the fitted polynomial rule")
    max_iterations: int | None = option(None, OrNone(Whole(1)),
                                        "also stop each GA after this many generations")
    no_improvement: int | None = option(None, OrNone(Whole(1)),
                                        "also stop after this many generations without gain")
    parallel_min_tasks: int = option(PARALLEL_MIN_TASKS, Whole(0),
                                     "fewer tasks run in-process, whatever n_jobs says")
    executor: Any = option(
        None, EXECUTOR, "run the GA stage on this executor (concurrent.futures, dask)")
    balance: bool | None = option(
        None, OrNone(Flag()), "balance the clusters for workload before the GAs, as the "
        "objective asks (None: under the makespan objectives; under sum no task moves)")


@dataclass(frozen=True)
class ClusteredGAInfo(Info):
    """The ``clustered-ga`` method's own facts (``Result.info``), those of the kept run.

    Attributes
    ----------
    n_clusters, nonempty_clusters, max_cluster_size, min_cluster_size
        Clusters (one per robot), those with tasks, and their sizes.
    ga_iterations_total, ga_iterations_max
        Generations over every cluster's GA, and the most any one ran.
    nfe
        Fitness evaluations over every cluster, rebalancing rounds included.
    backend
        Where the GAs ran (``serial``, ``loky`` or the executor's class name).
    termination
        Where the stopping rule came from.
    stopped_by_time
        Whether a deadline stopped any cluster's GA (either decomposition's).
    population
        The GA's population.
    balanced
        Whether the balancing stage ran.
    decomposition
        The decomposition of these routes (under ``decomposition="best"``, the kept one).
    balance_moves, balance_rounds, balance_estimate_before, balance_estimate_after
        Balancing's moves over every round, its rounds on the GAs' routes, and its first
        estimated objective before and after; ``None`` unbalanced.
    decomposition_costs, decomposition_seconds
        Under ``decomposition="best"``: each run's evaluated cost and seconds (clustering to
        GAs), by decomposition; else ``None``.
    kept_warm_start
        With a warm start, whether it was cheaper and kept; else ``None``.
    """

    n_clusters: int
    nonempty_clusters: int
    max_cluster_size: int
    min_cluster_size: int
    ga_iterations_total: int
    ga_iterations_max: int
    nfe: int
    backend: str
    termination: str
    stopped_by_time: bool
    population: int
    balanced: bool
    decomposition: str
    balance_moves: int | None = None
    balance_rounds: int | None = None
    balance_estimate_before: float | None = None
    balance_estimate_after: float | None = None
    decomposition_costs: dict[str, float] | None = None
    decomposition_seconds: dict[str, float] | None = None
    kept_warm_start: bool | None = None


def fit_limits(instance: Instance, dec: Decomposition, *, seed: int,
               deadline: float | None) -> Decomposition | None:
    """The decomposition within the fleet's per-robot caps, capacities and skills.

    A decomposition that keeps them is returned as it is. Otherwise each task goes to a
    robot by the assignment of least cost within the limits
    (:func:`~mrta_opt.blocks.exact.assignment.assign_within_limits`), a task's cost for a
    robot being 0 in its own cluster and else its distance to the nearest node of the robot's
    cluster (its start or a task): the clusters move only as far as the limits ask.
    ``None`` when no assignment within the limits is found (the model has none, or HiGHS
    found none by the deadline).
    """
    n_a = instance.n_robots
    routes = [t.tolist() for t in dec.tasks_of_robot]
    if evaluate(instance, Solution(routes)).feasible:
        return dec
    t0 = time.perf_counter()
    cost = np.empty((n_a, instance.n_tasks))
    tt = np.asarray(instance.task_task)
    for i, ts in enumerate(dec.tasks_of_robot):
        near = np.asarray(instance.robot_task[i], dtype=np.float64)
        if len(ts):
            near = np.minimum(near, tt[ts].min(axis=0))
            near[ts] = 0.0
        cost[i] = near
    owner = assign_within_limits(instance, cost, deadline=deadline, seed=seed)
    if owner is None:
        return None
    used = {int(c) for c in dec.cluster_of_robot if c >= 0}
    free = iter(c for c in range(n_a) if c not in used)
    clusters = np.array([c if c >= 0 else next(free) for c in dec.cluster_of_robot.tolist()],
                        dtype=np.int64)
    tasks = tuple(np.flatnonzero(owner == i).astype(np.int64) for i in range(n_a))
    return replace(dec, labels=clusters[owner], cluster_of_robot=clusters, tasks_of_robot=tasks,
                   assigning_s=dec.assigning_s + time.perf_counter() - t0)


def _stop_reason(stopped_by: list[str]) -> str | None:
    """What stopped the clusters' GAs, as one reason: a stop request or a deadline if either
    stopped any, else the reason most of them stopped for (``None``: every cluster trivial)."""
    reasons = [r for r in map(stop_reason, stopped_by) if r is not None]
    for first in ("interrupted", "time_limit"):
        if first in reasons:
            return first
    return Counter(reasons).most_common(1)[0][0] if reasons else None


def _run(instance: Instance, budget: Budget, opts: ClusteredGAOptions,
         warm_start: Solution | None) -> Result:
    """``SPEC.run``: the decomposition(s), then :func:`~mrta_opt.blocks.ga.stage.run_stage` on
    each within its share of the budget, the cheaper routes kept, the result.

    With ``budget.time_limit`` the GA stage shares what clustering and assigning leave (each
    cluster gets its share of the workers' time). Under ``decomposition="best"`` both
    decompositions are made first, then the ``kmeans`` stage gets half of what is left and the
    ``robots`` stage the rest. A warm start orders each cluster's tasks in the order it visits
    them. ``stage_times`` has ``clustering``, ``assigning`` and ``algorithm`` (and
    ``balancing`` when balanced); ``history`` the summed ``(nfe, best_cost)`` over the
    clusters, generation by generation. Under ``decomposition="best"`` each stage time is the
    sum over both decompositions' runs, ``history`` and the other ``info`` entries are those of
    the kept run, ``info["decomposition"]`` names it and ``info["decomposition_costs"]`` /
    ``info["decomposition_seconds"]`` give each run's evaluated cost and seconds (clustering to
    GAs).
    """
    t_start = time.perf_counter()
    seed, n_jobs = budget.seed, budget.n_jobs
    prm = as_params(opts.params)
    min_tasks = opts.parallel_min_tasks
    executor = opts.executor

    if opts.stop is not None:
        base: Criterion = opts.stop
        rule_source = "option stop"
    else:
        base, rule_source = default_rule()
    crits: list[Criterion] = [base]
    if opts.max_iterations is not None:
        crits.append(MaxIterations(opts.max_iterations))
    if opts.no_improvement is not None:
        crits.append(NoImprovement(opts.no_improvement))
    stop: Criterion = crits[0] if len(crits) == 1 else MultipleCriteria(tuple(crits))

    # best: each of BEST_OF decomposed exactly as when named alone, then its whole stage
    names = BEST_OF if opts.decomposition == "best" else (opts.decomposition,)
    balanced = opts.balance if opts.balance is not None else instance.objective != "sum"
    if balanced and instance.fields_used:
        # balancing moves tasks between robots by route-length estimates alone
        refuse_fields(instance, "method 'clustered-ga' with balancing (under the makespan "
                                "objectives, or balance=True)")
    decs = [decompose(instance, seed, method=m, n_init=opts.n_init) for m in names]
    if instance.fields_used:
        fitted = [fit_limits(instance, d, seed=seed, deadline=budget.share(0.5).deadline)
                  for d in decs]
        decs = [d for d in fitted if d is not None]
        if not decs:
            return Result(method="clustered-ga", status=Status.NO_SOLUTION, solution=None,
                          runtime_s=time.perf_counter() - t_start, seed=seed)
    rank = None
    if warm_start is not None:
        rank = np.empty(instance.n_tasks, dtype=np.int64)
        flat = [t for r in warm_start.routes for t in r]
        rank[flat] = np.arange(len(flat))
    use_pool = executor is not None or (n_jobs != 1 and instance.n_tasks >= min_tasks)
    if executor is not None:
        workers = executor_workers(executor)
    else:
        workers = n_workers(n_jobs) if use_pool else 1
    stages: list[Stage] = []
    for j, dec in enumerate(decs):
        # of what is left, an equal part for each stage still to run: under best the first
        # gets half, the second the rest (with what the first did not use)
        share = budget.share(1.0 / (len(decs) - j))
        stages.append(run_stage(instance, dec, seed=seed, balanced=balanced, stop=stop,
                                prm=prm, deadline=share.deadline, rank=rank, executor=executor,
                                use_pool=use_pool, workers=workers))
    costs = ([evaluate(instance, Solution(st.routes)).cost for st in stages] if len(stages) > 1
             else [0.0])
    # the cheaper routes, ties to the first (kmeans)
    kept = stages[min(range(len(stages)), key=lambda j: (costs[j], j))]
    dec, runs, routes = kept.dec, kept.runs, kept.routes

    sizes = [len(t) for t in dec.tasks_of_robot]
    iters = [r.iterations for r in runs]
    kept_warm = None
    if warm_start is not None:
        # the warm start orders the tasks inside each cluster, but the clusters are the
        # decomposition's: a warm start that crosses them can be cheaper than every route the
        # GA may find
        ours, warm = evaluate(instance, Solution(routes)), evaluate(instance, warm_start)
        kept_warm = bool(warm.cost < ours.cost)
        if kept_warm:
            routes = [list(r) for r in warm_start.routes]
    best = len(stages) > 1
    bal = kept.balancing
    info = ClusteredGAInfo(
        n_clusters=instance.n_robots,
        nonempty_clusters=len(kept.nonempty),
        max_cluster_size=max(sizes, default=0),
        min_cluster_size=min(sizes, default=0),
        ga_iterations_total=int(sum(iters)),
        ga_iterations_max=int(max(iters, default=0)),
        nfe=kept.nfe,
        backend=kept.backend,
        termination=rule_source,
        stopped_by_time=any(r.stopped_by == "Deadline" for st in stages for r in st.runs),
        population=prm.population,
        balanced=balanced,
        decomposition=dec.chosen,
        balance_moves=None if bal is None else bal.moves,
        balance_rounds=None if bal is None else bal.rounds,
        balance_estimate_before=None if bal is None else bal.estimate_before,
        balance_estimate_after=None if bal is None else bal.estimate_after,
        decomposition_costs=({st.dec.chosen: float(c) for st, c in zip(stages, costs, strict=True)}
                             if best else None),
        decomposition_seconds=(
            {st.dec.chosen: d.clustering_s + d.assigning_s + st.balancing_s + st.algorithm_s
             for st, d in zip(stages, decs, strict=True)} if best else None),
        kept_warm_start=kept_warm,
    )
    stage_times = {"clustering": sum(d.clustering_s for d in decs),
                   "assigning": sum(d.assigning_s for d in decs)}
    if balanced:
        stage_times["balancing"] = sum(st.balancing_s for st in stages)
    stage_times["algorithm"] = sum(st.algorithm_s for st in stages)
    return Result(
        method="clustered-ga",
        status=Status.FEASIBLE,
        solution=Solution(routes),
        runtime_s=time.perf_counter() - t_start,
        seed=seed,
        stage_times=stage_times,
        history=sum_history(runs),
        info=info,
        stop_reason=_stop_reason([r.stopped_by for st in stages for r in st.runs]),
    )


# no default time limit: the fitted rule stops every GA, so a seed fixes the routes
SPEC: MethodSpec = MethodSpec(
    "clustered-ga", _run, options=ClusteredGAOptions, takes_warm_start=True,
    default_time_limit=None, reproducible=True, objectives=ALL_OBJECTIVES,
    preload=("sklearn.cluster",), honours=("demand", "capacity", "skills", "max_tasks"),
    summary="the paper: k-means, robots to clusters by linear assignment, a GA per cluster in "
    "parallel, the fitted stopping rule")
